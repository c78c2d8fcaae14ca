//! An independent linear lateral-yaw-roll model of the truck (small-angle form of the
//! equations of the control design), written for the tests from the formulas, not from the
//! plant's code: states z = [v_y, r, phi, p, delta], inputs delta_cmd, F_w, theta.
//!
//!   m (v_y' + v r) - m_s h p'                   = F_yf + F_yr + F_w + m g theta
//!   I_zz r' - I_xz p'                           = l_f F_yf - l_r F_yr + l_w F_w
//!   (I_xx + m_s h^2) p' - I_xz r' - m_s h (v_y' + v r)
//!                                               = (m_s g h - k) phi - b p - (h_w - r) F_w - m_s g h theta
//!   phi' = p,   delta' = (delta_cmd - delta) / tau
//!   F_yf = C_f (delta - (v_y + l_f r) / v),  F_yr = C_r (-(v_y - l_r r) / v)
//!   LTR  = 2/(m g t_w) [k phi + b p + r m_s (a_y - h p') + h_u m_u a_y - r F_w - (m_s r + m_u h_u) g theta]

use fmu_plant::params::{Params, G};
use nalgebra::{Matrix3, Vector3};

pub struct Linear {
    pub p: Params,
    pub v: f64,
    /// [v_y, r, phi, p, delta]
    pub z: [f64; 5],
}

pub struct LinOut {
    pub a_y: f64,
    pub p_dot: f64,
    pub ltr: f64,
}

impl Linear {
    pub fn new(p: Params, v: f64) -> Self {
        Linear { p, v, z: [0.0; 5] }
    }

    /// Derivative and outputs: solve the 3x3 inertia system for (v_y', r', p').
    pub fn deriv(&self, z: &[f64; 5], dcmd: f64, fw: f64, theta: f64) -> ([f64; 5], LinOut) {
        let p = &self.p;
        let (vy, r, phi, pr, d) = (z[0], z[1], z[2], z[3], z[4]);
        let v = self.v;
        let m = p.m_s + p.m_uf + p.m_ur;
        let mu = p.m_uf + p.m_ur;
        let k = p.k_f + p.k_r;
        let b = p.b_f + p.b_r;
        let fyf = p.c_f * (d - (vy + p.l_f * r) / v);
        let fyr = p.c_r * (-(vy - p.l_r * r) / v);
        // unknowns [v_y', r', p']
        let e = Matrix3::new(
            m,
            0.0,
            -p.m_s * p.h,
            0.0,
            p.i_zz,
            -p.i_xz,
            -p.m_s * p.h,
            -p.i_xz,
            p.i_xx + p.m_s * p.h * p.h,
        );
        let rhs = Vector3::new(
            fyf + fyr + fw + m * G * theta - m * v * r,
            p.l_f * fyf - p.l_r * fyr + p.l_w * fw,
            (p.m_s * G * p.h - k) * phi - b * pr - (p.h_w - p.r) * fw - p.m_s * G * p.h * theta
                + p.m_s * p.h * v * r,
        );
        let acc = e.lu().solve(&rhs).unwrap();
        let a_y = acc[0] + v * r;
        let ltr = 2.0 / (m * G * p.t_w)
            * (k * phi + b * pr + p.r * p.m_s * (a_y - p.h * acc[2]) + p.h_u * mu * a_y
                - p.r * fw
                - (p.m_s * p.r + mu * p.h_u) * G * theta);
        let dz = [acc[0], acc[1], pr, acc[2], (dcmd - d) / p.steer_tau];
        (
            dz,
            LinOut {
                a_y,
                p_dot: acc[2],
                ltr,
            },
        )
    }

    /// RK4 over h with inputs held, sub-steps of dt.
    pub fn step(&mut self, h: f64, dt: f64, dcmd: f64, fw: f64, theta: f64) {
        let n = (h / dt).round().max(1.0) as usize;
        let dt = h / n as f64;
        for _ in 0..n {
            let z = self.z;
            let add = |a: &[f64; 5], s: f64, k: &[f64; 5]| {
                let mut o = *a;
                for i in 0..5 {
                    o[i] += s * k[i];
                }
                o
            };
            let k1 = self.deriv(&z, dcmd, fw, theta).0;
            let k2 = self.deriv(&add(&z, 0.5 * dt, &k1), dcmd, fw, theta).0;
            let k3 = self.deriv(&add(&z, 0.5 * dt, &k2), dcmd, fw, theta).0;
            let k4 = self.deriv(&add(&z, dt, &k3), dcmd, fw, theta).0;
            for i in 0..5 {
                self.z[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }

    pub fn out(&self, dcmd: f64, fw: f64, theta: f64) -> LinOut {
        self.deriv(&self.z, dcmd, fw, theta).1
    }
}
