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

use crate::c2d::c2d;
use crate::drc::{drc_gains, Drc};
use crate::inplace::{copy_vec, ensure_len};
use crate::linear_model::{input, LinearModel, NU, NX};
use crate::lqc::{steady_target, Lqc, LqcDesign, Servo, ServoDesign};
use crate::monitor::{Events, Monitor, MonitorInput};
use crate::mpc::{Mpc, MpcInput, MpcSettings, PredictionModel, SolveStatus};
use crate::observer::{Dob, ObsOptions, ObserverDesign};
use crate::qfilter::QFilter;
use crate::settings::{Actuation, ControllerKind, Settings};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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

/// Everything derived from the model at one speed (rebuilt by gain scheduling). Immutable once
/// built and shared (`Arc`; the MPC shares its model and drops its solver cache on clone), so a
/// copy allocates nothing.
#[derive(Clone, Serialize, Deserialize)]
struct Designs {
    vx: f64,
    lm: Arc<LinearModel>,
    drc_gains: [f64; 3],
    lqc: Option<Arc<LqcDesign>>,
    servo: Option<Arc<ServoDesign>>,
    mpc: Option<Mpc>,
}

/// Buffers of the MPC's per-sample data (not state: never serialized; a clone gets buffers of
/// its own, `clone_from` keeps the destination's). Sized on use.
#[derive(Default)]
struct Scratch {
    x0: DVector<f64>,
    w: DVector<f64>,
    u_prev: DVector<f64>,
    y_ref: DVector<f64>,
    u_off: DVector<f64>,
    seq: Vec<f64>,
}

impl Scratch {
    /// Buffers sized for the MPC of `d` (empty without one).
    fn for_designs(d: &Designs, actuation: Actuation) -> Scratch {
        let Some(mpc) = d.mpc.as_ref() else {
            return Scratch::default();
        };
        let nu = nu_ctrl(actuation);
        Scratch {
            x0: DVector::zeros(mpc.model().a.nrows()),
            w: DVector::zeros(3),
            u_prev: DVector::zeros(nu),
            y_ref: DVector::zeros(2),
            u_off: DVector::zeros(nu),
            seq: vec![0.0; mpc.settings().hc * mpc.model().b.ncols()],
        }
    }
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Scratch {
            x0: self.x0.clone(),
            w: self.w.clone(),
            u_prev: self.u_prev.clone(),
            y_ref: self.y_ref.clone(),
            u_off: self.u_off.clone(),
            seq: self.seq.clone(),
        }
    }

    fn clone_from(&mut self, _source: &Self) {}
}

/// The running controller. `Clone` by hand: `clone_from` (the FMI layer's per-step backup)
/// copies into the destination's buffers and shares the designs, without heap allocation.
#[derive(Serialize, Deserialize)]
pub struct Controller {
    pub settings: Settings,
    designs: Designs,
    dob: Dob,
    drc: Drc,
    lqc: Option<Lqc>,
    servo: Option<Servo>,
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
    /// The disturbance estimate [F_w, theta, P_b] low-passed over [`TARGET_DISTURBANCE_TAU`]: what
    /// the ARS+DBC LQC's steady target is computed from.
    w_target: [f64; 3],
    #[serde(skip)]
    scratch: Scratch,
}

/// Time constant [s] of the low-pass through which the ARS+DBC LQC's steady target
/// (`ars_lqc_steady_target`) sees the disturbance estimate. The target is a steady state: during a
/// driver's steer pulse the observer reads part of the unmodelled transient as crosswind and bank,
/// and a feedforward of that raw estimate steered against the pulse's aftermath (S3 at 75 km/h with a
/// 0.7 s pulse: peak |LTR| 2.45 with the raw estimate, 1.51 through this filter). Measured with
/// src/bin/robustness.rs: 2, 3, 5 and 10 s give the same lift figures within 0.05 s; 3 s.
const TARGET_DISTURBANCE_TAU: f64 = 3.0;

