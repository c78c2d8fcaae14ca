//! Steady-state Kalman gain for the absolute-roll observer with a truck's sensors (`obs_model` 2,
//! `obs_gain` 1), an alternative to the pole placement of the paper's eqs. 28-30.
//!
//! Why: with a body gyro and a specific-force accelerometer the bank is the difference between
//! the suspension roll angle (relative to the axles) and the body's absolute roll, and the
//! absolute roll is known at high frequency from the integrated gyro and at low frequency from
//! gravity's projection on the accelerometer, (f_y - a_y) / g, where a_y (not measured) comes from
//! the model. That is a complementary filter whose crossover must follow the sensors' noise: the
//! gyro's 0.1 deg/s mean and the model's a_y error. Pole placement fixes the error dynamics but
//! not which sensor each estimate leans on; a multi-output placement picks one gain among many,
//! and the one it picked reads a 2 Hz bank as +-20 deg (S2). The Kalman gain chooses the gain
//! from the noise intensities instead, so the estimate leans on each sensor as much as its noise
//! allows (the control design asks for the pole placement of the paper's observer, which stays the
//! default of `obs_model` 0 and 1).
//!
//! Model (the augmented pair of [`super::abs_roll`], discretized at the communication step h
//! with u held): z+ = A_d z + B_d u + w_k, y_k = C z_k + D u_k + v_k, with
//!
//! - process noise w: continuous white noise of intensity W = diag(q) on the rows of beta
//!   (`kf_q_beta`, rad^2/s: lateral-force model error), r (`kf_q_yaw`), p_abs (`kf_q_roll`), the
//!   wind force in kN (`kf_q_wind`, kN^2/s: a random walk) and the bank's acceleration theta''
//!   (`kf_q_bank`, the white noise that drives the bank-rate Gauss-Markov model), and the
//!   roll-rate gyro's bias (`kf_q_gyro_bias`, a slow random walk, with `obs_roll_rate_bias`),
//!   discretized by
//!   Van Loan's method, Q_d = int_0^h e^{A s} W e^{A' s} ds;
//! - measurement noise v: per-sample standard deviations (`kf_sigma_*`) of the roll rate, roll
//!   angle, yaw rate and lateral acceleration (band-limited white noise: sigma^2 = power / T_s).
//!
//! Gain: the predictor form of the observer (z_hat+ = A_d z_hat + B_d u + L (y - C z_hat - D u))
//! has the gain L = A_d P C' (C P C' + R)^-1 with P the stabilizing solution of the filter DARE,
//! P = A_d P A_d' - A_d P C' (C P C' + R)^-1 C P A_d' + Q_d, i.e. the control DARE of the dual pair
//! (A_d', C') solved by [`crate::dare::solve_dare`]: its K is L'.

use crate::dare::solve_dare_tol;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Noise intensities of the Kalman design (module doc; SI, the wind in kN).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KalmanNoise {
    /// Process noise intensities of the beta, r and p_abs rows [rad^2/s, rad^2/s^3, rad^2/s^3].
    pub q_beta: f64,
    pub q_yaw: f64,
    pub q_roll: f64,
    /// Wind-force random walk [kN^2/s].
    pub q_wind: f64,
    /// White noise driving the bank acceleration theta'' [rad^2/s^5].
    pub q_bank: f64,
    /// Random walk of the roll-rate gyro's bias (with `obs_roll_rate_bias`) [rad^2/s^3].
    pub q_gyro_bias: f64,
    /// Per-sample standard deviations of [p, phi, r, a_y] [rad/s, rad, rad/s, m/s^2].
    pub sigma: [f64; 4],
}

impl KalmanNoise {
    /// The noise data are usable: finite, the intensities >= 0, the deviations > 0.
    pub fn validate(&self) -> Result<(), String> {
        let q = [
            self.q_beta,
            self.q_yaw,
            self.q_roll,
            self.q_wind,
            self.q_bank,
        ];
        if q.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!(
                "Kalman observer: process noise intensities must be finite and >= 0 ({q:?})"
            ));
        }
        if self.sigma.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(format!(
                "Kalman observer: sensor standard deviations must be finite and > 0 ({:?})",
                self.sigma
            ));
        }
        Ok(())
    }
}

