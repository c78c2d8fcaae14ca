//! Dumps every MPC QP that Clarabel solves along closed loops with the nonlinear plant, as JSON lines,
//! for the solver comparison `tests/bench_qp_solvers.py` (OSQP, quadprog, Clarabel's Python package).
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
//! The QP data (`mpc::qp::Qp`, the Clarabel wrapper) is `pub(crate)`, so the QP Clarabel solved is
//! rebuilt here from the public pieces by the same formulas as `mpc/qp.rs` (see its module docs): the
//! shifted form `min 1/2 d'Pd + q'd, A d + s = b, s in R^m_+`, with `z = z_c + d`. Each step the rebuilt
//! QP is also solved by a separate Clarabel solver built the same way as the MPC's (same settings,
//! canonical `q` at setup, `update_q`/`update_b` per step); its first move must match the MPC's
//! (`check_du0` in the dump), which checks the rebuild. Timings per QP, each repeated `--repeat` times
//! (lists; a solve does not depend on the previous one, Clarabel has no warm start): `t_mpc_s`, the
//! whole `Mpc::solve` (data fill + Clarabel, what the controller reports as `solve_time`), and
//! `t_clarabel_s`, the update + solve of the rebuilt QP only (like for like with the Python solvers,
//! which get the same pre-built data).
//!
//! Lines: `{"kind":"problem", name, n, m, cones, P, A, nu, hc, tuning}` (dense row-major `P`, full
//! symmetric, and `A`), then per sample `{"kind":"qp", problem, k, t, q, b, zc, x, u0, status,
//! iterations, t_mpc_s, t_clarabel_s, check_du0, scaled}` where `x` is our `d` and `u0` the MPC's
//! first move; `scaled` is an experiment for the MPC's owner (see [`scaling`]): the same QP with every
//! input variable scaled to its bound, its times, iterations and first-move difference from ours.
//!
//! `cargo run --release -p fmu-controller --bin qp_trace -- [--t-end 15] [--repeat 3]
//!  [--cases afs_s1,afs_s2,ars_s3] [--out FILE]`

use std::io::Write;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use fmu_controller::controller::{mpc_settings, prediction_model, MPC_BRAKE_UNIT};
use fmu_controller::linear_model::LinearModel;
use fmu_controller::mpc::condense::Prediction;
use fmu_controller::mpc::{Mpc, MpcInput, MpcSettings, PredictionModel, SolverTuning};
use fmu_controller::settings::{Actuation, ControllerKind, Settings};
use fmu_controller::variables::{bool_starts, int_starts, real_starts};
use fmu_plant::params::Params;
use fmu_plant::TruckPlant;
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};
use serde_json::{json, Value};

const KMH: f64 = 1.0 / 3.6;

/// The rebuilt QP of `mpc/qp.rs`: fixed `P`, `A` and the affine maps of `q_u` and `b`.
struct QpData {
    nu: usize,
    n_u: usize,
    p: DMatrix<f64>,
    a: DMatrix<f64>,
    q_x: DMatrix<f64>,
    q_w: DMatrix<f64>,
    q_r: DMatrix<f64>,
    q_up: DMatrix<f64>,
    q_eps: f64,
    chol: Option<Cholesky<f64, Dyn>>,
    phi_s: DMatrix<f64>,
    psi_s: DMatrix<f64>,
    lim_s: Vec<f64>,
    du_step: Vec<f64>,
    u_min: Vec<f64>,
    u_max: Vec<f64>,
}

