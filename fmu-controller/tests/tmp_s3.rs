use fmu_controller::cosim::{run, Setup, Value};
use fmu_plant::TruckPlant;
fn yref(t: f64) -> f64 {
    if t < 0.5 {
        0.0
    } else if t > 3.5 {
        10.0
    } else {
        5.0 * (1.0 - (std::f64::consts::PI * (t - 0.5) / 3.0).cos())
    }
}
#[test]
fn s3() {
    for (name, c, extra) in [
        ("off", 0, vec![]),
        ("mpc", 2, vec![]),
        ("mpc paper", 2, vec![("mpc_disturbance", Value::Int(0))]),
    ] {
        let mut ctrl = vec![("controller", Value::Int(c)), ("actuation", Value::Int(2))];
        ctrl.extend(extra);
        let s = Setup {
            plant: vec![
                ("wind_profile", Value::Int(1)),
                ("wind_t0", Value::Real(0.0)),
                ("wind_v0", Value::Real(10.0)),
                ("bank_profile", Value::Int(1)),
                ("bank_t0", Value::Real(0.0)),
                ("bank_mean", Value::Real(10f64.to_radians())),
                ("driver_profile", Value::Int(1)),
                ("driver_t0", Value::Real(2.0)),
                ("driver_peak", Value::Real(10f64.to_radians())),
            ],
            ctrl,
            h: 0.01,
            t_end: 15.0,
            y_ref: yref,
        };
        let tr = run::<TruckPlant>(&s).unwrap();
        eprintln!("== {name}");
        let mut e2 = 0.0;
        let mut pk: f64 = 0.0;
        for i in 0..tr.t.len() {
            e2 += (tr.plant("Y")[i] - yref(tr.t[i])).powi(2);
            pk = pk.max(tr.plant("LTR")[i].abs());
            if i % 50 != 49 {
                continue;
            }
            eprintln!("t {:.2} Y {:+.2} ref {:.2} LTR {:+.3} dr {:+.2} Tl {:.0} Tr {:.0} psi {:+.1} r {:+.2} th_est {:+.2} Fwh {:.0} st {}",
                tr.t[i], tr.plant("Y")[i], yref(tr.t[i]), tr.plant("LTR")[i], tr.ctrl("delta_r_cmd")[i].to_degrees(), tr.ctrl("brake_torque_rl_cmd")[i], tr.ctrl("brake_torque_rr_cmd")[i],
                tr.plant("heading")[i].to_degrees(), tr.plant("yaw_rate")[i].to_degrees(), tr.ctrl("bank_angle_est")[i].to_degrees(), tr.ctrl("wind_force_est")[i], tr.solver_status[i]);
        }
        eprintln!(
            "{name}: rms Y err {:.3} peak LTR {:.3}",
            (e2 / tr.t.len() as f64).sqrt(),
            pk
        );
    }
}
