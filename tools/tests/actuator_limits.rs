//! Actuator limits of the controller's commands, at every communication step, in closed loop with
//! the real plant: |command| <= its magnitude limit and |command(t_k+1) - command(t_k)| <= rate
//! limit * h for the front steer (AFS), the rear steer and both brake torques (ARS+DBC), for LQC
//! and MPC. The limits are the controller's declared start values (its model description), and
//! in a second set-up a twentieth of the magnitudes and a tenth of the rates, so that both limits bind and the test is not vacuous (it
//! asserts that the rate limit was reached). The inputs a configuration does not use stay at zero,
//! and brake torques are never negative (one side at a time).
//!
//! Dropping the rate clamp of `Controller::step` (`(want - prev).clamp(-step, step)`) or the
//! magnitude clamp fails these tests.

use fmu_controller::RolloverController;
use fmu_plant::TruckPlant;
use model_description::VarType;
use rollover_tools::cosim::{run, s3_y_ref_fast, Setup, Trace, Value};

/// Declared start value of a Real parameter of the controller.
fn start(name: &str) -> f64 {
    let md = <RolloverController as fmi2::Model>::model_description();
    match md.by_name(name).map(|v| &v.var_type) {
        Some(VarType::Real { start: Some(s), .. }) => *s,
        other => panic!("controller parameter {name}: no Real start value ({other:?})"),
    }
}

#[derive(Debug, Clone, Copy)]
struct Limits {
    steer: (f64, f64),
    rear: (f64, f64),
    brake: (f64, f64),
}

impl Limits {
    fn declared() -> Limits {
        Limits {
            steer: (start("front_steer_max"), start("front_steer_rate_max")),
            rear: (start("rear_steer_max"), start("rear_steer_rate_max")),
            brake: (start("brake_torque_max"), start("brake_torque_rate_max")),
        }
    }
    fn scaled(self, f_mag: f64, f_rate: f64) -> Limits {
        let s = |(a, b): (f64, f64)| (a * f_mag, b * f_rate);
        Limits {
            steer: s(self.steer),
            rear: s(self.rear),
            brake: s(self.brake),
        }
    }
    fn params(&self) -> Vec<(&'static str, Value)> {
        vec![
            ("front_steer_max", Value::Real(self.steer.0)),
            ("front_steer_rate_max", Value::Real(self.steer.1)),
            ("rear_steer_max", Value::Real(self.rear.0)),
            ("rear_steer_rate_max", Value::Real(self.rear.1)),
            ("brake_torque_max", Value::Real(self.brake.0)),
            ("brake_torque_rate_max", Value::Real(self.brake.1)),
        ]
    }
}

fn s1_plant() -> Vec<(&'static str, Value)> {
    vec![
        ("wind_profile", Value::Int(1)),
        ("wind_t0", Value::Real(1.0)),
        ("wind_v0", Value::Real(220.0 / 3.6)),
    ]
}

fn s3_plant() -> Vec<(&'static str, Value)> {
    vec![
        ("wind_profile", Value::Int(1)),
        ("wind_t0", Value::Real(0.0)),
        ("wind_v0", Value::Real(10.0)),
        ("bank_profile", Value::Int(1)),
        ("bank_t0", Value::Real(0.0)),
        ("bank_mean", Value::Real(10f64.to_radians())),
        ("driver_profile", Value::Int(1)),
        ("driver_t0", Value::Real(1.0)),
        ("driver_peak", Value::Real(10f64.to_radians())),
    ]
}

fn run_case(actuation: i32, controller: i32, lim: &Limits, h: f64) -> Trace {
    let mut ctrl = vec![
        ("controller", Value::Int(controller)),
        ("actuation", Value::Int(actuation)),
    ];
    ctrl.extend(lim.params());
    let setup = Setup {
        plant: if actuation == 1 {
            s1_plant()
        } else {
            s3_plant()
        },
        ctrl,
        h,
        t_end: 4.0,
        y_ref: if actuation == 1 {
            |_| 0.0
        } else {
            s3_y_ref_fast
        },
    };
    run::<TruckPlant>(&setup)
        .unwrap_or_else(|e| panic!("actuation {actuation}, controller {controller}: {e}"))
}