impl Clone for Controller {
    fn clone(&self) -> Self {
        Controller {
            settings: self.settings.clone(),
            designs: self.designs.clone(),
            dob: self.dob.clone(),
            drc: self.drc.clone(),
            lqc: self.lqc.clone(),
            servo: self.servo.clone(),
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
            w_target: self.w_target,
            scratch: self.scratch.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        // every field named: a new one does not compile until it is copied here
        let Controller {
            settings,
            designs,
            dob,
            drc,
            lqc,
            servo,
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
            w_target,
            scratch: _, // buffers, not state
        } = source;
        self.settings.clone_from(settings);
        self.designs.clone_from(designs);
        self.dob.clone_from(dob);
        self.drc.clone_from(drc);
        self.lqc.clone_from(lqc);
        self.servo.clone_from(servo);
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
        self.w_target = *w_target;
    }
}

fn nu_ctrl(a: Actuation) -> usize {
    match a {
        Actuation::Afs => 1,
        Actuation::ArsDbc => 2,
    }
}

impl Settings {
    /// (magnitude, rate) limit per controlled input (the first `nu_ctrl` entries).
    fn limits(&self) -> ([f64; 2], [f64; 2]) {
        match self.actuation {
            Actuation::Afs => ([self.steer_max, 0.0], [self.steer_rate_max, 0.0]),
            Actuation::ArsDbc => (
                [self.rear_steer_max, self.brake_max],
                [self.rear_steer_rate_max, self.brake_rate_max],
            ),
        }
    }
    /// The input of the linear model the DRC acts through.
    fn drc_input(&self) -> usize {
        match self.actuation {
            Actuation::Afs => input::DELTA_F,
            Actuation::ArsDbc => input::DELTA_R,
        }
    }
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

/// Unit of the brake-differential input inside the ARS+DBC MPC: kN m. The QP in N m (weight
/// 0.1 per (kN m)^2 = 1e-7 per (N m)^2, next to the steer's 0.1 per rad^2 and outputs of order 1)
/// has a Hessian condition number of about 3.7e12, near the limit of double precision for the
/// interior-point KKT solves; in kN m the Hessian is balanced (the same optimum, fewer iterations).
/// The controller keeps N m everywhere else and converts at the MPC boundary.
pub const MPC_BRAKE_UNIT: f64 = 1e3;

/// MPC prediction model at Ts (eq. 39 / 44-45): AFS: states [beta, r, phi, p], input delta_f,
/// outputs [LTR, phi]; ARS+DBC: states [beta, r, phi, p, Y, psi], inputs [delta_r, T_rl - T_rr]
/// (the differential acts as +T on the left wheel or -T on the right one: same yaw moment
/// t_w/(2 R_w) dT), outputs [Y, LTR], the brake input in kN m ([`MPC_BRAKE_UNIT`]).
/// Disturbances w = [F_w, theta, delta_f,driver]: the estimates held constant over the horizon
/// as in eq. 44.
///
/// The driver's front steer (measured) is forecast, not held, when `driver_tau` > 0: the
/// prediction gets one more state d, the driver's steer, with d' = -d / driver_tau and d(0) the
/// measurement, entering through the front-steer column of B (and of the LTR feedthrough, which
/// becomes a C entry on d); its disturbance column is then zero. Why: a driver's steer pulse
/// is a transient, and eq. 44's hold tells the MPC that a 10 deg pulse which is already ending
/// will last the whole horizon, so it counter-steers for it and then unwinds that counter-steer
/// into a lift (S3). An exponential decay with tau of a fraction of a second is the simplest
/// forecast that does not assume the pulse's shape; tau = 0 restores eq. 44.
///
/// What eq. 44's hold costs in S3 (measured with the nonlinear plant, the paper's observer): the
/// driver's 0.5 s pulse held for the 1 s horizon makes the MPC counter-steer for a pulse that is
/// already ending (without the driver term in the prediction the peak |LTR| after t = 1.8 s falls
/// 1.20 -> 1.13, 0.91 with `obs_model` 1).
pub fn prediction_model(
    lm: &LinearModel,
    act: Actuation,
    ts: f64,
    driver_tau: f64,
) -> PredictionModel {
    let (a, b, bw, n0) = match act {
        Actuation::Afs => (lm.a.clone(), lm.b.clone(), lm.bw.clone(), NX),
        Actuation::ArsDbc => {
            let (a, b, bw) = lm.extended();
            (a, b, bw, NX + 2)
        }
    };
    let forecast = driver_tau.is_finite() && driver_tau > 0.0;
    let n = n0 + forecast as usize;
    let mut a_full = DMatrix::zeros(n, n);
    a_full.view_mut((0, 0), (n0, n0)).copy_from(&a);
    if forecast {
        a_full
            .view_mut((0, n0), (n0, 1))
            .copy_from(&b.column(input::DELTA_F));
        a_full[(n0, n0)] = -1.0 / driver_tau;
    }
    let ucols: Vec<usize> = match act {
        Actuation::Afs => vec![input::DELTA_F],
        Actuation::ArsDbc => vec![input::DELTA_R, input::T_RL],
    };
    let nu = ucols.len();
    let mut bin = DMatrix::zeros(n, nu + 3);
    for (k, &c) in ucols.iter().enumerate() {
        bin.view_mut((0, k), (n0, 1)).copy_from(&b.column(c));
    }
    bin.view_mut((0, nu), (n0, 1)).copy_from(&bw.column(0));
    bin.view_mut((0, nu + 1), (n0, 1)).copy_from(&bw.column(1));
    if !forecast {
        bin.view_mut((0, nu + 2), (n0, 1))
            .copy_from(&b.column(input::DELTA_F));
    }
    // brake differential in kN m (column scaled by the unit)
    let scale: Vec<f64> = match act {
        Actuation::Afs => vec![1.0],
        Actuation::ArsDbc => vec![1.0, MPC_BRAKE_UNIT],
    };
    for (k, sc) in scale.iter().enumerate() {
        bin.column_mut(k).scale_mut(*sc);
    }
    let (ad, bd) = c2d(&a_full, &bin, ts);
    let mut cl = DMatrix::zeros(1, n);
    cl.view_mut((0, 0), (1, NX)).copy_from(&lm.c_ltr);
    let d_driver = lm.d_ltr[(0, input::DELTA_F)];
    if forecast {
        cl[(0, n0)] = d_driver;
    }
    let dl: Vec<f64> = ucols
        .iter()
        .zip(&scale)
        .map(|(&c, sc)| lm.d_ltr[(0, c)] * sc)
        .collect();
    let fl = [
        lm.dw_ltr[(0, 0)],
        lm.dw_ltr[(0, 1)],
        if forecast { 0.0 } else { d_driver },
    ];
    let mut c = DMatrix::zeros(2, n);
    let mut d = DMatrix::zeros(2, nu);
    let mut f = DMatrix::zeros(2, 3);
    let ltr_row = match act {
        Actuation::Afs => {
            c[(1, 2)] = 1.0; // phi
            0
        }
        Actuation::ArsDbc => {
            c[(0, NX)] = 1.0; // Y
            1
        }
    };
    c.row_mut(ltr_row).copy_from(&cl.row(0));
    for k in 0..nu {
        d[(ltr_row, k)] = dl[k];
    }
    for k in 0..3 {
        f[(ltr_row, k)] = fl[k];
    }
    PredictionModel {
        a: ad,
        b: bd.columns(0, nu).into_owned(),
        e: bd.columns(nu, 3).into_owned(),
        c,
        d,
        f,
    }
}

/// MPC settings from the parameters (Tables 2-3). Weights: LTR dimensionless, roll per rad^2,
/// moves per rad^2 (steer) and per (kN m)^2 (brake differential; the MPC's brake input is in
/// kN m, [`MPC_BRAKE_UNIT`], so its bounds are converted here).
pub fn mpc_settings(s: &Settings) -> MpcSettings {
    let nu = nu_ctrl(s.actuation);
    let (umax, rate) = s.limits();
    let (mut umax, mut rate) = (umax[..nu].to_vec(), rate[..nu].to_vec());
    if s.actuation == Actuation::ArsDbc {
        umax[1] /= MPC_BRAKE_UNIT;
        rate[1] /= MPC_BRAKE_UNIT;
    }
    let (q_y, r_du, soft) = match s.actuation {
        Actuation::Afs => (
            vec![s.mpc_weight_ltr, s.mpc_weight_roll],
            vec![s.mpc_weight_du],
            vec![(0usize, s.ltr_limit)],
        ),
        Actuation::ArsDbc => (
            vec![s.ars_weight_y, s.ars_weight_ltr],
            vec![s.ars_weight_du_steer, s.ars_weight_du_brake],
            vec![(1usize, s.ltr_limit)],
        ),
    };
    MpcSettings {
        hp: s.hp,
        hc: s.hc,
        ts: s.ts,
        q_y,
        r_du,
        u_min: umax.iter().map(|x| -x).collect(),
        u_max: umax,
        du_max: rate,
        soft_limits: soft,
        slack_quadratic: s.slack_quadratic,
        slack_linear: s.slack_linear,
    }
}

impl Designs {
    fn build(s: &Settings, vx: f64) -> Result<(Designs, ObserverDesign), String> {
        let lm = LinearModel::new(&s.vehicle, vx)?;
        let opts = ObsOptions {
            gyro_bias: s.obs_roll_rate_bias,
            abs_roll: s.obs_model >= 1,
            imu: s.obs_model == 2,
            bank_rate_tau: s.obs_bank_rate_tau,
            bank_rate_pole: s.obs_pole_bank_rate,
            bank_accel_pole: s.obs_pole_bank_accel,
        };
        let obs = if s.obs_kalman && opts.abs_roll {
            ObserverDesign::with_kalman(&lm, opts, s.kalman)?
        } else {
            ObserverDesign::new(
                &lm,
                &ObserverDesign::pole_list(&s.poles, opts, s.obs_pole_bias),
                opts,
            )?
        };
        let drc_gains = drc_gains(&lm, s.drc_input())?;
        let lqc = match (s.controller, s.actuation) {
            (ControllerKind::Lqc, Actuation::Afs) => Some(LqcDesign::new(
                &lm,
                input::DELTA_F,
                s.ts,
                s.lqc_q1,
                s.lqc_q2,
                s.lqc_r,
            )?),
            _ => None,
        };
        let servo = match (s.controller, s.actuation) {
            (ControllerKind::Lqc, Actuation::ArsDbc) => Some(ars_servo(&lm, s)?),
            _ => None,
        };
        let mpc = match s.controller {
            ControllerKind::Mpc => Some(Mpc::new(
                prediction_model(&lm, s.actuation, s.ts, s.driver_forecast_tau),
                mpc_settings(s),
            )?),
            _ => None,
        };
        Ok((
            Designs {
                vx,
                lm: Arc::new(lm),
                drc_gains,
                lqc: lqc.map(Arc::new),
                servo: servo.map(Arc::new),
                mpc,
            },
            obs,
        ))
    }
}

/// Steering actuator model: the road-wheel angle moves from `a` toward the target `b` at most
/// at `rate` (the plant's actuator, the default truck; the controller assumes its own
/// `steer_rate_max`, front and rear). Returns (mean over the step, value at its end): a ramp that
/// reaches b after tau = |b - a| / rate <= h has the mean b - (b - a) tau / (2 h), otherwise the
/// mean is a +- rate h / 2.
fn actuator(a: f64, b: f64, rate: f64, h: f64) -> (f64, f64) {
    let d = b - a;
    if d.abs() <= rate * h {
        let tau = d.abs() / rate;
        (b - d * tau / (2.0 * h), b)
    } else {
        let s = d.signum() * rate * h;
        (a + 0.5 * s, a + s)
    }
}

/// ARS+DBC LQC (LQ servo, eqs. 31-37 generalised): the extended model at Ts with inputs
/// [delta_r, T_rl - T_rr], performance outputs [Y - Y_ref, LTR] (Table 3 LQC weights), integral
/// action on Y - Y_ref. The reference state is [0, 0, 0, 0, Y_ref, 0] (straight driving at
/// Y_ref, an equilibrium of the model), so the feedback acts on x - x_ref.
pub fn ars_servo(lm: &LinearModel, s: &Settings) -> Result<ServoDesign, String> {
    let (ae, be, bwe) = lm.extended();
    let n = NX + 2;
    let bin = be.select_columns(&[input::DELTA_R, input::T_RL]);
    let (ad, bd) = c2d(&ae, &bin, s.ts);
    let mut cz = DMatrix::zeros(2, n);
    cz[(0, NX)] = 1.0;
    cz.view_mut((1, 0), (1, NX)).copy_from(&lm.c_ltr);
    let mut dz = DMatrix::zeros(2, 2);
    dz[(1, 0)] = lm.d_ltr[(0, input::DELTA_R)];
    dz[(1, 1)] = lm.d_ltr[(0, input::T_RL)];
    let mut ci = DMatrix::zeros(1, n);
    ci[(0, NX)] = 1.0;
    let di = DMatrix::zeros(1, 2);
    let qz = [s.ars_lqc_weight_y, s.ars_lqc_weight_ltr];
    let r = [s.ars_lqc_r_steer, s.ars_lqc_r_brake * 1e-6];
    let mut design = ServoDesign::new(
        &ad,
        &bd,
        &cz,
        &dz,
        &qz,
        &ci,
        &di,
        &[s.ars_lqc_weight_int],
        &r,
        s.ts,
    )
    .map_err(|e| format!("ARS+DBC LQC: {e}"))?;
    if s.ars_lqc_steady_target {
        // the lane held (Y - Y_ref = 0, the integral's output) under a constant disturbance: the
        // continuous extended model's equilibrium of least steady cost, LTR with its disturbance
        // feedthrough
        let mut dzw = DMatrix::zeros(2, bwe.ncols());
        dzw.view_mut((1, 0), (1, bwe.ncols())).copy_from(&lm.dw_ltr);
        design.target = steady_target(&ae, &bin, &bwe, &ci, &cz, &dz, &dzw, &qz, &r)
            .map_err(|e| format!("ARS+DBC LQC: {e}"))?;
    }
    Ok(design)
}

/// The DRC with fresh Q-filters of (gain, tau) per disturbance [F_w, theta, P_b].
fn new_drc(gains: [f64; 3], qf: [(f64, f64); 3]) -> Drc {
    Drc::new(gains, qf.map(|(g, tau)| QFilter::new(g, tau)))
}

/// The lateral error Y - Y_ref the ARS+DBC MPC acts on, saturated at +-`lateral_error_max`: a
/// reference governor. Without it a reference far ahead (a lane change faster than the truck can
/// follow) makes the MPC drive the truck to its LTR limit with no margin left for the driver's
/// steer, which the LTR constraint cannot foresee (S3 with the lane change in 3 s: peak |LTR|
/// 1.24 and a wheel lifted for 0.36 s; with 1.5 m, 0.87 and none). The LQC servo saturates its
/// own error at `ars_lqc_lateral_error_max` (in `sample`), together with its steady target: without
/// the target the saturated integral action leaves 5-6 m of lane error at 15 s in S3.
fn lateral_error(s: &Settings, m: &Measurements) -> f64 {
    (m.y_pos - m.y_ref).clamp(-s.lateral_error_max, s.lateral_error_max)
}

fn clamp(x: f64, lim: f64) -> f64 {
    x.clamp(-lim, lim)
}

impl Controller {
    /// Build every design at the speed `vx` (clamped to vx_min) and start at `t0`.
    pub fn new(settings: Settings, t0: f64, vx: f64) -> Result<Controller, String> {
        let v = vx.max(settings.vx_min);
        let (designs, obs) = Designs::build(&settings, v)?;
        let drc = new_drc(designs.drc_gains, settings.qf);
        let lqc = designs.lqc.clone().map(Lqc::new);
        let servo = designs.servo.clone().map(Servo::new);
        let nuc = nu_ctrl(settings.actuation);
        let dob = Dob::new(obs, settings.pb_tau);
        let scratch = Scratch::for_designs(&designs, settings.actuation);
        Ok(Controller {
            settings,
            designs,
            dob,
            drc,
            lqc,
            servo,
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
            w_target: [0.0; 3],
            scratch,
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
        self.w_target = [0.0; 3];
        self.drc = new_drc(self.designs.drc_gains, self.settings.qf);
        self.lqc = self.designs.lqc.clone().map(Lqc::new);
        match (self.servo.as_mut(), &self.designs.servo) {
            (Some(servo), Some(d)) if servo.z.len() == d.n_int => {
                servo.design = d.clone();
                servo.z.fill(0.0);
            }
            _ => self.servo = self.designs.servo.clone().map(Servo::new),
        }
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
            Ok((d, obs)) => {
                events.push(format!(
                    "gain scheduling: models rebuilt for vx = {v:.3} m/s (were {:.3})",
                    self.designs.vx
                ));
                self.drc.gains = d.drc_gains;
                if let (Some(l), Some(ld)) = (self.lqc.as_mut(), d.lqc.clone()) {
                    l.design = ld;
                }
                if let (Some(l), Some(ld)) = (self.servo.as_mut(), d.servo.clone()) {
                    l.design = ld;
                }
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
        // actuator values over [t, t + h]: our last command plus the driver's front steer,
        // through the steering actuator model (the input the observer sees is the steer the
        // wheels actually have: the driver's pulse of S3 is faster than the actuator)
        let u_y = self.input_at_measurement();
        let rate = s.steer_rate_max;
        let (avg_f, end_f) = actuator(
            self.steer_act[0],
            self.out.delta_f + m.delta_f_driver,
            rate,
            h,
        );
        let (avg_r, end_r) = actuator(self.steer_act[1], self.out.delta_r, rate, h);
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
        let nuc = nu_ctrl(s.actuation);
        let mut offset = [0.0; 2];
        offset[0] = u_d;
        let (umax, rate) = s.limits();
        // sample instant reached?
        let t_end = t + h;
        let t_next = self.t0 + self.next_sample as f64 * s.ts;
        if s.controller != ControllerKind::Off && t_end >= t_next - 1e-9 * s.ts {
            self.next_sample = ((t_end - self.t0) / s.ts + 1e-9).floor() as u64 + 1;
            self.sample(&s, &x_hat, &w_hat, &offset[..nuc], m, &umax, &mut events);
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
        match s.actuation {
            Actuation::Afs => {
                self.out.delta_f = self.cmd[0];
                self.out.delta_r = 0.0;
                self.out.t_rl = 0.0;
                self.out.t_rr = 0.0;
            }
            Actuation::ArsDbc => {
                self.out.delta_f = 0.0;
                self.out.delta_r = self.cmd[0];
                // brake torques >= 0 from the signed differential T_rl - T_rr
                self.out.t_rl = self.cmd[1].max(0.0);
                self.out.t_rr = (-self.cmd[1]).max(0.0);
            }
        }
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

    #[allow(clippy::too_many_arguments)]
    fn sample(
        &mut self,
        s: &Settings,
        x_hat: &[f64; NX],
        w_hat: &[f64; 3],
        offset: &[f64],
        m: &Measurements,
        umax: &[f64],
        events: &mut Vec<String>,
    ) {
        match s.controller {
            ControllerKind::Off => {}
            ControllerKind::Lqc => {
                if let Some(lqc) = self.lqc.as_mut() {
                    let u = lqc.feedback_of(x_hat);
                    let total = u + offset[0];
                    // anti-windup on the magnitude limit (freezing it on the rate limit as well was
                    // tried: it delays the integral action and raised the S1 overshoot 0.66 -> 0.75)
                    let saturated = total.abs() > umax[0];
                    let mut u4 = self.u_act;
                    u4[input::DELTA_F] = clamp(total, umax[0]) + m.delta_f_driver;
                    let ltr = self.designs.lm.ltr_of(x_hat, &u4, w_hat);
                    lqc.integrate(ltr, saturated);
                    self.u_ctrl[0] = if u.is_finite() { u } else { 0.0 };
                }
                if let Some(servo) = self.servo.as_mut() {
                    // the steady target under the slowly filtered disturbance estimate
                    let a = (s.ts / TARGET_DISTURBANCE_TAU).min(1.0);
                    for (wt, w) in self.w_target.iter_mut().zip(w_hat.iter()) {
                        if w.is_finite() {
                            *wt += a * (w - *wt);
                        }
                    }
                    let nu = servo.design.k.nrows();
                    let mut u = [0.0; 2];
                    let mut x_ss = [0.0; NX + 2];
                    let mut u_ss = [0.0; 2];
                    if nu <= u.len() {
                        servo.target_into(&self.w_target, &mut x_ss, &mut u_ss[..nu]);
                        // the error from it, the lateral error saturated (a reference governor)
                        let mut e = [0.0; NX + 2];
                        e[..NX].copy_from_slice(x_hat);
                        e[NX + 1] = m.heading;
                        for (ei, xs) in e.iter_mut().zip(&x_ss) {
                            *ei -= xs;
                        }
                        let lim = s.ars_lqc_lateral_error_max;
                        e[NX] = (m.y_pos - m.y_ref).clamp(-lim, lim);
                        servo.feedback_into(&e, &mut u[..nu]);
                        for (ui, us) in u[..nu].iter_mut().zip(&u_ss[..nu]) {
                            *ui += us;
                        }
                        let u = &u[..nu];
                        let saturated = (0..nu).any(|k| (u[k] + offset[k]).abs() > umax[k]);
                        servo.integrate_with(&[e[NX]], saturated);
                        if u.iter().all(|v| v.is_finite()) && nu == self.u_ctrl.len() {
                            self.u_ctrl.as_mut_slice().copy_from_slice(u);
                        }
                    }
                }
                self.out.solver_status = 0;
                self.out.solver_iterations = 0;
                self.out.solve_time = 0.0;
            }
            ControllerKind::Mpc => {
                let Some(mpc) = self.designs.mpc.as_mut() else {
                    return;
                };
                let n0 = match s.actuation {
                    Actuation::Afs => NX,
                    Actuation::ArsDbc => NX + 2,
                };
                let sc = &mut self.scratch;
                // [x_hat, (Y, psi), (driver steer: the forecast's initial value)]
                ensure_len(&mut sc.x0, mpc.model().a.nrows());
                sc.x0.fill(0.0);
                sc.x0.as_mut_slice()[..NX].copy_from_slice(x_hat);
                if s.actuation == Actuation::ArsDbc {
                    sc.x0[NX] = m.y_pos;
                    sc.x0[NX + 1] = m.heading;
                }
                if sc.x0.len() > n0 {
                    sc.x0[n0] = m.delta_f_driver;
                }
                ensure_len(&mut sc.w, 3);
                let w = if s.mpc_offset_free {
                    [w_hat[0], w_hat[1], m.delta_f_driver]
                } else {
                    [0.0, 0.0, m.delta_f_driver]
                };
                sc.w.as_mut_slice().copy_from_slice(&w);
                ensure_len(&mut sc.y_ref, 2);
                match s.actuation {
                    Actuation::Afs => sc.y_ref.fill(0.0),
                    Actuation::ArsDbc => {
                        sc.y_ref[0] = m.y_pos - lateral_error(s, m);
                        sc.y_ref[1] = 0.0;
                    }
                }
                // the MPC's brake input is in kN m (MPC_BRAKE_UNIT)
                let unit: &[f64] = match s.actuation {
                    Actuation::Afs => &[1.0],
                    Actuation::ArsDbc => &[1.0, MPC_BRAKE_UNIT],
                };
                let nu = unit.len();
                ensure_len(&mut sc.u_prev, nu);
                ensure_len(&mut sc.u_off, nu);
                for (k, un) in unit.iter().enumerate() {
                    sc.u_prev[k] = self.u_ctrl.get(k).copied().unwrap_or(f64::NAN) / un;
                    sc.u_off[k] = offset.get(k).copied().unwrap_or(f64::NAN) / un;
                }
                let n_seq = mpc.settings().hc * mpc.model().b.ncols();
                sc.seq.resize(n_seq, 0.0);
                let out = mpc.solve_into(
                    &MpcInput {
                        x0: &sc.x0,
                        w: &sc.w,
                        u_prev: &sc.u_prev,
                        y_ref: &sc.y_ref,
                        u_offset: &sc.u_off,
                    },
                    &mut sc.seq,
                );
                let mut u = [0.0; 2];
                let n_out = mpc.model().b.ncols();
                for k in 0..n_out.min(2) {
                    u[k] = sc.seq[k];
                    if n_out == nu {
                        u[k] *= unit[k];
                    }
                }
                self.out.solver_status = match out.status {
                    SolveStatus::Solved => 1,
                    SolveStatus::AlmostSolved => 2,
                    SolveStatus::Failed => -1,
                };
                if out.status == SolveStatus::Failed {
                    events.push("MPC solve failed: previous input held".into());
                }
                self.out.solver_iterations = out.iterations as i32;
                self.out.solve_time = if out.solve_time_s.is_finite() {
                    out.solve_time_s
                } else {
                    0.0
                };
                let u = &u[..n_out.min(2)];
                if n_out == self.u_ctrl.len() && u.iter().all(|v| v.is_finite()) {
                    self.u_ctrl.as_mut_slice().copy_from_slice(u);
                }
            }
        }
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

    /// The ARS+DBC MPC takes its brake input in kN m (`MPC_BRAKE_UNIT`): the same QP as in N m
    /// (the Table 3 weight 0.1 per (kN m)^2 = 1e-7 per (N m)^2, bounds in N m), built here
    /// independently by unscaling the model, must give the same first move, with a far better
    /// conditioned Hessian (3.7e12 -> 3.7e6 along S3, see the report) and no more iterations.
    #[test]
    fn mpc_brake_in_knm_gives_the_same_move_as_in_nm() {
        let mut s = settings();
        s.actuation = Actuation::ArsDbc;
        s.controller = ControllerKind::Mpc;
        let lm = LinearModel::new(&s.vehicle, 55.0 / 3.6).unwrap();
        let scaled = prediction_model(&lm, s.actuation, s.ts, s.driver_forecast_tau);
        let ms = mpc_settings(&s);
        let mut raw = scaled.clone();
        raw.b.column_mut(1).scale_mut(1.0 / MPC_BRAKE_UNIT);
        raw.d.column_mut(1).scale_mut(1.0 / MPC_BRAKE_UNIT);
        let mut ms_raw = ms.clone();
        ms_raw.r_du[1] = s.ars_weight_du_brake * 1e-6;
        ms_raw.u_min[1] = -s.brake_max;
        ms_raw.u_max[1] = s.brake_max;
        ms_raw.du_max[1] = s.brake_rate_max;
        assert!((ms.u_max[1] * MPC_BRAKE_UNIT - s.brake_max).abs() < 1e-9);
        let mut a = Mpc::new(scaled, ms).unwrap();
        let mut b = Mpc::new(raw, ms_raw).unwrap();
        // a truck 2 m right of the reference, yawing and rolling, in wind, bank and a driver steer
        let mut x0 = vec![0.01, 0.05, 0.02, 0.05, -2.0, 0.03];
        if a.model().a.nrows() > x0.len() {
            x0.push(0.1); // the driver-steer forecast's initial value
        }
        let x0 = DVector::from_vec(x0);
        let w = DVector::from_column_slice(&[5500.0, 0.17, 0.1]);
        let y_ref = DVector::from_column_slice(&[0.0, 0.0]);
        let u0 = DVector::from_column_slice(&[0.01, 0.2]);
        let u0_raw = DVector::from_column_slice(&[0.01, 200.0]);
        let off = DVector::zeros(2);
        let ra = a.solve(&MpcInput {
            x0: &x0,
            w: &w,
            u_prev: &u0,
            y_ref: &y_ref,
            u_offset: &off,
        });
        let rb = b.solve(&MpcInput {
            x0: &x0,
            w: &w,
            u_prev: &u0_raw,
            y_ref: &y_ref,
            u_offset: &off,
        });
        eprintln!(
            "kN m: {:?} {} it; N m: {:?} {} it",
            ra.u.as_slice(),
            ra.iterations,
            rb.u.as_slice(),
            rb.iterations
        );
        assert_eq!(ra.status, SolveStatus::Solved);
        assert!((ra.u[0] - rb.u[0]).abs() < 1e-4, "steer");
        assert!(
            (ra.u[1] * MPC_BRAKE_UNIT - rb.u[1]).abs() < 1e-3 * s.brake_max,
            "brake"
        );
        assert!(ra.iterations <= rb.iterations);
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
