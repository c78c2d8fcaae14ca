//! The RolloverController variable table (the README's interface), declared once: one row per
//! variable with its value reference, name, accessors into the model ([`RolloverController`]'s
//! settings, inputs and outputs), unit, start, bounds and description. The model description, the
//! get/set dispatch, the start values and the default [`Settings`] all come from [`ROWS`].
//!
//! Value references are the rows' own (Reals 0.., Integers 1000.., Booleans 2000..), stable by
//! declaration and checked against the committed list `value_references.csv`
//! (tests/value_references.rs); a new variable takes the next free number of its type, a removed
//! one's number stays retired there.
//!
//! All values are SI (rad, rad/s, m, m/s, N, N.m, kg, s); angles carry the display unit deg. The
//! internal model's vehicle rows take name, unit, default, bounds and description from the shared
//! truck ([`truck_params`]), the same definition as TruckPlant's rows of the same names.

use crate::observer::FW_SCALE;
use crate::settings::{Actuation, ControllerKind, Settings};
use crate::RolloverController;
use model_description::rows::{BooleanRow, IntegerRow, RealRow, RowKind, Rows};
use model_description::{
    DefaultExperiment, Dependencies, DisplayUnit, ModelDescription, Unit, VarType,
};
use truck_params as truck;

const DEG: f64 = std::f64::consts::PI / 180.0;
const KMH: f64 = 1.0 / 3.6;

/// Default of the parameter `obs_gain`: 1, the Kalman gain of [`crate::observer::kalman`] (used
/// with `obs_model` 1 and 2; the paper's model 0 always uses its pole placement).
pub const DEFAULT_OBS_GAIN: i32 = 1;

/// Default of the parameter `obs_model` (0 the paper's relative-roll observer model, 1 the
/// absolute-roll model of [`crate::observer::abs_roll`]). 1 estimates the bank 2-3x better in S2
/// and settles S1 faster, but its extra bank states make it sensitive to heavy sensor noise (in
/// the test `step_that_does_not_divide_ts_works`, with rad-read noise, its S1 peak |LTR| moves
/// 0.45 -> 0.75 between h = 0.007 and 0.01 s), so the paper's model stays the default; docs/results.md.
pub const DEFAULT_OBS_MODEL: i32 = 2;

/// Default of `obs_roll_rate_bias`: on (with `obs_model` 2 and the Kalman gain, the paper's
/// 0.1 deg/s gyro mean otherwise reads as 0.7-0.9 deg of bank in S1 and S2; with it 0.1-0.3).
pub const DEFAULT_OBS_ROLL_RATE_BIAS: bool = true;

/// Default MPC control horizon (Table 2: 9; default 4: with the LTR limit at 0.7 it is the
/// longest that keeps every S3 driver pulse of 0.3-0.7 s from lifting a wheel, measured with
/// tools/src/bin/robustness.rs; the input is held from Hc to Hp, so a short Hc also smooths the moves).
pub const DEFAULT_HC: i32 = 4;

/// Default of `lateral_error_max` [m], chosen by measurement with tools/src/bin/robustness.rs: from
/// 1 to 2 m no S3 variant lifts a wheel where the uncontrolled truck does not and S3's lane
/// error at 15 s stays 0.6-0.8 m; 3 m lets the 3 s lane change lift a wheel (peak |LTR| 1.24),
/// 0.5 m leaves 2.7 m of lane error. 1.5 m is the middle of that range.
pub const DEFAULT_LATERAL_ERROR_MAX: f64 = 1.5;

/// Default of `ars_lqc_lateral_error_max` [m], chosen by measurement with tools/src/bin/robustness.rs
/// (sets S3, S3pulses, S3fast, S3speeds, S3mirror) together with the steady target
/// (`ars_lqc_steady_target`): from 1.5 to 2 m the lane change to the other side with the driver's
/// pulse against it no longer lifts a wheel (without the saturation the LQC lifts for 2.1 s there,
/// the uncontrolled truck not at all); 1.5 m lets a 0.7 s pulse at 65 km/h lift 0.67 s (the
/// uncontrolled truck 0.50 s) and leaves up to 3.8 m of lane error at 15 s, 2 m up to 2.9 m, 3 m
/// lifts the mirrored lane change again for 0.37 s.
pub const DEFAULT_ARS_LQC_LATERAL_ERROR_MAX: f64 = 2.0;

/// Default of `driver_forecast_tau` [s] (0 = eq. 44's hold).
pub const DEFAULT_DRIVER_FORECAST_TAU: f64 = 0.25;

/// The controller's inputs as the FMI variables hold them (the rows `inp!` below): the
/// controller's [`Measurements`](crate::controller::Measurements), one struct for both.
pub use crate::controller::Measurements as Inputs;

