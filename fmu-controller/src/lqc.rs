//! LQ control with integral action on the LTR error (paper eqs. 31-37, discretized at Ts).
//!
//! The paper's continuous form (eq. 32: J = int eps' Q1 eps + w~' Q2 w~ + u~' R u~, with the
//! integral state w' = eps = r - y, r = 0) is posed here directly in discrete time, as the control design
//! asks: with x_k the model state at the sample, u_k the held input (ZOH over Ts) and
//! LTR_k = C x_k + D u_k,
//!
//!   x_{k+1} = A_d x_k + B_d u_k,   z_{k+1} = z_k + Ts LTR_k            (integral of the error)
//!   J = sum_k Q1 LTR_k^2 + Q2 z_k^2 + R u_k^2
//!     = sum_k xa' Q xa + 2 xa' S u + u' (R + Q1 D'D) u,   xa = [x; z],
//!   Q = [[Q1 C'C, 0], [0, Q2]],  S = [Q1 C' D; 0],
//!
//! whose optimum u_k = -K xa_k comes from the discrete Riccati equation ([`crate::dare`]); K
//! replaces eq. 33's K_opt (state and integral parts together) and the observer supplies x_hat
//! (eqs. 35-37 merge into u = -K [x_hat; z]). Units: LTR dimensionless, z in s, u in rad, so
//! Q1 (Table 2: 10) is per LTR^2, Q2 (5) per (LTR s)^2 and R (2) per rad^2.
//!
//! Anti-windup: conditional integration, the integral is frozen while the total command (LQC
//! plus DRC) is at its limit.

use crate::c2d::c2d;
use crate::dare::{solve_dare, DareSolution};
use crate::inplace::{copy_vec, mul_into};
use crate::linear_model::LinearModel;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The discrete LQ design (matrices of the DARE and its solution).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LqcDesign {
    pub ts: f64,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub s: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// u = -K [x; z] (1 x 5).
    pub k: DMatrix<f64>,
    /// LTR row used by the integrator: C (1 x 4), D (scalar, of the controlled input).
    pub c: DMatrix<f64>,
    pub d: f64,
}

impl LqcDesign {
    /// Design for the single input `input` of `lm` (front steer for AFS).
    pub fn new(
        lm: &LinearModel,
        input: usize,
        ts: f64,
        q1: f64,
        q2: f64,
        r: f64,
    ) -> Result<LqcDesign, String> {
        if !(q1 >= 0.0 && q2 >= 0.0 && r > 0.0 && ts > 0.0) {
            return Err(format!(
                "LQC: need Q1, Q2 >= 0, R > 0, Ts > 0 (got {q1}, {q2}, {r}, {ts})"
            ));
        }
        let n = lm.a.nrows();
        let bu = lm.b.columns(input, 1).into_owned();
        let (ad, bd) = c2d(&lm.a, &bu, ts);
        let c = lm.c_ltr.clone();
        let d = lm.d_ltr[(0, input)];
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&ad);
        a.view_mut((n, 0), (1, n)).copy_from(&(&c * ts));
        a[(n, n)] = 1.0;
        let mut b = DMatrix::zeros(n + 1, 1);
        b.view_mut((0, 0), (n, 1)).copy_from(&bd);
        b[(n, 0)] = ts * d;
        let mut cz = DMatrix::zeros(1, n + 1);
        cz.view_mut((0, 0), (1, n)).copy_from(&c);
        let mut q = cz.transpose() * &cz * q1;
        q[(n, n)] += q2;
        let s = cz.transpose() * (q1 * d);
        let rm = DMatrix::from_element(1, 1, r + q1 * d * d);
        let DareSolution { p, k, .. } =
            solve_dare(&a, &b, &q, &rm, &s).map_err(|e| format!("LQC: {e}"))?;
        Ok(LqcDesign {
            ts,
            a,
            b,
            q,
            r: rm,
            s,
            p,
            k,
            c,
            d,
        })
    }
}

