//! The RolloverController variable table (the README's interface), declared once.
//!
//! Storage layout: every Real lives in `reals[vr]` (value references 0..N_REAL), every Integer in
//! `ints[vr - INT_BASE]`, every Boolean in `bools[vr - BOOL_BASE]`. The enums [`R`], [`I`], [`Bo`]
//! name the slots; a unit test checks that the table order matches the enum order, so a value
//! reference can never point at the wrong field.
//!
//! All values are SI (rad, rad/s, m, m/s, N, N.m, kg, s); angles carry the display unit deg.

use model_description::{
    Causality, DefaultExperiment, Dependencies, DisplayUnit, Initial, ModelDescription, Unit,
    VarType, Variability, Variable,
};

/// First value reference of the Integer variables.
pub const INT_BASE: u32 = 1000;
/// First value reference of the Boolean variables.
pub const BOOL_BASE: u32 = 2000;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Real variables, in value-reference order.
#[allow(non_camel_case_types, clippy::upper_case_acronyms)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum R {
    // inputs
    RollRateMeas,
    RollAngleMeas,
    YawRateMeas,
    LatAccMeas,
    YMeas,
    HeadingMeas,
    Vx,
    DeltaFDriver,
    YRef,
    // outputs
    DeltaFCmd,
    DeltaRCmd,
    BrakeRlCmd,
    BrakeRrCmd,
    WindForceEst,
    BankAngleEst,
    BankAccelEst,
    LtrEst,
    SolveTime,
    // controller parameters
    Ts,
    QfWindGain,
    QfWindTau,
    QfBankGain,
    QfBankTau,
    QfPbGain,
    QfPbTau,
    PbFilterTau,
    MpcWeightLtr,
    MpcWeightRoll,
    MpcWeightDu,
    LtrLimit,
    SlackWeightQuadratic,
    SlackWeightLinear,
    LqcR,
    LqcQ1,
    LqcQ2,
    SteerMax,
    SteerRateMax,
    RearSteerMax,
    RearSteerRateMax,
    BrakeTorqueMax,
    BrakeTorqueRateMax,
    ArsWeightY,
    ArsWeightLtr,
    ArsWeightDuSteer,
    ArsWeightDuBrake,
    ArsLqcWeightY,
    ArsLqcWeightLtr,
    ArsLqcRSteer,
    ArsLqcRBrake,
    ArsLqcWeightInt,
    ObsPoleRe1,
    ObsPoleIm1,
    ObsPoleRe2,
    ObsPoleIm2,
    ObsPoleRe3,
    ObsPoleIm3,
    ObsPoleBias,
    VxTolerance,
    VxMin,
    // internal-model vehicle parameters (same names and defaults as TruckPlant)
    Ms,
    Muf,
    Mur,
    Ixx,
    Ixz,
    Izz,
    H,
    Rra,
    Hu,
    Lf,
    Lr,
    Tw,
    Cf,
    Cr,
    Kf,
    Kr,
    Bf,
    Br,
    Ktf,
    Ktr,
    Mu,
    Rw,
    Jw,
    Cy,
    Sw,
    RhoAir,
    Lw,
    Hw,
    // observer internal model 1 (absolute roll), appended to keep the earlier value references
    ObsBankRateTau,
    ObsPoleBankRate,
    ObsPoleBankAccel,
    // driver-steer forecast of the MPC prediction, appended to keep the earlier value references
    DriverForecastTau,
    // Kalman gain of the absolute-roll observer (obs_gain 1)
    KfQBeta,
    KfQYaw,
    KfQRoll,
    KfQWind,
    KfQBank,
    KfSigmaRollRate,
    KfSigmaRollAngle,
    KfSigmaYawRate,
    KfSigmaLatAcc,
    KfQGyroBias,
    // safety monitor (src/monitor): activation by speed, fall-back
    ActivationSpeedOn,
    ActivationSpeedOff,
    ActivationFadeTime,
    FaultRecoveryTime,
    // ARS+DBC lane tracking: the lateral error the MPC acts on is saturated
    LateralErrorMax,
    // ARS+DBC LQC: the lateral error it acts on (and integrates) is saturated
    ArsLqcLateralErrorMax,
}

/// Number of Real variables.
pub const N_REAL: usize = R::ArsLqcLateralErrorMax as usize + 1;

/// Integer variables, value reference `INT_BASE + index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum I {
    Controller,
    Actuation,
    MpcDisturbance,
    Hp,
    Hc,
    SolverStatus,
    SolverIterations,
    ObsModel,
    ObsGain,
    SensorFault,
}
/// Number of Integer variables.
pub const N_INT: usize = I::SensorFault as usize + 1;

/// Default of the parameter `obs_gain`: 1, the Kalman gain of [`crate::kalman`] (used with
/// `obs_model` 1 and 2; the paper's model 0 always uses its pole placement).
pub const DEFAULT_OBS_GAIN: i32 = 1;

/// Default of the parameter `obs_model` (0 the paper's relative-roll observer model, 1 the
/// absolute-roll model of [`crate::abs_roll`]). 1 estimates the bank 2-3x better in S2 and settles
/// S1 faster, but its extra bank states make it sensitive to heavy sensor noise (in the test
/// `step_that_does_not_divide_ts_works`, with rad-read noise, its S1 peak |LTR| moves 0.45 -> 0.75
/// between h = 0.007 and 0.01 s), so the paper's model stays the default; docs/results.md.
pub const DEFAULT_OBS_MODEL: i32 = 2;

