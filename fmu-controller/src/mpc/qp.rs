//! The MPC problem of the paper's eqs. 41-42 written as one convex QP in Clarabel's form
//!
//! ```text
//! minimize 1/2 z' P z + q' z   subject to   A z + s = b,  s >= 0   (i.e. A z <= b row by row)
//! ```
//!
//! Decision variable `z = [u(k); ..; u(k+Hc-1); eps]`: the inputs themselves (not their moves; the design
//! notes measured the `u` form 10-15 % faster in Clarabel) and the slacks `eps >= 0` of the soft output
//! limits: one shared by every horizon point (the paper's eq. 42), or one per horizon point
//! (`MpcSettings::per_point_slack`).
//!
//! Why per point: with one shared slack, a violation the inputs cannot avoid at the first points (a
//! driver's steer pulse has already loaded the outer wheels; |LTR| is 1.3 and the roll inertia keeps it
//! there for the next 0.1 s) sets `eps` to that violation, and every later point may then go up to
//! `limit + eps` at no extra cost: the limit is inert for the rest of the horizon, just when it matters.
//! With one slack per point each point pays for its own violation, so the MPC still pulls the later
//! points back to the limit. The penalty is `sum_i (rho2 eps_i^2 + rho1 eps_i)`.
//!
//! Cost (eq. 41 plus the slack penalty), with `Y = Phi x0 + G U + Psi w` from [`super::condense`],
//! `Qb = I_Hp (x) diag(S_q)`, `Rb = I_Hc (x) diag(S_r)` and the move operator `dU = Dl U - E0 u_prev`
//! (`Dl`: identity blocks on the diagonal, `-I` blocks below it; `E0 = [I; 0; ..]`):
//!
//! ```text
//! J = (G U + f)' Qb (G U + f) + (Dl U - E0 u_prev)' Rb (Dl U - E0 u_prev) + rho2 eps^2 + rho1 eps,
//! f = Phi x0 + Psi w - 1 (x) y_ref
//! ```
//!
//! so, dropping the constant, `P_uu = 2 (G' Qb G + Dl' Rb Dl)`, `P_ee = 2 rho2`,
//! `q_u = 2 G' Qb f - 2 Dl' Rb E0 u_prev`, `q_e = rho1`.
//!
//! Constraints (every row finite, so Clarabel's data update is never refused; eq. 42):
//!
//! ```text
//!  U            <= 1 (x) (u_max - u_off)          input upper bound on the total u + u_off
//! -U            <= -1 (x) (u_min - u_off)         input lower bound
//!  Dl U         <= 1 (x) du_max ts + E0 u_ref     move bound (first move relative to u_ref)
//! -Dl U         <= 1 (x) du_max ts - E0 u_ref
//!  G_s U - eps  <= lim - f_s                      soft output limits, y_s = G_s U + f_s, f_s = Phi_s x0 + Psi_s w
//! -G_s U - eps  <= lim + f_s                      (eps: the point's slack, or the shared one)
//!  -eps         <= 0                              one row per slack
//! ```
//!
//! `u_ref` is `u_prev` unless the input bounds moved so far (through `u_off`) that no first move within the
//! rate limit reaches them; then it is pulled to the nearest point that keeps the QP feasible (see
//! `rate_reference`): the input bound wins over the rate bound. The soft rows are always feasible through
//! `eps`, so the QP is always feasible.
//!
//! Shift to the unconstrained optimum: the per-step linear term `q_u` is large when the disturbance is
//! (it carries `f' Qb G`), and so is the optimal objective `1/2 z'Pz + q'z`, which has no constant term;
//! Clarabel's relative duality-gap test (`gap / |objective| < tol`) then stops with a first move off by
//! up to 2e-3 rad at tol 1e-6 (measured by `bench_mpc`). So the QP is solved in `d = z - z_c` with
//! `z_c = [-P_uu^-1 q_u; 0]` (the unconstrained minimizer, `P_uu` positive definite whenever every
//! `S_r > 0`, via a fixed Cholesky factor): `1/2 d'Pd + q_c'd` with `q_c = [0; rho1 1]` (exactly, since
//! `q_u + P_uu z_c,u = 0`) and `A d <= b - A z_c`. The objective now only measures what the constraints
//! cost, both gap tests become meaningful, the per-step `q` equals the canonical one the solver was built
//! with (see [`super::solver`]), and `z = z_c + d`. If `P_uu` is singular the shift is zero.