/// General discrete LQ servo, the same construction for several inputs and outputs (used for
/// ARS+DBC): x+ = A_d x + B_d u, performance outputs e = C_z x + D_z u weighted by diag(q_z),
/// integrated outputs zeta+ = zeta + Ts (C_i x + D_i u) weighted by diag(q_i), inputs by
/// diag(r). Augmented xa = [x; zeta]: Q = [[C_z' Q_z C_z, 0], [0, Q_i]], S = [C_z' Q_z D_z; 0],
/// R~ = R + D_z' Q_z D_z, K from the DARE, u = -K xa.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ServoDesign {
    pub ts: f64,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub s: DMatrix<f64>,
    pub p: DMatrix<f64>,
    pub k: DMatrix<f64>,
    /// Number of integral states.
    pub n_int: usize,
    /// The steady-state target per unit disturbance ([`steady_target`]): [x_ss; u_ss] = T w
    /// ((n + m) x n_w; 0 x 0 when the servo regulates to x = 0, u = 0).
    pub target: DMatrix<f64>,
}

impl ServoDesign {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ad: &DMatrix<f64>,
        bd: &DMatrix<f64>,
        cz: &DMatrix<f64>,
        dz: &DMatrix<f64>,
        qz: &[f64],
        ci: &DMatrix<f64>,
        di: &DMatrix<f64>,
        qi: &[f64],
        r: &[f64],
        ts: f64,
    ) -> Result<ServoDesign, String> {
        let (n, m, ni) = (ad.nrows(), bd.ncols(), ci.nrows());
        if qz.len() != cz.nrows() || qi.len() != ni || r.len() != m {
            return Err("LQ servo: weight sizes do not match".into());
        }
        if qz.iter().chain(qi).any(|w| !(w.is_finite() && *w >= 0.0))
            || r.iter().any(|w| !(w.is_finite() && *w > 0.0))
        {
            return Err("LQ servo: need weights >= 0 and input weights > 0".into());
        }
        let mut a = DMatrix::zeros(n + ni, n + ni);
        a.view_mut((0, 0), (n, n)).copy_from(ad);
        a.view_mut((n, 0), (ni, n)).copy_from(&(ci * ts));
        for k in 0..ni {
            a[(n + k, n + k)] = 1.0;
        }
        let mut b = DMatrix::zeros(n + ni, m);
        b.view_mut((0, 0), (n, m)).copy_from(bd);
        b.view_mut((n, 0), (ni, m)).copy_from(&(di * ts));
        let qzm = DMatrix::from_diagonal(&DVector::from_column_slice(qz));
        let mut cza = DMatrix::zeros(cz.nrows(), n + ni);
        cza.view_mut((0, 0), (cz.nrows(), n)).copy_from(cz);
        let mut q = cza.transpose() * &qzm * &cza;
        for k in 0..ni {
            q[(n + k, n + k)] += qi[k];
        }
        let s = cza.transpose() * &qzm * dz;
        let rm =
            DMatrix::from_diagonal(&DVector::from_column_slice(r)) + dz.transpose() * &qzm * dz;
        let DareSolution { p, k, .. } =
            solve_dare(&a, &b, &q, &rm, &s).map_err(|e| format!("LQ servo: {e}"))?;
        Ok(ServoDesign {
            ts,
            a,
            b,
            q,
            r: rm,
            s,
            p,
            k,
            n_int: ni,
            target: DMatrix::zeros(0, 0),
        })
    }
}

