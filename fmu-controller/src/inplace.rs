//! Heap-free matrix-vector products for the step path: nalgebra's own kernel (`mul_to`, the
//! `gemm` that `&m * &x` runs) writing into a caller's buffer, so a step gives the same bits as
//! the allocating expressions it replaces, without a temporary `DVector` per product.

use nalgebra::{DMatrix, DVector, DVectorView, DVectorViewMut};

/// `out = m x` (`out` holds `m.nrows()` values, `x` `m.ncols()`).
pub fn mul_into(m: &DMatrix<f64>, x: &[f64], out: &mut [f64]) {
    let xv = DVectorView::from_slice(x, m.ncols());
    let mut ov = DVectorViewMut::from_slice(&mut out[..m.nrows()], m.nrows());
    m.mul_to(&xv, &mut ov);
}

/// Make `v` a vector of length `n` (reallocated only when its length differs).
pub fn ensure_len(v: &mut DVector<f64>, n: usize) {
    if v.len() != n {
        *v = DVector::zeros(n);
    }
}

/// Copy `src` into `dst`, reusing `dst`'s buffer when the lengths agree.
pub fn copy_vec(dst: &mut DVector<f64>, src: &DVector<f64>) {
    if dst.len() == src.len() {
        dst.copy_from(src);
    } else {
        *dst = src.clone();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bits as `&m * &x` (the kernel is nalgebra's), for the shapes of the step path.
    #[test]
    fn mul_into_equals_the_operator_bit_for_bit() {
        for (r, c) in [(4, 9), (9, 9), (9, 4), (1, 4), (41, 7)] {
            let m = DMatrix::from_fn(r, c, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin() * 1e3);
            let x = DVector::from_fn(c, |i, _| (i as f64 * 1.3).cos() / 7.0);
            let want = &m * &x;
            let mut out = vec![0.0; r];
            mul_into(&m, x.as_slice(), &mut out);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&out), bits(want.as_slice()), "{r} x {c}");
        }
    }
}