use nalgebra::{Cholesky, DMatrix, DVector, DVectorViewMut, Dyn};

use crate::inplace::mul_into;

use super::condense::Prediction;
use super::{MpcSettings, PredictionModel};

/// The fixed QP matrices and the affine maps that give `q` and `b` from the per-step data.
/// [`Mpc`](super::Mpc) builds one per design; public so that the very QPs the MPC solves can be
/// rebuilt outside it (`Qp::new` from the same model and settings) and handed to other solvers for
/// comparison (the `qp_trace` tool).
#[derive(Clone, Debug)]
pub struct Qp {
    /// number of inputs per move
    pub nu: usize,
    /// `Hc * nu` (input part of `z`)
    pub n_u: usize,
    /// number of slacks (1, or `Hp` with `per_point_slack`): `z` has `n_u + n_eps` entries
    pub n_eps: usize,
    /// full symmetric `P`, `(n_u + n_eps)^2`
    pub p: DMatrix<f64>,
    /// constraint matrix, `m x (n_u + n_eps)`
    pub a: DMatrix<f64>,
    /// `q_u = q_x x0 + q_w w + q_r y_ref + q_up u_prev`
    q_x: DMatrix<f64>,
    q_w: DMatrix<f64>,
    q_r: DMatrix<f64>,
    q_up: DMatrix<f64>,
    /// linear slack weight (each slack's entry of `q`)
    pub q_eps: f64,
    /// Cholesky factor of `P_uu` for the shift (None if `P_uu` is not positive definite)
    p_uu_chol: Option<Cholesky<f64, Dyn>>,
    /// soft rows: `f_s = phi_s x0 + psi_s w`, limit per row
    phi_s: DMatrix<f64>,
    psi_s: DMatrix<f64>,
    lim_s: Vec<f64>,
    /// per-input move bound `du_max * ts`
    du_step: Vec<f64>,
    /// bounds on the total input `u + u_offset`
    pub u_min: Vec<f64>,
    pub u_max: Vec<f64>,
}

