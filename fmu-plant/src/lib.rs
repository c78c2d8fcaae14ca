//! TruckPlant: a nonlinear 8-DoF single-unit truck (longitudinal, lateral, yaw, roll and
//! four wheel spins) with Pacejka tyres, crosswind, road bank, brakes, wheel lift-off and
//! noisy sensors, as an FMI 2.0 co-simulation model (the README's interface contract).
//!
//! Plain Rust: the FMI C ABI lives in the `fmi2` crate; this crate implements
//! [`fmi2::Model`] for [`TruckPlant`]. Physics modules:
//! [`params`], [`tyre`], [`loads`], [`wind`], [`profiles`], [`road`], [`sensors`], [`dynamics`],
//! [`integrator`]; the FMI variable table is [`variables`], what its outputs depend on
//! [`structure`].
//!
//! Sign convention (the README's): x forward, y left, z up; phi right-hand
//! about x, so phi > 0 moves the sprung CG to -y. F_w > 0 pushes +y; theta > 0 gives
//! gravity a +g sin(theta) component along road +y. LTR = (Fz_right - Fz_left)/sum Fz.

pub mod dynamics;
pub mod integrator;
pub mod loads;
pub mod params;
pub mod profiles;
pub mod road;
pub mod sensors;
pub mod structure;
pub mod tyre;
pub mod variables;
pub mod wind;

fmi2::export_fmu!(TruckPlant);

use dynamics::State;
use fmi2::{InstanceInfo, Logger, Model, ModelResult};
use model_description::ModelDescription;
use params::Params;
use road::RoadHistory;
use sensors::{Channel, NoiseSpec};
use serde::{Deserialize, Serialize};

/// The inputs of the plant (held constant over a communication step).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Front road-wheel steer command [rad].
    pub delta_f: f64,
    /// Rear road-wheel steer command [rad].
    pub delta_r: f64,
    /// Brake torque rear-left [N m] (>= 0).
    pub brake_torque_rl: f64,
    /// Brake torque rear-right [N m] (>= 0).
    pub brake_torque_rr: f64,
    /// Lateral wind speed [m/s] (added to the profile).
    pub wind_speed: f64,
    /// Road bank [rad] (added to the profile).
    pub road_bank: f64,
}

/// The outputs of the plant at the last communication point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    pub ltr: f64,
    pub roll_angle: f64,
    pub roll_rate: f64,
    pub yaw_rate: f64,
    pub heading: f64,
    pub lateral_velocity: f64,
    pub lateral_acceleration: f64,
    pub x_pos: f64,
    pub y_pos: f64,
    pub longitudinal_velocity: f64,
    /// Unclamped vertical loads (fl, fr, rl, rr) [N].
    pub fz: (f64, f64, f64, f64),
    pub wheel_lift: bool,
    pub wind_force: f64,
    /// Bank under the front axle (input plus profile) [rad].
    pub bank_angle: f64,
    /// Bank under the rear axle (the front's a wheelbase earlier with `road_axle_delay`) [rad].
    pub bank_angle_rear: f64,
    /// Tyre roll of the front and rear axle relative to the road [rad] (0 with rigid tyres).
    pub axle_roll_front: f64,
    pub axle_roll_rear: f64,
    pub bank_accel: f64,
    pub delta_f_driver: f64,
    pub delta_f_actual: f64,
    pub delta_r_actual: f64,
    pub wind_speed_total: f64,
    pub drive_torque: f64,
    /// Body gyro roll rate (absolute roll rate p - theta') plus noise [rad/s].
    pub roll_rate_meas: f64,
    /// Suspension-height roll angle (body relative to the axles) plus noise [rad].
    pub roll_angle_meas: f64,
    /// Body gyro yaw rate (r cos phi) plus noise [rad/s].
    pub yaw_rate_meas: f64,
    /// Accelerometer specific force along the body's lateral axis plus noise [m/s^2].
    pub lateral_acceleration_meas: f64,
    /// Road-relative roll rate p plus the roll-rate noise [rad/s] (the former roll_rate_meas).
    pub roll_rate_rel_meas: f64,
    /// Kinematic a_y plus the lateral-acceleration noise [m/s^2] (the former
    /// lateral_acceleration_meas).
    pub lateral_acceleration_kin_meas: f64,
    /// True absolute (inertial) roll rate of the sprung body p - theta' [rad/s].
    pub roll_rate_abs: f64,
    /// True absolute roll angle of the sprung body phi - theta_c [rad].
    pub roll_angle_abs: f64,
    /// True roll of the body relative to the axles (mean of the two suspension
    /// deflections; noise-free roll_angle_meas) [rad].
    pub roll_angle_susp: f64,
    /// True lateral specific force at the IMU, body lateral axis [m/s^2].
    pub lateral_specific_force: f64,
}

/// The most internal integration steps one `fmi2DoStep` may take.
pub const MAX_SUBSTEPS_PER_STEP: f64 = 1e6;

