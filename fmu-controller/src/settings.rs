//! The controller's configuration: the FMU's parameter rows ([`crate::variables`]) write straight
//! into these fields; [`Settings::validate`] checks their relations at initialization.

use crate::monitor::MonitorSettings;
use crate::observer::kalman::KalmanNoise;
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};

/// Which controller runs (parameter `controller`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ControllerKind {
    #[default]
    Off,
    Lqc,
    Mpc,
}

/// Which actuators are used (parameter `actuation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Actuation {
    /// Active front steering: input delta_f.
    #[default]
    Afs,
    /// Active rear steering + differential braking: inputs [delta_r, T_rl - T_rr].
    ArsDbc,
}

/// Every parameter the controller uses (SI units). `Default` is the blank set (zeros, the first
/// variant of each choice) the variable table writes its start values into; the shipped defaults
/// are [`Settings::defaults`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub controller: ControllerKind,
    pub actuation: Actuation,
    pub drc: bool,
    /// true: offset-free MPC (estimate in the prediction, no additive DRC).
    pub mpc_offset_free: bool,
    pub ts: f64,
    pub hp: usize,
    pub hc: usize,
    /// Q-filters (gain, tau) for [F_w, theta, P_b] (eq. 43).
    pub qf: [(f64, f64); 3],
    pub pb_tau: f64,
    pub mpc_weight_ltr: f64,
    pub mpc_weight_roll: f64,
    pub mpc_weight_du: f64,
    pub ltr_limit: f64,
    pub slack_quadratic: f64,
    pub slack_linear: f64,
    pub lqc_r: f64,
    pub lqc_q1: f64,
    pub lqc_q2: f64,
    pub steer_max: f64,
    pub steer_rate_max: f64,
    pub rear_steer_max: f64,
    pub rear_steer_rate_max: f64,
    pub brake_max: f64,
    pub brake_rate_max: f64,
    pub ars_weight_y: f64,
    pub ars_weight_ltr: f64,
    pub ars_weight_du_steer: f64,
    /// per (kN m)^2 as declared; converted to per (N m)^2 where used.
    pub ars_weight_du_brake: f64,
    /// ARS+DBC LQC weights (Table 3; brake per (kN m)^2; integral: our choice).
    pub ars_lqc_weight_y: f64,
    pub ars_lqc_weight_ltr: f64,
    pub ars_lqc_r_steer: f64,
    pub ars_lqc_r_brake: f64,
    pub ars_lqc_weight_int: f64,
    /// Observer pole pairs (re, im): re +- j im.
    pub poles: [(f64, f64); 3],
    /// Roll-rate bias state in the observer, and its (real) pole.
    pub obs_roll_rate_bias: bool,
    pub obs_pole_bias: f64,
    /// Observer internal model (parameter `obs_model`): 0 the paper's (roll relative to the road,
    /// constant [F_w, theta]), 1 absolute roll with the bank rate as a state
    /// ([`crate::observer::abs_roll`]) and road-relative sensors, 2 the same model with a truck's
    /// IMU ([`crate::observer::abs_roll`]).
    pub obs_model: i32,
    /// Bank-rate correlation time tau_b [s] and the bank-rate state's observer pole [1/s]
    /// (`obs_model` = 1).
    pub obs_bank_rate_tau: f64,
    pub obs_pole_bank_rate: f64,
    pub obs_pole_bank_accel: f64,
    /// Time constant of the MPC's forecast of the driver's front steer over the horizon [s]
    /// (0: held constant, eq. 44).
    pub driver_forecast_tau: f64,
    /// ARS+DBC: saturation of the lateral error Y - Y_ref the controllers act on [m].
    pub lateral_error_max: f64,
    /// ARS+DBC LQC: saturation of the lateral error it acts on [m] and its steady target on.
    pub ars_lqc_lateral_error_max: f64,
    pub ars_lqc_steady_target: bool,
    /// MPC: one slack per horizon point for the soft LTR limit (else one shared, eq. 42).
    pub mpc_slack_per_point: bool,
    /// MPC: the certified shortcuts (`mpc::SolverTuning::unconstrained_shortcut`).
    pub mpc_certified_shortcuts: bool,
    /// Kalman gain for the absolute-roll observer (`obs_gain` 1) and its noise intensities
    /// (wind in kN, the observer's unit).
    pub obs_kalman: bool,
    pub kalman: KalmanNoise,
    /// `kf_q_wind` as declared [N^2/s] (`kalman.q_wind` holds it in kN^2/s, set with it).
    pub kf_q_wind: f64,
    /// The safety monitor (parameter `monitor`) and its settings ([`crate::monitor`]).
    pub monitor: bool,
    pub monitor_settings: MonitorSettings,
    pub vx_tolerance: f64,
    pub vx_min: f64,
    pub vehicle: Vehicle,
}

impl Settings {
    /// The shipped defaults (the variable table's start values), checked.
    pub fn defaults() -> Result<Settings, String> {
        let s = crate::variables::default_settings();
        s.validate()?;
        Ok(s)
    }

    /// Check the relations between parameters (the FMI layer has checked each one's bounds and
    /// finiteness when it was set).
    pub fn validate(&self) -> Result<(), String> {
        if !(0..=2).contains(&self.obs_model) {
            return Err(format!(
                "obs_model = {}: use 0 (relative roll, paper), 1 (absolute roll, \
                 road-relative sensors) or 2 (absolute roll, truck IMU)",
                self.obs_model
            ));
        }
        let tau = self.obs_bank_rate_tau;
        if !(tau == 0.0 || (1e-3..=1e4).contains(&tau)) {
            return Err(format!(
                "obs_bank_rate_tau = {tau} s: use 0 (no bank-rate model) or a time constant of \
                 at least 1 ms"
            ));
        }
        let (hp, hc) = (self.hp, self.hc);
        if hp < 1 || hc < 1 || hc > hp {
            return Err(format!("need 1 <= Hc <= Hp, got Hp = {hp}, Hc = {hc}"));
        }
        self.monitor_settings
            .validate()
            .map_err(|e| format!("safety monitor: {e}"))?;
        if self.slack_quadratic + self.slack_linear <= 0.0 {
            return Err("slack_weight_quadratic and slack_weight_linear must not both be 0".into());
        }
        Ok(())
    }
}

/// The blank noise set (zeros) of [`Settings::default`], before the table's starts are written.
impl Default for KalmanNoise {
    fn default() -> Self {
        KalmanNoise {
            q_beta: 0.0,
            q_yaw: 0.0,
            q_roll: 0.0,
            q_wind: 0.0,
            q_bank: 0.0,
            q_gyro_bias: 0.0,
            sigma: [0.0; 4],
        }
    }
}