/// What every output of the controller depends on (`ModelStructure`): no input within a step
/// (the outputs change only in `fmi2DoStep`: the command and the estimates are computed from
/// the measurements at the step's start and published at its end; an input set afterwards acts
/// in the next step), and no known in Initialization Mode (the controller starts with a zero
/// command, zero estimates, solver status 0 and `active` false until initialized, whatever its
/// parameters and inputs).
fn output_dependencies() -> Dependencies {
    Dependencies::declared(vec![], vec![])
}

/// A parameter row: `par!(vr, name, {field path in the model}, unit, start, [min, max], description)`.
macro_rules! par {
    ($vr:literal, $name:literal, {$($f:tt)+}, $unit:expr, $start:expr, [$min:expr, $max:expr], $desc:literal) => {
        RealRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Parameter,
            unit: $unit,
            display_unit: None,
            start: $start,
            min: Some($min),
            max: Some($max),
            get: |m: &RolloverController| m.$($f)+,
            set: Some(|m: &mut RolloverController, v: f64| m.$($f)+ = v),
        }
    };
}

/// An input row: the physically possible range is declared, so the FMI layer refuses values
/// outside it (a 1e300 speed or roll rate is a broken signal, not a truck) and the observer and
/// the model scheduling never see them.
macro_rules! inp {
    ($vr:literal, $name:literal, {$($f:tt)+}, $unit:expr, $start:expr, [$min:expr, $max:expr], $desc:literal) => {
        RealRow {
            kind: RowKind::Input,
            ..par!($vr, $name, {$($f)+}, $unit, $start, [$min, $max], $desc)
        }
    };
}

/// An output row (no start, no bounds, no setter).
macro_rules! out {
    ($vr:literal, $name:literal, {$($f:tt)+}, $unit:expr, $desc:literal) => {
        RealRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Output(output_dependencies),
            unit: $unit,
            display_unit: None,
            start: 0.0,
            min: None,
            max: None,
            get: |m: &RolloverController| m.$($f)+,
            set: None,
        }
    };
}

/// A row of the shared truck ([`truck_params`]): name, unit, default, bounds and description
/// from its definition.
macro_rules! truck {
    ($vr:literal, $t:ident, {$($f:tt)+}) => {
        RealRow {
            vr: $vr,
            name: truck::$t.name,
            description: truck::$t.description,
            kind: RowKind::Parameter,
            unit: truck::$t.unit,
            display_unit: None,
            start: truck::$t.default,
            min: Some(truck::$t.min),
            max: Some(truck::$t.max),
            get: |m: &RolloverController| m.$($f)+,
            set: Some(|m: &mut RolloverController, v: f64| m.$($f)+ = v),
        }
    };
}

