//! The observer's augmented state layout, shared by the paper's model (this module's parent) and
//! the absolute-roll model ([`super::abs_roll`]): the wind-force scale, the state dimension and
//! the options that add states, with their indices. A leaf: it imports neither model.

use crate::linear_model::NX;
use serde::{Deserialize, Serialize};

/// Scale of the wind-force state: the observer state holds F_w / S_F [kN].
pub const FW_SCALE: f64 = 1000.0;
/// Augmented state dimension of the paper's observer.
pub const NZ: usize = NX + 2;

/// Which disturbance states the observer carries beyond [x; F_w; theta], and which roll
/// coordinates its internal model uses (parameter `obs_model`, see [`super::abs_roll`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ObsOptions {
    /// Constant roll-rate sensor bias b_p.
    pub gyro_bias: bool,
    /// `obs_model` = 1: internal model in the body's absolute roll angle, with the bank rate
    /// and acceleration as states (z = [beta, r, phi_abs, p_abs, F_w / S_F, theta, theta',
    /// theta''], module [`super::abs_roll`]). false: the paper's model in the roll relative to
    /// the road.
    pub abs_roll: bool,
    /// Time constant tau_b = 1 / omega_b of the bank-rate model theta_d'' = -omega_b^2 theta_d
    /// - 2 omega_b theta_d' (theta_d = theta', critically damped second-order Gauss-Markov) [s].
    pub bank_rate_tau: f64,
    /// Observer poles of the bank-rate and bank-acceleration states (extra, real) [1/s].
    pub bank_rate_pole: f64,
    pub bank_accel_pole: f64,
    /// The sensors are a truck's (`obs_model` = 2, absolute-roll model only): the roll-rate
    /// gyro reads the body's absolute roll rate p_abs, the accelerometer the lateral specific
    /// force a_y + g phi_abs (small angles); the roll angle stays relative to the axles
    /// ([`super::abs_roll`], "Sensors"). false: road-relative roll rate and kinematic a_y.
    #[serde(default)]
    pub imu: bool,
}

impl ObsOptions {
    /// Augmented state dimension.
    pub fn nz(&self) -> usize {
        NZ + 2 * self.abs_roll as usize + self.gyro_bias as usize
    }
    /// Index of the gyro bias state.
    pub fn i_bias(&self) -> Option<usize> {
        self.gyro_bias.then_some(NZ + 2 * self.abs_roll as usize)
    }
    /// Index of the bank-rate state theta' (absolute-roll model only).
    pub fn i_bank_rate(&self) -> Option<usize> {
        self.abs_roll.then_some(NZ)
    }
    /// Index of the bank-acceleration state theta'' = P_b (absolute-roll model only).
    pub fn i_bank_accel(&self) -> Option<usize> {
        self.abs_roll.then_some(NZ + 1)
    }
}
