//! The sampled control loop: observer and Q-filters at every communication step, LQC or MPC at
//! the sample time Ts with zero-order hold, actuator limits on the total command, gain scheduling
//! on the measured speed.
//!
//! Timing (co-simulation): `step(t, h, meas)` gets the measurements at t; the command it returns
//! is applied by the plant over [t + h, t + 2h]. The observer first advances its estimate to
//! t + h (predictor form, with the command in effect over [t, t + h]); the controller then uses
//! that estimate, i.e. the state at the instant its command takes effect. The controller runs at
//! the first communication point at or after each sample instant t0 + k Ts, so any step h works
//! (if h does not divide Ts the samples jitter by less than h; if h > Ts it runs once per step).
//!
//! Command composition (eqs. 38/40): total = controller output + DRC (when used), then limited
//! in magnitude and rate (the rate limit applies per communication step, so the command is one
//! the steering hardware can follow and the observer's input is the real one).
//!
//! Files: this one the loop (the [`Controller`], its step and its state copy); `actuation.rs`
//! the actuation descriptor ([`Actuator`]: what AFS and ARS+DBC drive, their limits, how the
//! command maps to the outputs); one file per control law behind the enum `Law`: `lqc.rs` (AFS
//! LQC), `servo.rs` (ARS+DBC LQ servo), `mpc.rs` (MPC, either actuation); `design.rs` the design
//! assembly at one speed (at initialization and by gain scheduling).

mod actuation;
mod design;
mod lqc;
mod mpc;
mod servo;

pub use actuation::{Actuator, MPC_BRAKE_UNIT};
pub use mpc::{mpc_settings, prediction_model};
pub use servo::ars_servo;

use crate::drc::Drc;
use crate::inplace::copy_vec;
use crate::linear_model::{input, LinearModel, NU, NX};
use crate::monitor::{Events, Monitor, MonitorInput};
use crate::observer::Dob;
use crate::settings::{ControllerKind, Settings};
use design::{new_drc, Built, Designs};
use lqc::LqcLaw;
use mpc::MpcLaw;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use servo::ServoLaw;

/// The controller's inputs at one communication point (SI): the input variables' values.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    pub roll_rate: f64,
    pub roll_angle: f64,
    pub yaw_rate: f64,
    pub lat_acc: f64,
    pub y_pos: f64,
    pub heading: f64,
    pub vx: f64,
    pub delta_f_driver: f64,
    pub y_ref: f64,
}

/// The controller's outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    pub delta_f: f64,
    pub delta_r: f64,
    pub t_rl: f64,
    pub t_rr: f64,
    pub w_hat: [f64; 3],
    pub ltr_est: f64,
    pub solver_status: i32,
    pub solver_iterations: i32,
    pub solve_time: f64,
    /// Safety monitor: the controller may act, and the latched fault bits ([`crate::monitor`]).
    pub active: bool,
    pub sensor_fault: i32,
}

/// The control law of the parameters `controller` and `actuation`: its design and its states.
#[derive(Serialize, Deserialize)]
enum Law {
    /// `controller` off: no command.
    Off,
    /// AFS LQC (eqs. 31-37).
    Lqc(LqcLaw),
    /// ARS+DBC LQC: the LQ servo with the steady target.
    Servo(ServoLaw),
    /// MPC, either actuation.
    Mpc(MpcLaw),
}

/// `Clone` by hand: `clone_from` copies into the destination's buffers when both are the same
/// law (the FMI layer's per-step backup), without heap allocation.
impl Clone for Law {
    fn clone(&self) -> Self {
        match self {
            Law::Off => Law::Off,
            Law::Lqc(l) => Law::Lqc(l.clone()),
            Law::Servo(l) => Law::Servo(l.clone()),
            Law::Mpc(l) => Law::Mpc(l.clone()),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        match (self, source) {
            (Law::Off, Law::Off) => {}
            (Law::Lqc(a), Law::Lqc(b)) => a.clone_from(b),
            (Law::Servo(a), Law::Servo(b)) => a.clone_from(b),
            (Law::Mpc(a), Law::Mpc(b)) => a.clone_from(b),
            (this, source) => *this = source.clone(),
        }
    }
}

/// What a law sees at a sample instant.
struct SampleInput<'a> {
    s: &'a Settings,
    act: &'static Actuator,
    /// The linear model of the current design speed.
    lm: &'a LinearModel,
    /// The observer's estimates at the instant the command takes effect.
    x_hat: &'a [f64; NX],
    w_hat: &'a [f64; 3],
    /// The additive DRC per controlled input (zero without it).
    offset: &'a [f64],
    m: &'a Measurements,
    /// Magnitude limit per controlled input.
    umax: &'a [f64],
    /// The four actuator values in effect over the current communication step.
    u_act: &'a [f64; NU],
}

