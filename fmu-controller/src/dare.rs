//! Discrete algebraic Riccati equation (written here; no Rust crate solves it):
//!
//!   A' P A - P - (A' P B + S) (R + B' P B)^-1 (B' P A + S') + Q = 0,
//!   K = (R + B' P B)^-1 (B' P A + S'),  u = -K x minimises sum x'Qx + 2 x'S u + u'R u,
//!
//! the same form as scipy.linalg.solve_discrete_are(a, b, q, r, s=s).
//!
//! Method: the cross term is removed (A_ = A - B R^-1 S', Q_ = Q - S R^-1 S'), then the
//! structured doubling algorithm (Chu, Fan, Lin 2005; quadratic convergence):
//!   A_0 = A_, G_0 = B R^-1 B', H_0 = Q_;  W = I + G_k H_k,
//!   A_{k+1} = A_k W^-1 A_k,  G_{k+1} = G_k + A_k W^-1 G_k A_k',  H_{k+1} = H_k + A_k' H_k W^-1 A_k,
//! H_k -> P. Iterates until the relative change is below 1e-15 (at most 200 doublings), then
//! checks the residual of the original equation and that A - B K is Schur stable.

use crate::observer::place::eigenvalues;
use nalgebra::DMatrix;

/// Solution of the DARE.
#[derive(Debug, Clone)]
pub struct DareSolution {
    pub p: DMatrix<f64>,
    pub k: DMatrix<f64>,
    /// Residual norm of the DARE relative to max(1, ||P||).
    pub residual: f64,
    pub iterations: usize,
    /// Spectral radius of A - B K.
    pub rho: f64,
}

/// The DARE residual A'PA - P - (A'PB + S)(R + B'PB)^-1(B'PA + S') + Q.
pub fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let g = (r + b.transpose() * p * b).try_inverse()?;
    let t = a.transpose() * p * b + s;
    Some(a.transpose() * p * a - p - &t * g * t.transpose() + q)
}

/// Solve the DARE; error if the data are inconsistent, the iteration fails or the result does
/// not satisfy the equation (relative residual below 1e-9) or does not stabilise.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Result<DareSolution, String> {
    solve_dare_tol(a, b, q, r, s, 1e-9)
}

/// [`solve_dare`] with the accepted relative residual `tol` (the Kalman filter's DARE spans more
/// decades than the LQ's: its covariances run from 1e-12 to 1, and 1e-6 of the largest is far
/// below what moves its gain).
pub fn solve_dare_tol(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &DMatrix<f64>,
    tol: f64,
) -> Result<DareSolution, String> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n
        || b.nrows() != n
        || q.shape() != (n, n)
        || r.shape() != (m, m)
        || s.shape() != (n, m)
    {
        return Err("DARE: inconsistent matrix sizes".into());
    }
    if [a, b, q, r, s]
        .iter()
        .any(|x| x.iter().any(|v| !v.is_finite()))
    {
        return Err("DARE: non-finite data".into());
    }
    let rinv = r
        .clone()
        .cholesky()
        .ok_or("DARE: R is not positive definite")?
        .inverse();
    let mut ak = a - b * &rinv * s.transpose();
    let mut gk = b * &rinv * b.transpose();
    let mut hk = q - s * &rinv * s.transpose();
    hk = (&hk + hk.transpose()) * 0.5;
    let id = DMatrix::<f64>::identity(n, n);
    let mut iterations = 0;
    for it in 1..=200 {
        iterations = it;
        let w = &id + &gk * &hk;
        let lu = w.lu();
        let wi_a = lu.solve(&ak).ok_or("DARE: doubling step singular")?;
        let wi_g = lu.solve(&gk).ok_or("DARE: doubling step singular")?;
        let a_next = &ak * &wi_a;
        let g_next = &gk + &ak * &wi_g * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &wi_a;
        let change = (&h_next - &hk).norm();
        let scale = h_next.norm().max(1e-300);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(
                "DARE: the doubling iteration diverged (not stabilisable/detectable?)".into(),
            );
        }
        if change <= 1e-15 * scale {
            break;
        }
    }
    let p = hk;
    let k = (r + b.transpose() * &p * b)
        .try_inverse()
        .ok_or("DARE: R + B'PB singular")?
        * (b.transpose() * &p * a + s.transpose());
    let res = residual(a, b, q, r, s, &p).ok_or("DARE: R + B'PB singular")?;
    let residual = res.norm() / p.norm().max(1.0);
    let rho = eigenvalues(&(a - b * &k))
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    if residual.is_nan() || residual >= tol {
        return Err(format!("DARE: residual {residual:e} too large"));
    }
    if rho.is_nan() || rho >= 1.0 {
        return Err(format!(
            "DARE: closed loop not stable (spectral radius {rho})"
        ));
    }
    Ok(DareSolution {
        p,
        k,
        residual,
        iterations,
        rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar DARE, analytic: a^2 p - p - a^2 p^2 b^2 / (r + b^2 p) + q = 0 is the quadratic
    /// b^2 p^2 + (r - a^2 r - q b^2) p - q r = 0.
    #[test]
    fn scalar_matches_the_quadratic_root() {
        let (a, b, q, r) = (1.2, 0.5, 2.0, 0.3);
        let m = |x: f64| DMatrix::from_element(1, 1, x);
        let sol = solve_dare(&m(a), &m(b), &m(q), &m(r), &m(0.0)).unwrap();
        let bb = b * b;
        let c1 = r - a * a * r - q * bb;
        let p = (-c1 + (c1 * c1 + 4.0 * bb * q * r).sqrt()) / (2.0 * bb);
        assert!(
            (sol.p[(0, 0)] - p).abs() < 1e-12 * p,
            "{} vs {p}",
            sol.p[(0, 0)]
        );
        assert!((sol.k[(0, 0)] - a * b * p / (r + bb * p)).abs() < 1e-12);
    }

    /// With a cross term: the problem with S equals the one without it after the standard
    /// change of variables (an independent route through the same optimum).
    #[test]
    fn cross_term_equals_the_transformed_problem() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.005, 0.1]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.3]);
        let d = 0.2;
        let q = c.transpose() * &c;
        let s = c.transpose() * d;
        let r = DMatrix::from_element(1, 1, 0.5 + d * d);
        let sol = solve_dare(&a, &b, &q, &r, &s).unwrap();
        let ri = 1.0 / r[(0, 0)];
        let a2 = &a - &b * &s.transpose() * ri;
        let q2 = &q - &s * &s.transpose() * ri;
        let sol2 = solve_dare(&a2, &b, &q2, &r, &DMatrix::zeros(2, 1)).unwrap();
        assert!((&sol.p - &sol2.p).norm() < 1e-10 * sol.p.norm());
        assert!(sol.residual < 1e-12 && sol.rho < 1.0);
    }

    #[test]
    fn unstabilisable_is_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[1.5, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        assert!(solve_dare(&a, &b, &q, &r, &DMatrix::zeros(2, 1)).is_err());
    }
}
