//! The toy model: a first-order lag `T y' = K u - y`, exported with the crate's macro.
//!
//! Variables: `u` (Real input, [-100, 100]), `y` (Real output), `T` (fixed parameter, s,
//! [1e-3, 100]), `K` (tunable parameter, [-10, 10]), `steps` (Integer output), `fault`
//! (tunable Integer parameter, [0, 3]: 1 panic in do_step, 2 NaN output, 3 do_step error),
//! `hold` (Boolean input: freeze y), `T_half` (calculated parameter T ln 2).
//! The model itself refuses K == 7 in `set_real` (to test the layer's rollback).

use fmi2::{InstanceInfo, LogLevel, Logger, Model, ModelResult};
use model_description::*;
use serde::{Deserialize, Serialize};

pub const U: u32 = 0;
pub const Y: u32 = 1;
pub const T: u32 = 2;
pub const K: u32 = 3;
pub const STEPS: u32 = 4;
pub const FAULT: u32 = 5;
pub const HOLD: u32 = 6;
pub const T_HALF: u32 = 7;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Lag {
    u: f64,
    y: f64,
    t_const: f64,
    k: f64,
    steps: i32,
    fault: i32,
    hold: bool,
}

fn real(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    start: Option<f64>,
    min: Option<f64>,
    max: Option<f64>,
) -> Variable {
    let initial = match causality {
        Causality::Output | Causality::CalculatedParameter => Some(Initial::Calculated),
        _ => None,
    };
    Variable {
        name,
        value_reference: vr,
        description: name,
        causality,
        variability,
        initial,
        var_type: VarType::Real {
            start,
            min,
            max,
            unit: None,
            display_unit: None,
        },
        dependencies: Default::default(),
    }
}

impl Model for Lag {
    fn model_description() -> ModelDescription {
        use Causality::*;
        use Variability::*;
        let mut variables = vec![
            real(
                "u",
                U,
                Input,
                Continuous,
                Some(0.0),
                Some(-100.0),
                Some(100.0),
            ),
            real("y", Y, Output, Continuous, None, None, None),
            real("T", T, Parameter, Fixed, Some(1.0), Some(1e-3), Some(100.0)),
            real(
                "K",
                K,
                Parameter,
                Tunable,
                Some(2.0),
                Some(-10.0),
                Some(10.0),
            ),
            real(
                "T_half",
                T_HALF,
                CalculatedParameter,
                Fixed,
                None,
                None,
                None,
            ),
        ];
        variables.push(Variable {
            name: "steps",
            value_reference: STEPS,
            description: "number of steps taken",
            causality: Output,
            variability: Discrete,
            initial: Some(Initial::Calculated),
            var_type: VarType::Integer {
                start: None,
                min: None,
                max: None,
            },
            dependencies: Default::default(),
        });
        variables.push(Variable {
            name: "fault",
            value_reference: FAULT,
            description: "fault injection",
            causality: Parameter,
            variability: Tunable,
            initial: None,
            var_type: VarType::Integer {
                start: Some(0),
                min: Some(0),
                max: Some(3),
            },
            dependencies: Default::default(),
        });
        variables.push(Variable {
            name: "hold",
            value_reference: HOLD,
            description: "freeze the output",
            causality: Input,
            variability: Discrete,
            initial: None,
            var_type: VarType::Boolean { start: Some(false) },
            dependencies: Default::default(),
        });
        ModelDescription {
            model_name: "Lag",
            model_identifier: "Lag",
            description: "first-order lag",
            author: "test",
            version: "1",
            copyright: "",
            license: "",
            generation_tool: "test",
            units: vec![],
            log_categories: fmi2::standard_log_categories(),
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 1.0,
                tolerance: None,
                step_size: 0.01,
            },
            variables,
        }
    }

    fn new(_info: &InstanceInfo) -> Self {
        Lag {
            u: 0.0,
            y: 0.0,
            t_const: 1.0,
            k: 2.0,
            steps: 0,
            fault: 0,
            hold: false,
        }
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        Some(match vr {
            U => self.u,
            Y => self.y,
            T => self.t_const,
            K => self.k,
            T_HALF => self.t_const * std::f64::consts::LN_2,
            _ => return None,
        })
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult {
        match vr {
            U => self.u = value,
            T => self.t_const = value,
            K if value == 7.0 => return Err("K = 7 is refused by the model".into()),
            K => self.k = value,
            _ => return Err(format!("vr {vr} is not a settable Real")),
        }
        Ok(())
    }

    fn get_integer(&self, vr: u32) -> Option<i32> {
        match vr {
            STEPS => Some(self.steps),
            FAULT => Some(self.fault),
            _ => None,
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult {
        match vr {
            FAULT => self.fault = value,
            _ => return Err(format!("vr {vr} is not a settable Integer")),
        }
        Ok(())
    }

    fn get_boolean(&self, vr: u32) -> Option<bool> {
        (vr == HOLD).then_some(self.hold)
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult {
        match vr {
            HOLD => self.hold = value,
            _ => return Err(format!("vr {vr} is not a settable Boolean")),
        }
        Ok(())
    }

    fn exit_initialization(&mut self, _start_time: f64, log: &mut dyn Logger) -> ModelResult {
        log.log(LogLevel::Info, "Lag: initialized");
        Ok(())
    }

    /// Exact zero-order-hold discretization of `T y' = K u - y`:
    /// `y(t+h) = K u + (y(t) - K u) exp(-h/T)`.
    fn max_step_size(&self) -> f64 {
        1000.0
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Logger) -> ModelResult {
        self.steps += 1;
        match self.fault {
            1 => panic!("deliberate panic in do_step at t = {t}"),
            2 => {
                self.y = f64::NAN;
                return Ok(());
            }
            3 => return Err("deliberate failure".into()),
            _ => {}
        }
        if !self.hold {
            let target = self.k * self.u;
            self.y = target + (self.y - target) * (-h / self.t_const).exp();
        }
        Ok(())
    }
}

fmi2::export_fmu!(Lag);
