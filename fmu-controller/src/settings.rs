//! The controller's configuration, read from the FMU parameters once at initialization.

use crate::kalman::KalmanNoise;
use crate::monitor::MonitorSettings;
use crate::observer::FW_SCALE;
use crate::variables::{Bo, I, R};
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};

/// Which controller runs (parameter `controller`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerKind {
    Off,
    Lqc,
    Mpc,
}

/// Which actuators are used (parameter `actuation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Actuation {
    /// Active front steering: input delta_f.
    Afs,
    /// Active rear steering + differential braking: inputs [delta_r, T_rl - T_rr].
    ArsDbc,
}

/// Every parameter the controller uses (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// constant [F_w, theta]), 1 absolute roll with the bank rate as a state ([`crate::abs_roll`])
    /// and road-relative sensors, 2 the same model with a truck's IMU ([`crate::abs_roll`]).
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
    /// Kalman gain for the absolute-roll observer (`obs_gain` 1) and its noise intensities
    /// (wind in kN, the observer's unit).
    pub obs_kalman: bool,
    pub kalman: KalmanNoise,
    /// The safety monitor (parameter `monitor`) and its settings ([`crate::monitor`]).
    pub monitor: bool,
    pub monitor_settings: MonitorSettings,
    pub vx_tolerance: f64,
    pub vx_min: f64,
    pub vehicle: Vehicle,
}

impl Settings {
    /// Read and check the parameters.
    pub fn from_storage(reals: &[f64], ints: &[i32], bools: &[bool]) -> Result<Settings, String> {
        let g = |id: R| reals[id as usize];
        let gi = |id: I| ints[id as usize];
        let controller = match gi(I::Controller) {
            0 => ControllerKind::Off,
            1 => ControllerKind::Lqc,
            2 => ControllerKind::Mpc,
            c => return Err(format!("controller = {c}: use 0 (off), 1 (LQC) or 2 (MPC)")),
        };
        let actuation = match gi(I::Actuation) {
            1 => Actuation::Afs,
            2 => Actuation::ArsDbc,
            a => return Err(format!("actuation = {a}: use 1 (AFS) or 2 (ARS_DBC)")),
        };
        let mpc_offset_free = match gi(I::MpcDisturbance) {
            0 => false,
            1 => true,
            d => {
                return Err(format!(
                    "mpc_disturbance = {d}: use 0 (paper form) or 1 (offset-free)"
                ))
            }
        };
        let obs_model = gi(I::ObsModel);
        if !(0..=2).contains(&obs_model) {
            return Err(format!(
                "obs_model = {obs_model}: use 0 (relative roll, paper), 1 (absolute roll, \
                 road-relative sensors) or 2 (absolute roll, truck IMU)"
            ));
        }
        if !(0..=1).contains(&gi(I::ObsGain)) {
            return Err(format!(
                "obs_gain = {}: use 0 (pole placement) or 1 (Kalman)",
                gi(I::ObsGain)
            ));
        }
        let (hp, hc) = (gi(I::Hp), gi(I::Hc));
        if hp < 1 || hc < 1 || hc > hp {
            return Err(format!("need 1 <= Hc <= Hp, got Hp = {hp}, Hc = {hc}"));
        }
        let s = Settings {
            controller,
            actuation,
            drc: bools[Bo::Drc as usize],
            mpc_offset_free,
            ts: g(R::Ts),
            hp: hp as usize,
            hc: hc as usize,
            qf: [
                (g(R::QfWindGain), g(R::QfWindTau)),
                (g(R::QfBankGain), g(R::QfBankTau)),
                (g(R::QfPbGain), g(R::QfPbTau)),
            ],
            pb_tau: g(R::PbFilterTau),
            mpc_weight_ltr: g(R::MpcWeightLtr),
            mpc_weight_roll: g(R::MpcWeightRoll),
            mpc_weight_du: g(R::MpcWeightDu),
            ltr_limit: g(R::LtrLimit),
            slack_quadratic: g(R::SlackWeightQuadratic),
            slack_linear: g(R::SlackWeightLinear),
            lqc_r: g(R::LqcR),
            lqc_q1: g(R::LqcQ1),
            lqc_q2: g(R::LqcQ2),
            steer_max: g(R::SteerMax),
            steer_rate_max: g(R::SteerRateMax),
            rear_steer_max: g(R::RearSteerMax),
            rear_steer_rate_max: g(R::RearSteerRateMax),
            brake_max: g(R::BrakeTorqueMax),
            brake_rate_max: g(R::BrakeTorqueRateMax),
            ars_weight_y: g(R::ArsWeightY),
            ars_weight_ltr: g(R::ArsWeightLtr),
            ars_weight_du_steer: g(R::ArsWeightDuSteer),
            ars_weight_du_brake: g(R::ArsWeightDuBrake),
            ars_lqc_weight_y: g(R::ArsLqcWeightY),
            ars_lqc_weight_ltr: g(R::ArsLqcWeightLtr),
            ars_lqc_r_steer: g(R::ArsLqcRSteer),
            ars_lqc_r_brake: g(R::ArsLqcRBrake),
            ars_lqc_weight_int: g(R::ArsLqcWeightInt),
            poles: [
                (g(R::ObsPoleRe1), g(R::ObsPoleIm1)),
                (g(R::ObsPoleRe2), g(R::ObsPoleIm2)),
                (g(R::ObsPoleRe3), g(R::ObsPoleIm3)),
            ],
            obs_roll_rate_bias: bools[Bo::ObsRollRateBias as usize],
            obs_pole_bias: g(R::ObsPoleBias),
            obs_model,
            obs_bank_rate_tau: g(R::ObsBankRateTau),
            obs_pole_bank_rate: g(R::ObsPoleBankRate),
            obs_pole_bank_accel: g(R::ObsPoleBankAccel),
            driver_forecast_tau: g(R::DriverForecastTau),
            lateral_error_max: g(R::LateralErrorMax),
            ars_lqc_lateral_error_max: g(R::ArsLqcLateralErrorMax),
            ars_lqc_steady_target: bools[Bo::ArsLqcSteadyTarget as usize],
            obs_kalman: gi(I::ObsGain) == 1,
            kalman: KalmanNoise {
                q_beta: g(R::KfQBeta),
                q_yaw: g(R::KfQYaw),
                q_roll: g(R::KfQRoll),
                q_wind: g(R::KfQWind) / (FW_SCALE * FW_SCALE),
                q_bank: g(R::KfQBank),
                q_gyro_bias: g(R::KfQGyroBias),
                sigma: [
                    g(R::KfSigmaRollRate),
                    g(R::KfSigmaRollAngle),
                    g(R::KfSigmaYawRate),
                    g(R::KfSigmaLatAcc),
                ],
            },
            monitor: bools[Bo::Monitor as usize],
            monitor_settings: MonitorSettings {
                v_on: g(R::ActivationSpeedOn),
                v_off: g(R::ActivationSpeedOff),
                fade_time: g(R::ActivationFadeTime),
                recovery_time: g(R::FaultRecoveryTime),
                ..MonitorSettings::default()
            },
            vx_tolerance: g(R::VxTolerance),
            vx_min: g(R::VxMin),
            vehicle: Vehicle::from_reals(reals),
        };
        if reals.iter().any(|v| !v.is_finite()) {
            return Err("a Real parameter is not finite".into());
        }
        s.monitor_settings
            .validate()
            .map_err(|e| format!("safety monitor: {e}"))?;
        if s.slack_quadratic + s.slack_linear <= 0.0 {
            return Err("slack_weight_quadratic and slack_weight_linear must not both be 0".into());
        }
        Ok(s)
    }
}
