//! The observer's internal model in the body's ABSOLUTE roll angle (parameter `obs_model` = 1).
//!
//! Why: the plant (fmu-plant/src/dynamics.rs) and its sensors report the roll angle and rate
//! RELATIVE TO THE ROAD, phi and p, and the road rolls with the bank: the body's absolute roll is
//! phi_abs = phi - theta (a bank theta > 0 rolls the road by -theta about x, the README's sign convention),
//! its absolute roll rate p_abs = p - theta', and the plant's roll equation is (small angles)
//!
//! ```text
//!   (I_xx + m_s h^2) p_abs' - I_xz r' - m_s h a_y
//!       = m_s g h phi_abs - k_phi phi - b_phi p - (h_w - r) F_w
//! ```
//!
//! i.e. the relative-roll equation with the road's roll acceleration P_b = theta'' entering as
//! +(I_xx + m_s h^2) P_b, as in [`crate::linear_model`] and the plant. With the bank of S2 (a new value every 0.5 s) that
//! inertia term is many times the gravity moment m_s g h theta and excites the body's roll mode
//! (about 0.76 Hz, damping 0.5), while the paper's constant-disturbance observer explains any
//! relative roll through the static lean -m_s g h theta / (k_phi - m_s g h) and misreads the bank
//! (S2: 10-13 deg mean error).
//!
//! Model: vehicle states q = [beta, r, phi_abs, p_abs], the wind force F_w (constant), and the
//! bank theta with its rate theta_d = theta' and acceleration theta_dd = theta'' = P_b as states,
//! the rate a critically damped second-order Gauss-Markov process (omega_b = 1 / tau_b):
//!
//! ```text
//!   theta' = theta_d,  theta_d' = theta_dd,  theta_dd' = -omega_b^2 theta_d - 2 omega_b theta_dd
//! ```
//!
//! (theta itself integrates freely, so a held bank is a steady state; the rate has no constant
//! steady state, so a roll-rate sensor bias cannot integrate into a bank drift. Tried first and
//! dropped: theta' alone as a state, with theta'' left out of the lateral and yaw rows, because
//! the m_s h theta'' lateral force it ignores is comparable to m g theta (dropped after linear-
//! model tests, not run in closed loop); omega_b = 0, a triple integrator: S2 bank error 160 deg.)
//!
//! Derivation: the relative state is x = q + e_3 theta + e_4 theta_d (phi = phi_abs + theta,
//! p = p_abs + theta'), and the linear model x' = A x + B u + B_w [F_w, theta, P_b] (plant sign of
//! P_b) is the plant in the small-angle limit. Substituting, with P_b = theta_dd:
//!
//! ```text
//!   q' = x' - e_3 theta_d - e_4 theta_dd
//!      = A T_x z + B_w T_w z + B u - e_3 theta_d - e_4 theta_dd,
//!   x = T_x z = q + e_3 theta + e_4 theta_d,   w = T_w z = [F_w, theta, theta_dd]
//! ```
//!
//! In the roll row the road's inertia term cancels (tested: the suspension acts on the relative
//! roll, k_phi (phi_abs + theta) + b_phi (p_abs + theta'), gravity on phi_abs, the inertia on
//! p_abs'); theta'' remains only where the plant's lateral and yaw equations contain the
//! relative roll acceleration (m_s h p' and I_xz p'). The measurements are relative:
//!
//! ```text
//!   p_meas = p_abs + theta',  phi_meas = phi_abs + theta,  r,
//!   a_y = v_x (beta' + r)   i.e.  y = (C_m T_x + D_w,m T_w) z + D_m u
//! ```
//!
//! Sensors (`obs_model` = 2, [`ObsOptions::imu`]): a truck measures with a body-fixed IMU and
//! suspension height sensors. The gyro reads the body's absolute roll rate, p_meas = p_abs, and
//! the accelerometer, mounted on the body on the roll axis, reads the specific force along the
//! body's lateral axis. With gravity g (0, sin theta, -cos theta) in the road (yaw) frame and the
//! body rolled by phi about x relative to the road, the body's lateral axis is (0, cos phi,
//! sin phi) in that frame and the specific force a - g_vec projects to
//!
//! ```text
//!   f_y = (a_y - g sin theta) cos phi + g cos theta sin phi  ~  a_y + g (phi - theta)
//!       = a_y + g phi_abs
//! ```
//!
//! (a truck at rest on a bank reads g sin(phi - theta): gravity's component on the leaning
//! body). The suspension roll angle stays relative, phi_meas = phi_abs + theta, so the bank is
//! the difference of two measured angles, phi_meas - (f_y - a_y) / g, with a_y tied to the tyre
//! and wind forces by the lateral row: observable from gravity's projection, not only through
//! the roll mode. So the rows of C_a change from the relative ones only in p (-theta') and a_y
//! (+g phi_abs). (The conditioning of the steady-state pair barely changes, PBH at s = 0:
//! smallest / largest singular value 1.41e-5 against 1.42e-5; its weakest direction is not the
//! bank. What changes is that a road whose bank moves no longer reads as roll: the gyro and the
//! accelerometer see the body, not the road under it.)
//!
//! The controllers and the LTR formula (eq. 19) get the relative state T_x z_hat and w_hat =
//! [F_w, theta, theta_dd] (P_b is now a state, not the filtered second derivative).
//!
//! Observability and poles: the 8-state pair (A_a, C_a) with [p, phi, r, a_y] has full rank
//! (checked before every design and in the tests), but the bank is weakly observable: the roll
//! sensors see theta'' - (m_s g h / I_roll) theta (through the roll mode), the low-frequency bank
//! only through its lateral force m g theta, which competes with F_w (PBH at s = 0: smallest /
//! largest singular value 1.4e-5 with F_w in kN). So the two extra poles sit well below Table 1's:
//! obs_pole_bank_rate -1, obs_pole_bank_accel -8, tau_b 0.1 s, chosen by a sweep of tau_b in
//! {0.05 .. 1} s and poles in {-1 .. -10} over S1, S2 (bank seeds 1-4 and 7) and S3
//! (tools/src/bin/obs_model_compare.rs); faster bank poles amplify the linear model's mismatch (jerk,
//! tyre nonlinearity) into the bank estimate. Results in the report and tools/tests/closed_loop_s2.rs.

