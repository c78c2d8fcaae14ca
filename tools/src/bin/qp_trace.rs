//! Dumps every MPC QP that Clarabel solves along closed loops with the nonlinear plant, as JSON lines,
//! for the solver comparison `python/truckroll/bench_qp_solvers.py` (OSQP, quadprog, Clarabel's Python package).
//!
//! Closed loop: `fmu_plant::TruckPlant` (0.01 s communication step, default 1 ms internal step) and
//! the controller's own MPC: prediction model [`prediction_model`] and settings [`mpc_settings`] of the
//! `RolloverController` defaults (Tables 2-3), offset-free form, sampled every Ts. The controller's
//! `Mpc` inside `RolloverController` is private, so this loop feeds the MPC directly: the state from
//! the plant's true outputs (`beta = v_y / v_x`, `r`, `phi`, `p`; ARS+DBC also `Y`, `psi`) and the
//! disturbances from the plant's true `[F_w, theta, delta_f_driver]` (no observer, no sensor noise).
//! The QPs have the controller's sizes and data ranges; their numbers are not bit-identical to an
//! FMU run (whose `x0`, `w` come from the observer).
//!
//! The QP is the MPC's own (`mpc::qp::Qp`, built by `Qp::new` from the same model and settings; see
//! `fmu-controller/src/mpc/qp.rs`): the shifted form `min 1/2 d'Pd + q'd, A d + s = b, s in R^m_+`, with `z = z_c + d`.
//! Each step that QP is also solved by a separate Clarabel solver built the same way as the MPC's (same settings,
//! canonical `q` at setup, `update_q`/`update_b` per step); its first move must match the MPC's
//! (`check_du0` in the dump), which checks that the dumped data is what the MPC solved. Timings per QP, each repeated `--repeat` times
//! (lists; a solve does not depend on the previous one, Clarabel has no warm start): `t_mpc_s`, the
//! whole `Mpc::solve` (data fill + Clarabel, what the controller reports as `solve_time`), and
//! `t_clarabel_s`, the update + solve of the rebuilt QP only (like for like with the Python solvers,
//! which get the same pre-built data).
//!
//! The MPC of the dump calls Clarabel every step (`SolverTuning::unconstrained_shortcut` off); the
//! shipped MPC (shortcuts on: the unconstrained optimum or the last active set, certified by its KKT
//! conditions, `fmu-controller/src/mpc/active_set.rs`) solves the same QPs beside it, once each:
//! `fast` in the dump, with its first move, iterations (0: certified, no Clarabel call) and time.
//!
//! Lines: `{"kind":"problem", name, n, m, cones, P, A, nu, hc, tuning}` (dense row-major `P`, full
//! symmetric, and `A`), then per sample `{"kind":"qp", problem, k, t, q, b, zc, x, u0, status,
//! iterations, t_mpc_s, t_clarabel_s, check_du0, scaled, fast}` where `x` is our `d` and `u0` the MPC's
//! first move; `scaled` is an experiment for the MPC's owner (see [`scaling`]): the same QP with every
//! input variable scaled to its bound, its times, iterations and first-move difference from ours.
//!
//! `cargo run --release -p rollover-tools --bin qp_trace -- [--t-end 15] [--repeat 3]
//!  [--cases afs_s1,afs_s2,ars_s3] [--out FILE]`

use std::io::Write;
use std::time::Instant;

use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use fmu_controller::controller::{mpc_settings, prediction_model, MPC_BRAKE_UNIT};
use fmu_controller::linear_model::LinearModel;
use fmu_controller::mpc::qp::Qp;
use fmu_controller::mpc::solver::to_csc;
use fmu_controller::mpc::{Mpc, MpcInput, SolverTuning};
use fmu_controller::settings::{Actuation, ControllerKind, Settings};
use fmu_plant::params::Params;
use fmu_plant::TruckPlant;
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};

const KMH: f64 = 1.0 / 3.6;

/// `(q, b, z_c)` of the shifted QP the MPC solves for one step (`Qp::rate_reference`, `Qp::fill`).
fn fill(
    qp: &Qp,
    x0: &DVector<f64>,
    w: &DVector<f64>,
    y_ref: &DVector<f64>,
    u_prev: &DVector<f64>,
    u_off: &DVector<f64>,
) -> (Vec<f64>, Vec<f64>, DVector<f64>) {
    let u_ref = DVector::from_fn(qp.nu, |j, _| qp.rate_reference(j, u_prev[j], u_off[j]));
    let mut q = vec![0.0; qp.n_u + qp.n_eps];
    let mut b = vec![0.0; qp.m()];
    let zc = qp.fill(x0, w, y_ref, u_prev, &u_ref, u_off, &mut q, &mut b);
    (q, b, zc)
}

