//! Optimality certificate for a guessed active set: when the rows that bound the last solution
//! bound this step's as well (a steady disturbance holding the same input at its limit, the same
//! LTR points at the soft limit), the optimum follows from one small linear solve, and its KKT
//! conditions are checked before it is used; when the check fails, Clarabel solves the step.
//!
//! The shifted QP of [`super::qp`] is `min 1/2 d'Pd + q_c'd  s.t.  A d <= b'` with `P` positive
//! definite (the input block by the move weights, the slacks by `rho2 > 0`) and the fixed `q_c`.
//! For a working set `W` of rows held at equality, the KKT system
//!
//! ```text
//! P d + q_c + A_W' lam = 0,   A_W d = b'_W
//! ```
//!
//! gives, with `h0 = P^-1 q_c`, `H = P^-1 A'` and `S = A P^-1 A'` (all fixed, computed once per design):
//!
//! ```text
//! d = -h0 - H_W lam,   S_WW lam = -(b'_W + (A h0)_W),   slack_j = b'_j + (A h0)_j + S_jW lam  (every row j)
//! ```
//!
//! `d` is the QP's optimum exactly when the multipliers are nonnegative (dual feasibility) and every
//! row's slack is nonnegative (primal feasibility); stationarity and complementarity hold by
//! construction. `P` positive definite makes that optimum unique, so a passed check returns the same
//! point Clarabel converges to (Clarabel stops within its tolerance of it). The tolerances of the check
//! are rounding-level (`1e-10` relative), far below Clarabel's `1e-8`.
//!
//! Repairs: where the check fails, one row changes and the check runs again, up to a given number of
//! times: the most violated row (relative to its scale) enters, or, when every row is feasible, the row
//! with the most negative multiplier leaves. This is the step of a primal-dual active-set method, with
//! no claim of convergence: only a set that passes the check is used, and Clarabel solves the step
//! otherwise. It turns the samples where one limit starts or stops binding (an LTR point entering the
//! horizon, the steer leaving its rate limit) into certified ones.
//!
//! Cost: `S_WW` is at most `n x n` (a working set of more than `n` rows, or a singular `S_WW`, is
//! left to Clarabel), so a check costs one Cholesky of at most `n^3 / 6` flops and the `m |W|` slack
//! check: a few microseconds at the shipped sizes, against 9-12 interior-point iterations of 20-45 us. `S` is
//! `m x m`; designs with more than [`MAX_ROWS`] rows skip the certificate.

use nalgebra::DMatrix;

use super::qp::Qp;

/// Largest row count for which `S` (`m^2` values) is kept: 4.6 MB at the limit.
pub const MAX_ROWS: usize = 768;

/// Relative tolerance of the feasibility and sign checks (rounding level).
const TOL: f64 = 1e-10;

/// The fixed matrices of the certificate and its per-step buffers (no heap allocation per step).
pub(crate) struct Certificate {
    /// `S = A P^-1 A'` (m x m)
    s: DMatrix<f64>,
    /// `H = P^-1 A'` (n x m)
    h: DMatrix<f64>,
    /// `h0 = P^-1 q_c` (n) and `A h0` (m)
    h0: Vec<f64>,
    ah0: Vec<f64>,
    /// buffers: the working set's rows, `S_WW` and its factor (n x n, row-major), `lam`
    rows: Vec<usize>,
    l: Vec<f64>,
    lam: Vec<f64>,
}

impl Certificate {
    /// The certificate for `qp` with the constant linear term `q_c` (`None` if `P` is not positive
    /// definite or the QP has more than [`MAX_ROWS`] rows).
    pub fn new(qp: &Qp, q_c: &[f64]) -> Option<Certificate> {
        let (n, m) = (qp.a.ncols(), qp.a.nrows());
        if !qp.p_definite() || m > MAX_ROWS {
            return None;
        }
        let chol = qp.p.clone().cholesky()?;
        let h = chol.solve(&qp.a.transpose());
        let s = &qp.a * &h;
        let h0 = chol.solve(&nalgebra::DVector::from_column_slice(q_c));
        let ah0 = &qp.a * &h0;
        Some(Certificate {
            s,
            h,
            h0: h0.as_slice().to_vec(),
            ah0: ah0.as_slice().to_vec(),
            rows: Vec::with_capacity(m),
            l: vec![0.0; n * n],
            lam: vec![0.0; n],
        })
    }

    /// The optimum `d` for the working set `active` (one flag per row) and this step's `b'`, written
    /// into `d`, if it passes the KKT check, allowing up to `repairs` changes of the set on the way:
    /// where the check fails, the most violated row joins the set (primal infeasibility first) or the
    /// row with the most negative multiplier leaves it, and the check runs again. `active` is left at
    /// the last set tried (the certified one on success); `false` and `d` untouched when no set
    /// passed.
    pub fn try_solve(
        &mut self,
        active: &mut [bool],
        b: &[f64],
        d: &mut [f64],
        repairs: usize,
    ) -> bool {
        let (n, m) = (self.h.nrows(), self.s.nrows());
        if active.len() != m || b.len() != m || d.len() != n {
            return false;
        }
        for _ in 0..=repairs {
            match self.check(active, b) {
                Check::Optimal => {
                    self.write_d(d);
                    return true;
                }
                Check::Enter(j) => active[j] = true,
                Check::Leave(j) => active[j] = false,
                Check::Fail => return false,
            }
        }
        false
    }

