//! FMU-state replay (Clone and serde, as fmi2GetFMUstate / fmi2SerializeFMUstate use them) and
//! communication step sizes that do not divide Ts, in closed loop with the real plant.

use fmi2::Model;
use fmu_controller::RolloverController;
use fmu_plant::TruckPlant;
use rollover_tools::cosim::{metrics, run, s1_disturbances, Coupled, Setup, Value};

fn s1(controller: i32, h: f64) -> Setup {
    let mut plant = s1_disturbances();
    plant.extend([
        // the paper's noise (sec. 3.5) read in degrees; read in rad (3.5e-5 rad^2 s, 3.4 deg
        // per sample) the safety monitor rightly takes the roll sensors for broken
        (
            "noise_power_roll_rate",
            Value::Real(3.5e-5 * (1f64.to_radians()).powi(2)),
        ),
        (
            "noise_power_roll_angle",
            Value::Real(3.5e-5 * (1f64.to_radians()).powi(2)),
        ),
    ]);
    Setup {
        plant,
        ctrl: vec![("controller", Value::Int(controller))],
        h,
        t_end: 6.0,
        y_ref: |_| 0.0,
    }
}

/// Every controller output except the wall-clock solve time, as bits.
fn outputs(c: &RolloverController) -> Vec<u64> {
    let md = RolloverController::model_description();
    let mut v = Vec::new();
    for var in md
        .variables
        .iter()
        .filter(|v| v.causality == model_description::Causality::Output)
    {
        if var.name == "solve_time" {
            continue;
        }
        if let Some(x) = c.get_real(var.value_reference) {
            v.push(x.to_bits());
        } else if let Some(i) = c.get_integer(var.value_reference) {
            v.push(i as u64);
        }
    }
    v
}

#[test]
fn saved_state_replays_bit_for_bit() {
    for controller in [1, 2] {
        let mut c = Coupled::<TruckPlant>::new(&s1(controller, 0.01)).unwrap();
        for _ in 0..250 {
            c.step().unwrap();
        }
        let plant_saved = c.plant.clone();
        let ctrl_cloned = c.ctrl.clone();
        let ctrl_bytes = postcard::to_allocvec(&c.ctrl).unwrap();
        let t_saved = c.t;
        let mut first = Vec::new();
        for _ in 0..150 {
            c.step().unwrap();
            first.push(outputs(&c.ctrl));
        }
        for restored in [
            ctrl_cloned,
            postcard::from_bytes::<RolloverController>(&ctrl_bytes).unwrap(),
        ] {
            c.plant = plant_saved.clone();
            c.ctrl = restored;
            c.t = t_saved;
            for (k, want) in first.iter().enumerate() {
                c.step().unwrap();
                assert_eq!(
                    &outputs(&c.ctrl),
                    want,
                    "controller {controller}: step {k} after restore differs"
                );
            }
        }
    }
}

/// h = 0.007 s does not divide Ts = 0.05 s: the controller runs at the first communication point
/// after each sample instant and the closed loop still holds |LTR| < 1 (and the same step as
/// h = 0.01 s gives a similar peak).
#[test]
fn step_that_does_not_divide_ts_works() {
    let a = metrics(&run::<TruckPlant>(&s1(2, 0.007)).unwrap(), 2.0);
    let b = metrics(&run::<TruckPlant>(&s1(2, 0.01)).unwrap(), 2.0);
    eprintln!(
        "h 0.007: peak {:.3}; h 0.01: peak {:.3}",
        a.peak_abs_ltr, b.peak_abs_ltr
    );
    assert!(a.peak_abs_ltr < 1.0 && b.peak_abs_ltr < 1.0);
    assert!((a.peak_abs_ltr - b.peak_abs_ltr).abs() < 0.15);
}