/// The Real variables, in value-reference order (the gaps are retired variables: the internal
/// model's inert k_tf, k_tr, mu, J_w, C_y, S_w and rho_air, value_references.csv).
#[rustfmt::skip]
pub static REALS: &[RealRow<RolloverController>] = &[
    inp!(0, "roll_rate_meas", {inputs.roll_rate}, Some("rad/s"), 0.0, [-10.0, 10.0], "Measured roll rate p (sensor output of the truck)"),
    inp!(1, "roll_angle_meas", {inputs.roll_angle}, Some("rad"), 0.0, [-1.5, 1.5], "Measured roll angle phi (phi > 0 moves the sprung CG to -y)"),
    inp!(2, "yaw_rate_meas", {inputs.yaw_rate}, Some("rad/s"), 0.0, [-10.0, 10.0], "Measured yaw rate r"),
    inp!(3, "lateral_acceleration_meas", {inputs.lat_acc}, Some("m/s2"), 0.0, [-100.0, 100.0], "Measured lateral acceleration a_y = v_y' + v_x r"),
    inp!(4, "Y_meas", {inputs.y_pos}, Some("m"), 0.0, [-1e6, 1e6], "Measured lateral position Y (ARS+DBC lane tracking)"),
    inp!(5, "heading_meas", {inputs.heading}, Some("rad"), 0.0, [-1e6, 1e6], "Measured heading psi (ARS+DBC lane tracking)"),
    inp!(6, "vx", {inputs.vx}, Some("m/s"), 55.0 * KMH, [0.0, 100.0], "Measured longitudinal speed: the linear models are scheduled on it"),
    inp!(7, "delta_f_driver", {inputs.delta_f_driver}, Some("rad"), 0.0, [-1.5, 1.5], "Driver front steer (ARS+DBC: measured disturbance)"),
    inp!(8, "Y_ref", {inputs.y_ref}, Some("m"), 0.0, [-1e6, 1e6], "Lateral position reference (ARS+DBC)"),
    out!(9, "delta_f_cmd", {outputs.delta_f}, Some("rad"), "Front road-wheel steer command (AFS; controller + DRC, limited)"),
    out!(10, "delta_r_cmd", {outputs.delta_r}, Some("rad"), "Rear road-wheel steer command (ARS+DBC)"),
    out!(11, "brake_torque_rl_cmd", {outputs.t_rl}, Some("N.m"), "Rear-left brake torque command (>= 0, ARS+DBC)"),
    out!(12, "brake_torque_rr_cmd", {outputs.t_rr}, Some("N.m"), "Rear-right brake torque command (>= 0, ARS+DBC)"),
    out!(13, "wind_force_est", {outputs.w_hat[0]}, Some("N"), "Disturbance-observer estimate of the lateral wind force F_w (> 0 pushes +y)"),
    out!(14, "bank_angle_est", {outputs.w_hat[1]}, Some("rad"), "Disturbance-observer estimate of the road bank angle theta"),
    out!(15, "bank_accel_est", {outputs.w_hat[2]}, Some("rad/s2"), "Estimate of P_b = theta'' (filtered second derivative of the bank estimate)"),
    out!(16, "LTR_est", {outputs.ltr_est}, None, "Estimated load transfer ratio (linear model, eq. 19 form, from the observer state)"),
    out!(17, "solve_time", {outputs.solve_time}, Some("s"), "Wall-clock time of the last MPC solve (0 when the MPC did not run)"),
    par!(18, "Ts", {settings.ts}, Some("s"), 0.05, [1e-3, 1.0], "Controller (LQC/MPC) sample time, zero-order hold (Table 2)"),
    par!(19, "qf_wind_gain", {settings.qf[0].0}, None, 1.1, [0.0, 10.0], "Q-filter pass-band gain for the wind compensation (eq. 43; MPC S1 value 1.1, eq. 49)"),
    par!(20, "qf_wind_tau", {settings.qf[0].1}, Some("s"), 0.02, [0.0, 10.0], "Q-filter time constant for the wind compensation (eq. 43)"),
    par!(21, "qf_bank_gain", {settings.qf[1].0}, None, 0.0, [0.0, 10.0], "Q-filter pass-band gain for the bank compensation (eq. 43; S1: 0)"),
    par!(22, "qf_bank_tau", {settings.qf[1].1}, Some("s"), 0.01, [0.0, 10.0], "Q-filter time constant for the bank compensation (eq. 43)"),
    par!(23, "qf_pb_gain", {settings.qf[2].0}, None, 0.0, [0.0, 10.0], "Q-filter pass-band gain for the P_b compensation (eq. 43; S1: 0)"),
    par!(24, "qf_pb_tau", {settings.qf[2].1}, Some("s"), 0.01, [0.0, 10.0], "Q-filter time constant for the P_b compensation (eq. 43)"),
    par!(25, "pb_filter_tau", {settings.pb_tau}, Some("s"), 0.05, [1e-3, 10.0], "Time constant of the double filter that forms P_b = theta'' from the bank estimate: s^2/(tau s + 1)^2"),
    par!(26, "mpc_weight_ltr", {settings.mpc_weight_ltr}, None, 4.5, [0.0, 1e6], "MPC output weight on LTR (S_q1, Table 2; LTR is dimensionless)"),
    par!(27, "mpc_weight_roll", {settings.mpc_weight_roll}, Some("1/rad2"), 2.5, [0.0, 1e6], "MPC output weight on the roll angle (S_q2, Table 2; per rad^2)"),
    par!(28, "mpc_weight_du", {settings.mpc_weight_du}, Some("1/rad2"), 0.1, [1e-9, 1e6], "MPC weight on the steer move per sample (S_r, Table 2; per rad^2)"),
    par!(29, "ltr_limit", {settings.ltr_limit}, None, 0.7, [0.01, 10.0], "Soft MPC constraint |LTR| <= ltr_limit (Table 2: 1; default 0.7, because a wheel lifts before |LTR| = 1: the rear inner wheel at |LTR| 0.82-0.92 in S3 and steady cornering)"),
    par!(30, "slack_weight_quadratic", {settings.slack_quadratic}, None, 1e4, [0.0, 1e12], "Quadratic weight of the LTR-constraint slack"),
    par!(31, "slack_weight_linear", {settings.slack_linear}, None, 1e3, [0.0, 1e12], "Linear weight of the LTR-constraint slack"),
    par!(32, "lqc_R", {settings.lqc_r}, Some("1/rad2"), 100.0, [1e-9, 1e6], "LQC input weight R_lq per rad^2 of steer (Table 2: 2; default 100: with 2 the LQ nearly inverts steer -> LTR, its fastest mode needs more than the 30 deg/s steer rate above 70 km/h and the truck lifts at a lower crosswind than without control)"),
    par!(33, "lqc_Q1", {settings.lqc_q1}, None, 10.0, [0.0, 1e6], "LQC weight Q_lq1 on LTR (Table 2; dimensionless LTR)"),
    par!(34, "lqc_Q2", {settings.lqc_q2}, Some("1/s2"), 5.0, [0.0, 1e6], "LQC weight Q_lq2 on the LTR integral (Table 2; per (LTR s)^2)"),
    par!(35, "front_steer_max", {settings.steer_max}, Some("rad"), 20.0 * DEG, [0.0, 1.0], "Front steer command limit |delta_f| (Table 2: 20 deg), applies to the total command (the truck's own actuator limit is TruckPlant's steer_max)"),
    par!(36, "front_steer_rate_max", {settings.steer_rate_max}, Some("rad/s"), 30.0 * DEG, [1e-3, 10.0], "Front steer command rate limit (default: TruckPlant's actuator rate limit steer_rate_max, 30 deg/s)"),
    par!(37, "rear_steer_max", {settings.rear_steer_max}, Some("rad"), 30.0 * DEG, [0.0, 1.0], "Rear steer command limit (Table 3: 30 deg)"),
    par!(38, "rear_steer_rate_max", {settings.rear_steer_rate_max}, Some("rad/s"), 20.0 * DEG, [1e-3, 10.0], "Rear steer command rate limit (Table 3: 20 deg/s)"),
    par!(39, "brake_torque_max", {settings.brake_max}, Some("N.m"), 1500.0, [0.0, 1e5], "Limit of the signed rear brake-torque differential T_rl - T_rr (Table 3: 1500 N.m)"),
    par!(40, "brake_torque_rate_max", {settings.brake_rate_max}, Some("N.m/s"), 1000.0, [1e-3, 1e7], "Rate limit of the brake-torque differential (Table 3: 1000 N.m/s)"),
    par!(41, "ars_weight_y", {settings.ars_weight_y}, Some("1/m2"), 0.01, [0.0, 1e6], "ARS+DBC MPC weight on the lateral error Y - Y_ref (Table 3 S_q11: 0.00221; default 0.01, so that the MPC keeps the lane while its LTR limit guards the lift)"),
    par!(42, "ars_weight_ltr", {settings.ars_weight_ltr}, None, 0.00951, [0.0, 1e6], "ARS+DBC MPC weight on LTR (Table 3 S_q22)"),
    par!(43, "ars_weight_du_steer", {settings.ars_weight_du_steer}, Some("1/rad2"), 0.1, [1e-12, 1e6], "ARS+DBC MPC weight on the rear-steer move (Table 3 S_r1)"),
    par!(44, "ars_weight_du_brake", {settings.ars_weight_du_brake}, Some("1/(N2.m2)"), 0.1, [1e-12, 1e6], "ARS+DBC MPC weight on the brake-differential move, per (kN.m)^2 (Table 3 S_r2)"),
    par!(45, "ars_lqc_weight_y", {settings.ars_lqc_weight_y}, Some("1/m2"), 0.00521, [0.0, 1e6], "ARS+DBC LQC weight on the lateral error Y - Y_ref (Table 3 LQC S_q11)"),
    par!(46, "ars_lqc_weight_ltr", {settings.ars_lqc_weight_ltr}, None, 5.0, [0.0, 1e6], "ARS+DBC LQC weight on LTR (Table 3 LQC S_q22: 0.01505; default 5: with Table 3's weight the LQ servo tracks the lane change exactly and lifts a wheel where the uncontrolled truck does not)"),
    par!(47, "ars_lqc_r_steer", {settings.ars_lqc_r_steer}, Some("1/rad2"), 5.0, [1e-12, 1e6], "ARS+DBC LQC weight on the rear steer (Table 3 LQC S_r1)"),
    par!(48, "ars_lqc_r_brake", {settings.ars_lqc_r_brake}, Some("1/(N2.m2)"), 5.0, [1e-12, 1e6], "ARS+DBC LQC weight on the brake differential, per (kN.m)^2 (Table 3 LQC S_r2)"),
    par!(49, "ars_lqc_weight_int", {settings.ars_lqc_weight_int}, Some("1/(m2.s2)"), 0.001, [1e-12, 1e6], "ARS+DBC LQC weight on the integral of Y - Y_ref (our choice; the paper gives none)"),
    par!(50, "obs_pole_re_1", {settings.poles[0].0}, Some("1/s"), -18.0, [-1e4, -1e-3], "Observer pole pair 1, real part (Table 1: -18)"),
    par!(51, "obs_pole_im_1", {settings.poles[0].1}, Some("1/s"), 6.0, [0.0, 1e4], "Observer pole pair 1, imaginary part (Table 1: +-6)"),
    par!(52, "obs_pole_re_2", {settings.poles[1].0}, Some("1/s"), -15.0, [-1e4, -1e-3], "Observer pole pair 2, real part (Table 1: -15)"),
    par!(53, "obs_pole_im_2", {settings.poles[1].1}, Some("1/s"), 5.0, [0.0, 1e4], "Observer pole pair 2, imaginary part (Table 1: +-5)"),
    par!(54, "obs_pole_re_3", {settings.poles[2].0}, Some("1/s"), -13.0, [-1e4, -1e-3], "Observer pole pair 3, real part (Table 1: -13)"),
    par!(55, "obs_pole_im_3", {settings.poles[2].1}, Some("1/s"), 4.0, [0.0, 1e4], "Observer pole pair 3, imaginary part (Table 1: -4, its conjugate +4 completed)"),
    par!(56, "obs_pole_bias", {settings.obs_pole_bias}, Some("1/s"), -10.0, [-1e4, -1e-3], "Observer pole of the roll-rate sensor bias state (extra, real; used when obs_roll_rate_bias is true)"),
    par!(57, "vx_tolerance", {settings.vx_tolerance}, Some("m/s"), 0.5, [1e-6, 100.0], "Gain scheduling: the models are rebuilt when |vx - vx_design| exceeds this"),
    par!(58, "vx_min", {settings.vx_min}, Some("m/s"), 2.0, [0.1, 100.0], "Lowest speed the linear models are built for (vx below it is clamped)"),
    truck!(59, M_S, {settings.vehicle.m_s}),
    truck!(60, M_UF, {settings.vehicle.m_uf}),
    truck!(61, M_UR, {settings.vehicle.m_ur}),
    truck!(62, I_XX, {settings.vehicle.i_xx}),
    truck!(63, I_XZ, {settings.vehicle.i_xz}),
    truck!(64, I_ZZ, {settings.vehicle.i_zz}),
    truck!(65, H, {settings.vehicle.h}),
    truck!(66, R, {settings.vehicle.r}),
    truck!(67, H_U, {settings.vehicle.h_u}),
    truck!(68, L_F, {settings.vehicle.l_f}),
    truck!(69, L_R, {settings.vehicle.l_r}),
    truck!(70, T_W, {settings.vehicle.t_w}),
    truck!(71, C_F, {settings.vehicle.c_f}),
    truck!(72, C_R, {settings.vehicle.c_r}),
    truck!(73, K_F, {settings.vehicle.k_f}),
    truck!(74, K_R, {settings.vehicle.k_r}),
    truck!(75, B_F, {settings.vehicle.b_f}),
    truck!(76, B_R, {settings.vehicle.b_r}),
    truck!(80, R_W, {settings.vehicle.r_w}),
    truck!(85, L_W, {settings.vehicle.l_w}),
    truck!(86, H_W, {settings.vehicle.h_w}),
    par!(87, "obs_bank_rate_tau", {settings.obs_bank_rate_tau}, Some("s"), 0.1, [0.0, 1e4], "obs_model 1: time constant 1/omega_b of the bank-rate model theta_d'' = -omega_b^2 theta_d - 2 omega_b theta_d' (theta_d = theta'; critically damped second-order Gauss-Markov; 0: theta''' = 0)"),
    par!(88, "obs_pole_bank_rate", {settings.obs_pole_bank_rate}, Some("1/s"), -1.0, [-1e4, -1e-3], "obs_model 1: observer pole of the bank-rate state theta' (extra, real)"),
    par!(89, "obs_pole_bank_accel", {settings.obs_pole_bank_accel}, Some("1/s"), -8.0, [-1e4, -1e-3], "obs_model 1: observer pole of the bank-acceleration state theta'' = P_b (extra, real)"),
    par!(90, "driver_forecast_tau", {settings.driver_forecast_tau}, Some("s"), DEFAULT_DRIVER_FORECAST_TAU, [0.0, 100.0], "MPC: the measured driver front steer is forecast over the horizon as decaying with this time constant (delta(t + s) = delta(t) exp(-s / tau)); 0 holds it constant over the horizon (paper eq. 44)"),
    par!(91, "kf_q_beta", {settings.kalman.q_beta}, Some("rad2/s"), 1e-4, [0.0, 1e6], "Kalman observer: process-noise intensity on the side-slip row (lateral-force model error)"),
    par!(92, "kf_q_yaw", {settings.kalman.q_yaw}, Some("rad2/s3"), 1e-3, [0.0, 1e6], "Kalman observer: process-noise intensity on the yaw-rate row (yaw-moment model error)"),
    par!(93, "kf_q_roll", {settings.kalman.q_roll}, Some("rad2/s3"), 1e-3, [0.0, 1e6], "Kalman observer: process-noise intensity on the absolute roll-rate row (roll-moment model error)"),
    RealRow {
        vr: 94,
        name: "kf_q_wind",
        description: "Kalman observer: intensity of the wind-force random walk (1e9 N^2/s: 32 kN of change per second)",
        kind: RowKind::Parameter,
        unit: Some("N2/s"),
        display_unit: None,
        start: 1e9,
        min: Some(0.0),
        max: Some(1e15),
        get: |m| m.settings.kf_q_wind,
        // the Kalman design takes the wind in kN (observer::FW_SCALE)
        set: Some(|m, v| {
            m.settings.kf_q_wind = v;
            m.settings.kalman.q_wind = v / (FW_SCALE * FW_SCALE);
        }),
    },
    par!(95, "kf_q_bank", {settings.kalman.q_bank}, Some("rad2/s5"), 1.0, [0.0, 1e9], "Kalman observer: intensity of the white noise driving the bank acceleration theta''"),
    par!(96, "kf_sigma_roll_rate", {settings.kalman.sigma[0]}, Some("rad/s"), 0.1 * DEG, [1e-9, 10.0], "Kalman observer: standard deviation of the roll-rate sensor per communication step"),
    par!(97, "kf_sigma_roll_angle", {settings.kalman.sigma[1]}, Some("rad"), 0.1 * DEG, [1e-9, 10.0], "Kalman observer: standard deviation of the roll-angle sensor per communication step"),
    par!(98, "kf_sigma_yaw_rate", {settings.kalman.sigma[2]}, Some("rad/s"), 0.1 * DEG, [1e-9, 10.0], "Kalman observer: standard deviation of the yaw-rate sensor per communication step"),
    par!(99, "kf_sigma_lat_acc", {settings.kalman.sigma[3]}, Some("m/s2"), 0.1, [1e-9, 100.0], "Kalman observer: standard deviation of the lateral-acceleration sensor per communication step"),
    par!(100, "kf_q_gyro_bias", {settings.kalman.q_gyro_bias}, Some("rad2/s3"), 1e-6, [0.0, 1.0], "Kalman observer: intensity of the random walk of the roll-rate gyro's bias (obs_roll_rate_bias): 1e-6 lets a 0.1 deg/s bias be learnt within seconds"),
    par!(101, "activation_speed_on", {settings.monitor_settings.v_on}, Some("m/s"), 8.0, [0.0, 100.0], "The controller acts above this speed (hysteresis with activation_speed_off); below, its command fades to zero and the observer restarts when the truck is fast again"),
    par!(102, "activation_speed_off", {settings.monitor_settings.v_off}, Some("m/s"), 6.0, [0.0, 100.0], "The controller stops acting below this speed (< activation_speed_on)"),
    par!(103, "activation_fade_time", {settings.monitor_settings.fade_time}, Some("s"), 0.5, [1e-3, 100.0], "Time for the command to fade in or out at activation and after a fall-back"),
    par!(104, "fault_recovery_time", {settings.monitor_settings.recovery_time}, Some("s"), 2.0, [0.0, 1e4], "After a sensor fault the command stays at zero until every sensor has been plausible this long"),
    par!(105, "lateral_error_max", {settings.lateral_error_max}, Some("m"), DEFAULT_LATERAL_ERROR_MAX, [1e-3, 1e6], "ARS+DBC MPC: the lateral error Y - Y_ref it acts on is saturated at +-this (a reference governor: a reference far ahead asks for no harsher manoeuvre than one this far, which leaves LTR margin for the driver's steer); 1e6 turns it off (the paper)"),
    par!(106, "ars_lqc_lateral_error_max", {settings.ars_lqc_lateral_error_max}, Some("m"), DEFAULT_ARS_LQC_LATERAL_ERROR_MAX, [1e-3, 1e6], "ARS+DBC LQC: the lateral error Y - Y_ref it acts on and integrates is saturated at +-this (a reference governor, as lateral_error_max for the MPC: after a driver's steer has pushed the truck far off the lane it steers back no harder than from this far, instead of turning at its LTR limit); 1e6 turns it off (the paper)"),
];

