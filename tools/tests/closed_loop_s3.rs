//! ARS+DBC closed loop with the real plant in scenario S3 (the scenarios of docs/results.md): 36 km/h step
//! wind and a 10 deg bank from t = 0, the driver's 10 deg front-steer pulse at t = 2 s as a
//! measured disturbance, lateral reference 0 -> 10 m from t = 0.5 s (smoothed as in
//! python/truckroll/scenarios.py: a minimum-jerk transition over 5 s, since a 10 m step is not
//! trackable by a truck; a raised cosine over 3 s, 5.5 m/s^2 at its peak, lifted a wheel of the
//! default MPC for 0.36 s on this bank before its lateral error was saturated at
//! `lateral_error_max`, see tools/src/bin/robustness.rs `S3fast`). Outputs are finite, the
//! brake torques are never negative, and both controllers track the lane far better than the
//! uncontrolled truck (which drifts off under the bank and wind). The LTR figures are printed
//! (not asserted: see the report).

use fmu_plant::TruckPlant;
use rollover_tools::cosim::{
    run, s3_disturbances, s3_y_ref as y_ref, s3_y_ref_fast, Setup, Trace, Value,
};

fn s3(controller: i32) -> Trace {
    let setup = Setup {
        plant: s3_disturbances(),
        ctrl: vec![
            ("controller", Value::Int(controller)),
            ("actuation", Value::Int(2)),
        ],
        h: 0.01,
        t_end: 15.0,
        y_ref,
    };
    run::<TruckPlant>(&setup).unwrap()
}

fn rms_y_err(tr: &Trace) -> f64 {
    let y = tr.plant("Y");
    let s: f64 =
        tr.t.iter()
            .zip(y)
            .map(|(t, y)| (y - y_ref(*t)).powi(2))
            .sum();
    (s / y.len() as f64).sqrt()
}

#[test]
fn s3_ars_dbc_tracks_the_lane() {
    let mut rms = Vec::new();
    for (name, c) in [("OFF", 0), ("LQC", 1), ("MPC", 2)] {
        let tr = s3(c);
        let ltr = tr.plant("LTR");
        let (ipk, peak) =
            ltr.iter().enumerate().fold(
                (0, 0.0f64),
                |a, (i, b)| if b.abs() > a.1 { (i, b.abs()) } else { a },
            );
        let t_peak = tr.t[ipk];
        let e = rms_y_err(&tr);
        let dr = tr
            .ctrl("delta_r_cmd")
            .iter()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        let tb = tr
            .ctrl("brake_torque_rl_cmd")
            .iter()
            .chain(tr.ctrl("brake_torque_rr_cmd"))
            .fold(0.0f64, |a, b| a.max(*b));
        eprintln!(
            "S3 {name}: rms(Y - Y_ref) {e:.2} m, peak |LTR| {peak:.3} at {t_peak:.2} s, Y(15 s) {:.2} m, peak rear steer {:.2} deg, peak brake {tb:.0} N.m",
            tr.plant("Y").last().unwrap(),
            dr.to_degrees()
        );
        for name in [
            "delta_r_cmd",
            "brake_torque_rl_cmd",
            "brake_torque_rr_cmd",
            "LTR_est",
            "wind_force_est",
        ] {
            assert!(tr.ctrl(name).iter().all(|x| x.is_finite()), "{name}");
        }
        assert!(tr
            .ctrl("brake_torque_rl_cmd")
            .iter()
            .chain(tr.ctrl("brake_torque_rr_cmd"))
            .all(|x| *x >= 0.0));
        assert!(tr.ctrl("delta_f_cmd").iter().all(|x| *x == 0.0));
        rms.push(e);
    }
    assert!(
        rms[0] > 10.0,
        "the uncontrolled truck should miss the lane ({})",
        rms[0]
    );
    assert!(rms[1] < 0.3 * rms[0] && rms[2] < 0.3 * rms[0], "{rms:?}");
}

/// S3 with ARS+DBC and the reference `y_ref` for controller `c`: no wheel may lift, and (for the
/// controller `lane_of`) the truck is within 1 m of `y_ref(15 s)` at the end.
fn keeps_the_wheels_down(label: &str, y_ref: fn(f64) -> f64, rows: &[(&str, i32)], lane_of: i32) {
    for &(name, c) in rows {
        let setup = Setup {
            plant: s3_disturbances(),
            ctrl: vec![("controller", Value::Int(c)), ("actuation", Value::Int(2))],
            h: 0.01,
            t_end: 15.0,
            y_ref,
        };
        let tr = run::<TruckPlant>(&setup).unwrap();
        let peak = tr.plant("LTR").iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let y_err = tr.plant("Y").last().copied().unwrap_or(f64::NAN) - y_ref(15.0);
        eprintln!("S3 {label} {name}: peak |LTR| {peak:.3}, lane error at 15 s {y_err:.2} m");
        assert_eq!(
            tr.lift_points(),
            0,
            "{label}: {name} lifts: peak |LTR| {peak:.3}"
        );
        if c == lane_of {
            assert!(
                y_err.abs() < 1.0,
                "{label}: {name} lane error at 15 s: {y_err:.2} m"
            );
        }
    }
}

/// The lane change in 3 s (more than the truck can follow on S3's bank): the default MPC lags the
/// reference instead of lifting a wheel, and the uncontrolled truck keeps its wheels down too, so
/// this is the "never worse than no control" check of the reference governor.
#[test]
fn s3_fast_lane_change_keeps_the_wheels_down() {
    keeps_the_wheels_down("fast", s3_y_ref_fast, &[("OFF", 0), ("MPC", 2)], 2);
}

/// The lane change to the other side (-10 m, the way the bank already loads the truck) with the
/// driver's pulse against it: the pulse turns the truck 3 m the wrong way while the reference
/// moves 10 m off, so the lane is 13 m away when the pulse ends. The uncontrolled truck keeps its
/// wheels down; so must both controllers. Before the LQC steered towards its steady target and
/// saturated its lateral error (`ars_lqc_steady_target`, `ars_lqc_lateral_error_max`) it steered
/// back at |LTR| above 1 and lifted a wheel for 2.1 s here.
#[test]
fn s3_lane_change_to_the_other_side_keeps_the_wheels_down() {
    fn mirrored(t: f64) -> f64 {
        -y_ref(t)
    }
    keeps_the_wheels_down(
        "mirrored",
        mirrored,
        &[("OFF", 0), ("LQC", 1), ("MPC", 2)],
        1,
    );
}