/// A Clarabel solver for `min 1/2 z'Pz + q'z, A z <= b` with the MPC's settings
/// (fmu-controller/src/mpc/solver.rs `SolverTuning::settings`), built from the canonical `q` (zero
/// but the slack weight `q_eps` of each of the last `n_eps` entries).
fn solver_for(
    p: &DMatrix<f64>,
    a: &DMatrix<f64>,
    (q_eps, n_eps): (f64, usize),
    p_definite: bool,
    t: &SolverTuning,
) -> Result<DefaultSolver<f64>, String> {
    let mut settings = t.settings()?;
    settings.static_regularization_enable = t.static_regularization || !p_definite;
    let n = p.ncols();
    let mut q0 = vec![0.0; n];
    q0[n - n_eps..].fill(q_eps);
    let b0 = vec![1.0; a.nrows()];
    DefaultSolver::new(
        &to_csc(p, true),
        &q0,
        &to_csc(a, false),
        &b0,
        &[NonnegativeConeT(a.nrows())],
        settings,
    )
    .map_err(|e| format!("Clarabel setup: {e}"))
}

/// Experiment (not what the MPC does): the same QP in scaled variables `z = S z'`, `S = diag(u_max per
/// input, 1 for the slacks)`, i.e. `P' = S P S`, `q' = S q`, `A' = A S`, so that every input variable
/// ranges over [-1, 1]. The ARS+DBC brake differential was in N m with a move weight of 1e-7 per
/// (N m)^2, which left `P` with a condition number near 4e12 (scaled, near 4e6); the controller's
/// prediction model now takes it in kN m (`MPC_BRAKE_UNIT`), which removes most of that.
fn scaling(qp: &Qp) -> Vec<f64> {
    let mut sc: Vec<f64> = (0..qp.n_u)
        .map(|k| {
            let v = qp.u_max[k % qp.nu].abs();
            if v.is_finite() && v > 0.0 {
                v
            } else {
                1.0
            }
        })
        .collect();
    sc.resize(qp.n_u + qp.n_eps, 1.0);
    sc
}