impl Qp {
    /// Builds the QP for `model` and `settings` (both validated by the caller).
    pub fn new(model: &PredictionModel, s: &MpcSettings) -> Qp {
        let nu = model.b.ncols();
        let ny = model.c.nrows();
        let (hp, hc) = (s.hp, s.hc);
        let n_u = hc * nu;
        let n_eps = if s.per_point_slack { hp } else { 1 };
        let nz = n_u + n_eps;
        let pred = Prediction::new(model, hp, hc);

        // gtq = G' Qb (rows of G scaled by the output weight)
        let mut gq = pred.g.clone();
        for (r, mut row) in gq.row_iter_mut().enumerate() {
            row *= s.q_y[r % ny];
        }
        let gtq = gq.transpose();

        // move operator Dl and Dl' Rb
        let mut dl = DMatrix::<f64>::identity(n_u, n_u);
        for k in nu..n_u {
            dl[(k, k - nu)] = -1.0;
        }
        let mut rb_dl = dl.clone();
        for (r, mut row) in rb_dl.row_iter_mut().enumerate() {
            row *= s.r_du[r % nu];
        }
        let dlt_rb_dl = dl.transpose() * &rb_dl;

        let mut p = DMatrix::zeros(nz, nz);
        let puu = (&gtq * &pred.g + &dlt_rb_dl) * 2.0;
        p.view_mut((0, 0), (n_u, n_u)).copy_from(&puu);
        // exact symmetry (Clarabel reads the upper triangle only; keep the full matrix symmetric for tests)
        let pt = p.transpose();
        p = (p + pt) * 0.5;
        for e in 0..n_eps {
            p[(n_u + e, n_u + e)] = 2.0 * s.slack_quadratic;
        }

        let q_x = &gtq * &pred.phi * 2.0;
        let q_w = &gtq * &pred.psi * 2.0;
        let mut q_r = DMatrix::zeros(n_u, ny);
        for i in 0..hp {
            q_r -= gtq.columns(i * ny, ny) * 2.0;
        }
        // Dl' Rb E0 = the first nu columns of Dl' Rb
        let dlt_rb =
            dl.transpose() * DMatrix::from_diagonal(&DVector::from_fn(n_u, |r, _| s.r_du[r % nu]));
        let q_up = dlt_rb.columns(0, nu) * -2.0;

        // soft rows in horizon order: for i = 1..Hp, for each soft limit
        let ns = s.soft_limits.len();
        let nsh = ns * hp;
        let nx = model.a.nrows();
        let nw = model.e.ncols();
        let mut g_s = DMatrix::zeros(nsh, n_u);
        let mut phi_s = DMatrix::zeros(nsh, nx);
        let mut psi_s = DMatrix::zeros(nsh, nw);
        let mut lim_s = Vec::with_capacity(nsh);
        for i in 0..hp {
            for (k, &(idx, lim)) in s.soft_limits.iter().enumerate() {
                let r = i * ns + k;
                let src = i * ny + idx;
                g_s.row_mut(r).copy_from(&pred.g.row(src));
                phi_s.row_mut(r).copy_from(&pred.phi.row(src));
                psi_s.row_mut(r).copy_from(&pred.psi.row(src));
                lim_s.push(lim);
            }
        }

        let m = 4 * n_u + 2 * nsh + n_eps;
        let mut a = DMatrix::zeros(m, nz);
        let eye = DMatrix::<f64>::identity(n_u, n_u);
        a.view_mut((0, 0), (n_u, n_u)).copy_from(&eye);
        a.view_mut((n_u, 0), (n_u, n_u)).copy_from(&(-&eye));
        a.view_mut((2 * n_u, 0), (n_u, n_u)).copy_from(&dl);
        a.view_mut((3 * n_u, 0), (n_u, n_u)).copy_from(&(-&dl));
        let r0 = 4 * n_u;
        a.view_mut((r0, 0), (nsh, n_u)).copy_from(&g_s);
        a.view_mut((r0 + nsh, 0), (nsh, n_u)).copy_from(&(-&g_s));
        // the slack of soft row r (horizon point r / ns): its own, or the shared one
        let eps_col = |r: usize| n_u + if n_eps == 1 { 0 } else { r / ns };
        for r in 0..nsh {
            a[(r0 + r, eps_col(r))] = -1.0;
            a[(r0 + nsh + r, eps_col(r))] = -1.0;
        }
        for e in 0..n_eps {
            a[(r0 + 2 * nsh + e, n_u + e)] = -1.0;
        }

        let p_uu_chol = Cholesky::new(p.view((0, 0), (n_u, n_u)).into_owned());
        Qp {
            p_uu_chol,
            nu,
            n_u,
            n_eps,
            p,
            a,
            q_x,
            q_w,
            q_r,
            q_up,
            q_eps: s.slack_linear,
            phi_s,
            psi_s,
            lim_s,
            du_step: s.du_max.iter().map(|d| d * s.ts).collect(),
            u_min: s.u_min.clone(),
            u_max: s.u_max.clone(),
        }
    }

    /// `P` positive definite (P_uu has a Cholesky factor and the slack has a quadratic weight): the
    /// condition under which Clarabel's static regularization may safely be switched off.
    pub fn p_definite(&self) -> bool {
        self.p_uu_chol.is_some() && self.p[(self.n_u, self.n_u)] > 0.0
    }