/// The TruckPlant model instance.
#[derive(Debug, Serialize, Deserialize)]
pub struct TruckPlant {
    /// Parameters.
    pub p: Params,
    /// Inputs (held over a communication step).
    pub u: Inputs,
    /// Continuous state (indices in [`dynamics::ix`]).
    pub x: State,
    /// Current time [s].
    pub t: f64,
    /// Outputs at `t`.
    pub y: Outputs,
    /// The bank input the front axle met, for the rear axle (road.rs).
    pub road: RoadHistory,
    /// Scratch for the next step's history (a step is transactional: `road` changes only when
    /// the step succeeds); kept so that stepping does not allocate. Not part of the state.
    #[serde(skip)]
    road_next: RoadHistory,
}

/// `Clone` by hand for `clone_from`: it copies into the destination's buffers (the FMI layer
/// refreshes its step backup with it before every step, see `fmi2::Model`), so that
/// `fmi2DoStep` does not allocate; the derived one would clone the road history every time.
impl Clone for TruckPlant {
    fn clone(&self) -> Self {
        // the history with its working capacity, so that a later `clone_from` into this copy
        // does not grow it
        let mut road = RoadHistory::with_full_capacity();
        road.copy_from(&self.road);
        TruckPlant {
            p: self.p,
            u: self.u,
            x: self.x,
            t: self.t,
            y: self.y,
            road,
            road_next: self.road_next.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        // every field named: a new one does not compile until it is copied here
        let TruckPlant {
            p,
            u,
            x,
            t,
            y,
            road,
            road_next: _, // scratch, not state: the destination keeps its own
        } = source;
        self.p = *p;
        self.u = *u;
        self.x = *x;
        self.t = *t;
        self.y = *y;
        self.road.copy_from(road);
    }
}

impl TruckPlant {
    /// A plant with the given parameters, not yet initialised.
    pub fn with_params(p: Params) -> Self {
        TruckPlant {
            p,
            u: Inputs::default(),
            x: [0.0; dynamics::NX],
            t: 0.0,
            y: Outputs::default(),
            road: RoadHistory::default(),
            road_next: RoadHistory::default(),
        }
    }

    /// Parameters are final: validate them, set the initial state (straight running at
    /// vx0) and compute the outputs at `start_time`.
    pub fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.p.validate()?;
        if !start_time.is_finite() {
            return Err(format!("start time must be finite (got {start_time})"));
        }
        self.t = start_time;
        self.x = dynamics::initial_state(&self.p);
        self.road = RoadHistory::with_full_capacity();
        self.road_next = RoadHistory::with_full_capacity();
        self.update_outputs()
    }

    /// Advance by h (> 0) with the inputs held; outputs at the new time.
    pub fn step(&mut self, h: f64) -> Result<(), String> {
        let u = self.u;
        for (name, v) in [
            ("delta_f", u.delta_f),
            ("delta_r", u.delta_r),
            ("brake_torque_rl", u.brake_torque_rl),
            ("brake_torque_rr", u.brake_torque_rr),
            ("wind_speed", u.wind_speed),
            ("road_bank", u.road_bank),
        ] {
            if !v.is_finite() {
                return Err(format!("input {name} is not finite ({v})"));
            }
        }
        let mut x = self.x;
        // From here on the front axle meets this step's bank input (road.rs).
        self.road_next.copy_from(&self.road);
        self.road_next
            .push(x[dynamics::ix::S], u.road_bank, self.p.wheelbase());
        integrator::advance(&self.p, &u, &self.road_next, self.t, h, &mut x)?;
        let t_new = self.t + h;
        // road <- the new history; road_next keeps the old one until the outputs are computed
        std::mem::swap(&mut self.road, &mut self.road_next);
        let old = (self.x, self.t, self.y);
        self.x = x;
        self.t = t_new;
        if let Err(e) = self.update_outputs() {
            (self.x, self.t, self.y) = old;
            std::mem::swap(&mut self.road, &mut self.road_next);
            return Err(e);
        }
        Ok(())
    }

    fn noise(&self, power: f64, mean: f64) -> NoiseSpec {
        NoiseSpec {
            power,
            mean,
            sample_time: self.p.noise_sample_time,
            seed: self.p.seed,
        }
    }

