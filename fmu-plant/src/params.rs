//! Parameters of the TruckPlant: vehicle, tyres, aerodynamics, actuators, built-in
//! disturbance profiles and sensors. All SI (rad, m, s, N, kg).
//!
//! Vehicle and aerodynamic numbers (the fields `m_s` to `h_w` below): the default truck of the
//! shared crate `truck_params` (truck-params/src/lib.rs), which holds each one's default, bounds,
//! description and source once for both FMUs. The plant's own values that no source gives are
//! marked **assumption** with the reasoning.

use serde::{Deserialize, Serialize};
use truck_params as truck;

/// Standard gravity [m/s^2] (the truck's, [`truck_params::G`]).
pub const G: f64 = truck::G;

/// Degrees to radians.
pub const DEG: f64 = std::f64::consts::PI / 180.0;

/// km/h to m/s.
pub const KMH: f64 = 1.0 / 3.6;

/// Every parameter of the plant (the FMI parameters map one-to-one onto these fields).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    // ---- vehicle (the default truck of `truck_params`) ----
    /// Sprung mass m_s [kg] ([`truck::M_S`]: its default, bounds and source; so for every field
    /// from here to `h_w`).
    pub m_s: f64,
    /// Front unsprung mass m_uf [kg] ([`truck::M_UF`]).
    pub m_uf: f64,
    /// Rear unsprung mass m_ur [kg] ([`truck::M_UR`]).
    pub m_ur: f64,
    /// Sprung-mass roll inertia about its CG, I_xx [kg m^2] ([`truck::I_XX`]).
    pub i_xx: f64,
    /// Sprung-mass roll-yaw product of inertia I_xz [kg m^2] ([`truck::I_XZ`]).
    pub i_xz: f64,
    /// Yaw inertia I_zz [kg m^2] ([`truck::I_ZZ`]).
    pub i_zz: f64,
    /// Sprung-mass CG height above the roll axis h [m] ([`truck::H`]).
    pub h: f64,
    /// Roll-axis height above ground r [m] ([`truck::R`]).
    pub r: f64,
    /// Unsprung-mass CG height above ground h_u [m] ([`truck::H_U`]).
    pub h_u: f64,
    /// CG to front axle l_f [m] ([`truck::L_F`]).
    pub l_f: f64,
    /// CG to rear axle l_r [m] ([`truck::L_R`]).
    pub l_r: f64,
    /// Track width t_w [m] ([`truck::T_W`]).
    pub t_w: f64,
    /// Front-axle cornering stiffness C_f [N/rad], at static load ([`truck::C_F`]).
    pub c_f: f64,
    /// Rear-axle cornering stiffness C_r [N/rad], at static load ([`truck::C_R`]).
    pub c_r: f64,
    /// Front suspension roll stiffness k_f [N m/rad] ([`truck::K_F`]).
    pub k_f: f64,
    /// Rear suspension roll stiffness k_r [N m/rad] ([`truck::K_R`]).
    pub k_r: f64,
    /// Front suspension roll damping b_f [N m s/rad] ([`truck::B_F`]).
    pub b_f: f64,
    /// Rear suspension roll damping b_r [N m s/rad] ([`truck::B_R`]).
    pub b_r: f64,
    /// Front tyre roll stiffness k_tf [N m/rad] ([`truck::K_TF`]): the axle's roll on
    /// its tyres, (t_w/2)(Fz_fr - Fz_fl) = k_tf phi_af, with `tyre_roll_compliance` (loads.rs).
    /// Measured (tests/road_axles.rs): with the compliance on, the steady-cornering LTR at
    /// 2 deg steer is 5.2 % higher (0.4987 vs 0.4739 rigid; the quasi-static statics give
    /// 5.3 %), the 220 km/h wind step's peak |LTR| 15 % higher (1.380 vs 1.196; the
    /// uncontrolled truck then stays on two wheels, final LTR -1.01 vs -0.96).
    pub k_tf: f64,
    /// Rear tyre roll stiffness k_tr [N m/rad] ([`truck::K_TR`]). See `k_tf`.
    pub k_tr: f64,
    /// Road friction coefficient mu [-] ([`truck::MU`]).
    pub mu: f64,
    /// Wheel rolling radius R_w [m] ([`truck::R_W`]).
    pub r_w: f64,
    /// Wheel spin inertia J_w [kg m^2] per wheel ([`truck::J_W`]).
    pub j_w: f64,
    /// Normalised longitudinal slip stiffness C_x / F_z [1/unit slip] per wheel.
    /// **Assumption**: 10, i.e. of the order of the normalised cornering stiffness of
    /// these tyres (C_f / F_zf,static = 9.5 /rad, C_r / F_zr,static = 10.1 /rad); truck
    /// tyres typically have C_x/F_z of 8-15 (Pacejka, Tyre and Vehicle Dynamics, ch. 1).
    pub cx_norm: f64,
    /// Rolling-resistance coefficient f_r [-]. **Assumption**: 0.006, a typical truck-tyre
    /// value on asphalt (Wong, Theory of Ground Vehicles, ch. 1: 0.005-0.008).
    pub f_roll: f64,

    // ---- aerodynamics (eqs. 12-14) ----
    /// Side-force coefficient C_y [-] at the plateau (|beta_w| >= `wind_beta_sat`), referred to `s_w` ([`truck::C_Y`]).
    pub c_y: f64,
    /// Aerodynamic reference (frontal) area S_w [m^2] ([`truck::S_W`]).
    pub s_w: f64,
    /// Air density rho [kg/m^3] ([`truck::RHO_AIR`]).
    pub rho_air: f64,
    /// Side-pressure centre ahead of the CG l_w [m] ([`truck::L_W`]).
    pub l_w: f64,
    /// Side-pressure centre height above ground h_w [m] ([`truck::H_W`]).
    pub h_w: f64,
    /// Attack angle beyond which the side-force coefficient is flat [rad]. **Assumption**:
    /// 60 deg; box bodies show a side force rising with yaw angle and levelling off at large
    /// angles (Baker 1991). See `wind::side_force`.
    pub wind_beta_sat: f64,

    // ---- longitudinal ----
    /// Initial (and held) longitudinal speed v_x0 [m/s] (paper: 55 km/h).
    pub vx0: f64,
    /// Speed hold on (PI on v_x driving the rear axle).
    pub speed_hold: bool,
    /// Speed-hold proportional gain [N m per m/s] (total rear-axle torque). **Assumption**:
    /// m R_w * 1 /s, about 1 rad/s bandwidth.
    pub speed_kp: f64,
    /// Speed-hold integral gain [N m per m]. **Assumption**: speed_kp * 0.5 /s.
    pub speed_ki: f64,
    /// Magnitude limit of the speed-hold drive torque [N m] (total, rear axle).
    pub drive_torque_max: f64,

    // ---- steering actuators (the default truck) ----
    /// Steer angle limit, front and rear [rad] (30 deg).
    pub steer_max: f64,
    /// Steer rate limit, front and rear [rad/s] (30 deg/s).
    pub steer_rate_max: f64,
    /// Steer servo time constant [s]. **Assumption**: 0.01 s (a servo bandwidth of about
    /// 16 Hz); the rate limit acts on top of it.
    pub steer_tau: f64,

    // ---- integration ----
    /// RK4 internal step [s] (1 ms; at most 2 ms, see `tyre::slip_speed_floor`).
    pub internal_step: f64,

    // ---- wind profile (the scenarios of docs/results.md) ----
    /// 0 none, 1 step, 2 sine.
    pub wind_profile: i32,
    /// Step time / sine start time [s].
    pub wind_t0: f64,
    /// Step value or sine mean [m/s] (S1: 220 km/h; S2 mean: 165 km/h).
    pub wind_v0: f64,
    /// Sine amplitude [m/s] (S2: not given by the paper; 55 km/h chosen).
    pub wind_amp: f64,
    /// Sine frequency [Hz] (S2: 0.25 Hz).
    pub wind_freq: f64,

    // ---- bank profile ----
    /// 0 none, 1 smooth step, 2 smoothed random Gaussian knots, 3 sine.
    pub bank_profile: i32,
    /// Start time [s].
    pub bank_t0: f64,
    /// Step value, random mean [rad] (S2: 2 deg) or sine amplitude.
    pub bank_mean: f64,
    /// Random standard deviation [rad] (S2: variance 2 deg^2, so sqrt(2) deg).
    pub bank_std: f64,
    /// Rate of new random values [Hz] (S2: 2 Hz) or sine frequency.
    pub bank_rate: f64,
    /// Seed of the random bank.
    pub bank_seed: i32,
    /// Rise time of the smooth bank step [s]. **Assumption**: 1 s (quintic, so theta'
    /// and theta'' exist; a 10 deg bank in 0.5 s alone throws |LTR| to 0.92 through the
    /// roll-inertia term P_b).
    pub bank_rise: f64,

    // ---- driver profile ----
    /// 0 none, 1 raised-cosine front-steer pulse.
    pub driver_profile: i32,
    /// Time of the pulse's peak [s] (S3: 2 s).
    pub driver_t0: f64,
    /// Peak road-wheel steer [rad] (S3: 10 deg).
    pub driver_peak: f64,
    /// Total pulse duration [s]. **Assumption**: 0.5 s (the paper gives none; with 1 s the
    /// uncontrolled truck lifts its wheels on the pulse alone, peak |LTR| 1.8, while the
    /// paper reports no lift-off without control in S3).
    pub driver_duration: f64,

    // ---- sensors (the sensor model) ----
    /// Roll-rate noise power (PSD) [(rad/s)^2 s]: the paper's 3.5e-5 (deg/s)^2 s in SI.
    pub noise_power_roll_rate: f64,
    /// Roll-angle noise power [rad^2 s]: the paper's 3.5e-5 deg^2 s in SI.
    pub noise_power_roll_angle: f64,
    /// Roll-rate noise mean [rad/s]: the paper's 0.1 deg/s.
    pub noise_mean_roll_rate: f64,
    /// Roll-angle noise mean [rad]: the paper's 0.1 deg.
    pub noise_mean_roll_angle: f64,
    /// Yaw-rate noise power [(rad/s)^2 s] (default 0).
    pub noise_power_yaw_rate: f64,
    /// Yaw-rate noise mean [rad/s] (default 0).
    pub noise_mean_yaw_rate: f64,
    /// Lateral-acceleration noise power [(m/s^2)^2 s] (default 0).
    pub noise_power_lateral_acceleration: f64,
    /// Lateral-acceleration noise mean [m/s^2] (default 0).
    pub noise_mean_lateral_acceleration: f64,
    /// Sample-and-hold time of the noise [s] (0.01 s, the communication step).
    pub noise_sample_time: f64,
    /// Seed of the sensor noise.
    pub seed: i32,

    // ---- road and tyre roll (road.rs, loads.rs) ----
    /// The rear axle meets the road bank a wheelbase after the front axle (road.rs); false:
    /// both axles and the body get the front axle's bank at once (the plant before the
    /// delay existed).
    pub road_axle_delay: bool,
    /// Tyre roll compliance on: each axle rolls on its tyres, k_tj phi_aj = (t_w/2)(Fz_r -
    /// Fz_l) (loads.rs); false: rigid axles on the road (k_tf, k_tr unused).
    pub tyre_roll_compliance: bool,
}