impl Law {
    /// Take the gains of the new design `new` (gain scheduling), keeping the states.
    fn redesign(&mut self, new: Law) {
        match (self, new) {
            (Law::Lqc(l), Law::Lqc(n)) => l.redesign(n),
            (Law::Servo(l), Law::Servo(n)) => l.redesign(n),
            (Law::Mpc(l), Law::Mpc(n)) => l.redesign(n),
            (this, new) => *this = new,
        }
    }

    /// Restart the law's memories from zero (the design is kept).
    fn restart(&mut self) {
        match self {
            Law::Off | Law::Mpc(_) => {}
            Law::Lqc(l) => l.restart(),
            Law::Servo(l) => l.restart(),
        }
    }

    /// One sample: the controller part of the command into `u_ctrl`, the solver's report into
    /// `out`.
    fn sample(
        &mut self,
        k: &SampleInput,
        u_ctrl: &mut [f64],
        out: &mut Outputs,
        events: &mut Vec<String>,
    ) {
        match self {
            Law::Off => {}
            Law::Lqc(l) => {
                l.sample(k, u_ctrl);
                no_solve(out);
            }
            Law::Servo(l) => {
                l.sample(k, u_ctrl);
                no_solve(out);
            }
            Law::Mpc(l) => l.sample(k, u_ctrl, out, events),
        }
    }
}

/// The solver outputs of a law that solves no QP (the LQCs).
fn no_solve(out: &mut Outputs) {
    out.solver_status = 0;
    out.solver_iterations = 0;
    out.solve_time = 0.0;
}

/// The running controller. `Clone` by hand: `clone_from` (the FMI layer's per-step backup)
/// copies into the destination's buffers and shares the designs, without heap allocation.
#[derive(Serialize, Deserialize)]
pub struct Controller {
    pub settings: Settings,
    designs: Designs,
    dob: Dob,
    drc: Drc,
    law: Law,
    t0: f64,
    next_sample: u64,
    /// Controller part of the command, held between samples ([delta_f] or [delta_r, dT]).
    u_ctrl: DVector<f64>,
    /// The four actuator values in effect over the current / previous communication step.
    u_act: [f64; NU],
    u_act_prev: [f64; NU],
    /// Steering actuator model state: road-wheel steer [front, rear] at the current time.
    steer_act: [f64; 2],
    /// Last total command per controlled input (for the rate limit).
    cmd: DVector<f64>,
    out: Outputs,
    /// The safety monitor (None with `monitor` off) and the gain it gives the command.
    monitor: Option<Monitor>,
    gain: f64,
}

