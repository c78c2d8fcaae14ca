//! Sensor noise (design.md sec. 6; paper sec. 3.5) and the seeded Gaussian source shared
//! with the random bank profile.
//!
//! Simulink's Band-Limited White Noise block: a zero-order-held Gaussian sequence with
//! variance = power / sample time (power = the PSD height of the white noise it
//! approximates), plus a mean. The paper's numbers (mean 0.1, PSD 3.5e-5) only make sense in
//! degrees; the parameters here are SI, so the defaults are the paper's values converted:
//! roll angle mean 0.1 deg = 1.745e-3 rad, power 3.5e-5 deg^2 s = 1.066e-8 rad^2 s; roll
//! rate mean 0.1 deg/s, power 3.5e-5 (deg/s)^2 s = 1.066e-8 (rad/s)^2 s. With the default
//! 0.01 s sample time the standard deviation is sqrt(3.5e-3) = 0.059 deg (deg/s).
//!
//! The random numbers are counter based: sample j of channel c is drawn from a ChaCha8
//! generator keyed by the seed with stream (c, j). There is no generator state to carry, so
//! an FMU state saved and restored (or serialized) replays bit for bit, any communication
//! step sees the same held sample, and the same seed always gives the same run.

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Noise channels (ChaCha stream ids; the bank profile has its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Channel {
    RollRate = 1,
    RollAngle = 2,
    YawRate = 3,
    LateralAcceleration = 4,
    /// The random bank profile's knots.
    Bank = 15,
}

/// A standard normal sample, a pure function of (seed, channel, index).
pub fn gaussian(seed: i32, channel: Channel, index: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed as u32 as u64);
    // 4 bits of channel, 60 bits of index (2^60 samples: never reached).
    rng.set_stream(((channel as u64) << 60) | (index & ((1u64 << 60) - 1)));
    StandardNormal.sample(&mut rng)
}

/// One band-limited white-noise channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSpec {
    /// Power (PSD) [unit^2 s].
    pub power: f64,
    /// Mean [unit].
    pub mean: f64,
    /// Sample-and-hold time [s].
    pub sample_time: f64,
    /// Seed.
    pub seed: i32,
}

impl NoiseSpec {
    /// The held noise value at time t: mean + sqrt(power / T_s) N_j with j = floor(t / T_s)
    /// (a tiny tolerance keeps communication points that are multiples of T_s on the new
    /// sample despite rounding). Exactly `mean` when the power is 0.
    pub fn value(&self, channel: Channel, t: f64) -> f64 {
        if self.power == 0.0 {
            return self.mean;
        }
        let j = (t / self.sample_time + 1e-6).floor().max(0.0) as u64;
        self.mean + (self.power / self.sample_time).sqrt() * gaussian(self.seed, channel, j)
    }

    /// The measured value of `truth` at time t. Zero power and zero mean give `truth`
    /// itself, bit for bit.
    pub fn measure(&self, channel: Channel, t: f64, truth: f64) -> f64 {
        if self.power == 0.0 && self.mean == 0.0 {
            return truth;
        }
        truth + self.value(channel, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variance_is_power_over_sample_time_and_mean_holds() {
        let spec = NoiseSpec {
            power: 2.0e-4,
            mean: 0.3,
            sample_time: 0.01,
            seed: 7,
        };
        let n = 200_000;
        let xs: Vec<f64> = (0..n)
            .map(|j| spec.value(Channel::RollRate, j as f64 * 0.01))
            .collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
        println!("mean {mean:.5} (0.3), variance {var:.6} (0.02)");
        assert!((mean - 0.3).abs() < 4.0 * (0.02f64 / n as f64).sqrt());
        assert!((var / 0.02 - 1.0).abs() < 0.02);
        // held between samples
        assert_eq!(
            spec.value(Channel::RollRate, 0.0101),
            spec.value(Channel::RollRate, 0.0199)
        );
        // channels independent, seeds reproducible
        assert_ne!(
            spec.value(Channel::RollRate, 0.5),
            spec.value(Channel::RollAngle, 0.5)
        );
        assert_eq!(gaussian(3, Channel::Bank, 9), gaussian(3, Channel::Bank, 9));
        assert_ne!(gaussian(3, Channel::Bank, 9), gaussian(4, Channel::Bank, 9));
    }

    #[test]
    fn zero_noise_is_exact_truth() {
        let spec = NoiseSpec {
            power: 0.0,
            mean: 0.0,
            sample_time: 0.01,
            seed: 1,
        };
        for x in [0.1234567, -3.0e-9, 0.0] {
            assert_eq!(
                spec.measure(Channel::YawRate, 1.234, x).to_bits(),
                x.to_bits()
            );
        }
    }
}