impl QpData {
    /// `P_uu = 2 (G' Qb G + Dl' Rb Dl)`, `P_ee = 2 rho2`; `q_u = 2 G' Qb (Phi x0 + Psi w - 1 (x) y_ref)
    /// - 2 Dl' Rb E0 u_prev`; rows `[I; -I; Dl; -Dl; G_s | -1; -G_s | -1; 0 | -1]` (mpc/qp.rs).
    fn new(model: &PredictionModel, s: &MpcSettings) -> QpData {
        let nu = model.b.ncols();
        let ny = model.c.nrows();
        let (hp, hc) = (s.hp, s.hc);
        let n_u = hc * nu;
        let nz = n_u + 1;
        let pred = Prediction::new(model, hp, hc);
        let mut gq = pred.g.clone();
        for (r, mut row) in gq.row_iter_mut().enumerate() {
            row *= s.q_y[r % ny];
        }
        let gtq = gq.transpose();
        let mut dl = DMatrix::<f64>::identity(n_u, n_u);
        for k in nu..n_u {
            dl[(k, k - nu)] = -1.0;
        }
        let mut rb_dl = dl.clone();
        for (r, mut row) in rb_dl.row_iter_mut().enumerate() {
            row *= s.r_du[r % nu];
        }
        let mut p = DMatrix::zeros(nz, nz);
        let puu = (&gtq * &pred.g + dl.transpose() * &rb_dl) * 2.0;
        p.view_mut((0, 0), (n_u, n_u)).copy_from(&puu);
        let pt = p.transpose();
        p = (p + pt) * 0.5;
        p[(n_u, n_u)] = 2.0 * s.slack_quadratic;
        let q_x = &gtq * &pred.phi * 2.0;
        let q_w = &gtq * &pred.psi * 2.0;
        let mut q_r = DMatrix::zeros(n_u, ny);
        for i in 0..hp {
            q_r -= gtq.columns(i * ny, ny) * 2.0;
        }
        let dlt_rb =
            dl.transpose() * DMatrix::from_diagonal(&DVector::from_fn(n_u, |r, _| s.r_du[r % nu]));
        let q_up = dlt_rb.columns(0, nu) * -2.0;
        let ns = s.soft_limits.len();
        let nsh = ns * hp;
        let (nx, nw) = (model.a.nrows(), model.e.ncols());
        let mut g_s = DMatrix::zeros(nsh, n_u);
        let mut phi_s = DMatrix::zeros(nsh, nx);
        let mut psi_s = DMatrix::zeros(nsh, nw);
        let mut lim_s = Vec::with_capacity(nsh);
        for i in 0..hp {
            for (k, &(idx, lim)) in s.soft_limits.iter().enumerate() {
                let (r, src) = (i * ns + k, i * ny + idx);
                g_s.row_mut(r).copy_from(&pred.g.row(src));
                phi_s.row_mut(r).copy_from(&pred.phi.row(src));
                psi_s.row_mut(r).copy_from(&pred.psi.row(src));
                lim_s.push(lim);
            }
        }
        let m = 4 * n_u + 2 * nsh + 1;
        let mut a = DMatrix::zeros(m, nz);
        let eye = DMatrix::<f64>::identity(n_u, n_u);
        a.view_mut((0, 0), (n_u, n_u)).copy_from(&eye);
        a.view_mut((n_u, 0), (n_u, n_u)).copy_from(&(-&eye));
        a.view_mut((2 * n_u, 0), (n_u, n_u)).copy_from(&dl);
        a.view_mut((3 * n_u, 0), (n_u, n_u)).copy_from(&(-&dl));
        let r0 = 4 * n_u;
        a.view_mut((r0, 0), (nsh, n_u)).copy_from(&g_s);
        a.view_mut((r0 + nsh, 0), (nsh, n_u)).copy_from(&(-&g_s));
        for r in 0..2 * nsh {
            a[(r0 + r, n_u)] = -1.0;
        }
        a[(m - 1, n_u)] = -1.0;
        let chol = Cholesky::new(p.view((0, 0), (n_u, n_u)).into_owned());
        QpData {
            nu,
            n_u,
            p,
            a,
            q_x,
            q_w,
            q_r,
            q_up,
            q_eps: s.slack_linear,
            chol,
            phi_s,
            psi_s,
            lim_s,
            du_step: s.du_max.iter().map(|d| d * s.ts).collect(),
            u_min: s.u_min.clone(),
            u_max: s.u_max.clone(),
        }
    }

    fn p_definite(&self) -> bool {
        self.chol.is_some() && self.p[(self.n_u, self.n_u)] > 0.0
    }

