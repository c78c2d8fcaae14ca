//! No heap allocation while the closed loop steps, after initialization: the allocations of the
//! stepping thread (counted by fmi2's global allocator, `fmi2::allocator::count_allocations`)
//! around every communication step of the plant and the controller, driven through
//! `fmi2::Model` (the calls behind `fmi2DoStep`) with every input set through `set_real` each
//! step as an importer does ([`rollover_tools::cosim::Coupled::step`]). Every control law (LQC,
//! MPC in both disturbance forms, OFF) with both actuations (AFS, ARS+DBC), in S1, S2 and S3's
//! disturbances, and the observer variants (pole placement, the paper's model). The count starts
//! with the first step: an allocation on any step, the first included, fails the test.
//!
//! One exception, measured, not assumed: Clarabel 0.11's timers allocate inside every
//! `solve()` (`Timers::reset_timer("solve")` drops the sub-timer tables and the next timed section
//! makes one anew; there is no setting to switch the timers off; its first solve also makes the
//! timer stack, kept). [`clarabel_allocations_per_solve`] counts that on a bare Clarabel problem
//! (first solve, later solves), and an MPC step may make exactly that many allocations per solve
//! and no more; every other step must make none.

#[path = "common/clarabel_allocs.rs"]
mod clarabel_allocs;

use clarabel_allocs::clarabel_allocations_per_solve;
use fmi2::allocator::count_allocations;
use fmi2::{LogLevel, Logger, Model};
use fmu_controller::RolloverController;
use fmu_plant::TruckPlant;
use model_description::ModelDescription;
use rollover_tools::cosim::{
    plant_to_ctrl_for, s1_disturbances, s2_disturbances, s2_qfilters, s3_disturbances, s3_y_ref,
    Coupled, Setup, Value, CTRL_TO_PLANT,
};

