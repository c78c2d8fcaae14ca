//! Closed loop with the real nonlinear plant in scenario S2 (the scenarios of docs/results.md: sine crosswind
//! 165 +- 55 km/h at 0.25 Hz and a random road bank, Gaussian mean 2 deg, std sqrt(2) deg, a new
//! value at 2 Hz joined by a quintic, bank_seed 7, both from t = 2 s; Q-filters eqs. 50-51 as in
//! python/truckroll/scenarios.py; sensor noise of paper sec. 3.5 in SI).
//!
//! Rows: the controller's defaults (the truck-IMU Kalman observer, `obs_model` 2, no scenario
//! tuning) and the paper's observer (`obs_model` 0 on road-relative sensors, no gyro-bias state,
//! Table 2's LQC and MPC numbers, the Q-filters of eqs. 50-51). Measured 2026-12-15 (mean |LTR| /
//! peak |LTR| from t = 2 s, mean |bank estimate error| from t = 5 s, against the bank under the front
//! axle):
//!
//! | controller | defaults                    | paper's observer and tuning  |
//! |------------|-----------------------------|------------------------------|
//! | OFF        | 0.732 / 1.81, bank 1.1 deg  | 0.732 / 1.81, bank 8.3 deg   |
//! | LQC        | 0.090 / 0.32, bank 0.7 deg  | 0.644 / 2.06, bank 12.9 deg  |
//! | MPC        | 0.112 / 0.39, bank 0.7 deg  | 0.981 / 2.63, bank 18.3 deg  |
//!
//! Bounds (the requirement, not the figures): with the defaults LQC and MPC keep every wheel on the
//! road and their mean |LTR| below a third of OFF's, and the mean bank error within 1 deg; the
//! paper's observer misreads the bank by more than five times the default's (why the default
//! changed: it reads the road's roll acceleration as bank, fmu-controller/src/observer/abs_roll.rs).

use fmu_plant::TruckPlant;
use rollover_tools::cosim::{
    metrics, paper_sensor_noise, run, s2_disturbances, s2_qfilters, Setup, Value,
};

/// S2 with the controller's defaults (`paper` false) or the paper's observer and tuning.
fn s2(controller: i32, paper: bool) -> Setup {
    let mut plant = paper_sensor_noise();
    plant.extend(s2_disturbances(7));
    let mut ctrl = vec![("controller", Value::Int(controller))];
    if paper {
        ctrl.extend([
            ("obs_model", Value::Int(0)),
            ("obs_roll_rate_bias", Value::Bool(false)),
            ("lqc_R", Value::Real(2.0)),
            ("Hc", Value::Int(9)),
            ("ltr_limit", Value::Real(1.0)),
            ("driver_forecast_tau", Value::Real(0.0)),
        ]);
        if controller == 2 {
            ctrl.push(("mpc_disturbance", Value::Int(0)));
        }
        ctrl.extend(s2_qfilters(controller));
    }
    Setup {
        plant,
        ctrl,
        h: 0.01,
        t_end: 15.0,
        y_ref: |_| 0.0,
    }
}

/// (mean |LTR|, peak |LTR|, mean |bank error| [deg] after t = 5 s, a wheel lifted)
fn report(name: &str, setup: &Setup) -> (f64, f64, f64, bool) {
    let tr = run::<TruckPlant>(setup).unwrap();
    let m = metrics(&tr, 2.0);
    let (th, thh) = (tr.plant("bank_angle"), tr.ctrl("bank_angle_est"));
    let idx: Vec<usize> = (0..tr.t.len()).filter(|&i| tr.t[i] >= 5.0).collect();
    let err = idx.iter().map(|&i| (thh[i] - th[i]).abs()).sum::<f64>() / idx.len() as f64;
    let lifted = tr.lift_points() > 0;
    eprintln!(
        "S2 {name}: peak|LTR| {:.3}, mean|LTR| {:.4}, mean|bank err| {:.2} deg, F_w rel err {:.3}, lift {lifted}",
        m.peak_abs_ltr,
        m.mean_abs_ltr,
        err.to_degrees(),
        m.wind_force_rel_err
    );
    assert!(tr.plant("LTR").iter().all(|x| x.is_finite()));
    assert!(tr.ctrl("bank_angle_est").iter().all(|x| x.is_finite()));
    (m.mean_abs_ltr, m.peak_abs_ltr, err.to_degrees(), lifted)
}

#[test]
fn s2_defaults_keep_the_wheels_down_and_read_the_bank() {
    let off = report("OFF defaults", &s2(0, false));
    assert!(off.3, "the uncontrolled truck lifts in S2");
    let mut paper_bank = Vec::new();
    for (c, n) in [(1, "LQC"), (2, "MPC")] {
        let d = report(&format!("{n} defaults"), &s2(c, false));
        let p = report(&format!("{n} paper"), &s2(c, true));
        assert!(!d.3, "{n} defaults lift a wheel");
        assert!(d.0 < off.0 / 3.0, "{n} mean {} vs OFF {}", d.0, off.0);
        assert!(d.2 < 1.0, "{n}: mean bank error {} deg", d.2);
        assert!(
            p.2 > 5.0 * d.2,
            "{n}: paper bank error {} vs default {}",
            p.2,
            d.2
        );
        paper_bank.push(p.2);
    }
    eprintln!("paper observer bank errors {paper_bank:?} deg");
}
