//! What the plant's outputs depend on (`ModelStructure`), the groups the `init` column of the
//! output rows in [`crate::variables`] names.
//!
//! Within a communication step no output depends on an input: the outputs are those of the
//! state at the end of the last `fmi2DoStep` (or of the initialization), computed with the inputs
//! held over that step; an input set afterwards acts in the next step (the steer and brake inputs
//! through the actuator and wheel states, the wind and bank inputs from the next step on). So
//! every output declares `dependencies=""` in `ModelStructure/Outputs`.
//!
//! In Initialization Mode an output is computed from the initial state (straight running at
//! `vx0`: no roll, yaw, lateral motion, steer or axle roll; wheel speeds and the speed-hold
//! integrator in equilibrium) and the profiles and inputs at the start time. The steer and brake
//! inputs and the actuator and driver parameters only set derivatives there, so no initial
//! unknown depends on them except the driver's steer itself. The groups below list, per physical
//! path, the inputs and parameters that enter.

/// The speed the truck starts with.
pub const SPEED: &[&str] = &["vx0"];

/// The built-in driver's front-steer pulse.
pub const DRIVER: &[&str] = &[
    "driver_profile",
    "driver_t0",
    "driver_peak",
    "driver_duration",
];

/// The lateral wind speed: the input plus the built-in profile.
pub const WIND: &[&str] = &[
    "wind_speed",
    "wind_profile",
    "wind_t0",
    "wind_v0",
    "wind_amp",
    "wind_freq",
];

/// The side force from the wind speed, at the speed `vx0` (attack angle).
pub const AERO: &[&str] = &["C_y", "S_w", "rho_air", "wind_beta_sat", "vx0"];

/// The built-in bank profile (front axle).
pub const BANK_PROFILE: &[&str] = &[
    "bank_profile",
    "bank_t0",
    "bank_mean",
    "bank_std",
    "bank_rate",
    "bank_rise",
    "bank_seed",
];

/// The bank input under the front axle (the rear axle meets the same value first).
pub const BANK_INPUT: &[&str] = &["road_bank"];

/// The rear axle's bank: the front's a wheelbase earlier (`L / vx0`) when delayed; the body's
/// bank is the mix of both by `l_f`, `l_r`.
pub const AXLE_DELAY: &[&str] = &["road_axle_delay", "l_f", "l_r", "vx0"];

/// The speed hold's drive torque: with the speed at `vx0` the error is zero, so the torque is
/// the integrator's start (the rolling-resistance torque; none with `speed_ki` = 0), clamped.
pub const DRIVE: &[&str] = &[
    "speed_hold",
    "speed_ki",
    "drive_torque_max",
    "f_roll",
    "m_s",
    "m_uf",
    "m_ur",
    "R_w",
];

/// The vehicle parameters the vertical loads and the accelerations of the initial state depend
/// on: masses, inertias and geometry (the axle moment balance), suspension, friction and the
/// longitudinal slip of the equilibrium wheel speeds (`R_w`, `Cx_norm`, `f_roll`, `speed_hold`),
/// the wind's lever arms, the tyre model switch. Not the cornering stiffnesses (no slip angle
/// when running straight), the tyre roll stiffnesses (the axles start unrolled), the wheel
/// inertia, the speed-hold gains or the integration step (they only set derivatives).
pub const VEHICLE: &[&str] = &[
    "m_s",
    "m_uf",
    "m_ur",
    "I_xx",
    "I_xz",
    "I_zz",
    "h",
    "r",
    "h_u",
    "l_f",
    "l_r",
    "t_w",
    "k_f",
    "k_r",
    "b_f",
    "b_r",
    "mu",
    "R_w",
    "Cx_norm",
    "f_roll",
    "speed_hold",
    "l_w",
    "h_w",
    "tyre_roll_compliance",
];