/// An integer parameter whose setter converts into the settings' type (the declared bounds are
/// checked before it is called, so the conversion cannot fail on a value the FMI layer accepts).
macro_rules! int_par {
    ($vr:literal, $name:literal, $start:expr, [$min:expr, $max:expr], $get:expr, $set:expr, $desc:literal) => {
        IntegerRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Parameter,
            start: $start,
            min: Some($min),
            max: Some($max),
            get: $get,
            set: Some($set),
        }
    };
}

macro_rules! int_out {
    ($vr:literal, $name:literal, {$($f:tt)+}, $desc:literal) => {
        IntegerRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Output(output_dependencies),
            start: 0,
            min: None,
            max: None,
            get: |m: &RolloverController| m.$($f)+,
            set: None,
        }
    };
}

fn horizon(v: i32) -> Result<usize, String> {
    usize::try_from(v).map_err(|_| format!("a horizon of {v} samples"))
}

/// The Integer variables, in value-reference order.
#[rustfmt::skip]
pub static INTEGERS: &[IntegerRow<RolloverController>] = &[
    int_par!(1000, "controller", 2, [0, 2],
        |m| match m.settings.controller { ControllerKind::Off => 0, ControllerKind::Lqc => 1, ControllerKind::Mpc => 2 },
        |m, v| {
            m.settings.controller = match v {
                0 => ControllerKind::Off,
                1 => ControllerKind::Lqc,
                2 => ControllerKind::Mpc,
                c => return Err(format!("controller = {c}: use 0 (off), 1 (LQC) or 2 (MPC)")),
            };
            Ok(())
        },
        "Controller: 0 off (zero command), 1 LQC (eqs. 31-38), 2 MPC (eqs. 39-42)"),
    int_par!(1001, "actuation", 1, [1, 2],
        |m| match m.settings.actuation { Actuation::Afs => 1, Actuation::ArsDbc => 2 },
        |m, v| {
            m.settings.actuation = match v {
                1 => Actuation::Afs,
                2 => Actuation::ArsDbc,
                a => return Err(format!("actuation = {a}: use 1 (AFS) or 2 (ARS_DBC)")),
            };
            Ok(())
        },
        "Actuators: 1 AFS (front steer), 2 ARS_DBC (rear steer + rear differential braking)"),
    int_par!(1002, "mpc_disturbance", 1, [0, 1],
        |m| i32::from(m.settings.mpc_offset_free),
        |m, v| {
            m.settings.mpc_offset_free = match v {
                0 => false,
                1 => true,
                d => return Err(format!("mpc_disturbance = {d}: use 0 (paper form) or 1 (offset-free)")),
            };
            Ok(())
        },
        "MPC disturbance treatment: 0 paper form (w = 0 in the prediction + additive DRC, eq. 40), 1 offset-free (estimate in the prediction, no additive DRC)"),
    int_par!(1003, "Hp", 20, [1, 200],
        |m| m.settings.hp as i32,
        |m, v| { m.settings.hp = horizon(v)?; Ok(()) },
        "MPC prediction horizon in samples (Table 2)"),
    int_par!(1004, "Hc", DEFAULT_HC, [1, 200],
        |m| m.settings.hc as i32,
        |m, v| { m.settings.hc = horizon(v)?; Ok(()) },
        "MPC control horizon in samples, Hc <= Hp (Table 2)"),
    int_out!(1005, "solver_status", {outputs.solver_status},
        "MPC status of the last sample: 0 ok/not run, 1 solved, 2 almost solved, -1 failed (fallback used)"),
    int_out!(1006, "solver_iterations", {outputs.solver_iterations},
        "Interior-point iterations of the last MPC solve (0: certified without a Clarabel call, see mpc_certified_shortcuts)"),
    int_par!(1007, "obs_model", DEFAULT_OBS_MODEL, [0, 2],
        |m| m.settings.obs_model,
        |m, v| { m.settings.obs_model = v; Ok(()) },
        "Observer internal model and the sensors it assumes: 0 the paper's (roll relative to the road, constant wind and bank, P_b from the filtered second derivative of the bank estimate; road-relative roll rate and kinematic lateral acceleration), 1 the body's absolute roll with the bank rate and acceleration as states, for road-relative roll-rate and kinematic lateral-acceleration sensors, 2 (default) the same model for a truck's sensors: a body gyro (absolute roll rate), a lateral accelerometer (specific force, gravity's component on the rolled body included) and the suspension roll angle relative to the axles"),
    int_par!(1008, "obs_gain", DEFAULT_OBS_GAIN, [0, 1],
        |m| i32::from(m.settings.obs_kalman),
        |m, v| { m.settings.obs_kalman = v == 1; Ok(()) },
        "Observer gain of obs_model 1 and 2: 0 pole placement (Table 1's poles and obs_pole_bank_*), 1 steady-state Kalman gain from the noise intensities kf_* (obs_model 0 always uses its pole placement)"),
    int_out!(1009, "sensor_fault", {outputs.sensor_fault},
        "Faults latched by the safety monitor, a bitmask: 1 roll rate, 2 roll angle, 4 yaw rate, 8 lateral acceleration, 16 speed, 32 no response to steering (not a sensor); a cross-check that compares two sensors sets both bits; 0 = none"),
];

