//! The FMI variable table of TruckPlant, declared once: one row per variable with its value
//! reference, name, description, unit, bounds and accessors into [`TruckPlant`]; the XML, the GUID,
//! the FMI layer's checks and the get/set dispatch all come from it ([`ROWS`]). The start values
//! of the parameters are [`Params::DEFAULT`]'s, the vehicle and aero rows take name, unit, bounds
//! and description from the shared truck ([`truck_params`]).
//!
//! Value references are the rows' own (Reals 1.., Integers 1001.., Booleans 2001..), stable by
//! declaration and checked against the committed list `value_references.csv`
//! (tests/value_references.rs): a new variable takes the next free number of its type.
//! Names follow the README's interface contract.

use crate::params::{Params, DEG};
use crate::structure::Init;
use crate::TruckPlant;
use model_description::rows::{BooleanRow, IntegerRow, RealRow, RowKind, Rows};
use model_description::{DefaultExperiment, Dependencies, DisplayUnit, ModelDescription, Unit};
use truck_params as truck;

const D: Params = Params::DEFAULT;

/// `par!(vr, name, field of Params, min, max, unit, display unit, description)`.
macro_rules! par {
    ($vr:literal, $name:literal, $f:ident, $min:expr, $max:expr, $unit:expr, $disp:expr, $desc:literal) => {
        RealRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Parameter,
            unit: $unit,
            display_unit: $disp,
            start: D.$f,
            min: Some($min),
            max: Some($max),
            get: |m: &TruckPlant| m.p.$f,
            set: Some(|m: &mut TruckPlant, v: f64| m.p.$f = v),
        }
    };
}

/// A row of the shared truck ([`truck_params`]): its name, unit, bounds, description and the
/// default of [`Params::DEFAULT`] (which takes it from the same definition).
macro_rules! truck {
    ($vr:literal, $t:ident, $f:ident) => {
        RealRow {
            vr: $vr,
            name: truck::$t.name,
            description: truck::$t.description,
            kind: RowKind::Parameter,
            unit: truck::$t.unit,
            display_unit: None,
            start: D.$f,
            min: Some(truck::$t.min),
            max: Some(truck::$t.max),
            get: |m: &TruckPlant| m.p.$f,
            set: Some(|m: &mut TruckPlant, v: f64| m.p.$f = v),
        }
    };
}

/// `inp!(vr, name, field of Inputs, min, max, unit, display unit, description)`; start 0.
macro_rules! inp {
    ($vr:literal, $name:literal, $f:ident, $min:expr, $max:expr, $unit:expr, $disp:expr, $desc:literal) => {
        RealRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Input,
            unit: $unit,
            display_unit: $disp,
            start: 0.0,
            min: $min,
            max: $max,
            get: |m: &TruckPlant| m.u.$f,
            set: Some(|m: &mut TruckPlant, v: f64| m.u.$f = v),
        }
    };
}

/// `out!(vr, name, field of Outputs, its Initialization-Mode dependencies, unit, display unit,
/// description)`: an output depends on no input within a step ([`crate::structure`]).
macro_rules! out {
    ($vr:literal, $name:literal, $($f:tt).+, $init:ident, $unit:expr, $disp:expr, $desc:literal) => {
        RealRow {
            vr: $vr,
            name: $name,
            description: $desc,
            kind: RowKind::Output(|| dependencies(Init::$init)),
            unit: $unit,
            display_unit: $disp,
            start: 0.0,
            min: None,
            max: None,
            get: |m: &TruckPlant| m.y.$($f).+,
            set: None,
        }
    };
}

const RAD: Option<&str> = Some("rad");
const DEGD: Option<&str> = Some("deg");
const RADS: Option<&str> = Some("rad/s");
const DEGS: Option<&str> = Some("deg/s");
const M: Option<&str> = Some("m");
const MS: Option<&str> = Some("m/s");
const MS2: Option<&str> = Some("m/s2");
const N: Option<&str> = Some("N");
const NM: Option<&str> = Some("N.m");
const S: Option<&str> = Some("s");
const HZ: Option<&str> = Some("Hz");
const NONE: Option<&str> = None;
const BIG: f64 = 1e12;

