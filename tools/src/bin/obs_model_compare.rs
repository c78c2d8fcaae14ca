//! Closed-loop comparison of the observer models (`obs_model` 0 and 1) with the real plant in
//! S1, S2 and S3 (the scenarios of python/truckroll/scenarios.py, sensor noise of paper sec. 3.5 in
//! SI). Prints peak / mean |LTR| after the disturbance onset, LTR settling time and the mean
//! |bank estimate error| and relative wind-force error after onset + 3 s.
//! Run: cargo run --release -p rollover-tools --bin obs_model_compare [-- S2]

use fmu_plant::TruckPlant;
use rollover_tools::contract::contract;
use rollover_tools::cosim::{
    metrics_with, paper_sensor_noise, run, s2_disturbances, s2_qfilters, s3_y_ref, Setup, Value,
};

const KMH: f64 = 1.0 / 3.6;

/// S2's bank seed: 7 (python/truckroll/scenarios.py) unless BANK_SEED says otherwise.
fn bank_seed() -> i32 {
    std::env::var("BANK_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(7)
}

/// Scenario setup: (plant parameters, controller extras, t_on, y_ref).
fn scenario(name: &str, controller: i32) -> (Setup, f64) {
    let deg = 1f64.to_radians();
    let mut plant = paper_sensor_noise();
    let mut ctrl = vec![("controller", Value::Int(controller))];
    let mut y_ref: fn(f64) -> f64 = |_| 0.0;
    let t_on = match name {
        "S1" => {
            plant.extend([
                ("wind_profile", Value::Int(1)),
                ("wind_t0", Value::Real(2.0)),
                ("wind_v0", Value::Real(220.0 * KMH)),
            ]);
            let g = if controller == 1 { 1.5 } else { 1.1 };
            ctrl.extend([
                ("qf_wind_gain", Value::Real(g)),
                ("qf_wind_tau", Value::Real(0.02)),
            ]);
            2.0
        }
        "S2bank" => {
            // diagnostic: the S2 bank alone, no wind, no sensor noise
            plant.clear();
            plant.extend([
                ("bank_profile", Value::Int(2)),
                ("bank_t0", Value::Real(2.0)),
                ("bank_mean", Value::Real(2.0 * deg)),
                ("bank_std", Value::Real(2f64.sqrt() * deg)),
                ("bank_rate", Value::Real(2.0)),
                ("bank_seed", Value::Int(7)),
            ]);
            2.0
        }
        "S2" => {
            plant.extend(s2_disturbances(bank_seed()));
            ctrl.extend(s2_qfilters(controller));
            2.0
        }
        _ => {
            plant.extend([
                ("wind_profile", Value::Int(1)),
                ("wind_t0", Value::Real(0.0)),
                ("wind_v0", Value::Real(36.0 * KMH)),
                ("bank_profile", Value::Int(1)),
                ("bank_t0", Value::Real(0.0)),
                ("bank_mean", Value::Real(10.0 * deg)),
                ("driver_profile", Value::Int(1)),
                ("driver_t0", Value::Real(2.0)),
                ("driver_peak", Value::Real(10.0 * deg)),
                ("driver_duration", Value::Real(1.0)),
            ]);
            ctrl.push(("actuation", Value::Int(2)));
            y_ref = s3_y_ref;
            0.0
        }
    };
    (
        Setup {
            plant,
            ctrl,
            h: 0.01,
            t_end: 15.0,
            y_ref,
        },
        t_on,
    )
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scen: Vec<&str> = if args.is_empty() {
        vec!["S1", "S2", "S3"]
    } else {
        args.iter().map(|s| s.as_str()).collect()
    };
    for sc in scen {
        for (c, cname) in [(0, "OFF"), (1, "LQC"), (2, "MPC")] {
            for om in [0, 1, 2] {
                let (mut setup, t_on) = scenario(sc, c);
                setup.ctrl.push(("obs_model", Value::Int(om)));
                // optional override of the absolute-roll model's extras: OBS_EXTRA=tau,pole_rate,pole_accel
                if let Ok(v) = std::env::var("OBS_EXTRA") {
                    let x: Vec<f64> = v.split(',').filter_map(|s| s.parse().ok()).collect();
                    if x.len() == 3 {
                        setup.ctrl.push(("obs_bank_rate_tau", Value::Real(x[0])));
                        setup.ctrl.push(("obs_pole_bank_rate", Value::Real(x[1])));
                        setup.ctrl.push(("obs_pole_bank_accel", Value::Real(x[2])));
                    }
                }
                let tr = run::<TruckPlant>(&setup)?;
                let push = if sc == "S3" { None } else { Some(-1.0) };
                let m = metrics_with(&tr, t_on, push);
                let (th, thh) = (tr.plant("bank_angle"), tr.ctrl("bank_angle_est"));
                let idx: Vec<usize> = (0..tr.t.len())
                    .filter(|&i| tr.t[i] >= t_on + contract().metrics.obs_settle_s)
                    .collect();
                let bank_err = idx.iter().map(|&i| (thh[i] - th[i]).abs()).sum::<f64>()
                    / idx.len().max(1) as f64;
                if let Ok(win) = std::env::var("TRACE") {
                    let w: Vec<f64> = win.split(',').filter_map(|s| s.parse().ok()).collect();
                    let (t0, t1) = if w.len() == 2 {
                        (w[0], w[1])
                    } else {
                        (4.0, 6.0)
                    };
                    let (fw, fwh) = (tr.plant("wind_force"), tr.ctrl("wind_force_est"));
                    let (phi, a_y) = (tr.plant("roll_angle"), tr.plant("lateral_acceleration"));
                    // P_b by central differences of the recorded bank angle
                    let hh = setup.h;
                    let pb: Vec<f64> = (0..th.len())
                        .map(|i| {
                            if i == 0 || i + 1 >= th.len() {
                                0.0
                            } else {
                                (th[i + 1] - 2.0 * th[i] + th[i - 1]) / (hh * hh)
                            }
                        })
                        .collect();
                    let pbh = tr.ctrl("bank_accel_est");
                    for i in (0..tr.t.len())
                        .step_by(10)
                        .filter(|&i| tr.t[i] > t0 && tr.t[i] < t1)
                    {
                        println!(
                            "  t {:.2} theta {:.3} est {:.3} phi_rel {:.3} deg, a_y {:.3}, P_b {:.3} est {:.3}, F_w {:.0} est {:.0}",
                            tr.t[i], th[i].to_degrees(), thh[i].to_degrees(), phi[i].to_degrees(), a_y[i], pb[i], pbh[i], fw[i], fwh[i]
                        );
                    }
                }
                let y_err = if sc == "S3" {
                    let y = tr.plant("Y");
                    let rms = (0..tr.t.len())
                        .map(|i| (y[i] - (setup.y_ref)(tr.t[i])).powi(2))
                        .sum::<f64>()
                        / tr.t.len() as f64;
                    format!(", rms Y err {:.3} m", rms.sqrt())
                } else {
                    String::new()
                };
                println!(
                    "{sc} {cname} obs_model {om}: peak|LTR| {:.3}, mean|LTR| {:.4}, settling {:.2} s, \
                     mean|bank err| {:.2} deg, F_w rel err {:.3}, peak steer {:.2} deg{y_err}",
                    m.peak_abs_ltr,
                    m.mean_abs_ltr,
                    m.settling_s,
                    bank_err.to_degrees(),
                    m.wind_force_rel_err,
                    m.peak_abs_steer_deg
                );
            }
        }
    }
    Ok(())
}