    /// Whether `d = 0`, i.e. `z = z_c` (the unconstrained minimizer), is the exact optimum of the
    /// shifted QP whose right-hand side [`Qp::fill_with`] wrote into `b`: it is when the shift exists
    /// and `A z_c <= b` holds row by row (`b - A z_c >= 0`). KKT at `d = 0`: the gradient is
    /// `q_c = [0; rho1 1]`; every slack sits at 0 on its row `-eps <= 0`, whose multiplier `rho1 >= 0`
    /// cancels it, and every other row gets the multiplier 0 (stationarity, dual feasibility and
    /// complementarity hold exactly). `P` is positive definite on the inputs, so this is the optimum
    /// (unique in `u`, and in the slacks too when `rho2 > 0`; with `rho2 = 0` the slacks' cost
    /// `rho1 eps` is minimized at 0 as well).
    pub fn shift_is_optimal(&self, b: &[f64]) -> bool {
        self.p_uu_chol.is_some() && b.iter().all(|&r| r >= 0.0)
    }

    /// Number of constraint rows.
    pub fn m(&self) -> usize {
        self.a.nrows()
    }

    /// Lower and upper bound on the MPC part `u` of input `j`: `u_min - u_off <= u <= u_max - u_off`.
    pub fn bounds(&self, j: usize, u_off: f64) -> (f64, f64) {
        (self.u_min[j] - u_off, self.u_max[j] - u_off)
    }

    /// The input sequence `z_c + d` of a solution `d` of the shifted QP, clamped onto the input bounds
    /// (`u_off` the per-input offset), into `seq` (`n_u` values); returns the largest slack of `d`.
    pub fn solution_into(&self, zc: &[f64], d: &[f64], u_off: &[f64], seq: &mut [f64]) -> f64 {
        for (k, x) in seq.iter_mut().enumerate().take(self.n_u) {
            let j = k % self.nu;
            let (lo, hi) = self.bounds(j, u_off[j]);
            *x = (zc[k] + d[k]).clamp(lo, hi);
        }
        d[self.n_u..].iter().fold(0.0f64, |a, &e| a.max(e))
    }

    /// The reference of the first move: `u_prev`, pulled into `[lo - du, hi + du]` so that a first move
    /// within the rate limit can always reach the input bounds (else the QP would be infeasible).
    pub fn rate_reference(&self, j: usize, u_prev: f64, u_off: f64) -> f64 {
        let (lo, hi) = self.bounds(j, u_off);
        let du = self.du_step[j];
        u_prev.clamp(lo - du, hi + du)
    }

    /// Fills `q` (length `n_u + n_eps`) and `b` (length `m`) of the shifted QP from the per-step data and
    /// returns the shift `z_c` (the solution is `z = z_c + d`); `u_ref` from [`Qp::rate_reference`].
    #[allow(clippy::too_many_arguments)]
    pub fn fill(
        &self,
        x0: &DVector<f64>,
        w: &DVector<f64>,
        y_ref: &DVector<f64>,
        u_prev: &DVector<f64>,
        u_ref: &DVector<f64>,
        u_off: &DVector<f64>,
        q: &mut [f64],
        b: &mut [f64],
    ) -> DVector<f64> {
        let mut work = QpWork::new(self);
        let data = StepData {
            x0: x0.as_slice(),
            w: w.as_slice(),
            y_ref: y_ref.as_slice(),
            u_prev: u_prev.as_slice(),
            u_ref: u_ref.as_slice(),
            u_off: u_off.as_slice(),
        };
        self.fill_with(&data, q, b, &mut work);
        DVector::from_column_slice(&work.zc)
    }

