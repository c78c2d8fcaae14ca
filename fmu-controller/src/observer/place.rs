//! Multi-input pole placement: find a real K with eig(A - B K) = the requested poles.
//! (No Rust crate does this; written here.) For an observer use the dual: L = place(A^T, C^T)^T.
//!
//! Method: eigenvector parametrisation with the orthogonalising iteration of Kautsky, Nichols and
//! Van Dooren (KNV 1985, "method 0", the one scipy's `place_poles` also starts from):
//! 1. For each pole lambda_i the closed-loop eigenvector must satisfy (lambda_i I - A) v_i = B h_i
//!    for some h_i, i.e. v_i lies in S_i = the v-part of the null space of [lambda_i I - A, -B]
//!    (dimension m = rank B when (A, B) is controllable).
//! 2. Choose each v_i in S_i as orthogonal as possible to the others: v_i = S_i c with c the top
//!    right singular vector of (I - Q Q^H) S_i, Q an orthonormal basis of the other vectors. A
//!    conjugate pair uses v and conj(v), so the result stays real; conj(v) of the previous sweep
//!    counts among the others, which keeps Re v and Im v independent. Repeat a few sweeps.
//! 3. Then (A - B K) V = V Lambda gives K = B^+ (A V - V Lambda) V^-1 (exact since every column
//!    of A V - V Lambda = -B h_i lies in range B). The real part is K; its imaginary part is a
//!    rounding residue and is checked.
//! 4. The eigenvalues of A - B K are computed and compared with the request; any mismatch beyond
//!    1e-6 (relative to the largest pole) is an error.

use nalgebra::linalg::Schur;
use nalgebra::{Complex, DMatrix};

type C64 = Complex<f64>;
type CMat = DMatrix<C64>;

fn to_c(a: &DMatrix<f64>) -> CMat {
    a.map(|x| C64::new(x, 0.0))
}

/// nalgebra's SVD (the algorithm, tolerance and ordering of `Matrix::svd`) with its iterations
/// bounded and the input checked finite: `svd` iterates without limit and never returns on a
/// matrix with a NaN or an infinity (a bank-rate time constant of 5.6e-309 s, 1 / tau overflowing,
/// made fmi2ExitInitializationMode hang: found by the fuzzer). A convergent result is the same.
pub fn svd_bounded<T: nalgebra::ComplexField<RealField = f64>>(
    m: DMatrix<T>,
    compute_u: bool,
    compute_v: bool,
) -> Result<nalgebra::SVD<T, nalgebra::Dyn, nalgebra::Dyn>, String> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err("SVD of a matrix with a non-finite entry".into());
    }
    m.try_svd(compute_u, compute_v, f64::EPSILON * 5.0, SVD_MAX_ITERATIONS)
        .ok_or_else(|| format!("SVD did not converge in {SVD_MAX_ITERATIONS} iterations"))
}

/// Iteration bound of [`svd_bounded`] (the observer's matrices, at most 12 x 12, converge in a
/// few dozen).
const SVD_MAX_ITERATIONS: usize = 10_000;

/// Numerical rank by SVD with a tolerance relative to the largest singular value (0 for a matrix
/// whose SVD fails: not finite).
pub fn rank(a: &DMatrix<f64>, rel_tol: f64) -> usize {
    if a.nrows() == 0 || a.ncols() == 0 {
        return 0;
    }
    let Ok(svd) = svd_bounded(a.clone(), false, false) else {
        return 0;
    };
    let s = svd.singular_values;
    let smax = s.iter().cloned().fold(0.0, f64::max);
    s.iter().filter(|&&x| x > rel_tol * smax).count()
}

/// Controllability matrix [B, A B, ..., A^{n-1} B].
pub fn controllability_matrix(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let m = b.ncols();
    let mut out = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        out.view_mut((0, k * m), (n, m)).copy_from(&blk);
        blk = a * blk;
    }
    out
}