/// The noise of each sensor channel (zero power and mean: none).
pub const NOISE_ROLL_RATE: &[&str] = &[
    "noise_power_roll_rate",
    "noise_mean_roll_rate",
    "noise_sample_time",
    "seed",
];
/// See [`NOISE_ROLL_RATE`].
pub const NOISE_ROLL_ANGLE: &[&str] = &[
    "noise_power_roll_angle",
    "noise_mean_roll_angle",
    "noise_sample_time",
    "seed",
];
/// See [`NOISE_ROLL_RATE`].
pub const NOISE_YAW_RATE: &[&str] = &[
    "noise_power_yaw_rate",
    "noise_mean_yaw_rate",
    "noise_sample_time",
    "seed",
];
/// See [`NOISE_ROLL_RATE`].
pub const NOISE_LATERAL: &[&str] = &[
    "noise_power_lateral_acceleration",
    "noise_mean_lateral_acceleration",
    "noise_sample_time",
    "seed",
];

/// What one initial unknown depends on in Initialization Mode: the value of an output row's
/// `init` column in [`crate::variables`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Init {
    /// Zero whatever the knowns (a state of straight running: roll, yaw, lateral motion,
    /// position, steer, axle roll).
    Constant,
    /// `vx0`.
    Speed,
    /// The driver's steer profile.
    Driver,
    /// The total wind speed.
    WindSpeed,
    /// The wind's side force.
    WindForce,
    /// The bank under the front axle (input and profile).
    BankFront,
    /// The profile's bank acceleration (the input's is taken as 0).
    BankAccel,
    /// The bank under the rear axle.
    BankRear,
    /// Angles of the bank under the body (absolute roll angle, suspension roll).
    BodyBank,
    /// The rate of the bank under the body (absolute roll rate): the profile's only, the input's
    /// rate is taken as 0.
    BodyBankRate,
    /// The speed hold's drive torque.
    Drive,
    /// Loads, LTR, accelerations: the whole initial state's forces.
    Loads,
    /// `Loads` plus the lateral accelerometer's noise.
    LoadsLateralNoise,
    /// The body gyro's roll rate: `BodyBankRate` plus its noise.
    BodyBankRollRateNoise,
    /// The suspension roll sensor: `BodyBank` plus its noise.
    BodyBankRollAngleNoise,
    /// Zero plus the roll-rate noise (the road-relative roll rate).
    RollRateNoise,
    /// Zero plus the yaw-rate noise.
    YawRateNoise,
}

impl Init {
    /// The groups of names this dependency combines.
    fn groups(self) -> &'static [&'static [&'static str]] {
        use Init::*;
        match self {
            Constant => &[],
            Speed => &[SPEED],
            Driver => &[DRIVER],
            WindSpeed => &[WIND],
            WindForce => &[WIND, AERO],
            BankFront => &[BANK_PROFILE, BANK_INPUT],
            BankAccel => &[BANK_PROFILE],
            BankRear => &[BANK_PROFILE, BANK_INPUT, AXLE_DELAY],
            BodyBank => &[BANK_PROFILE, BANK_INPUT, AXLE_DELAY],
            BodyBankRate => &[BANK_PROFILE, AXLE_DELAY],
            Drive => &[DRIVE],
            Loads => &[VEHICLE, WIND, AERO, BANK_PROFILE, BANK_INPUT, AXLE_DELAY],
            LoadsLateralNoise => &[
                VEHICLE,
                WIND,
                AERO,
                BANK_PROFILE,
                BANK_INPUT,
                AXLE_DELAY,
                NOISE_LATERAL,
            ],
            BodyBankRollRateNoise => &[BANK_PROFILE, AXLE_DELAY, NOISE_ROLL_RATE],
            BodyBankRollAngleNoise => &[BANK_PROFILE, BANK_INPUT, AXLE_DELAY, NOISE_ROLL_ANGLE],
            RollRateNoise => &[NOISE_ROLL_RATE],
            YawRateNoise => &[NOISE_YAW_RATE],
        }
    }

    /// The inputs and parameters, each once, in first-seen order.
    pub fn names(self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = Vec::new();
        for n in self.groups().iter().flat_map(|g| g.iter()) {
            if !out.contains(n) {
                out.push(n);
            }
        }
        out
    }
}
