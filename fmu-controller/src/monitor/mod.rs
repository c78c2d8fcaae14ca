//! Safety monitor (issue 11, phase 1): activation by speed, sensor fault detection, fall-back
//! to no intervention, bounded steering authority. Pure Rust, no heap per step (fixed-size
//! windows and event list), `Clone` + serde (the FMU state is serialized with postcard), never
//! panics, never produces NaN whatever it is given (NaN, inf, 1e300, h <= 0 included).
//!
//! # For the integrator
//!
//! ```text
//! // once, next to the controller (a field of `Controller`, so it is in the FMU state):
//! let s = MonitorSettings::default(); s.validate()?; let mut mon = Monitor::new(s);
//!
//! // once per COMMUNICATION step h (in RolloverController::do_step before the sub-step loop,
//! // or in Controller::step when it is called with the whole step): not per sub-step, since
//! // the rate and noise tests compare consecutive samples over h
//! let out = mon.step(h, &MonitorInput {
//!     roll_rate: m.roll_rate, roll_angle: m.roll_angle, yaw_rate: m.yaw_rate,
//!     lat_acc: m.lat_acc, vx: m.vx,
//!     steer_cmd: [self.out.delta_f, self.out.delta_r],   // own command applied last step
//!     driver_steer: m.delta_f_driver,
//!     innovations: Some(nu),        // y - C z - D u_y, computed before dob.step (or None)
//!     expected_yaw_rate: None });
//! if out.restart_observer {         // the command is already zero when this comes
//!     // Dob state z (and its P_b filter) to zero, DRC Q-filter states, LQC / servo
//!     // integrators, u_ctrl and the MPC's previous input / warm start to zero
//! }
//! // in the "total command, limited in magnitude and rate" loop, BEFORE the rate limit
//! // (so the fade respects steer_rate_max), for every controlled input (steer and brake
//! // differential):   want = clamp(out.gain * (u_ctrl[k] + offset[k]), umax[k])
//! // the observer keeps getting the command actually applied (self.out), as today
//! for e in out.events.iter() {      // only on transitions, never every step
//!     log(if e.is_warning() { Warning } else { Info }, &e.to_string());
//! }
//! // FMU outputs: active = out.active (Boolean), sensor_fault = out.sensor_fault (Integer)
//! ```
//!
//! `steer_cmd` is the controller's own road-wheel steer command that was applied over the
//! last step (after the gain, without the driver's part), `driver_steer` the driver's front
//! steer. `innovations` are y - y_hat per sensor [p, phi, r, a_y] (measurement minus the
//! observer's predicted measurement, same units as the measurements), `None` if not available.
//! `expected_yaw_rate` replaces the built-in steady-state yaw response (see below). With
//! `start_active` (default) a run that starts above v_on starts at full gain without a
//! restart, so S1-S3 run as without the monitor; a run that starts slow fades in when fast.
//!
//! Channels and bits of [`MonitorOutput::sensor_fault`]: bit 0 (1) roll rate, bit 1 (2) roll
//! angle, bit 2 (4) yaw rate, bit 3 (8) lateral acceleration, bit 4 (16) speed, bit 5 (32) no
//! response to steering (not a sensor: the steering or the truck). The mask is latched while
//! in fall-back and cleared at recovery. A cross-check that compares two sensors sets both
//! bits (it cannot tell which one is wrong).
//!
//! # Sensor meanings assumed (the plant's defaults)
//!
//! `roll_rate` the body gyro's absolute roll rate p_abs = p - theta' (theta the road bank),
//! `roll_angle` the suspension roll angle relative to the axles/road phi, `yaw_rate` r,
//! `lat_acc` the accelerometer's specific force f_y = a_y + g (phi - theta) (small angles),
//! `vx` the longitudinal speed. With the road-relative sensors (`roll_rate_rel_meas`,
//! `lateral_acceleration_kin_meas`) every check stays valid (their residuals are smaller);
//! the bank allowances below may then be tightened.
//!
//! # Noise assumed
//!
//! The paper's noise on roll rate and roll angle: mean 0.1 deg(/s), std 0.059 deg(/s) per
//! 0.01 s sample. Yaw rate and lateral acceleration noise-free by default. The thresholds
//! leave room for a truck with per-sample noise std up to about 0.15 deg/s, 0.15 deg,
//! 0.15 deg/s and 0.05 m/s^2 (2.5x the paper's on the roll channels): jump allowances are 7x
//! that (10 m/s^2 on the specific force, for gust steps), the "moving" activity levels 8x, the
//! noise alarm 1.7x on the angular channels (4.2x the paper's roll noise, so 10x noise is
//! found) and 0.2 m/s^2 on the specific force. The noise test assumes h <= 0.02 s (it is off
//! for longer steps). A quantized sensor needs `zero_check` off and a `stuck_band` above its
//! resolution.
//!
//! # Detectors (defaults in [`MonitorSettings::default`], each with its reason)
//!
//! 1. Range: a value no truck can show (|p| > 60 deg/s, |phi| > 20 deg, |r| > 90 deg/s,
//!    |f_y| > 20 m/s^2, v_x outside [-20, 70] m/s). Immediate. (No friction bound on the yaw
//!    rate: |r| <= a_max / v_x holds in a steady turn only; a truck that a gust sets sliding
//!    yaws faster, and the bound read such a slide as a yaw-rate fault.)
//! 2. Rate: a jump between two samples larger than the physical rate limit times h plus an
//!    allowance (roll acceleration 600 deg/s^2, roll rate 60 deg/s, yaw acceleration
//!    170 deg/s^2, jerk 300 m/s^3 + 10 m/s^2 for gust steps, longitudinal acceleration
//!    15 m/s^2). Immediate.
//! 3. Zero: a reading that becomes exactly 0.0 after a non-zero one and stays there for
//!    `zero_persistence` (a continuous signal, noisy or not, never lands on 0.0 bit for bit).
//! 4. Stuck: the channel's spread over `stuck_window` (0.5 s) stays within `stuck_band` for
//!    `stuck_persistence` (0.3 s) while the truck moves (the steer, or two other channels,
//!    beyond their activity levels: one other channel alone may be that channel's fault), or
//!    while the channel had noise before (a noisy sensor that goes flat has stopped).
//! 5. Noise: the per-sample noise estimated from second differences (robust to single
//!    spikes: clipped) above `noise_std_max` for `noise_persistence`. Only for h <= 0.02 s.
//! 6. Yaw rate vs lateral acceleration: f_y - v_x r - g phi = v_y' - g theta (IMU) or
//!    v_y' - g phi (kinematic a_y): low-passed (1 s), bounded by g sin(10 deg) = 1.7 m/s^2 of
//!    bank plus the filtered sideslip transients; alarm above 3 m/s^2.
//! 7. Roll rate vs roll angle: HP(int p) - HP(phi) = HP(-theta) (+ 0.1 deg/s mean x tau):
//!    with tau = 10 s bounded by the bank's excursion (10 deg in S3), alarm above 14 deg.
//! 8. Innovations: RMS of y - y_hat per sensor (low-pass tau 0.5 s) over its scale.
//! 9. No response to steering: the controller's command moved by >= 3 deg within 1 s while
//!    neither the yaw rate nor the lateral acceleration moved by 15 % of the linear
//!    steady-state response G(v_x) = v_x / (L (1 + K_us v_x^2)) to that move, for 0.2 s.
//!    With all four sensors flat (dead), a command move of 0.5 deg suffices (0.03 s). A
//!    command winding up at 10 deg/s on dead sensors peaks under 1 deg, at the 30 deg/s rate
//!    limit near 2 deg (the 0.2 s fault fade included): never full lock.
//!
//! # Detection latencies (tests, synthetic linear truck at 55 km/h, paper noise)
//!
//! Stuck 0.78 s (window 0.5 + persistence 0.3; a noisy channel also when nothing moves),
//! zero 0.04 s (or at once by the rate test if the value was large), 10x noise 0.5 s
//! (roll angle 0.08 s by the rate test), dropout of all sensors 0-0.05 s, 2 deg/s roll-rate
//! bias 9.5-11 s, roll-rate drift 0.1 deg/s per s 22 s, dead sensors under a command
//! winding up: 0.05-0.13 s. `monitor_fault_matrix_latency_table` prints the full table.
//!
//! # What cannot be detected with these sensors (honest list, the table shows it)
//!
//! - A roll-angle bias (2 deg) or a slow roll-angle drift: the road bank explains it (the
//!   observer has the same rank defect). A bias that appears as a step is caught by the rate
//!   test (2 deg > 1.6 deg per sample); a slow one only at 20 deg (range) or when it moves
//!   faster than 14 deg per 10 s against the roll rate.
//! - A 1 m/s^2 lateral-acceleration bias: 5.8 deg of bank explain it; any bias below
//!   3 m/s^2 - g sin(bank) goes unnoticed by the cross-check; a slow lateral-acceleration or
//!   yaw-rate drift is found only when it exceeds that (at 15 m/s, 3 m/s^2 is 11 deg/s of yaw
//!   rate), so a 2 deg/s yaw-rate bias is not found either (it shifts the residual by
//!   0.53 m/s^2 at 55 km/h, a third of the bank allowance).
//! - A roll-rate bias below 1.4 deg/s (10 s x 1.4 deg/s = 14 deg) with the absolute gyro on a
//!   banked road; a 2 deg/s bias takes 9.5-11 s.
//! - A noise-free channel (yaw rate, specific force) stuck while nothing moves (steady
//!   cornering, straight driving in calm air): no harm either while the controller has
//!   nothing to do; it is found 0.8 s after the truck or the steer moves.
//! - Isolation: a cross-check sets the bits of both sensors it compares.