impl Clone for Controller {
    fn clone(&self) -> Self {
        Controller {
            settings: self.settings.clone(),
            designs: self.designs.clone(),
            dob: self.dob.clone(),
            drc: self.drc.clone(),
            law: self.law.clone(),
            t0: self.t0,
            next_sample: self.next_sample,
            u_ctrl: self.u_ctrl.clone(),
            u_act: self.u_act,
            u_act_prev: self.u_act_prev,
            steer_act: self.steer_act,
            cmd: self.cmd.clone(),
            out: self.out,
            monitor: self.monitor.clone(),
            gain: self.gain,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        // every field named: a new one does not compile until it is copied here
        let Controller {
            settings,
            designs,
            dob,
            drc,
            law,
            t0,
            next_sample,
            u_ctrl,
            u_act,
            u_act_prev,
            steer_act,
            cmd,
            out,
            monitor,
            gain,
        } = source;
        self.settings.clone_from(settings);
        self.designs.clone_from(designs);
        self.dob.clone_from(dob);
        self.drc.clone_from(drc);
        self.law.clone_from(law);
        self.t0 = *t0;
        self.next_sample = *next_sample;
        copy_vec(&mut self.u_ctrl, u_ctrl);
        self.u_act = *u_act;
        self.u_act_prev = *u_act_prev;
        self.steer_act = *steer_act;
        copy_vec(&mut self.cmd, cmd);
        self.out = *out;
        self.monitor.clone_from(monitor);
        self.gain = *gain;
    }
}

impl Settings {
    /// Additive DRC in use: LQC, or MPC in the paper's form.
    fn additive_drc(&self) -> bool {
        self.drc
            && match self.controller {
                ControllerKind::Off => false,
                ControllerKind::Lqc => true,
                ControllerKind::Mpc => !self.mpc_offset_free,
            }
    }
}

/// Steering actuator model: the road-wheel angle moves from `a` toward the target `b` at most
/// at `rate` (the plant's actuator, the default truck; the controller assumes its own
/// `steer_rate_max`, front and rear). Returns (mean over the step, value at its end): a ramp that
/// reaches b after tau = |b - a| / rate <= h has the mean b - (b - a) tau / (2 h), otherwise the
/// mean is a +- rate h / 2.
fn steering_actuator(a: f64, b: f64, rate: f64, h: f64) -> (f64, f64) {
    let d = b - a;
    if d.abs() <= rate * h {
        let tau = d.abs() / rate;
        (b - d * tau / (2.0 * h), b)
    } else {
        let s = d.signum() * rate * h;
        (a + 0.5 * s, a + s)
    }
}

fn clamp(x: f64, lim: f64) -> f64 {
    x.clamp(-lim, lim)
}

impl Controller {
    /// Build every design at the speed `vx` (clamped to vx_min) and start at `t0`.
    pub fn new(settings: Settings, t0: f64, vx: f64) -> Result<Controller, String> {
        let v = vx.max(settings.vx_min);
        let Built { designs, law, obs } = Designs::build(&settings, v)?;
        let drc = new_drc(designs.drc_gains, settings.qf);
        let nuc = settings.actuation.actuator().nu();
        let dob = Dob::new(obs, settings.pb_tau);
        Ok(Controller {
            settings,
            designs,
            dob,
            drc,
            law,
            t0,
            next_sample: 0,
            u_ctrl: DVector::zeros(nuc),
            u_act: [0.0; NU],
            u_act_prev: [0.0; NU],
            steer_act: [0.0; 2],
            cmd: DVector::zeros(nuc),
            out: Outputs {
                active: true,
                ..Outputs::default()
            },
            monitor: None,
            gain: 1.0,
        }
        .with_monitor())
    }

    fn with_monitor(mut self) -> Controller {
        if self.settings.monitor {
            self.monitor = Some(Monitor::new(self.settings.monitor_settings));
        }
        self
    }

