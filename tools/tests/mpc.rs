//! Tests of the MPC (`fmu_controller::mpc`, through its public API) on the fixture models against
//! independent oracles: a direct simulation of the model (for the predictions) and the normal
//! equations of the unconstrained least-squares problem.

use fmu_controller::mpc::condense;
use fmu_controller::mpc::{Mpc, MpcInput, MpcSettings, PredictionModel, SolveStatus};
use nalgebra::{DMatrix, DVector};
use rollover_tools::fixture::{
    afs_model, afs_settings, ars_dbc_model, ars_dbc_settings, step, TruckParams,
};

/// Predicted outputs `[y(k+1); ..; y(k+Hp)]` by simulating the model with the input sequence held
/// from Hc on (independent of `condense`).
fn simulate(
    m: &PredictionModel,
    s: &MpcSettings,
    x0: &DVector<f64>,
    w: &DVector<f64>,
    useq: &DVector<f64>,
) -> DVector<f64> {
    let nu = m.b.ncols();
    let ny = m.c.nrows();
    let u_at = |j: usize| useq.rows(j.min(s.hc - 1) * nu, nu).into_owned();
    let mut x = x0.clone();
    let mut out = DVector::zeros(s.hp * ny);
    for i in 0..s.hp {
        let (xn, _) = step(m, &x, &u_at(i), w);
        x = xn;
        let y = &m.c * &x + &m.d * u_at(i + 1) + &m.f * w;
        out.rows_mut(i * ny, ny).copy_from(&y);
    }
    out
}

fn input<'a>(
    x0: &'a DVector<f64>,
    w: &'a DVector<f64>,
    u_prev: &'a DVector<f64>,
    y_ref: &'a DVector<f64>,
    u_offset: &'a DVector<f64>,
) -> MpcInput<'a> {
    MpcInput {
        x0,
        w,
        u_prev,
        y_ref,
        u_offset,
    }
}

fn wind_state(p: &TruckParams, v_w: f64) -> (DVector<f64>, DVector<f64>) {
    (
        DVector::zeros(4),
        DVector::from_vec(vec![p.wind_force(v_w), 0.0]),
    )
}

#[test]
fn condensed_prediction_matches_simulation() {
    let p = TruckParams::default();
    let m = ars_dbc_model(&p, 0.05);
    let s = ars_dbc_settings();
    let pred = condense::Prediction::new(&m, s.hp, s.hc);
    let x0 = DVector::from_fn(6, |i, _| 0.01 * (i as f64 + 1.0));
    let w = DVector::from_vec(vec![0.02, 3e4, 0.05]);
    let useq = DVector::from_fn(s.hc * 3, |k, _| ((k as f64) * 0.7).sin() * 0.3);
    let y = &pred.phi * &x0 + &pred.g * &useq + &pred.psi * &w;
    let y_sim = simulate(&m, &s, &x0, &w, &useq);
    let err = (&y - &y_sim).amax();
    assert!(
        err < 1e-9 * (1.0 + y_sim.amax()),
        "condense vs simulation: {err}"
    );
}