// The detectors run over the channels [p, phi, r, f_y, v_x] in parallel arrays (values,
// windows, filters, settings): an index reads better than zipping five arrays.
#![allow(clippy::needless_range_loop)]

pub mod detect;
#[cfg(test)]
mod tests;

use crate::vehicle::G;
use detect::{decay, Lp, Persist, Window};
use serde::{Deserialize, Serialize};
use std::fmt;

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Inputs are clamped to +-BIG inside the filters (after the range check), so that squares and
/// products stay finite whatever the caller passes.
const BIG: f64 = 1e9;

/// Sensor channels (index = bit).
pub const ROLL_RATE: usize = 0;
pub const ROLL_ANGLE: usize = 1;
pub const YAW_RATE: usize = 2;
pub const LAT_ACC: usize = 3;
pub const SPEED: usize = 4;
/// Bit of [`MonitorOutput::sensor_fault`] for "no response to steering".
pub const NO_RESPONSE_BIT: i32 = 1 << 5;
/// Channel names (for messages).
pub const CHANNEL_NAMES: [&str; 6] = [
    "roll_rate",
    "roll_angle",
    "yaw_rate",
    "lateral_acceleration",
    "vx",
    "steering response",
];

/// Display unit and scale per channel (SI value / scale = shown value).
fn unit(ch: usize) -> (&'static str, f64) {
    match ch {
        ROLL_RATE | YAW_RATE => ("deg/s", DEG),
        ROLL_ANGLE => ("deg", DEG),
        LAT_ACC => ("m/s^2", 1.0),
        SPEED => ("m/s", 1.0),
        _ => ("deg", DEG),
    }
}

