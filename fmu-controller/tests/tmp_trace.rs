use fmu_controller::cosim::{metrics, run, Setup, Value};
use fmu_plant::TruckPlant;
#[test]
fn sweep() {
    let cases: Vec<(&str, i32, Vec<(&'static str, Value)>)> = vec![
        ("mpc du0.1", 2, vec![]),
        ("mpc du1", 2, vec![("mpc_weight_du", Value::Real(1.0))]),
        ("mpc du10", 2, vec![("mpc_weight_du", Value::Real(10.0))]),
        (
            "mpc rate10",
            2,
            vec![("steer_rate_max", Value::Real(10f64.to_radians()))],
        ),
        (
            "mpc paper du1",
            2,
            vec![
                ("mpc_weight_du", Value::Real(1.0)),
                ("mpc_disturbance", Value::Int(0)),
            ],
        ),
        ("lqc g1.5", 1, vec![("qf_wind_gain", Value::Real(1.5))]),
        ("lqc g1.0", 1, vec![("qf_wind_gain", Value::Real(1.0))]),
        ("lqc nodrc", 1, vec![("drc", Value::Bool(false))]),
    ];
    for (name, c, extra) in cases {
        let mut ctrl = vec![("controller", Value::Int(c))];
        ctrl.extend(extra);
        let s = Setup {
            plant: vec![
                ("wind_profile", Value::Int(1)),
                ("wind_t0", Value::Real(2.0)),
                ("wind_v0", Value::Real(220.0 / 3.6)),
            ],
            ctrl,
            h: 0.01,
            t_end: 15.0,
            y_ref: |_| 0.0,
        };
        let tr = run::<TruckPlant>(&s).unwrap();
        let m = metrics(&tr, 2.0);
        eprintln!(
            "{name}: peak {:.3} mean {:.4} settle {:?} over {:.3} final {:.4} steer {:.1}",
            m.peak_abs_ltr,
            m.mean_abs_ltr,
            m.settling_s,
            m.overshoot,
            m.final_ltr,
            m.peak_abs_steer_deg
        );
    }
}
