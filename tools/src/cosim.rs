//! A small co-simulation driver for Rust tests and tools: couples any plant model `P`
//! (`fmi2::Model`, e.g. `fmu_plant::TruckPlant`) with the [`RolloverController`] through their
//! variable tables, by name, exactly as the fmpy harness and the README's "Coupling" do: Jacobi at
//! a fixed communication step, each model's inputs set from the other's outputs at t_k, then
//! both step to t_k + h. No FFI: the models are driven through the `fmi2::Model` trait. The
//! coupling map, the scenarios and the metric parameters come from the closed-loop contract
//! ([`crate::contract`], `contract/closed_loop.json`), which the fmpy harness reads too.
//!
//! (Generic over the plant type; the tests and tools of this crate run it with
//! `fmu_plant::TruckPlant`.)

use crate::contract::{contract, scenario, Links, Params, Profile};
use fmi2::{InstanceInfo, LogLevel, Logger, Model};
use fmu_controller::RolloverController;
use model_description::{ModelDescription, VarType};
use std::sync::LazyLock;
use std::time::Instant;

/// A logger that keeps the messages.
#[derive(Default)]
pub struct VecLogger(pub Vec<(LogLevel, String)>);

impl Logger for VecLogger {
    fn log(&mut self, level: LogLevel, msg: &str) {
        self.0.push((level, msg.to_string()));
    }
}

/// A parameter or start value by name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Int(i32),
    Bool(bool),
}

fn vr(md: &ModelDescription, name: &str) -> Result<(u32, VarType), String> {
    md.by_name(name)
        .map(|v| (v.value_reference, v.var_type.clone()))
        .ok_or_else(|| format!("{}: no variable named {name}", md.model_name))
}

fn set<M: Model>(m: &mut M, md: &ModelDescription, name: &str, v: Value) -> Result<(), String> {
    let (r, ty) = vr(md, name)?;
    match (ty, v) {
        (VarType::Real { .. }, Value::Real(x)) => m.set_real(r, x),
        (VarType::Integer { .. }, Value::Int(x)) => m.set_integer(r, x),
        (VarType::Boolean { .. }, Value::Bool(x)) => m.set_boolean(r, x),
        (t, v) => Err(format!("{name}: {v:?} does not fit the type {t:?}")),
    }
}

fn links(l: &'static Links) -> Vec<(&'static str, &'static str)> {
    l.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect()
}

/// The plant -> controller couplings of the README (contract: `coupling.plant_to_controller`).
pub static PLANT_TO_CTRL: LazyLock<Vec<(&'static str, &'static str)>> =
    LazyLock::new(|| links(&contract().coupling.plant_to_controller));
/// The couplings of the road-relative roll rate and the kinematic lateral acceleration, for the
/// observer models that assume those sensors (`obs_model` 0, the paper's, and 1): the plant's
/// `roll_rate_meas` and `lateral_acceleration_meas` are a truck's IMU readings (body gyro,
/// specific force), its `roll_rate_rel_meas` and `lateral_acceleration_kin_meas` the old ones
/// (contract: `coupling.road_relative_sensors`).
pub static ROAD_RELATIVE_SENSORS: LazyLock<Vec<(&'static str, &'static str)>> =
    LazyLock::new(|| {
        links(
            &contract()
                .coupling
                .road_relative_sensors
                .plant_to_controller,
        )
    });

