//! RolloverController: disturbance observer (DOB), disturbance-rejection compensation (DRC) with
//! Q-filters, LQC or MPC, as an FMI 2.0 co-simulation model (`fmi2::Model`), exported as the
//! FMU `RolloverController` by `fmi2::export_fmu!`.
//!
//! Module map:
//! - [`variables`]: the variable table (the README's interface, one row per variable),
//!   [`settings`]: the parameters its rows write, checked at init, [`vehicle`]: the internal
//!   model's vehicle parameters (the shared truck's, `truck_params`);
//! - [`linear_model`]: lateral-yaw-roll single-track model with the eq. 19 LTR output
//!   (paper eqs. 20-24, re-derived), [`c2d`]: zero-order-hold discretization;
//! - [`observer`]: the DOB (eqs. 25-30) and the P_b filter, with its models and gains:
//!   [`observer::abs_roll`] the absolute-roll model, [`observer::kalman`] its Kalman gain,
//!   [`observer::place`] multi-output pole placement (KNV);
//! - [`qfilter`] (eq. 43) and [`drc`] (eqs. 38/40): the compensation;
//! - [`dare`] + [`lqc`]: LQ control with integral action (eqs. 31-37);
//! - [`mpc`] (eqs. 39-42, 44-47, Clarabel; written by the MPC module's author);
//! - [`controller`]: the sampled loop (observer every step, controller every Ts, ZOH, limits,
//!   gain scheduling, steering actuator model).
//!
//! Timing and the full design are documented in [`controller`].

pub mod c2d;
pub mod controller;
pub mod dare;
pub mod drc;
pub mod inplace;
pub mod linear_model;
pub mod lqc;
pub mod monitor;
pub mod mpc;
pub mod observer;
pub mod qfilter;
pub mod settings;
pub mod variables;
pub mod vehicle;

fmi2::export_fmu!(RolloverController);

use controller::{Controller, Measurements, Outputs};
use fmi2::{InstanceInfo, LogLevel, Logger, Model, ModelResult};
use model_description::ModelDescription;
use serde::{Deserialize, Serialize};
use settings::Settings;
use variables::{Inputs, ROWS};

/// The RolloverController FMU model: the variables (the parameter rows of
/// [`variables::ROWS`] write into `settings`, the inputs into `inputs`, the outputs read
/// `outputs`) and, after initialization, the running [`controller::Controller`].
#[derive(Serialize, Deserialize)]
pub struct RolloverController {
    pub(crate) settings: Settings,
    pub(crate) inputs: Inputs,
    pub(crate) outputs: Outputs,
    ctrl: Option<Controller>,
}

/// `Clone` by hand for `clone_from`: it copies into the destination's buffers (the FMI layer
/// refreshes its step backup with it before every step, see `fmi2::Model`), so that
/// `fmi2DoStep` does not allocate.
impl Clone for RolloverController {
    fn clone(&self) -> Self {
        RolloverController {
            settings: self.settings.clone(),
            inputs: self.inputs,
            outputs: self.outputs,
            ctrl: self.ctrl.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        let RolloverController {
            settings,
            inputs,
            outputs,
            ctrl,
        } = source;
        self.settings.clone_from(settings);
        self.inputs = *inputs;
        self.outputs = *outputs;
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
    /// Every field blank (the table then writes its start values, [`variables::with_starts`]).
    pub(crate) fn blank() -> Self {
        RolloverController {
            settings: Settings::default(),
            inputs: Inputs::default(),
            outputs: Outputs::default(),
            ctrl: None,
        }
    }

    /// The running controller (after initialization).
    pub fn controller(&self) -> Option<&Controller> {
        self.ctrl.as_ref()
    }

    fn measurements(&self) -> Measurements {
        self.inputs
    }

    /// Copy the controller's outputs into the output variables.
    fn publish(&mut self) {
        if let Some(c) = self.ctrl.as_ref() {
            self.outputs = *c.outputs();
        }
    }
}

impl Model for RolloverController {
    fn model_description() -> ModelDescription {
        variables::model_description()
    }

    fn new(_info: &InstanceInfo) -> Self {
        variables::with_starts()
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        ROWS.get_real(self, vr)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult {
        ROWS.set_real(self, vr, value)
    }

    fn get_integer(&self, vr: u32) -> Option<i32> {
        ROWS.get_integer(self, vr)
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult {
        ROWS.set_integer(self, vr, value)
    }

    fn get_boolean(&self, vr: u32) -> Option<bool> {
        ROWS.get_boolean(self, vr)
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult {
        ROWS.set_boolean(self, vr, value)
    }

    fn exit_initialization(&mut self, start_time: f64, log: &mut dyn Logger) -> ModelResult {
        let settings = self.settings.clone();
        settings.validate()?;
        let vx = self.inputs.vx;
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
