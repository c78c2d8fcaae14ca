//! Linear lateral-yaw-roll single-track model of the truck at a given speed v_x
//! (the paper's controller model, eqs. 20-24, re-derived because the extracted text is garbled).
//!
//! Convention (the README's interface): x forward, y left, z up; phi right-hand about x, so phi > 0 moves the
//! sprung CG to -y. F_w > 0 pushes +y; theta > 0 gives gravity a +g theta component along +y.
//!
//! States x = [beta, r, phi, p] (side-slip angle beta = v_y / v_x, yaw rate, roll angle, roll
//! rate); actuator inputs u = [delta_f, delta_r, T_rl, T_rr] (front and rear road-wheel steer,
//! rear-left and rear-right brake torques); disturbances w = [F_w, theta, P_b].
//!
//! Derivation (Newton-Euler about the roll axis, small angles, linear tyres
//! F_yf = C_f (delta_f - beta - l_f r / v_x), F_yr = C_r (delta_r - beta + l_r r / v_x)); the
//! lateral acceleration of the CG frame is a_y = v_x (beta' + r):
//!
//! - lateral (sprung CG sits at -h phi):   m a_y - m_s h p' = F_yf + F_yr + F_w + m g theta
//! - yaw:   I_zz r' - I_xz p' = l_f F_yf - l_r F_yr + l_w F_w + t_w/(2 R_w) (T_rl - T_rr)
//!   (a braking force -T/R_w at y = +-t_w/2 gives the yaw moment -y F_x)
//! - roll about the roll axis:
//!   (I_xx + m_s h^2) p' - I_xz r' - m_s h a_y =
//!   (m_s g h - k_phi) phi - b_phi p - (h_w - r) F_w - m_s g h theta + (I_xx + m_s h^2) P_b
//!   (the wind acts (h_w - r) above the axis, gravity's bank component at h above it; phi is
//!   the roll relative to the road, so the body's absolute roll is phi - theta, as in gravity's
//!   m_s g h (phi - theta), and its absolute roll acceleration is p' - P_b with P_b = theta'' the
//!   road's roll acceleration (paper eq. 6): moving it to the right-hand side gives
//!   +(I_xx + m_s h^2) P_b, the same as the plant's roll equation (fmu-plant dynamics.rs))
//! - phi' = p
//!
//! Written as E x' = F x + G u + W w, so A = E^-1 F, B = E^-1 G, B_w = E^-1 W.
//!
//! LTR (eq. 15 through the axle moment balance, eq. 19 in the suspension form of the control design):
//!
//! ```text
//! LTR = 2/(m g t_w) [k_phi phi + b_phi p + r m_s (a_y - h p') + h_u m_u a_y - r F_w
//!                    - (m_s r + m_u h_u) g theta]
//! ```
//!
//! Since a_y and p' depend on u and w directly, LTR has the feedthrough D_ltr, D_w,ltr.
//! Measurements y = [p, phi, r, a_y] (C_m, D_m, D_w,m).

use crate::inplace::mul_into;
use crate::vehicle::{Vehicle, G};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Number of states of the lateral-yaw-roll model.
pub const NX: usize = 4;
/// Number of actuator inputs [delta_f, delta_r, T_rl, T_rr].
pub const NU: usize = 4;
/// Number of disturbance inputs [F_w, theta, P_b].
pub const NW: usize = 3;
/// Number of measurements [p, phi, r, a_y].
pub const NY: usize = 4;

/// Index of the inputs in `u`.
pub mod input {
    pub const DELTA_F: usize = 0;
    pub const DELTA_R: usize = 1;
    pub const T_RL: usize = 2;
    pub const T_RR: usize = 3;
}