/// The Real variables, in value-reference order.
pub static REALS: &[RealRow<TruckPlant>] = &[
    // ---------------- inputs ----------------
    inp!(1, "delta_f", delta_f, Some(-std::f64::consts::FRAC_PI_2), Some(std::f64::consts::FRAC_PI_2), RAD, DEGD,
        "Front road-wheel steer command (added to the built-in driver profile, then limited by the actuator)"),
    inp!(2, "delta_r", delta_r, Some(-std::f64::consts::FRAC_PI_2), Some(std::f64::consts::FRAC_PI_2), RAD, DEGD,
        "Rear road-wheel steer command (limited by the actuator)"),
    inp!(3, "brake_torque_rl", brake_torque_rl, Some(0.0), Some(1e6), NM, NONE,
        "Brake torque on the rear-left wheel (>= 0)"),
    inp!(4, "brake_torque_rr", brake_torque_rr, Some(0.0), Some(1e6), NM, NONE,
        "Brake torque on the rear-right wheel (>= 0)"),
    inp!(5, "wind_speed", wind_speed, Some(-200.0), Some(200.0), MS, NONE,
        "Lateral wind speed v_w, body-fixed, > 0 blows towards +y (left); added to the built-in wind profile"),
    inp!(6, "road_bank", road_bank, Some(-0.5), Some(0.5), RAD, DEGD,
        "Road bank angle theta under the front axle, > 0 gives gravity a +y component; added to the built-in bank profile (held per step: its P_b = theta'' is taken as 0); the rear axle meets it a wheelbase later (road_axle_delay)"),
    // ---------------- outputs (true values) ----------------
    out!(7, "LTR", ltr, Loads, NONE, NONE,
        "Load transfer ratio (sum Fz_right - sum Fz_left)/(sum Fz), eq. 15, from unclamped loads (may pass +-1)"),
    out!(8, "roll_angle", roll_angle, Constant, RAD, DEGD, "Sprung-mass roll angle phi relative to the road under the body (bank interpolated between the axles at the CG; > 0: CG moves to -y)"),
    out!(9, "roll_rate", roll_rate, Constant, RADS, DEGS, "Roll rate d(phi)/dt"),
    out!(10, "yaw_rate", yaw_rate, Constant, RADS, DEGS, "Yaw rate r"),
    out!(11, "heading", heading, Constant, RAD, DEGD, "Heading psi (integral of the yaw rate, not wrapped)"),
    out!(12, "lateral_velocity", lateral_velocity, Constant, MS, NONE, "Body-frame lateral velocity v_y at the CG"),
    out!(13, "lateral_acceleration", lateral_acceleration, Loads, MS2, NONE,
        "Lateral acceleration a_y = dv_y/dt + r v_x at the CG (kinematic, without gravity)"),
    out!(14, "X", x_pos, Constant, M, NONE, "Global position X (initial heading along X)"),
    out!(15, "Y", y_pos, Constant, M, NONE, "Global position Y (left of the initial heading)"),
    out!(16, "longitudinal_velocity", longitudinal_velocity, Speed, MS, NONE, "Body-frame longitudinal velocity v_x"),
    out!(17, "Fz_fl", fz.0, Loads, N, NONE, "Vertical load front-left (unclamped; < 0 means lifted)"),
    out!(18, "Fz_fr", fz.1, Loads, N, NONE, "Vertical load front-right (unclamped; < 0 means lifted)"),
    out!(19, "Fz_rl", fz.2, Loads, N, NONE, "Vertical load rear-left (unclamped; < 0 means lifted)"),
    out!(20, "Fz_rr", fz.3, Loads, N, NONE, "Vertical load rear-right (unclamped; < 0 means lifted)"),
    out!(21, "wind_force", wind_force, WindForce, N, NONE, "True crosswind side force F_w (> 0 pushes +y)"),
    out!(22, "bank_angle", bank_angle, BankFront, RAD, DEGD, "True road bank angle under the FRONT axle, theta_f (input plus profile); the rear axle's is bank_angle_rear, the body's (l_r theta_f + l_f theta_r)/L"),
    out!(23, "bank_accel", bank_accel, BankAccel, Some("rad/s2"), Some("deg/s2"), "Road bank angular acceleration under the front axle P_b = theta_f'' (eq. 6; of the built-in profile)"),
    out!(24, "delta_f_driver", delta_f_driver, Driver, RAD, DEGD, "Built-in driver front-steer profile (added to delta_f)"),
    out!(25, "delta_f_actual", delta_f_actual, Constant, RAD, DEGD, "Front road-wheel steer after the actuator limits"),
    out!(26, "delta_r_actual", delta_r_actual, Constant, RAD, DEGD, "Rear road-wheel steer after the actuator limits"),
    out!(27, "wind_speed_total", wind_speed_total, WindSpeed, MS, NONE, "Total lateral wind speed (input plus profile)"),
    out!(28, "drive_torque", drive_torque, Drive, NM, NONE, "Speed-hold drive torque on the rear axle (total)"),
    // ---------------- outputs (sensors) ----------------
    out!(29, "roll_rate_meas", roll_rate_meas, BodyBankRollRateNoise, RADS, DEGS,
        "Body gyro roll rate: the sprung body's absolute (inertial) roll rate p - theta' (theta' the bank rate under the body), plus band-limited white noise; the road-relative p is roll_rate_rel_meas"),
    out!(30, "roll_angle_meas", roll_angle_meas, BodyBankRollAngleNoise, RAD, DEGD,
        "Suspension height sensors: roll of the body relative to the axles (phi on rigid axles), plus band-limited white noise"),
    out!(31, "yaw_rate_meas", yaw_rate_meas, YawRateNoise, RADS, DEGS,
        "Body gyro yaw rate: angular velocity along the rolled body's z axis, r cos(phi), plus noise (optional)"),
    out!(32, "lateral_acceleration_meas", lateral_acceleration_meas, LoadsLateralNoise, MS2, NONE,
        "Accelerometer on the roll axis: specific force along the body's lateral axis, (a_y - g sin theta) cos phi + g cos theta sin phi ~ a_y + g (phi - theta), plus noise (optional); the kinematic a_y is lateral_acceleration_kin_meas"),
    // ---------------- vehicle parameters ----------------
    truck!(33, M_S, m_s),
    truck!(34, M_UF, m_uf),
    truck!(35, M_UR, m_ur),
    truck!(36, I_XX, i_xx),
    truck!(37, I_XZ, i_xz),
    truck!(38, I_ZZ, i_zz),
    truck!(39, H, h),
    truck!(40, R, r),
    truck!(41, H_U, h_u),
    truck!(42, L_F, l_f),
    truck!(43, L_R, l_r),
    truck!(44, T_W, t_w),
    truck!(45, C_F, c_f),
    truck!(46, C_R, c_r),
    truck!(47, K_F, k_f),
    truck!(48, K_R, k_r),
    truck!(49, B_F, b_f),
    truck!(50, B_R, b_r),
    truck!(51, K_TF, k_tf),
    truck!(52, K_TR, k_tr),
    truck!(53, MU, mu),
    truck!(54, R_W, r_w),
    truck!(55, J_W, j_w),
    par!(56, "Cx_norm", cx_norm, 0.5, 100.0, NONE, NONE, "Longitudinal slip stiffness per unit load, C_x/F_z (assumption: 10)"),
    par!(57, "f_roll", f_roll, 0.0, 0.1, NONE, NONE, "Rolling-resistance coefficient (assumption: 0.006)"),
    // ---------------- aerodynamics ----------------
    truck!(58, C_Y, c_y),
    truck!(59, S_W, s_w),
    truck!(60, RHO_AIR, rho_air),
    truck!(61, L_W, l_w),
    truck!(62, H_W, h_w),
    par!(63, "wind_beta_sat", wind_beta_sat, 0.01, std::f64::consts::FRAC_PI_2, RAD, DEGD,
        "Attack angle from which the side-force coefficient is flat (assumption: 60 deg)"),
    // ---------------- longitudinal ----------------
    par!(64, "vx0", vx0, 1.0, 60.0, MS, Some("km/h"), "Initial and held longitudinal speed (paper: 55 km/h)"),
    par!(65, "speed_kp", speed_kp, 0.0, 1e7, Some("N.m.s/m"), NONE, "Speed-hold proportional gain (rear-axle torque per m/s)"),
    par!(66, "speed_ki", speed_ki, 0.0, 1e7, Some("N.m/m"), NONE, "Speed-hold integral gain (rear-axle torque per m)"),
    par!(67, "drive_torque_max", drive_torque_max, 0.0, 1e6, NM, NONE, "Speed-hold drive torque magnitude limit (rear axle)"),
    // ---------------- actuators ----------------
    par!(68, "steer_max", steer_max, 0.0, std::f64::consts::FRAC_PI_2, RAD, DEGD, "Steer angle limit, front and rear"),
    par!(69, "steer_rate_max", steer_rate_max, 1e-3, 100.0, RADS, DEGS, "Steer rate limit, front and rear"),
    par!(70, "steer_tau", steer_tau, 1e-3, 0.5, S, NONE, "Steer servo time constant (assumption: 0.01 s)"),
    par!(71, "internal_step", internal_step, 1e-5, 0.002, S, NONE, "RK4 internal integration step (at most 2 ms; the wheel-spin mode is stiff)"),
    // ---------------- wind profile ----------------
    par!(72, "wind_t0", wind_t0, -BIG, BIG, S, NONE, "Wind profile: step time / sine start time"),
    par!(73, "wind_v0", wind_v0, -200.0, 200.0, MS, Some("km/h"), "Wind profile: step value or sine mean (S1 220 km/h, S2 165 km/h)"),
    par!(74, "wind_amp", wind_amp, 0.0, 200.0, MS, Some("km/h"), "Wind profile: sine amplitude (S2: 55 km/h chosen)"),
    par!(75, "wind_freq", wind_freq, 0.0, 100.0, HZ, NONE, "Wind profile: sine frequency (S2: 0.25 Hz)"),
    // ---------------- bank profile ----------------
    par!(76, "bank_t0", bank_t0, -BIG, BIG, S, NONE, "Bank profile: start time"),
    par!(77, "bank_mean", bank_mean, -0.5, 0.5, RAD, DEGD, "Bank profile: step value, random mean (S2: 2 deg) or sine amplitude"),
    par!(78, "bank_std", bank_std, 0.0, 0.5, RAD, DEGD, "Bank profile: random standard deviation (S2: sqrt(2) deg)"),
    par!(79, "bank_rate", bank_rate, 0.01, 100.0, HZ, NONE, "Bank profile: rate of new random values (S2: 2 Hz) or sine frequency"),
    par!(80, "bank_rise", bank_rise, 0.01, 100.0, S, NONE, "Bank profile: rise time of the smooth (quintic) step (assumption: 1 s)"),
    // ---------------- driver profile ----------------
    par!(81, "driver_t0", driver_t0, -BIG, BIG, S, NONE, "Driver profile: time of the steer pulse peak (S3: 2 s)"),
    par!(82, "driver_peak", driver_peak, -std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2, RAD, DEGD,
        "Driver profile: peak front road-wheel steer (S3: 10 deg)"),
    par!(83, "driver_duration", driver_duration, 0.01, 100.0, S, NONE, "Driver profile: total pulse duration (assumption: 0.5 s)"),
    // ---------------- sensors ----------------
    par!(84, "noise_power_roll_rate", noise_power_roll_rate, 0.0, 1.0, Some("rad2/s"), NONE,
        "Roll-rate noise power (PSD; variance = power/sample time); default: paper's 3.5e-5 (deg/s)^2 s in SI"),
    par!(85, "noise_power_roll_angle", noise_power_roll_angle, 0.0, 1.0, Some("rad2.s"), NONE,
        "Roll-angle noise power (PSD); default: paper's 3.5e-5 deg^2 s in SI"),
    par!(86, "noise_mean_roll_rate", noise_mean_roll_rate, -1.0, 1.0, RADS, DEGS, "Roll-rate noise mean (paper: 0.1 deg/s)"),
    par!(87, "noise_mean_roll_angle", noise_mean_roll_angle, -1.0, 1.0, RAD, DEGD, "Roll-angle noise mean (paper: 0.1 deg)"),
    par!(88, "noise_power_yaw_rate", noise_power_yaw_rate, 0.0, 1.0, Some("rad2/s"), NONE, "Yaw-rate noise power (PSD)"),
    par!(89, "noise_mean_yaw_rate", noise_mean_yaw_rate, -1.0, 1.0, RADS, DEGS, "Yaw-rate noise mean"),
    par!(90, "noise_power_lateral_acceleration", noise_power_lateral_acceleration, 0.0, 100.0, Some("m2/s3"), NONE,
        "Lateral-acceleration noise power (PSD)"),
    par!(91, "noise_mean_lateral_acceleration", noise_mean_lateral_acceleration, -10.0, 10.0, MS2, NONE,
        "Lateral-acceleration noise mean"),
    par!(92, "noise_sample_time", noise_sample_time, 1e-5, 10.0, S, NONE, "Sample-and-hold time of the sensor noise"),
    // ---------------- outputs added later (appended: earlier value references unchanged) ----
    out!(93, "roll_rate_rel_meas", roll_rate_rel_meas, RollRateNoise, RADS, DEGS,
        "Road-relative roll rate p = d(phi)/dt plus the roll-rate noise (same samples as roll_rate_meas); what roll_rate_meas was before it became the body gyro"),
    out!(94, "lateral_acceleration_kin_meas", lateral_acceleration_kin_meas, LoadsLateralNoise, MS2, NONE,
        "Kinematic lateral acceleration a_y = dv_y/dt + r v_x plus the lateral-acceleration noise (same samples as lateral_acceleration_meas); what lateral_acceleration_meas was before it became the accelerometer"),
    out!(95, "roll_rate_abs", roll_rate_abs, BodyBankRate, RADS, DEGS,
        "True absolute (inertial) roll rate of the sprung body, p - theta' (noise-free roll_rate_meas)"),
    out!(96, "roll_angle_abs", roll_angle_abs, BodyBank, RAD, DEGD,
        "True absolute roll angle of the sprung body, phi - theta (> 0: CG towards -y)"),
    out!(97, "lateral_specific_force", lateral_specific_force, Loads, MS2, NONE,
        "True specific force along the body's lateral axis at the roll axis, a_y cos phi + g sin(phi - theta) with theta the bank under the body (noise-free lateral_acceleration_meas)"),
    out!(98, "roll_angle_susp", roll_angle_susp, BodyBank, RAD, DEGD,
        "True roll of the body relative to the axles, mean of the front and rear suspension deflections (noise-free roll_angle_meas)"),
    out!(99, "bank_angle_rear", bank_angle_rear, BankRear, RAD, DEGD,
        "Road bank under the rear axle: the front axle's bank a wheelbase earlier (built-in profile at t - L/v_x, road_bank input replayed by travelled distance); equal to bank_angle when road_axle_delay is false"),
    out!(100, "axle_roll_front", axle_roll_front, Constant, RAD, DEGD,
        "Roll of the front axle on its tyres relative to the road, (t_w/2)(Fz_fr - Fz_fl)/k_tf (0 when tyre_roll_compliance is false)"),
    out!(101, "axle_roll_rear", axle_roll_rear, Constant, RAD, DEGD,
        "Roll of the rear axle on its tyres relative to the road, (t_w/2)(Fz_rr - Fz_rl)/k_tr (0 when tyre_roll_compliance is false)"),
];