/// Van Loan: the discrete process-noise covariance Q_d = int_0^h e^{A s} W e^{A' s} ds from
/// exp([[-A, W], [0, A']] h) = [[., M12], [0, M22]]: Q_d = M22' M12.
pub fn van_loan(a: &DMatrix<f64>, w: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a * h));
    m.view_mut((0, n), (n, n)).copy_from(&(w * h));
    m.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * h));
    let e = m.exp();
    let m12 = e.view((0, n), (n, n)).into_owned();
    let m22 = e.view((n, n), (n, n)).into_owned();
    let q = m22.transpose() * m12;
    (&q + q.transpose()) * 0.5
}

/// The predictor Kalman gain L (n x ny) for the discrete pair (A_d, C) with the continuous
/// process-noise intensity W (n x n, of the continuous model `a`) over the step h and the
/// measurement covariance R.
pub fn predictor_gain(
    a: &DMatrix<f64>,
    ad: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &DMatrix<f64>,
    r: &DMatrix<f64>,
    h: f64,
) -> Result<DMatrix<f64>, String> {
    // Scaled for the doubling iteration: measurements by R^-1/2 (R = L_R L_R', y_s = L_R^-1 y,
    // so R_s = I), states by T = diag(sqrt(Q_d,ii)) (floored), z = T z_s; then
    // L = T L_s L_R^-1. The raw problem (R ~ 1e-6, Q_d from 1e-12 to 1e-2) left a relative
    // DARE residual of 1e-3.
    let n = ad.nrows();
    let qd = van_loan(a, w, h);
    let lr = r
        .clone()
        .cholesky()
        .ok_or("Kalman observer: the sensor covariance is not positive definite")?
        .l();
    let lr_inv = lr
        .clone()
        .try_inverse()
        .ok_or("Kalman observer: the sensor covariance is singular")?;
    let qmax = (0..n).map(|i| qd[(i, i)]).fold(0.0, f64::max);
    let t: Vec<f64> = (0..n)
        .map(|i| qd[(i, i)].max(1e-12 * qmax).sqrt().max(1e-300))
        .collect();
    let tm = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(t.clone()));
    let ti = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        n,
        t.iter().map(|x| 1.0 / x),
    ));
    let ad_s = &ti * ad * &tm;
    let c_s = &lr_inv * c * &tm;
    let qd_s = &ti * &qd * &ti;
    let qd_s = (&qd_s + qd_s.transpose()) * 0.5;
    let r_s = DMatrix::identity(c.nrows(), c.nrows());
    let s = DMatrix::zeros(n, c.nrows());
    let sol = solve_dare_tol(&ad_s.transpose(), &c_s.transpose(), &qd_s, &r_s, &s, 1e-6)
        .map_err(|e| format!("Kalman observer: {e}"))?;
    Ok(tm * sol.k.transpose() * lr_inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Van Loan against the closed form for a scalar: a = -l, Q_d = W (1 - e^{-2 l h}) / (2 l).
    #[test]
    fn van_loan_scalar_closed_form() {
        let (l, w, h) = (3.0, 2.5, 0.04);
        let q = van_loan(
            &DMatrix::from_element(1, 1, -l),
            &DMatrix::from_element(1, 1, w),
            h,
        );
        let exact = w * (1.0 - (-2.0 * l * h).exp()) / (2.0 * l);
        assert!(
            (q[(0, 0)] - exact).abs() < 1e-14,
            "{} vs {exact}",
            q[(0, 0)]
        );
    }

    /// A random walk observed in white noise (x+ = x + w, y = x + v): the steady-state Kalman
    /// gain is known in closed form, P = (q + sqrt(q^2 + 4 q r)) / 2 (prior covariance), and
    /// the predictor gain L = P / (P + r).
    #[test]
    fn random_walk_gain_closed_form() {
        let (q, r, h) = (0.3, 2.0, 1.0);
        let a = DMatrix::zeros(1, 1);
        let ad = DMatrix::identity(1, 1);
        let c = DMatrix::identity(1, 1);
        let l = predictor_gain(
            &a,
            &ad,
            &c,
            &DMatrix::from_element(1, 1, q / h),
            &DMatrix::from_element(1, 1, r),
            h,
        )
        .unwrap();
        let p = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
        let exact = p / (p + r);
        assert!(
            (l[(0, 0)] - exact).abs() < 1e-12,
            "{} vs {exact}",
            l[(0, 0)]
        );
    }
}