/// The continuous-time model at speed `vx`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// Speed the model was built for [m/s].
    pub vx: f64,
    /// x' = A x + B u + B_w w.
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub bw: DMatrix<f64>,
    /// LTR = C_ltr x + D_ltr u + D_w,ltr w (1 x 4, 1 x 4, 1 x 3).
    pub c_ltr: DMatrix<f64>,
    pub d_ltr: DMatrix<f64>,
    pub dw_ltr: DMatrix<f64>,
    /// y = [p, phi, r, a_y] = C_m x + D_m u + D_w,m w.
    pub c_meas: DMatrix<f64>,
    pub d_meas: DMatrix<f64>,
    pub dw_meas: DMatrix<f64>,
}

fn row_mat(r: &nalgebra::RowDVector<f64>) -> DMatrix<f64> {
    DMatrix::from_iterator(1, r.len(), r.iter().cloned())
}

impl LinearModel {
    /// Build the model of `veh` at speed `vx` (> 0).
    pub fn new(veh: &Vehicle, vx: f64) -> Result<LinearModel, String> {
        if !(vx.is_finite() && vx > 0.0) {
            return Err(format!(
                "linear model needs a positive finite speed, got vx = {vx}"
            ));
        }
        let v = vx;
        let (m, ms, mu) = (veh.m(), veh.m_s, veh.m_u());
        let (h, ra, hu) = (veh.h, veh.r, veh.h_u);
        let (cf, cr, lf, lr) = (veh.c_f, veh.c_r, veh.l_f, veh.l_r);
        let (ixx, ixz, izz) = (veh.i_xx, veh.i_xz, veh.i_zz);
        let (k, b) = (veh.k_phi(), veh.b_phi());
        let jroll = ixx + ms * h * h;
        // E x' = F x + G u + W w  (rows: lateral, yaw, roll, phi' = p)
        #[rustfmt::skip]
        let e = DMatrix::from_row_slice(4, 4, &[
            m * v,       0.0,  0.0, -ms * h,
            0.0,         izz,  0.0, -ixz,
            -ms * h * v, -ixz, 0.0, jroll,
            0.0,         0.0,  1.0, 0.0,
        ]);
        #[rustfmt::skip]
        let f = DMatrix::from_row_slice(4, 4, &[
            -(cf + cr),       -m * v + (cr * lr - cf * lf) / v,  0.0,              0.0,
            cr * lr - cf * lf, -(cf * lf * lf + cr * lr * lr) / v, 0.0,             0.0,
            0.0,              ms * h * v,                        ms * G * h - k,   -b,
            0.0,              0.0,                               0.0,              1.0,
        ]);
        let mz = veh.t_w / (2.0 * veh.r_w);
        #[rustfmt::skip]
        let g = DMatrix::from_row_slice(4, 4, &[
            cf,      cr,       0.0, 0.0,
            cf * lf, -cr * lr, mz,  -mz,
            0.0,     0.0,      0.0, 0.0,
            0.0,     0.0,      0.0, 0.0,
        ]);
        #[rustfmt::skip]
        let w = DMatrix::from_row_slice(4, 3, &[
            1.0,             m * G,        0.0,
            veh.l_w,         0.0,          0.0,
            -(veh.h_w - ra), -ms * G * h,  jroll,
            0.0,             0.0,          0.0,
        ]);
        let ei = e
            .try_inverse()
            .ok_or_else(|| "singular mass matrix in the linear model".to_string())?;
        let a = &ei * f;
        let bm = &ei * g;
        let bw = &ei * w;
        // a_y = v (beta' + r): rows of A, B, B_w
        let mut ay_x = a.row(0) * v;
        ay_x[1] += v;
        let ay_u = bm.row(0) * v;
        let ay_w = bw.row(0) * v;
        let (pd_x, pd_u, pd_w) = (a.row(3), bm.row(3), bw.row(3));
        let c = 2.0 / (m * G * veh.t_w);
        let hay = ra * ms + hu * mu;
        let mut c_ltr = (&ay_x * hay - pd_x * (ra * ms * h)) * c;
        c_ltr[2] += c * k;
        c_ltr[3] += c * b;
        let d_ltr = (&ay_u * hay - pd_u * (ra * ms * h)) * c;
        let mut dw_ltr = (&ay_w * hay - pd_w * (ra * ms * h)) * c;
        dw_ltr[0] -= c * ra;
        dw_ltr[1] -= c * (ms * ra + mu * hu) * G;
        let mut c_meas = DMatrix::zeros(NY, NX);
        c_meas[(0, 3)] = 1.0;
        c_meas[(1, 2)] = 1.0;
        c_meas[(2, 1)] = 1.0;
        c_meas.row_mut(3).copy_from(&ay_x);
        let mut d_meas = DMatrix::zeros(NY, NU);
        d_meas.row_mut(3).copy_from(&ay_u);
        let mut dw_meas = DMatrix::zeros(NY, NW);
        dw_meas.row_mut(3).copy_from(&ay_w);
        Ok(LinearModel {
            vx,
            a,
            b: bm,
            bw,
            c_ltr: row_mat(&c_ltr),
            d_ltr: row_mat(&d_ltr),
            dw_ltr: row_mat(&dw_ltr),
            c_meas,
            d_meas,
            dw_meas,
        })
    }