#[test]
fn unconstrained_equals_normal_equations() {
    let p = TruckParams::default();
    let m = afs_model(&p, 0.05);
    let mut s = afs_settings();
    s.u_min = vec![-100.0];
    s.u_max = vec![100.0];
    s.du_max = vec![1e4];
    s.soft_limits.clear();
    let (x0, w) = wind_state(&p, 40.0);
    let u_prev = DVector::from_vec(vec![0.01]);
    let y_ref = DVector::from_vec(vec![0.05, 0.0]);
    let off = DVector::zeros(1);

    // least squares: stack sqrt-weighted residuals r(U) = M U + c, built column by column from simulation
    let n = s.hc;
    let ny = 2;
    let resid = |useq: &DVector<f64>| {
        let y = simulate(&m, &s, &x0, &w, useq);
        let mut r = DVector::zeros(s.hp * ny + n);
        for i in 0..s.hp * ny {
            r[i] = s.q_y[i % ny].sqrt() * (y[i] - y_ref[i % ny]);
        }
        for k in 0..n {
            let prev = if k == 0 { u_prev[0] } else { useq[k - 1] };
            r[s.hp * ny + k] = s.r_du[0].sqrt() * (useq[k] - prev);
        }
        r
    };
    let c = resid(&DVector::zeros(n));
    let mut mm = DMatrix::zeros(c.len(), n);
    for k in 0..n {
        let mut e = DVector::zeros(n);
        e[k] = 1.0;
        mm.column_mut(k).copy_from(&(resid(&e) - &c));
    }
    let normal = mm.transpose() * &mm;
    let rhs = -(mm.transpose() * &c);
    let u_ls = normal.cholesky().unwrap().solve(&rhs);

    let mut mpc = Mpc::new(m.clone(), s.clone()).unwrap();
    let (out, seq) = mpc.solve_sequence(&input(&x0, &w, &u_prev, &y_ref, &off));
    assert_eq!(out.status, SolveStatus::Solved);
    let err = (&seq - &u_ls).amax();
    assert!(
        err < 1e-6 * (1.0 + u_ls.amax()),
        "QP {seq} vs LS {u_ls}: {err}"
    );
    assert!(out.slack < 1e-8);
}

#[test]
fn input_and_rate_bounds_hold_and_bind() {
    let p = TruckParams::default();
    let m = afs_model(&p, 0.05);
    let s = afs_settings();
    let mut mpc = Mpc::new(m, s.clone()).unwrap();
    // a 220 km/h crosswind from rest: the steer wants to move fast and far
    let (x0, w) = wind_state(&p, 220.0 / 3.6);
    let y_ref = DVector::zeros(2);
    let du = s.du_max[0] * s.ts;
    let u_prev = DVector::zeros(1);
    let off = DVector::zeros(1);
    let (out, seq) = mpc.solve_sequence(&input(&x0, &w, &u_prev, &y_ref, &off));
    assert_ne!(out.status, SolveStatus::Failed);
    let mut prev = 0.0;
    let mut rate_active = false;
    for k in 0..s.hc {
        let mv = seq[k] - prev;
        assert!(mv.abs() <= du + 1e-7, "move {k}: {mv} > {du}");
        rate_active |= mv.abs() > du - 1e-6;
        prev = seq[k];
    }
    assert!(
        rate_active,
        "the rate bound should bind in this case: {seq}"
    );

    // the input bound on the total u + u_offset: an offset of 19 deg towards the side the steer wants to
    // go leaves 1 deg of room
    let x1 = DVector::from_vec(vec![0.0, 0.0, -0.02, 0.0]);
    let w1 = DVector::from_vec(vec![-p.wind_force(220.0 / 3.6), 0.0]);
    let (_, seq0) = mpc.solve_sequence(&input(&x1, &w1, &u_prev, &y_ref, &off));
    let side = seq0[s.hc - 1].signum();
    let off = DVector::from_vec(vec![side * 19f64.to_radians()]);
    let (out, seq) = mpc.solve_sequence(&input(&x1, &w1, &u_prev, &y_ref, &off));
    assert_ne!(out.status, SolveStatus::Failed);
    let hi = s.u_max[0] - off[0];
    let lo = s.u_min[0] - off[0];
    assert!(seq.iter().all(|u| *u <= hi + 1e-9 && *u >= lo - 1e-9));
    let bound = if side > 0.0 { hi } else { lo };
    assert!(
        (seq0[s.hc - 1] - bound).abs() > 1e-3,
        "the case must need more room: {seq0}"
    );
    assert!(
        (seq[s.hc - 1] - bound).abs() < 1e-6,
        "input bound not active: {seq}"
    );
}