    /// One KKT check of the working set `active` (module docs): the multipliers `lam` are left in
    /// the buffer for [`Certificate::write_d`].
    fn check(&mut self, active: &[bool], b: &[f64]) -> Check {
        let n = self.h.nrows();
        self.rows.clear();
        self.rows.extend(
            active
                .iter()
                .enumerate()
                .filter(|(_, a)| **a)
                .map(|(i, _)| i),
        );
        let k = self.rows.len();
        if k > n {
            return Check::Fail;
        }
        let (rows, l, lam) = (&self.rows, &mut self.l, &mut self.lam);
        for (i, &ri) in rows.iter().enumerate() {
            for (j, &rj) in rows.iter().enumerate().take(i + 1) {
                l[i * n + j] = self.s[(ri, rj)];
            }
            lam[i] = -(b[ri] + self.ah0[ri]);
        }
        if !cholesky_lower(l, n, k) {
            return Check::Fail;
        }
        cholesky_solve(l, n, k, &mut lam[..k]);
        if lam[..k].iter().any(|v| !v.is_finite()) {
            return Check::Fail;
        }
        // primal feasibility of every row: the most violated one (relative to its scale) enters
        let mut enter: Option<(usize, f64)> = None;
        for (j, (&bj, &aj)) in b.iter().zip(&self.ah0).enumerate() {
            let (mut slack, mut scale) = (bj + aj, bj.abs() + aj.abs());
            for (i, &ri) in rows.iter().enumerate() {
                let t = self.s[(j, ri)] * lam[i];
                slack += t;
                scale += t.abs();
            }
            let v = -slack / (1.0 + scale);
            if !v.is_finite() {
                return Check::Fail;
            }
            if v > TOL && enter.is_none_or(|(_, w)| v > w) {
                enter = Some((j, v));
            }
        }
        if let Some((j, _)) = enter {
            // an active row can only be violated by rounding: nothing to change
            return if active[j] {
                Check::Fail
            } else {
                Check::Enter(j)
            };
        }
        // dual feasibility: the most negative multiplier leaves
        let lam_max = lam[..k].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let (i_min, v_min) =
            lam[..k].iter().enumerate().fold(
                (0, 0.0),
                |(ia, va), (i, &v)| if v < va { (i, v) } else { (ia, va) },
            );
        if v_min < -TOL * (1.0 + lam_max) {
            return Check::Leave(rows[i_min]);
        }
        Check::Optimal
    }

    /// `d = -h0 - H_W lam` from the last [`Certificate::check`].
    fn write_d(&self, d: &mut [f64]) {
        for (r, dr) in d.iter_mut().enumerate() {
            let mut v = -self.h0[r];
            for (i, &ri) in self.rows.iter().enumerate() {
                v -= self.h[(r, ri)] * self.lam[i];
            }
            *dr = v;
        }
    }
}

/// The outcome of one KKT check of a working set.
enum Check {
    Optimal,
    /// row `j` is violated most: add it
    Enter(usize),
    /// row `j` has the most negative multiplier: drop it
    Leave(usize),
    /// not decidable here (too many rows, a singular `S_WW`, non-finite values): Clarabel solves
    Fail,
}

/// In-place Cholesky `A = L L'` of the leading `k x k` block of the row-major `n`-stride buffer `a`
/// (lower triangle read and overwritten; false if the block is not numerically positive definite).
/// Written out because nalgebra's factorization takes an owned matrix of the exact size, and the
/// working set's size changes from step to step while a step may not allocate.
fn cholesky_lower(a: &mut [f64], n: usize, k: usize) -> bool {
    for j in 0..k {
        let mut djj = a[j * n + j];
        for p in 0..j {
            djj -= a[j * n + p] * a[j * n + p];
        }
        if !djj.is_finite() || djj <= 1e-14 * a[j * n + j].abs() {
            return false;
        }
        let ljj = djj.sqrt();
        a[j * n + j] = ljj;
        for i in j + 1..k {
            let mut v = a[i * n + j];
            for p in 0..j {
                v -= a[i * n + p] * a[j * n + p];
            }
            a[i * n + j] = v / ljj;
        }
    }
    true
}

/// Solve `L L' x = r` in place with the factor of [`cholesky_lower`].
fn cholesky_solve(l: &[f64], n: usize, k: usize, x: &mut [f64]) {
    for i in 0..k {
        let mut v = x[i];
        for p in 0..i {
            v -= l[i * n + p] * x[p];
        }
        x[i] = v / l[i * n + i];
    }
    for i in (0..k).rev() {
        let mut v = x[i];
        for p in i + 1..k {
            v -= l[p * n + i] * x[p];
        }
        x[i] = v / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place factor and solve against nalgebra's on random SPD blocks inside a larger buffer.
    #[test]
    fn cholesky_matches_nalgebra() {
        let n = 9;
        for k in 1..=n {
            let g = DMatrix::from_fn(k, k, |i, j| ((i * 13 + j * 7 + k) as f64 * 0.61).sin());
            let a = &g * g.transpose() + DMatrix::identity(k, k) * 0.1;
            let r = nalgebra::DVector::from_fn(k, |i, _| (i as f64 * 0.9).cos() * 3.0);
            let want = a.clone().cholesky().unwrap().solve(&r);
            let mut buf = vec![f64::NAN; n * n];
            for i in 0..k {
                for j in 0..=i {
                    buf[i * n + j] = a[(i, j)];
                }
            }
            assert!(cholesky_lower(&mut buf, n, k));
            let mut x = r.as_slice().to_vec();
            cholesky_solve(&buf, n, k, &mut x);
            for i in 0..k {
                assert!(
                    (x[i] - want[i]).abs() <= 1e-12 * (1.0 + want[i].abs()),
                    "k {k}"
                );
            }
        }
        let mut not_pd = vec![1.0, 0.0, 2.0, 1.0];
        assert!(!cholesky_lower(&mut not_pd, 2, 2));
    }
}