/// Default of `obs_roll_rate_bias`: on (with `obs_model` 2 and the Kalman gain, the paper's
/// 0.1 deg/s gyro mean otherwise reads as 0.7-0.9 deg of bank in S1 and S2; with it 0.1-0.3).
pub const DEFAULT_OBS_ROLL_RATE_BIAS: bool = true;

/// Default MPC control horizon (Table 2: 9; default 4: with the LTR limit at 0.7 it is the
/// longest that keeps every S3 driver pulse of 0.3-0.7 s from lifting a wheel, measured with
/// src/bin/robustness.rs; the input is held from Hc to Hp, so a short Hc also smooths the moves).
pub const DEFAULT_HC: i32 = 4;

/// Default of `lateral_error_max` [m], chosen by measurement with src/bin/robustness.rs: from
/// 1 to 2 m no S3 variant lifts a wheel where the uncontrolled truck does not and S3's lane
/// error at 15 s stays 0.6-0.8 m; 3 m lets the 3 s lane change lift a wheel (peak |LTR| 1.24),
/// 0.5 m leaves 2.7 m of lane error. 1.5 m is the middle of that range.
pub const DEFAULT_LATERAL_ERROR_MAX: f64 = 1.5;

/// Default of `ars_lqc_lateral_error_max` [m], chosen by measurement with src/bin/robustness.rs
/// (sets S3, S3pulses, S3fast, S3speeds, S3mirror) together with the steady target
/// (`ars_lqc_steady_target`): from 1.5 to 2 m the lane change to the other side with the driver's
/// pulse against it no longer lifts a wheel (without the saturation the LQC lifts for 2.1 s there,
/// the uncontrolled truck not at all); 1.5 m lets a 0.7 s pulse at 65 km/h lift 0.67 s (the
/// uncontrolled truck 0.50 s) and leaves up to 3.8 m of lane error at 15 s, 2 m up to 2.9 m, 3 m
/// lifts the mirrored lane change again for 0.37 s.
pub const DEFAULT_ARS_LQC_LATERAL_ERROR_MAX: f64 = 2.0;

/// Default of `driver_forecast_tau` [s] (0 = eq. 44's hold).
pub const DEFAULT_DRIVER_FORECAST_TAU: f64 = 0.25;

/// Boolean variables, value reference `BOOL_BASE + index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Bo {
    Drc,
    ObsRollRateBias,
    Monitor,
    Active,
    ArsLqcSteadyTarget,
}
/// Number of Boolean variables.
pub const N_BOOL: usize = Bo::ArsLqcSteadyTarget as usize + 1;

impl R {
    pub const fn vr(self) -> u32 {
        self as u32
    }
}
impl I {
    pub const fn vr(self) -> u32 {
        INT_BASE + self as u32
    }
}
impl Bo {
    pub const fn vr(self) -> u32 {
        BOOL_BASE + self as u32
    }
}

struct RealSpec {
    id: R,
    name: &'static str,
    description: &'static str,
    causality: Causality,
    unit: Option<&'static str>,
    start: f64,
    min: Option<f64>,
    max: Option<f64>,
}

/// An input with its physically possible range: the FMI layer refuses values outside it
/// (a 1e300 speed or roll rate is a broken signal, not a truck), so the observer and the
/// model scheduling never see them.
fn input(
    id: R,
    name: &'static str,
    unit: &'static str,
    start: f64,
    (min, max): (f64, f64),
    d: &'static str,
) -> RealSpec {
    RealSpec {
        id,
        name,
        description: d,
        causality: Causality::Input,
        unit: Some(unit),
        start,
        min: Some(min),
        max: Some(max),
    }
}
fn output(id: R, name: &'static str, unit: Option<&'static str>, d: &'static str) -> RealSpec {
    RealSpec {
        id,
        name,
        description: d,
        causality: Causality::Output,
        unit,
        start: 0.0,
        min: None,
        max: None,
    }
}
#[allow(clippy::too_many_arguments)]
fn param(
    id: R,
    name: &'static str,
    unit: Option<&'static str>,
    start: f64,
    min: f64,
    max: f64,
    d: &'static str,
) -> RealSpec {
    RealSpec {
        id,
        name,
        description: d,
        causality: Causality::Parameter,
        unit,
        start,
        min: Some(min),
        max: Some(max),
    }
}