fn rows(m: &DMatrix<f64>) -> Value {
    json!((0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

/// One closed-loop case: actuation, plant disturbances, lateral reference.
struct Case {
    name: &'static str,
    actuation: Actuation,
    plant: Params,
    y_ref: fn(f64) -> f64,
}

/// Minimum-jerk 0 -> 10 m over 0.5..5.5 s (the S3 lane change of python/truckroll/scenarios.py).
fn s3_yref(t: f64) -> f64 {
    let s = ((t - 0.5) / 5.0).clamp(0.0, 1.0);
    10.0 * s.powi(3) * (10.0 - 15.0 * s + 6.0 * s * s)
}

fn cases() -> Vec<Case> {
    let deg = 1f64.to_radians();
    let mut s1 = Params::DEFAULT;
    s1.wind_profile = 1;
    s1.wind_t0 = 2.0;
    s1.wind_v0 = 220.0 * KMH;
    let mut s2 = Params::DEFAULT;
    s2.wind_profile = 2;
    s2.wind_t0 = 2.0;
    s2.wind_v0 = 165.0 * KMH;
    s2.wind_amp = 55.0 * KMH;
    s2.wind_freq = 0.25;
    s2.bank_profile = 2;
    s2.bank_t0 = 2.0;
    s2.bank_mean = 2.0 * deg;
    s2.bank_std = 2f64.sqrt() * deg;
    s2.bank_rate = 2.0;
    s2.bank_seed = 7;
    let mut s3 = Params::DEFAULT;
    s3.wind_profile = 1;
    s3.wind_t0 = 0.0;
    s3.wind_v0 = 36.0 * KMH;
    s3.bank_profile = 1;
    s3.bank_t0 = 0.0;
    s3.bank_mean = 10.0 * deg;
    s3.driver_profile = 1;
    s3.driver_t0 = 2.0;
    s3.driver_peak = 10.0 * deg;
    vec![
        Case {
            name: "afs_s1",
            actuation: Actuation::Afs,
            plant: s1,
            y_ref: |_| 0.0,
        },
        Case {
            name: "afs_s2",
            actuation: Actuation::Afs,
            plant: s2,
            y_ref: |_| 0.0,
        },
        Case {
            name: "ars_s3",
            actuation: Actuation::ArsDbc,
            plant: s3,
            y_ref: s3_yref,
        },
    ]
}

struct Args {
    t_end: f64,
    repeat: usize,
    cases: Vec<String>,
    out: Option<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        t_end: 15.0,
        repeat: 3,
        cases: vec!["afs_s1".into(), "afs_s2".into(), "ars_s3".into()],
        out: None,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or(format!("{k} needs a value"));
        match k.as_str() {
            "--t-end" => a.t_end = val()?.parse().map_err(|e| format!("--t-end: {e}"))?,
            "--repeat" => a.repeat = val()?.parse().map_err(|e| format!("--repeat: {e}"))?,
            "--cases" => a.cases = val()?.split(',').map(str::to_string).collect(),
            "--out" => a.out = Some(val()?.clone()),
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    if !(a.t_end > 0.0 && a.t_end.is_finite()) || a.repeat == 0 {
        return Err("need --t-end > 0 and --repeat >= 1".into());
    }
    Ok(a)
}

/// Runs one case, writing the problem line and one line per QP.
fn run_case(c: &Case, args: &Args, out: &mut dyn Write) -> Result<usize, String> {
    let mut s = Settings::defaults()?;
    s.controller = ControllerKind::Mpc;
    s.actuation = c.actuation;
    let mut plant = TruckPlant::with_params(c.plant);
    plant.initialize(0.0)?;
    let vx = plant.y.longitudinal_velocity;
    let lm = LinearModel::new(&s.vehicle, vx)?;
    let model = prediction_model(&lm, s.actuation, s.ts, s.driver_forecast_tau);
    let ms = mpc_settings(&s);
    // the dump is of the QPs Clarabel solves: this MPC calls it every step (no shortcut); the shipped
    // one (`fast`, shortcuts on) solves the same QPs beside it
    let tuning = SolverTuning {
        unconstrained_shortcut: false,
        ..SolverTuning::default()
    };
    let mut mpc = Mpc::with_tuning(model.clone(), ms.clone(), tuning.clone())?;
    let mut fast = Mpc::new(model.clone(), ms.clone())?;
    let qp = Qp::new(&model, &ms);
    let eps = (qp.q_eps, qp.n_eps);
    let mut own = solver_for(&qp.p, &qp.a, eps, qp.p_definite(), &tuning)?;
    let sc = scaling(&qp);
    let sd = DMatrix::from_diagonal(&DVector::from_vec(sc.clone()));
    let mut own_scaled = solver_for(
        &(&sd * &qp.p * &sd),
        &(&qp.a * &sd),
        eps,
        qp.p_definite(),
        &tuning,
    )?;
    let (n, m, nu) = (qp.n_u + qp.n_eps, qp.a.nrows(), qp.nu);
    let header = json!({
        "kind": "problem", "name": c.name, "n": n, "m": m, "nu": nu, "hc": ms.hc,
        "cones": [{"type": "nonnegative", "dim": m}],
        "P": rows(&qp.p), "A": rows(&qp.a),
        "tuning": serde_json::to_value(&tuning).map_err(|e| e.to_string())?,
        "settings": serde_json::to_value(&ms).map_err(|e| e.to_string())?,
        "plant": "fmu_plant::TruckPlant (true states and disturbances fed to the MPC)",
    });
    writeln!(out, "{header}").map_err(|e| e.to_string())?;

    let h = 0.01;
    let per = (s.ts / h).round() as usize;
    let steps = (args.t_end / h).round() as usize;
    let mut u = DVector::zeros(nu);
    let off = DVector::zeros(nu);
    let mut count = 0;
    for k in 0..steps {
        if k % per == 0 {
            let y = &plant.y;
            let vx = y.longitudinal_velocity.max(1.0);
            let mut x0 = vec![
                y.lateral_velocity / vx,
                y.yaw_rate,
                y.roll_angle,
                y.roll_rate,
            ];
            if c.actuation == Actuation::ArsDbc {
                x0.extend([y.y_pos, y.heading]);
            }
            if x0.len() < model.a.nrows() {
                // the driver-steer forecast state
                x0.push(y.delta_f_driver);
            }
            let x0 = DVector::from_vec(x0);
            let w = DVector::from_column_slice(&[y.wind_force, y.bank_angle, y.delta_f_driver]);
            let y_ref = match c.actuation {
                Actuation::Afs => DVector::zeros(2),
                Actuation::ArsDbc => DVector::from_column_slice(&[(c.y_ref)(plant.t), 0.0]),
            };
            // Mpc::solve has no warm start (Clarabel starts from its own initial point every solve), so
            // repeating it gives the same result; the repeats only filter preemption out of the timing
            let input = MpcInput {
                x0: &x0,
                w: &w,
                u_prev: &u,
                y_ref: &y_ref,
                u_offset: &off,
            };
            let mut t_mpc = Vec::with_capacity(args.repeat);
            let mut res = None;
            for _ in 0..args.repeat {
                let t0 = Instant::now();
                let r = mpc.solve(&input);
                t_mpc.push(t0.elapsed().as_secs_f64());
                res = Some(r);
            }
            let res = res.ok_or("no solve")?;
            // the shipped MPC, once (its next step depends on this one's active set)
            let t0 = Instant::now();
            let f = fast.solve(&input);
            let fast_line = json!({
                "u0": f.u.as_slice(), "iterations": f.iterations, "status": format!("{:?}", f.status),
                "t_s": [t0.elapsed().as_secs_f64()],
            });
            let (q, b, zc) = fill(&qp, &x0, &w, &y_ref, &u, &off);
            let mut times = Vec::with_capacity(args.repeat);
            let mut iters = 0;
            let mut status = SolverStatus::Unsolved;
            for _ in 0..args.repeat {
                let t1 = Instant::now();
                own.update_q(&q).map_err(|e| format!("update_q: {e}"))?;
                own.update_b(&b).map_err(|e| format!("update_b: {e}"))?;
                own.solve();
                times.push(t1.elapsed().as_secs_f64());
                iters = own.solution.iterations;
                status = own.solution.status;
            }
            let xs = own.solution.x.clone();
            let qs: Vec<f64> = q.iter().zip(&sc).map(|(a, b)| a * b).collect();
            let mut times_s = Vec::with_capacity(args.repeat);
            for _ in 0..args.repeat {
                let t1 = Instant::now();
                own_scaled
                    .update_q(&qs)
                    .map_err(|e| format!("update_q: {e}"))?;
                own_scaled
                    .update_b(&b)
                    .map_err(|e| format!("update_b: {e}"))?;
                own_scaled.solve();
                times_s.push(t1.elapsed().as_secs_f64());
            }
            let du_scaled = (0..nu)
                .map(|j| {
                    let (lo, hi) = (qp.u_min[j] - off[j], qp.u_max[j] - off[j]);
                    let x = own_scaled.solution.x[j] * sc[j];
                    ((zc[j] + x).clamp(lo, hi) - res.u[j]).abs() / (hi - lo)
                })
                .fold(0.0, f64::max);
            let scaled = json!({
                "t_s": times_s, "iterations": own_scaled.solution.iterations,
                "status": format!("{:?}", own_scaled.solution.status), "du0_rel_range": du_scaled,
            });
            let check = (0..nu)
                .map(|j| {
                    let lo = qp.u_min[j] - off[j];
                    let hi = qp.u_max[j] - off[j];
                    ((zc[j] + xs[j]).clamp(lo, hi) - res.u[j]).abs()
                })
                .fold(0.0, f64::max);
            let line = json!({
                "kind": "qp", "problem": c.name, "k": count, "t": plant.t,
                "q": q, "b": b, "zc": zc.as_slice(), "x": xs,
                "u0": res.u.as_slice(), "status": format!("{:?}", res.status),
                "own_status": format!("{status:?}"),
                "iterations": res.iterations, "own_iterations": iters,
                "t_mpc_s": t_mpc, "t_mpc_internal_s": res.solve_time_s,
                "t_clarabel_s": times, "check_du0": check, "scaled": scaled,
                "fast": fast_line,
            });
            writeln!(out, "{line}").map_err(|e| e.to_string())?;
            count += 1;
            if res.u.iter().all(|v| v.is_finite()) {
                u = res.u;
            }
            match c.actuation {
                Actuation::Afs => {
                    plant.u.delta_f = u[0] + plant.y.delta_f_driver;
                }
                Actuation::ArsDbc => {
                    plant.u.delta_f = plant.y.delta_f_driver;
                    plant.u.delta_r = u[0];
                    // the MPC's brake input is in kN m (controller::MPC_BRAKE_UNIT)
                    let tb = u[1] * MPC_BRAKE_UNIT;
                    plant.u.brake_torque_rl = tb.max(0.0);
                    plant.u.brake_torque_rr = (-tb).max(0.0);
                }
            }
        } else if c.actuation == Actuation::ArsDbc {
            plant.u.delta_f = plant.y.delta_f_driver;
        }
        plant.step(h)?;
    }
    Ok(count)
}

fn main() {
    let run = || -> Result<(), String> {
        let args = parse_args()?;
        let mut out: Box<dyn Write> = match &args.out {
            Some(p) => Box::new(std::io::BufWriter::new(
                std::fs::File::create(p).map_err(|e| format!("{p}: {e}"))?,
            )),
            None => Box::new(std::io::BufWriter::new(std::io::stdout())),
        };
        let all = cases();
        for name in &args.cases {
            let c = all
                .iter()
                .find(|c| c.name == name)
                .ok_or(format!("unknown case {name} (afs_s1, afs_s2, ars_s3)"))?;
            let n = run_case(c, &args, &mut *out)?;
            eprintln!("qp_trace: {name}: {n} QPs");
        }
        out.flush().map_err(|e| e.to_string())
    };
    if let Err(e) = run() {
        eprintln!("qp_trace: {e}");
        std::process::exit(1);
    }
}