/// The steady state a servo should hold under a constant disturbance w (the "target
/// calculation" of offset-free control), as a linear map: [x_ss; u_ss] = T w.
///
/// The continuous model x' = A x + B u + B_w w has, for a given w, a family of equilibria
/// (0 = A x + B u + B_w w, with the equality rows `fix` x = 0 added: the tracked outputs at
/// their reference). Of these the target is the one of least steady cost
///   (C_z x + D_z u + D_zw w)' Q_z (C_z x + D_z u + D_zw w) + u' R u,
/// the servo's own stage weights. The KKT system of this equality-constrained least squares,
///   [H   E'] [v]   [-F w]        H = 2 (M' Q_z M + blkdiag(0, R)),  M = [C_z D_z],
///   [E   0 ] [l] = [-G w],       F = 2 M' Q_z D_zw,  E = [[A B]; [fix 0]],  G = [B_w; 0],
/// is solved once per design for the unit disturbances (columns of T). Without it the servo
/// regulates towards x = 0, which is no equilibrium on a banked road or in a steady crosswind
/// (the body leans, the tyres carry the side force): it then holds the lane only through its
/// integral action, whose large steady value (S3's 10 deg bank: about 13 m s) winds further up
/// whenever the truck is pushed far off the lane, and then steers it back at its LTR limit.
/// `fix` selects the states held at zero (the lane error); the rows of T are the extended
/// model's states then its inputs.
#[allow(clippy::too_many_arguments)]
pub fn steady_target(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    bw: &DMatrix<f64>,
    fix: &DMatrix<f64>,
    cz: &DMatrix<f64>,
    dz: &DMatrix<f64>,
    dzw: &DMatrix<f64>,
    qz: &[f64],
    r: &[f64],
) -> Result<DMatrix<f64>, String> {
    let (n, m, nw, nf) = (a.nrows(), b.ncols(), bw.ncols(), fix.nrows());
    let nv = n + m;
    let nc = n + nf;
    let mut mz = DMatrix::zeros(cz.nrows(), nv);
    mz.view_mut((0, 0), (cz.nrows(), n)).copy_from(cz);
    mz.view_mut((0, n), (cz.nrows(), m)).copy_from(dz);
    let qzm = DMatrix::from_diagonal(&DVector::from_column_slice(qz));
    let mut h = mz.transpose() * &qzm * &mz * 2.0;
    for k in 0..m {
        h[(n + k, n + k)] += 2.0 * r[k];
    }
    let f = mz.transpose() * &qzm * dzw * 2.0;
    let mut kkt = DMatrix::zeros(nv + nc, nv + nc);
    kkt.view_mut((0, 0), (nv, nv)).copy_from(&h);
    let mut e = DMatrix::zeros(nc, nv);
    e.view_mut((0, 0), (n, n)).copy_from(a);
    e.view_mut((0, n), (n, m)).copy_from(b);
    e.view_mut((n, 0), (nf, n)).copy_from(fix);
    kkt.view_mut((nv, 0), (nc, nv)).copy_from(&e);
    kkt.view_mut((0, nv), (nv, nc)).copy_from(&e.transpose());
    let mut rhs = DMatrix::zeros(nv + nc, nw);
    rhs.view_mut((0, 0), (nv, nw)).copy_from(&(-f));
    rhs.view_mut((nv, 0), (n, nw)).copy_from(&(-bw));
    let sol = kkt
        .lu()
        .solve(&rhs)
        .ok_or_else(|| "steady target: the KKT system is singular".to_string())?;
    let t = sol.rows(0, nv).into_owned();
    if t.iter().any(|v| !v.is_finite()) {
        return Err("steady target: not finite".into());
    }
    Ok(t)
}

/// The running LQ servo: design (shared, immutable) and integral states.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct Servo {
    pub design: Arc<ServoDesign>,
    pub z: DVector<f64>,
}

impl Clone for Servo {
    fn clone(&self) -> Self {
        Servo {
            design: self.design.clone(),
            z: self.z.clone(),
        }
    }

    /// Into the existing buffer (the FMI layer's per-step backup): no allocation.
    fn clone_from(&mut self, source: &Self) {
        let Servo { design, z } = source;
        self.design.clone_from(design);
        copy_vec(&mut self.z, z);
    }
}

/// Largest augmented state of the servo's feedback (the ARS+DBC model's 6 states, the
/// integrators and room to spare).
const NA_MAX: usize = 16;

impl Servo {
    pub fn new(design: impl Into<Arc<ServoDesign>>) -> Servo {
        let design = design.into();
        Servo {
            z: DVector::zeros(design.n_int),
            design,
        }
    }

    /// u = -K [x_err; z].
    pub fn feedback(&self, x_err: &DVector<f64>) -> DVector<f64> {
        let mut u = DVector::zeros(self.design.k.nrows());
        self.feedback_into(x_err.as_slice(), u.as_mut_slice());
        u
    }

