//! The FMI variable table of TruckPlant (declared once; the XML, the GUID and the FMI
//! layer's checks all come from it) and the value-reference -> field mapping.
//!
//! Value references: Reals 1..=N in table order, Integers 1001.., Booleans 2001...
//! Names follow the README's interface contract.

use crate::params::{Params, DEG};
use crate::structure::Init;
use crate::TruckPlant;
use model_description::{
    Causality, DefaultExperiment, Dependencies, DisplayUnit, Initial, ModelDescription, Unit,
    VarType, Variability, Variable,
};

/// First value reference of the Integer variables.
pub const VR_INT0: u32 = 1001;
/// First value reference of the Boolean variables.
pub const VR_BOOL0: u32 = 2001;

/// What a variable is, for the table.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Kind {
    /// causality parameter, variability fixed, initial exact.
    Parameter,
    /// causality input, variability continuous.
    Input,
    /// causality output, variability continuous, initial calculated.
    Output,
    /// causality output, variability discrete, initial calculated.
    DiscreteOutput,
}

/// One Real variable: table entry plus accessor functions.
pub struct RealVar {
    pub name: &'static str,
    pub description: &'static str,
    pub kind: Kind,
    /// An output's dependencies in Initialization Mode ([`crate::structure`]); `None` for
    /// parameters and inputs. (No output depends on an input within a step.)
    pub init: Option<Init>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub get: fn(&TruckPlant) -> f64,
    pub set: Option<fn(&mut TruckPlant, f64)>,
}

/// One Integer variable (all are parameters).
pub struct IntVar {
    pub name: &'static str,
    pub description: &'static str,
    pub start: i32,
    pub min: i32,
    pub max: i32,
    pub get: fn(&TruckPlant) -> i32,
    pub set: fn(&mut TruckPlant, i32),
}

/// One Boolean variable.
pub struct BoolVar {
    pub name: &'static str,
    pub description: &'static str,
    pub kind: Kind,
    /// As [`RealVar::init`].
    pub init: Option<Init>,
    pub start: Option<bool>,
    pub get: fn(&TruckPlant) -> bool,
    pub set: Option<fn(&mut TruckPlant, bool)>,
}

const D: Params = Params::DEFAULT;

macro_rules! par {
    ($name:literal, $f:ident, $min:expr, $max:expr, $unit:expr, $disp:expr, $desc:literal) => {
        RealVar {
            name: $name,
            description: $desc,
            init: None,
            kind: Kind::Parameter,
            unit: $unit,
            display_unit: $disp,
            start: Some(D.$f),
            min: Some($min),
            max: Some($max),
            get: |m: &TruckPlant| m.p.$f,
            set: Some(|m: &mut TruckPlant, v: f64| m.p.$f = v),
        }
    };
}

macro_rules! inp {
    ($name:literal, $f:ident, $min:expr, $max:expr, $unit:expr, $disp:expr, $desc:literal) => {
        RealVar {
            name: $name,
            description: $desc,
            init: None,
            kind: Kind::Input,
            unit: $unit,
            display_unit: $disp,
            start: Some(0.0),
            min: $min,
            max: $max,
            get: |m: &TruckPlant| m.u.$f,
            set: Some(|m: &mut TruckPlant, v: f64| m.u.$f = v),
        }
    };
}