#[test]
fn bounds_moved_beyond_reach_stay_feasible() {
    // u_prev far outside the shifted bounds: the input bound wins over the rate bound, no failure
    let p = TruckParams::default();
    let s = afs_settings();
    let mut mpc = Mpc::new(afs_model(&p, 0.05), s.clone()).unwrap();
    let (x0, w) = wind_state(&p, 20.0);
    let u_prev = DVector::from_vec(vec![0.3]);
    let off = DVector::from_vec(vec![0.2]);
    let y_ref = DVector::zeros(2);
    let out = mpc.solve(&input(&x0, &w, &u_prev, &y_ref, &off));
    assert_ne!(out.status, SolveStatus::Failed);
    assert!(out.u[0] <= s.u_max[0] - off[0] + 1e-9);
}

/// Max |LTR| over the horizon for the returned sequence (simulated).
fn max_abs_ltr(
    m: &PredictionModel,
    s: &MpcSettings,
    x0: &DVector<f64>,
    w: &DVector<f64>,
    seq: &DVector<f64>,
) -> f64 {
    let y = simulate(m, s, x0, w, seq);
    (0..s.hp).map(|i| y[2 * i].abs()).fold(0.0, f64::max)
}

#[test]
fn soft_limit_slack_only_when_needed() {
    let p = TruckParams::default();
    let m = afs_model(&p, 0.05);
    let y_ref = DVector::zeros(2);
    let u_prev = DVector::zeros(1);
    let off = DVector::zeros(1);

    // feasible, active: a 220 km/h wind from rest with a fast steer (2 rad/s, so the rate bound does not
    // dominate); the limit, 0.8 of the unconstrained optimum's peak |LTR|, binds but can be met, so the
    // slack stays zero
    let x0 = DVector::zeros(4);
    let w = DVector::from_vec(vec![p.wind_force(220.0 / 3.6), 0.0]);
    let mut free = afs_settings();
    free.du_max = vec![2.0];
    free.soft_limits.clear();
    let (_, seq_free) = Mpc::new(m.clone(), free.clone())
        .unwrap()
        .solve_sequence(&input(&x0, &w, &u_prev, &y_ref, &off));
    let ltr_free = max_abs_ltr(&m, &free, &x0, &w, &seq_free);
    let lim = 0.8 * ltr_free;
    let mut s = free.clone();
    s.soft_limits = vec![(0, lim)];
    let mut mpc = Mpc::new(m.clone(), s.clone()).unwrap();
    let (out, seq) = mpc.solve_sequence(&input(&x0, &w, &u_prev, &y_ref, &off));
    let ltr = max_abs_ltr(&m, &s, &x0, &w, &seq);
    assert_ne!(out.status, SolveStatus::Failed);
    assert!(
        out.slack < 1e-6,
        "slack {} although the limit {lim} can be met",
        out.slack
    );
    assert!(ltr <= lim + 1e-6, "soft limit {lim} violated: {ltr}");
    assert!(ltr > lim - 1e-5, "the limit {lim} should be active: {ltr}");

    // infeasible: a rolled-over state the steer cannot recover within one step -> slack > 0, and the
    // slack covers the worst violation
    let x0 = DVector::from_vec(vec![0.0, 0.0, -0.2, -0.5]);
    let w = DVector::from_vec(vec![p.wind_force(220.0 / 3.6), 0.0]);
    let s = afs_settings();
    let mut mpc = Mpc::new(m.clone(), s.clone()).unwrap();
    let (out, seq) = mpc.solve_sequence(&input(&x0, &w, &u_prev, &y_ref, &off));
    assert_ne!(out.status, SolveStatus::Failed);
    let ltr = max_abs_ltr(&m, &s, &x0, &w, &seq);
    assert!(ltr > 1.0 + 1e-3, "case must be infeasible: {ltr}");
    assert!(out.slack > 0.0);
    assert!(
        (out.slack - (ltr - 1.0)).abs() < 1e-5,
        "slack {} vs violation {}",
        out.slack,
        ltr - 1.0
    );
}