/// Communication steps longer than Ts (0.3 s, 1.1 s, 5 s) are taken as sub-steps of at most Ts
/// with the measurements held, instead of failing in the observer's pole placement (which is
/// ill-conditioned for a 1 s discretization step). Oracle: from the same saved controller state
/// (2.5 s into S1, the wind blowing, so the observer and the MPC are busy) and the same held
/// inputs, one `do_step(t, h)` gives exactly the outputs of n = ceil(h / Ts) steps of h / n; and
/// a closed loop with long steps keeps running with finite outputs. (With the safety monitor off:
/// it runs once per communication step, and n steps of h / n with the inputs held are n samples of
/// sensors that do not move, which it rightly reads as stuck.)
#[test]
fn steps_longer_than_ts_work() {
    let md = RolloverController::model_description();
    let ts_vr = md.by_name("Ts").unwrap().value_reference;
    for controller in [1, 2] {
        let mut setup = s1(controller, 0.01);
        setup.ctrl.push(("monitor", Value::Bool(false)));
        let mut c = Coupled::<TruckPlant>::new(&setup).unwrap();
        for _ in 0..250 {
            c.step().unwrap();
        }
        let ts = c.ctrl.get_real(ts_vr).unwrap();
        let saved = c.ctrl.clone();
        for h in [0.3, 1.1, 5.0] {
            let mut long = saved.clone();
            long.do_step(c.t, h, &mut c.log)
                .unwrap_or_else(|e| panic!("h = {h}: {e}"));
            let n = (h / ts).ceil();
            let sub = h / n;
            let mut short = saved.clone();
            for k in 0..n as u64 {
                short
                    .do_step(c.t + k as f64 * sub, sub, &mut c.log)
                    .unwrap_or_else(|e| panic!("h = {sub}: {e}"));
            }
            assert_eq!(
                outputs(&long),
                outputs(&short),
                "controller {controller}: one step of {h} s differs from {n} steps of {sub} s"
            );
            assert_ne!(
                outputs(&long),
                outputs(&saved),
                "controller {controller}: a step of {h} s changed nothing (weak test)"
            );
        }
    }
    for h in [0.3, 1.1, 5.0] {
        let r = run::<TruckPlant>(&Setup {
            t_end: 20.0,
            ..s1(2, h)
        })
        .unwrap_or_else(|e| panic!("h = {h}: {e}"));
        let m = metrics(&r, 2.0);
        eprintln!("h {h}: peak |LTR| {:.3}", m.peak_abs_ltr);
        assert!(m.peak_abs_ltr.is_finite());
    }
}

/// Tiny communication steps (1e-9 to 1e-15 s, legal in FMI 2.0) are taken: below
/// `observer::KALMAN_MIN_STEP` the Kalman observer only propagates (its DARE there rounds to
/// an unstable closed loop, so fmi2DoStep failed from 1e-10 s on, and nalgebra's eigenvalue
/// iteration on that near-identity matrix took 12 s for 1e-12 s). Then normal steps go on, with
/// finite outputs, 2.5 s into S1 with the wind blowing.
#[test]
fn tiny_steps_propagate_and_the_loop_goes_on() {
    let setup = s1(2, 0.01);
    let mut c = Coupled::<TruckPlant>::new(&setup).unwrap();
    for _ in 0..250 {
        c.step().unwrap();
    }
    let md = RolloverController::model_description();
    let vr = |n: &str| {
        md.variables
            .iter()
            .find(|v| v.name == n)
            .map(|v| v.value_reference)
            .unwrap()
    };
    let mut log = rollover_tools::cosim::VecLogger::default();
    let mut t = c.t;
    for h in [1e-9, 1e-10, 1e-11, 1e-12, 1e-15] {
        c.ctrl.do_step(t, h, &mut log).unwrap();
        t += h;
    }
    for _ in 0..100 {
        c.ctrl.do_step(t, 0.01, &mut log).unwrap();
        t += 0.01;
    }
    for n in ["delta_f_cmd", "wind_force_est", "LTR_est"] {
        let v = c.ctrl.get_real(vr(n)).unwrap();
        assert!(v.is_finite(), "{n} = {v}");
    }
}