    /// Outputs at (t, x): true values from one evaluation of the equations of motion,
    /// sensors with their noise.
    fn update_outputs(&mut self) -> Result<(), String> {
        let p = &self.p;
        let x = &self.x;
        let t = self.t;
        let ev = dynamics::evaluate(p, &self.u, &self.road, t, x)?;
        use dynamics::ix;
        let fz = ev.loads.fz;
        let mut y = Outputs {
            ltr: ev.loads.ltr,
            roll_angle: x[ix::PHI],
            roll_rate: x[ix::P],
            yaw_rate: x[ix::R],
            heading: x[ix::PSI],
            lateral_velocity: x[ix::VY],
            lateral_acceleration: ev.a_y,
            x_pos: x[ix::X],
            y_pos: x[ix::Y],
            longitudinal_velocity: x[ix::VX],
            fz: (fz[0], fz[1], fz[2], fz[3]),
            wheel_lift: ev.loads.wheel_lift(),
            wind_force: ev.f_w,
            bank_angle: ev.banks.front.0,
            bank_angle_rear: ev.banks.rear.0,
            axle_roll_front: x[ix::PHI_AF],
            axle_roll_rear: x[ix::PHI_AR],
            bank_accel: ev.banks.front.2,
            delta_f_driver: ev.delta_driver,
            delta_f_actual: x[ix::DF],
            delta_r_actual: x[ix::DR],
            wind_speed_total: ev.v_w,
            drive_torque: ev.drive_torque,
            ..Default::default()
        };
        // Body-fixed sensors (sensors::body_sensors derives each reading).
        let body = sensors::body_sensors(&sensors::BodyMotion {
            phi: x[ix::PHI],
            p: x[ix::P],
            r: x[ix::R],
            a_y: ev.a_y,
            theta: ev.banks.body.0,
            theta_dot: ev.banks.body.1,
            phi_susp: 0.5 * (ev.susp[0] + ev.susp[1]),
        });
        y.roll_rate_abs = body.roll_rate;
        y.roll_angle_abs = body.roll_angle_abs;
        y.roll_angle_susp = body.roll_angle_rel;
        y.lateral_specific_force = body.specific_force_y;
        let roll_rate_noise = self.noise(p.noise_power_roll_rate, p.noise_mean_roll_rate);
        let lat_noise = self.noise(
            p.noise_power_lateral_acceleration,
            p.noise_mean_lateral_acceleration,
        );
        y.roll_rate_meas = roll_rate_noise.measure(Channel::RollRate, t, body.roll_rate);
        y.roll_rate_rel_meas = roll_rate_noise.measure(Channel::RollRate, t, y.roll_rate);
        y.roll_angle_meas = self
            .noise(p.noise_power_roll_angle, p.noise_mean_roll_angle)
            .measure(Channel::RollAngle, t, body.roll_angle_rel);
        y.yaw_rate_meas = self
            .noise(p.noise_power_yaw_rate, p.noise_mean_yaw_rate)
            .measure(Channel::YawRate, t, body.yaw_rate);
        y.lateral_acceleration_meas =
            lat_noise.measure(Channel::LateralAcceleration, t, body.specific_force_y);
        y.lateral_acceleration_kin_meas =
            lat_noise.measure(Channel::LateralAcceleration, t, y.lateral_acceleration);
        let finite = [
            y.ltr,
            y.lateral_acceleration,
            y.wind_force,
            y.bank_angle,
            y.bank_accel,
            y.roll_rate_meas,
            y.roll_angle_meas,
            y.yaw_rate_meas,
            y.lateral_acceleration_meas,
            y.roll_rate_rel_meas,
            y.lateral_acceleration_kin_meas,
            y.roll_rate_abs,
            y.roll_angle_abs,
            y.lateral_specific_force,
            y.roll_angle_susp,
            y.bank_angle_rear,
            fz[0],
            fz[1],
            fz[2],
            fz[3],
        ];
        if finite.iter().chain(x.iter()).any(|v| !v.is_finite()) {
            return Err(format!("outputs are not finite at t = {t}"));
        }
        self.y = y;
        Ok(())
    }
}

impl Model for TruckPlant {
    fn model_description() -> ModelDescription {
        variables::model_description()
    }

    fn new(_info: &InstanceInfo) -> Self {
        Self::with_params(Params::DEFAULT)
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        variables::ROWS.get_real(self, vr)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult {
        variables::ROWS.set_real(self, vr, value)
    }

    fn get_integer(&self, vr: u32) -> Option<i32> {
        variables::ROWS.get_integer(self, vr)
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult {
        variables::ROWS.set_integer(self, vr, value)
    }

    fn get_boolean(&self, vr: u32) -> Option<bool> {
        variables::ROWS.get_boolean(self, vr)
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult {
        variables::ROWS.set_boolean(self, vr, value)
    }

    fn exit_initialization(&mut self, start_time: f64, _log: &mut dyn Logger) -> ModelResult {
        self.initialize(start_time)
    }

    /// At most [`MAX_SUBSTEPS_PER_STEP`] internal RK4 steps per communication step (1000 s
    /// at the default 1 ms, a few seconds of wall time): a larger `h` is refused, not run.
    fn max_step_size(&self) -> f64 {
        MAX_SUBSTEPS_PER_STEP * self.p.internal_step
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Logger) -> ModelResult {
        if (t - self.t).abs() > 1e-9 * (1.0 + t.abs()) {
            return Err(format!(
                "communication point {t} differs from the model time {}",
                self.t
            ));
        }
        self.t = t;
        self.step(h)
    }
}