/// Per horizon point: how far |LTR| exceeds `lim` (0 where it holds), for the returned sequence.
fn ltr_violations(
    m: &PredictionModel,
    s: &MpcSettings,
    x0: &DVector<f64>,
    w: &DVector<f64>,
    seq: &DVector<f64>,
    lim: f64,
) -> Vec<f64> {
    let y = simulate(m, s, x0, w, seq);
    (0..s.hp).map(|i| (y[2 * i].abs() - lim).max(0.0)).collect()
}

#[test]
fn per_point_slack_keeps_the_later_points_at_the_limit() {
    // the rolled-over state of `soft_limit_slack_only_when_needed`: the first points violate the
    // limit whatever the steer does. With the shared slack (eq. 42) that violation is paid once and
    // the later points may go up to limit + eps for free; with one slack per point each violation
    // costs, so the total violation over the horizon drops and the reported slack is still the
    // worst violation.
    let p = TruckParams::default();
    let m = afs_model(&p, 0.05);
    let (y_ref, u_prev, off) = (DVector::zeros(2), DVector::zeros(1), DVector::zeros(1));
    let x0 = DVector::from_vec(vec![0.0, 0.0, -0.2, -0.5]);
    let w = DVector::from_vec(vec![p.wind_force(220.0 / 3.6), 0.0]);
    // the output weights nearly off, so that only the limit asks for a steer; the limit below the
    // wind's steady |LTR|
    let mut shared = afs_settings();
    shared.q_y = vec![1e-6, 1e-6];
    let lim = 0.3;
    shared.soft_limits = vec![(0, lim)];
    let mut per_point = shared.clone();
    per_point.per_point_slack = true;
    let solve = |s: &MpcSettings| {
        Mpc::new(m.clone(), s.clone())
            .unwrap()
            .solve_sequence(&input(&x0, &w, &u_prev, &y_ref, &off))
    };
    let (out_sh, seq_sh) = solve(&shared);
    let (out_pp, seq_pp) = solve(&per_point);
    assert_eq!(out_pp.status, SolveStatus::Solved);
    let v_sh = ltr_violations(&m, &shared, &x0, &w, &seq_sh, lim);
    let v_pp = ltr_violations(&m, &per_point, &x0, &w, &seq_pp, lim);
    let worst = v_pp.iter().cloned().fold(0.0, f64::max);
    assert!(worst > 1e-3, "the case must violate the limit: {v_pp:?}");
    assert!(
        (out_pp.slack - worst).abs() < 1e-5,
        "reported slack {} vs worst violation {worst}",
        out_pp.slack
    );
    // shared: the last points exceed the limit (within limit + eps, free); per point they hold it
    let late = |v: &[f64]| v[v.len() - 3..].iter().sum::<f64>();
    assert!(out_sh.slack > 1.0 && late(&v_sh) > 1e-3, "shared {v_sh:?}");
    assert!(late(&v_pp) < 1e-6, "per point {v_pp:?}");
    let (sum_sh, sum_pp): (f64, f64) = (v_sh.iter().sum(), v_pp.iter().sum());
    assert!(
        sum_pp < 0.9 * sum_sh,
        "total violation per point {sum_pp} vs shared {sum_sh}"
    );
    // and without any violation both forms give the same first move
    let x_calm = DVector::zeros(4);
    let w_calm = DVector::from_vec(vec![p.wind_force(60.0 / 3.6), 0.0]);
    let calm = |s: &MpcSettings| {
        Mpc::new(m.clone(), s.clone())
            .unwrap()
            .solve(&input(&x_calm, &w_calm, &u_prev, &y_ref, &off))
    };
    let (a, b) = (calm(&shared), calm(&per_point));
    assert!((a.slack, b.slack) == (0.0, 0.0) || (a.slack < 1e-9 && b.slack < 1e-9));
    assert!((a.u[0] - b.u[0]).abs() < 1e-6, "{} vs {}", a.u[0], b.u[0]);
}

