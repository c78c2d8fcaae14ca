//! RolloverController: disturbance observer (DOB), disturbance-rejection compensation (DRC) with
//! Q-filters, LQC or MPC, as an FMI 2.0 co-simulation model (`fmi2::Model`), exported as the
//! FMU `RolloverController` by `fmi2::export_fmu!`.
//!
//! Module map:
//! - [`variables`]: the variable table (the README's interface), [`settings`]: the parameters read at init,
//!   [`vehicle`]: the internal model's vehicle parameters;
//! - [`linear_model`]: lateral-yaw-roll single-track model with the eq. 19 LTR output
//!   (paper eqs. 20-24, re-derived), [`c2d`]: zero-order-hold discretization;
//! - [`place`]: multi-output pole placement (KNV), [`observer`]: the DOB (eqs. 25-30) and the
//!   P_b filter;
//! - [`qfilter`] (eq. 43) and [`drc`] (eqs. 38/40): the compensation;
//! - [`dare`] + [`lqc`]: LQ control with integral action (eqs. 31-37);
//! - [`mpc`] (eqs. 39-42, 44-47, Clarabel; written by the MPC module's author);
//! - [`controller`]: the sampled loop (observer every step, controller every Ts, ZOH, limits,
//!   gain scheduling, steering actuator model);
//! - [`cosim`]: a Rust co-simulation driver for tests and tools (generic over the plant type).
//!
//! Timing and the full design are documented in [`controller`].

pub mod abs_roll;
pub mod c2d;
pub mod controller;
pub mod cosim;
pub mod dare;
pub mod drc;
pub mod inplace;
pub mod kalman;
pub mod linear_model;
pub mod lqc;
pub mod monitor;
pub mod mpc;
pub mod observer;
pub mod place;
pub mod qfilter;
pub mod settings;
pub mod variables;
pub mod vehicle;

fmi2::export_fmu!(RolloverController);

use controller::{Controller, Measurements};
use fmi2::{InstanceInfo, LogLevel, Logger, Model, ModelResult};
use model_description::ModelDescription;
use serde::{Deserialize, Serialize};
use settings::Settings;
use variables::{BOOL_BASE, I, INT_BASE, N_BOOL, N_INT, N_REAL, R};

/// The RolloverController FMU model: the variable storage and, after initialization, the
/// running [`controller::Controller`].
#[derive(Serialize, Deserialize)]
pub struct RolloverController {
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
    ctrl: Option<Controller>,
}

/// `Clone` by hand for `clone_from`: it copies into the destination's buffers (the FMI layer
/// refreshes its step backup with it before every step, see `fmi2::Model`), so that
/// `fmi2DoStep` does not allocate.
impl Clone for RolloverController {
    fn clone(&self) -> Self {
        RolloverController {
            reals: self.reals.clone(),
            ints: self.ints.clone(),
            bools: self.bools.clone(),
            ctrl: self.ctrl.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        let RolloverController {
            reals,
            ints,
            bools,
            ctrl,
        } = source;
        self.reals.clone_from(reals);
        self.ints.clone_from(ints);
        self.bools.clone_from(bools);
        self.ctrl.clone_from(ctrl);
    }
}

/// Send `msg` to the log, formatted on the stack (a message longer than the buffer is formatted
/// on the heap): logging an event does not allocate.
fn log_display(log: &mut dyn Logger, level: LogLevel, msg: &dyn std::fmt::Display) {
    use std::fmt::Write;
    let mut text = heapless::String::<1024>::new();
    if write!(text, "{msg}").is_ok() {
        log.log(level, &text);
    } else {
        log.log(level, &msg.to_string());
    }
}

impl RolloverController {
    fn r(&self, id: R) -> f64 {
        self.reals[id as usize]
    }
    fn set_r(&mut self, id: R, v: f64) {
        self.reals[id as usize] = v;
    }

    /// The running controller (after initialization).
    pub fn controller(&self) -> Option<&Controller> {
        self.ctrl.as_ref()
    }

    fn measurements(&self) -> Measurements {
        Measurements {
            roll_rate: self.r(R::RollRateMeas),
            roll_angle: self.r(R::RollAngleMeas),
            yaw_rate: self.r(R::YawRateMeas),
            lat_acc: self.r(R::LatAccMeas),
            y_pos: self.r(R::YMeas),
            heading: self.r(R::HeadingMeas),
            vx: self.r(R::Vx),
            delta_f_driver: self.r(R::DeltaFDriver),
            y_ref: self.r(R::YRef),
        }
    }