/// The plant -> controller couplings for a controller configured with `ctrl`: the truck's
/// sensors, or the road-relative ones when `obs_model` is one of the contract's
/// `road_relative_sensors.obs_models` ([`ROAD_RELATIVE_SENSORS`]).
pub fn plant_to_ctrl_for(ctrl: &[(&'static str, Value)]) -> Vec<(&'static str, &'static str)> {
    let obs_model = ctrl
        .iter()
        .rev()
        .find(|(n, _)| *n == "obs_model")
        .map(|(_, v)| *v);
    let models = &contract().coupling.road_relative_sensors.obs_models;
    let road_relative = matches!(obs_model, Some(Value::Int(m)) if models.contains(&m));
    PLANT_TO_CTRL
        .iter()
        .map(|&(a, b)| {
            let alt = ROAD_RELATIVE_SENSORS.iter().find(|(_, c)| *c == b);
            match alt {
                Some(&(legacy, _)) if road_relative => (legacy, b),
                _ => (a, b),
            }
        })
        .collect()
}

/// The controller -> plant couplings (contract: `coupling.controller_to_plant`).
pub static CTRL_TO_PLANT: LazyLock<Vec<(&'static str, &'static str)>> =
    LazyLock::new(|| links(&contract().coupling.controller_to_plant));

/// The communication step of the contract [s] (Jacobi).
pub fn communication_step() -> f64 {
    contract().coupling.communication_step_s
}

/// A run's configuration.
#[derive(Debug, Clone)]
pub struct Setup {
    pub plant: Vec<(&'static str, Value)>,
    pub ctrl: Vec<(&'static str, Value)>,
    pub h: f64,
    pub t_end: f64,
    /// Lateral reference for the controller's Y_ref input.
    pub y_ref: fn(f64) -> f64,
}

/// Time series of a run, sampled at every communication point (after the step).
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub t: Vec<f64>,
    /// (name, values) of the recorded plant outputs.
    pub plant: Vec<(&'static str, Vec<f64>)>,
    /// (name, values) of the recorded controller outputs.
    pub ctrl: Vec<(&'static str, Vec<f64>)>,
    /// Wall-clock time of each controller do_step [s].
    pub ctrl_step_s: Vec<f64>,
    /// Solver status per step.
    pub solver_status: Vec<i32>,
    /// Interior-point iterations of the last MPC solve, per step (0: certified without Clarabel).
    pub solver_iterations: Vec<i32>,
    pub log: Vec<String>,
}

impl Trace {
    pub fn plant(&self, name: &str) -> &[f64] {
        self.plant
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.as_slice())
            .unwrap_or(&[])
    }
    /// Communication points at which a wheel is off the ground (a recorded vertical load
    /// `Fz_*` at or below zero: the plant's `wheel_lift`).
    pub fn lift_points(&self) -> usize {
        let fz: Vec<&[f64]> = ["Fz_fl", "Fz_fr", "Fz_rl", "Fz_rr"]
            .iter()
            .map(|n| self.plant(n))
            .collect();
        (0..self.t.len())
            .filter(|&i| fz.iter().any(|f| f.get(i).is_some_and(|v| *v <= 0.0)))
            .count()
    }

    pub fn ctrl(&self, name: &str) -> &[f64] {
        self.ctrl
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.as_slice())
            .unwrap_or(&[])
    }
}

/// Plant outputs recorded in a [`Trace`].
pub const PLANT_RECORD: [&str; 14] = [
    "LTR",
    "Fz_fl",
    "Fz_fr",
    "Fz_rl",
    "Fz_rr",
    "roll_angle",
    "yaw_rate",
    "heading",
    "Y",
    "wind_force",
    "bank_angle",
    "longitudinal_velocity",
    "delta_f_actual",
    "lateral_acceleration",
];
/// Controller outputs recorded in a [`Trace`].
pub const CTRL_RECORD: [&str; 9] = [
    "delta_f_cmd",
    "delta_r_cmd",
    "brake_torque_rl_cmd",
    "brake_torque_rr_cmd",
    "wind_force_est",
    "bank_angle_est",
    "bank_accel_est",
    "LTR_est",
    "solve_time",
];

/// The two coupled models, stepped one communication step at a time.
pub struct Coupled<P: Model> {
    pub plant: P,
    pub ctrl: RolloverController,
    pub t: f64,
    pub h: f64,
    pub log: VecLogger,
    y_ref: fn(f64) -> f64,
    p2c: Vec<(u32, u32)>,
    c2p: Vec<(u32, u32)>,
    yref_vr: u32,
}

impl<P: Model> Coupled<P> {
    /// Instantiate, set the parameters, initialize both models at t = 0.
    pub fn new(s: &Setup) -> Result<Coupled<P>, String> {
        let info = InstanceInfo {
            instance_name: "cosim".into(),
            resource_location: String::new(),
        };
        let pmd = P::model_description();
        let cmd = RolloverController::model_description();
        let mut plant = P::new(&info);
        let mut ctrl = RolloverController::new(&info);
        for (n, v) in &s.plant {
            set(&mut plant, &pmd, n, *v)?;
        }
        for (n, v) in &s.ctrl {
            set(&mut ctrl, &cmd, n, *v)?;
        }
        let p2c: Vec<(u32, u32)> = plant_to_ctrl_for(&s.ctrl)
            .iter()
            .map(|(a, b)| Ok((vr(&pmd, a)?.0, vr(&cmd, b)?.0)))
            .collect::<Result<_, String>>()?;
        let c2p: Vec<(u32, u32)> = CTRL_TO_PLANT
            .iter()
            .map(|(a, b)| Ok((vr(&cmd, a)?.0, vr(&pmd, b)?.0)))
            .collect::<Result<_, String>>()?;
        let mut c = Coupled {
            plant,
            ctrl,
            t: 0.0,
            h: s.h,
            log: VecLogger::default(),
            y_ref: s.y_ref,
            p2c,
            c2p,
            yref_vr: vr(&cmd, &contract().coupling.reference_input)?.0,
        };
        c.plant.exit_initialization(0.0, &mut c.log)?;
        // the controller's inputs at t0 come from the initialized plant
        c.plant_to_ctrl()?;
        c.ctrl.exit_initialization(0.0, &mut c.log)?;
        Ok(c)
    }

    fn plant_to_ctrl(&mut self) -> Result<(), String> {
        for &(a, b) in &self.p2c {
            let v = self.plant.get_real(a).ok_or("plant output missing")?;
            self.ctrl.set_real(b, v)?;
        }
        self.ctrl.set_real(self.yref_vr, (self.y_ref)(self.t))
    }

    /// One Jacobi communication step; returns the controller's do_step wall time [s].
    pub fn step(&mut self) -> Result<f64, String> {
        self.plant_to_ctrl()?;
        for &(a, b) in &self.c2p {
            let v = self.ctrl.get_real(a).ok_or("controller output missing")?;
            self.plant.set_real(b, v)?;
        }
        self.plant.do_step(self.t, self.h, &mut self.log)?;
        let t0 = Instant::now();
        self.ctrl.do_step(self.t, self.h, &mut self.log)?;
        let dt = t0.elapsed().as_secs_f64();
        self.t += self.h;
        Ok(dt)
    }
}

/// A parameter list of the contract as (name, value) pairs.
pub fn named(p: &'static Params) -> Vec<(&'static str, Value)> {
    p.pairs()
}

/// The paper's sensor noise (sec. 3.5) read in degrees, in the plant's SI parameters: mean
/// 0.1 deg (deg/s), power 3.5e-5 deg^2 s, sample time 0.01 s, seed 1 (contract: `sensor_noise.paper`).
pub fn paper_sensor_noise() -> Vec<(&'static str, Value)> {
    match contract().sensor_noise.get("paper") {
        Some(n) => named(&n.plant),
        None => panic!(
            "{}: no sensor_noise \"paper\"",
            crate::contract::CONTRACT_PATH
        ),
    }
}

/// A scenario's plant parameters: its sensor noise, then its disturbances (contract:
/// `scenarios.NAME.sensor_noise` and `.plant`).
pub fn scenario_plant(name: &str) -> Vec<(&'static str, Value)> {
    let s = scenario(name);
    let mut p = named(contract().noise_of(s));
    p.extend(named(&s.plant));
    p
}

/// S1's disturbance as plant profile parameters (contract `scenarios.S1.plant`, the scenarios of
/// docs/results.md): a 220 km/h step crosswind from t = 2 s.
pub fn s1_disturbances() -> Vec<(&'static str, Value)> {
    named(&scenario("S1").plant)
}

/// S3's disturbances and driver (contract `scenarios.S3.plant`, the scenarios of docs/results.md):
/// a 36 km/h step wind and a 10 deg bank (the plant's quintic step over 1 s) from t = 0, the
/// driver's 10 deg front-steer pulse of 0.5 s at t = 2 s. The controller runs ARS+DBC
/// (`actuation` 2) and tracks [`s3_y_ref`].
pub fn s3_disturbances() -> Vec<(&'static str, Value)> {
    named(&scenario("S3").plant)
}

static S3_Y_REF: LazyLock<Profile> = LazyLock::new(|| scenario("S3").y_ref);
static S3_Y_REF_FAST: LazyLock<Profile> =
    LazyLock::new(|| match scenario("S3").y_ref_variants.get("fast") {
        Some(p) => *p,
        None => panic!(
            "{}: scenarios.S3 has no y_ref_variants.fast",
            crate::contract::CONTRACT_PATH
        ),
    });

/// S3's lateral reference (contract `scenarios.S3.y_ref`): a minimum-jerk (quintic) transition
/// 0 -> 10 m over 0.5-5.5 s (peak lateral acceleration 2.3 m/s^2).
pub fn s3_y_ref(t: f64) -> f64 {
    S3_Y_REF.eval(t)
}

/// A faster lane change (contract `scenarios.S3.y_ref_variants.fast`): a raised cosine 0 -> 10 m
/// over 0.5-3.5 s (peak lateral acceleration 5.5 m/s^2): more than the truck can follow on S3's
/// bank without lifting a wheel.
pub fn s3_y_ref_fast(t: f64) -> f64 {
    S3_Y_REF_FAST.eval(t)
}

/// S2's disturbances as plant profile parameters (contract `scenarios.S2.plant`, the scenarios of
/// docs/results.md) with the bank's seed `bank_seed`: sine wind 165 +- 55 km/h at 0.25 Hz and the
/// random bank (mean 2 deg, variance 2 deg^2, 2 Hz), both from t = 2 s.
pub fn s2_disturbances(bank_seed: i32) -> Vec<(&'static str, Value)> {
    named(&scenario("S2").plant)
        .into_iter()
        .map(|(n, v)| match n {
            "bank_seed" => (n, Value::Int(bank_seed)),
            _ => (n, v),
        })
        .collect()
}

/// The Q-filters of a scenario's paper rows for `controller` (0 OFF, 1 LQC, 2 MPC; contract
/// `scenarios.NAME.paper_qfilters`); empty where the scenario has none (the controller's defaults).
pub fn paper_qfilters(scenario_name: &str, controller: i32) -> Vec<(&'static str, Value)> {
    let kind = match controller {
        0 => "off",
        1 => "lqc",
        _ => "mpc",
    };
    scenario(scenario_name)
        .paper_qfilters
        .get(kind)
        .map(named)
        .unwrap_or_default()
}

/// S2's Q-filters (eqs. 50-51): LQC (`controller` 1) wind 1.2/0.02 s, bank and P_b 1.1/0.01 s;
/// MPC wind 1.1/0.02 s, bank and P_b 1/0.01 s.
pub fn s2_qfilters(controller: i32) -> Vec<(&'static str, Value)> {
    paper_qfilters("S2", if controller == 1 { 1 } else { 2 })
}

/// Run the coupled models from t = 0 to `t_end`.
pub fn run<P: Model>(s: &Setup) -> Result<Trace, String> {
    let pmd = P::model_description();
    let cmd = RolloverController::model_description();
    let mut c = Coupled::<P>::new(s)?;
    let rec_p: Vec<(&'static str, u32)> = PLANT_RECORD
        .iter()
        .map(|n| Ok((*n, vr(&pmd, n)?.0)))
        .collect::<Result<_, String>>()?;
    let rec_c: Vec<(&'static str, u32)> = CTRL_RECORD
        .iter()
        .map(|n| Ok((*n, vr(&cmd, n)?.0)))
        .collect::<Result<_, String>>()?;
    let status_vr = vr(&cmd, "solver_status")?.0;
    let iter_vr = vr(&cmd, "solver_iterations")?.0;
    let mut tr = Trace {
        plant: rec_p.iter().map(|(n, _)| (*n, Vec::new())).collect(),
        ctrl: rec_c.iter().map(|(n, _)| (*n, Vec::new())).collect(),
        ..Default::default()
    };
    let n = (s.t_end / s.h).round() as usize;
    for _ in 0..n {
        let dt = c.step()?;
        tr.ctrl_step_s.push(dt);
        tr.t.push(c.t);
        for (i, (_, r)) in rec_p.iter().enumerate() {
            tr.plant[i].1.push(c.plant.get_real(*r).unwrap_or(f64::NAN));
        }
        for (i, (_, r)) in rec_c.iter().enumerate() {
            tr.ctrl[i].1.push(c.ctrl.get_real(*r).unwrap_or(f64::NAN));
        }
        tr.solver_status
            .push(c.ctrl.get_integer(status_vr).unwrap_or(0));
        tr.solver_iterations
            .push(c.ctrl.get_integer(iter_vr).unwrap_or(0));
    }
    tr.log = c.log.0.into_iter().map(|(_, m)| m).collect();
    Ok(tr)
}

/// Summary figures of a run with its disturbance from `t_on`, defined as python/truckroll/metrics.py
/// defines them for docs/results.md (one definition, two languages; the Trace holds the samples
/// after each step, the harness also the one at t = 0, where LTR is 0).
#[derive(Debug, Clone, Copy)]
pub struct Metrics {
    /// max |LTR| over the whole run.
    pub peak_abs_ltr: f64,
    /// mean |LTR| over t >= t_on.
    pub mean_abs_ltr: f64,
    /// Time from t_on to the first sample after which |LTR| < `ltr_band` to the end, that final
    /// stretch lasting at least `settle_hold_s` (contract `metrics`); the post-onset length when
    /// it does not settle so.
    pub settling_s: f64,
    pub settled: bool,
    pub peak_abs_steer_deg: f64,
    pub final_ltr: f64,
    /// Largest LTR excursion after t_on in the direction the disturbance pushes it.
    pub overshoot: f64,
    /// mean |F_w_hat - F_w| / max(mean |F_w|, `wind_force_floor_n`) over t >= t_on + `obs_settle_s`.
    pub wind_force_rel_err: f64,
}

/// [`metrics_with`] for S1 and S2, whose +y wind and bank push LTR < 0.
pub fn metrics(tr: &Trace, t_on: f64) -> Metrics {
    metrics_with(tr, t_on, Some(-1.0))
}

/// The figures of a run; `push_sign` the sign of the LTR the disturbance causes (None: the sign
/// of the largest |LTR| after t_on, as the harness does for S3).
pub fn metrics_with(tr: &Trace, t_on: f64, push_sign: Option<f64>) -> Metrics {
    let mp = contract().metrics;
    let ltr = tr.plant("LTR");
    let on: Vec<usize> = (0..tr.t.len())
        .filter(|&i| tr.t[i] >= t_on - 1e-12)
        .collect();
    let peak = ltr.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let mean = on.iter().map(|&i| ltr[i].abs()).sum::<f64>() / on.len().max(1) as f64;
    let span = on.last().map_or(0.0, |&i| tr.t[i] - t_on);
    let last_out = on.iter().rev().find(|&&i| ltr[i].abs() >= mp.ltr_band);
    let (settling_s, settled) = match last_out {
        None => (0.0, !on.is_empty() && span >= mp.settle_hold_s),
        Some(&i) if i + 1 < tr.t.len() => {
            let t_in = tr.t[i + 1];
            if tr.t[tr.t.len() - 1] - t_in < mp.settle_hold_s - 1e-9 {
                (span, false)
            } else {
                (t_in - t_on, true)
            }
        }
        _ => (span, false),
    };
    let steer = tr.ctrl("delta_f_cmd");
    let peak_steer = steer
        .iter()
        .map(|x| x.abs())
        .fold(0.0, f64::max)
        .to_degrees();
    let dir = match push_sign {
        Some(s) => 1f64.copysign(s),
        None => on
            .iter()
            .map(|&i| ltr[i])
            .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a })
            .signum(),
    };
    let overshoot = on.iter().map(|&i| dir * ltr[i]).fold(0.0, f64::max);
    let fw = tr.plant("wind_force");
    let fwh = tr.ctrl("wind_force_est");
    let mut win: Vec<usize> = on
        .iter()
        .cloned()
        .filter(|&i| tr.t[i] >= t_on + mp.obs_settle_s - 1e-12)
        .collect();
    if win.is_empty() {
        win = on.clone();
    }
    let n = win.len().max(1) as f64;
    let num: f64 = win.iter().map(|&i| (fwh[i] - fw[i]).abs()).sum::<f64>() / n;
    let den: f64 = (win.iter().map(|&i| fw[i].abs()).sum::<f64>() / n).max(mp.wind_force_floor_n);
    Metrics {
        peak_abs_ltr: peak,
        mean_abs_ltr: mean,
        settling_s,
        settled,
        peak_abs_steer_deg: peak_steer,
        final_ltr: *ltr.last().unwrap_or(&0.0),
        overshoot,
        wind_force_rel_err: num / den,
    }
}