macro_rules! bool_par {
    ($vr:literal, $name:literal, {$($f:tt)+}, $start:expr, $desc:literal) => {
        BooleanRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Parameter,
            start: $start,
            get: |m: &RolloverController| m.$($f)+,
            set: Some(|m: &mut RolloverController, v: bool| m.$($f)+ = v),
        }
    };
}

/// The Boolean variables, in value-reference order.
#[rustfmt::skip]
pub static BOOLEANS: &[BooleanRow<RolloverController>] = &[
    bool_par!(2000, "drc", {settings.drc}, true,
        "Disturbance-rejection compensation (eqs. 38/40) on: adds the Q-filtered DC-inverse of the disturbance estimate to the command (not used by the offset-free MPC)"),
    bool_par!(2001, "obs_roll_rate_bias", {settings.obs_roll_rate_bias}, DEFAULT_OBS_ROLL_RATE_BIAS,
        "Observer also estimates the roll-rate sensor's bias (one more state: pole obs_pole_bias with pole placement, a random walk of intensity kf_q_gyro_bias with the Kalman gain); default on: a gyro's bias (the paper's 0.1 deg/s noise mean) otherwise reads as bank; off for the paper's 6-state observer"),
    bool_par!(2002, "monitor", {settings.monitor}, true,
        "Safety monitor on (src/monitor): the controller acts only above activation_speed_on, and a detected sensor fault (range, rate, exact zero, stuck, noise, cross-checks, observer innovations) or a truck that does not respond to steering fades the command to zero (the uncontrolled behaviour) until the sensors are plausible again"),
    BooleanRow {
        vr: 2003,
        name: "active",
        description: "The controller may act: the speed is above the activation threshold and no fault is latched (its command may still be fading in)",
        kind: RowKind::Output(output_dependencies),
        start: false,
        get: |m| m.outputs.active,
        set: None,
    },    bool_par!(2004, "ars_lqc_steady_target", {settings.ars_lqc_steady_target}, true,
        "ARS+DBC LQC regulates towards the steady state that holds the lane under the estimated (slowly filtered) crosswind and bank, with its steady input as feedforward (a target calculation), instead of towards zero; off: the paper's regulation to zero, the integral action alone holds the lane"),
    bool_par!(2005, "mpc_slack_per_point", {settings.mpc_slack_per_point}, true,
        "MPC: one slack of the soft LTR limit per horizon point; off: one slack shared by the whole horizon (paper eq. 42), which an unavoidable violation at the first points leaves inert for the later ones"),
    bool_par!(2006, "mpc_certified_shortcuts", {settings.mpc_certified_shortcuts}, true,
        "MPC: where the unconstrained optimum, or the last sample's active constraints repaired by a few single-row changes, passes the QP's optimality (KKT) check, use that exact optimum without calling Clarabel (solver_iterations then reads 0); off: Clarabel solves every sample"),
];