/// Rank of the controllability matrix of (A, B), computed on the scaled pair (A / ||A||, B with
/// unit columns), which has the same rank but keeps the powers A^k within range: the raw
/// matrix spans too many decades for a rank decision at low speed (entries of A grow with 1/v_x).
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
    let na = a.norm().max(1e-300);
    let mut bs = b.clone();
    for mut c in bs.column_iter_mut() {
        let n = c.norm();
        if n > 0.0 {
            c /= n;
        }
    }
    rank(&controllability_matrix(&(a / na), &bs), 1e-10)
}

/// Orthonormal basis (columns) of the v-part of null([lambda I - A, -B]).
fn eigvec_subspace(a: &CMat, b: &CMat, lam: C64) -> Result<CMat, String> {
    let n = a.nrows();
    let m = b.ncols();
    // pad to square so that the SVD returns the full right singular basis
    let mut mm = CMat::zeros(n + m, n + m);
    let lam_i = CMat::identity(n, n) * lam - a;
    mm.view_mut((0, 0), (n, n)).copy_from(&lam_i);
    mm.view_mut((0, n), (n, m)).copy_from(&(-b));
    let svd = svd_bounded(mm, false, true)?;
    let vt = svd.v_t.ok_or("SVD failed in pole placement")?;
    let s = &svd.singular_values;
    // the m smallest singular values span the null space (PBH rank n assumed; checked below)
    let mut idx: Vec<usize> = (0..n + m).collect();
    idx.sort_by(|&i, &j| s[i].total_cmp(&s[j]));
    let smax = s.iter().cloned().fold(0.0, f64::max);
    if s[idx[m]] <= 1e-10 * smax {
        return Err(format!(
            "(A, B) loses rank at the pole {lam}: it is not controllable/observable there"
        ));
    }
    let mut z = CMat::zeros(n, m);
    for (k, &i) in idx.iter().take(m).enumerate() {
        let col = vt.row(i).adjoint();
        z.column_mut(k).copy_from(&col.rows(0, n));
    }
    let q = z.qr().q();
    Ok(q.columns(0, m).into_owned())
}

/// Pair each pole with its conjugate: returns for each index the partner index (itself if real).
fn conjugate_partners(poles: &[C64]) -> Result<Vec<usize>, String> {
    let scale = poles.iter().map(|p| p.norm()).fold(1.0, f64::max);
    let tol = 1e-9 * scale;
    let mut partner = vec![usize::MAX; poles.len()];
    for i in 0..poles.len() {
        if partner[i] != usize::MAX {
            continue;
        }
        if poles[i].im.abs() <= tol {
            partner[i] = i;
            continue;
        }
        let j = (0..poles.len())
            .find(|&j| {
                j != i && partner[j] == usize::MAX && (poles[j] - poles[i].conj()).norm() <= tol
            })
            .ok_or_else(|| format!("pole {} has no complex conjugate in the request", poles[i]))?;
        partner[i] = j;
        partner[j] = i;
    }
    Ok(partner)
}

/// Match two eigenvalue lists greedily by distance; returns the largest distance.
pub fn max_eig_mismatch(got: &[C64], want: &[C64]) -> f64 {
    let mut used = vec![false; got.len()];
    let mut worst: f64 = 0.0;
    for w in want {
        let mut best = (f64::INFINITY, usize::MAX);
        for (k, g) in got.iter().enumerate() {
            if !used[k] && (g - w).norm() < best.0 {
                best = ((g - w).norm(), k);
            }
        }
        if best.1 == usize::MAX {
            return f64::INFINITY;
        }
        used[best.1] = true;
        worst = worst.max(best.0);
    }
    worst
}

/// The most iterations of the Schur (QR) algorithm in [`eigenvalues`]; it converges in a few per
/// eigenvalue for the matrices here.
pub const EIG_MAX_ITER: usize = 10_000;

/// Eigenvalues of a real square matrix; all NaN if the Schur iteration does not converge within
/// [`EIG_MAX_ITER`] iterations (nalgebra's `complex_eigenvalues` iterates without a limit and
/// never returned for the observer's Kalman loop discretized at a 1e-12 s step; the callers'
/// stability checks refuse NaN, so that step fails instead of hanging). Where it converges it is
/// the same algorithm with the same tolerance as `complex_eigenvalues`, so the same values.
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<C64> {
    match Schur::try_new(a.clone(), f64::EPSILON, EIG_MAX_ITER) {
        Some(schur) => schur.complex_eigenvalues().iter().cloned().collect(),
        None => vec![C64::new(f64::NAN, f64::NAN); a.nrows()],
    }
}