    /// [`Qp::fill`] with the buffers of `work` (made by [`QpWork::new`] for this QP): no heap
    /// allocation; the shift `z_c` is left in `work.zc`. The same bits as the matrix expressions
    /// q_u = q_x x0 + q_w w + q_r y_ref + q_up u_prev, z_c = -P_uu^-1 q_u, b - A z_c.
    pub fn fill_with(&self, d: &StepData, q: &mut [f64], b: &mut [f64], work: &mut QpWork) {
        let n_u = self.n_u;
        let QpWork { t, qu, zc, az, fs } = work;
        mul_into(&self.q_x, d.x0, qu);
        mul_into(&self.q_w, d.w, &mut t[0]);
        mul_into(&self.q_r, d.y_ref, &mut t[1]);
        mul_into(&self.q_up, d.u_prev, &mut t[2]);
        for i in 0..n_u {
            qu[i] = qu[i] + t[0][i] + t[1][i] + t[2][i];
        }
        self.fill_b_with(d.x0, d.w, d.u_ref, d.u_off, b, fs);
        zc.fill(0.0);
        match &self.p_uu_chol {
            Some(ch) => {
                let mut sol = DVectorViewMut::from_slice(&mut qu[..], n_u);
                ch.solve_mut(&mut sol);
                for i in 0..n_u {
                    zc[i] = -qu[i];
                }
                q[..n_u].fill(0.0);
                mul_into(&self.a, zc, az);
                for (bi, ai) in b.iter_mut().zip(az.iter()) {
                    *bi -= ai;
                }
            }
            None => q[..n_u].copy_from_slice(qu),
        }
        q[n_u..].fill(self.q_eps);
    }

    /// Fills `b` (length `m`) from the per-step data; `u_ref` from [`Qp::rate_reference`].
    pub fn fill_b(
        &self,
        x0: &DVector<f64>,
        w: &DVector<f64>,
        u_ref: &DVector<f64>,
        u_off: &DVector<f64>,
        b: &mut [f64],
    ) {
        let mut fs = [vec![0.0; self.lim_s.len()], vec![0.0; self.lim_s.len()]];
        self.fill_b_with(
            x0.as_slice(),
            w.as_slice(),
            u_ref.as_slice(),
            u_off.as_slice(),
            b,
            &mut fs,
        );
    }

    /// [`Qp::fill_b`] with two buffers of the soft-row count for f_s = phi_s x0 + psi_s w.
    fn fill_b_with(
        &self,
        x0: &[f64],
        w: &[f64],
        u_ref: &[f64],
        u_off: &[f64],
        b: &mut [f64],
        fs: &mut [Vec<f64>; 2],
    ) {
        let (nu, n_u) = (self.nu, self.n_u);
        for k in 0..n_u {
            let j = k % nu;
            let (lo, hi) = self.bounds(j, u_off[j]);
            b[k] = hi;
            b[n_u + k] = -lo;
            let first = if k < nu { u_ref[j] } else { 0.0 };
            b[2 * n_u + k] = self.du_step[j] + first;
            b[3 * n_u + k] = self.du_step[j] - first;
        }
        let [fx, fw] = fs;
        mul_into(&self.phi_s, x0, fx);
        mul_into(&self.psi_s, w, fw);
        let nsh = self.lim_s.len();
        let r0 = 4 * n_u;
        for r in 0..nsh {
            let f = fx[r] + fw[r];
            b[r0 + r] = self.lim_s[r] - f;
            b[r0 + nsh + r] = self.lim_s[r] + f;
        }
        b[r0 + 2 * nsh..].fill(0.0);
    }
}

/// The per-step data of [`Qp::fill_with`] (the fields of `MpcInput` and the rate reference).
pub struct StepData<'a> {
    pub x0: &'a [f64],
    pub w: &'a [f64],
    pub y_ref: &'a [f64],
    pub u_prev: &'a [f64],
    pub u_ref: &'a [f64],
    pub u_off: &'a [f64],
}

/// Buffers of [`Qp::fill_with`], sized for one QP.
#[derive(Clone, Debug)]
pub struct QpWork {
    t: [Vec<f64>; 3],
    qu: Vec<f64>,
    /// The shift z_c of the last fill (`n_u + n_eps`).
    pub zc: Vec<f64>,
    az: Vec<f64>,
    fs: [Vec<f64>; 2],
}

impl QpWork {
    pub fn new(qp: &Qp) -> QpWork {
        let n = qp.n_u;
        let nsh = qp.lim_s.len();
        QpWork {
            t: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            qu: vec![0.0; n],
            zc: vec![0.0; n + qp.n_eps],
            az: vec![0.0; qp.m()],
            fs: [vec![0.0; nsh], vec![0.0; nsh]],
        }
    }
}