/// The paper's noise PSD 3.5e-5 in deg units, converted to rad units (x (pi/180)^2).
pub const NOISE_POWER_SI: f64 = 3.5e-5 * DEG * DEG;

impl Params {
    /// The default parameter set (the default truck; profiles off).
    pub const DEFAULT: Params = Params {
        m_s: truck::M_S.default,
        m_uf: truck::M_UF.default,
        m_ur: truck::M_UR.default,
        i_xx: truck::I_XX.default,
        i_xz: truck::I_XZ.default,
        i_zz: truck::I_ZZ.default,
        h: truck::H.default,
        r: truck::R.default,
        h_u: truck::H_U.default,
        l_f: truck::L_F.default,
        l_r: truck::L_R.default,
        t_w: truck::T_W.default,
        c_f: truck::C_F.default,
        c_r: truck::C_R.default,
        k_f: truck::K_F.default,
        k_r: truck::K_R.default,
        b_f: truck::B_F.default,
        b_r: truck::B_R.default,
        k_tf: truck::K_TF.default,
        k_tr: truck::K_TR.default,
        mu: truck::MU.default,
        r_w: truck::R_W.default,
        j_w: truck::J_W.default,
        cx_norm: 10.0,
        f_roll: 0.006,
        c_y: truck::C_Y.default,
        s_w: truck::S_W.default,
        rho_air: truck::RHO_AIR.default,
        l_w: truck::L_W.default,
        h_w: truck::H_W.default,
        wind_beta_sat: 60.0 * DEG,
        vx0: 55.0 * KMH,
        speed_hold: true,
        speed_kp: 7000.0,
        speed_ki: 3500.0,
        drive_torque_max: 40e3,
        steer_max: 30.0 * DEG,
        steer_rate_max: 30.0 * DEG,
        steer_tau: 0.01,
        internal_step: 0.001,
        wind_profile: 0,
        wind_t0: 2.0,
        wind_v0: 220.0 * KMH,
        wind_amp: 55.0 * KMH,
        wind_freq: 0.25,
        bank_profile: 0,
        bank_t0: 0.0,
        bank_mean: 2.0 * DEG,
        bank_std: std::f64::consts::SQRT_2 * DEG,
        bank_rate: 2.0,
        bank_seed: 1,
        bank_rise: 1.0,
        driver_profile: 0,
        driver_t0: 2.0,
        driver_peak: 10.0 * DEG,
        driver_duration: 0.5,
        noise_power_roll_rate: NOISE_POWER_SI,
        noise_power_roll_angle: NOISE_POWER_SI,
        noise_mean_roll_rate: 0.1 * DEG,
        noise_mean_roll_angle: 0.1 * DEG,
        noise_power_yaw_rate: 0.0,
        noise_mean_yaw_rate: 0.0,
        noise_power_lateral_acceleration: 0.0,
        noise_mean_lateral_acceleration: 0.0,
        noise_sample_time: 0.01,
        seed: 1,
        road_axle_delay: true,
        tyre_roll_compliance: true,
    };

