//! Sensor noise (the sensor model; paper sec. 3.5) and the seeded Gaussian source shared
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

use crate::params::G;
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

/// What the truck's body-fixed sensors see, noise-free: an IMU (roll gyro, yaw gyro,
/// lateral accelerometer) on the sprung body, on the roll axis, and suspension height
/// sensors that give the body's roll relative to the axles.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodySensors {
    /// Absolute (inertial) roll rate of the body, the roll gyro's reading [rad/s].
    pub roll_rate: f64,
    /// Body roll angle relative to the axles (suspension height sensors) [rad].
    pub roll_angle_rel: f64,
    /// Absolute roll angle of the body phi - theta (not measured; for reference) [rad].
    pub roll_angle_abs: f64,
    /// Angular velocity along the body's z axis, the yaw gyro's reading [rad/s].
    pub yaw_rate: f64,
    /// Specific force along the body's lateral axis, the accelerometer's reading [m/s^2].
    pub specific_force_y: f64,
}

/// The motion and road the body sensors respond to.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyMotion {
    /// Body roll angle phi relative to the road under the body and its rate p [rad, rad/s].
    pub phi: f64,
    pub p: f64,
    /// Yaw rate r about the road normal [rad/s].
    pub r: f64,
    /// Lateral acceleration of the roll-axis point above O in the road (yaw) frame,
    /// a_y = v_y' + r v_x [m/s^2].
    pub a_y: f64,
    /// Bank under the body theta (theta_c of road.rs) and its rate theta' [rad, rad/s].
    pub theta: f64,
    pub theta_dot: f64,
    /// Body roll relative to the axles (suspension height sensors) [rad]: the mean of the
    /// front and rear suspension deflections phi_j - phi_aj (phi_j = phi + theta_j - theta_c
    /// the body's roll relative to the road at axle j, phi_aj the axle's tyre roll; loads.rs).
    /// phi itself on rigid axles without the axle delay.
    pub phi_susp: f64,
}

/// The body sensors' true readings.
///
/// Frames: the road (yaw) frame R has x forward, y left, z along the road normal; the
/// road under the body is banked by theta, i.e. R is the level frame rolled by -theta
/// about x (gravity in R is g (0, sin theta, -cos theta): theta > 0 pushes +y). The body
/// frame B is R rolled by phi about x (phi > 0 moves the CG to -y: the body's z axis is
/// (0, -sin phi, cos phi) in R, its y axis e_yB = (0, cos phi, sin phi)).
///
/// Roll gyro. The angular velocity of B is that of R plus phi' about x; R itself turns
/// with r about its z axis and rolls with -theta' about x, so in R
///   omega = (p - theta', 0, r).
/// The body's x axis is R's x axis (the roll is about x), so the roll gyro reads
///   omega . e_xB = p - theta'   (the absolute roll rate; theta' = 0 on a constant bank).
///
/// Yaw gyro. The body's z axis is e_zB = (0, -sin phi, cos phi), so
///   omega . e_zB = r cos phi,
/// exact for this kinematic chain (to first order in phi it is r; the difference
/// r (1 - cos phi) is second order, 0.14 % at 3 deg).
///
/// Accelerometer. It measures the specific force f = a - g_vec (acceleration minus the
/// gravitational acceleration). Mounted on the roll axis at height r above the ground point
/// O, its acceleration in R is that of the roll-axis point, a = (a_x, a_y, 0) (no roll-lever
/// terms; the roll axis' own lateral acceleration r theta'' from the bank's roll is neglected
/// as in the dynamics), so f = (a_x, a_y - g sin theta, g cos theta) and along e_yB
///   f_y = (a_y - g sin theta) cos phi + g cos theta sin phi
///       = a_y cos phi + g sin(phi - theta).
/// For small angles f_y = a_y + g (phi - theta) = a_y + g phi_abs; a truck standing on a
/// bank (a_y = 0) reads g sin(phi - theta) with phi its static lean.
pub fn body_sensors(m: &BodyMotion) -> BodySensors {
    let (sphi, cphi) = m.phi.sin_cos();
    let (sth, cth) = m.theta.sin_cos();
    BodySensors {
        roll_rate: m.p - m.theta_dot,
        roll_angle_rel: m.phi_susp,
        roll_angle_abs: m.phi - m.theta,
        yaw_rate: m.r * cphi,
        specific_force_y: (m.a_y - G * sth) * cphi + G * cth * sphi,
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