use super::states::{ObsOptions, FW_SCALE, NZ};
use crate::linear_model::{LinearModel, NX, NY};
use crate::vehicle::G;
use nalgebra::DMatrix;

/// omega_b = 1 / tau_b of the bank-rate model (0: theta''' = 0, a triple integrator).
pub fn omega_b(opts: &ObsOptions) -> f64 {
    let t = opts.bank_rate_tau;
    if t.is_finite() && t > 0.0 {
        1.0 / t
    } else {
        0.0
    }
}

/// The maps from the augmented state z to the linear model's relative state x = T_x z and to
/// its disturbances w = [F_w, theta, P_b] = T_w z (module doc).
pub fn to_relative(opts: &ObsOptions) -> (DMatrix<f64>, DMatrix<f64>) {
    let nz = opts.nz();
    let (id, idd) = (NZ, NZ + 1); // theta', theta''
    let mut tx = DMatrix::zeros(NX, nz);
    for k in 0..NX {
        tx[(k, k)] = 1.0;
    }
    tx[(2, NX + 1)] = 1.0;
    tx[(3, id)] = 1.0;
    let mut tw = DMatrix::zeros(3, nz);
    tw[(0, NX)] = FW_SCALE;
    tw[(1, NX + 1)] = 1.0;
    tw[(2, idd)] = 1.0;
    (tx, tw)
}