/// Closed loop on the model itself with a wind step; returns the applied inputs.
fn run(
    mpc: &mut Mpc,
    m: &PredictionModel,
    steps: usize,
    x: &mut DVector<f64>,
    u: &mut DVector<f64>,
    k0: usize,
) -> Vec<DVector<f64>> {
    let p = TruckParams::default();
    let y_ref = DVector::zeros(2);
    let off = DVector::zeros(1);
    let mut us = Vec::new();
    for k in k0..k0 + steps {
        let vw = if k >= 5 { 220.0 / 3.6 } else { 0.0 };
        let w = DVector::from_vec(vec![p.wind_force(vw), 0.0]);
        let out = mpc.solve(&input(x, &w, u, &y_ref, &off));
        *u = out.u.clone();
        let (xn, _) = step(m, x, u, &w);
        *x = xn;
        us.push(out.u);
    }
    us
}

#[test]
fn clone_and_serde_give_identical_solutions() {
    let p = TruckParams::default();
    let m = afs_model(&p, 0.05);
    let mut mpc = Mpc::new(m.clone(), afs_settings()).unwrap();
    let mut x = DVector::zeros(4);
    let mut u = DVector::zeros(1);
    run(&mut mpc, &m, 15, &mut x, &mut u, 0);
    let mut copy = mpc.clone();
    let json = serde_json::to_string(&mpc).unwrap();
    let mut restored: Mpc = serde_json::from_str(&json).unwrap();
    let bytes = postcard::to_allocvec(&mpc).unwrap();
    let mut restored_pc: Mpc = postcard::from_bytes(&bytes).unwrap();
    let (mut x1, mut u1) = (x.clone(), u.clone());
    let (mut x2, mut u2) = (x.clone(), u.clone());
    let (mut x3, mut u3) = (x.clone(), u.clone());
    let a = run(&mut mpc, &m, 20, &mut x, &mut u, 15);
    let b = run(&mut copy, &m, 20, &mut x1, &mut u1, 15);
    let c = run(&mut restored, &m, 20, &mut x2, &mut u2, 15);
    let d = run(&mut restored_pc, &m, 20, &mut x3, &mut u3, 15);
    for k in 0..a.len() {
        assert_eq!(
            a[k][0].to_bits(),
            b[k][0].to_bits(),
            "clone differs at step {k}"
        );
        assert_eq!(
            a[k][0].to_bits(),
            c[k][0].to_bits(),
            "serde_json differs at step {k}"
        );
        assert_eq!(
            a[k][0].to_bits(),
            d[k][0].to_bits(),
            "postcard differs at step {k}"
        );
    }
    assert!(
        a.iter().any(|u| u[0].abs() > 1e-3),
        "the run must actually steer"
    );
}

#[test]
fn nan_input_fails_with_finite_fallback() {
    let p = TruckParams::default();
    let s = afs_settings();
    let mut mpc = Mpc::new(afs_model(&p, 0.05), s.clone()).unwrap();
    let x0 = DVector::from_vec(vec![f64::NAN, 0.0, 0.0, 0.0]);
    let w = DVector::zeros(2);
    let u_prev = DVector::from_vec(vec![0.5]); // beyond 20 deg: the fallback clamps it
    let y_ref = DVector::zeros(2);
    let off = DVector::zeros(1);
    let out = mpc.solve(&input(&x0, &w, &u_prev, &y_ref, &off));
    assert_eq!(out.status, SolveStatus::Failed);
    assert_eq!(out.u[0], s.u_max[0]);
    // NaN u_prev and wrong sizes: still finite
    let u_nan = DVector::from_vec(vec![f64::NAN]);
    let x_ok = DVector::zeros(4);
    let out = mpc.solve(&input(&x_ok, &w, &u_nan, &y_ref, &off));
    assert_eq!(out.status, SolveStatus::Failed);
    assert!(out.u[0].is_finite());
    let w_short = DVector::zeros(1);
    let out = mpc.solve(&input(&x_ok, &w_short, &u_prev, &y_ref, &off));
    assert_eq!(out.status, SolveStatus::Failed);
    // and a good input afterwards solves again
    let u0 = DVector::zeros(1);
    let out = mpc.solve(&input(&x_ok, &w, &u0, &y_ref, &off));
    assert_eq!(out.status, SolveStatus::Solved);
}

