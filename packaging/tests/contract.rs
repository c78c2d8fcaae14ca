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

/// The closed-loop contract of the repository (contract/closed_loop.json): its `coupling` is the
/// one the co-simulation drivers connect.
const CLOSED_LOOP: &str = include_str!("../../contract/closed_loop.json");

/// (output, input) pairs of `coupling.KEY` (or `coupling.road_relative_sensors.KEY`).
fn contract_links(coupling: &serde_json::Value, key: &str) -> Vec<(String, String)> {
    coupling[key]
        .as_array()
        .unwrap_or_else(|| panic!("contract/closed_loop.json: coupling.{key} is no list"))
        .iter()
        .map(|p| {
            (
                p[0].as_str().unwrap_or_default().to_string(),
                p[1].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect()
}

#[test]
fn coupling_joins_outputs_to_inputs_of_same_type_and_unit() {
    let plant = table("TruckPlant");
    let ctrl = table("RolloverController");
    let closed_loop: serde_json::Value = serde_json::from_str(CLOSED_LOOP).unwrap();
    let coupling = &closed_loop["coupling"];
    let (p2c, c2p) = (
        contract_links(coupling, "plant_to_controller"),
        contract_links(coupling, "controller_to_plant"),
    );
    let road = contract_links(&coupling["road_relative_sensors"], "plant_to_controller");
    assert_eq!(
        coupling["communication_step_s"].as_f64(),
        Some(packaging::coupling::COMMUNICATION_STEP)
    );
    let mut links: Vec<(&ModelDescription, &str, &ModelDescription, &str)> = Vec::new();
    links.extend(
        p2c.iter()
            .map(|(a, b)| (&plant, a.as_str(), &ctrl, b.as_str())),
    );
    links.extend(
        c2p.iter()
            .map(|(a, b)| (&ctrl, a.as_str(), &plant, b.as_str())),
    );
    let n_links = links.len();
    links.extend(
        road.iter()
            .map(|(a, b)| (&plant, a.as_str(), &ctrl, b.as_str())),
    );
    links.push((&plant, "wind_force", &ctrl, "wind_force_est")); // same quantity, for comparison
                                                                 // The coupling the reference run connects and the documentation shows is the contract's.
    let documented: Vec<(&str, &str, &str)> = packaging::coupling::LINKS
        .iter()
        .map(|l| (l.from.model_identifier(), l.from_var, l.to_var))
        .collect();
    let contract: Vec<(&str, &str, &str)> = links[..n_links]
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
        if i < n_links + road.len()
            && (va.causality != Causality::Output || vb.causality != Causality::Input)
        {
            p.push(format!("{a} -> {b}: not output -> input"));
        }
    }
    assert!(p.is_empty(), "{p:#?}");
}