/// Every threshold of the monitor (SI units). See the module doc and each field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MonitorSettings {
    // ---- activation ----
    /// The controller acts above this speed [m/s]. 8 m/s (29 km/h): the controller's linear
    /// model is scheduled on v_x and its lateral dynamics scale with 1/v_x (singular at
    /// v_x -> 0); below ~8 m/s a truck cannot reach a rollover-critical lateral acceleration
    /// without steering far more than the 20 deg the controller may add.
    pub v_on: f64,
    /// ... and stops below this one [m/s]. 6 m/s: 2 m/s of hysteresis is more than speed
    /// ripple in a brake or a gear change, so the controller does not chatter on and off.
    pub v_off: f64,
    /// Time for the command gain to go 0 -> 1 or 1 -> 0 [s]. 0.5 s: at the 20 deg limit the
    /// command then changes at most 40 deg/s, near the 30 deg/s steering rate limit, so the
    /// fade itself is no step for the truck; short against the 1-2 s of a rollover event.
    pub fade_time: f64,
    /// Time for the gain to fall 1 -> 0 on a fault [s]. 0.2 s: a command computed from a
    /// faulty sensor is worse than none, so it goes faster than the activation fade (multiply
    /// before the controller's rate limiter: the 30 deg/s steering rate then shapes the
    /// return); with dead sensors and a command winding up at 10 deg/s it keeps the largest
    /// command under 1 deg (see the tests).
    pub fault_fade_time: f64,
    /// After an observer restart the gain stays 0 this long before fading in [s]. 0.3 s:
    /// the slowest Table 1 observer pole (-13 1/s) decays to e^-4 = 2 % in 0.31 s.
    pub restart_settle_time: f64,
    /// A fall-back ends after every sensor has been plausible this long [s]. 2 s: longer than
    /// the 0.5 s stuck window plus the 0.3 s persistence, so a sensor that fails on and off
    /// (a loose connector) keeps the controller off instead of switching it at each dropout.
    pub recovery_time: f64,
    /// After this many faults within one activation (speed above v_on) the monitor trips:
    /// fall-back until the truck is slow again. 3: a fault that comes back twice after 2 s of
    /// plausibility (e.g. a truck that does not respond to steering) is not a glitch.
    pub max_faults: u32,
    /// The first step at or above v_on starts at full gain without a restart request (the
    /// observer was just initialized): the scenarios that start at speed run as before.
    pub start_active: bool,
    // ---- range ----
    /// |value| above which a reading is impossible [rad/s, rad, rad/s, m/s^2]: roll rate
    /// 60 deg/s (3x the 20 deg/s of the severest healthy runs), roll angle 20 deg (suspension
    /// travel; the truck tips over near 10 deg), yaw rate 90 deg/s (a 10 m turning radius at
    /// walking speed), specific force 20 m/s^2: 1 g of tyre force plus the side force of the
    /// strongest crosswind the controller is specified for (the 300 km/h top of the critical-
    /// crosswind study's bracket: 9.1 m/s^2 on the default truck), plus the gravity of body roll.
    /// 15 m/s^2 (without the wind) switched the LQC off at 60-70 km/h in 290-300 km/h gusts,
    /// which it otherwise keeps on its wheels.
    pub range_max: [f64; 4],
    /// Plausible speed range [m/s]: -20 (reversing) to 70 (252 km/h).
    pub vx_range: [f64; 2],
    // ---- rate ----
    /// Largest physical rate of change [rad/s^2, rad/s, rad/s^2, m/s^3, m/s^2]: roll
    /// acceleration 600 deg/s^2 (the bank of S2 accelerates the road by up to ~120 deg/s^2,
    /// 5x), roll rate 60 deg/s, yaw acceleration 170 deg/s^2 (3 rad/s^2, more than the tyres'
    /// yaw moment over I_zz), jerk 300 m/s^3 (steering at 30 deg/s through the front
    /// tyres: ~20 m/s^3; gust steps are in the allowance below), longitudinal acceleration
    /// 15 m/s^2 (1.5 g).
    pub rate_max: [f64; 5],
    /// Allowance per sample jump [rad/s, rad, rad/s, m/s^2, m/s]: 1 deg/s, 1 deg, 1 deg/s,
    /// 0.5 m/s (7x the difference of two samples of the assumed noise); 10 m/s^2 on the
    /// specific force: a crosswind step is a step of lateral force (S1's 220 km/h step moves
    /// it by 4.9 m/s^2 in one 0.01 s sample, measured on the closed loop; the side force grows
    /// with the square of the wind speed, so the 300 km/h top of the critical-crosswind study's
    /// bracket moves it by 9.1 m/s^2; 5 m/s^2 switched the MPC off in 290 km/h gusts).
    pub jump_allowance: [f64; 5],
    // ---- zero ----
    /// Detect readings that become exactly 0.0 (turn off for quantized sensors).
    pub zero_check: bool,
    /// How long an exact 0.0 must last [s]: 0.05 s (5 samples).
    pub zero_persistence: f64,
    // ---- stuck ----
    /// Window of the stuck test [s]: 0.5 s (50 samples of the paper's noise span ~4.5
    /// standard deviations, 0.27 deg; short against a 1-2 s rollover event).
    pub stuck_window: f64,
    /// A channel whose spread over the window is within this is stuck [SI per channel]:
    /// 0.01 deg/s, 0.01 deg, 0.01 deg/s, 0.002 m/s^2 (a stuck or zeroed sensor has spread 0;
    /// the paper's noise 0.27 deg).
    pub stuck_band: [f64; 4],
    /// ... if another channel's spread reaches its activity level [SI per channel]: 1.2 deg/s,
    /// 1.2 deg, 1.2 deg/s, 0.4 m/s^2 (8x the assumed noise std: noise alone is no motion).
    pub activity: [f64; 4],
    /// ... or the steer (driver + controller, front - rear) moved by this [rad] at a speed
    /// of at least v_off: 0.5 deg (2 deg/s of yaw rate at 15 m/s; at standstill the driver
    /// may turn the wheel without any sensor moving).
    pub activity_steer: f64,
    /// ... or the channel itself was noisy: its slow noise estimate (low-pass 5 s) is at
    /// least this [SI per channel]: 0.02 deg/s, 0.02 deg, 0.02 deg/s, 0.007 m/s^2 (a third of
    /// the paper's 0.059; a smooth noise-free signal stays below 0.002): a sensor whose noise
    /// vanishes has stopped measuring, whatever the truck does.
    pub stuck_noise_min: [f64; 4],
    /// The stuck condition must hold this long [s]: 0.3 s (the channel gets 0.3 s to respond
    /// to the motion of the others: the truck's yaw and roll respond within ~0.2 s).
    pub stuck_persistence: f64,
    // ---- noise ----
    /// Per-sample noise std above which a channel is faulty [SI per channel]: 0.25 deg/s,
    /// 0.25 deg, 0.25 deg/s (1.7x the assumed noise; 4.2x the paper's), 0.2 m/s^2 (the
    /// noise-free specific force of the closed loop already shows 0.14 m/s^2 through gust
    /// steps and wheel lift in S1-S2, measured; plus 0.05 m/s^2 of sensor noise).
    pub noise_std_max: [f64; 4],
    /// Low-pass time constant of the squared second differences [s]: 0.5 s (50 samples:
    /// relative std of the estimate 0.2).
    pub noise_tau: f64,
    /// Persistence of the noise alarm [s]: 0.3 s.
    pub noise_persistence: f64,
    // ---- cross-checks ----
    /// Low-pass time constant of f_y - v_x r - g phi [s]: 1 s (the sideslip transient
    /// v_y' of a gust or lane change integrates to a bounded v_y change, which the filter
    /// turns into at most Delta v_y / tau, ~0.5 m/s^2).
    pub yaw_lat_tau: f64,
    /// Alarm level of the filtered residual [m/s^2]: 3.0 = g sin(10 deg) of road bank
    /// (1.7) + sideslip transients; the healthy closed-loop peak is 2.39 (S3: 10 deg bank,
    /// lane change and a 10 deg steer pulse, measured), 1.25x margin.
    pub yaw_lat_threshold: f64,
    /// High-pass time constant of the roll-rate / roll-angle residual [s]: 10 s (the 0.1
    /// deg/s mean of the paper's gyro noise then costs 1 deg; a bias b shows as b tau).
    pub roll_tau: f64,
    /// Alarm level [rad]: 14 deg = 12 deg of bank excursion (S3's 10 deg ramp) + the 1 deg of
    /// gyro mean + margin. With a road-relative roll-rate sensor 3 deg suffice.
    pub roll_threshold: f64,
    /// Persistence of the cross-check and innovation alarms [s]: 0.3 s.
    pub cross_persistence: f64,
    /// A residual counts as plausible again (for recovery) below this fraction of its alarm
    /// level: 0.5 (hysteresis).
    pub recover_ratio: f64,
    // ---- innovations ----
    /// RMS innovation per sensor at the alarm [SI]: 4 deg/s, 0.6 deg, 14 deg/s, 1.5 m/s^2:
    /// twice the healthy peaks measured on the closed loop in S1-S3 (LQC and MPC, paper
    /// noise) with either observer gain: pole placement 1.96 deg/s, 0.11 deg, 6.8 deg/s,
    /// 0.69 m/s^2 (at the 220 km/h gust step of S1: the innovations are large while the
    /// observer catches up with a disturbance step), Kalman 0.26 deg/s, 0.28 deg, 0.32 deg/s,
    /// 0.69 m/s^2. A weak fault detector, mainly for noise and jumps.
    pub innov_scale: [f64; 4],
    /// Low-pass time constant of the squared innovations [s]: 0.5 s.
    pub innov_tau: f64,
    /// Alarm level of RMS / scale: 1.
    pub innov_threshold: f64,
    // ---- steering response ----
    /// Wheelbase L [m] (3.49 m, the default truck's l_f + l_r).
    pub wheelbase: f64,
    /// Understeer gradient K_us [s^2/m] (6.3e-4, the default truck's).
    pub k_us: f64,
    /// Window of the response test [s]: 1 s (the truck's yaw rate reaches most of its
    /// steady-state response within ~0.5 s).
    pub nr_window: f64,
    /// Command move that must show a response [rad]: 3 deg (the authority the controller
    /// keeps whatever the truck does: bounded authority).
    pub nr_steer_min: f64,
    /// Fraction of the expected response below which there is none: 0.15.
    pub nr_ratio: f64,
    /// The no-response condition must hold this long [s]: 0.2 s (the steering actuator and
    /// the truck's yaw take ~0.1-0.2 s to follow a command move).
    pub nr_persistence: f64,
    /// Dead truck: a command move of this much [rad] over the response window while all
    /// four sensors stay within their stuck bands is "no response" at once: 0.5 deg (the
    /// front tyres alone move the specific force by 0.36 m/s^2 for 0.5 deg, 180x the band).
    pub dead_steer_min: f64,
    /// ... after this persistence [s]: 0.03 s (three samples: the co-simulation delay
    /// between a command and the sensor reading that shows it is two steps).
    pub dead_persistence: f64,
}

