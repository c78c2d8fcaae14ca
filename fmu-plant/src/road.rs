//! The road bank under each axle: the rear axle runs over the road the front axle ran over a
//! wheelbase earlier, and the bank "under the body" is interpolated between the axles.
//!
//! Travelled distance s (state `ix::S`, s' = v_x, the distance along the path of the front
//! axle; the whole truck moves together). The front axle at distance s sees the bank
//! theta_f; the rear axle, L = l_f + l_r behind it, is where the front axle was at s - L:
//!
//!   theta_r(s) = theta_f(s - L).
//!
//! - Built-in bank profile (a function of time, `profiles::bank`, taken as the bank the FRONT
//!   axle meets at time t): the rear axle is at s - L, which the front axle passed at the time
//!   t_r with s(t_r) = s(t) - L. At constant speed t_r = t - L / v_x exactly; we use that with
//!   the current v_x (floored at [`V_MIN`] so a standing truck does not look infinitely far
//!   back): theta_r(t) = theta_f(t - L / v_x), theta_r' = theta_f'(t_r),
//!   theta_r'' = theta_f''(t_r). The derivatives take dt_r/dt = 1 (exact at constant speed);
//!   the neglected factor is dt_r/dt - 1 = L v_x' / v_x^2, 1.5 % under 1 m/s^2 of braking at 55 km/h, and 0 with the
//!   speed hold in steady running. Below V_MIN = 1 m/s (the lowest `vx0`) the delay is capped
//!   at L / V_MIN.
//! - External input `road_bank` (held over each communication step, as every input): the
//!   front axle saw the input u_k over the distance [s_k, s_k+1) it covered in step k, i.e. a
//!   piecewise-constant bank in distance. [`RoadHistory`] keeps the samples (s_k, u_k) taken at
//!   the start of each step and gives the rear axle exactly that function at s - L: the
//!   sample k with s_k <= s - L < s_k+1 (zero-order-hold interpolation in distance, the same
//!   hold the front axle had; the input's theta' and theta'' are 0 as for the front).
//!   Positions behind the first sample (the road behind the start) carry the first sample's
//!   bank; with no sample yet (the outputs at initialisation) the current input.
//!
//! Bank under the body: the road surface between the axles is taken as linearly twisted, so
//! at the CG (l_f behind the front axle)
//!   theta_c = (l_r theta_f + l_f theta_r) / L,   and the same for theta_c', theta_c''.
//! theta_c is the bank of the yaw frame: gravity g (0, sin theta_c, -cos theta_c), the
//! body's roll relative to the road phi (absolute roll phi - theta_c) and the road-roll
//! inertia term (I_xx + m_s h^2) theta_c''. Each axle keeps its own bank in its moment
//! balance (loads.rs) and in its suspension deflection (dynamics.rs).
//!
//! With `road_axle_delay` false both axles and the body get theta_f (the plant before the
//! delay existed, bit for bit).

use crate::dynamics::{ix, State};
use crate::params::Params;
use crate::profiles;
use crate::Inputs;
use serde::{Deserialize, Serialize};

/// Speed floor for the rear axle's profile delay L / v_x [m/s].
pub const V_MIN: f64 = 1.0;

/// Samples closer together than L / MIN_SPACING_DIVISOR in distance are merged (the newer
/// value wins), which bounds the history to about that many samples per wheelbase.
pub const MIN_SPACING_DIVISOR: f64 = 1024.0;

/// Hard cap on the number of samples (never reached in forward motion: the spacing rule and
/// the pruning behind s - L keep it near MIN_SPACING_DIVISOR).
pub const MAX_SAMPLES: usize = 4096;

/// History of the external bank input as the front axle met it: (distance s_k where sample k
/// starts [m], input u_k [rad]), s_k strictly increasing. Serialized with the instance.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoadHistory {
    samples: Vec<(f64, f64)>,
}

impl RoadHistory {
    /// An empty history with room for [`MAX_SAMPLES`] + 1 samples, so that recording never
    /// allocates while stepping (the cap bounds the length).
    pub fn with_full_capacity() -> RoadHistory {
        RoadHistory {
            samples: Vec::with_capacity(MAX_SAMPLES + 1),
        }
    }

