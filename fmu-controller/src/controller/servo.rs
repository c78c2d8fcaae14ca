//! The ARS+DBC LQC law: the LQ servo of the extended model ([`crate::lqc::Servo`]), its inputs
//! the rear steer and the brake differential, integral action on the lateral error, and the
//! steady target under the slowly filtered disturbance estimate.

use super::SampleInput;
use crate::c2d::c2d;
use crate::linear_model::{input, LinearModel, NX};
use crate::lqc::{steady_target, Servo, ServoDesign};
use crate::settings::Settings;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Time constant [s] of the low-pass through which the ARS+DBC LQC's steady target
/// (`ars_lqc_steady_target`) sees the disturbance estimate. The target is a steady state: during a
/// driver's steer pulse the observer reads part of the unmodelled transient as crosswind and bank,
/// and a feedforward of that raw estimate steered against the pulse's aftermath (S3 at 75 km/h with a
/// 0.7 s pulse: peak |LTR| 2.45 with the raw estimate, 1.51 through this filter). Measured with
/// tools/src/bin/robustness.rs: 2, 3, 5 and 10 s give the same lift figures within 0.05 s; 3 s.
const TARGET_DISTURBANCE_TAU: f64 = 3.0;

/// ARS+DBC LQC (LQ servo, eqs. 31-37 generalised): the extended model at Ts with inputs
/// [delta_r, T_rl - T_rr], performance outputs [Y - Y_ref, LTR] (Table 3 LQC weights), integral
/// action on Y - Y_ref. The reference state is [0, 0, 0, 0, Y_ref, 0] (straight driving at
/// Y_ref, an equilibrium of the model), so the feedback acts on x - x_ref.
pub fn ars_servo(lm: &LinearModel, s: &Settings) -> Result<ServoDesign, String> {
    let (ae, be, bwe) = lm.extended();
    let n = NX + 2;
    let bin = be.select_columns(&[input::DELTA_R, input::T_RL]);
    let (ad, bd) = c2d(&ae, &bin, s.ts);
    let mut cz = DMatrix::zeros(2, n);
    cz[(0, NX)] = 1.0;
    cz.view_mut((1, 0), (1, NX)).copy_from(&lm.c_ltr);
    let mut dz = DMatrix::zeros(2, 2);
    dz[(1, 0)] = lm.d_ltr[(0, input::DELTA_R)];
    dz[(1, 1)] = lm.d_ltr[(0, input::T_RL)];
    let mut ci = DMatrix::zeros(1, n);
    ci[(0, NX)] = 1.0;
    let di = DMatrix::zeros(1, 2);
    let qz = [s.ars_lqc_weight_y, s.ars_lqc_weight_ltr];
    let r = [s.ars_lqc_r_steer, s.ars_lqc_r_brake * 1e-6];
    let mut design = ServoDesign::new(
        &ad,
        &bd,
        &cz,
        &dz,
        &qz,
        &ci,
        &di,
        &[s.ars_lqc_weight_int],
        &r,
        s.ts,
    )
    .map_err(|e| format!("ARS+DBC LQC: {e}"))?;
    if s.ars_lqc_steady_target {
        // the lane held (Y - Y_ref = 0, the integral's output) under a constant disturbance: the
        // continuous extended model's equilibrium of least steady cost, LTR with its disturbance
        // feedthrough
        let mut dzw = DMatrix::zeros(2, bwe.ncols());
        dzw.view_mut((1, 0), (1, bwe.ncols())).copy_from(&lm.dw_ltr);
        design.target = steady_target(&ae, &bin, &bwe, &ci, &cz, &dz, &dzw, &qz, &r)
            .map_err(|e| format!("ARS+DBC LQC: {e}"))?;
    }
    Ok(design)
}

/// The running ARS+DBC LQC: the servo (design and integral states) and the disturbance estimate
/// [F_w, theta, P_b] low-passed over [`TARGET_DISTURBANCE_TAU`]: what the steady target is
/// computed from.
#[derive(Serialize, Deserialize)]
pub(super) struct ServoLaw {
    servo: Servo,
    w_target: [f64; 3],
}

impl Clone for ServoLaw {
    fn clone(&self) -> Self {
        ServoLaw {
            servo: self.servo.clone(),
            w_target: self.w_target,
        }
    }

    /// Into the existing buffers (the FMI layer's per-step backup): no allocation.
    fn clone_from(&mut self, source: &Self) {
        let ServoLaw { servo, w_target } = source;
        self.servo.clone_from(servo);
        self.w_target = *w_target;
    }
}

impl ServoLaw {
    pub fn new(design: ServoDesign) -> ServoLaw {
        ServoLaw {
            servo: Servo::new(design),
            w_target: [0.0; 3],
        }
    }

    /// Take the gains of a new design (gain scheduling) and keep the states.
    pub fn redesign(&mut self, new: ServoLaw) {
        self.servo.design = new.servo.design;
    }

    /// Restart the integral states and the filtered disturbance from zero (the design is kept;
    /// no allocation when the number of integrators agrees).
    pub fn restart(&mut self) {
        self.w_target = [0.0; 3];
        if self.servo.z.len() == self.servo.design.n_int {
            self.servo.z.fill(0.0);
        } else {
            self.servo = Servo::new(self.servo.design.clone());
        }
    }

    /// One sample: the controller part of [delta_r, T_rl - T_rr] into `u_ctrl`.
    pub fn sample(&mut self, k: &SampleInput, u_ctrl: &mut [f64]) {
        let (s, m) = (k.s, k.m);
        let servo = &mut self.servo;
        // the steady target under the slowly filtered disturbance estimate
        let a = (s.ts / TARGET_DISTURBANCE_TAU).min(1.0);
        for (wt, w) in self.w_target.iter_mut().zip(k.w_hat.iter()) {
            if w.is_finite() {
                *wt += a * (w - *wt);
            }
        }
        let nu = servo.design.k.nrows();
        let mut u = [0.0; 2];
        let mut x_ss = [0.0; NX + 2];
        let mut u_ss = [0.0; 2];
        if nu <= u.len() {
            servo.target_into(&self.w_target, &mut x_ss, &mut u_ss[..nu]);
            // the error from it, the lateral error saturated (a reference governor)
            let mut e = [0.0; NX + 2];
            e[..NX].copy_from_slice(k.x_hat);
            e[NX + 1] = m.heading;
            for (ei, xs) in e.iter_mut().zip(&x_ss) {
                *ei -= xs;
            }
            let lim = s.ars_lqc_lateral_error_max;
            e[NX] = (m.y_pos - m.y_ref).clamp(-lim, lim);
            servo.feedback_into(&e, &mut u[..nu]);
            for (ui, us) in u[..nu].iter_mut().zip(&u_ss[..nu]) {
                *ui += us;
            }
            let u = &u[..nu];
            let saturated = (0..nu).any(|j| (u[j] + k.offset[j]).abs() > k.umax[j]);
            servo.integrate_with(&[e[NX]], saturated);
            if u.iter().all(|v| v.is_finite()) && nu == u_ctrl.len() {
                u_ctrl.copy_from_slice(u);
            }
        }
    }
}