/// The whole table.
pub static ROWS: Rows<RolloverController> = Rows {
    reals: REALS,
    integers: INTEGERS,
    booleans: BOOLEANS,
};

/// A controller with every start value of the table: the FMU's fresh instance.
pub fn with_starts() -> RolloverController {
    let mut m = RolloverController::blank();
    // The integer starts are within their bounds (the table's test), so this cannot fail.
    if let Err(e) = ROWS.apply_starts(&mut m) {
        debug_assert!(false, "{e}");
    }
    m
}

/// The default settings: the table's start values.
pub fn default_settings() -> Settings {
    with_starts().settings
}

/// The value reference of a variable by name.
pub fn value_reference(name: &str) -> Option<u32> {
    ROWS.value_reference(name)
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

/// The complete model description of RolloverController.
pub fn model_description() -> ModelDescription {
    let mut variables = ROWS.variables();
    for v in &mut variables {
        if let VarType::Real {
            unit, display_unit, ..
        } = &mut v.var_type
        {
            *display_unit = display_of(*unit);
        }
    }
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
    fn the_table_is_consistent() {
        assert_eq!(ROWS.apply_starts(&mut RolloverController::blank()), Ok(()));
        let errors = ROWS.check(&mut with_starts());
        assert!(errors.is_empty(), "{}", errors.join("\n"));
        let md = model_description();
        for v in &md.variables {
            if let VarType::Real { unit: Some(u), .. } = v.var_type {
                assert!(
                    md.units.iter().any(|x| x.name == u),
                    "unit {u} of {}",
                    v.name
                );
            }
        }
        assert!(model_description::validate(&md).is_ok());
    }

    #[test]
    fn the_default_settings_are_valid_and_shared_with_the_truck() {
        let s = default_settings();
        assert!(s.validate().is_ok());
        assert_eq!(s.vehicle, crate::vehicle::Vehicle::default_truck());
        assert_eq!(s.kalman.q_wind * FW_SCALE * FW_SCALE, s.kf_q_wind);
        for t in truck::ALL {
            if let Some(vr) = value_reference(t.name) {
                let r = ROWS.real(vr).map(|r| (r.start, r.min, r.max, r.unit));
                assert_eq!(
                    r,
                    Some((t.default, Some(t.min), Some(t.max), t.unit)),
                    "{}",
                    t.name
                );
            }
        }
    }
}