    /// LTR for a state, input and disturbance (eq. 19 form).
    pub fn ltr(&self, x: &DVector<f64>, u: &DVector<f64>, w: &DVector<f64>) -> f64 {
        self.ltr_of(x.as_slice(), u.as_slice(), w.as_slice())
    }

    /// [`LinearModel::ltr`] on slices (x: NX, u: NU, w: NW), without heap allocation; the same
    /// bits as the matrix expression C x + D u + D_w w.
    pub fn ltr_of(&self, x: &[f64], u: &[f64], w: &[f64]) -> f64 {
        let (mut cx, mut du, mut dw) = ([0.0], [0.0], [0.0]);
        mul_into(&self.c_ltr, x, &mut cx);
        mul_into(&self.d_ltr, u, &mut du);
        mul_into(&self.dw_ltr, w, &mut dw);
        cx[0] + du[0] + dw[0]
    }

    /// The model extended by the lateral position Y and heading psi (for lane tracking):
    /// Y' = v_x (beta + psi) (small angles, straight reference), psi' = r.
    /// Returns (A_e, B_e, B_w,e) with states [beta, r, phi, p, Y, psi].
    pub fn extended(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let mut a = DMatrix::zeros(NX + 2, NX + 2);
        a.view_mut((0, 0), (NX, NX)).copy_from(&self.a);
        a[(4, 0)] = self.vx;
        a[(4, 5)] = self.vx;
        a[(5, 1)] = 1.0;
        let mut b = DMatrix::zeros(NX + 2, NU);
        b.view_mut((0, 0), (NX, NU)).copy_from(&self.b);
        let mut bw = DMatrix::zeros(NX + 2, NW);
        bw.view_mut((0, 0), (NX, NW)).copy_from(&self.bw);
        (a, b, bw)
    }

    /// Steady-state (DC) gains of LTR from each input and each disturbance (open loop,
    /// feedthrough included): LTR_ss = g_u u + g_w w with g = C (-A)^-1 B + D.
    pub fn ltr_dc_gains(&self) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
        let ai = (-&self.a)
            .try_inverse()
            .ok_or_else(|| "A is singular: no DC gain".to_string())?;
        let gu = &self.c_ltr * &ai * &self.b + &self.d_ltr;
        let gw = &self.c_ltr * &ai * &self.bw + &self.dw_ltr;
        Ok((gu, gw))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> LinearModel {
        LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap()
    }