/// Largest |x| and largest |x[k] - x[k-1]| (x[-1] = 0: the command before the first step).
fn peaks(x: &[f64]) -> (f64, f64) {
    let mut prev = 0.0;
    let (mut mag, mut rate) = (0.0f64, 0.0f64);
    for &v in x {
        assert!(v.is_finite(), "non-finite command {v}");
        mag = mag.max(v.abs());
        rate = rate.max((v - prev).abs());
        prev = v;
    }
    (mag, rate)
}

/// Checks one command; returns (magnitude used, rate used) as fractions of the limits.
fn check(what: &str, x: &[f64], (max, rate_max): (f64, f64), h: f64) -> (f64, f64) {
    let (mag, step) = peaks(x);
    let tol = 1e-9;
    assert!(
        mag <= max * (1.0 + tol),
        "{what}: |command| reaches {mag:.6e}, limit {max:.6e}"
    );
    assert!(
        step <= rate_max * h * (1.0 + tol) + 1e-12,
        "{what}: the command moves {step:.6e} in one step of {h} s, limit {rate_max:.6e}/s * h = {:.6e}",
        rate_max * h
    );
    (mag / max, step / (rate_max * h))
}

fn check_trace(tr: &Trace, actuation: i32, lim: &Limits, h: f64, what: &str) -> (f64, f64) {
    let zero = |name: &str| {
        let x = tr.ctrl(name);
        assert!(!x.is_empty(), "{what}: {name} not recorded");
        assert!(
            x.iter().all(|v| *v == 0.0),
            "{what}: {name} is not used by this actuation but is not zero"
        );
    };
    if actuation == 1 {
        zero("delta_r_cmd");
        zero("brake_torque_rl_cmd");
        zero("brake_torque_rr_cmd");
        check(
            &format!("{what} delta_f_cmd"),
            tr.ctrl("delta_f_cmd"),
            lim.steer,
            h,
        )
    } else {
        zero("delta_f_cmd");
        let r = check(
            &format!("{what} delta_r_cmd"),
            tr.ctrl("delta_r_cmd"),
            lim.rear,
            h,
        );
        let (rl, rr) = (
            tr.ctrl("brake_torque_rl_cmd"),
            tr.ctrl("brake_torque_rr_cmd"),
        );
        for (side, x) in [("rl", rl), ("rr", rr)] {
            assert!(x.iter().all(|v| *v >= 0.0), "{what}: brake {side} negative");
            check(&format!("{what} brake_torque_{side}_cmd"), x, lim.brake, h);
        }
        assert!(
            rl.iter().zip(rr).all(|(a, b)| *a == 0.0 || *b == 0.0),
            "{what}: both rear brakes on at once"
        );
        let diff: Vec<f64> = rl.iter().zip(rr).map(|(a, b)| a - b).collect();
        let b = check(&format!("{what} brake differential"), &diff, lim.brake, h);
        (r.0.max(b.0), r.1.max(b.1))
    }
}

#[test]
fn commands_within_the_declared_limits_every_step() {
    let lim = Limits::declared();
    for (actuation, h) in [(1, 0.01), (1, 0.02), (2, 0.01)] {
        for controller in [1, 2] {
            let tr = run_case(actuation, controller, &lim, h);
            let what = format!("actuation {actuation} controller {controller} h {h}");
            let (m, r) = check_trace(&tr, actuation, &lim, h, &what);
            eprintln!(
                "{what}: {:.0} % of the magnitude limit, {:.0} % of the rate limit",
                100.0 * m,
                100.0 * r
            );
        }
    }
}

/// With a twentieth of the declared magnitudes and a tenth of the rates both limits bind: the test sees the rate limit reached
/// (within 1 %) and still never exceeded.
#[test]
fn tight_limits_bind_and_hold_every_step() {
    let lim = Limits::declared().scaled(0.05, 0.1);
    for actuation in [1, 2] {
        for controller in [1, 2] {
            let h = 0.01;
            let tr = run_case(actuation, controller, &lim, h);
            let what = format!("tight limits, actuation {actuation} controller {controller}");
            let (m, r) = check_trace(&tr, actuation, &lim, h, &what);
            eprintln!(
                "{what}: {:.0} % of the magnitude limit, {:.0} % of the rate limit",
                100.0 * m,
                100.0 * r
            );
            assert!(
                r >= 0.99,
                "{what}: the rate limit never binds ({:.0} %): a weak test",
                100.0 * r
            );
            assert!(
                m >= 0.99,
                "{what}: the magnitude limit never binds ({:.0} %): a weak test",
                100.0 * m
            );
        }
    }
}
