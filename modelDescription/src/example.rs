//! An example table that uses every kind of variable this crate can describe (each
//! causality, variability, `initial`, type, unit and display unit, and text that needs
//! escaping). Tests of this crate, of `packaging` and of the FMI layer use it; it also
//! shows how a model crate declares its table.

use crate::table::*;

/// rad with the display unit deg (display = 180/pi * rad).
pub fn unit_rad() -> Unit {
    Unit {
        name: "rad",
        rad: 1,
        display_units: vec![DisplayUnit {
            name: "deg",
            factor: 180.0 / std::f64::consts::PI,
            offset: 0.0,
        }],
        ..Unit::default()
    }
}

fn real(
    start: Option<f64>,
    min: Option<f64>,
    max: Option<f64>,
    unit: Option<&'static str>,
) -> VarType {
    VarType::Real {
        start,
        min,
        max,
        unit,
        display_unit: None,
    }
}

fn var(
    name: &'static str,
    value_reference: u32,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    var_type: VarType,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        value_reference,
        description,
        causality,
        variability,
        initial,
        var_type,
        dependencies: Default::default(),
    }
}

/// The example table (valid: [`crate::validate`] accepts it).
pub fn example() -> ModelDescription {
    use Causality as C;
    use Variability as V;
    ModelDescription {
        model_name: "Example",
        model_identifier: "Example",
        description: "Example table with every kind of variable & <escaping> \"tests\"",
        author: "model-description crate",
        version: "0.1.0",
        copyright: "Copyright (c) the model-description authors",
        license: "MIT",
        generation_tool: "model-description (Rust)",
        units: vec![
            unit_rad(),
            Unit {
                name: "rad/s",
                rad: 1,
                s: -1,
                ..Unit::default()
            },
            Unit {
                name: "m",
                m: 1,
                ..Unit::default()
            },
            Unit {
                name: "m/s2",
                m: 1,
                s: -2,
                ..Unit::default()
            },
            Unit {
                name: "N.m",
                kg: 1,
                m: 2,
                s: -2,
                ..Unit::default()
            },
            Unit {
                name: "kg",
                kg: 1,
                ..Unit::default()
            },
            Unit {
                name: "s",
                s: 1,
                ..Unit::default()
            },
            Unit {
                name: "K",
                k: 1,
                display_units: vec![DisplayUnit {
                    name: "degC",
                    factor: 1.0,
                    offset: -273.15,
                }],
                ..Unit::default()
            },
            Unit {
                name: "1",
                ..Unit::default()
            },
        ],
        log_categories: vec![
            LogCategory {
                name: "logStatusError",
                description: "Errors",
            },
            LogCategory {
                name: "logStatusWarning",
                description: "Warnings",
            },
            LogCategory {
                name: "logAll",
                description: "Everything, incl. <debug> & trace",
            },
        ],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 15.0,
            tolerance: Some(1e-6),
            step_size: 0.01,
        },
        variables: vec![
            var(
                "time",
                0,
                C::Independent,
                V::Continuous,
                None,
                real(None, None, None, Some("s")),
                "Simulation time",
            ),
            var(
                "steer",
                1,
                C::Input,
                V::Continuous,
                None,
                VarType::Real {
                    start: Some(0.0),
                    min: Some(-std::f64::consts::FRAC_PI_6),
                    max: Some(std::f64::consts::FRAC_PI_6),
                    unit: Some("rad"),
                    display_unit: Some("deg"),
                },
                "Road-wheel steer angle",
            ),
            var(
                "gear",
                2,
                C::Input,
                V::Discrete,
                None,
                VarType::Integer {
                    start: Some(1),
                    min: Some(-1),
                    max: Some(12),
                },
                "Selected gear",
            ),
            var(
                "brake_on",
                3,
                C::Input,
                V::Discrete,
                None,
                VarType::Boolean { start: Some(false) },
                "Brake switch",
            ),
            var(
                "roll_angle",
                10,
                C::Output,
                V::Continuous,
                None,
                VarType::Real {
                    start: None,
                    min: None,
                    max: None,
                    unit: Some("rad"),
                    display_unit: Some("deg"),
                },
                "Roll angle of the sprung mass (phi > 0: CG moves to -y)",
            ),
            var(
                "roll_rate",
                11,
                C::Output,
                V::Continuous,
                Some(Initial::Exact),
                real(Some(0.0), None, None, Some("rad/s")),
                "Roll rate",
            ),
            var(
                "lateral_acceleration",
                12,
                C::Output,
                V::Continuous,
                Some(Initial::Approx),
                real(Some(-1e-7), None, None, Some("m/s2")),
                "Lateral acceleration\nat the CG",
            ),
            var(
                "solver_status",
                13,
                C::Output,
                V::Discrete,
                Some(Initial::Calculated),
                VarType::Integer {
                    start: None,
                    min: Some(-1),
                    max: Some(2),
                },
                "Solver status",
            ),
            var(
                "wheel_lift",
                14,
                C::Output,
                V::Discrete,
                None,
                VarType::Boolean { start: None },
                "A wheel has lifted",
            ),
            var(
                "pi",
                15,
                C::Output,
                V::Constant,
                None,
                real(Some(std::f64::consts::PI), None, None, Some("1")),
                "The constant pi",
            ),
            var(
                "m_s",
                20,
                C::Parameter,
                V::Fixed,
                None,
                real(Some(8000.0), Some(100.0), Some(1e5), Some("kg")),
                "Sprung mass",
            ),
            var(
                "steer_max",
                21,
                C::Parameter,
                V::Fixed,
                Some(Initial::Exact),
                VarType::Real {
                    start: Some(std::f64::consts::FRAC_PI_6),
                    min: Some(0.0),
                    max: Some(std::f64::consts::FRAC_PI_2),
                    unit: Some("rad"),
                    display_unit: Some("deg"),
                },
                "Steer limit 'both axles'",
            ),
            var(
                "gain",
                22,
                C::Parameter,
                V::Tunable,
                None,
                real(Some(1.1), Some(0.0), None, None),
                "Tunable gain",
            ),
            var(
                "controller",
                23,
                C::Parameter,
                V::Fixed,
                None,
                VarType::Integer {
                    start: Some(2),
                    min: Some(0),
                    max: Some(2),
                },
                "0 off, 1 LQC, 2 MPC",
            ),
            var(
                "drc",
                24,
                C::Parameter,
                V::Fixed,
                None,
                VarType::Boolean { start: Some(true) },
                "Disturbance rejection on",
            ),
            var(
                "ambient",
                25,
                C::Parameter,
                V::Fixed,
                None,
                VarType::Real {
                    start: Some(293.15),
                    min: Some(0.0),
                    max: None,
                    unit: Some("K"),
                    display_unit: Some("degC"),
                },
                "Ambient temperature",
            ),
            var(
                "brake_torque_max",
                26,
                C::Parameter,
                V::Fixed,
                None,
                real(Some(2.0e4), Some(0.0), Some(1e6), Some("N.m")),
                "Brake torque limit",
            ),
            var(
                "total_mass",
                30,
                C::CalculatedParameter,
                V::Fixed,
                None,
                real(None, None, None, Some("kg")),
                "Sprung plus unsprung mass",
            ),
            var(
                "time_constant",
                31,
                C::CalculatedParameter,
                V::Tunable,
                Some(Initial::Approx),
                real(Some(0.02), None, None, Some("s")),
                "Derived filter time constant",
            ),
            var(
                "internal_state",
                40,
                C::Local,
                V::Continuous,
                None,
                real(None, None, None, Some("m")),
                "An internal state",
            ),
            var(
                "table_size",
                41,
                C::Local,
                V::Constant,
                None,
                VarType::Integer {
                    start: Some(7),
                    min: None,
                    max: None,
                },
                "Internal table size",
            ),
            var(
                "cache_valid",
                42,
                C::Local,
                V::Discrete,
                Some(Initial::Exact),
                VarType::Boolean { start: Some(false) },
                "Internal flag",
            ),
        ],
    }
}
