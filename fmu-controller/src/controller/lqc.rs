//! The AFS LQC law (eqs. 31-37): state feedback on the observer's estimate with integral action
//! on the LTR ([`crate::lqc`]), the front steer as its one input.

use super::{clamp, SampleInput};
use crate::linear_model::input;
use crate::lqc::{Lqc, LqcDesign};
use serde::{Deserialize, Serialize};

/// The running AFS LQC: design and integral state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct LqcLaw {
    lqc: Lqc,
}

impl LqcLaw {
    pub fn new(design: LqcDesign) -> LqcLaw {
        LqcLaw {
            lqc: Lqc::new(design),
        }
    }

    /// Take the gains of a new design (gain scheduling) and keep the integral state.
    pub fn redesign(&mut self, new: LqcLaw) {
        self.lqc.design = new.lqc.design;
    }

    /// Restart the integral state from zero (the design is kept).
    pub fn restart(&mut self) {
        self.lqc = Lqc::new(self.lqc.design.clone());
    }

    /// One sample: the controller part of the front steer into `u_ctrl[0]`.
    pub fn sample(&mut self, k: &SampleInput, u_ctrl: &mut [f64]) {
        let lqc = &mut self.lqc;
        let u = lqc.feedback_of(k.x_hat);
        let total = u + k.offset[0];
        // anti-windup on the magnitude limit (freezing it on the rate limit as well was
        // tried: it delays the integral action and raised the S1 overshoot 0.66 -> 0.75)
        let saturated = total.abs() > k.umax[0];
        let mut u4 = *k.u_act;
        u4[input::DELTA_F] = clamp(total, k.umax[0]) + k.m.delta_f_driver;
        let ltr = k.lm.ltr_of(k.x_hat, &u4, k.w_hat);
        lqc.integrate(ltr, saturated);
        u_ctrl[0] = if u.is_finite() { u } else { 0.0 };
    }
}