/// The Integer variables, in value-reference order.
pub static INTEGERS: &[IntegerRow<TruckPlant>] = &[
    IntegerRow {
        vr: 1001,
        name: "wind_profile",
        description: "Built-in wind profile: 0 none, 1 step (S1), 2 sine (S2)",
        kind: RowKind::Parameter,
        start: D.wind_profile,
        min: Some(0),
        max: Some(2),
        get: |m| m.p.wind_profile,
        set: Some(|m, v| {
            m.p.wind_profile = v;
            Ok(())
        }),
    },
    IntegerRow {
        vr: 1002,
        name: "bank_profile",
        description: "Built-in bank profile (bank under the front axle): 0 none, 1 smooth step, 2 smoothed random Gaussian (S2), 3 sine of amplitude bank_mean at bank_rate Hz",
        kind: RowKind::Parameter,
        start: D.bank_profile,
        min: Some(0),
        max: Some(3),
        get: |m| m.p.bank_profile,
        set: Some(|m, v| {
            m.p.bank_profile = v;
            Ok(())
        }),
    },
    IntegerRow {
        vr: 1003,
        name: "bank_seed",
        description: "Seed of the random bank profile",
        kind: RowKind::Parameter,
        start: D.bank_seed,
        min: Some(i32::MIN),
        max: Some(i32::MAX),
        get: |m| m.p.bank_seed,
        set: Some(|m, v| {
            m.p.bank_seed = v;
            Ok(())
        }),
    },
    IntegerRow {
        vr: 1004,
        name: "driver_profile",
        description: "Built-in driver front-steer profile: 0 none, 1 raised-cosine pulse (S3)",
        kind: RowKind::Parameter,
        start: D.driver_profile,
        min: Some(0),
        max: Some(1),
        get: |m| m.p.driver_profile,
        set: Some(|m, v| {
            m.p.driver_profile = v;
            Ok(())
        }),
    },
    IntegerRow {
        vr: 1005,
        name: "seed",
        description: "Seed of the sensor noise",
        kind: RowKind::Parameter,
        start: D.seed,
        min: Some(i32::MIN),
        max: Some(i32::MAX),
        get: |m| m.p.seed,
        set: Some(|m, v| {
            m.p.seed = v;
            Ok(())
        }),
    },
];