    /// `(q, b, z_c)` of the shifted QP for one step (mpc/qp.rs `fill`, `rate_reference`).
    fn fill(
        &self,
        x0: &DVector<f64>,
        w: &DVector<f64>,
        y_ref: &DVector<f64>,
        u_prev: &DVector<f64>,
        u_off: &DVector<f64>,
    ) -> (Vec<f64>, Vec<f64>, DVector<f64>) {
        let (nu, n_u) = (self.nu, self.n_u);
        let qu = &self.q_x * x0 + &self.q_w * w + &self.q_r * y_ref + &self.q_up * u_prev;
        let mut b = vec![0.0; self.a.nrows()];
        for k in 0..n_u {
            let j = k % nu;
            let (lo, hi) = (self.u_min[j] - u_off[j], self.u_max[j] - u_off[j]);
            b[k] = hi;
            b[n_u + k] = -lo;
            let first = if k < nu {
                u_prev[j].clamp(lo - self.du_step[j], hi + self.du_step[j])
            } else {
                0.0
            };
            b[2 * n_u + k] = self.du_step[j] + first;
            b[3 * n_u + k] = self.du_step[j] - first;
        }
        let fs = &self.phi_s * x0 + &self.psi_s * w;
        let nsh = self.lim_s.len();
        let r0 = 4 * n_u;
        for r in 0..nsh {
            b[r0 + r] = self.lim_s[r] - fs[r];
            b[r0 + nsh + r] = self.lim_s[r] + fs[r];
        }
        b[r0 + 2 * nsh] = 0.0;
        let mut q = vec![0.0; n_u + 1];
        let mut zc = DVector::zeros(n_u + 1);
        match &self.chol {
            Some(ch) => {
                zc.rows_mut(0, n_u).copy_from(&(-ch.solve(&qu)));
                let az = &self.a * &zc;
                for (bi, ai) in b.iter_mut().zip(az.iter()) {
                    *bi -= ai;
                }
            }
            None => q[..n_u].copy_from_slice(qu.as_slice()),
        }
        q[n_u] = self.q_eps;
        (q, b, zc)
    }
}

/// Dense to CSC (upper triangle only if `upper`), nonzeros only, as mpc/solver.rs.
fn to_csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (nr, nc) = m.shape();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..nc {
        let rmax = if upper { (j + 1).min(nr) } else { nr };
        for i in 0..rmax {
            if m[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(m[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nr, nc, colptr, rowval, nzval)
}

/// A Clarabel solver for `min 1/2 z'Pz + q'z, A z <= b` with the MPC's settings (mpc/solver.rs
/// `SolverTuning::settings`), built from the canonical `q` (zero but the slack weight `q_eps`).
fn solver_for(
    p: &DMatrix<f64>,
    a: &DMatrix<f64>,
    q_eps: f64,
    p_definite: bool,
    t: &SolverTuning,
) -> Result<DefaultSolver<f64>, String> {
    let settings = DefaultSettingsBuilder::<f64>::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(t.max_iter)
        .tol_gap_abs(t.tol)
        .tol_gap_rel(t.tol)
        .tol_feas(t.tol)
        .iterative_refinement_enable(t.iterative_refinement)
        .static_regularization_enable(t.static_regularization || !p_definite)
        .equilibrate_enable(t.equilibration)
        .build()
        .map_err(|e| format!("Clarabel settings: {e}"))?;
    let n = p.ncols();
    let mut q0 = vec![0.0; n];
    q0[n - 1] = q_eps;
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
/// input, 1 for the slack)`, i.e. `P' = S P S`, `q' = S q`, `A' = A S`, so that every input variable
/// ranges over [-1, 1]. The ARS+DBC brake differential was in N m with a move weight of 1e-7 per
/// (N m)^2, which left `P` with a condition number near 4e12 (scaled, near 4e6); the controller's
/// prediction model now takes it in kN m (`MPC_BRAKE_UNIT`), which removes most of that.
fn scaling(qp: &QpData) -> Vec<f64> {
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
    sc.push(1.0);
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

/// Minimum-jerk 0 -> 10 m over 0.5..5.5 s (the S3 lane change of tests/harness/scenarios.py).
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
    let mut s = Settings::from_storage(&real_starts(), &int_starts(), &bool_starts())?;
    s.controller = ControllerKind::Mpc;
    s.actuation = c.actuation;
    let mut plant = TruckPlant::with_params(c.plant);
    plant.initialize(0.0)?;
    let vx = plant.y.longitudinal_velocity;
    let lm = LinearModel::new(&s.vehicle, vx)?;
    let model = prediction_model(&lm, s.actuation, s.ts);
    let ms = mpc_settings(&s);
    let tuning = SolverTuning::default();
    let mut mpc = Mpc::with_tuning(model.clone(), ms.clone(), tuning.clone())?;
    let qp = QpData::new(&model, &ms);
    let mut own = solver_for(&qp.p, &qp.a, qp.q_eps, qp.p_definite(), &tuning)?;
    let sc = scaling(&qp);
    let sd = DMatrix::from_diagonal(&DVector::from_vec(sc.clone()));
    let mut own_scaled = solver_for(
        &(&sd * &qp.p * &sd),
        &(&qp.a * &sd),
        qp.q_eps,
        qp.p_definite(),
        &tuning,
    )?;
    let (n, m, nu) = (qp.n_u + 1, qp.a.nrows(), qp.nu);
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
            let (q, b, zc) = qp.fill(&x0, &w, &y_ref, &u, &off);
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
