//! Robustness sweep of the closed loop with the real plant (`fmu_plant::TruckPlant`), in Rust
//! (no FFI, the models through their `fmi2::Model` tables, Jacobi coupling at 0.01 s as the fmpy
//! harness): the scenarios of the closed-loop contract (contract/closed_loop.json, as
//! python/truckroll/scenarios.py reads them) over seeds, speeds, driver pulses and a
//! truck the controller was not tuned for. One line per run: peak |LTR| after the onset, time
//! with a wheel lifted, mean |LTR|, observer errors, S3's lane error at the end.
//!
//! Run: `cargo run --release -p rollover-tools --bin robustness -- [SET ...] [--rows OFF,LQC,MPC]
//! [--set name=value ...]`, SET one of `S1`, `S1speeds`, `S2`, `S2seeds`, `S3`, `S3pulses`, `S3fast`, `S3speeds`, `S3mirror`,
//! `truck` (default: all). `--set` overrides a controller parameter of the default rows (`LQC`,
//! `MPC`); the paper rows (`LQC_paper`, `MPC_paper`) keep the paper's configuration. `--plant
//! name=value` overrides a plant parameter in every run; `--trace DIR` writes each run as CSV.

use fmu_plant::TruckPlant;
use rollover_tools::contract::{contract, scenario as contract_scenario};
use rollover_tools::cosim::{
    communication_step, named, paper_qfilters, run, s3_y_ref, s3_y_ref_fast,
    scenario_plant as contract_plant, Setup, Trace, Value,
};
use std::sync::Mutex;

const KMH: f64 = 1.0 / 3.6;

#[derive(Clone)]
struct Job {
    set: &'static str,
    variant: String,
    scenario: &'static str,
    row: String,
    setup: Setup,
    t_on: f64,
}

