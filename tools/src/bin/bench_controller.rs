//! The controller's do_step wall time over the 15 s closed loops of S1 (and, for the MPC, S2 and S3) with
//! the real plant
//! (`fmu_plant::TruckPlant`, 0.01 s communication step), for MPC (offset-free and paper form)
//! and LQC: median, p99 and max over all steps, split into the steps where the controller
//! sampled (every Ts = 0.05 s: observer + Q-filters + LQC/MPC) and the others (observer +
//! Q-filters only), with the MPC's own solve time for comparison (all samples, and split into the
//! samples certified without a Clarabel call and those Clarabel solved, `mpc::active_set`); with and without the safety
//! monitor (its cost per step is the difference of the observer-only steps).
//! Run: cargo run --release -p rollover-tools --bin bench_controller

use fmu_plant::TruckPlant;
use rollover_tools::contract::scenario;
use rollover_tools::cosim::{
    communication_step, named, run, s1_disturbances, s3_y_ref, scenario_plant, Coupled, Setup,
    Value,
};
use std::time::Instant;

/// A model's parameters as (name, value) pairs.
type Params = Vec<(&'static str, Value)>;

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
    let mpc = || vec![("controller", Value::Int(2))];
    let lqc = || {
        vec![
            ("controller", Value::Int(1)),
            ("qf_wind_gain", Value::Real(1.5)),
        ]
    };
    let with = |mut c: Params, extra: (&'static str, Value)| {
        c.push(extra);
        c
    };
    // (title, scenario, controller parameters); S2 and S3 with their scenario's actuation
    // (contract `scenarios.NAME.controller`: S3 runs ARS+DBC)
    let cases: Vec<(&str, &str, Params)> = vec![
        ("MPC offset-free", "S1", mpc()),
        (
            "MPC offset-free, monitor off",
            "S1",
            with(mpc(), ("monitor", Value::Bool(false))),
        ),
        (
            "MPC paper form",
            "S1",
            with(mpc(), ("mpc_disturbance", Value::Int(0))),
        ),
        ("MPC offset-free", "S2", mpc()),
        ("MPC offset-free, ARS+DBC", "S3", mpc()),
        ("LQC + DRC", "S1", lqc()),
        (
            "LQC + DRC, monitor off",
            "S1",
            with(lqc(), ("monitor", Value::Bool(false))),
        ),
    ];
    println!("controller do_step wall time, 15 s per scenario, h = 0.01 s");
    for (name, sc, mut ctrl) in cases {
        ctrl.extend(named(&scenario(sc).controller));
        let setup = Setup {
            plant: scenario_plant(sc),
            ctrl,
            h: communication_step(),
            t_end: scenario(sc).duration_s,
            y_ref: if sc == "S3" { s3_y_ref } else { |_| 0.0 },
        };
        let name = format!("{sc}, {name}");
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
        // the solves Clarabel made, and those certified without it (0 iterations)
        let by_clarabel = |clarabel: bool| -> Vec<f64> {
            (0..n)
                .filter(|&k| is_sample(k) && tr.ctrl("solve_time")[k] > 0.0)
                .filter(|&k| (tr.solver_iterations[k] > 0) == clarabel)
                .map(|k| tr.ctrl("solve_time")[k])
                .collect()
        };
        println!("{name}:");
        line("all steps", &tr.ctrl_step_s);
        line("sample steps (Ts)", &sample);
        line("observer-only steps", &other);
        println!(
            "  first step (the 0.01 s observer was designed at initialization): {:.1} us",
            first * 1e6
        );
        if !solve.is_empty() {
            line("MPC solve, every sample", &solve);
            line("  certified (no Clarabel)", &by_clarabel(false));
            line("  solved by Clarabel", &by_clarabel(true));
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