    /// Make this history a copy of `other`, reusing this one's allocation (a plain `clone`
    /// allocates; the plant copies the history every step to keep the step transactional).
    pub fn copy_from(&mut self, other: &RoadHistory) {
        if self.samples.capacity() < MAX_SAMPLES + 1 {
            self.samples
                .reserve_exact(MAX_SAMPLES + 1 - self.samples.len());
        }
        self.samples.clone_from(&other.samples);
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when no sample is held.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Record that from distance `s` on the front axle meets the input `u` (called at the
    /// start of each communication step). Samples at or ahead of `s` (a truck standing or
    /// reversing over them) are replaced: the newest reading of a place wins. A sample equal
    /// to the previous one is not stored (its interval just extends); one closer than
    /// L / MIN_SPACING_DIVISOR to the previous one overwrites it. Samples no longer needed
    /// (the next one already lies behind the rear axle, s - L) are dropped.
    pub fn push(&mut self, s: f64, u: f64, wheelbase: f64) {
        while self.samples.last().is_some_and(|&(sk, _)| sk >= s) {
            self.samples.pop();
        }
        match self.samples.last_mut() {
            Some(last) if last.1.to_bits() == u.to_bits() => {}
            Some(last) if s - last.0 < wheelbase / MIN_SPACING_DIVISOR => last.1 = u,
            _ => self.samples.push((s, u)),
        }
        let behind = s - wheelbase;
        let drop = self
            .samples
            .iter()
            .skip(1)
            .take_while(|&&(sk, _)| sk <= behind)
            .count();
        let drop = drop.max(self.samples.len().saturating_sub(MAX_SAMPLES));
        self.samples.drain(..drop);
    }

    /// The input the front axle met at distance `q` (module doc); `current` when empty.
    pub fn at(&self, q: f64, current: f64) -> f64 {
        let k = self.samples.partition_point(|&(sk, _)| sk <= q);
        match (k, self.samples.first()) {
            (_, None) => current,
            (0, Some(&(_, u0))) => u0,
            (k, _) => self.samples[k - 1].1,
        }
    }
}

/// Bank (theta, theta', theta'') [rad, rad/s, rad/s^2].
pub type Bank = (f64, f64, f64);

/// The bank under the front axle, the rear axle and the body (CG).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Banks {
    pub front: Bank,
    pub rear: Bank,
    pub body: Bank,
}

/// The banks at (t, x) (module doc).
pub fn banks(p: &Params, u: &Inputs, road: &RoadHistory, t: f64, x: &State) -> Banks {
    let (th_p, dth, ddth) = profiles::bank(p, t);
    let front = (u.road_bank + th_p, dth, ddth);
    if !p.road_axle_delay {
        return Banks {
            front,
            rear: front,
            body: front,
        };
    }
    let l = p.wheelbase();
    let t_r = t - l / x[ix::VX].max(V_MIN);
    let (th_pr, dth_r, ddth_r) = profiles::bank(p, t_r);
    let rear = (road.at(x[ix::S] - l, u.road_bank) + th_pr, dth_r, ddth_r);
    let mix = |a: f64, b: f64| (p.l_r * a + p.l_f * b) / l;
    let body = (
        mix(front.0, rear.0),
        mix(front.1, rear.1),
        mix(front.2, rear.2),
    );
    Banks { front, rear, body }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_replays_the_front_axle_input_a_wheelbase_later_and_stays_bounded() {
        let l = 3.49;
        let mut h = RoadHistory::default();
        assert_eq!(h.at(1.0, 0.7), 0.7, "empty: the current input");
        // 0.15 m per step, input changes every step
        for k in 0..10_000 {
            let s = 0.15 * k as f64;
            h.push(s, k as f64, l);
            // the rear axle at s - L sees the sample whose interval holds s - L
            let q = s - l;
            let want = if q < 0.0 { 0.0 } else { (q / 0.15).floor() };
            assert_eq!(h.at(q, k as f64), want, "k = {k}");
            assert!(h.len() <= (l / 0.15) as usize + 2);
        }
        // standing still with a changing input: bounded, the newest value wins
        let mut h = RoadHistory::default();
        for k in 0..10_000 {
            h.push(5.0, k as f64, l);
        }
        assert_eq!(h.len(), 1);
        assert_eq!(h.at(5.0, 0.0), 9999.0);
        // creeping: merged below L / 1024
        let mut h = RoadHistory::default();
        for k in 0..100_000 {
            h.push(1e-5 * k as f64, (k % 7) as f64, l);
        }
        assert!(h.len() <= MIN_SPACING_DIVISOR as usize + 2, "{}", h.len());
        // constant input: one sample
        let mut h = RoadHistory::default();
        for k in 0..1000 {
            h.push(0.15 * k as f64, 0.02, l);
        }
        assert_eq!(h.len(), 1);
    }
}