    /// Copy the controller's outputs into the variable storage.
    fn publish(&mut self) {
        let Some(o) = self.ctrl.as_ref().map(|c| *c.outputs()) else {
            return;
        };
        self.set_r(R::DeltaFCmd, o.delta_f);
        self.set_r(R::DeltaRCmd, o.delta_r);
        self.set_r(R::BrakeRlCmd, o.t_rl);
        self.set_r(R::BrakeRrCmd, o.t_rr);
        self.set_r(R::WindForceEst, o.w_hat[0]);
        self.set_r(R::BankAngleEst, o.w_hat[1]);
        self.set_r(R::BankAccelEst, o.w_hat[2]);
        self.set_r(R::LtrEst, o.ltr_est);
        self.set_r(R::SolveTime, o.solve_time);
        for (id, v) in [
            (I::SolverStatus, o.solver_status),
            (I::SolverIterations, o.solver_iterations),
            (I::SensorFault, o.sensor_fault),
        ] {
            if let Some(x) = self.ints.get_mut(id as usize) {
                *x = v;
            }
        }
        if let Some(x) = self.bools.get_mut(variables::Bo::Active as usize) {
            *x = o.active;
        }
    }
}

impl Model for RolloverController {
    fn model_description() -> ModelDescription {
        variables::model_description()
    }

    fn new(_info: &InstanceInfo) -> Self {
        RolloverController {
            reals: variables::real_starts(),
            ints: variables::int_starts(),
            bools: variables::bool_starts(),
            ctrl: None,
        }
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        self.reals.get(vr as usize).copied()
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult {
        match self.reals.get_mut(vr as usize) {
            Some(x) => {
                *x = value;
                Ok(())
            }
            None => Err(format!("value reference {vr} is not a Real")),
        }
    }

    fn get_integer(&self, vr: u32) -> Option<i32> {
        let i = vr.checked_sub(INT_BASE)? as usize;
        (i < N_INT).then(|| self.ints[i])
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult {
        match vr.checked_sub(INT_BASE).map(|i| i as usize) {
            Some(i) if i < N_INT => {
                self.ints[i] = value;
                Ok(())
            }
            _ => Err(format!("value reference {vr} is not an Integer")),
        }
    }

    fn get_boolean(&self, vr: u32) -> Option<bool> {
        let i = vr.checked_sub(BOOL_BASE)? as usize;
        (i < N_BOOL).then(|| self.bools[i])
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult {
        match vr.checked_sub(BOOL_BASE).map(|i| i as usize) {
            Some(i) if i < N_BOOL => {
                self.bools[i] = value;
                Ok(())
            }
            _ => Err(format!("value reference {vr} is not a Boolean")),
        }
    }

    fn exit_initialization(&mut self, start_time: f64, log: &mut dyn Logger) -> ModelResult {
        debug_assert_eq!(self.reals.len(), N_REAL);
        let settings = Settings::from_storage(&self.reals, &self.ints, &self.bools)?;
        let vx = self.r(R::Vx);
        if vx < settings.vx_min {
            log.log(
                LogLevel::Warning,
                &format!(
                    "vx = {vx} m/s is below vx_min = {} m/s: the models are built for vx_min",
                    settings.vx_min
                ),
            );
        }
        let mut c = Controller::new(settings, start_time, vx)?;
        // The observer is discretized per communication step, which FMI 2.0 does not tell
        // before the first fmi2DoStep: design it here for the default experiment's step and for
        // Ts, so that a first step of either size is as cheap as the others and does not
        // allocate (another step size is designed on its first step). A design that fails here
        // fails again, and is reported, on the first step of that size.
        let h_default = variables::model_description().default_experiment.step_size;
        for h in [h_default, c.settings.ts] {
            if h.is_finite() && h > 0.0 {
                let _ = c.prepare_step(h);
            }
        }
        log.log(
            LogLevel::Info,
            &format!(
                "RolloverController initialized: models built for vx = {:.3} m/s",
                c.design_speed()
            ),
        );
        self.ctrl = Some(c);
        self.publish();
        Ok(())
    }

    /// One hour: the observer, filters and MPC/LQC run for every sample instant the step
    /// crosses (72,000 at Ts = 0.05 s), so a longer step is refused rather than run.
    fn max_step_size(&self) -> f64 {
        3600.0
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Logger) -> ModelResult {
        let m = self.measurements();
        let ctrl = self
            .ctrl
            .as_mut()
            .ok_or("do_step before exit_initialization")?;
        // A communication step longer than Ts is taken as n equal sub-steps with the
        // measurements held: the observer is discretized for steps of at most Ts (for h ~ 1 s its
        // poles e^(-18 h) ~ 1e-8 make the placement ill-conditioned), and the controller still
        // runs at every sample instant it crosses. For h <= Ts this is the single step it was.
        for e in ctrl.supervise(h, &m).iter() {
            let level = if e.is_warning() {
                LogLevel::Warning
            } else {
                LogLevel::Info
            };
            log_display(log, level, e);
        }
        let n = (h / ctrl.settings.ts).ceil().max(1.0);
        let sub = h / n;
        for k in 0..n as u64 {
            for e in ctrl.step(t + k as f64 * sub, sub, &m)? {
                log.log(LogLevel::Info, &e);
            }
        }
        self.publish();
        Ok(())
    }
}
