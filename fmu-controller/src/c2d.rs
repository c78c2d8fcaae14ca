//! Zero-order-hold discretization by the matrix exponential.
//!
//! For x' = A x + B u with u held over [t, t + h]:
//! x(t + h) = A_d x(t) + B_d u(t), where exp([[A, B], [0, 0]] h) = [[A_d, B_d], [0, I]]
//! (Van Loan's block form; nalgebra's `exp` is a scaled-and-squared Pade approximant).

use nalgebra::DMatrix;

/// (A_d, B_d) of the ZOH discretization of (A, B) for the step `h` [s].
pub fn c2d(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut mm = DMatrix::zeros(n + m, n + m);
    mm.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    mm.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = mm.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar analytic result: x' = -a x + b u gives A_d = e^{-a h}, B_d = b (1 - e^{-a h}) / a.
    #[test]
    fn scalar_matches_analytic() {
        let a = DMatrix::from_element(1, 1, -3.0);
        let b = DMatrix::from_element(1, 1, 2.0);
        let (ad, bd) = c2d(&a, &b, 0.05);
        let e = (-3.0f64 * 0.05).exp();
        assert!((ad[(0, 0)] - e).abs() < 1e-14);
        assert!((bd[(0, 0)] - 2.0 * (1.0 - e) / 3.0).abs() < 1e-14);
    }

    /// Double integrator: A_d = [[1, h], [0, 1]], B_d = [h^2/2, h].
    #[test]
    fn double_integrator() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let h = 0.1;
        let (ad, bd) = c2d(&a, &b, h);
        assert!((ad[(0, 1)] - h).abs() < 1e-14 && (ad[(0, 0)] - 1.0).abs() < 1e-14);
        assert!((bd[(0, 0)] - h * h / 2.0).abs() < 1e-14 && (bd[(1, 0)] - h).abs() < 1e-14);
    }
}