fn real_specs() -> Vec<RealSpec> {
    use R::*;
    let kmh = 1.0 / 3.6;
    vec![
        input(RollRateMeas, "roll_rate_meas", "rad/s", 0.0, (-10.0, 10.0), "Measured roll rate p (sensor output of the truck)"),
        input(RollAngleMeas, "roll_angle_meas", "rad", 0.0, (-1.5, 1.5), "Measured roll angle phi (phi > 0 moves the sprung CG to -y)"),
        input(YawRateMeas, "yaw_rate_meas", "rad/s", 0.0, (-10.0, 10.0), "Measured yaw rate r"),
        input(LatAccMeas, "lateral_acceleration_meas", "m/s2", 0.0, (-100.0, 100.0), "Measured lateral acceleration a_y = v_y' + v_x r"),
        input(YMeas, "Y_meas", "m", 0.0, (-1e6, 1e6), "Measured lateral position Y (ARS+DBC lane tracking)"),
        input(HeadingMeas, "heading_meas", "rad", 0.0, (-1e6, 1e6), "Measured heading psi (ARS+DBC lane tracking)"),
        input(Vx, "vx", "m/s", 55.0 * kmh, (0.0, 100.0), "Measured longitudinal speed: the linear models are scheduled on it"),
        input(DeltaFDriver, "delta_f_driver", "rad", 0.0, (-1.5, 1.5), "Driver front steer (ARS+DBC: measured disturbance)"),
        input(YRef, "Y_ref", "m", 0.0, (-1e6, 1e6), "Lateral position reference (ARS+DBC)"),
        output(DeltaFCmd, "delta_f_cmd", Some("rad"), "Front road-wheel steer command (AFS; controller + DRC, limited)"),
        output(DeltaRCmd, "delta_r_cmd", Some("rad"), "Rear road-wheel steer command (ARS+DBC)"),
        output(BrakeRlCmd, "brake_torque_rl_cmd", Some("N.m"), "Rear-left brake torque command (>= 0, ARS+DBC)"),
        output(BrakeRrCmd, "brake_torque_rr_cmd", Some("N.m"), "Rear-right brake torque command (>= 0, ARS+DBC)"),
        output(WindForceEst, "wind_force_est", Some("N"), "Disturbance-observer estimate of the lateral wind force F_w (> 0 pushes +y)"),
        output(BankAngleEst, "bank_angle_est", Some("rad"), "Disturbance-observer estimate of the road bank angle theta"),
        output(BankAccelEst, "bank_accel_est", Some("rad/s2"), "Estimate of P_b = theta'' (filtered second derivative of the bank estimate)"),
        output(LtrEst, "LTR_est", None, "Estimated load transfer ratio (linear model, eq. 19 form, from the observer state)"),
        output(SolveTime, "solve_time", Some("s"), "Wall-clock time of the last MPC solve (0 when the MPC did not run)"),
        param(Ts, "Ts", Some("s"), 0.05, 1e-3, 1.0, "Controller (LQC/MPC) sample time, zero-order hold (Table 2)"),
        param(QfWindGain, "qf_wind_gain", None, 1.1, 0.0, 10.0, "Q-filter pass-band gain for the wind compensation (eq. 43; MPC S1 value 1.1, eq. 49)"),
        param(QfWindTau, "qf_wind_tau", Some("s"), 0.02, 0.0, 10.0, "Q-filter time constant for the wind compensation (eq. 43)"),
        param(QfBankGain, "qf_bank_gain", None, 0.0, 0.0, 10.0, "Q-filter pass-band gain for the bank compensation (eq. 43; S1: 0)"),
        param(QfBankTau, "qf_bank_tau", Some("s"), 0.01, 0.0, 10.0, "Q-filter time constant for the bank compensation (eq. 43)"),
        param(QfPbGain, "qf_pb_gain", None, 0.0, 0.0, 10.0, "Q-filter pass-band gain for the P_b compensation (eq. 43; S1: 0)"),
        param(QfPbTau, "qf_pb_tau", Some("s"), 0.01, 0.0, 10.0, "Q-filter time constant for the P_b compensation (eq. 43)"),
        param(PbFilterTau, "pb_filter_tau", Some("s"), 0.05, 1e-3, 10.0, "Time constant of the double filter that forms P_b = theta'' from the bank estimate: s^2/(tau s + 1)^2"),
        param(MpcWeightLtr, "mpc_weight_ltr", None, 4.5, 0.0, 1e6, "MPC output weight on LTR (S_q1, Table 2; LTR is dimensionless)"),
        param(MpcWeightRoll, "mpc_weight_roll", Some("1/rad2"), 2.5, 0.0, 1e6, "MPC output weight on the roll angle (S_q2, Table 2; per rad^2)"),
        param(MpcWeightDu, "mpc_weight_du", Some("1/rad2"), 0.1, 1e-9, 1e6, "MPC weight on the steer move per sample (S_r, Table 2; per rad^2)"),
        param(LtrLimit, "ltr_limit", None, 0.7, 0.01, 10.0, "Soft MPC constraint |LTR| <= ltr_limit (Table 2: 1; default 0.7, because a wheel lifts before |LTR| = 1: the rear inner wheel at |LTR| 0.82-0.92 in S3 and steady cornering)"),
        param(SlackWeightQuadratic, "slack_weight_quadratic", None, 1e4, 0.0, 1e12, "Quadratic weight of the LTR-constraint slack"),
        param(SlackWeightLinear, "slack_weight_linear", None, 1e3, 0.0, 1e12, "Linear weight of the LTR-constraint slack"),
        param(LqcR, "lqc_R", Some("1/rad2"), 100.0, 1e-9, 1e6, "LQC input weight R_lq per rad^2 of steer (Table 2: 2; default 100: with 2 the LQ nearly inverts steer -> LTR, its fastest mode needs more than the 30 deg/s steer rate above 70 km/h and the truck lifts at a lower crosswind than without control)"),
        param(LqcQ1, "lqc_Q1", None, 10.0, 0.0, 1e6, "LQC weight Q_lq1 on LTR (Table 2; dimensionless LTR)"),
        param(LqcQ2, "lqc_Q2", Some("1/s2"), 5.0, 0.0, 1e6, "LQC weight Q_lq2 on the LTR integral (Table 2; per (LTR s)^2)"),
        param(SteerMax, "steer_max", Some("rad"), 20.0 * DEG, 0.0, 1.0, "Front steer command limit |delta_f| (Table 2: 20 deg), applies to the total command"),
        param(SteerRateMax, "steer_rate_max", Some("rad/s"), 30.0 * DEG, 1e-3, 10.0, "Front steer command rate limit (the plant's actuator default, 30 deg/s)"),
        param(RearSteerMax, "rear_steer_max", Some("rad"), 30.0 * DEG, 0.0, 1.0, "Rear steer command limit (Table 3: 30 deg)"),
        param(RearSteerRateMax, "rear_steer_rate_max", Some("rad/s"), 20.0 * DEG, 1e-3, 10.0, "Rear steer command rate limit (Table 3: 20 deg/s)"),
        param(BrakeTorqueMax, "brake_torque_max", Some("N.m"), 1500.0, 0.0, 1e5, "Limit of the signed rear brake-torque differential T_rl - T_rr (Table 3: 1500 N.m)"),
        param(BrakeTorqueRateMax, "brake_torque_rate_max", Some("N.m/s"), 1000.0, 1e-3, 1e7, "Rate limit of the brake-torque differential (Table 3: 1000 N.m/s)"),
        param(ArsWeightY, "ars_weight_y", Some("1/m2"), 0.01, 0.0, 1e6, "ARS+DBC MPC weight on the lateral error Y - Y_ref (Table 3 S_q11: 0.00221; default 0.01, so that the MPC keeps the lane while its LTR limit guards the lift)"),
        param(ArsWeightLtr, "ars_weight_ltr", None, 0.00951, 0.0, 1e6, "ARS+DBC MPC weight on LTR (Table 3 S_q22)"),
        param(ArsWeightDuSteer, "ars_weight_du_steer", Some("1/rad2"), 0.1, 1e-12, 1e6, "ARS+DBC MPC weight on the rear-steer move (Table 3 S_r1)"),
        param(ArsWeightDuBrake, "ars_weight_du_brake", Some("1/(N2.m2)"), 0.1, 1e-12, 1e6, "ARS+DBC MPC weight on the brake-differential move, per (kN.m)^2 (Table 3 S_r2)"),
        param(ArsLqcWeightY, "ars_lqc_weight_y", Some("1/m2"), 0.00521, 0.0, 1e6, "ARS+DBC LQC weight on the lateral error Y - Y_ref (Table 3 LQC S_q11)"),
        param(ArsLqcWeightLtr, "ars_lqc_weight_ltr", None, 5.0, 0.0, 1e6, "ARS+DBC LQC weight on LTR (Table 3 LQC S_q22: 0.01505; default 5: with Table 3's weight the LQ servo tracks the lane change exactly and lifts a wheel where the uncontrolled truck does not)"),
        param(ArsLqcRSteer, "ars_lqc_r_steer", Some("1/rad2"), 5.0, 1e-12, 1e6, "ARS+DBC LQC weight on the rear steer (Table 3 LQC S_r1)"),
        param(ArsLqcRBrake, "ars_lqc_r_brake", Some("1/(N2.m2)"), 5.0, 1e-12, 1e6, "ARS+DBC LQC weight on the brake differential, per (kN.m)^2 (Table 3 LQC S_r2)"),
        param(ArsLqcWeightInt, "ars_lqc_weight_int", Some("1/(m2.s2)"), 0.001, 1e-12, 1e6, "ARS+DBC LQC weight on the integral of Y - Y_ref (our choice; the paper gives none)"),
        param(ObsPoleRe1, "obs_pole_re_1", Some("1/s"), -18.0, -1e4, -1e-3, "Observer pole pair 1, real part (Table 1: -18)"),
        param(ObsPoleIm1, "obs_pole_im_1", Some("1/s"), 6.0, 0.0, 1e4, "Observer pole pair 1, imaginary part (Table 1: +-6)"),
        param(ObsPoleRe2, "obs_pole_re_2", Some("1/s"), -15.0, -1e4, -1e-3, "Observer pole pair 2, real part (Table 1: -15)"),
        param(ObsPoleIm2, "obs_pole_im_2", Some("1/s"), 5.0, 0.0, 1e4, "Observer pole pair 2, imaginary part (Table 1: +-5)"),
        param(ObsPoleRe3, "obs_pole_re_3", Some("1/s"), -13.0, -1e4, -1e-3, "Observer pole pair 3, real part (Table 1: -13)"),
        param(ObsPoleIm3, "obs_pole_im_3", Some("1/s"), 4.0, 0.0, 1e4, "Observer pole pair 3, imaginary part (Table 1: -4, its conjugate +4 completed)"),
        param(ObsPoleBias, "obs_pole_bias", Some("1/s"), -10.0, -1e4, -1e-3, "Observer pole of the roll-rate sensor bias state (extra, real; used when obs_roll_rate_bias is true)"),
        param(VxTolerance, "vx_tolerance", Some("m/s"), 0.5, 1e-6, 100.0, "Gain scheduling: the models are rebuilt when |vx - vx_design| exceeds this"),
        param(VxMin, "vx_min", Some("m/s"), 2.0, 0.1, 100.0, "Lowest speed the linear models are built for (vx below it is clamped)"),
        param(Ms, "m_s", Some("kg"), 12487.0, 1.0, 1e6, "Sprung mass (Gaspar et al. 2005)"),
        param(Muf, "m_uf", Some("kg"), 706.0, 0.0, 1e5, "Front unsprung mass"),
        param(Mur, "m_ur", Some("kg"), 1000.0, 0.0, 1e5, "Rear unsprung mass"),
        param(Ixx, "I_xx", Some("kg.m2"), 24201.0, 1.0, 1e7, "Sprung-mass roll inertia about its CG"),
        param(Ixz, "I_xz", Some("kg.m2"), 4200.0, -1e7, 1e7, "Sprung-mass roll-yaw product of inertia"),
        param(Izz, "I_zz", Some("kg.m2"), 34917.0, 1.0, 1e7, "Yaw inertia"),
        param(H, "h", Some("m"), 1.15, 0.0, 10.0, "Sprung-mass CG height above the roll axis"),
        param(Rra, "r", Some("m"), 0.83, 0.0, 10.0, "Roll-axis height above ground"),
        param(Hu, "h_u", Some("m"), 0.53, 0.0, 10.0, "Unsprung-mass CG height above ground"),
        param(Lf, "l_f", Some("m"), 1.95, 0.01, 20.0, "CG to front axle"),
        param(Lr, "l_r", Some("m"), 1.54, 0.01, 20.0, "CG to rear axle"),
        param(Tw, "t_w", Some("m"), 1.86, 0.1, 10.0, "Track width"),
        param(Cf, "C_f", Some("N/rad"), 582e3, 1.0, 1e8, "Front axle cornering stiffness"),
        param(Cr, "C_r", Some("N/rad"), 783e3, 1.0, 1e8, "Rear axle cornering stiffness"),
        param(Kf, "k_f", Some("N.m/rad"), 380e3, 0.0, 1e9, "Front suspension roll stiffness"),
        param(Kr, "k_r", Some("N.m/rad"), 684e3, 0.0, 1e9, "Rear suspension roll stiffness"),
        param(Bf, "b_f", Some("N.m.s/rad"), 100e3, 0.0, 1e9, "Front suspension roll damping"),
        param(Br, "b_r", Some("N.m.s/rad"), 100e3, 0.0, 1e9, "Rear suspension roll damping"),
        param(Ktf, "k_tf", Some("N.m/rad"), 2060e3, 1.0, 1e10, "Front tyre roll stiffness (not used by the linear model: rigid unsprung roll)"),
        param(Ktr, "k_tr", Some("N.m/rad"), 3337e3, 1.0, 1e10, "Rear tyre roll stiffness (not used by the linear model)"),
        param(Mu, "mu", None, 1.0, 0.01, 2.0, "Road friction (not used by the linear model)"),
        param(Rw, "R_w", Some("m"), 0.5, 0.05, 5.0, "Wheel radius (brake torque -> longitudinal force)"),
        param(Jw, "J_w", Some("kg.m2"), 12.0, 0.01, 1e4, "Wheel spin inertia (not used: the linear model neglects wheel spin)"),
        param(Cy, "C_y", None, 4.4, 0.0, 10.0, "Side-force coefficient (not used: the observer estimates F_w)"),
        param(Sw, "S_w", Some("m2"), 8.0, 0.0, 1000.0, "Wind reference area (not used: the observer estimates F_w)"),
        param(RhoAir, "rho_air", Some("kg/m3"), 1.225, 0.0, 10.0, "Air density (not used: the observer estimates F_w)"),
        param(Lw, "l_w", Some("m"), 0.5, -20.0, 20.0, "Wind pressure centre ahead of the CG (yaw moment l_w F_w)"),
        param(Hw, "h_w", Some("m"), 2.2, 0.0, 20.0, "Wind pressure centre height above ground (roll moment -(h_w - r) F_w)"),
        param(ObsBankRateTau, "obs_bank_rate_tau", Some("s"), 0.1, 0.0, 1e4, "obs_model 1: time constant 1/omega_b of the bank-rate model theta_d'' = -omega_b^2 theta_d - 2 omega_b theta_d' (theta_d = theta'; critically damped second-order Gauss-Markov; 0: theta''' = 0)"),
        param(ObsPoleBankRate, "obs_pole_bank_rate", Some("1/s"), -1.0, -1e4, -1e-3, "obs_model 1: observer pole of the bank-rate state theta' (extra, real)"),
        param(ObsPoleBankAccel, "obs_pole_bank_accel", Some("1/s"), -8.0, -1e4, -1e-3, "obs_model 1: observer pole of the bank-acceleration state theta'' = P_b (extra, real)"),
        param(DriverForecastTau, "driver_forecast_tau", Some("s"), DEFAULT_DRIVER_FORECAST_TAU, 0.0, 100.0, "MPC: the measured driver front steer is forecast over the horizon as decaying with this time constant (delta(t + s) = delta(t) exp(-s / tau)); 0 holds it constant over the horizon (paper eq. 44)"),
        param(KfQBeta, "kf_q_beta", Some("rad2/s"), 1e-4, 0.0, 1e6, "Kalman observer: process-noise intensity on the side-slip row (lateral-force model error)"),
        param(KfQYaw, "kf_q_yaw", Some("rad2/s3"), 1e-3, 0.0, 1e6, "Kalman observer: process-noise intensity on the yaw-rate row (yaw-moment model error)"),
        param(KfQRoll, "kf_q_roll", Some("rad2/s3"), 1e-3, 0.0, 1e6, "Kalman observer: process-noise intensity on the absolute roll-rate row (roll-moment model error)"),
        param(KfQWind, "kf_q_wind", Some("N2/s"), 1e9, 0.0, 1e15, "Kalman observer: intensity of the wind-force random walk (1e9 N^2/s: 32 kN of change per second)"),
        param(KfQBank, "kf_q_bank", Some("rad2/s5"), 1.0, 0.0, 1e9, "Kalman observer: intensity of the white noise driving the bank acceleration theta''"),
        param(KfSigmaRollRate, "kf_sigma_roll_rate", Some("rad/s"), 0.1 * DEG, 1e-9, 10.0, "Kalman observer: standard deviation of the roll-rate sensor per communication step"),
        param(KfSigmaRollAngle, "kf_sigma_roll_angle", Some("rad"), 0.1 * DEG, 1e-9, 10.0, "Kalman observer: standard deviation of the roll-angle sensor per communication step"),
        param(KfSigmaYawRate, "kf_sigma_yaw_rate", Some("rad/s"), 0.1 * DEG, 1e-9, 10.0, "Kalman observer: standard deviation of the yaw-rate sensor per communication step"),
        param(KfSigmaLatAcc, "kf_sigma_lat_acc", Some("m/s2"), 0.1, 1e-9, 100.0, "Kalman observer: standard deviation of the lateral-acceleration sensor per communication step"),
        param(KfQGyroBias, "kf_q_gyro_bias", Some("rad2/s3"), 1e-6, 0.0, 1.0, "Kalman observer: intensity of the random walk of the roll-rate gyro's bias (obs_roll_rate_bias): 1e-6 lets a 0.1 deg/s bias be learnt within seconds"),
        param(ActivationSpeedOn, "activation_speed_on", Some("m/s"), 8.0, 0.0, 100.0, "The controller acts above this speed (hysteresis with activation_speed_off); below, its command fades to zero and the observer restarts when the truck is fast again"),
        param(ActivationSpeedOff, "activation_speed_off", Some("m/s"), 6.0, 0.0, 100.0, "The controller stops acting below this speed (< activation_speed_on)"),
        param(ActivationFadeTime, "activation_fade_time", Some("s"), 0.5, 1e-3, 100.0, "Time for the command to fade in or out at activation and after a fall-back"),
        param(FaultRecoveryTime, "fault_recovery_time", Some("s"), 2.0, 0.0, 1e4, "After a sensor fault the command stays at zero until every sensor has been plausible this long"),
        param(LateralErrorMax, "lateral_error_max", Some("m"), DEFAULT_LATERAL_ERROR_MAX, 1e-3, 1e6, "ARS+DBC MPC: the lateral error Y - Y_ref it acts on is saturated at +-this (a reference governor: a reference far ahead asks for no harsher manoeuvre than one this far, which leaves LTR margin for the driver's steer); 1e6 turns it off (the paper)"),
        param(ArsLqcLateralErrorMax, "ars_lqc_lateral_error_max", Some("m"), DEFAULT_ARS_LQC_LATERAL_ERROR_MAX, 1e-3, 1e6, "ARS+DBC LQC: the lateral error Y - Y_ref it acts on and integrates is saturated at +-this (a reference governor, as lateral_error_max for the MPC: after a driver's steer has pushed the truck far off the lane it steers back no harder than from this far, instead of turning at its LTR limit); 1e6 turns it off (the paper)"),
    ]
}