/// A scenario's plant parameters and lateral reference.
struct Scenario {
    name: &'static str,
    plant: Vec<(&'static str, Value)>,
    y_ref: fn(f64) -> f64,
}

fn scenarios() -> Vec<Scenario> {
    vec![
        Scenario {
            name: "S1",
            plant: s1_disturbances(),
            y_ref: |_| 0.0,
        },
        Scenario {
            name: "S2",
            plant: s2_disturbances(1),
            y_ref: |_| 0.0,
        },
        Scenario {
            name: "S3",
            plant: s3_disturbances(),
            y_ref: s3_y_ref,
        },
    ]
}

/// A logger that counts the messages without keeping them (a kept message would allocate here,
/// in the test, not in the model).
#[derive(Default)]
struct Counting(usize);

impl Logger for Counting {
    fn log(&mut self, _level: LogLevel, _msg: &str) {
        self.0 += 1;
    }
}

fn vr(md: &ModelDescription, name: &str) -> u32 {
    md.by_name(name).unwrap().value_reference
}

/// Allocations per step of one closed loop over `t_end` (index k: the step from t_k), and the
/// MPC solves per step. The models are coupled as [`Coupled`] couples them (Jacobi, every input
/// set from the other model's outputs each step), with a logger that does not allocate.
fn per_step(sc: &Scenario, ctrl: Vec<(&'static str, Value)>, t_end: f64) -> Vec<(usize, usize)> {
    let setup = Setup {
        plant: sc.plant.clone(),
        ctrl: ctrl.clone(),
        h: 0.01,
        t_end,
        y_ref: sc.y_ref,
    };
    let Coupled {
        mut plant,
        mut ctrl,
        ..
    } = Coupled::<TruckPlant>::new(&setup).unwrap();
    let (pmd, cmd) = (
        TruckPlant::model_description(),
        RolloverController::model_description(),
    );
    let p2c: Vec<(u32, u32)> = plant_to_ctrl_for(&setup.ctrl)
        .iter()
        .map(|(a, b)| (vr(&pmd, a), vr(&cmd, b)))
        .collect();
    let c2p: Vec<(u32, u32)> = CTRL_TO_PLANT
        .iter()
        .map(|(a, b)| (vr(&cmd, a), vr(&pmd, b)))
        .collect();
    let (y_ref_vr, iterations) = (vr(&cmd, "Y_ref"), vr(&cmd, "solver_iterations"));
    let ts = ctrl.controller().unwrap().settings.ts;
    let h = setup.h;
    let n = (t_end / h).round() as usize;
    let mut log = Counting::default();
    let mut counts = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * h;
        let (r, allocs) = count_allocations(|| -> Result<(), String> {
            for &(a, b) in &p2c {
                ctrl.set_real(b, plant.get_real(a).ok_or("plant output")?)?;
            }
            ctrl.set_real(y_ref_vr, (setup.y_ref)(t))?;
            for &(a, b) in &c2p {
                plant.set_real(b, ctrl.get_real(a).ok_or("controller output")?)?;
            }
            plant.do_step(t, h, &mut log)?;
            ctrl.do_step(t, h, &mut log)
        });
        r.unwrap();
        // the controller samples at t0 and on the steps ending at j Ts
        let t_end = t + h;
        let sampled = k == 0 || ((t_end / ts) - (t_end / ts).round()).abs() < 1e-6;
        let solved = sampled && ctrl.get_integer(iterations).unwrap_or(0) > 0;
        counts.push((allocs, solved as usize));
    }
    counts
}

/// Prints the counts; returns the allocations beyond Clarabel's own (`per_solve`: first, later).
fn excess(name: &str, counts: &[(usize, usize)], per_solve: (usize, usize)) -> usize {
    let total: usize = counts.iter().map(|c| c.0).sum();
    let solves: usize = counts.iter().map(|c| c.1).sum();
    let first: Vec<usize> = counts.iter().take(6).map(|c| c.0).collect();
    let steps = counts.iter().filter(|c| c.0 > 0).count();
    let mut before = 0;
    let over: usize = counts
        .iter()
        .map(|&(k, s)| {
            let allowed = if s == 0 {
                0
            } else if before == 0 {
                per_solve.0
            } else {
                per_solve.1
            };
            before += s;
            k.saturating_sub(allowed)
        })
        .sum();
    println!(
        "{name}: {total} allocations in {} steps ({steps} steps allocate, {solves} MPC solves; \
         first steps {first:?}); beyond Clarabel's {per_solve:?} (first, later solves): {over}",
        counts.len()
    );
    over
}

#[test]
fn closed_loop_steps_without_heap_allocation() {
    let per_solve = clarabel_allocations_per_solve();
    println!("Clarabel allocates {per_solve:?} time(s) in its (first, later) solves");
    let mut failures = Vec::new();
    for sc in scenarios() {
        for (law, controller) in [("OFF", 0), ("LQC", 1), ("MPC", 2)] {
            for (act_name, actuation) in [("AFS", 1), ("ARS+DBC", 2)] {
                let mut ctrl = vec![
                    ("controller", Value::Int(controller)),
                    ("actuation", Value::Int(actuation)),
                ];
                if sc.name == "S2" && actuation == 1 {
                    ctrl.extend(s2_qfilters(controller));
                }
                let name = format!("{} {law} {act_name}", sc.name);
                if excess(&name, &per_step(&sc, ctrl, 15.0), per_solve) > 0 {
                    failures.push(name);
                }
            }
        }
    }
    assert!(failures.is_empty(), "allocating steps in {failures:?}");
}

/// The MPC in the paper's form (additive DRC), the pole-placement observer, the paper's
/// observer model (its P_b filter), without the gyro-bias state, and the monitor off.
#[test]
fn controller_variants_step_without_heap_allocation() {
    let s1 = &scenarios()[0];
    let variants: [(&str, Vec<(&'static str, Value)>); 6] = [
        (
            "MPC paper form",
            vec![
                ("controller", Value::Int(2)),
                ("mpc_disturbance", Value::Int(0)),
            ],
        ),
        (
            "LQC + DRC, pole placement",
            vec![("controller", Value::Int(1)), ("obs_gain", Value::Int(0))],
        ),
        (
            "MPC, paper's observer",
            vec![("controller", Value::Int(2)), ("obs_model", Value::Int(0))],
        ),
        (
            "LQC, absolute roll, road-relative sensors",
            vec![("controller", Value::Int(1)), ("obs_model", Value::Int(1))],
        ),
        (
            "MPC, no gyro-bias state",
            vec![
                ("controller", Value::Int(2)),
                ("obs_roll_rate_bias", Value::Bool(false)),
            ],
        ),
        (
            "MPC ARS+DBC, monitor off",
            vec![
                ("controller", Value::Int(2)),
                ("actuation", Value::Int(2)),
                ("monitor", Value::Bool(false)),
            ],
        ),
    ];
    let per_solve = clarabel_allocations_per_solve();
    let mut failures = Vec::new();
    for (name, ctrl) in variants {
        if excess(name, &per_step(s1, ctrl, 6.0), per_solve) > 0 {
            failures.push(name);
        }
    }
    assert!(failures.is_empty(), "allocating steps in {failures:?}");
}
