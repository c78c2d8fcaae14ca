//! Q-filters of the disturbance compensation (paper eq. 43): M_i(s) = F_i / (eta_i s + 1)
//! (LQC) and O_i(s) = G_i / (xi_i s + 1) (MPC): one first-order low-pass with pass-band gain
//! `gain` and time constant `tau`, discretized exactly for a held input over each step:
//! y+ = a y + (1 - a) gain x, a = exp(-h / tau); tau = 0 is a pure gain.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QFilter {
    pub gain: f64,
    pub tau: f64,
    y: f64,
}

impl QFilter {
    pub fn new(gain: f64, tau: f64) -> QFilter {
        QFilter { gain, tau, y: 0.0 }
    }

    /// Advance by h with input x held; returns the output at the end of the step.
    pub fn step(&mut self, x: f64, h: f64) -> f64 {
        let a = if self.tau > 0.0 {
            (-h / self.tau).exp()
        } else {
            0.0
        };
        self.y = a * self.y + (1.0 - a) * self.gain * x;
        self.y
    }

    pub fn value(&self) -> f64 {
        self.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Step response of G/(tau s + 1): y(t) = G (1 - e^{-t/tau}), for any step size.
    #[test]
    fn step_response_is_exact_for_any_step() {
        for h in [0.001, 0.01, 0.0073] {
            let mut f = QFilter::new(1.1, 0.02);
            let n = (0.05 / h) as usize;
            let mut y = 0.0;
            for _ in 0..n {
                y = f.step(2.0, h);
            }
            let t = n as f64 * h;
            let exact = 2.2 * (1.0 - (-t / 0.02f64).exp());
            assert!((y - exact).abs() < 1e-12, "{y} vs {exact}");
        }
        let mut f = QFilter::new(0.5, 0.0);
        assert_eq!(f.step(3.0, 0.01), 1.5);
    }
}