/// Real K (m x n) with eig(A - B K) = `poles` (a conjugate-closed list of n values).
pub fn place(a: &DMatrix<f64>, b: &DMatrix<f64>, poles: &[C64]) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n || b.ncols() == 0 {
        return Err(format!(
            "place: A is {}x{}, B is {}x{}",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols()
        ));
    }
    if poles.len() != n {
        return Err(format!(
            "place: {} poles requested for {n} states",
            poles.len()
        ));
    }
    if poles.iter().any(|p| !p.re.is_finite() || !p.im.is_finite())
        || a.iter().chain(b.iter()).any(|x| !x.is_finite())
    {
        return Err("place: non-finite data".into());
    }
    let m = b.ncols();
    if rank(b, 1e-12) < m {
        return Err("place: B (C^T for an observer) does not have full column rank".into());
    }
    if controllability_rank(a, b) < n {
        return Err("place: the pair is not controllable (observable for an observer)".into());
    }
    let partner = conjugate_partners(poles)?;
    for i in 0..n {
        let mult = poles
            .iter()
            .filter(|p| (*p - poles[i]).norm() <= 1e-9 * (1.0 + poles[i].norm()))
            .count();
        if mult > m {
            return Err(format!(
                "place: pole {} repeated {mult} times > rank B = {m}",
                poles[i]
            ));
        }
    }
    let ac = to_c(a);
    let bc = to_c(b);
    // subspaces S_i (real for real poles)
    let mut subs: Vec<CMat> = Vec::with_capacity(n);
    for (i, &p) in poles.iter().enumerate() {
        let s = if partner[i] == i {
            let pr = C64::new(p.re, 0.0);
            let s = eigvec_subspace(&ac, &bc, pr)?;
            // a real basis of the same real subspace: real parts, re-orthonormalised
            let sr = s.map(|z| z.re);
            let si = s.map(|z| z.im);
            let mut both = DMatrix::zeros(n, 2 * m);
            both.columns_mut(0, m).copy_from(&sr);
            both.columns_mut(m, m).copy_from(&si);
            let svd = svd_bounded(both, true, false)?;
            let u = svd.u.ok_or("SVD failed")?;
            to_c(&u.columns(0, m).into_owned())
        } else {
            eigvec_subspace(&ac, &bc, p)?
        };
        subs.push(s);
    }
    // initial vectors: one column of each subspace, cycling so repeated poles differ
    let mut v = CMat::zeros(n, n);
    for i in 0..n {
        if partner[i] < i {
            continue;
        }
        let col = subs[i].column(i % m).into_owned();
        v.column_mut(i).copy_from(&col);
        if partner[i] != i {
            v.column_mut(partner[i]).copy_from(&col.map(|z| z.conj()));
        }
    }
    // KNV method-0 sweeps
    for _sweep in 0..30 {
        for i in 0..n {
            if partner[i] < i {
                continue;
            }
            // the partner (conj v_i, previous iterate) stays in: v_i must also keep away from its
            // own conjugate, or Re v_i and Im v_i become dependent and V ill-conditioned
            let others: Vec<usize> = (0..n).filter(|&j| j != i).collect();
            let p = if others.is_empty() {
                subs[i].clone()
            } else {
                let o = v.select_columns(&others);
                let q = o.qr().q();
                &subs[i] - &q * (q.adjoint() * &subs[i])
            };
            let newv = if partner[i] == i {
                let pr = p.map(|z| z.re);
                let svd = svd_bounded(pr, false, true)?;
                let vt = svd.v_t.ok_or("SVD failed")?;
                let c = vt.row(0).transpose().map(|x| C64::new(x, 0.0));
                &subs[i] * c
            } else {
                let svd = svd_bounded(p, false, true)?;
                let vt = svd.v_t.ok_or("SVD failed")?;
                let c = vt.row(0).adjoint();
                &subs[i] * c
            };
            let col = newv;
            v.column_mut(i).copy_from(&col);
            if partner[i] != i {
                v.column_mut(partner[i]).copy_from(&col.map(|z| z.conj()));
            }
        }
    }
    let vinv = v
        .clone()
        .try_inverse()
        .ok_or("place: the eigenvector matrix is singular")?;
    let lam = CMat::from_diagonal(&nalgebra::DVector::from_column_slice(poles));
    let btb = (b.transpose() * b)
        .try_inverse()
        .ok_or("place: B^T B singular")?;
    let bplus = to_c(&(btb * b.transpose()));
    let kc = bplus * (&ac * &v - &v * lam) * vinv;
    let kmax = kc.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let imax = kc.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
    if imax > 1e-8 * kmax.max(1.0) {
        return Err(format!("place: gain not real (imag {imax:e} vs {kmax:e})"));
    }
    let k = kc.map(|z| z.re);
    let eig = eigenvalues(&(a - b * &k));
    let scale = poles.iter().map(|p| p.norm()).fold(1e-300, f64::max);
    let err = max_eig_mismatch(&eig, poles);
    if err.is_nan() || err > 1e-6 * scale {
        return Err(format!(
            "place: closed-loop eigenvalues miss the request by {err:e} (relative {:e})",
            err / scale
        ));
    }
    Ok(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix with an infinity or a NaN: an error at once, not nalgebra's endless iteration; a
    /// finite one: the same singular values as `Matrix::svd`, bit for bit.
    #[test]
    fn svd_bounded_refuses_non_finite_and_matches_svd() {
        let mut a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let want = a.clone().svd(false, false).singular_values;
        let got = svd_bounded(a.clone(), false, false)
            .unwrap()
            .singular_values;
        assert_eq!(got, want);
        a[(1, 2)] = f64::INFINITY;
        assert!(svd_bounded(a.clone(), false, false).is_err());
        a[(1, 2)] = f64::NAN;
        assert!(svd_bounded(a.clone(), true, true).is_err());
        assert_eq!(rank(&a, 1e-9), 0);
    }

    /// Single input: Ackermann's formula is an independent analytic result. For the double
    /// integrator x'' = u, poles s1, s2 need K = [s1 s2, -(s1 + s2)].
    #[test]
    fn double_integrator_matches_ackermann() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let poles = [C64::new(-2.0, 3.0), C64::new(-2.0, -3.0)];
        let k = place(&a, &b, &poles).unwrap();
        // (s - s1)(s - s2) = s^2 + 4 s + 13: K = [13, 4]
        assert!(
            (k[(0, 0)] - 13.0).abs() < 1e-10 && (k[(0, 1)] - 4.0).abs() < 1e-10,
            "{k}"
        );
        let poles = [C64::new(-1.0, 0.0), C64::new(-5.0, 0.0)];
        let k = place(&a, &b, &poles).unwrap();
        assert!(
            (k[(0, 0)] - 5.0).abs() < 1e-10 && (k[(0, 1)] - 6.0).abs() < 1e-10,
            "{k}"
        );
    }

    /// Multi-input, repeated real pole (needs two independent eigenvectors) and mixed poles.
    #[test]
    fn multi_input_mixed_and_repeated() {
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            -2.0, -0.3, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            1.0, 0.0, -3.0, -0.1,
        ]);
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let poles = [
            C64::new(-4.0, 0.0),
            C64::new(-4.0, 0.0),
            C64::new(-2.0, 1.5),
            C64::new(-2.0, -1.5),
        ];
        let k = place(&a, &b, &poles).unwrap();
        let eig = eigenvalues(&(&a - &b * &k));
        assert!(max_eig_mismatch(&eig, &poles) < 1e-6 * 4.0);
    }

    #[test]
    fn uncontrollable_pair_is_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let poles = [C64::new(-3.0, 0.0), C64::new(-4.0, 0.0)];
        assert!(place(&a, &b, &poles).is_err());
    }

    #[test]
    fn unpaired_complex_pole_is_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let poles = [C64::new(-3.0, 1.0), C64::new(-4.0, 0.0)];
        assert!(place(&a, &b, &poles).is_err());
    }
}