macro_rules! out {
    ($name:literal, $($f:tt).+, $init:ident, $unit:expr, $disp:expr, $desc:literal) => {
        RealVar {
            name: $name,
            description: $desc,
            kind: Kind::Output,
            init: Some(Init::$init),
            unit: $unit,
            display_unit: $disp,
            start: None,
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
const KG: Option<&str> = Some("kg");
const KGM2: Option<&str> = Some("kg.m2");
const S: Option<&str> = Some("s");
const HZ: Option<&str> = Some("Hz");
const NONE: Option<&str> = None;
const BIG: f64 = 1e12;

/// The Real variables, value reference = index + 1.
pub static REALS: &[RealVar] = &[
    // ---------------- inputs ----------------
    inp!("delta_f", delta_f, Some(-std::f64::consts::FRAC_PI_2), Some(std::f64::consts::FRAC_PI_2), RAD, DEGD,
        "Front road-wheel steer command (added to the built-in driver profile, then limited by the actuator)"),
    inp!("delta_r", delta_r, Some(-std::f64::consts::FRAC_PI_2), Some(std::f64::consts::FRAC_PI_2), RAD, DEGD,
        "Rear road-wheel steer command (limited by the actuator)"),
    inp!("brake_torque_rl", brake_torque_rl, Some(0.0), Some(1e6), NM, NONE,
        "Brake torque on the rear-left wheel (>= 0)"),
    inp!("brake_torque_rr", brake_torque_rr, Some(0.0), Some(1e6), NM, NONE,
        "Brake torque on the rear-right wheel (>= 0)"),
    inp!("wind_speed", wind_speed, Some(-200.0), Some(200.0), MS, NONE,
        "Lateral wind speed v_w, body-fixed, > 0 blows towards +y (left); added to the built-in wind profile"),
    inp!("road_bank", road_bank, Some(-0.5), Some(0.5), RAD, DEGD,
        "Road bank angle theta under the front axle, > 0 gives gravity a +y component; added to the built-in bank profile (held per step: its P_b = theta'' is taken as 0); the rear axle meets it a wheelbase later (road_axle_delay)"),
    // ---------------- outputs (true values) ----------------
    out!("LTR", ltr, Loads, NONE, NONE,
        "Load transfer ratio (sum Fz_right - sum Fz_left)/(sum Fz), eq. 15, from unclamped loads (may pass +-1)"),
    out!("roll_angle", roll_angle, Constant, RAD, DEGD, "Sprung-mass roll angle phi relative to the road under the body (bank interpolated between the axles at the CG; > 0: CG moves to -y)"),
    out!("roll_rate", roll_rate, Constant, RADS, DEGS, "Roll rate d(phi)/dt"),
    out!("yaw_rate", yaw_rate, Constant, RADS, DEGS, "Yaw rate r"),
    out!("heading", heading, Constant, RAD, DEGD, "Heading psi (integral of the yaw rate, not wrapped)"),
    out!("lateral_velocity", lateral_velocity, Constant, MS, NONE, "Body-frame lateral velocity v_y at the CG"),
    out!("lateral_acceleration", lateral_acceleration, Loads, MS2, NONE,
        "Lateral acceleration a_y = dv_y/dt + r v_x at the CG (kinematic, without gravity)"),
    out!("X", x_pos, Constant, M, NONE, "Global position X (initial heading along X)"),
    out!("Y", y_pos, Constant, M, NONE, "Global position Y (left of the initial heading)"),
    out!("longitudinal_velocity", longitudinal_velocity, Speed, MS, NONE, "Body-frame longitudinal velocity v_x"),
    out!("Fz_fl", fz.0, Loads, N, NONE, "Vertical load front-left (unclamped; < 0 means lifted)"),
    out!("Fz_fr", fz.1, Loads, N, NONE, "Vertical load front-right (unclamped; < 0 means lifted)"),
    out!("Fz_rl", fz.2, Loads, N, NONE, "Vertical load rear-left (unclamped; < 0 means lifted)"),
    out!("Fz_rr", fz.3, Loads, N, NONE, "Vertical load rear-right (unclamped; < 0 means lifted)"),
    out!("wind_force", wind_force, WindForce, N, NONE, "True crosswind side force F_w (> 0 pushes +y)"),
    out!("bank_angle", bank_angle, BankFront, RAD, DEGD, "True road bank angle under the FRONT axle, theta_f (input plus profile); the rear axle's is bank_angle_rear, the body's (l_r theta_f + l_f theta_r)/L"),
    out!("bank_accel", bank_accel, BankAccel, Some("rad/s2"), Some("deg/s2"), "Road bank angular acceleration under the front axle P_b = theta_f'' (eq. 6; of the built-in profile)"),
    out!("delta_f_driver", delta_f_driver, Driver, RAD, DEGD, "Built-in driver front-steer profile (added to delta_f)"),
    out!("delta_f_actual", delta_f_actual, Constant, RAD, DEGD, "Front road-wheel steer after the actuator limits"),
    out!("delta_r_actual", delta_r_actual, Constant, RAD, DEGD, "Rear road-wheel steer after the actuator limits"),
    out!("wind_speed_total", wind_speed_total, WindSpeed, MS, NONE, "Total lateral wind speed (input plus profile)"),
    out!("drive_torque", drive_torque, Drive, NM, NONE, "Speed-hold drive torque on the rear axle (total)"),
    // ---------------- outputs (sensors) ----------------
    out!("roll_rate_meas", roll_rate_meas, BodyBankRollRateNoise, RADS, DEGS,
        "Body gyro roll rate: the sprung body's absolute (inertial) roll rate p - theta' (theta' the bank rate under the body), plus band-limited white noise; the road-relative p is roll_rate_rel_meas"),
    out!("roll_angle_meas", roll_angle_meas, BodyBankRollAngleNoise, RAD, DEGD,
        "Suspension height sensors: roll of the body relative to the axles (phi on rigid axles), plus band-limited white noise"),
    out!("yaw_rate_meas", yaw_rate_meas, YawRateNoise, RADS, DEGS,
        "Body gyro yaw rate: angular velocity along the rolled body's z axis, r cos(phi), plus noise (optional)"),
    out!("lateral_acceleration_meas", lateral_acceleration_meas, LoadsLateralNoise, MS2, NONE,
        "Accelerometer on the roll axis: specific force along the body's lateral axis, (a_y - g sin theta) cos phi + g cos theta sin phi ~ a_y + g (phi - theta), plus noise (optional); the kinematic a_y is lateral_acceleration_kin_meas"),
    // ---------------- vehicle parameters ----------------
    par!("m_s", m_s, 100.0, 1e6, KG, NONE, "Sprung mass (Gaspar 2005 / Vu 2016 Table 2)"),
    par!("m_uf", m_uf, 0.0, 1e5, KG, NONE, "Front unsprung mass (Table 2)"),
    par!("m_ur", m_ur, 0.0, 1e5, KG, NONE, "Rear unsprung mass (Table 2)"),
    par!("I_xx", i_xx, 1.0, 1e8, KGM2, NONE, "Sprung-mass roll inertia about its CG (Table 2)"),
    par!("I_xz", i_xz, -1e8, 1e8, KGM2, NONE, "Sprung-mass roll-yaw product of inertia (Table 2)"),
    par!("I_zz", i_zz, 1.0, 1e8, KGM2, NONE, "Yaw inertia (Table 2)"),
    par!("h", h, 0.0, 5.0, M, NONE, "Sprung-mass CG height above the roll axis (Table 2)"),
    par!("r", r, 0.0, 5.0, M, NONE, "Roll-axis height above ground (Table 2)"),
    par!("h_u", h_u, 0.0, 5.0, M, NONE, "Unsprung-mass CG height above ground (Table 2)"),
    par!("l_f", l_f, 0.1, 20.0, M, NONE, "CG to front axle (Table 2)"),
    par!("l_r", l_r, 0.1, 20.0, M, NONE, "CG to rear axle (Table 2)"),
    par!("t_w", t_w, 0.5, 5.0, M, NONE, "Track width (Table 2)"),
    par!("C_f", c_f, 1e3, 1e8, Some("N/rad"), NONE, "Front-axle cornering stiffness at static load (Table 2)"),
    par!("C_r", c_r, 1e3, 1e8, Some("N/rad"), NONE, "Rear-axle cornering stiffness at static load (Table 2)"),
    par!("k_f", k_f, 0.0, 1e9, Some("N.m/rad"), NONE, "Front suspension roll stiffness (Table 2)"),
    par!("k_r", k_r, 0.0, 1e9, Some("N.m/rad"), NONE, "Rear suspension roll stiffness (Table 2)"),
    par!("b_f", b_f, 0.0, 1e9, Some("N.m.s/rad"), NONE, "Front suspension roll damping (Table 2)"),
    par!("b_r", b_r, 0.0, 1e9, Some("N.m.s/rad"), NONE, "Rear suspension roll damping (Table 2)"),
    par!("k_tf", k_tf, 0.0, 1e10, Some("N.m/rad"), NONE, "Front tyre roll stiffness (Table 2): (t_w/2)(Fz_fr - Fz_fl) = k_tf phi_af with tyre_roll_compliance; raises the 2 deg steady-cornering LTR by 5.2 % and the 220 km/h wind-step peak |LTR| by 15 %"),
    par!("k_tr", k_tr, 0.0, 1e10, Some("N.m/rad"), NONE, "Rear tyre roll stiffness (Table 2): (t_w/2)(Fz_rr - Fz_rl) = k_tr phi_ar with tyre_roll_compliance (see k_tf)"),
    par!("mu", mu, 0.05, 2.0, NONE, NONE, "Road friction coefficient (Table 2)"),
    par!("R_w", r_w, 0.1, 2.0, M, NONE, "Wheel rolling radius (335/65R22.5: 0.499 m)"),
    par!("J_w", j_w, 0.1, 1e3, KGM2, NONE, "Wheel spin inertia per wheel (assumption: 12 kg m2)"),
    par!("Cx_norm", cx_norm, 0.5, 100.0, NONE, NONE, "Longitudinal slip stiffness per unit load, C_x/F_z (assumption: 10)"),
    par!("f_roll", f_roll, 0.0, 0.1, NONE, NONE, "Rolling-resistance coefficient (assumption: 0.006)"),
    // ---------------- aerodynamics ----------------
    par!("C_y", c_y, 0.0, 20.0, NONE, NONE, "Side-force coefficient on S_w at large attack angles (assumption: 4.4)"),
    par!("S_w", s_w, 0.0, 100.0, Some("m2"), NONE, "Aerodynamic reference (frontal) area (assumption: 8 m2)"),
    par!("rho_air", rho_air, 0.5, 2.0, Some("kg/m3"), NONE, "Air density (ISA sea level)"),
    par!("l_w", l_w, -20.0, 20.0, M, NONE, "Side-pressure centre ahead of the CG (assumption: 0.5 m)"),
    par!("h_w", h_w, 0.0, 10.0, M, NONE, "Side-pressure centre height above ground (assumption: 2.2 m)"),
    par!("wind_beta_sat", wind_beta_sat, 0.01, std::f64::consts::FRAC_PI_2, RAD, DEGD,
        "Attack angle from which the side-force coefficient is flat (assumption: 60 deg)"),
    // ---------------- longitudinal ----------------
    par!("vx0", vx0, 1.0, 60.0, MS, Some("km/h"), "Initial and held longitudinal speed (paper: 55 km/h)"),
    par!("speed_kp", speed_kp, 0.0, 1e7, Some("N.m.s/m"), NONE, "Speed-hold proportional gain (rear-axle torque per m/s)"),
    par!("speed_ki", speed_ki, 0.0, 1e7, Some("N.m/m"), NONE, "Speed-hold integral gain (rear-axle torque per m)"),
    par!("drive_torque_max", drive_torque_max, 0.0, 1e6, NM, NONE, "Speed-hold drive torque magnitude limit (rear axle)"),
    // ---------------- actuators ----------------
    par!("steer_max", steer_max, 0.0, std::f64::consts::FRAC_PI_2, RAD, DEGD, "Steer angle limit, front and rear"),
    par!("steer_rate_max", steer_rate_max, 1e-3, 100.0, RADS, DEGS, "Steer rate limit, front and rear"),
    par!("steer_tau", steer_tau, 1e-3, 0.5, S, NONE, "Steer servo time constant (assumption: 0.01 s)"),
    par!("internal_step", internal_step, 1e-5, 0.002, S, NONE, "RK4 internal integration step (at most 2 ms; the wheel-spin mode is stiff)"),
    // ---------------- wind profile ----------------
    par!("wind_t0", wind_t0, -BIG, BIG, S, NONE, "Wind profile: step time / sine start time"),
    par!("wind_v0", wind_v0, -200.0, 200.0, MS, Some("km/h"), "Wind profile: step value or sine mean (S1 220 km/h, S2 165 km/h)"),
    par!("wind_amp", wind_amp, 0.0, 200.0, MS, Some("km/h"), "Wind profile: sine amplitude (S2: 55 km/h chosen)"),
    par!("wind_freq", wind_freq, 0.0, 100.0, HZ, NONE, "Wind profile: sine frequency (S2: 0.25 Hz)"),
    // ---------------- bank profile ----------------
    par!("bank_t0", bank_t0, -BIG, BIG, S, NONE, "Bank profile: start time"),
    par!("bank_mean", bank_mean, -0.5, 0.5, RAD, DEGD, "Bank profile: step value, random mean (S2: 2 deg) or sine amplitude"),
    par!("bank_std", bank_std, 0.0, 0.5, RAD, DEGD, "Bank profile: random standard deviation (S2: sqrt(2) deg)"),
    par!("bank_rate", bank_rate, 0.01, 100.0, HZ, NONE, "Bank profile: rate of new random values (S2: 2 Hz) or sine frequency"),
    par!("bank_rise", bank_rise, 0.01, 100.0, S, NONE, "Bank profile: rise time of the smooth (quintic) step (assumption: 1 s)"),
    // ---------------- driver profile ----------------
    par!("driver_t0", driver_t0, -BIG, BIG, S, NONE, "Driver profile: time of the steer pulse peak (S3: 2 s)"),
    par!("driver_peak", driver_peak, -std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2, RAD, DEGD,
        "Driver profile: peak front road-wheel steer (S3: 10 deg)"),
    par!("driver_duration", driver_duration, 0.01, 100.0, S, NONE, "Driver profile: total pulse duration (assumption: 0.5 s)"),
    // ---------------- sensors ----------------
    par!("noise_power_roll_rate", noise_power_roll_rate, 0.0, 1.0, Some("rad2/s"), NONE,
        "Roll-rate noise power (PSD; variance = power/sample time); default: paper's 3.5e-5 (deg/s)^2 s in SI"),
    par!("noise_power_roll_angle", noise_power_roll_angle, 0.0, 1.0, Some("rad2.s"), NONE,
        "Roll-angle noise power (PSD); default: paper's 3.5e-5 deg^2 s in SI"),
    par!("noise_mean_roll_rate", noise_mean_roll_rate, -1.0, 1.0, RADS, DEGS, "Roll-rate noise mean (paper: 0.1 deg/s)"),
    par!("noise_mean_roll_angle", noise_mean_roll_angle, -1.0, 1.0, RAD, DEGD, "Roll-angle noise mean (paper: 0.1 deg)"),
    par!("noise_power_yaw_rate", noise_power_yaw_rate, 0.0, 1.0, Some("rad2/s"), NONE, "Yaw-rate noise power (PSD)"),
    par!("noise_mean_yaw_rate", noise_mean_yaw_rate, -1.0, 1.0, RADS, DEGS, "Yaw-rate noise mean"),
    par!("noise_power_lateral_acceleration", noise_power_lateral_acceleration, 0.0, 100.0, Some("m2/s3"), NONE,
        "Lateral-acceleration noise power (PSD)"),
    par!("noise_mean_lateral_acceleration", noise_mean_lateral_acceleration, -10.0, 10.0, MS2, NONE,
        "Lateral-acceleration noise mean"),
    par!("noise_sample_time", noise_sample_time, 1e-5, 10.0, S, NONE, "Sample-and-hold time of the sensor noise"),
    // ---------------- outputs added later (appended: earlier value references unchanged) ----
    out!("roll_rate_rel_meas", roll_rate_rel_meas, RollRateNoise, RADS, DEGS,
        "Road-relative roll rate p = d(phi)/dt plus the roll-rate noise (same samples as roll_rate_meas); what roll_rate_meas was before it became the body gyro"),
    out!("lateral_acceleration_kin_meas", lateral_acceleration_kin_meas, LoadsLateralNoise, MS2, NONE,
        "Kinematic lateral acceleration a_y = dv_y/dt + r v_x plus the lateral-acceleration noise (same samples as lateral_acceleration_meas); what lateral_acceleration_meas was before it became the accelerometer"),
    out!("roll_rate_abs", roll_rate_abs, BodyBankRate, RADS, DEGS,
        "True absolute (inertial) roll rate of the sprung body, p - theta' (noise-free roll_rate_meas)"),
    out!("roll_angle_abs", roll_angle_abs, BodyBank, RAD, DEGD,
        "True absolute roll angle of the sprung body, phi - theta (> 0: CG towards -y)"),
    out!("lateral_specific_force", lateral_specific_force, Loads, MS2, NONE,
        "True specific force along the body's lateral axis at the roll axis, a_y cos phi + g sin(phi - theta) with theta the bank under the body (noise-free lateral_acceleration_meas)"),
    out!("roll_angle_susp", roll_angle_susp, BodyBank, RAD, DEGD,
        "True roll of the body relative to the axles, mean of the front and rear suspension deflections (noise-free roll_angle_meas)"),
    out!("bank_angle_rear", bank_angle_rear, BankRear, RAD, DEGD,
        "Road bank under the rear axle: the front axle's bank a wheelbase earlier (built-in profile at t - L/v_x, road_bank input replayed by travelled distance); equal to bank_angle when road_axle_delay is false"),
    out!("axle_roll_front", axle_roll_front, Constant, RAD, DEGD,
        "Roll of the front axle on its tyres relative to the road, (t_w/2)(Fz_fr - Fz_fl)/k_tf (0 when tyre_roll_compliance is false)"),
    out!("axle_roll_rear", axle_roll_rear, Constant, RAD, DEGD,
        "Roll of the rear axle on its tyres relative to the road, (t_w/2)(Fz_rr - Fz_rl)/k_tr (0 when tyre_roll_compliance is false)"),
];

/// The Integer variables, value reference = VR_INT0 + index.
pub static INTEGERS: &[IntVar] = &[
    IntVar {
        name: "wind_profile",
        description: "Built-in wind profile: 0 none, 1 step (S1), 2 sine (S2)",
        start: D.wind_profile,
        min: 0,
        max: 2,
        get: |m| m.p.wind_profile,
        set: |m, v| m.p.wind_profile = v,
    },
    IntVar {
        name: "bank_profile",
        description:
            "Built-in bank profile (bank under the front axle): 0 none, 1 smooth step, 2 smoothed random Gaussian (S2), 3 sine of amplitude bank_mean at bank_rate Hz",
        start: D.bank_profile,
        min: 0,
        max: 3,
        get: |m| m.p.bank_profile,
        set: |m, v| m.p.bank_profile = v,
    },
    IntVar {
        name: "bank_seed",
        description: "Seed of the random bank profile",
        start: D.bank_seed,
        min: i32::MIN,
        max: i32::MAX,
        get: |m| m.p.bank_seed,
        set: |m, v| m.p.bank_seed = v,
    },
    IntVar {
        name: "driver_profile",
        description: "Built-in driver front-steer profile: 0 none, 1 raised-cosine pulse (S3)",
        start: D.driver_profile,
        min: 0,
        max: 1,
        get: |m| m.p.driver_profile,
        set: |m, v| m.p.driver_profile = v,
    },
    IntVar {
        name: "seed",
        description: "Seed of the sensor noise",
        start: D.seed,
        min: i32::MIN,
        max: i32::MAX,
        get: |m| m.p.seed,
        set: |m, v| m.p.seed = v,
    },
];

/// The Boolean variables, value reference = VR_BOOL0 + index.
pub static BOOLEANS: &[BoolVar] = &[
    BoolVar {
        name: "speed_hold",
        description: "Speed hold on: a PI on v_x drives the rear axle to keep vx0",
        kind: Kind::Parameter,
        init: None,
        start: Some(D.speed_hold),
        get: |m| m.p.speed_hold,
        set: Some(|m, v| m.p.speed_hold = v),
    },
    BoolVar {
        name: "wheel_lift",
        description:
            "True while any wheel's unclamped vertical load is <= 0 (wheel off the ground)",
        kind: Kind::DiscreteOutput,
        init: Some(Init::Loads),
        start: None,
        get: |m| m.y.wheel_lift,
        set: None,
    },
    BoolVar {
        name: "road_axle_delay",
        description: "The rear axle meets the road bank a wheelbase (L/v_x, 0.23 s at 55 km/h) after the front axle; false: both axles at once",
        kind: Kind::Parameter,
        init: None,
        start: Some(D.road_axle_delay),
        get: |m| m.p.road_axle_delay,
        set: Some(|m, v| m.p.road_axle_delay = v),
    },
    BoolVar {
        name: "tyre_roll_compliance",
        description: "Each axle rolls on its tyres (roll stiffness k_tf, k_tr in series with the suspension); false: rigid axles on the road",
        kind: Kind::Parameter,
        init: None,
        start: Some(D.tyre_roll_compliance),
        get: |m| m.p.tyre_roll_compliance,
        set: Some(|m, v| m.p.tyre_roll_compliance = v),
    },
];

/// Look up a Real by value reference.
pub fn real(vr: u32) -> Option<&'static RealVar> {
    (vr as usize).checked_sub(1).and_then(|i| REALS.get(i))
}
/// Look up an Integer by value reference.
pub fn integer(vr: u32) -> Option<&'static IntVar> {
    vr.checked_sub(VR_INT0)
        .and_then(|i| INTEGERS.get(i as usize))
}
/// Look up a Boolean by value reference.
pub fn boolean(vr: u32) -> Option<&'static BoolVar> {
    vr.checked_sub(VR_BOOL0)
        .and_then(|i| BOOLEANS.get(i as usize))
}

