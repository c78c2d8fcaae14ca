//! The controller's do_step wall time over a 15 s S1 closed loop with the real plant
//! (`fmu_plant::TruckPlant`, 0.01 s communication step), for MPC (offset-free and paper form)
//! and LQC: median, p99 and max over all steps, split into the steps where the controller
//! sampled (every Ts = 0.05 s: observer + Q-filters + LQC/MPC) and the others (observer +
//! Q-filters only), with the MPC's own solve time for comparison; with and without the safety
//! monitor (its cost per step is the difference of the observer-only steps).
//! Run: cargo run --release -p rollover-tools --bin bench_controller

use fmu_plant::TruckPlant;
use rollover_tools::contract::scenario;
use rollover_tools::cosim::{communication_step, run, s1_disturbances, Coupled, Setup, Value};
use std::time::Instant;

fn pct(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let k = ((v.len() - 1) as f64 * p).round() as usize;
    v[k]
}

fn line(name: &str, v: &[f64]) {
    let mut v: Vec<f64> = v.iter().map(|x| x * 1e6).collect();
    println!(
        "  {name:<28} n {:>5}  median {:>8.1} us  p99 {:>8.1} us  max {:>8.1} us",
        v.len(),
        pct(&mut v, 0.5),
        pct(&mut v, 0.99),
        pct(&mut v, 1.0)
    );
}

fn main() -> Result<(), String> {
    let cases: [(&str, Vec<(&'static str, Value)>); 5] = [
        ("MPC offset-free", vec![("controller", Value::Int(2))]),
        (
            "MPC offset-free, monitor off",
            vec![
                ("controller", Value::Int(2)),
                ("monitor", Value::Bool(false)),
            ],
        ),
        (
            "MPC paper form",
            vec![
                ("controller", Value::Int(2)),
                ("mpc_disturbance", Value::Int(0)),
            ],
        ),
        (
            "LQC + DRC",
            vec![
                ("controller", Value::Int(1)),
                ("qf_wind_gain", Value::Real(1.5)),
            ],
        ),
        (
            "LQC + DRC, monitor off",
            vec![
                ("controller", Value::Int(1)),
                ("qf_wind_gain", Value::Real(1.5)),
                ("monitor", Value::Bool(false)),
            ],
        ),
    ];
    println!("controller do_step wall time, S1 (220 km/h step wind at 2 s), 15 s, h = 0.01 s");
    for (name, ctrl) in cases {
        let setup = Setup {
            plant: s1_disturbances(),
            ctrl,
            h: communication_step(),
            t_end: scenario("S1").duration_s,
            y_ref: |_| 0.0,
        };
        // one warm-up run (page faults, CPU frequency), then the measured one
        run::<TruckPlant>(&setup)?;
        let tr = run::<TruckPlant>(&setup)?;
        let n = tr.t.len();
        // the controller samples at the first step (t0) and at every step ending on k Ts
        let is_sample = |k: usize| k == 0 || (k + 1).is_multiple_of(5);
        let sample: Vec<f64> = (0..n)
            .filter(|&k| is_sample(k))
            .map(|k| tr.ctrl_step_s[k])
            .collect();
        let other: Vec<f64> = (0..n)
            .filter(|&k| !is_sample(k))
            .map(|k| tr.ctrl_step_s[k])
            .collect();
        let first = tr.ctrl_step_s.first().copied().unwrap_or(0.0);
        let solve: Vec<f64> = (0..n)
            .filter(|&k| is_sample(k))
            .map(|k| tr.ctrl("solve_time")[k])
            .filter(|x| *x > 0.0)
            .collect();
        println!("{name}:");
        line("all steps", &tr.ctrl_step_s);
        line("sample steps (Ts)", &sample);
        line("observer-only steps", &other);
        println!(
            "  first step (the 0.01 s observer was designed at initialization): {:.1} us",
            first * 1e6
        );
        if !solve.is_empty() {
            line("MPC solve (Clarabel)", &solve);
        }
    }
    backup_clone()
}

/// The FMI layer's per-step backup (fmi2/src/api/step.rs copies the instance into a backup
/// before each fmi2DoStep, to restore it when the step fails): the cost of that copy for each
/// model after 5 s of S1, where the designs and the MPC are built, as `clone_from` into the
/// existing backup (what the layer does) and, for comparison, as a fresh `clone`.
fn backup_clone() -> Result<(), String> {
    let setup = Setup {
        plant: s1_disturbances(),
        ctrl: vec![("controller", Value::Int(2))],
        h: communication_step(),
        t_end: 5.0,
        y_ref: |_| 0.0,
    };
    let mut c = Coupled::<TruckPlant>::new(&setup)?;
    for _ in 0..500 {
        c.step()?;
    }
    let time = |f: &mut dyn FnMut()| {
        let mut v: Vec<f64> = (0..2000)
            .map(|_| {
                let t0 = Instant::now();
                f();
                t0.elapsed().as_secs_f64()
            })
            .collect();
        pct(&mut v, 0.5) * 1e6
    };
    let ctrl_us = time(&mut || drop(std::hint::black_box(c.ctrl.clone())));
    let plant_us = time(&mut || drop(std::hint::black_box(c.plant.clone())));
    let (mut ctrl_backup, mut plant_backup) = (c.ctrl.clone(), c.plant.clone());
    let ctrl_from_us = time(&mut || ctrl_backup.clone_from(std::hint::black_box(&c.ctrl)));
    let plant_from_us = time(&mut || plant_backup.clone_from(std::hint::black_box(&c.plant)));
    println!(
        "FMI layer's per-step backup, median: clone_from into the backup (what the layer does): \
         controller (MPC) {ctrl_from_us:.2} us, plant {plant_from_us:.2} us; a fresh clone: \
         controller {ctrl_us:.2} us, plant {plant_us:.2} us"
    );
    Ok(())
}