/// The Boolean variables, in value-reference order.
pub static BOOLEANS: &[BooleanRow<TruckPlant>] = &[
    BooleanRow {
        vr: 2001,
        name: "speed_hold",
        description: "Speed hold on: a PI on v_x drives the rear axle to keep vx0",
        kind: RowKind::Parameter,
        start: D.speed_hold,
        get: |m| m.p.speed_hold,
        set: Some(|m, v| m.p.speed_hold = v),
    },
    BooleanRow {
        vr: 2002,
        name: "wheel_lift",
        description: "True while any wheel's unclamped vertical load is <= 0 (wheel off the ground)",
        kind: RowKind::Output(|| dependencies(Init::Loads)),
        start: false,
        get: |m| m.y.wheel_lift,
        set: None,
    },
    BooleanRow {
        vr: 2003,
        name: "road_axle_delay",
        description: "The rear axle meets the road bank a wheelbase (L/v_x, 0.23 s at 55 km/h) after the front axle; false: both axles at once",
        kind: RowKind::Parameter,
        start: D.road_axle_delay,
        get: |m| m.p.road_axle_delay,
        set: Some(|m, v| m.p.road_axle_delay = v),
    },
    BooleanRow {
        vr: 2004,
        name: "tyre_roll_compliance",
        description: "Each axle rolls on its tyres (roll stiffness k_tf, k_tr in series with the suspension); false: rigid axles on the road",
        kind: RowKind::Parameter,
        start: D.tyre_roll_compliance,
        get: |m| m.p.tyre_roll_compliance,
        set: Some(|m, v| m.p.tyre_roll_compliance = v),
    },
];

