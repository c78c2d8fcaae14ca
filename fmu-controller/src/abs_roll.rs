//! The observer's internal model in the body's ABSOLUTE roll angle (parameter `obs_model` = 1).
//!
//! Why: the plant (fmu-plant/src/dynamics.rs) and its sensors report the roll angle and rate
//! RELATIVE TO THE ROAD, phi and p, and the road rolls with the bank: the body's absolute roll is
//! phi_abs = phi - theta (a bank theta > 0 rolls the road by -theta about x, NAMES.md convention),
//! its absolute roll rate p_abs = p - theta', and the roll equation is
//!
//! ```text
//!   (I_xx + m_s h^2) p_abs' - I_xz r' - m_s h a_y
//!       = m_s g h phi_abs - k_phi phi - b_phi p - (h_w - r) F_w        (dynamics.rs, small angles)
//! ```
//!
//! i.e. the relative-roll model of [`crate::linear_model`] with the road's roll acceleration
//! P_b = theta'' entering as -(I_xx + m_s h^2) P_b. With the bank of S2 (a new value every 0.5 s)
//! that inertia term is tens of times the gravity moment m_s g h theta: the body stays nearly
//! upright in space and the road rolls under it, so the measured relative roll is about +theta,
//! whereas the paper's constant-disturbance model (theta constant, P_b outside the observer)
//! explains a relative roll only through the static lean -m_s g h theta / (k_phi - m_s g h) and
//! misreads the bank many times over.
//!
//! Model: states q = [beta, r, phi_abs, p_abs] and the disturbances F_w (constant), theta and its
//! rate theta' (a double integrator, or with tau_b a first-order Gauss-Markov rate):
//!
//! ```text
//!   theta' = theta_dot,   theta_dot' = -theta_dot / tau_b  (+ white noise, not modelled)
//! ```
//!
//! Derivation: the relative state is x = q + e_3 theta + e_4 theta' (phi = phi_abs + theta,
//! p = p_abs + theta'), and the linear model x' = A x + B u + B_w [F_w, theta, P_b] is exact for
//! the plant in the small-angle limit. Substituting, with P_b = theta'' = -theta' / tau_b:
//!
//! ```text
//!   q' = x' - e_3 theta' - e_4 theta''
//!      = A (q + e_3 theta + e_4 theta') + B u + B_w,F F_w + B_w,theta theta
//!        + (B_w,Pb - e_4) theta'' - e_3 theta'
//! ```
//!
//! In the roll row the inertia term cancels exactly (B_w,Pb - e_4 has no P_b in the roll
//! equation: the suspension acts on the relative roll, k_phi (phi_abs + theta) + b_phi (p_abs +
//! theta'), gravity on phi_abs, the inertia on p_abs'); theta'' remains only where the plant's
//! lateral and yaw equations contain the relative roll acceleration (m_s h p' and I_xz p'), and
//! there it takes the model value -theta' / tau_b. The measurements are relative:
//!
//! ```text
//!   p_meas = p_abs + theta',  phi_meas = phi_abs + theta,  r,
//!   a_y = v_x (beta' + r) = C_ay x + D_ay u + D_w,ay [F_w, theta, P_b]
//! ```
//!
//! i.e. y = (C_m T_x + D_w,m T_w) z + D_m u with x = T_x z, w = T_w z. The LTR is formed from the
//! relative state T_x z_hat and w_hat with the linear model's formula (eq. 19), unchanged.
//!
//! Observability: the 7-state pair (A_a, C_a) with [p, phi, r, a_y] has full rank (checked before
//! every design, and in the tests); the extra state gets its own real pole (`obs_pole_bank_rate`).
//! A constant roll-rate sensor bias b looks like a constant bank rate; the Gauss-Markov time
//! constant keeps that from integrating into a bank drift: in steady state the rate estimate
//! cannot hold a constant without a theta ramp, and the error stays bounded (measured in
//! tests/closed_loop_s2.rs).