    /// [`Servo::feedback`] into `u` (`K.nrows()` values), without heap allocation.
    pub fn feedback_into(&self, x_err: &[f64], u: &mut [f64]) {
        let n = x_err.len();
        let na = n + self.z.len();
        assert!(na <= NA_MAX, "servo state of {na} > {NA_MAX}");
        let mut xa = [0.0; NA_MAX];
        xa[..n].copy_from_slice(x_err);
        xa[n..na].copy_from_slice(self.z.as_slice());
        let mut kx = [0.0; NA_MAX];
        mul_into(&self.design.k, &xa[..na], &mut kx);
        for (ui, v) in u.iter_mut().zip(&kx[..self.design.k.nrows()]) {
            *ui = -v;
        }
    }

    /// The steady target ([`steady_target`]) for the disturbance `w`, written into `x_ss` (the
    /// design's states) and `u_ss` (its inputs) without heap allocation; zeros when the design
    /// has no target.
    pub fn target_into(&self, w: &[f64], x_ss: &mut [f64], u_ss: &mut [f64]) {
        let t = &self.design.target;
        let (n, m) = (x_ss.len(), u_ss.len());
        x_ss.fill(0.0);
        u_ss.fill(0.0);
        if t.nrows() != n + m || t.ncols() != w.len() {
            return;
        }
        for (i, v) in x_ss.iter_mut().chain(u_ss.iter_mut()).enumerate() {
            *v = (0..w.len()).map(|j| t[(i, j)] * w[j]).sum();
        }
    }

    /// Integrate the tracked errors over one sample unless saturated (anti-windup).
    pub fn integrate(&mut self, err: &DVector<f64>, saturated: bool) {
        self.integrate_with(err.as_slice(), saturated)
    }

    /// [`Servo::integrate`] on a slice, without heap allocation.
    pub fn integrate_with(&mut self, err: &[f64], saturated: bool) {
        if !saturated && err.iter().all(|e| e.is_finite()) && err.len() == self.z.len() {
            let ts = self.design.ts;
            for (z, e) in self.z.iter_mut().zip(err) {
                *z += e * ts;
            }
        }
    }
}

/// The running LQC: design (shared, immutable) and integral state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lqc {
    pub design: Arc<LqcDesign>,
    pub z: f64,
}

impl Lqc {
    pub fn new(design: impl Into<Arc<LqcDesign>>) -> Lqc {
        Lqc {
            design: design.into(),
            z: 0.0,
        }
    }

    /// The feedback u = -K [x_hat; z] at a sample.
    pub fn feedback(&self, x_hat: &DVector<f64>) -> f64 {
        self.feedback_of(x_hat.as_slice())
    }

    /// [`Lqc::feedback`] on a slice, without heap allocation.
    pub fn feedback_of(&self, x_hat: &[f64]) -> f64 {
        let n = x_hat.len();
        assert!(n < NA_MAX, "LQC state of {n} >= {NA_MAX}");
        let mut xa = [0.0; NA_MAX];
        xa[..n].copy_from_slice(x_hat);
        xa[n] = self.z;
        let mut kx = [0.0; 1];
        mul_into(&self.design.k, &xa[..n + 1], &mut kx);
        -kx[0]
    }

