//! Closed loop with the real nonlinear plant in scenario S2 (design.md sec. 7: sine crosswind
//! 165 +- 55 km/h at 0.25 Hz and a random road bank, Gaussian mean 2 deg, std sqrt(2) deg, a new
//! value at 2 Hz joined by a quintic, bank_seed 7, both from t = 2 s; Q-filters eqs. 50-51 as in
//! tests/harness/scenarios.py; sensor noise of paper sec. 3.5 in SI).
//!
//! What it asserts is what the implementation gives (measured 2026-12-12, obs_model 0):
//! OFF mean |LTR| 0.695 (peak 1.88), LQC 0.394 (1.42), MPC offset-free 0.344 (1.57); the bank
//! estimate is off by 10-13 deg on average after t = 5 s, because the paper's observer model
//! reads the road rolling under an inertially steady body as a bank many times too large
//! (src/abs_roll.rs). Bounds: MPC and LQC lower the mean |LTR| of OFF; the mean bank error stays
//! below 15 deg (a regression bound over the measured 10-13 deg, not a claim of accuracy).
//! obs_model 1 (absolute-roll model) is run and printed, not asserted: at its defaults it
//! estimated the bank worse in S2 (16-35 deg), see the report in src/abs_roll.rs.

use fmu_controller::cosim::{metrics, run, Setup, Value};
use fmu_plant::TruckPlant;

fn s2(controller: i32, obs_model: i32) -> Setup {
    let deg = 1f64.to_radians();
    let kmh = 1.0 / 3.6;
    let (gw, gb) = if controller == 1 {
        (1.2, 1.1)
    } else {
        (1.1, 1.0)
    };
    Setup {
        plant: vec![
            ("noise_mean_roll_rate", Value::Real(0.1 * deg)),
            ("noise_mean_roll_angle", Value::Real(0.1 * deg)),
            ("noise_power_roll_rate", Value::Real(3.5e-5 * deg * deg)),
            ("noise_power_roll_angle", Value::Real(3.5e-5 * deg * deg)),
            ("noise_sample_time", Value::Real(0.01)),
            ("seed", Value::Int(1)),
            ("wind_profile", Value::Int(2)),
            ("wind_t0", Value::Real(2.0)),
            ("wind_v0", Value::Real(165.0 * kmh)),
            ("wind_amp", Value::Real(55.0 * kmh)),
            ("wind_freq", Value::Real(0.25)),
            ("bank_profile", Value::Int(2)),
            ("bank_t0", Value::Real(2.0)),
            ("bank_mean", Value::Real(2.0 * deg)),
            ("bank_std", Value::Real(2f64.sqrt() * deg)),
            ("bank_rate", Value::Real(2.0)),
            ("bank_seed", Value::Int(7)),
        ],
        ctrl: vec![
            ("controller", Value::Int(controller)),
            ("obs_model", Value::Int(obs_model)),
            ("qf_wind_gain", Value::Real(gw)),
            ("qf_wind_tau", Value::Real(0.02)),
            ("qf_bank_gain", Value::Real(gb)),
            ("qf_bank_tau", Value::Real(0.01)),
            ("qf_pb_gain", Value::Real(gb)),
            ("qf_pb_tau", Value::Real(0.01)),
        ],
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
    for c in 0..3 {
        report(&format!("controller {c} obs_model 1"), &s2(c, 1));
    }
}