use crate::linear_model::{LinearModel, NX, NY};
use crate::observer::{ObsOptions, FW_SCALE, NZ};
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
    if let Some(i) = opts.i_bias() {
        c[(0, i)] = 1.0;
    }
    debug_assert_eq!(c.nrows(), NY);
    (a, b, c, lm.d_meas.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::c2d::c2d;
    use crate::linear_model::NU;
    use crate::observer::{Dob, ObserverDesign};
    use crate::place::{controllability_rank, eigenvalues};
    use crate::vehicle::{Vehicle, G};
    use nalgebra::{Complex, DVector};

    fn opts(tau: f64, bias: bool) -> ObsOptions {
        ObsOptions {
            gyro_bias: bias,
            abs_roll: true,
            bank_rate_tau: tau,
            bank_rate_pole: -8.0,
            bank_accel_pole: -9.0,
        }
    }

    fn lm() -> LinearModel {
        LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6)
            .unwrap()
            .with_plant_pb_sign()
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

    #[test]
    fn observable_and_poles_placed() {
        let m = lm();
        for o in [opts(0.0, false), opts(1.0, false), opts(1.0, true)] {
            let (a, _, c, _) = augmented(&m, o);
            // (scaled test of the design: A / |A|, unit-norm measurement rows)
            assert_eq!(controllability_rank(&a.transpose(), &c.transpose()), o.nz());
            // PBH at s = 0 (the disturbance modes): full column rank, smallest singular value
            let mut pbh = DMatrix::zeros(o.nz() + NY, o.nz());
            pbh.view_mut((0, 0), (o.nz(), o.nz())).copy_from(&a);
            pbh.view_mut((o.nz(), 0), (NY, o.nz())).copy_from(&c);
            let sv = pbh.svd(false, false).singular_values;
            eprintln!("{o:?}: PBH(0) singular values {:?}", sv.as_slice());
            assert!(sv.min() > 1e-6 * sv.max());
            let poles =
                ObserverDesign::pole_list(&[(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)], o, -10.0);
            assert_eq!(poles.len(), o.nz());
            let d = ObserverDesign::new(&m, &poles, o).unwrap();
            let eig = eigenvalues(&(&d.a - &d.l * &d.c));
            for &(re, im) in &poles {
                let w = Complex::new(re, im);
                let best = eig
                    .iter()
                    .map(|e| (e - w).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(best <= 1e-6 * w.norm(), "{o:?}: pole {w} off by {best:e}");
            }
            let dd = d.discretize(0.01).unwrap();
            let eig = eigenvalues(&(&dd.ad - &dd.l * &d.c));
            for &(re, im) in &poles {
                let w = (Complex::new(re, im) * 0.01).exp();
                let best = eig
                    .iter()
                    .map(|e| (e - w).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(best < 1e-7, "{o:?}: discrete pole {w} off by {best:e}");
            }
        }
    }

    /// On the linear truck (plant-sign P_b) with a constant wind and bank the absolute-roll
    /// observer converges to the true disturbances and the relative state (whole chain: model,
    /// gain, discretization, state update, conversion back to relative coordinates).
    #[test]
    fn converges_on_the_linear_model() {
        let m = lm();
        let h = 0.01;
        let pairs = [(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)];
        for o in [opts(0.0, false), opts(0.5, false), opts(0.5, true)] {
            let d =
                ObserverDesign::new(&m, &ObserverDesign::pole_list(&pairs, o, -10.0), o).unwrap();
            let mut dob = Dob::new(d, 0.05);
            let (ad, bw) = c2d(&m.a, &m.bw, h);
            let (_, bu) = c2d(&m.a, &m.b, h);
            let w = DVector::from_column_slice(&[20_000.0, 0.03, 0.0]);
            let gyro = if o.gyro_bias { 0.002 } else { 0.0 };
            let mut x = DVector::zeros(NX);
            let mut u_old = DVector::zeros(NU);
            for k in 0..400 {
                let mut y = &m.c_meas * &x + &m.d_meas * &u_old + &m.dw_meas * &w;
                y[0] += gyro;
                let mut u = DVector::zeros(NU);
                u[0] = 0.01 * ((k as f64) * 0.05).sin();
                dob.step(&u, &u_old, &y, h).unwrap();
                x = &ad * &x + &bw * &w + &bu * &u;
                u_old = u;
            }
            let wh = dob.w_hat();
            assert!((wh[0] - w[0]).abs() < 1e-3 * w[0], "{o:?}: F_w {}", wh[0]);
            assert!((wh[1] - w[1]).abs() < 1e-6, "{o:?}: theta {}", wh[1]);
            assert!(wh[2].abs() < 1e-6 && dob.bank_rate().abs() < 1e-6, "{o:?}");
            assert!((dob.x_hat() - &x).norm() < 1e-6, "{o:?}");
        }
    }
}
#[cfg(test)]
mod probe {
    use super::*;
    use crate::observer::ObserverDesign;
    use crate::vehicle::Vehicle;
    #[test]
    fn probe_gains() {
        let m = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap().with_plant_pb_sign();
        let pairs = [(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)];
        for o in [ObsOptions::default(), ObsOptions { abs_roll: true, bank_rate_tau: 0.0, bank_rate_pole: -8.0, bank_accel_pole: -9.0, gyro_bias: false }, ObsOptions { abs_roll: true, bank_rate_tau: 0.5, bank_rate_pole: -8.0, bank_accel_pole: -9.0, gyro_bias: false }] {
            let d = ObserverDesign::new(&m, &ObserverDesign::pole_list(&pairs, o, -10.0), o).unwrap();
            eprintln!("{o:?}\nL = {}", d.l);
            let acl = &d.a - &d.l * &d.c;
            let inv = acl.clone().try_inverse().unwrap();
            // DC gain from measurement errors (roll rate, roll angle bias) to the state error
            eprintln!("DC error per unit measurement error: {}", &inv * &d.l);
        }
    }
}
