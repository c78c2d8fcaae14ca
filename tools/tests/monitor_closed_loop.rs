//! The monitor riding along (passively: it does not touch the command) on the real closed
//! loop, the nonlinear TruckPlant with the controller's default sensors, in S1, S2 and S3
//! with the paper's sensor noise, LQC and MPC: no alarm, and the healthy peaks of every
//! residual and of the observer's innovations (computed from the observer's prediction as
//! y - C z - D u_y, u_y the plant's actual steer and brakes) against their thresholds.

use fmi2::Model;
use fmu_controller::monitor::{Monitor, MonitorInput, MonitorSettings};
use fmu_controller::RolloverController;
use fmu_plant::TruckPlant;
use nalgebra::DVector;
use rollover_tools::cosim::{
    paper_sensor_noise, plant_to_ctrl_for, s1_disturbances, s2_disturbances, s3_disturbances,
    s3_y_ref, Coupled, Setup, Value,
};

fn zero(_: f64) -> f64 {
    0.0
}

fn setup(scenario: &str, controller: i32) -> Setup {
    let mut plant = paper_sensor_noise();
    let mut ctrl = vec![("controller", Value::Int(controller))];
    let mut y_ref: fn(f64) -> f64 = zero;
    match scenario {
        "S1" => plant.extend(s1_disturbances()),
        "S2" => plant.extend(s2_disturbances(1)),
        _ => {
            plant.extend(s3_disturbances());
            ctrl.push(("actuation", Value::Int(2)));
            y_ref = s3_y_ref;
        }
    }
    Setup {
        plant,
        ctrl,
        h: 0.01,
        t_end: 15.0,
        y_ref,
    }
}

fn vr_of<M: Model>(name: &str) -> u32 {
    M::model_description()
        .by_name(name)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// Peaks (over the run) of |residual| / threshold, and the events.
fn ride_along(scenario: &str, controller: i32) -> ([f64; 10], Vec<String>) {
    let mut s = setup(scenario, controller);
    let mut c = match Coupled::<TruckPlant>::new(&s) {
        Ok(c) => c,
        // the Kalman observer in progress on the branch may fail its design; the monitor's
        // test then runs on the pole-placement observer
        Err(e)
            if RolloverController::model_description()
                .by_name("obs_gain")
                .is_some() =>
        {
            eprintln!("{scenario}: default controller failed ({e}); obs_gain 0");
            s.ctrl.push(("obs_gain", Value::Int(0)));
            Coupled::<TruckPlant>::new(&s).unwrap()
        }
        Err(e) => panic!("{e}"),
    };
    let map = plant_to_ctrl_for(&s.ctrl);
    let src = |ctrl_name: &str| {
        let (p, _) = map.iter().find(|(_, b)| *b == ctrl_name).unwrap();
        vr_of::<TruckPlant>(p)
    };
    let meas = [
        src("roll_rate_meas"),
        src("roll_angle_meas"),
        src("yaw_rate_meas"),
        src("lateral_acceleration_meas"),
        src("vx"),
        src("delta_f_driver"),
    ];
    let u_act = [
        vr_of::<TruckPlant>("delta_f_actual"),
        vr_of::<TruckPlant>("delta_r_actual"),
        vr_of::<TruckPlant>("brake_torque_rl"),
        vr_of::<TruckPlant>("brake_torque_rr"),
    ];
    let cmd = [
        vr_of::<RolloverController>("delta_f_cmd"),
        vr_of::<RolloverController>("delta_r_cmd"),
    ];
    let st = MonitorSettings::default();
    let mut mon = Monitor::new(st);
    let mut peak = [0.0f64; 10];
    let mut events = vec![];
    let n = (s.t_end / s.h).round() as usize;
    for _ in 0..n {
        let g = |vr: u32| c.plant.get_real(vr).unwrap();
        let y: Vec<f64> = meas.iter().map(|v| g(*v)).collect();
        let u = DVector::from_iterator(4, u_act.iter().map(|v| g(*v)));
        let innov = c.ctrl.controller().map(|k| {
            let d = &k.observer().design;
            let yv = DVector::from_column_slice(&y[0..4]);
            let nu = yv - &d.c * k.observer().z() - &d.d * &u;
            [nu[0], nu[1], nu[2], nu[3]]
        });
        let steer_cmd = [
            c.ctrl.get_real(cmd[0]).unwrap(),
            c.ctrl.get_real(cmd[1]).unwrap(),
        ];
        let out = mon.step(
            s.h,
            &MonitorInput {
                roll_rate: y[0],
                roll_angle: y[1],
                yaw_rate: y[2],
                lat_acc: y[3],
                vx: y[4],
                steer_cmd,
                driver_steer: y[5],
                innovations: innov,
                expected_yaw_rate: None,
            },
        );
        for e in out.events.iter() {
            events.push(format!("{:.2} s: {e}", c.t));
        }
        let d = mon.diagnostics();
        peak[0] = peak[0].max(d.yaw_lat_residual.abs() / st.yaw_lat_threshold);
        peak[1] = peak[1].max(d.roll_residual.abs() / st.roll_threshold);
        for i in 0..4 {
            peak[2 + i] = peak[2 + i].max(d.noise_std[i] / st.noise_std_max[i]);
            peak[6 + i] = peak[6 + i].max(d.innovation[i] / st.innov_threshold);
        }
        c.step().unwrap();
    }
    (peak, events)
}

#[test]
fn monitor_closed_loop_s1_s2_s3_no_false_alarm() {
    eprintln!(
        "{:8} {:>7} {:>7} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "run", "yawlat", "roll", "nz_p", "nz_phi", "nz_r", "nz_a", "in_p", "in_phi", "in_r", "in_a"
    );
    let mut bad = vec![];
    for sc in ["S1", "S2", "S3"] {
        for (name, k) in [("LQC", 1), ("MPC", 2)] {
            let (peak, ev) = ride_along(sc, k);
            eprint!("{:8}", format!("{sc} {name}"));
            for p in peak {
                eprint!(" {p:>6.3}");
            }
            eprintln!("   (healthy peak / threshold)");
            for e in &ev {
                eprintln!("    {e}");
            }
            if ev.iter().any(|e| e.contains("fault")) {
                bad.push(format!("{sc} {name}: {ev:?}"));
            }
        }
    }
    assert!(bad.is_empty(), "false alarms: {bad:#?}");
}
