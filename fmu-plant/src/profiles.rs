//! Built-in disturbance and driver profiles (the scenarios of docs/results.md). Each is a pure function of
//! time and the parameters, so it has no state to save; they ADD to the plant's inputs.
//!
//! - wind: 1 = step to `wind_v0` at `wind_t0` (S1: 220 km/h at 2 s); 2 = from `wind_t0`,
//!   `wind_v0 + wind_amp sin(2 pi wind_freq (t - wind_t0))` (S2: mean 165 km/h, 0.25 Hz,
//!   amplitude 55 km/h chosen).
//! - bank: 1 = smooth step of `bank_mean` starting at `bank_t0` with rise time
//!   `bank_rise`; 2 = Gaussian knots theta_k = bank_mean + bank_std N_k at
//!   t_k = bank_t0 + k / bank_rate (k >= 1; theta_0 = 0 at bank_t0, so the run starts on a
//!   flat road), joined by the quintic smoothstep q(u) = 10u^3 - 15u^4 + 6u^5, which has
//!   q' = q'' = 0 at both knots: theta, theta' and theta'' = P_b (eq. 6) are continuous;
//!   3 = from `bank_t0`, the sine theta = bank_mean sin(2 pi bank_rate (t - bank_t0)) with
//!   theta' = bank_mean w cos(.), theta'' = -bank_mean w^2 sin(.) (w = 2 pi bank_rate; a
//!   single-frequency road twist, e.g. 2 Hz for the axle-delay checks of road.rs).
//! - driver: 1 = raised-cosine front-steer pulse
//!   delta = peak (1 + cos(2 pi (t - t0) / D)) / 2 for |t - t0| <= D/2 (S3: 10 deg peak at 2 s).

use crate::params::Params;
use crate::sensors::{gaussian, Channel};
use std::f64::consts::PI;

/// Wind speed of the built-in profile at t [m/s].
pub fn wind(p: &Params, t: f64) -> f64 {
    match p.wind_profile {
        1 if t >= p.wind_t0 => p.wind_v0,
        2 if t >= p.wind_t0 => {
            p.wind_v0 + p.wind_amp * (2.0 * PI * p.wind_freq * (t - p.wind_t0)).sin()
        }
        _ => 0.0,
    }
}

/// Quintic smoothstep and its first two derivatives on u in [0, 1] (clamped outside).
pub fn smoothstep5(u: f64) -> (f64, f64, f64) {
    if u <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if u >= 1.0 {
        (1.0, 0.0, 0.0)
    } else {
        let u2 = u * u;
        let u3 = u2 * u;
        (
            u3 * (10.0 - 15.0 * u + 6.0 * u2),
            30.0 * u2 * (1.0 - u) * (1.0 - u),
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
        )
    }
}

/// Value of random knot k (k >= 1; knot 0 is the flat road).
fn bank_knot(p: &Params, k: u64) -> f64 {
    if k == 0 {
        0.0
    } else {
        p.bank_mean + p.bank_std * gaussian(p.bank_seed, Channel::Bank, k)
    }
}

/// Bank angle of the built-in profile at t: (theta, theta', theta'') [rad, rad/s, rad/s^2].
pub fn bank(p: &Params, t: f64) -> (f64, f64, f64) {
    match p.bank_profile {
        1 => {
            let (q, dq, ddq) = smoothstep5((t - p.bank_t0) / p.bank_rise);
            let a = p.bank_mean;
            (
                a * q,
                a * dq / p.bank_rise,
                a * ddq / (p.bank_rise * p.bank_rise),
            )
        }
        2 if t > p.bank_t0 => {
            let s = (t - p.bank_t0) * p.bank_rate;
            let k = s.floor();
            let u = s - k;
            let k = k as u64;
            let (a, b) = (bank_knot(p, k), bank_knot(p, k + 1));
            let (q, dq, ddq) = smoothstep5(u);
            let d = b - a;
            (
                a + d * q,
                d * dq * p.bank_rate,
                d * ddq * p.bank_rate * p.bank_rate,
            )
        }
        3 if t > p.bank_t0 => {
            let w = 2.0 * PI * p.bank_rate;
            let (sn, cs) = (w * (t - p.bank_t0)).sin_cos();
            (
                p.bank_mean * sn,
                p.bank_mean * w * cs,
                -p.bank_mean * w * w * sn,
            )
        }
        _ => (0.0, 0.0, 0.0),
    }
}