impl Default for MonitorSettings {
    fn default() -> Self {
        MonitorSettings {
            v_on: 8.0,
            v_off: 6.0,
            fade_time: 0.5,
            fault_fade_time: 0.2,
            restart_settle_time: 0.3,
            recovery_time: 2.0,
            max_faults: 3,
            start_active: true,
            range_max: [60.0 * DEG, 20.0 * DEG, 90.0 * DEG, 20.0],
            vx_range: [-20.0, 70.0],
            rate_max: [600.0 * DEG, 60.0 * DEG, 170.0 * DEG, 300.0, 15.0],
            jump_allowance: [1.0 * DEG, 1.0 * DEG, 1.0 * DEG, 10.0, 0.5],
            zero_check: true,
            zero_persistence: 0.05,
            stuck_window: 0.5,
            stuck_band: [0.01 * DEG, 0.01 * DEG, 0.01 * DEG, 0.002],
            activity: [1.2 * DEG, 1.2 * DEG, 1.2 * DEG, 0.4],
            activity_steer: 0.5 * DEG,
            stuck_noise_min: [0.02 * DEG, 0.02 * DEG, 0.02 * DEG, 0.007],
            stuck_persistence: 0.3,
            noise_std_max: [0.25 * DEG, 0.25 * DEG, 0.25 * DEG, 0.2],
            noise_tau: 0.5,
            noise_persistence: 0.3,
            yaw_lat_tau: 1.0,
            yaw_lat_threshold: 3.0,
            roll_tau: 10.0,
            roll_threshold: 14.0 * DEG,
            cross_persistence: 0.3,
            recover_ratio: 0.5,
            innov_scale: [4.0 * DEG, 0.6 * DEG, 14.0 * DEG, 1.5],
            innov_tau: 0.5,
            innov_threshold: 1.0,
            wheelbase: 3.49,
            k_us: 6.3e-4,
            nr_window: 1.0,
            nr_steer_min: 3.0 * DEG,
            nr_ratio: 0.15,
            nr_persistence: 0.2,
            dead_steer_min: 0.5 * DEG,
            dead_persistence: 0.03,
        }
    }
}

impl MonitorSettings {
    /// Check the settings: finite, positive where needed, v_off < v_on.
    pub fn validate(&self) -> Result<(), String> {
        let pos: [(&str, f64); 15] = [
            ("dead_steer_min", self.dead_steer_min),
            ("v_on", self.v_on),
            ("stuck_window", self.stuck_window),
            ("noise_tau", self.noise_tau),
            ("yaw_lat_tau", self.yaw_lat_tau),
            ("yaw_lat_threshold", self.yaw_lat_threshold),
            ("roll_tau", self.roll_tau),
            ("roll_threshold", self.roll_threshold),
            ("innov_tau", self.innov_tau),
            ("innov_threshold", self.innov_threshold),
            ("wheelbase", self.wheelbase),
            ("nr_window", self.nr_window),
            ("nr_steer_min", self.nr_steer_min),
            ("nr_ratio", self.nr_ratio),
            ("recover_ratio", self.recover_ratio),
        ];
        for (n, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("monitor: {n} = {v} must be finite and > 0"));
            }
        }
        let nonneg: [(&str, f64); 11] = [
            ("fault_fade_time", self.fault_fade_time),
            ("dead_persistence", self.dead_persistence),
            ("stuck_persistence", self.stuck_persistence),
            ("nr_persistence", self.nr_persistence),
            ("v_off", self.v_off),
            ("fade_time", self.fade_time),
            ("restart_settle_time", self.restart_settle_time),
            ("recovery_time", self.recovery_time),
            ("zero_persistence", self.zero_persistence),
            ("noise_persistence", self.noise_persistence),
            ("cross_persistence", self.cross_persistence),
        ];
        for (n, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("monitor: {n} = {v} must be finite and >= 0"));
            }
        }
        let arrays: [(&str, &[f64]); 9] = [
            ("stuck_noise_min", &self.stuck_noise_min),
            ("range_max", &self.range_max),
            ("rate_max", &self.rate_max),
            ("jump_allowance", &self.jump_allowance),
            ("stuck_band", &self.stuck_band),
            ("activity", &self.activity),
            ("noise_std_max", &self.noise_std_max),
            ("innov_scale", &self.innov_scale),
            ("activity_steer", std::slice::from_ref(&self.activity_steer)),
        ];
        for (n, a) in arrays {
            if a.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(format!(
                    "monitor: every {n} must be finite and > 0, got {a:?}"
                ));
            }
        }
        if self.v_off >= self.v_on {
            return Err(format!(
                "monitor: v_off = {} must be below v_on = {} (hysteresis)",
                self.v_off, self.v_on
            ));
        }
        if !(self.vx_range.iter().all(|v| v.is_finite()) && self.vx_range[0] < self.vx_range[1]) {
            return Err(format!("monitor: bad vx_range {:?}", self.vx_range));
        }
        if !(self.k_us.is_finite() && self.k_us >= 0.0) {
            return Err(format!("monitor: k_us = {} must be >= 0", self.k_us));
        }
        if self.recover_ratio > 1.0 || self.nr_ratio >= 1.0 {
            return Err("monitor: recover_ratio must be <= 1 and nr_ratio < 1".into());
        }
        if self.max_faults == 0 {
            return Err("monitor: max_faults must be >= 1".into());
        }
        Ok(())
    }

    /// Linear steady-state yaw-rate gain r / (delta_f - delta_r) at speed vx [1/s]:
    /// v_x / (L (1 + K_us v_x^2)).
    pub fn yaw_gain(&self, vx: f64) -> f64 {
        let v = vx.abs().min(BIG);
        let g = v / (self.wheelbase * (1.0 + self.k_us * v * v));
        if g.is_finite() {
            g
        } else {
            0.0
        }
    }
}

