use fmu_controller::cosim::{run, Setup, Value};
use fmu_plant::TruckPlant;
#[test]
fn s2() {
    let cases: Vec<(&str, i32, Vec<(&'static str, Value)>)> = vec![
        ("off", 0, vec![]),
        (
            "lqc",
            1,
            vec![
                ("qf_wind_gain", Value::Real(1.2)),
                ("qf_bank_gain", Value::Real(1.1)),
                ("qf_pb_gain", Value::Real(1.1)),
            ],
        ),
        ("mpc of", 2, vec![]),
        (
            "mpc paper",
            2,
            vec![
                ("mpc_disturbance", Value::Int(0)),
                ("qf_wind_gain", Value::Real(1.1)),
                ("qf_bank_gain", Value::Real(1.0)),
                ("qf_pb_gain", Value::Real(1.0)),
            ],
        ),
    ];
    for (name, c, extra) in cases {
        let mut ctrl = vec![("controller", Value::Int(c))];
        ctrl.extend(extra);
        let s = Setup {
            plant: vec![
                ("wind_profile", Value::Int(2)),
                ("wind_t0", Value::Real(0.0)),
                ("wind_v0", Value::Real(165.0 / 3.6)),
                ("wind_amp", Value::Real(55.0 / 3.6)),
                ("wind_freq", Value::Real(0.25)),
                ("bank_profile", Value::Int(2)),
                ("bank_mean", Value::Real(2f64.to_radians())),
                ("bank_std", Value::Real(2f64.sqrt().to_radians())),
                ("bank_rate", Value::Real(2.0)),
            ],
            ctrl,
            h: 0.01,
            t_end: 15.0,
            y_ref: |_| 0.0,
        };
        let tr = run::<TruckPlant>(&s).unwrap();
        let l = tr.plant("LTR");
        let mean = l.iter().map(|x| x.abs()).sum::<f64>() / l.len() as f64;
        let pk = l.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let th: f64 = tr
            .plant("bank_angle")
            .iter()
            .zip(tr.ctrl("bank_angle_est"))
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / l.len() as f64;
        eprintln!(
            "S2 {name}: mean|LTR| {mean:.4} peak {pk:.3} mean bank err {:.3} deg steer max {:.1}",
            th.to_degrees(),
            tr.ctrl("delta_f_cmd")
                .iter()
                .fold(0.0f64, |a, b| a.max(b.abs()))
                .to_degrees()
        );
    }
}