/// Start values of all Reals, in value-reference order.
pub fn real_starts() -> Vec<f64> {
    real_specs().iter().map(|s| s.start).collect()
}

/// Start values of all Integers.
pub fn int_starts() -> Vec<i32> {
    vec![
        2,
        1,
        1,
        20,
        DEFAULT_HC,
        0,
        0,
        DEFAULT_OBS_MODEL,
        DEFAULT_OBS_GAIN,
        0,
    ]
}

/// Start values of all Booleans.
pub fn bool_starts() -> Vec<bool> {
    vec![true, DEFAULT_OBS_ROLL_RATE_BIAS, true, false, true]
}

fn units() -> Vec<Unit> {
    let deg = |n: &'static str| DisplayUnit {
        name: n,
        factor: 180.0 / std::f64::consts::PI,
        offset: 0.0,
    };
    let u = |name, kg, m, s, rad| Unit {
        name,
        kg,
        m,
        s,
        rad,
        ..Default::default()
    };
    vec![
        Unit {
            display_units: vec![deg("deg")],
            ..u("rad", 0, 0, 0, 1)
        },
        Unit {
            display_units: vec![deg("deg/s")],
            ..u("rad/s", 0, 0, -1, 1)
        },
        Unit {
            display_units: vec![deg("deg/s2")],
            ..u("rad/s2", 0, 0, -2, 1)
        },
        u("m", 0, 1, 0, 0),
        u("m/s", 0, 1, -1, 0),
        u("m/s2", 0, 1, -2, 0),
        u("s", 0, 0, 1, 0),
        u("1/s", 0, 0, -1, 0),
        u("1/s2", 0, 0, -2, 0),
        u("1/rad2", 0, 0, 0, -2),
        u("rad2/s", 0, 0, -1, 2),
        u("rad2/s3", 0, 0, -3, 2),
        u("rad2/s5", 0, 0, -5, 2),
        u("N2/s", 2, 2, -5, 0),
        u("1/m2", 0, -2, 0, 0),
        u("1/(N2.m2)", -2, -4, 4, 0),
        u("1/(m2.s2)", 0, -2, -2, 0),
        u("N", 1, 1, -2, 0),
        u("N.m", 1, 2, -2, 0),
        u("N.m/s", 1, 2, -3, 0),
        u("kg", 1, 0, 0, 0),
        u("kg.m2", 1, 2, 0, 0),
        u("m2", 0, 2, 0, 0),
        u("kg/m3", 1, -3, 0, 0),
        u("N/rad", 1, 1, -2, -1),
        u("N.m/rad", 1, 2, -2, -1),
        u("N.m.s/rad", 1, 2, -1, -1),
    ]
}