/// What the monitor reads at one communication point (SI).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MonitorInput {
    pub roll_rate: f64,
    pub roll_angle: f64,
    pub yaw_rate: f64,
    pub lat_acc: f64,
    pub vx: f64,
    /// The controller's own [front, rear] road-wheel steer command applied over the last step
    /// (after the gain, without the driver's steer) [rad].
    pub steer_cmd: [f64; 2],
    /// The driver's front steer [rad].
    pub driver_steer: f64,
    /// Observer innovations y - y_hat per sensor [p, phi, r, a_y], if available.
    pub innovations: Option<[f64; 4]>,
    /// The yaw rate the caller's model expects from the steering [rad/s], if it has one
    /// (replaces G(v_x) (delta_f - delta_r) in the response test).
    pub expected_yaw_rate: Option<f64>,
}

/// The detector that found a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Detector {
    Range,
    Rate,
    Zero,
    Stuck,
    Noise,
    YawVsLatAcc,
    RollRateVsAngle,
    Innovation,
    NoResponse,
}

impl Detector {
    fn describe(&self) -> &'static str {
        match self {
            Detector::Range => "out of range",
            Detector::Rate => "impossible jump between two samples",
            Detector::Zero => "reads exactly zero after a non-zero value",
            Detector::Stuck => "stuck: no change over the window while the truck moves",
            Detector::Noise => "noise level too high",
            Detector::YawVsLatAcc => {
                "yaw rate and lateral acceleration disagree (f_y - v_x r - g phi, low-passed)"
            }
            Detector::RollRateVsAngle => {
                "roll rate and roll angle disagree (high-passed integral of p - phi)"
            }
            Detector::Innovation => "observer innovation too large",
            Detector::NoResponse => "no response to steering",
        }
    }
}

/// A transition the monitor reports (exactly once per transition).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum MonitorEvent {
    /// The speed rose to v_on: the controller may act (after its fade-in).
    Activated { vx: f64 },
    /// The speed fell below v_off: the command fades out.
    Deactivated { vx: f64 },
    /// A fault: `bits` newly set in the mask, on `channel`, by `detector`; the measured value
    /// against the threshold (SI).
    Fault {
        bits: i32,
        channel: u8,
        detector: Detector,
        value: f64,
        threshold: f64,
    },
    /// Every sensor plausible for `recovery_time`: the fall-back ends (`after` s in it).
    Recovered { after: f64 },
    /// `max_faults` faults in one activation: fall-back until the truck is slow again.
    Tripped { faults: u32 },
}

impl MonitorEvent {
    /// Faults and trips are warnings, the rest information.
    pub fn is_warning(&self) -> bool {
        matches!(
            self,
            MonitorEvent::Fault { .. } | MonitorEvent::Tripped { .. }
        )
    }
}

/// The names of the channels set in a fault mask, joined by " + " (written straight to the
/// formatter: formatting an event does not allocate).
struct ChannelNames(i32);

impl fmt::Display for ChannelNames {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for (b, n) in CHANNEL_NAMES.iter().enumerate() {
            if self.0 & (1 << b) != 0 {
                if !first {
                    f.write_str(" + ")?;
                }
                f.write_str(n)?;
                first = false;
            }
        }
        Ok(())
    }
}

impl fmt::Display for MonitorEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            MonitorEvent::Activated { vx } => write!(
                f,
                "monitor: vx = {vx:.2} m/s reached v_on: controller active (fades in)"
            ),
            MonitorEvent::Deactivated { vx } => write!(
                f,
                "monitor: vx = {vx:.2} m/s below v_off: controller inactive (fades out)"
            ),
            MonitorEvent::Fault {
                bits,
                channel,
                detector,
                value,
                threshold,
            } => {
                let ch = channel as usize;
                let (u, sc) = unit(ch);
                let names = ChannelNames(bits);
                write!(
                    f,
                    "monitor: sensor fault on {names} (sensor_fault bits {bits:#04x}): {}: {:.4} {u} (threshold {:.4} {u}); command fades to zero",
                    detector.describe(),
                    value / sc,
                    threshold / sc
                )
            }
            MonitorEvent::Recovered { after } => write!(
                f,
                "monitor: all sensors plausible again after {after:.2} s of fall-back: observer restarts, command fades in"
            ),
            MonitorEvent::Tripped { faults } => write!(
                f,
                "monitor: {faults} faults in one activation: controller stays off until the truck is slower than v_off"
            ),
        }
    }
}

/// Maximum events per step (more are counted in `dropped`).
pub const MAX_EVENTS: usize = 8;

/// The events of one step, without heap.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Events {
    items: [Option<MonitorEvent>; MAX_EVENTS],
    len: usize,
    /// Events that did not fit.
    pub dropped: usize,
}

impl Events {
    fn push(&mut self, e: MonitorEvent) {
        if self.len < MAX_EVENTS {
            self.items[self.len] = Some(e);
            self.len += 1;
        } else {
            self.dropped += 1;
        }
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn iter(&self) -> impl Iterator<Item = &MonitorEvent> {
        self.items.iter().take(self.len).flatten()
    }
}

/// The monitor's answer for one step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MonitorOutput {
    /// Multiply every controlled input (steer, brake differential) with this, in [0, 1].
    pub gain: f64,
    /// Speed above the activation threshold and no fault: the controller may act (the gain
    /// may still be fading in).
    pub active: bool,
    /// Faulty sensors (bits: see the module doc), latched while in fall-back.
    pub sensor_fault: i32,
    /// Reset the observer and the controller's memories now (the command is zero): the truck
    /// became fast again, or a fall-back ended.
    pub restart_observer: bool,
    pub events: Events,
}