/// Value reference of a variable by name (any type).
pub fn value_reference(name: &str) -> Option<u32> {
    REALS
        .iter()
        .position(|v| v.name == name)
        .map(|i| i as u32 + 1)
        .or_else(|| {
            INTEGERS
                .iter()
                .position(|v| v.name == name)
                .map(|i| VR_INT0 + i as u32)
        })
        .or_else(|| {
            BOOLEANS
                .iter()
                .position(|v| v.name == name)
                .map(|i| VR_BOOL0 + i as u32)
        })
}

fn causality_of(kind: Kind) -> (Causality, Variability, Option<Initial>) {
    match kind {
        Kind::Parameter => (
            Causality::Parameter,
            Variability::Fixed,
            Some(Initial::Exact),
        ),
        Kind::Input => (Causality::Input, Variability::Continuous, None),
        Kind::Output => (
            Causality::Output,
            Variability::Continuous,
            Some(Initial::Calculated),
        ),
        Kind::DiscreteOutput => (
            Causality::Output,
            Variability::Discrete,
            Some(Initial::Calculated),
        ),
    }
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

/// The `ModelStructure` entry of a row: for an output, no input within a step and the
/// `init` column's knowns in Initialization Mode; nothing for parameters and inputs.
fn dependencies(init: Option<Init>) -> Dependencies {
    match init {
        Some(init) => Dependencies::declared(vec![], init.names()),
        None => Dependencies::default(),
    }
}

/// The complete model description of TruckPlant.
pub fn model_description() -> ModelDescription {
    let mut variables = Vec::with_capacity(REALS.len() + INTEGERS.len() + BOOLEANS.len());
    for (i, v) in REALS.iter().enumerate() {
        let (causality, variability, initial) = causality_of(v.kind);
        variables.push(Variable {
            name: v.name,
            value_reference: i as u32 + 1,
            description: v.description,
            causality,
            variability,
            initial,
            var_type: VarType::Real {
                start: v.start,
                min: v.min,
                max: v.max,
                unit: v.unit,
                display_unit: v.display_unit,
            },
            dependencies: dependencies(v.init),
        });
    }
    for (i, v) in INTEGERS.iter().enumerate() {
        let (causality, variability, initial) = causality_of(Kind::Parameter);
        variables.push(Variable {
            name: v.name,
            value_reference: VR_INT0 + i as u32,
            description: v.description,
            causality,
            variability,
            initial,
            var_type: VarType::Integer {
                start: Some(v.start),
                min: Some(v.min),
                max: Some(v.max),
            },
            dependencies: Dependencies::default(),
        });
    }
    for (i, v) in BOOLEANS.iter().enumerate() {
        let (causality, variability, initial) = causality_of(v.kind);
        variables.push(Variable {
            name: v.name,
            value_reference: VR_BOOL0 + i as u32,
            description: v.description,
            causality,
            variability,
            initial,
            var_type: VarType::Boolean { start: v.start },
            dependencies: dependencies(v.init),
        });
    }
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