    /// Independent check of the LTR row: the ground-moment form. Taking moments of all
    /// external forces about the ground contact line (the centre of the track at ground level)
    /// with the sprung mass's own rotational inertia gives
    /// (m g t_w / 2) LTR = (m_s (r + h) + m_u h_u) (a_y - g theta) + m_s g h phi
    /// minus m_s (r + h) h p', (I_xx p' - I_xz r') and h_w F_w; checked (with P_b = 0) against
    /// the suspension form used by the model.
    #[test]
    fn ltr_suspension_form_equals_ground_form() {
        let veh = Vehicle::default_truck();
        let lm = model();
        let (ms, mu, h, ra) = (veh.m_s, veh.m_u(), veh.h, veh.r);
        let m = veh.m();
        let c = 2.0 / (m * G * veh.t_w);
        let hh = ms * (ra + h) + mu * veh.h_u;
        let v = lm.vx;
        for (xi, ui, wi) in [(0usize, 0usize, 0usize), (1, 1, 1), (2, 2, 0), (3, 3, 1)] {
            let mut x = DVector::zeros(NX);
            x[xi] = 0.1;
            let mut u = DVector::zeros(NU);
            u[ui] = if ui >= 2 { 1000.0 } else { 0.05 };
            let mut w = DVector::zeros(NW);
            w[wi] = if wi == 0 { 5000.0 } else { 0.03 };
            let xd = &lm.a * &x + &lm.b * &u + &lm.bw * &w;
            let ay = v * (xd[0] + x[1]);
            let (phi, pd, rd) = (x[2], xd[3], xd[1]);
            let ground = c
                * (hh * ay + ms * G * h * phi
                    - ms * (ra + h) * h * pd
                    - (veh.i_xx * pd - veh.i_xz * rd)
                    - veh.h_w * w[0]
                    - hh * G * w[1]);
            let susp = lm.ltr(&x, &u, &w);
            assert!(
                (ground - susp).abs() < 1e-9 * (1.0 + susp.abs()),
                "{ground} vs {susp}"
            );
        }
    }

    #[test]
    fn signs_follow_the_convention() {
        let lm = model();
        let (gu, gw) = lm.ltr_dc_gains().unwrap();
        // a +y wind gives LTR < 0 (the README's interface); so does a +theta bank
        assert!(gw[(0, 0)] < 0.0 && gw[(0, 1)] < 0.0);
        // steering left (delta_f > 0) turns left: centrifugal load to the right wheels, LTR > 0
        assert!(gu[(0, 0)] > 0.0);
        // the open-loop model is stable at 55 km/h
        let eig = lm.a.complex_eigenvalues();
        assert!(eig.iter().all(|z| z.re < 0.0));
    }
}

#[cfg(test)]
mod reference_tests {
    use super::*;