/// The controller rows: defaults (with overrides) and the paper's configuration
/// (Tables 2-3, the paper's observer on road-relative sensors, eq. 44's hold, the scenario's
/// Q-filters).
fn row_params(
    row: &str,
    scenario: &str,
    over: &[(&'static str, Value)],
) -> Vec<(&'static str, Value)> {
    let mut c = Vec::new();
    let kind = match row {
        "OFF" => 0,
        r if r.starts_with("LQC") => 1,
        _ => 2,
    };
    c.push(("controller", Value::Int(kind)));
    // the scenario's controller parameters (contract: `scenarios.NAME.controller`, the actuation)
    c.extend(named(&contract_scenario(scenario).controller));
    if row.ends_with("_paper") {
        // the paper's configuration (contract: `paper_controller.params`) and its MPC form
        c.extend(named(&contract().paper_controller.params));
        c.push(("mpc_disturbance", Value::Int(0)));
        // the scenario's Q-filters (contract: `scenarios.NAME.paper_qfilters`; none in S3)
        c.extend(paper_qfilters(scenario, kind));
    } else if kind != 0 {
        c.extend(over.iter().cloned());
    }
    c
}

/// A scenario's plant parameters (sensor noise and disturbances) and onset, from the contract.
fn scenario_plant(scenario: &str) -> (Vec<(&'static str, Value)>, f64) {
    (
        contract_plant(scenario),
        contract_scenario(scenario).t_onset_s,
    )
}

fn push_jobs(
    jobs: &mut Vec<Job>,
    set: &'static str,
    scenario: &'static str,
    variant: String,
    extra: &[(&'static str, Value)],
    rows: &[String],
    over: &[(&'static str, Value)],
) {
    let (mut plant, t_on) = scenario_plant(scenario);
    plant.extend(extra.iter().cloned());
    for row in rows {
        jobs.push(Job {
            set,
            variant: variant.clone(),
            scenario,
            row: row.clone(),
            setup: Setup {
                plant: plant.clone(),
                ctrl: row_params(row, scenario, over),
                h: communication_step(),
                t_end: contract_scenario(scenario).duration_s,
                y_ref: if scenario == "S3" { s3_y_ref } else { |_| 0.0 },
            },
            t_on,
        });
    }
}

struct Figures {
    peak: f64,
    lift_s: f64,
    mean: f64,
    bank_err_deg: f64,
    fw_err: f64,
    y_final_err: f64,
    peak_steer_deg: f64,
}

fn figures(tr: &Trace, t_on: f64, y_ref: fn(f64) -> f64) -> Figures {
    let ltr = tr.plant("LTR");
    let h = if tr.t.len() > 1 {
        tr.t[1] - tr.t[0]
    } else {
        communication_step()
    };
    let on: Vec<usize> = (0..tr.t.len()).filter(|&i| tr.t[i] >= t_on).collect();
    let peak = on.iter().map(|&i| ltr[i].abs()).fold(0.0, f64::max);
    let mean = on.iter().map(|&i| ltr[i].abs()).sum::<f64>() / on.len().max(1) as f64;
    let lift = tr.lift_points() as f64 * h;
    let late: Vec<usize> = on
        .iter()
        .cloned()
        .filter(|&i| tr.t[i] >= t_on + contract().metrics.obs_settle_s)
        .collect();
    let (th, thh) = (tr.plant("bank_angle"), tr.ctrl("bank_angle_est"));
    let bank = late.iter().map(|&i| (thh[i] - th[i]).abs()).sum::<f64>() / late.len().max(1) as f64;
    let (fw, fwh) = (tr.plant("wind_force"), tr.ctrl("wind_force_est"));
    let num: f64 = late.iter().map(|&i| (fwh[i] - fw[i]).abs()).sum();
    let den: f64 = late.iter().map(|&i| fw[i].abs()).sum();
    let y = tr.plant("Y");
    let n = tr.t.len();
    let y_final = if n > 0 {
        (y[n - 1] - y_ref(tr.t[n - 1])).abs()
    } else {
        0.0
    };
    let steer = tr
        .ctrl("delta_f_cmd")
        .iter()
        .chain(tr.ctrl("delta_r_cmd"))
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    Figures {
        peak,
        lift_s: lift,
        mean,
        bank_err_deg: bank.to_degrees(),
        fw_err: if den > 0.0 { num / den } else { 0.0 },
        y_final_err: y_final,
        peak_steer_deg: steer.to_degrees(),
    }
}

/// Does a 15 s S1 run with a step wind of `v_w` from 2 s lift a wheel?
fn lifts(setup: &Setup) -> Result<bool, String> {
    Ok(run::<TruckPlant>(setup)?.lift_points() > 0)
}

/// The critical crosswind study of python/truckroll/crosswind.py (S1's step wind at 2 s, sensor
/// noise, bisection over 0-300 km/h to 1 km/h for the lowest wind that lifts a wheel within
/// 15 s), at 40-90 km/h, every row; two threads.
fn critical(
    rows: &[String],
    over: &[(&'static str, Value)],
    plant_over: &[(&'static str, Value)],
) -> Result<(), String> {
    let mut points = Vec::new();
    for v in [40.0, 50.0, 60.0, 70.0, 80.0, 90.0] {
        for row in rows {
            points.push((v, row.clone()));
        }
    }
    let queue = Mutex::new(points.into_iter().enumerate().collect::<Vec<_>>());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let next = queue.lock().ok().and_then(|mut q| q.pop());
                let Some((k, (v, row))) = next else { break };
                let setup_for = |vw: f64| {
                    let (mut plant, _) = scenario_plant("S1");
                    plant.extend([
                        ("vx0", Value::Real(v * KMH)),
                        ("wind_v0", Value::Real(vw * KMH)),
                    ]);
                    plant.extend(plant_over.iter().cloned());
                    Setup {
                        plant,
                        ctrl: row_params(&row, "S1", over),
                        h: communication_step(),
                        t_end: contract_scenario("S1").duration_s,
                        y_ref: |_| 0.0,
                    }
                };
                let (mut lo, mut hi) = (0.0, 300.0);
                let text = match lifts(&setup_for(hi)) {
                    Ok(false) => "> 300".to_string(),
                    Err(e) => format!("failed: {e}"),
                    Ok(true) => {
                        let mut err = None;
                        while hi - lo > 1.0 {
                            let mid = 0.5 * (lo + hi);
                            match lifts(&setup_for(mid)) {
                                Ok(true) => hi = mid,
                                Ok(false) => lo = mid,
                                Err(e) => {
                                    err = Some(e);
                                    break;
                                }
                            }
                        }
                        match err {
                            Some(e) => format!("failed: {e}"),
                            None => format!("{hi:.0}"),
                        }
                    }
                };
                if let Ok(mut r) = results.lock() {
                    r.push((
                        k,
                        format!("critical vx {v:>3} km/h {row:<10} v_crit {text} km/h"),
                    ));
                }
            });
        }
    });
    let mut r = results.into_inner().map_err(|e| e.to_string())?;
    r.sort_by_key(|(k, _)| *k);
    for (_, l) in r {
        println!("{l}");
    }
    Ok(())
}

fn parse_value(v: &str) -> Option<Value> {
    match v {
        "true" => Some(Value::Bool(true)),
        "false" => Some(Value::Bool(false)),
        _ if v.contains('.') || v.contains('e') => v.parse().ok().map(Value::Real),
        _ => v.parse().ok().map(Value::Int),
    }
}

fn main() -> Result<(), String> {
    let mut sets: Vec<String> = Vec::new();
    let mut rows: Vec<String> = ["OFF", "LQC", "MPC", "LQC_paper", "MPC_paper"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut over: Vec<(&'static str, Value)> = Vec::new();
    let mut plant_over: Vec<(&'static str, Value)> = Vec::new();
    let mut trace_dir: Option<std::path::PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rows" => {
                rows = args
                    .next()
                    .ok_or("--rows needs a list")?
                    .split(',')
                    .map(|s| s.to_string())
                    .collect()
            }
            "--plant" => {
                let kv = args.next().ok_or("--plant needs name=value")?;
                let (k, v) = kv.split_once('=').ok_or("--plant needs name=value")?;
                let v = parse_value(v).ok_or(format!("bad value in {kv}"))?;
                plant_over.push((Box::leak(k.to_string().into_boxed_str()), v));
            }
            "--trace" => {
                trace_dir = Some(args.next().ok_or("--trace needs a directory")?.into());
            }
            "--set" => {
                let kv = args.next().ok_or("--set needs name=value")?;
                let (k, v) = kv.split_once('=').ok_or("--set needs name=value")?;
                let v = parse_value(v).ok_or(format!("bad value in {kv}"))?;
                over.push((Box::leak(k.to_string().into_boxed_str()), v));
            }
            _ => sets.push(a),
        }
    }
    if sets.is_empty() {
        sets = ["S1", "S2", "S3", "S1speeds", "S2seeds", "S3pulses", "truck"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    }
    let mut jobs = Vec::new();
    for set in &sets {
        match set.as_str() {
            "S1" => push_jobs(&mut jobs, "S1", "S1", "-".into(), &[], &rows, &over),
            "S2" => push_jobs(&mut jobs, "S2", "S2", "-".into(), &[], &rows, &over),
            "S3" => push_jobs(&mut jobs, "S3", "S3", "-".into(), &[], &rows, &over),
            "S1speeds" => {
                for v in [40.0, 50.0, 60.0, 70.0, 80.0, 90.0] {
                    push_jobs(
                        &mut jobs,
                        "S1speeds",
                        "S1",
                        format!("vx {v} km/h"),
                        &[("vx0", Value::Real(v * KMH))],
                        &rows,
                        &over,
                    );
                }
            }
            "S2seeds" => {
                for bank_seed in 1..=10 {
                    for noise_seed in [1, 2] {
                        push_jobs(
                            &mut jobs,
                            "S2seeds",
                            "S2",
                            format!("bank {bank_seed} noise {noise_seed}"),
                            &[
                                ("bank_seed", Value::Int(bank_seed)),
                                ("seed", Value::Int(noise_seed)),
                            ],
                            &rows,
                            &over,
                        );
                    }
                }
            }
            "S3pulses" => {
                for d in [0.3, 0.4, 0.5, 0.6, 0.7] {
                    push_jobs(
                        &mut jobs,
                        "S3pulses",
                        "S3",
                        format!("pulse {d} s"),
                        &[("driver_duration", Value::Real(d))],
                        &rows,
                        &over,
                    );
                }
            }
            "S3speeds" => {
                // S3 and the 3 s lane change at 40-75 km/h, driver pulses of 0.3-0.7 s
                for v in [40.0, 50.0, 65.0, 75.0] {
                    for d in [0.3, 0.5, 0.7] {
                        for fast in [false, true] {
                            let n = jobs.len();
                            let lane = if fast { "3 s" } else { "5 s" };
                            push_jobs(
                                &mut jobs,
                                "S3speeds",
                                "S3",
                                format!("{v} km/h pulse {d} s lc {lane}"),
                                &[
                                    ("vx0", Value::Real(v * KMH)),
                                    ("driver_duration", Value::Real(d)),
                                ],
                                &rows,
                                &over,
                            );
                            if fast {
                                for j in jobs.iter_mut().skip(n) {
                                    j.setup.y_ref = s3_y_ref_fast;
                                }
                            }
                        }
                    }
                }
            }
            "S3mirror" => {
                // the lane change and the driver's pulse to the other side (-y): with the bank's
                // load transfer instead of against it
                for (lane, fast) in [("5 s", false), ("3 s", true)] {
                    for pulse in [-10.0f64, 10.0] {
                        let n = jobs.len();
                        push_jobs(
                            &mut jobs,
                            "S3mirror",
                            "S3",
                            format!("-10 m in {lane}, pulse {pulse:+} deg"),
                            &[("driver_peak", Value::Real(pulse.to_radians()))],
                            &rows,
                            &over,
                        );
                        for j in jobs.iter_mut().skip(n) {
                            j.setup.y_ref = if fast {
                                |t| -s3_y_ref_fast(t)
                            } else {
                                |t| -s3_y_ref(t)
                            };
                        }
                    }
                }
            }
            "S3fast" => {
                let n = jobs.len();
                push_jobs(
                    &mut jobs,
                    "S3fast",
                    "S3",
                    "lane change in 3 s".into(),
                    &[],
                    &rows,
                    &over,
                );
                for j in jobs.iter_mut().skip(n) {
                    j.setup.y_ref = s3_y_ref_fast;
                }
            }
            "truck" => {
                // plant mass +20 %, CG height +10 %, cornering stiffness -15 %; controller unchanged
                let p = fmu_plant::params::Params::DEFAULT;
                let other = [
                    ("m_s", Value::Real(p.m_s * 1.2)),
                    ("h", Value::Real(p.h * 1.1)),
                    ("C_f", Value::Real(p.c_f * 0.85)),
                    ("C_r", Value::Real(p.c_r * 0.85)),
                ];
                for sc in ["S1", "S2"] {
                    push_jobs(
                        &mut jobs,
                        "truck",
                        sc,
                        "m_s+20% h+10% C-15%".into(),
                        &other,
                        &rows,
                        &over,
                    );
                }
            }
            "critical" => {}
            s => return Err(format!("unknown set {s}")),
        }
    }
    for j in jobs.iter_mut() {
        j.setup.plant.extend(plant_over.iter().cloned());
    }
    if sets.iter().any(|s| s == "critical") {
        critical(&rows, &over, &plant_over)?;
    }
    jobs.retain(|j| j.set != "critical");
    let queue = Mutex::new(jobs.into_iter().enumerate().collect::<Vec<_>>());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let next = queue.lock().ok().and_then(|mut q| q.pop());
                let Some((k, job)) = next else { break };
                let line = match run::<TruckPlant>(&job.setup) {
                    Ok(tr) => {
                        if let Some(d) = &trace_dir {
                            let name = format!("{}_{}_{}.csv", job.set, k, job.row);
                            if let Err(e) = write_trace(&d.join(name), &tr, job.setup.y_ref) {
                                eprintln!("trace: {e}");
                            }
                        }
                        let f = figures(&tr, job.t_on, job.setup.y_ref);
                        format!(
                            "{:<8} {:<4} {:<22} {:<10} peak {:6.3} lift {:5.2} mean {:6.4} \
                             bank_err {:6.2} Fw_err {:6.3} y_end_err {:6.2} steer {:5.1}",
                            job.set,
                            job.scenario,
                            job.variant,
                            job.row,
                            f.peak,
                            f.lift_s,
                            f.mean,
                            f.bank_err_deg,
                            f.fw_err,
                            f.y_final_err,
                            f.peak_steer_deg
                        )
                    }
                    Err(e) => format!(
                        "{:<8} {:<4} {:<22} {:<10} FAILED {e}",
                        job.set, job.scenario, job.variant, job.row
                    ),
                };
                if let Ok(mut r) = results.lock() {
                    r.push((k, line));
                }
            });
        }
    });
    let mut r = results.into_inner().map_err(|e| e.to_string())?;
    r.sort_by_key(|(k, _)| *k);
    for (_, l) in r {
        println!("{l}");
    }
    Ok(())
}

/// One run's trace as CSV (time, the recorded plant and controller outputs, Y_ref), for `--trace`.
fn write_trace(path: &std::path::Path, tr: &Trace, y_ref: fn(f64) -> f64) -> Result<(), String> {
    use std::fmt::Write as _;
    let mut out = String::from("time");
    for (n, _) in tr.plant.iter().chain(tr.ctrl.iter()) {
        let _ = write!(out, ",{n}");
    }
    out.push_str(",Y_ref\n");
    for (i, t) in tr.t.iter().enumerate() {
        let _ = write!(out, "{t}");
        for (_, v) in tr.plant.iter().chain(tr.ctrl.iter()) {
            let _ = write!(out, ",{}", v.get(i).copied().unwrap_or(f64::NAN));
        }
        let _ = writeln!(out, ",{}", y_ref(*t));
    }
    std::fs::write(path, out).map_err(|e| format!("{}: {e}", path.display()))
}
