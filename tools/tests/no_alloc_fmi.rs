//! No heap allocation in `fmi2DoStep` of either FMU after initialization, at the FMI layer: both
//! models instantiated, initialized and stepped through the fmi2 crate's C-ABI bodies
//! (`fmi2::api::*`, what the exported `fmi2*` symbols call), which include the layer's state
//! checks, the per-step backup for rollback and the output checks. Every input is set with
//! `fmi2SetReal` and the outputs read with `fmi2GetReal` each step, as an importer does, in S1, S2
//! and S3's disturbances, with LQC and MPC and both actuations. The allocations of the stepping
//! thread inside the two `fmi2DoStep` calls are counted from the first step on; the only ones
//! allowed are Clarabel's own, measured on a bare Clarabel problem (`common/clarabel_allocs.rs`:
//! two in the first solve, one in each later one).
//! (`fmi2GetReal`/`fmi2SetReal` still collect their values in a `Vec` per call; their counts are
//! printed, not asserted.)

#[path = "common/clarabel_allocs.rs"]
mod clarabel_allocs;

use clarabel_allocs::clarabel_allocations_per_solve;
use fmi2::allocator::count_allocations;
use fmi2::api;
use fmi2::ffi::*;
use fmi2::{Model, ModelInfo, SharedInfo};
use fmu_controller::RolloverController;
use fmu_plant::TruckPlant;
use model_description::{ModelDescription, VarType};
use rollover_tools::cosim::{
    plant_to_ctrl_for, s1_disturbances, s2_disturbances, s3_disturbances, s3_y_ref, Value,
    CTRL_TO_PLANT,
};
use std::ffi::CString;

fn plant_info() -> ModelInfo {
    ModelInfo::new(TruckPlant::model_description())
}
fn ctrl_info() -> ModelInfo {
    ModelInfo::new(RolloverController::model_description())
}
static PLANT: SharedInfo = SharedInfo::new(plant_info);
static CTRL: SharedInfo = SharedInfo::new(ctrl_info);