#[test]
fn bad_settings_are_rejected() {
    let p = TruckParams::default();
    let m = afs_model(&p, 0.05);
    let mut s = afs_settings();
    s.hc = 21;
    assert!(Mpc::new(m.clone(), s).is_err());
    let mut s = afs_settings();
    s.soft_limits = vec![(2, 1.0)];
    assert!(Mpc::new(m.clone(), s).is_err());
    let mut s = afs_settings();
    s.u_max = vec![f64::INFINITY];
    assert!(Mpc::new(m.clone(), s).is_err());
    let mut bad = m.clone();
    bad.d = DMatrix::zeros(3, 1);
    assert!(Mpc::new(bad, afs_settings()).is_err());
}

#[test]
fn ars_dbc_solves_with_three_inputs() {
    let p = TruckParams::default();
    let m = ars_dbc_model(&p, 0.05);
    let s = ars_dbc_settings();
    let mut mpc = Mpc::new(m, s.clone()).unwrap();
    let x0 = DVector::zeros(6);
    let w = DVector::from_vec(vec![0.05, p.wind_force(10.0), 10f64.to_radians()]);
    let u_prev = DVector::zeros(3);
    let y_ref = DVector::from_vec(vec![10.0, 0.0]);
    let off = DVector::zeros(3);
    let out = mpc.solve(&input(&x0, &w, &u_prev, &y_ref, &off));
    assert_eq!(out.status, SolveStatus::Solved);
    for j in 0..3 {
        assert!(out.u[j].abs() <= s.du_max[j] * s.ts + 1e-7);
    }
}

#[test]
fn singular_hessian_still_solves() {
    // no move weight and no tracking weight on phi: P_uu is only positive semidefinite in general; the
    // module then keeps Clarabel's static regularization and skips the shift
    let p = TruckParams::default();
    let mut s = afs_settings();
    s.r_du = vec![0.0];
    s.q_y = vec![0.0, 0.0];
    s.slack_quadratic = 0.0;
    let mut mpc = Mpc::new(afs_model(&p, 0.05), s.clone()).unwrap();
    let (x0, w) = wind_state(&p, 220.0 / 3.6);
    let z1 = DVector::zeros(1);
    let y_ref = DVector::zeros(2);
    let out = mpc.solve(&input(&x0, &w, &z1, &y_ref, &z1));
    assert_ne!(out.status, SolveStatus::Failed);
    assert!(out.u[0].abs() <= s.du_max[0] * s.ts + 1e-7);
}

#[test]
fn mpc_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Mpc>();
}