/// The whole table.
pub static ROWS: Rows<TruckPlant> = Rows {
    reals: REALS,
    integers: INTEGERS,
    booleans: BOOLEANS,
};

/// Value reference of a variable by name (any type).
pub fn value_reference(name: &str) -> Option<u32> {
    ROWS.value_reference(name)
}

fn unit(name: &'static str, exps: [i32; 4], display: Vec<DisplayUnit>) -> Unit {
    let [kg, m, s, rad] = exps;
    Unit {
        name,
        kg,
        m,
        s,
        rad,
        display_units: display,
        ..Default::default()
    }
}

fn deg(name: &'static str) -> Vec<DisplayUnit> {
    vec![DisplayUnit {
        name,
        factor: 1.0 / DEG,
        offset: 0.0,
    }]
}

/// The unit definitions used by the table ([kg, m, s, rad] exponents).
pub fn units() -> Vec<Unit> {
    vec![
        unit("rad", [0, 0, 0, 1], deg("deg")),
        unit("rad/s", [0, 0, -1, 1], deg("deg/s")),
        unit("rad/s2", [0, 0, -2, 1], deg("deg/s2")),
        unit("m", [0, 1, 0, 0], vec![]),
        unit(
            "m/s",
            [0, 1, -1, 0],
            vec![DisplayUnit {
                name: "km/h",
                factor: 3.6,
                offset: 0.0,
            }],
        ),
        unit("m/s2", [0, 1, -2, 0], vec![]),
        unit("N", [1, 1, -2, 0], vec![]),
        unit("N.m", [1, 2, -2, 0], vec![]),
        unit("kg", [1, 0, 0, 0], vec![]),
        unit("kg.m2", [1, 2, 0, 0], vec![]),
        unit("N/rad", [1, 1, -2, -1], vec![]),
        unit("N.m/rad", [1, 2, -2, -1], vec![]),
        unit("N.m.s/rad", [1, 2, -1, -1], vec![]),
        unit("N.m.s/m", [1, 1, -1, 0], vec![]),
        unit("N.m/m", [1, 1, -2, 0], vec![]),
        unit("kg/m3", [1, -3, 0, 0], vec![]),
        unit("m2", [0, 2, 0, 0], vec![]),
        unit("s", [0, 0, 1, 0], vec![]),
        unit("Hz", [0, 0, -1, 0], vec![]),
        unit("rad2/s", [0, 0, -1, 2], vec![]),
        unit("rad2.s", [0, 0, 1, 2], vec![]),
        unit("m2/s3", [0, 2, -3, 0], vec![]),
    ]
}