/// The augmented pair (A_a, B_a, C_a, D_a) of the absolute-roll model, states
/// [beta, r, phi_abs, p_abs, F_w / S_F, theta, theta', theta'', (b_p)].
pub fn augmented(
    lm: &LinearModel,
    opts: ObsOptions,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let nz = opts.nz();
    let (id, idd) = (NZ, NZ + 1);
    let (tx, tw) = to_relative(&opts);
    let w = omega_b(&opts);
    let mut a = DMatrix::zeros(nz, nz);
    // q' = A T_x z + B_w T_w z - e_3 theta' - e_4 theta''
    let top = &lm.a * &tx + &lm.bw * &tw;
    a.view_mut((0, 0), (NX, nz)).copy_from(&top);
    a[(2, id)] -= 1.0;
    a[(3, idd)] -= 1.0;
    // theta' = theta_d, theta_d' = theta_dd, theta_dd' = -w^2 theta_d - 2 w theta_dd
    a[(NX + 1, id)] = 1.0;
    a[(id, idd)] = 1.0;
    a[(idd, id)] = -w * w;
    a[(idd, idd)] = -2.0 * w;
    let mut b = DMatrix::zeros(nz, lm.b.ncols());
    b.view_mut((0, 0), (NX, lm.b.ncols())).copy_from(&lm.b);
    let mut c = &lm.c_meas * &tx + &lm.dw_meas * &tw;
    if opts.imu {
        // body gyro: p_abs, not p_abs + theta'
        c[(0, id)] -= 1.0;
        // accelerometer: specific force a_y + g phi_abs
        c[(3, 2)] += G;
    }
    if let Some(i) = opts.i_bias() {
        c[(0, i)] = 1.0;
    }
    debug_assert_eq!(c.nrows(), NY);
    (a, b, c, lm.d_meas.clone())
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::linear_model::NU;
    use crate::vehicle::{Vehicle, G};
    use nalgebra::DVector;

    /// The absolute-roll options of these tests (also used by the observer's tests of this model).
    pub(in crate::observer) fn opts(tau: f64, bias: bool) -> ObsOptions {
        ObsOptions {
            gyro_bias: bias,
            abs_roll: true,
            bank_rate_tau: tau,
            bank_rate_pole: -8.0,
            bank_accel_pole: -9.0,
            imu: false,
        }
    }

    /// The default truck's model at 55 km/h.
    pub(in crate::observer) fn lm() -> LinearModel {
        LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap()
    }

    /// The roll row written out by hand from the absolute-roll equation (module doc) agrees with
    /// the substitution: E q' = F q + ... with no P_b in the roll row. Checked through the
    /// relative model: for any z, x' computed from the relative model with P_b = theta'' equals
    /// q' + e_3 theta' + e_4 theta''.
    #[test]
    fn substitution_is_the_relative_model() {
        let m = lm();
        for tau in [0.0, 0.7] {
            let o = opts(tau, false);
            let (a, b, _, _) = augmented(&m, o);
            let (tx, tw) = to_relative(&o);
            let mut z = DVector::zeros(o.nz());
            for (k, v) in [0.01, 0.05, -0.02, 0.1, 3.0, 0.03, 0.2, -1.5]
                .iter()
                .enumerate()
            {
                z[k] = *v;
            }
            let mut u = DVector::zeros(NU);
            u[0] = 0.02;
            let zd = &a * &z + &b * &u;
            let x = &tx * &z;
            let w = &tw * &z;
            let xd = &m.a * &x + &m.b * &u + &m.bw * &w;
            let mut back = zd.rows(0, NX).into_owned();
            back[2] += zd[NX + 1];
            back[3] += zd[NZ];
            assert!((back - &xd).norm() < 1e-10 * xd.norm(), "tau {tau}");
            // theta'' in the model is -theta' / tau
            let w = omega_b(&o);
            assert!((zd[NZ + 1] + w * w * z[NZ] + 2.0 * w * z[NZ + 1]).abs() < 1e-15);
        }
    }

    /// Independent physics check of the roll row: (I_xx + m_s h^2) p_abs' - I_xz r' - m_s h a_y
    /// = m_s g h phi_abs - k (phi_abs + theta) - b (p_abs + theta') - (h_w - r) F_w, with no
    /// theta'' term (a_y from the lateral row, which keeps its m_s h theta'' term).
    #[test]
    fn roll_row_has_no_road_inertia_term() {
        let m = lm();
        let veh = Vehicle::default_truck();
        let o = opts(0.0, false);
        let (a, _, _, _) = augmented(&m, o);
        let z = DVector::from_column_slice(&[0.01, 0.05, -0.02, 0.1, 3.0, 0.03, 0.2, -1.5]);
        let zd = &a * &z;
        let v = m.vx;
        let ay = v * (zd[0] + z[1]);
        let j = veh.i_xx + veh.m_s * veh.h * veh.h;
        let lhs = j * zd[3] - veh.i_xz * zd[1] - veh.m_s * veh.h * ay;
        let rhs = veh.m_s * G * veh.h * z[2]
            - veh.k_phi() * (z[2] + z[5])
            - veh.b_phi() * (z[3] + z[6])
            - (veh.h_w - veh.r) * z[4] * FW_SCALE;
        assert!((lhs - rhs).abs() < 1e-8 * rhs.abs(), "{lhs} vs {rhs}");
    }

    /// The IMU rows (obs_model 2) against their definition, computed independently of C_meas:
    /// the gyro reads p_abs = z_3, the accelerometer a_y + g phi_abs with a_y = v_x (beta' + r)
    /// from the model's own derivative.
    #[test]
    fn imu_rows_are_gyro_and_specific_force() {
        let m = lm();
        let o = ObsOptions {
            imu: true,
            ..opts(0.5, false)
        };
        let (a, b, c, d) = augmented(&m, o);
        let z = DVector::from_column_slice(&[0.01, 0.05, -0.02, 0.1, 3.0, 0.03, 0.2, -1.5]);
        let mut u = DVector::zeros(NU);
        u[0] = 0.02;
        u[1] = -0.01;
        let y = &c * &z + &d * &u;
        let zd = &a * &z + &b * &u;
        let a_y = m.vx * (zd[0] + z[1]);
        assert!((y[0] - z[3]).abs() < 1e-15, "gyro {}", y[0]);
        assert!(
            (y[1] - (z[2] + z[5])).abs() < 1e-15,
            "suspension angle {}",
            y[1]
        );
        assert!((y[2] - z[1]).abs() < 1e-15);
        let f_y = a_y + G * z[2];
        assert!((y[3] - f_y).abs() < 1e-9 * f_y.abs(), "{} vs {f_y}", y[3]);
    }
}
