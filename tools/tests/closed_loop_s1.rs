//! Closed loop with the real nonlinear plant (`fmu_plant::TruckPlant`) in scenario S1
//! (the scenarios of docs/results.md: 220 km/h step crosswind from t = 2 s, 55 km/h, 15 s, 0.01 s
//! communication step), driven through the `fmi2::Model` trait with value references looked
//! up by name. The paper's claim 1: the uncontrolled truck lifts its wheels, LQC and MPC keep
//! |LTR| < 1.

use fmu_plant::TruckPlant;
use rollover_tools::contract::scenario;
use rollover_tools::cosim::{communication_step, metrics, run, s1_disturbances, Setup, Value};

fn s1(controller: i32, extra: &[(&'static str, Value)]) -> Setup {
    let mut ctrl = vec![("controller", Value::Int(controller))];
    ctrl.extend_from_slice(extra);
    Setup {
        plant: s1_disturbances(),
        ctrl,
        h: communication_step(),
        t_end: scenario("S1").duration_s,
        y_ref: |_| 0.0,
    }
}

fn report(name: &str, setup: &Setup) -> rollover_tools::cosim::Metrics {
    let tr = run::<TruckPlant>(setup).unwrap();
    let m = metrics(&tr, 2.0);
    let heading = tr
        .plant("heading")
        .last()
        .copied()
        .unwrap_or(0.0)
        .to_degrees();
    let yaw = tr
        .plant("yaw_rate")
        .last()
        .copied()
        .unwrap_or(0.0)
        .to_degrees();
    let y = tr.plant("Y").last().copied().unwrap_or(0.0);
    eprintln!(
        "S1 {name}: peak|LTR| {:.3}, mean|LTR| {:.4}, settling {:.2} s, overshoot {:.3}, final LTR {:.4}, \
         peak steer {:.2} deg, F_w est rel err {:.4}, heading(15 s) {heading:.1} deg, yaw rate {yaw:.2} deg/s, Y {y:.1} m",
        m.peak_abs_ltr, m.mean_abs_ltr, m.settling_s, m.overshoot, m.final_ltr, m.peak_abs_steer_deg,
        m.wind_force_rel_err
    );
    for l in tr.log.iter().filter(|l| l.contains("fail")) {
        eprintln!("  log: {l}");
    }
    assert!(tr.plant("LTR").iter().all(|x| x.is_finite()));
    m
}

#[test]
fn s1_uncontrolled_lifts_and_lqc_mpc_keep_ltr_below_one() {
    let off = report("OFF", &s1(0, &[]));
    assert!(
        off.peak_abs_ltr > 1.0,
        "uncontrolled peak {}",
        off.peak_abs_ltr
    );
    let lqc = report(
        "LQC+DRC",
        &s1(
            1,
            &[
                ("qf_wind_gain", Value::Real(1.5)),
                ("qf_wind_tau", Value::Real(0.02)),
            ],
        ),
    );
    assert!(lqc.peak_abs_ltr < 1.0, "LQC peak {}", lqc.peak_abs_ltr);
    let mpc = report("MPC offset-free", &s1(2, &[]));
    assert!(mpc.peak_abs_ltr < 1.0, "MPC peak {}", mpc.peak_abs_ltr);
    assert!(
        mpc.final_ltr.abs() < 0.05,
        "MPC final LTR {}",
        mpc.final_ltr
    );
    let mpc0 = report(
        "MPC paper form",
        &s1(2, &[("mpc_disturbance", Value::Int(0))]),
    );
    assert!(
        mpc0.peak_abs_ltr < 1.0,
        "MPC paper-form peak {}",
        mpc0.peak_abs_ltr
    );
}