/// The `ModelStructure` entry of an output: no input within a step and the knowns of `init` in
/// Initialization Mode.
fn dependencies(init: Init) -> Dependencies {
    Dependencies::declared(vec![], init.names())
}

/// The complete model description of TruckPlant.
pub fn model_description() -> ModelDescription {
    let variables = ROWS.variables();
    ModelDescription {
        model_name: "TruckPlant",
        model_identifier: "TruckPlant",
        description: "Nonlinear 8-DoF single-unit truck (longitudinal, lateral, yaw, roll, four wheel spins) \
                      with Pacejka tyres, crosswind, road bank, brakes, wheel lift-off and noisy sensors",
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
        let errors = ROWS.check(&mut TruckPlant::with_params(Params::DEFAULT));
        assert!(errors.is_empty(), "{}", errors.join("\n"));
        assert!(model_description::validate(&model_description()).is_ok());
    }

    #[test]
    fn the_truck_rows_are_the_shared_definition() {
        for t in truck::ALL {
            let vr = value_reference(t.name).unwrap_or_else(|| panic!("no {}", t.name));
            let r = ROWS
                .real(vr)
                .map(|r| (r.start, r.min, r.max, r.unit, r.description));
            let want = (t.default, Some(t.min), Some(t.max), t.unit, t.description);
            assert_eq!(r, Some(want), "{}", t.name);
        }
    }
}