/// The detectors' current values, for plots and logs (SI).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Low-passed f_y - v_x r - g phi [m/s^2].
    pub yaw_lat_residual: f64,
    /// HP(int p) - HP(phi) [rad].
    pub roll_residual: f64,
    /// Estimated per-sample noise std per sensor.
    pub noise_std: [f64; 4],
    /// RMS innovation / scale per sensor.
    pub innovation: [f64; 4],
    /// Spread over the stuck window per sensor.
    pub spread: [f64; 4],
    /// Spread of the controller's command over the response window, and the expected and
    /// measured yaw-rate spreads [rad, rad/s, rad/s].
    pub cmd_spread: f64,
    pub expected_yaw_spread: f64,
    pub yaw_spread: f64,
    /// Bits of the sensors not plausible this step (recovery levels).
    pub implausible: i32,
}

/// One detection this step (before latching).
#[derive(Clone, Copy)]
struct Hit {
    bits: i32,
    ch: usize,
    det: Detector,
    value: f64,
    thr: f64,
}

#[derive(Default)]
struct Hits {
    list: [Option<Hit>; 24],
    n: usize,
    bits: i32,
}

impl Hits {
    fn add(&mut self, h: Hit) {
        self.bits |= h.bits;
        if self.n < self.list.len() {
            self.list[self.n] = Some(h);
            self.n += 1;
        }
    }
}

/// The running monitor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Monitor {
    pub settings: MonitorSettings,
    started: bool,
    speed_on: bool,
    gain: f64,
    fallback: bool,
    fault_bits: i32,
    /// Channels latched by the stuck or zero test: plausible again only when they move.
    dead_bits: i32,
    t_fallback: f64,
    t_plausible: f64,
    restart_pending: bool,
    t_since_restart: f64,
    faults: u32,
    tripped: bool,
    n_samples: u8,
    prev: [f64; 5],
    prev2: [f64; 4],
    zero_run: [bool; 4],
    zero_p: [Persist; 4],
    win: [Window; 4],
    stuck_p: [Persist; 4],
    noise_slow: [Lp; 4],
    steer_win: Window,
    noise: [Lp; 4],
    noise_p: [Persist; 4],
    yaw_lat: Lp,
    yaw_lat_p: Persist,
    roll_int: f64,
    roll_lp: Lp,
    roll_p: Persist,
    innov: [Lp; 4],
    innov_p: [Persist; 4],
    nr_cmd: Window,
    nr_r: Window,
    nr_a: Window,
    nr_roll: [Window; 2],
    nr_exp: Window,
    nr_p: Persist,
    dead_p: Persist,
    diag: Diagnostics,
    last: MonitorOutput,
}

impl Monitor {
    /// A monitor with `settings` (check them with [`MonitorSettings::validate`] first; bad
    /// settings do not panic, but the detectors may then never or always fire).
    pub fn new(settings: MonitorSettings) -> Monitor {
        Monitor {
            settings,
            started: false,
            speed_on: false,
            gain: 0.0,
            fallback: false,
            fault_bits: 0,
            dead_bits: 0,
            t_fallback: 0.0,
            t_plausible: 0.0,
            restart_pending: false,
            t_since_restart: 1e9,
            faults: 0,
            tripped: false,
            n_samples: 0,
            prev: [0.0; 5],
            prev2: [0.0; 4],
            zero_run: [false; 4],
            zero_p: [Persist::default(); 4],
            win: [Window::default(); 4],
            stuck_p: [Persist::default(); 4],
            noise_slow: [Lp::default(); 4],
            steer_win: Window::default(),
            noise: [Lp::default(); 4],
            noise_p: [Persist::default(); 4],
            yaw_lat: Lp::default(),
            yaw_lat_p: Persist::default(),
            roll_int: 0.0,
            roll_lp: Lp::default(),
            roll_p: Persist::default(),
            innov: [Lp::default(); 4],
            innov_p: [Persist::default(); 4],
            nr_cmd: Window::default(),
            nr_r: Window::default(),
            nr_a: Window::default(),
            nr_roll: [Window::default(); 2],
            nr_exp: Window::default(),
            nr_p: Persist::default(),
            dead_p: Persist::default(),
            diag: Diagnostics::default(),
            last: MonitorOutput::default(),
        }
    }

    /// The current command gain.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The detectors' values after the last step.
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    /// The last output (events included).
    pub fn last_output(&self) -> &MonitorOutput {
        &self.last
    }