    /// Integrate the LTR error over one sample unless the command is saturated (anti-windup).
    pub fn integrate(&mut self, ltr: f64, saturated: bool) {
        if !saturated && ltr.is_finite() {
            self.z += self.design.ts * ltr;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dare::residual;
    use crate::linear_model::input;
    use crate::observer::place::eigenvalues;
    use crate::vehicle::Vehicle;

    fn design() -> LqcDesign {
        let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap();
        LqcDesign::new(&lm, input::DELTA_F, 0.05, 10.0, 5.0, 2.0).unwrap()
    }

    #[test]
    fn riccati_residual_is_zero_and_closed_loop_stable() {
        let d = design();
        let res = residual(&d.a, &d.b, &d.q, &d.r, &d.s, &d.p).unwrap();
        assert!(res.norm() < 1e-9 * d.p.norm(), "{}", res.norm());
        let rho = eigenvalues(&(&d.a - &d.b * &d.k))
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        assert!(rho < 1.0, "{rho}");
        // P symmetric positive definite
        assert!((&d.p - d.p.transpose()).norm() < 1e-12 * d.p.norm());
        assert!(d.p.clone().cholesky().is_some());
    }

    /// The gain from an independent algorithm: the Riccati difference equation iterated from
    /// P = Q until it stops changing (value iteration of the finite-horizon LQ problem with the
    /// cross term S), K = (R + B'PB)^-1 (B'PA + S'); the structured doubling of `dare` must give
    /// the same K. (scipy's solve_discrete_are on the Rust problem: tests/test_oracles_scipy.py;
    /// the problem itself built from the parameters in numpy: tests/test_oracle_linear_model.py.)
    #[test]
    fn gain_equals_the_iterated_riccati_recursion() {
        let d = design();
        let (a, b, q, r, s) = (&d.a, &d.b, &d.q, &d.r, &d.s);
        let mut p = q.clone();
        let mut k = DMatrix::zeros(1, a.nrows());
        for it in 0..200_000 {
            let g = r + b.transpose() * &p * b;
            let h = b.transpose() * &p * a + s.transpose();
            let k_new = g.clone().try_inverse().unwrap() * &h;
            let p_new = a.transpose() * &p * a - h.transpose() * &k_new + q;
            let dp = (&p_new - &p).norm();
            p = p_new;
            k = k_new;
            if dp <= 1e-13 * p.norm() {
                assert!(it > 10, "converged suspiciously fast");
                break;
            }
        }
        assert!(
            (&k - &d.k).norm() <= 1e-8 * d.k.norm(),
            "iterated K = {k} vs DARE K = {}",
            d.k
        );
        assert!((&p - &d.p).norm() <= 1e-8 * d.p.norm());
    }

    /// The general servo with one input and LTR as both the weighted and the integrated output
    /// is the AFS design (two constructions, one gain).
    #[test]
    fn general_servo_reduces_to_the_afs_design() {
        let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap();
        let d = design();
        let bu = lm.b.columns(0, 1).into_owned();
        let (ad, bd) = c2d(&lm.a, &bu, 0.05);
        let dz = lm.d_ltr.columns(0, 1).into_owned();
        let sd = ServoDesign::new(
            &ad,
            &bd,
            &lm.c_ltr,
            &dz,
            &[10.0],
            &lm.c_ltr,
            &dz,
            &[5.0],
            &[2.0],
            0.05,
        )
        .unwrap();
        assert!(
            (&sd.k - &d.k).norm() < 1e-9 * d.k.norm(),
            "{} vs {}",
            sd.k,
            d.k
        );
    }

    /// Integral action: on the linear model with a constant wind (state known, no DRC) the
    /// LQC drives LTR to zero.
    #[test]
    fn integral_action_removes_a_constant_disturbance_offset() {
        let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap();
        let d = design();
        let mut lqc = Lqc::new(d.clone());
        let (ad, bu) = c2d(&lm.a, &lm.b.columns(0, 1).into_owned(), 0.05);
        let (_, bw) = c2d(&lm.a, &lm.bw, 0.05);
        let w = DVector::from_column_slice(&[40_000.0, 0.0, 0.0]);
        let mut x = DVector::zeros(4);
        let mut ltr = 0.0;
        for _ in 0..400 {
            let u = lqc.feedback(&x);
            let uv = DVector::from_element(1, u);
            ltr = (&lm.c_ltr * &x)[0] + lm.d_ltr[0] * u + (&lm.dw_ltr * &w)[0];
            lqc.integrate(ltr, false);
            x = &ad * &x + &bu * uv + &bw * &w;
        }
        assert!(ltr.abs() < 1e-6, "{ltr}");
    }

    /// The steady target of the ARS+DBC servo's problem (rear steer and brake differential, lane
    /// error held at zero): each column is an equilibrium of the continuous extended model under
    /// its unit disturbance, and the least-cost one. Optimality is checked by a second method: the
    /// equilibria are v = v_0 + N a with N a basis of the constraints' null space (SVD), and the
    /// cost's gradient along N must vanish at the target (it is a convex quadratic in a).
    #[test]
    fn steady_target_is_the_least_cost_equilibrium() {
        let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap();
        let (ae, be, bwe) = lm.extended();
        let n = ae.nrows();
        let b = be.select_columns(&[input::DELTA_R, input::T_RL]);
        let mut cz = DMatrix::zeros(2, n);
        cz[(0, 4)] = 1.0;
        cz.view_mut((1, 0), (1, 4)).copy_from(&lm.c_ltr);
        let mut dz = DMatrix::zeros(2, 2);
        dz[(1, 0)] = lm.d_ltr[(0, input::DELTA_R)];
        dz[(1, 1)] = lm.d_ltr[(0, input::T_RL)];
        let mut dzw = DMatrix::zeros(2, 3);
        dzw.view_mut((1, 0), (1, 3)).copy_from(&lm.dw_ltr);
        let mut fix = DMatrix::zeros(1, n);
        fix[(0, 4)] = 1.0;
        let (qz, r) = ([0.00521, 5.0], [5.0, 5e-6]);
        let t = steady_target(&ae, &b, &bwe, &fix, &cz, &dz, &dzw, &qz, &r).unwrap();
        assert_eq!((t.nrows(), t.ncols()), (n + 2, 3));
        // the constraints E v = -G w and their null space
        let mut e = DMatrix::zeros(n + 1, n + 2);
        e.view_mut((0, 0), (n, n)).copy_from(&ae);
        e.view_mut((0, n), (n, 2)).copy_from(&b);
        e.view_mut((n, 0), (1, n)).copy_from(&fix);
        // null space of E: the eigenvectors of E'E (square, so all of them) of zero eigenvalue;
        // E's rows are scaled to 1 first, its entries span ten decades
        let mut en = e.clone();
        for mut row in en.row_iter_mut() {
            let s = row.norm();
            row /= s;
        }
        let eig = (en.transpose() * &en).symmetric_eigen();
        let lmax = eig.eigenvalues.max();
        let null: Vec<_> = (0..n + 2)
            .filter(|&k| eig.eigenvalues[k] < 1e-12 * lmax)
            .map(|k| eig.eigenvectors.column(k).into_owned())
            .collect();
        // one free direction: the brake differential, with the side slip and rear steer that
        // balance its yaw moment
        assert_eq!(null.len(), 1, "the equilibria form a one-parameter family");
        let mut mz = DMatrix::zeros(2, n + 2);
        mz.view_mut((0, 0), (2, n)).copy_from(&cz);
        mz.view_mut((0, n), (2, 2)).copy_from(&dz);
        for j in 0..3 {
            let v = t.column(j).into_owned();
            let mut w = DVector::zeros(3);
            w[j] = 1.0;
            let mut g = DVector::zeros(n + 1);
            g.rows_mut(0, n).copy_from(&(&bwe * &w));
            let res = &e * &v + &g;
            assert!(
                res.norm() <= 1e-9 * (g.norm() + 1.0),
                "column {j}: residual {}",
                res.norm()
            );
            // gradient of (Mv + D_zw w)' Q (Mv + D_zw w) + u' R u along the null space
            let z = &mz * &v + &dzw * &w;
            let mut grad =
                mz.transpose() * DVector::from_vec(vec![qz[0] * z[0], qz[1] * z[1]]) * 2.0;
            grad[n] += 2.0 * r[0] * v[n];
            grad[n + 1] += 2.0 * r[1] * v[n + 1];
            for nv in &null {
                let d = grad.dot(nv);
                // relative to the size of the gradient's terms
                let scale =
                    (mz.transpose() * z.abs()).norm() + r[0] * v[n].abs() + r[1] * v[n + 1].abs();
                assert!(
                    d.abs() <= 1e-8 * scale.max(1e-300),
                    "column {j}: gradient {d} along the family"
                );
            }
        }
        // a crosswind to the left needs a steady input; the lane error is held at zero
        assert!(t.column(0).rows(n, 2).norm() > 0.0);
        assert!(t.row(4).norm() < 1e-9);
    }
}