/// Instantiate (logging off, no logger: an importer's quiet run), set the parameters, initialize.
unsafe fn instance<M: Model>(
    info: &'static SharedInfo,
    params: &[(&'static str, Value)],
    inputs: &[(u32, f64)],
) -> fmi2Component {
    let md = M::model_description();
    let guid = CString::new(model_description::guid(&md)).unwrap();
    let functions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    unsafe {
        let c = api::instantiate::<M>(
            info,
            c"no_alloc".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &functions,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(api::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(api::enter_initialization_mode::<M>(c), fmi2OK);
        for (name, v) in params {
            let var = md.by_name(name).unwrap();
            let r = var.value_reference;
            let st = match (&var.var_type, v) {
                (VarType::Real { .. }, Value::Real(x)) => api::set_real::<M>(c, &r, 1, x),
                (VarType::Integer { .. }, Value::Int(x)) => api::set_integer::<M>(c, &r, 1, x),
                (VarType::Boolean { .. }, Value::Bool(x)) => {
                    let b: fmi2Boolean = *x as fmi2Boolean;
                    api::set_boolean::<M>(c, &r, 1, &b)
                }
                _ => panic!("{name}: type"),
            };
            assert_eq!(st, fmi2OK, "{name}");
        }
        for (r, v) in inputs {
            assert_eq!(api::set_real::<M>(c, r, 1, v), fmi2OK);
        }
        assert_eq!(api::exit_initialization_mode::<M>(c), fmi2OK);
        c
    }
}

fn vrs(md: &ModelDescription, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| md.by_name(n).unwrap().value_reference)
        .collect()
}

/// Steps the closed loop through the C-ABI bodies for `t_end` s; returns (allocations, MPC
/// solves) counted over all steps.
fn run(
    plant_params: Vec<(&'static str, Value)>,
    ctrl_params: Vec<(&'static str, Value)>,
    y_ref: fn(f64) -> f64,
    t_end: f64,
) -> (usize, usize) {
    let (pmd, cmd) = (
        TruckPlant::model_description(),
        RolloverController::model_description(),
    );
    let p2c = plant_to_ctrl_for(&ctrl_params);
    let p_out = vrs(&pmd, &p2c.iter().map(|p| p.0).collect::<Vec<_>>());
    let mut c_in = vrs(&cmd, &p2c.iter().map(|p| p.1).collect::<Vec<_>>());
    c_in.extend(vrs(&cmd, &["Y_ref"]));
    let c_out = vrs(&cmd, &CTRL_TO_PLANT.iter().map(|p| p.0).collect::<Vec<_>>());
    let p_in = vrs(&pmd, &CTRL_TO_PLANT.iter().map(|p| p.1).collect::<Vec<_>>());
    let iters = vrs(&cmd, &["solver_iterations"])[0];
    let ltr = vrs(&pmd, &["LTR"])[0];
    let h = 0.01;
    let n = (t_end / h).round() as usize;
    unsafe {
        let p = instance::<TruckPlant>(&PLANT, &plant_params, &[]);
        // the controller's inputs at t0 from the initialized plant
        let mut y = vec![0.0; p_out.len() + 1];
        assert_eq!(
            api::get_real::<TruckPlant>(p, p_out.as_ptr(), p_out.len(), y.as_mut_ptr()),
            fmi2OK
        );
        y[p_out.len()] = y_ref(0.0);
        let init: Vec<(u32, f64)> = c_in.iter().copied().zip(y.iter().copied()).collect();
        let c = instance::<RolloverController>(&CTRL, &ctrl_params, &init);
        let mut u = vec![0.0; c_out.len()];
        let mut peak: f64 = 0.0;
        let (mut allocs, mut io_allocs) = (0, 0);
        let solves = {
            let mut solves = 0;
            for k in 0..n {
                let t = k as f64 * h;
                let ok = |s| assert_eq!(s, fmi2OK, "t = {t}");
                let ((), n_io) = count_allocations(|| {
                    ok(api::get_real::<TruckPlant>(
                        p,
                        p_out.as_ptr(),
                        p_out.len(),
                        y.as_mut_ptr(),
                    ));
                    y[p_out.len()] = y_ref(t);
                    ok(api::set_real::<RolloverController>(
                        c,
                        c_in.as_ptr(),
                        c_in.len(),
                        y.as_ptr(),
                    ));
                    ok(api::get_real::<RolloverController>(
                        c,
                        c_out.as_ptr(),
                        c_out.len(),
                        u.as_mut_ptr(),
                    ));
                    ok(api::set_real::<TruckPlant>(
                        p,
                        p_in.as_ptr(),
                        p_in.len(),
                        u.as_ptr(),
                    ));
                });
                io_allocs += n_io;
                let ((), n_step) = count_allocations(|| {
                    ok(api::do_step::<TruckPlant>(p, t, h, 1));
                    ok(api::do_step::<RolloverController>(c, t, h, 1));
                });
                allocs += n_step;
                let mut it = 0;
                ok(api::get_integer::<RolloverController>(
                    c, &iters, 1, &mut it,
                ));
                let t_end = t + h;
                let sampled = k == 0 || ((t_end / 0.05) - (t_end / 0.05).round()).abs() < 1e-6;
                solves += (sampled && it > 0) as usize;
                let mut l = 0.0;
                ok(api::get_real::<TruckPlant>(p, &ltr, 1, &mut l));
                peak = peak.max(l.abs());
            }
            solves
        };
        assert!(peak.is_finite() && peak > 0.0);
        println!("  (fmi2GetReal/fmi2SetReal, not counted above: {io_allocs} allocations)");
        api::free_instance::<RolloverController>(c);
        api::free_instance::<TruckPlant>(p);
        (allocs, solves)
    }
}

/// A scenario: name, plant parameters, lateral reference.
type Scenario = (&'static str, Vec<(&'static str, Value)>, fn(f64) -> f64);

#[test]
fn fmi2_do_step_does_not_allocate_after_initialization() {
    let scenarios: [Scenario; 3] = [
        ("S1", s1_disturbances(), |_| 0.0),
        ("S2", s2_disturbances(1), |_| 0.0),
        ("S3", s3_disturbances(), s3_y_ref),
    ];
    let (first, later) = clarabel_allocations_per_solve();
    let mut failures = Vec::new();
    for (name, plant, y_ref) in scenarios {
        for (law, controller) in [("LQC", 1), ("MPC", 2)] {
            for (act, actuation) in [("AFS", 1), ("ARS+DBC", 2)] {
                let ctrl = vec![
                    ("controller", Value::Int(controller)),
                    ("actuation", Value::Int(actuation)),
                ];
                let (allocs, solves) = run(plant.clone(), ctrl, y_ref, 8.0);
                println!(
                    "{name} {law} {act}: {allocs} allocations in 800 fmi2DoStep pairs, {solves} MPC solves"
                );
                // Clarabel's own: its first solve's, then per later solve
                let allowed = if solves > 0 {
                    first + (solves - 1) * later
                } else {
                    0
                };
                if allocs > allowed {
                    failures.push(format!("{name} {law} {act}: {allocs} for {solves} solves"));
                }
                if controller == 1 && allocs > 0 {
                    failures.push(format!("{name} {law} {act}: {allocs}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