/// Driver front steer of the built-in profile at t [rad].
pub fn driver(p: &Params, t: f64) -> f64 {
    match p.driver_profile {
        1 if (t - p.driver_t0).abs() <= 0.5 * p.driver_duration => {
            p.driver_peak * 0.5 * (1.0 + (2.0 * PI * (t - p.driver_t0) / p.driver_duration).cos())
        }
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DEG;

    #[test]
    fn bank_derivatives_are_consistent_and_statistics_match() {
        let mut p = Params::DEFAULT;
        p.bank_profile = 2;
        // finite-difference check of theta' and theta'' (continuity across knots too)
        let h = 1e-5;
        for i in 1..400 {
            let t = i as f64 * 0.0123;
            let (th_m, d_m, _) = bank(&p, t - h);
            let (_, d0, dd0) = bank(&p, t);
            let (th_p, d_p, _) = bank(&p, t + h);
            assert!(
                ((th_p - th_m) / (2.0 * h) - d0).abs() < 1e-5,
                "theta' at {t}"
            );
            assert!(
                ((d_p - d_m) / (2.0 * h) - dd0).abs() < 1e-3,
                "theta'' at {t}"
            );
        }
        // knots: mean 2 deg, variance 2 deg^2
        let n = 20_000;
        let ks: Vec<f64> = (1..=n).map(|k| bank_knot(&p, k) / DEG).collect();
        let m = ks.iter().sum::<f64>() / n as f64;
        let v = ks.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
        println!("bank knots: mean {m:.3} deg (2), variance {v:.3} deg^2 (2)");
        assert!((m - 2.0).abs() < 0.05);
        assert!((v / 2.0 - 1.0).abs() < 0.05);
        // knot values hit at knot times
        let (th, _, _) = bank(&p, 3.0 / p.bank_rate + 1e-12);
        assert!((th - bank_knot(&p, 3)).abs() < 1e-9);
    }

    #[test]
    fn sine_bank_derivatives_are_consistent() {
        let mut p = Params::DEFAULT;
        p.bank_profile = 3;
        p.bank_mean = 0.5 * DEG;
        let h = 1e-5;
        for i in 1..400 {
            let t = i as f64 * 0.0123;
            let (th_m, d_m, _) = bank(&p, t - h);
            let (th, d0, dd0) = bank(&p, t);
            let (th_p, d_p, _) = bank(&p, t + h);
            assert!(((th_p - th_m) / (2.0 * h) - d0).abs() < 1e-6);
            assert!(((d_p - d_m) / (2.0 * h) - dd0).abs() < 1e-4);
            assert!((th - p.bank_mean * (2.0 * PI * 2.0 * t).sin()).abs() < 1e-15);
        }
        assert_eq!(bank(&p, -0.1), (0.0, 0.0, 0.0));
    }

    #[test]
    fn wind_and_driver_profiles() {
        let mut p = Params::DEFAULT;
        assert_eq!(wind(&p, 5.0), 0.0);
        p.wind_profile = 1;
        assert_eq!(wind(&p, 1.999), 0.0);
        assert_eq!(wind(&p, 2.0), p.wind_v0);
        p.driver_profile = 1;
        assert!((driver(&p, 2.0) - 10.0 * DEG).abs() < 1e-15);
        assert_eq!(driver(&p, 2.0 + 0.51 * p.driver_duration), 0.0);
        assert!(driver(&p, 2.0 + 0.25 * p.driver_duration) > 0.0);
    }
}