    /// Unsprung mass m_u = m_uf + m_ur [kg].
    pub fn m_u(&self) -> f64 {
        self.m_uf + self.m_ur
    }
    /// Total mass m = m_s + m_u [kg] (14193 kg by default).
    pub fn m(&self) -> f64 {
        self.m_s + self.m_u()
    }
    /// Wheelbase L = l_f + l_r [m].
    pub fn wheelbase(&self) -> f64 {
        self.l_f + self.l_r
    }
    /// Total suspension roll stiffness k_phi = k_f + k_r [N m/rad].
    pub fn k_phi(&self) -> f64 {
        self.k_f + self.k_r
    }
    /// Total suspension roll damping b_phi = b_f + b_r [N m s/rad].
    pub fn b_phi(&self) -> f64 {
        self.b_f + self.b_r
    }
    /// Static vertical load of one front wheel [N]: m g l_r / (2 L) (whole-vehicle CG).
    pub fn fz0_front(&self) -> f64 {
        self.m() * G * self.l_r / (2.0 * self.wheelbase())
    }
    /// Static vertical load of one rear wheel [N]: m g l_f / (2 L).
    pub fn fz0_rear(&self) -> f64 {
        self.m() * G * self.l_f / (2.0 * self.wheelbase())
    }

    /// Check the parameter set for physically impossible values (the FMI layer already
    /// checks the declared min/max; this checks relations between parameters).
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("m_s", self.m_s),
            ("I_xx", self.i_xx),
            ("I_zz", self.i_zz),
            ("l_f", self.l_f),
            ("l_r", self.l_r),
            ("t_w", self.t_w),
            ("C_f", self.c_f),
            ("C_r", self.c_r),
            ("mu", self.mu),
            ("R_w", self.r_w),
            ("J_w", self.j_w),
            ("Cx_norm", self.cx_norm),
            ("internal_step", self.internal_step),
            ("steer_tau", self.steer_tau),
            ("steer_rate_max", self.steer_rate_max),
            ("noise_sample_time", self.noise_sample_time),
            ("bank_rate", self.bank_rate),
            ("bank_rise", self.bank_rise),
            ("driver_duration", self.driver_duration),
            ("wind_beta_sat", self.wind_beta_sat),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("parameter {name} must be finite and > 0 (got {v})"));
            }
        }
        // Roll-mode mass matrix must be positive definite:
        // (I_xx + m_s h^2) I_zz > I_xz^2 (the mass matrix of dynamics::evaluate).
        if (self.i_xx + self.m_s * self.h * self.h) * self.i_zz <= self.i_xz * self.i_xz {
            return Err(
                "I_xz too large: the roll-yaw inertia matrix is not positive definite".into(),
            );
        }
        if self.steer_tau < self.internal_step {
            return Err(format!(
                "steer_tau = {} s must be >= internal_step = {} s (RK4 stability of the servo)",
                self.steer_tau, self.internal_step
            ));
        }
        // Compliant tyres: the axle roll phi_aj is a first-order state with time constant
        // b_j / (k_j + k_tj,eff) (loads.rs); it needs k_tj,eff > 0 (the tyres hold the axle
        // up against the weights that roll it) and a time constant of at least one internal
        // step (RK4 is stable to 2.8 steps per time constant; one keeps it accurate).
        if self.tyre_roll_compliance {
            let k_eff = crate::loads::tyre_roll_stiffness_eff(self);
            for (axle, k, b, k_t) in [
                ("front", self.k_f, self.b_f, k_eff[0]),
                ("rear", self.k_r, self.b_r, k_eff[1]),
            ] {
                if k_t.is_nan() || k_t <= 0.0 {
                    return Err(format!(
                        "{axle} tyre roll stiffness too small for tyre_roll_compliance (effective \
                         {k_t:.0} N m/rad after the weights' roll moment); raise k_t or switch \
                         tyre_roll_compliance off"
                    ));
                }
                if b.is_nan() || b < (k + k_t) * self.internal_step {
                    return Err(format!(
                        "{axle} suspension damping {b} N m s/rad too small for tyre_roll_compliance: \
                         the axle roll time constant b / (k + k_t) must be >= internal_step = {} s \
                         (needs b >= {:.0}); switch tyre_roll_compliance off for rigid axles",
                        self.internal_step,
                        (k + k_t) * self.internal_step
                    ));
                }
            }
        }
        if self.steer_tau > 0.5 {
            return Err(format!(
                "steer_tau = {} s is implausibly slow (max 0.5 s)",
                self.steer_tau
            ));
        }
        Ok(())
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::DEFAULT
    }
}