    /// The safety monitor, once per communication step h with the measurements at its start
    /// (before [`Controller::step`], which may be called for sub-steps of it): activation by
    /// speed, sensor-fault detection and fall-back ([`crate::monitor`]). Sets the gain the
    /// command is multiplied with; when the monitor asks for it (the truck became fast again, or
    /// a fall-back ended, and the command is zero) the observer, the Q-filters, the integrators
    /// and the held command restart from zero. Returns the monitor's transitions for the log
    /// (heap-free: the caller formats them).
    pub fn supervise(&mut self, h: f64, m: &Measurements) -> Events {
        if self.monitor.is_none() {
            return Events::default();
        }
        let u_y = self.input_at_measurement();
        let y = [m.roll_rate, m.roll_angle, m.yaw_rate, m.lat_acc];
        let nu = self.dob.innovation_of(&y, &u_y);
        let innovations = nu.iter().all(|v| v.is_finite()).then_some(nu);
        let Some(mon) = self.monitor.as_mut() else {
            return Events::default();
        };
        let out = mon.step(
            h,
            &MonitorInput {
                roll_rate: m.roll_rate,
                roll_angle: m.roll_angle,
                yaw_rate: m.yaw_rate,
                lat_acc: m.lat_acc,
                vx: m.vx,
                steer_cmd: [self.out.delta_f, self.out.delta_r],
                driver_steer: m.delta_f_driver,
                innovations,
                expected_yaw_rate: None,
            },
        );
        if out.restart_observer {
            self.restart();
        }
        self.gain = if out.gain.is_finite() {
            out.gain.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.out.active = out.active;
        self.out.sensor_fault = out.sensor_fault;
        out.events
    }

    /// The four actuator values in effect when the current measurements were taken (the previous
    /// step's brakes, the steering actuator model's road-wheel angles now): the `u_y` of the
    /// observer's measurement equation (a_y has a direct feedthrough from the steer).
    fn input_at_measurement(&self) -> [f64; NU] {
        let mut u_y = self.u_act_prev;
        u_y[input::DELTA_F] = self.steer_act[0];
        u_y[input::DELTA_R] = self.steer_act[1];
        u_y
    }

    /// Restart the estimates and the controller's memories from zero (the designs are kept, the
    /// observer's discrete gains too: a restart does not redesign or allocate).
    fn restart(&mut self) {
        self.dob.restart(self.settings.pb_tau);
        self.drc = new_drc(self.designs.drc_gains, self.settings.qf);
        self.law.restart();
        self.u_ctrl.fill(0.0);
    }

    /// Make the discrete observer for a communication step `h` now (the sub-step
    /// [`crate::RolloverController`] takes for it), so that the first step of that size is as
    /// cheap as the others and allocates nothing: called at the end of initialization for the
    /// likely step sizes (the step size is not known before the first fmi2DoStep in FMI 2.0).
    pub fn prepare_step(&mut self, h: f64) -> Result<(), String> {
        let sub = h / (h / self.settings.ts).ceil().max(1.0);
        self.dob.discrete(sub).map(|_| ())
    }

    pub fn outputs(&self) -> &Outputs {
        &self.out
    }

    /// Speed the current designs were made for.
    pub fn design_speed(&self) -> f64 {
        self.designs.vx
    }

    pub fn linear_model(&self) -> &LinearModel {
        &self.designs.lm
    }

    pub fn drc_gains(&self) -> [f64; 3] {
        self.designs.drc_gains
    }

    pub fn observer(&self) -> &Dob {
        &self.dob
    }

    /// Gain scheduling: rebuild the designs when the speed left the tolerance band.
    fn schedule(&mut self, vx: f64, events: &mut Vec<String>) {
        let v = vx.max(self.settings.vx_min);
        if (v - self.designs.vx).abs() <= self.settings.vx_tolerance {
            return;
        }
        match Designs::build(&self.settings, v) {
            Ok(Built {
                designs: d,
                law,
                obs,
            }) => {
                events.push(format!(
                    "gain scheduling: models rebuilt for vx = {v:.3} m/s (were {:.3})",
                    self.designs.vx
                ));
                self.drc.gains = d.drc_gains;
                self.law.redesign(law);
                self.dob.redesign(obs);
                self.designs = d;
            }
            Err(e) => events.push(format!(
                "gain scheduling to vx = {v:.3} m/s failed ({e}); keeping the models for {:.3} m/s",
                self.designs.vx
            )),
        }
    }

    /// One communication step from t to t + h with the measurements taken at t.
    /// Returns messages worth logging (rebuilds, solver failures).
    pub fn step(&mut self, t: f64, h: f64, m: &Measurements) -> Result<Vec<String>, String> {
        let mut events = Vec::new();
        self.schedule(m.vx, &mut events);
        // a copy without heap (Settings holds plain values only)
        let s = self.settings.clone();
        let act = s.actuation.actuator();
        // actuator values over [t, t + h]: our last command plus the driver's front steer,
        // through the steering actuator model (the input the observer sees is the steer the
        // wheels actually have: the driver's pulse of S3 is faster than the actuator)
        let u_y = self.input_at_measurement();
        let rate = s.steer_rate_max;
        let (avg_f, end_f) = steering_actuator(
            self.steer_act[0],
            self.out.delta_f + m.delta_f_driver,
            rate,
            h,
        );
        let (avg_r, end_r) = steering_actuator(self.steer_act[1], self.out.delta_r, rate, h);
        self.steer_act = [end_f, end_r];
        self.u_act[input::DELTA_F] = avg_f;
        self.u_act[input::DELTA_R] = avg_r;
        self.u_act[input::T_RL] = self.out.t_rl;
        self.u_act[input::T_RR] = self.out.t_rr;
        let y = [m.roll_rate, m.roll_angle, m.yaw_rate, m.lat_acc];
        self.dob.step_with(&self.u_act, &u_y, &y, h)?;
        self.u_act_prev = self.u_act;
        let x_hat = self.dob.x_hat_of();
        let w_hat = self.dob.w_hat_of();
        let u_d = if s.additive_drc() {
            self.drc.step_with(&w_hat, h)
        } else {
            0.0
        };
        let nuc = act.nu();
        let mut offset = [0.0; 2];
        offset[0] = u_d;
        let (umax, rate) = act.limits(&s);
        // sample instant reached?
        let t_end = t + h;
        let t_next = self.t0 + self.next_sample as f64 * s.ts;
        if s.controller != ControllerKind::Off && t_end >= t_next - 1e-9 * s.ts {
            self.next_sample = ((t_end - self.t0) / s.ts + 1e-9).floor() as u64 + 1;
            let k = SampleInput {
                s: &s,
                act,
                lm: &self.designs.lm,
                x_hat: &x_hat,
                w_hat: &w_hat,
                offset: &offset[..nuc],
                m,
                umax: &umax,
                u_act: &self.u_act,
            };
            self.law
                .sample(&k, self.u_ctrl.as_mut_slice(), &mut self.out, &mut events);
        }
        // total command, limited in magnitude and rate
        if s.controller == ControllerKind::Off {
            self.cmd.fill(0.0);
        } else {
            for k in 0..nuc {
                // the safety monitor's gain (1 while it sees nothing wrong) before the limits,
                // so that the fade respects the rate limit
                let want = clamp(self.gain * (self.u_ctrl[k] + offset[k]), umax[k]);
                let step = rate[k] * h;
                let prev = self.cmd[k];
                let v = prev + (want - prev).clamp(-step, step);
                self.cmd[k] = if v.is_finite() { v } else { prev };
            }
        }
        act.write_outputs(self.cmd.as_slice(), &mut self.out);
        // estimates at t + h, with the command that takes effect then
        let mut u_next = [0.0; NU];
        u_next[input::DELTA_F] = self.out.delta_f + m.delta_f_driver;
        u_next[input::DELTA_R] = self.out.delta_r;
        u_next[input::T_RL] = self.out.t_rl;
        u_next[input::T_RR] = self.out.t_rr;
        let ltr = self.designs.lm.ltr_of(&x_hat, &u_next, &w_hat);
        self.out.w_hat = w_hat;
        self.out.ltr_est = if ltr.is_finite() { ltr } else { 0.0 };
        Ok(events)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> Settings {
        Settings::defaults().unwrap()
    }

    fn meas(vx: f64) -> Measurements {
        Measurements {
            vx,
            ..Default::default()
        }
    }

    /// Gain scheduling: a speed change beyond the tolerance rebuilds the models (new A, new
    /// observer gain), a change within it does not.
    #[test]
    fn speed_change_rebuilds_the_models() {
        let mut c = Controller::new(settings(), 0.0, 55.0 / 3.6).unwrap();
        let a0 = c.linear_model().a.clone();
        let ev = c.step(0.0, 0.01, &meas(55.0 / 3.6 + 0.3)).unwrap();
        assert!(ev.is_empty());
        assert_eq!(c.linear_model().a, a0);
        let ev = c.step(0.01, 0.01, &meas(20.0)).unwrap();
        assert_eq!(ev.len(), 1, "{ev:?}");
        assert_eq!(c.design_speed(), 20.0);
        assert_eq!(
            *c.linear_model(),
            LinearModel::new(&c.settings.vehicle, 20.0).unwrap()
        );
        assert!(c.linear_model().a != a0);
        // below vx_min the models are built for vx_min
        let ev = c.step(0.02, 0.01, &meas(0.0)).unwrap();
        eprintln!("{ev:?}");
        assert_eq!(c.design_speed(), c.settings.vx_min);
        assert!(c.outputs().delta_f.is_finite() && c.outputs().ltr_est.is_finite());
    }

    /// The controller samples at t0 + k Ts whatever the step size: with h = 0.007 s it runs at the
    /// first communication point at or after each sample instant.
    #[test]
    fn samples_at_the_first_point_after_each_instant() {
        let mut s = settings();
        s.controller = ControllerKind::Lqc;
        let mut c = Controller::new(s, 0.0, 55.0 / 3.6).unwrap();
        let h = 0.007;
        let mut runs = Vec::new();
        for k in 0..40 {
            let before = c.next_sample;
            c.step(k as f64 * h, h, &meas(55.0 / 3.6)).unwrap();
            if c.next_sample != before {
                runs.push((k + 1) as f64 * h);
            }
        }
        // instants 0, 0.05, 0.10, ...: first points 0.007, 0.056, 0.105, 0.154, 0.203, 0.252
        let want = [0.007, 0.056, 0.105, 0.154, 0.203, 0.252];
        for (r, w) in runs.iter().zip(want) {
            assert!((r - w).abs() < 1e-9, "{runs:?}");
        }
        assert_eq!(runs.len(), 6);
    }
}