fn display_of(unit: Option<&'static str>) -> Option<&'static str> {
    match unit {
        Some("rad") => Some("deg"),
        Some("rad/s") => Some("deg/s"),
        Some("rad/s2") => Some("deg/s2"),
        _ => None,
    }
}

/// What every output of the controller depends on (`ModelStructure`): no input within a step
/// (the outputs change only in `fmi2DoStep`: the command and the estimates are computed from
/// the measurements at the step's start and published at its end; an input set afterwards acts
/// in the next step), and no known in Initialization Mode (the controller starts with a zero
/// command, zero estimates, solver status 0 and `active` true, whatever its parameters and
/// inputs).
fn output_dependencies() -> Dependencies {
    Dependencies::declared(vec![], vec![])
}

/// The complete variable table of RolloverController.
pub fn model_description() -> ModelDescription {
    let mut variables = Vec::new();
    for (i, s) in real_specs().into_iter().enumerate() {
        debug_assert_eq!(s.id as usize, i);
        let (variability, initial) = match s.causality {
            Causality::Parameter => (Variability::Fixed, Some(Initial::Exact)),
            Causality::Output => (Variability::Continuous, Some(Initial::Calculated)),
            _ => (Variability::Continuous, None),
        };
        variables.push(Variable {
            name: s.name,
            value_reference: s.id.vr(),
            description: s.description,
            causality: s.causality,
            variability,
            initial,
            var_type: VarType::Real {
                start: if s.causality == Causality::Output {
                    None
                } else {
                    Some(s.start)
                },
                min: s.min,
                max: s.max,
                unit: s.unit,
                display_unit: display_of(s.unit),
            },
            dependencies: if s.causality == Causality::Output {
                output_dependencies()
            } else {
                Dependencies::default()
            },
        });
    }
    let int_param = |id: I, name, start, min, max, d| Variable {
        name,
        value_reference: id.vr(),
        description: d,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        var_type: VarType::Integer {
            start: Some(start),
            min: Some(min),
            max: Some(max),
        },
        dependencies: Dependencies::default(),
    };
    variables.push(int_param(
        I::Controller,
        "controller",
        2,
        0,
        2,
        "Controller: 0 off (zero command), 1 LQC (eqs. 31-38), 2 MPC (eqs. 39-42)",
    ));
    variables.push(int_param(
        I::Actuation,
        "actuation",
        1,
        1,
        2,
        "Actuators: 1 AFS (front steer), 2 ARS_DBC (rear steer + rear differential braking)",
    ));
    variables.push(int_param(I::MpcDisturbance, "mpc_disturbance", 1, 0, 1, "MPC disturbance treatment: 0 paper form (w = 0 in the prediction + additive DRC, eq. 40), 1 offset-free (estimate in the prediction, no additive DRC)"));
    variables.push(int_param(I::ObsModel, "obs_model", DEFAULT_OBS_MODEL, 0, 2, "Observer internal model and the sensors it assumes: 0 the paper's (roll relative to the road, constant wind and bank, P_b from the filtered second derivative of the bank estimate; road-relative roll rate and kinematic lateral acceleration), 1 the body's absolute roll with the bank rate and acceleration as states, for road-relative roll-rate and kinematic lateral-acceleration sensors, 2 (default) the same model for a truck's sensors: a body gyro (absolute roll rate), a lateral accelerometer (specific force, gravity's component on the rolled body included) and the suspension roll angle relative to the axles"));
    variables.push(int_param(I::ObsGain, "obs_gain", DEFAULT_OBS_GAIN, 0, 1, "Observer gain of obs_model 1 and 2: 0 pole placement (Table 1's poles and obs_pole_bank_*), 1 steady-state Kalman gain from the noise intensities kf_* (obs_model 0 always uses its pole placement)"));
    variables.push(int_param(
        I::Hp,
        "Hp",
        20,
        1,
        200,
        "MPC prediction horizon in samples (Table 2)",
    ));
    variables.push(int_param(
        I::Hc,
        "Hc",
        DEFAULT_HC,
        1,
        200,
        "MPC control horizon in samples, Hc <= Hp (Table 2)",
    ));
    let int_out = |id: I, name, d| Variable {
        name,
        value_reference: id.vr(),
        description: d,
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        var_type: VarType::Integer {
            start: None,
            min: None,
            max: None,
        },
        dependencies: output_dependencies(),
    };
    variables.push(int_out(I::SolverStatus, "solver_status", "MPC status of the last sample: 0 ok/not run, 1 solved, 2 almost solved, -1 failed (fallback used)"));
    variables.push(int_out(
        I::SolverIterations,
        "solver_iterations",
        "Interior-point iterations of the last MPC solve",
    ));
    variables.push(Variable {
        name: "drc",
        value_reference: Bo::Drc.vr(),
        description: "Disturbance-rejection compensation (eqs. 38/40) on: adds the Q-filtered DC-inverse of the disturbance estimate to the command (not used by the offset-free MPC)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        var_type: VarType::Boolean { start: Some(true) },
        dependencies: Dependencies::default(),
    });
    variables.push(Variable {
        name: "obs_roll_rate_bias",
        value_reference: Bo::ObsRollRateBias.vr(),
        description: "Observer also estimates the roll-rate sensor's bias (one more state: pole obs_pole_bias with pole placement, a random walk of intensity kf_q_gyro_bias with the Kalman gain); default on: a gyro's bias (the paper's 0.1 deg/s noise mean) otherwise reads as bank; off for the paper's 6-state observer",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        var_type: VarType::Boolean { start: Some(DEFAULT_OBS_ROLL_RATE_BIAS) },
        dependencies: Dependencies::default(),
    });
    variables.push(Variable {
        name: "monitor",
        value_reference: Bo::Monitor.vr(),
        description: "Safety monitor on (src/monitor): the controller acts only above activation_speed_on, and a detected sensor fault (range, rate, exact zero, stuck, noise, cross-checks, observer innovations) or a truck that does not respond to steering fades the command to zero (the uncontrolled behaviour) until the sensors are plausible again",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        var_type: VarType::Boolean { start: Some(true) },
        dependencies: Dependencies::default(),
    });
    variables.push(Variable {
        name: "active",
        value_reference: Bo::Active.vr(),
        description: "The controller may act: the speed is above the activation threshold and no fault is latched (its command may still be fading in)",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        var_type: VarType::Boolean { start: None },
        dependencies: output_dependencies(),
    });
    variables.push(Variable {
        name: "ars_lqc_steady_target",
        value_reference: Bo::ArsLqcSteadyTarget.vr(),
        description: "ARS+DBC LQC regulates towards the steady state that holds the lane under the estimated (slowly filtered) crosswind and bank, with its steady input as feedforward (a target calculation), instead of towards zero; off: the paper's regulation to zero, the integral action alone holds the lane",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        var_type: VarType::Boolean { start: Some(true) },
        dependencies: Dependencies::default(),
    });
    variables.push(int_out(I::SensorFault, "sensor_fault", "Faults latched by the safety monitor, a bitmask: 1 roll rate, 2 roll angle, 4 yaw rate, 8 lateral acceleration, 16 speed, 32 no response to steering (not a sensor); a cross-check that compares two sensors sets both bits; 0 = none"));
    ModelDescription {
        model_name: "RolloverController",
        model_identifier: "RolloverController",
        description: "Heavy-truck rollover prevention: disturbance observer, DRC with Q-filters, LQC or MPC (Clarabel), AFS or ARS+DBC",
        author: fmi2::provenance::AUTHOR,
        version: env!("CARGO_PKG_VERSION"),
        copyright: fmi2::provenance::COPYRIGHT,
        license: fmi2::provenance::LICENSE,
        generation_tool: fmi2::provenance::GENERATION_TOOL,
        units: units(),
        log_categories: fmi2::standard_log_categories(),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 15.0,
            tolerance: None,
            step_size: 0.01,
        },
        variables,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_order_matches_enums_and_vrs_are_unique() {
        for (i, s) in real_specs().iter().enumerate() {
            assert_eq!(s.id as usize, i, "{}", s.name);
        }
        assert_eq!(real_specs().len(), N_REAL);
        assert_eq!(int_starts().len(), N_INT);
        assert_eq!(bool_starts().len(), N_BOOL);
        let md = model_description();
        let mut vrs: Vec<u32> = md.variables.iter().map(|v| v.value_reference).collect();
        vrs.sort();
        vrs.dedup();
        assert_eq!(vrs.len(), md.variables.len());
        let mut names: Vec<&str> = md.variables.iter().map(|v| v.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), md.variables.len());
        for v in &md.variables {
            if let VarType::Real { unit: Some(u), .. } = v.var_type {
                assert!(
                    md.units.iter().any(|x| x.name == u),
                    "unit {u} of {}",
                    v.name
                );
            }
        }
    }

    #[test]
    fn contract_names_present() {
        let md = model_description();
        for n in [
            "roll_rate_meas",
            "roll_angle_meas",
            "yaw_rate_meas",
            "lateral_acceleration_meas",
            "Y_meas",
            "heading_meas",
            "vx",
            "delta_f_driver",
            "Y_ref",
            "delta_f_cmd",
            "delta_r_cmd",
            "brake_torque_rl_cmd",
            "brake_torque_rr_cmd",
            "wind_force_est",
            "bank_angle_est",
            "bank_accel_est",
            "LTR_est",
            "solver_status",
            "solve_time",
            "solver_iterations",
            "controller",
            "actuation",
            "drc",
            "mpc_disturbance",
            "Ts",
            "Hp",
            "Hc",
            "qf_wind_gain",
            "qf_wind_tau",
            "qf_bank_gain",
            "qf_bank_tau",
            "qf_pb_gain",
            "qf_pb_tau",
            "mpc_weight_ltr",
            "mpc_weight_roll",
            "mpc_weight_du",
            "ltr_limit",
            "lqc_R",
            "lqc_Q1",
            "lqc_Q2",
            "steer_max",
            "steer_rate_max",
            "rear_steer_max",
            "rear_steer_rate_max",
            "brake_torque_max",
            "brake_torque_rate_max",
            "obs_pole_re_1",
            "obs_pole_im_3",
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
            "C_f",
            "C_r",
            "k_f",
            "k_r",
            "b_f",
            "b_r",
            "k_tf",
            "k_tr",
            "mu",
            "R_w",
            "J_w",
            "C_y",
            "S_w",
            "rho_air",
            "l_w",
            "h_w",
        ] {
            assert!(md.by_name(n).is_some(), "missing {n}");
        }
    }
}