/// The shortcuts (`SolverTuning::unconstrained_shortcut`: the unconstrained optimum, or the last
/// active set certified by its KKT conditions, instead of a Clarabel call) give Clarabel's optimum:
/// along closed loops of the fixture models under a wind step, a sine wind and a bank (constraints
/// inactive, then held active for many samples, then changing), every certified first move of the
/// shipped MPC is within 1e-6 of the input range of a Clarabel-every-step reference solved to 1e-10:
/// that is the reference's accuracy (measured 1e-7 on the ARS+DBC loop, where weakly active rows leave
/// an interior point furthest off); the certified moves' exactness is checked against an exact solver,
/// quadprog, to 1e-9 of the range in tests/test_bench_smoke.py. The samples Clarabel solves at the
/// shipped 1e-8 stay within the 1e-4 of `bench_qp_solvers`. Both
/// shortcuts are taken (counted: the unconstrained optimum where `Qp::shift_is_optimal` holds for the
/// step's data, the active-set certificate where it does not and no Clarabel iteration ran), and
/// Clarabel still solves the samples where the active set changes.
#[test]
fn shortcuts_give_clarabels_optimum() {
    use fmu_controller::mpc::qp::Qp;
    use fmu_controller::mpc::SolverTuning;
    let p = TruckParams::default();
    let reference = SolverTuning {
        tol: 1e-10,
        unconstrained_shortcut: false,
        ..SolverTuning::clarabel_defaults()
    };
    let mut ars2 = ars_dbc_settings();
    ars2.per_point_slack = true;
    let mut afs_pp = afs_settings();
    afs_pp.per_point_slack = true;
    let cases = [
        ("AFS", afs_model(&p, 0.05), afs_settings()),
        ("AFS, per-point slack", afs_model(&p, 0.05), afs_pp),
        ("ARS+DBC", ars_dbc_model(&p, 0.05), ars_dbc_settings()),
        ("ARS+DBC, per-point slack", ars_dbc_model(&p, 0.05), ars2),
    ];
    for (name, m, s) in cases {
        let nu = m.b.ncols();
        let ars = nu == 3;
        let mut fast = Mpc::new(m.clone(), s.clone()).unwrap();
        let mut slow = Mpc::with_tuning(m.clone(), s.clone(), reference.clone()).unwrap();
        let qp = Qp::new(&m, &s);
        let (mut x, mut u) = (DVector::zeros(m.a.nrows()), DVector::zeros(nu));
        let off = DVector::zeros(nu);
        let y_ref = DVector::zeros(2);
        let (mut unconstrained, mut certified, mut clarabel) = (0, 0, 0);
        // worst first-move difference / range: certified samples, Clarabel samples
        let (mut worst_cert, mut worst_clarabel): (f64, f64) = (0.0, 0.0);
        for k in 0..400 {
            let t = k as f64 * s.ts;
            let vw = match t {
                t if t < 1.0 => 0.0,
                t if t < 8.0 => 200.0 / 3.6,
                t => (120.0 + 60.0 * (1.5 * t).sin()) / 3.6,
            };
            let bank = if t >= 12.0 { 6f64.to_radians() } else { 0.0 };
            let w = if ars {
                DVector::from_vec(vec![0.0, p.wind_force(vw), bank])
            } else {
                DVector::from_vec(vec![p.wind_force(vw), bank])
            };
            let i = input(&x, &w, &u, &y_ref, &off);
            let (a, b) = (fast.solve(&i), slow.solve(&i));
            assert_eq!(a.status, SolveStatus::Solved, "{name}, step {k}");
            let diff = (0..nu)
                .map(|j| (a.u[j] - b.u[j]).abs() / (s.u_max[j] - s.u_min[j]))
                .fold(0.0, f64::max);
            if a.iterations == 0 {
                worst_cert = worst_cert.max(diff);
                let u_ref = DVector::from_fn(nu, |j, _| qp.rate_reference(j, u[j], 0.0));
                let mut qv = vec![0.0; qp.n_u + qp.n_eps];
                let mut bv = vec![0.0; qp.m()];
                qp.fill(&x, &w, &y_ref, &u, &u_ref, &off, &mut qv, &mut bv);
                if qp.shift_is_optimal(&bv) {
                    unconstrained += 1;
                } else {
                    certified += 1;
                }
            } else {
                worst_clarabel = worst_clarabel.max(diff);
                clarabel += 1;
            }
            u = b.u.clone();
            let (xn, _) = step(&m, &x, &u, &w);
            x = xn;
        }
        println!(
            "{name}: {unconstrained} unconstrained, {certified} certified, {clarabel} by Clarabel; \
             max |u_fast - u_ref| / range: shortcuts {worst_cert:.1e}, Clarabel (tol 1e-8) {worst_clarabel:.1e}"
        );
        assert!(worst_cert <= 1e-6, "{name}: shortcuts {worst_cert:.2e}");
        assert!(
            worst_clarabel <= 1e-4,
            "{name}: Clarabel {worst_clarabel:.2e}"
        );
        assert!(unconstrained > 0 && certified > 0 && clarabel > 0, "{name}");
    }
}
