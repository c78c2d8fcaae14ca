//! Disturbance-rejection compensation (paper eqs. 38 and 40; the control design).
//!
//! The disturbances enter the plant away from the actuator (mismatched), so the estimate is
//! mapped to the steady-state input that cancels its effect on LTR:
//!   u_d = -[C G(0) B + D]^-1 [C G(0) B_w + D_w] w_hat,   G(0) = (0 I - A)^-1 = -A^-1
//! (open-loop DC gain of the linear model, feedthrough included), one gain per disturbance
//! k_j = -g_w,j / g_u (rad per N, rad per rad, rad per rad/s^2), then each term passes its
//! Q-filter (eq. 43) and the sum is added to the controller output: eq. 38 / 40 written as
//! delta = u + M_w k_w F_w + M_b k_b theta + M_p k_p P_b (the paper's minus sign belongs to its
//! own sign of M; here the gains carry the sign that cancels LTR).

use crate::linear_model::LinearModel;
use crate::qfilter::QFilter;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// DC-inverse gains from [F_w, theta, P_b] to the compensating input `input` of the model.
pub fn drc_gains(lm: &LinearModel, input: usize) -> Result<[f64; 3], String> {
    let (gu, gw) = lm.ltr_dc_gains()?;
    let g = gu[(0, input)];
    if g.is_nan() || g.abs() <= 1e-12 {
        return Err(format!("DRC: input {input} has no steady effect on LTR"));
    }
    Ok([-gw[(0, 0)] / g, -gw[(0, 1)] / g, -gw[(0, 2)] / g])
}

/// The compensation: gains and the three Q-filters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Drc {
    pub gains: [f64; 3],
    pub filters: [QFilter; 3],
}

impl Drc {
    pub fn new(gains: [f64; 3], filters: [QFilter; 3]) -> Drc {
        Drc { gains, filters }
    }

    /// Advance the Q-filters by h with the estimate `w_hat` held; returns u_d.
    pub fn step(&mut self, w_hat: &DVector<f64>, h: f64) -> f64 {
        self.step_with(&[w_hat[0], w_hat[1], w_hat[2]], h)
    }

    /// [`Drc::step`] on an array.
    pub fn step_with(&mut self, w_hat: &[f64; 3], h: f64) -> f64 {
        let mut u = 0.0;
        for ((f, g), w) in self.filters.iter_mut().zip(self.gains).zip(w_hat) {
            u += f.step(g * w, h);
        }
        u
    }

    /// The current compensation (filter outputs).
    pub fn value(&self) -> f64 {
        self.filters.iter().map(|f| f.value()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::c2d::c2d;
    use crate::linear_model::{input, NU, NX};
    use crate::vehicle::Vehicle;

    /// A constant wind and bank with the compensation applied through unit-gain Q-filters
    /// leave no steady LTR on the linear model (simulated, not just the algebra).
    #[test]
    fn cancels_a_constant_disturbance_on_the_linear_model() {
        let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap();
        let k = drc_gains(&lm, input::DELTA_F).unwrap();
        // regression pins of the steady-state gains: 8.7587e-7 rad/N, 0.14668 rad/rad (what they
        // do is checked by the simulation below)
        assert!((k[0] - 8.7587e-7).abs() < 1e-4 * 8.7587e-7, "{}", k[0]);
        assert!((k[1] - 0.14668).abs() < 1e-4 * 0.14668, "{}", k[1]);
        let mut drc = Drc::new(
            k,
            [
                QFilter::new(1.0, 0.02),
                QFilter::new(1.0, 0.01),
                QFilter::new(0.0, 0.01),
            ],
        );
        let h = 0.01;
        let (ad, bu) = c2d(&lm.a, &lm.b, h);
        let (_, bw) = c2d(&lm.a, &lm.bw, h);
        let w = DVector::from_column_slice(&[60_000.0, 0.05, 0.0]);
        let mut x = DVector::zeros(NX);
        let mut u = DVector::zeros(NU);
        let uncompensated = {
            let (_, gw) = lm.ltr_dc_gains().unwrap();
            (gw * &w)[0]
        };
        for _ in 0..1000 {
            u[0] = drc.step(&w, h);
            x = &ad * &x + &bu * &u + &bw * &w;
        }
        let ltr = lm.ltr(&x, &u, &w);
        assert!(uncompensated < -0.5, "{uncompensated}");
        assert!(ltr.abs() < 1e-9, "steady LTR with DRC {ltr}");
    }
}
