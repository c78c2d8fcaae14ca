//! The packaged interfaces against the public contract (the README's interface contract): every named
//! input/output exists with its causality and type, and every connection of the standard
//! coupling joins an output to an input of the same type and unit.

use model_description::{Causality, ModelDescription, VarType};

fn table(id: &str) -> ModelDescription {
    packaging::fmus::all()
        .into_iter()
        .map(|s| (s.model_description)())
        .find(|md| md.model_identifier == id)
        .unwrap()
}

fn kind(t: &VarType) -> (&'static str, Option<&'static str>) {
    match t {
        VarType::Real { unit, .. } => ("Real", *unit),
        VarType::Integer { .. } => ("Integer", None),
        VarType::Boolean { .. } => ("Boolean", None),
    }
}

fn check(md: &ModelDescription, names: &[&str], causality: Causality, problems: &mut Vec<String>) {
    for n in names {
        let (name, ty) = n.split_once(':').unwrap_or((n, "Real"));
        match md.by_name(name) {
            None => problems.push(format!("{}: missing {name}", md.model_identifier)),
            Some(v) => {
                if v.causality != causality {
                    problems.push(format!(
                        "{}.{name}: causality {:?}, contract says {causality:?}",
                        md.model_identifier, v.causality
                    ));
                }
                if kind(&v.var_type).0 != ty {
                    problems.push(format!(
                        "{}.{name}: type {}, contract says {ty}",
                        md.model_identifier,
                        kind(&v.var_type).0
                    ));
                }
            }
        }
    }
}

#[test]
fn interface_names_causalities_and_types() {
    let plant = table("TruckPlant");
    let ctrl = table("RolloverController");
    let mut p = Vec::new();
    check(
        &plant,
        &[
            "delta_f",
            "delta_r",
            "brake_torque_rl",
            "brake_torque_rr",
            "wind_speed",
            "road_bank",
        ],
        Causality::Input,
        &mut p,
    );
    check(
        &plant,
        &[
            "LTR",
            "roll_angle",
            "roll_rate",
            "yaw_rate",
            "heading",
            "lateral_velocity",
            "lateral_acceleration",
            "X",
            "Y",
            "longitudinal_velocity",
            "Fz_fl",
            "Fz_fr",
            "Fz_rl",
            "Fz_rr",
            "wheel_lift:Boolean",
            "wind_force",
            "bank_angle",
            "delta_f_driver",
            "roll_rate_meas",
            "roll_angle_meas",
            "yaw_rate_meas",
            "lateral_acceleration_meas",
        ],
        Causality::Output,
        &mut p,
    );
    check(
        &plant,
        &["vx0", "internal_step", "seed:Integer", "speed_hold:Boolean"],
        Causality::Parameter,
        &mut p,
    );
    check(
        &ctrl,
        &[
            "roll_rate_meas",
            "roll_angle_meas",
            "yaw_rate_meas",
            "lateral_acceleration_meas",
            "Y_meas",
            "heading_meas",
            "vx",
            "delta_f_driver",
            "Y_ref",
        ],
        Causality::Input,
        &mut p,
    );
    check(
        &ctrl,
        &[
            "delta_f_cmd",
            "delta_r_cmd",
            "brake_torque_rl_cmd",
            "brake_torque_rr_cmd",
            "wind_force_est",
            "bank_angle_est",
            "bank_accel_est",
            "LTR_est",
            "solver_status:Integer",
            "solve_time",
        ],
        Causality::Output,
        &mut p,
    );
    check(
        &ctrl,
        &[
            "controller:Integer",
            "actuation:Integer",
            "drc:Boolean",
            "Ts",
            "Hp:Integer",
            "Hc:Integer",
        ],
        Causality::Parameter,
        &mut p,
    );
    assert!(p.is_empty(), "{p:#?}");
}

#[test]
fn coupling_joins_outputs_to_inputs_of_same_type_and_unit() {
    let plant = table("TruckPlant");
    let ctrl = table("RolloverController");
    let links: [(&ModelDescription, &str, &ModelDescription, &str); 13] = [
        (&plant, "roll_rate_meas", &ctrl, "roll_rate_meas"),
        (&plant, "roll_angle_meas", &ctrl, "roll_angle_meas"),
        (&plant, "yaw_rate_meas", &ctrl, "yaw_rate_meas"),
        (
            &plant,
            "lateral_acceleration_meas",
            &ctrl,
            "lateral_acceleration_meas",
        ),
        (&plant, "Y", &ctrl, "Y_meas"),
        (&plant, "heading", &ctrl, "heading_meas"),
        (&plant, "longitudinal_velocity", &ctrl, "vx"),
        (&plant, "delta_f_driver", &ctrl, "delta_f_driver"),
        (&ctrl, "delta_f_cmd", &plant, "delta_f"),
        (&ctrl, "delta_r_cmd", &plant, "delta_r"),
        (&ctrl, "brake_torque_rl_cmd", &plant, "brake_torque_rl"),
        (&ctrl, "brake_torque_rr_cmd", &plant, "brake_torque_rr"),
        (&plant, "wind_force", &ctrl, "wind_force_est"), // same quantity, for comparison
    ];
    // The coupling the reference run connects and the documentation shows is this one.
    let documented: Vec<(&str, &str, &str)> = packaging::coupling::LINKS
        .iter()
        .map(|l| (l.from.model_identifier(), l.from_var, l.to_var))
        .collect();
    let contract: Vec<(&str, &str, &str)> = links[..12]
        .iter()
        .map(|(from, a, _, b)| (from.model_identifier, *a, *b))
        .collect();
    assert_eq!(documented, contract);
    let mut p = Vec::new();
    for (i, (from, a, to, b)) in links.iter().enumerate() {
        let (Some(va), Some(vb)) = (from.by_name(a), to.by_name(b)) else {
            p.push(format!("{a} -> {b}: variable missing"));
            continue;
        };
        if kind(&va.var_type) != kind(&vb.var_type) {
            p.push(format!(
                "{a} -> {b}: {:?} vs {:?}",
                kind(&va.var_type),
                kind(&vb.var_type)
            ));
        }
        if i < 12 && (va.causality != Causality::Output || vb.causality != Causality::Input) {
            p.push(format!("{a} -> {b}: not output -> input"));
        }
    }
    assert!(p.is_empty(), "{p:#?}");
}