    /// Advance by the step `h` [s] with the measurements at its start. A step that is not
    /// finite and positive changes nothing and returns the last gain without events.
    pub fn step(&mut self, h: f64, input: &MonitorInput) -> MonitorOutput {
        if !(h.is_finite() && h > 0.0) {
            let mut o = self.last;
            o.events = Events::default();
            o.restart_observer = false;
            return o;
        }
        let h = h.min(BIG);
        let s = self.settings;
        let mut ev = Events::default();
        let mut hits = Hits::default();
        let mut implausible = 0i32;
        let raw = [
            input.roll_rate,
            input.roll_angle,
            input.yaw_rate,
            input.lat_acc,
            input.vx,
        ];
        let x: [f64; 5] = raw.map(|v| {
            if v.is_finite() {
                v.clamp(-BIG, BIG)
            } else {
                0.0
            }
        });
        let vx = x[SPEED];
        let have1 = self.n_samples >= 1;
        let have2 = self.n_samples >= 2;

        // ---- 1. range ----
        for ch in 0..5 {
            let (lim_lo, lim_hi) = match ch {
                SPEED => (s.vx_range[0], s.vx_range[1]),
                _ => (-s.range_max[ch], s.range_max[ch]),
            };
            let bad = !raw[ch].is_finite() || x[ch] < lim_lo || x[ch] > lim_hi;
            if bad {
                implausible |= 1 << ch;
                hits.add(Hit {
                    bits: 1 << ch,
                    ch,
                    det: Detector::Range,
                    value: x[ch],
                    thr: if x[ch] < lim_lo { lim_lo } else { lim_hi },
                });
            }
        }

        // ---- 2. rate ----
        // Not from an exact 0.0: that is an input not yet connected (an importer that zeroes the
        // inputs of the first step, as fmpy's SSP master does, or one that propagates zeros in
        // initialization) or a sensor that read zero (detector 3's case), and its return to a
        // live value is no new fault. A live, noisy sensor never reads an exact 0.0.
        if have1 {
            for ch in 0..5 {
                if self.prev[ch] == 0.0 {
                    continue;
                }
                let lim = s.rate_max[ch] * h + s.jump_allowance[ch];
                let d = (x[ch] - self.prev[ch]).abs();
                if d > lim {
                    implausible |= 1 << ch;
                    hits.add(Hit {
                        bits: 1 << ch,
                        ch,
                        det: Detector::Rate,
                        value: d,
                        thr: lim,
                    });
                }
            }
        }

        // ---- 3. exact zero after a non-zero value ----
        for ch in 0..4 {
            if x[ch] != 0.0 {
                self.zero_run[ch] = false;
            } else if have1 && self.prev[ch] != 0.0 {
                self.zero_run[ch] = true;
            }
            let on = s.zero_check && self.zero_run[ch];
            if on {
                implausible |= 1 << ch;
            }
            if self.zero_p[ch].step(on, h, s.zero_persistence) {
                hits.add(Hit {
                    bits: 1 << ch,
                    ch,
                    det: Detector::Zero,
                    value: 0.0,
                    thr: 0.0,
                });
            }
        }

        // ---- 4. stuck ----
        let steer_total = input.steer_cmd[0] + input.driver_steer - input.steer_cmd[1];
        let steer_total = if steer_total.is_finite() {
            steer_total.clamp(-BIG, BIG)
        } else {
            0.0
        };
        for ch in 0..4 {
            self.win[ch].push(x[ch], h, s.stuck_window);
        }
        self.steer_win.push(steer_total, h, s.stuck_window);
        let spread: [f64; 4] = std::array::from_fn(|ch| self.win[ch].spread());
        // slow noise estimate (second differences, as the noise test below, low-pass 5 s;
        // updated before the fast one, from the same samples)
        let mut slow_std = [0.0; 4];
        for ch in 0..4 {
            if have2 && h <= 0.02 {
                let d2 = x[ch] - 2.0 * self.prev[ch] + self.prev2[ch];
                let clip = 3.0 * 6f64.sqrt() * s.stuck_noise_min[ch];
                let d2 = d2.clamp(-clip, clip);
                self.noise_slow[ch].step(d2 * d2, h, 5.0);
            }
            slow_std[ch] = (self.noise_slow[ch].y.max(0.0) / 6.0).sqrt();
        }
        if self.win[0].ready() {
            let moving: [bool; 4] = std::array::from_fn(|ch| spread[ch] >= s.activity[ch]);
            // a steer move moves the truck only when it rolls: counted from v_off up
            let steer_moving = vx.abs() >= s.v_off && self.steer_win.spread() >= s.activity_steer;
            for ch in 0..4 {
                let flat = spread[ch] <= s.stuck_band[ch];
                // motion of the truck: the steer, or at least two other channels (one other
                // channel moving alone may be a fault of that channel, not motion)
                let n_others = (0..4).filter(|&j| j != ch && moving[j]).count();
                let others = steer_moving || n_others >= 2;
                let was_noisy = slow_std[ch] >= s.stuck_noise_min[ch];
                let cond = flat && (others || was_noisy);
                if cond || (flat && self.dead_bits & (1 << ch) != 0) {
                    implausible |= 1 << ch;
                }
                if self.stuck_p[ch].step(cond, h, s.stuck_persistence) {
                    hits.add(Hit {
                        bits: 1 << ch,
                        ch,
                        det: Detector::Stuck,
                        value: spread[ch],
                        thr: s.stuck_band[ch],
                    });
                }
            }
        }

        // ---- 5. noise (second differences) ----
        let mut noise_std = [0.0; 4];
        for ch in 0..4 {
            if have2 && h <= 0.02 {
                let d2 = x[ch] - 2.0 * self.prev[ch] + self.prev2[ch];
                // clipped at 2 standard deviations of d2 at the alarm level: a single jump
                // (a gust step) then adds at most 0.4 of the alarm level
                let clip = 2.0 * 6f64.sqrt() * s.noise_std_max[ch];
                let d2 = d2.clamp(-clip, clip);
                self.noise[ch].step(d2 * d2, h, s.noise_tau);
            }
            noise_std[ch] = (self.noise[ch].y.max(0.0) / 6.0).sqrt();
            let thr = s.noise_std_max[ch];
            if noise_std[ch] > s.recover_ratio * thr {
                implausible |= 1 << ch;
            }
            if self.noise_p[ch].step(noise_std[ch] > thr, h, s.noise_persistence) {
                hits.add(Hit {
                    bits: 1 << ch,
                    ch,
                    det: Detector::Noise,
                    value: noise_std[ch],
                    thr,
                });
            }
        }

        // ---- 6. yaw rate vs lateral acceleration ----
        let e1 = x[LAT_ACC] - vx * x[YAW_RATE] - G * x[ROLL_ANGLE];
        let e1 = self.yaw_lat.step(e1.clamp(-BIG, BIG), h, s.yaw_lat_tau);
        let b1 = (1 << YAW_RATE) | (1 << LAT_ACC);
        if e1.abs() > s.recover_ratio * s.yaw_lat_threshold {
            implausible |= b1;
        }
        if self
            .yaw_lat_p
            .step(e1.abs() > s.yaw_lat_threshold, h, s.cross_persistence)
        {
            hits.add(Hit {
                bits: b1,
                ch: LAT_ACC,
                det: Detector::YawVsLatAcc,
                value: e1.abs(),
                thr: s.yaw_lat_threshold,
            });
        }

        // ---- 7. roll rate vs roll angle ----
        let a = decay(h, s.roll_tau);
        if have1 {
            let p_avg = 0.5 * (x[ROLL_RATE] + self.prev[ROLL_RATE]);
            self.roll_int = a * self.roll_int + s.roll_tau * (1.0 - a) * p_avg;
            self.roll_lp.step(x[ROLL_ANGLE], h, s.roll_tau);
        } else {
            self.roll_int = 0.0;
            self.roll_lp.y = x[ROLL_ANGLE];
        }
        self.roll_int = self.roll_int.clamp(-BIG, BIG);
        let e2 = self.roll_int - (x[ROLL_ANGLE] - self.roll_lp.y);
        let b2 = (1 << ROLL_RATE) | (1 << ROLL_ANGLE);
        if e2.abs() > s.recover_ratio * s.roll_threshold {
            implausible |= b2;
        }
        if self
            .roll_p
            .step(e2.abs() > s.roll_threshold, h, s.cross_persistence)
        {
            hits.add(Hit {
                bits: b2,
                ch: ROLL_ANGLE,
                det: Detector::RollRateVsAngle,
                value: e2.abs(),
                thr: s.roll_threshold,
            });
        }

        // ---- 8. innovations ----
        let mut innov_n = [0.0; 4];
        let innov_on = self.t_since_restart >= s.restart_settle_time;
        if let (Some(nu), true) = (input.innovations, innov_on) {
            for ch in 0..4 {
                let v = if nu[ch].is_finite() {
                    nu[ch].clamp(-BIG, BIG)
                } else {
                    BIG
                };
                self.innov[ch].step(v * v, h, s.innov_tau);
                innov_n[ch] = self.innov[ch].y.max(0.0).sqrt() / s.innov_scale[ch];
                if innov_n[ch] > s.recover_ratio * s.innov_threshold {
                    implausible |= 1 << ch;
                }
                if self.innov_p[ch].step(innov_n[ch] > s.innov_threshold, h, s.cross_persistence) {
                    hits.add(Hit {
                        bits: 1 << ch,
                        ch,
                        det: Detector::Innovation,
                        value: innov_n[ch] * s.innov_scale[ch],
                        thr: s.innov_threshold * s.innov_scale[ch],
                    });
                }
            }
        }

        // ---- 9. response to steering ----
        let cmd = input.steer_cmd[0] - input.steer_cmd[1];
        let cmd = if cmd.is_finite() {
            cmd.clamp(-BIG, BIG)
        } else {
            0.0
        };
        self.nr_cmd.push(cmd, h, s.nr_window);
        self.nr_r.push(x[YAW_RATE], h, s.nr_window);
        self.nr_a.push(x[LAT_ACC], h, s.nr_window);
        let cmd_spread = self.nr_cmd.spread();
        let expected = match input.expected_yaw_rate {
            Some(r) if r.is_finite() => {
                self.nr_exp.push(r.clamp(-BIG, BIG), h, s.nr_window);
                self.nr_exp.spread()
            }
            _ => s.yaw_gain(vx) * cmd_spread,
        };
        let (yaw_spread, acc_spread) = (self.nr_r.spread(), self.nr_a.spread());
        let no_response = self.speed_on
            && cmd_spread >= s.nr_steer_min
            && yaw_spread < s.nr_ratio * expected
            && acc_spread < s.nr_ratio * expected * vx.abs();
        self.nr_roll[0].push(x[ROLL_RATE], h, s.nr_window);
        self.nr_roll[1].push(x[ROLL_ANGLE], h, s.nr_window);
        let dead = self.speed_on
            && cmd_spread >= s.dead_steer_min
            && self.nr_roll[0].spread() <= s.stuck_band[ROLL_RATE]
            && self.nr_roll[1].spread() <= s.stuck_band[ROLL_ANGLE]
            && yaw_spread <= s.stuck_band[YAW_RATE]
            && acc_spread <= s.stuck_band[LAT_ACC];
        let dead_fire = self.dead_p.step(dead, h, s.dead_persistence);
        if self.nr_p.step(no_response, h, s.nr_persistence) || dead_fire {
            hits.add(Hit {
                bits: NO_RESPONSE_BIT,
                ch: 5,
                det: Detector::NoResponse,
                value: yaw_spread.max(acc_spread / vx.abs().max(1e-9)),
                thr: s.nr_ratio * expected,
            });
        }

        // ---- speed activation (hysteresis) ----
        let first = !self.started;
        self.started = true;
        if !self.speed_on && vx >= s.v_on {
            self.speed_on = true;
            self.faults = 0;
            ev.push(MonitorEvent::Activated { vx });
            if first && s.start_active && hits.bits == 0 {
                self.gain = 1.0;
            } else {
                self.restart_pending = true;
            }
        } else if self.speed_on && vx < s.v_off {
            self.speed_on = false;
            self.restart_pending = false;
            self.faults = 0;
            self.tripped = false;
            ev.push(MonitorEvent::Deactivated { vx });
        }

        // ---- fall-back ----
        let new_bits = hits.bits & !self.fault_bits;
        if new_bits != 0 {
            if !self.fallback {
                self.fallback = true;
                self.t_fallback = 0.0;
                self.faults += 1;
            }
            for hit in hits.list.iter().take(hits.n).flatten() {
                let newly = hit.bits & !self.fault_bits;
                if newly != 0 {
                    self.fault_bits |= newly;
                    if matches!(hit.det, Detector::Stuck | Detector::Zero) {
                        self.dead_bits |= newly;
                    }
                    ev.push(MonitorEvent::Fault {
                        bits: newly,
                        channel: hit.ch as u8,
                        detector: hit.det,
                        value: hit.value,
                        threshold: hit.thr,
                    });
                }
            }
            if self.faults >= s.max_faults && !self.tripped && self.speed_on {
                self.tripped = true;
                ev.push(MonitorEvent::Tripped {
                    faults: self.faults,
                });
            }
        }
        // a channel latched dead shows life again when it moves beyond its band
        for ch in 0..4 {
            if self.dead_bits & (1 << ch) != 0
                && self.win[ch].ready()
                && spread[ch] > s.stuck_band[ch]
            {
                self.dead_bits &= !(1 << ch);
            }
            if self.dead_bits & (1 << ch) != 0 {
                implausible |= 1 << ch;
            }
        }
        // after "no response" the sensors must show life (one beyond its stuck band) before a
        // recovery: dead sensors keep the controller off (a truck whose sensors live but
        // which does not respond is tried again, and trips after max_faults)
        if self.fault_bits & NO_RESPONSE_BIT != 0
            && !(0..4).any(|ch| self.win[ch].ready() && spread[ch] > s.stuck_band[ch])
        {
            implausible |= NO_RESPONSE_BIT;
        }
        if self.fallback {
            self.t_fallback += h;
            if implausible == 0 && hits.bits == 0 && !self.tripped {
                self.t_plausible += h;
            } else {
                self.t_plausible = 0.0;
            }
            if self.t_plausible >= s.recovery_time - 1e-9 {
                self.fallback = false;
                self.fault_bits = 0;
                self.dead_bits = 0;
                self.t_plausible = 0.0;
                ev.push(MonitorEvent::Recovered {
                    after: self.t_fallback,
                });
                if self.speed_on {
                    self.restart_pending = true;
                }
            }
        }

        // ---- gain ----
        let mut restart = false;
        if self.restart_pending && self.gain <= 0.0 {
            self.restart_pending = false;
            restart = true;
            self.t_since_restart = 0.0;
            self.innov = [Lp::default(); 4];
            self.innov_p = [Persist::default(); 4];
        }
        let target = if self.speed_on
            && !self.fallback
            && !self.restart_pending
            && self.t_since_restart >= s.restart_settle_time - 1e-9
        {
            1.0
        } else {
            0.0
        };
        let fade = if self.fallback && target < self.gain {
            s.fault_fade_time
        } else {
            s.fade_time
        };
        let step = if fade > 0.0 { h / fade } else { 1.0 };
        self.gain = (self.gain + (target - self.gain).clamp(-step, step)).clamp(0.0, 1.0);
        if !self.gain.is_finite() {
            self.gain = 0.0;
        }
        self.t_since_restart = (self.t_since_restart + h).min(1e9);

        // ---- memories ----
        self.prev2.copy_from_slice(&self.prev[0..4]);
        self.prev = x;
        self.n_samples = self.n_samples.saturating_add(1).min(2);
        self.diag = Diagnostics {
            yaw_lat_residual: e1,
            roll_residual: e2,
            noise_std,
            innovation: innov_n,
            spread,
            cmd_spread,
            expected_yaw_spread: expected,
            yaw_spread,
            implausible,
        };
        let out = MonitorOutput {
            gain: self.gain,
            active: self.speed_on && !self.fallback,
            sensor_fault: self.fault_bits,
            restart_observer: restart,
            events: ev,
        };
        self.last = out;
        out
    }
}