    /// Steady state of the same physics, solved by hand instead of through E^-1 F and (-A)^-1:
    /// with beta' = r' = p = p' = 0 and a_y = v_x r, the lateral and yaw balances are two linear
    /// equations in (beta, r) with the linear tyres F_yf = C_f (delta_f - beta - l_f r / v_x),
    /// F_yr = C_r (delta_r - beta + l_r r / v_x) (solved by Cramer's rule); the roll balance gives
    /// (k_phi - m_s g h) phi = m_s h a_y - (h_w - r) F_w - m_s g h theta + (I_xx + m_s h^2) P_b;
    /// LTR = 2/(m g t_w) [k_phi phi + (r m_s + h_u m_u) a_y - r F_w - (m_s r + m_u h_u) g theta].
    /// Returns the steady LTR for constant inputs u and disturbances w.
    fn steady_ltr(veh: &Vehicle, v: f64, u: [f64; 4], w: [f64; 3]) -> f64 {
        let (m, ms, mu) = (veh.m(), veh.m_s, veh.m_u());
        let (cf, cr, lf, lr) = (veh.c_f, veh.c_r, veh.l_f, veh.l_r);
        let [df, dr, trl, trr] = u;
        let [fw, th, pb] = w;
        let mz = veh.t_w / (2.0 * veh.r_w) * (trl - trr);
        // lateral: (cf + cr) beta + (m v + (cf lf - cr lr)/v) r = cf df + cr dr + F_w + m g theta
        // yaw:     (cf lf - cr lr) beta + (cf lf^2 + cr lr^2)/v r = cf lf df - cr lr dr + l_w F_w + M_z
        let (a11, a12) = (cf + cr, m * v + (cf * lf - cr * lr) / v);
        let (a21, a22) = (cf * lf - cr * lr, (cf * lf * lf + cr * lr * lr) / v);
        let b1 = cf * df + cr * dr + fw + m * G * th;
        let b2 = cf * lf * df - cr * lr * dr + veh.l_w * fw + mz;
        let det = a11 * a22 - a12 * a21;
        let r = (a11 * b2 - a21 * b1) / det;
        let ay = v * r;
        let k = veh.k_phi();
        let jroll = veh.i_xx + ms * veh.h * veh.h;
        let phi = (ms * veh.h * ay - (veh.h_w - veh.r) * fw - ms * G * veh.h * th + jroll * pb)
            / (k - ms * G * veh.h);
        2.0 / (m * G * veh.t_w)
            * (k * phi + (veh.r * ms + veh.h_u * mu) * ay
                - veh.r * fw
                - (ms * veh.r + mu * veh.h_u) * G * th)
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    /// The model's DC gains of LTR from every input and disturbance equal the hand-solved steady
    /// state, at several speeds.
    #[test]
    fn dc_gains_equal_the_hand_solved_steady_state() {
        let veh = Vehicle::default_truck();
        for v in [10.0, 55.0 / 3.6, 25.0] {
            let lm = LinearModel::new(&veh, v).unwrap();
            let (gu, gw) = lm.ltr_dc_gains().unwrap();
            for j in 0..NU {
                let mut u = [0.0; 4];
                u[j] = 1.0;
                let want = steady_ltr(&veh, v, u, [0.0; 3]);
                assert!(
                    close(gu[j], want, 1e-9),
                    "v {v}: input {j}: {} vs {want}",
                    gu[j]
                );
            }
            for j in 0..NW {
                let mut w = [0.0; 3];
                w[j] = 1.0;
                let want = steady_ltr(&veh, v, [0.0; 4], w);
                assert!(
                    close(gw[j], want, 1e-9),
                    "v {v}: disturbance {j}: {} vs {want}",
                    gw[j]
                );
            }
        }
    }

    /// The front steer's LTR feedthrough D_ltr: at x = 0 a unit steer acts only through the
    /// accelerations; the lateral, yaw and roll balances (m a_y - m_s h p' = C_f,
    /// I_zz r' - I_xz p' = l_f C_f, (I_xx + m_s h^2) p' - I_xz r' - m_s h a_y = 0) solved by
    /// elimination give a_y and p', and LTR = 2/(m g t_w) [(r m_s + h_u m_u) a_y - r m_s h p'].
    #[test]
    fn ltr_feedthrough_equals_the_instantaneous_balance() {
        let veh = Vehicle::default_truck();
        let v = 55.0 / 3.6;
        let lm = LinearModel::new(&veh, v).unwrap();
        let (m, ms, mu, h) = (veh.m(), veh.m_s, veh.m_u(), veh.h);
        let jroll = veh.i_xx + ms * h * h;
        // x = 0, delta_f = 1: m a_y - m_s h p' = C_f, I_zz r' - I_xz p' = l_f C_f,
        // jroll p' - I_xz r' - m_s h a_y = 0  ->  three equations in (a_y, r', p')
        let (cf, lf) = (veh.c_f, veh.l_f);
        // eliminate r' = (l_f C_f + I_xz p') / I_zz, then a_y from the lateral row
        let izz = veh.i_zz;
        let ixz = veh.i_xz;
        // roll: jroll p' - ixz (lf cf + ixz p')/izz - ms h (cf + ms h p')/m = 0
        let pd = (ixz * lf * cf / izz + ms * h * cf / m)
            / (jroll - ixz * ixz / izz - ms * h * ms * h / m);
        let ay = (cf + ms * h * pd) / m;
        let c = 2.0 / (m * G * veh.t_w);
        let want = c * ((veh.r * ms + veh.h_u * mu) * ay - veh.r * ms * h * pd);
        assert!(close(lm.d_ltr[0], want, 1e-9), "{} vs {want}", lm.d_ltr[0]);
    }
}
