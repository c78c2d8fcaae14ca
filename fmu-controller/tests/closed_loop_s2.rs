//! Closed loop with the real nonlinear plant in scenario S2 (design.md sec. 7: sine crosswind
//! 165 +- 55 km/h at 0.25 Hz and a random road bank, Gaussian mean 2 deg, std sqrt(2) deg, a new
//! value at 2 Hz joined by a quintic, bank_seed 7, both from t = 2 s; Q-filters eqs. 50-51 as in
//! tests/harness/scenarios.py; sensor noise of paper sec. 3.5 in SI).
//!
//! What it asserts is what the implementation gives (measured 2026-12-12; mean |LTR| and peak
//! |LTR| from t = 2 s, mean |bank estimate error| from t = 5 s):
//!
//! | controller | obs_model 0                 | obs_model 1 (abs_roll.rs)   |
//! |------------|-----------------------------|-----------------------------|
//! | OFF        | 0.695 / 1.88, bank 10.0 deg | 0.695 / 1.88, bank 3.9 deg  |
//! | LQC        | 0.394 / 1.42, bank 11.8 deg | 0.320 / 1.28, bank 6.4 deg  |
//! | MPC        | 0.344 / 1.57, bank 13.0 deg | 0.185 / 1.06, bank 4.1 deg  |
//!
//! Bounds: with either model MPC and LQC (obs_model 0) lower the mean |LTR| of OFF; obs_model 0's
//! mean bank error stays below 15 deg (a regression bound over the measured 10-13 deg, not a
//! claim of accuracy: the paper's model reads the road's roll acceleration as bank, see
//! src/abs_roll.rs); obs_model 1 estimates the bank better than obs_model 0 for every controller,
//! and its MPC has a lower mean and peak |LTR| than with obs_model 0. (The same ordering held for
//! bank seeds 1-4 in src/bin/obs_model_compare.rs, except the LQC peak for seeds 3 and 4.)

use fmu_controller::cosim::{
    metrics, paper_sensor_noise, run, s2_disturbances, s2_qfilters, Setup, Value,
};
use fmu_plant::TruckPlant;

fn s2(controller: i32, obs_model: i32) -> Setup {
    let mut plant = paper_sensor_noise();
    plant.extend(s2_disturbances(7));
    let mut ctrl = vec![
        ("controller", Value::Int(controller)),
        ("obs_model", Value::Int(obs_model)),
    ];
    ctrl.extend(s2_qfilters(controller));
    Setup {
        plant,
        ctrl,
        h: 0.01,
        t_end: 15.0,
        y_ref: |_| 0.0,
    }
}

/// (mean |LTR|, peak |LTR|, mean |bank error| [deg] after t = 5 s)
fn report(name: &str, setup: &Setup) -> (f64, f64, f64) {
    let tr = run::<TruckPlant>(setup).unwrap();
    let m = metrics(&tr, 2.0);
    let (th, thh) = (tr.plant("bank_angle"), tr.ctrl("bank_angle_est"));
    let idx: Vec<usize> = (0..tr.t.len()).filter(|&i| tr.t[i] >= 5.0).collect();
    let err = idx.iter().map(|&i| (thh[i] - th[i]).abs()).sum::<f64>() / idx.len() as f64;
    eprintln!(
        "S2 {name}: peak|LTR| {:.3}, mean|LTR| {:.4}, mean|bank err| {:.2} deg, F_w rel err {:.3}",
        m.peak_abs_ltr,
        m.mean_abs_ltr,
        err.to_degrees(),
        m.wind_force_rel_err
    );
    assert!(tr.plant("LTR").iter().all(|x| x.is_finite()));
    assert!(tr.ctrl("bank_angle_est").iter().all(|x| x.is_finite()));
    (m.mean_abs_ltr, m.peak_abs_ltr, err.to_degrees())
}

#[test]
fn s2_controllers_lower_mean_ltr_and_bank_error_is_bounded() {
    let off = report("OFF obs_model 0", &s2(0, 0));
    let lqc = report("LQC obs_model 0", &s2(1, 0));
    let mpc = report("MPC obs_model 0", &s2(2, 0));
    assert!(mpc.0 < off.0, "MPC mean {} vs OFF {}", mpc.0, off.0);
    assert!(lqc.0 < off.0, "LQC mean {} vs OFF {}", lqc.0, off.0);
    for (n, r) in [("OFF", off), ("LQC", lqc), ("MPC", mpc)] {
        assert!(r.2 < 15.0, "{n}: mean bank error {} deg", r.2);
    }
    // obs_model 1 (absolute-roll internal model, src/abs_roll.rs) at its parameter defaults
    let off1 = report("OFF obs_model 1", &s2(0, 1));
    let lqc1 = report("LQC obs_model 1", &s2(1, 1));
    let mpc1 = report("MPC obs_model 1", &s2(2, 1));
    for (n, r0, r1) in [("OFF", off, off1), ("LQC", lqc, lqc1), ("MPC", mpc, mpc1)] {
        assert!(
            r1.2 < r0.2,
            "{n}: bank error obs_model 1 {} deg vs obs_model 0 {} deg",
            r1.2,
            r0.2
        );
    }
    assert!(mpc1.0 < off1.0, "MPC mean {} vs OFF {}", mpc1.0, off1.0);
    assert!(
        mpc1.0 < mpc.0,
        "MPC mean obs_model 1 {} vs 0 {}",
        mpc1.0,
        mpc.0
    );
    assert!(
        mpc1.1 < mpc.1,
        "MPC peak obs_model 1 {} vs 0 {}",
        mpc1.1,
        mpc.1
    );
}
