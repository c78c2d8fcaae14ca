//! The MPC law (eqs. 39-42, 44-47, [`crate::mpc`]), for either actuation: its prediction model
//! and settings from the parameters, and the per-sample problem data (state, disturbances,
//! reference, previous move) on reused buffers.

use super::actuation::Actuator;
use super::{Measurements, Outputs, SampleInput};
use crate::c2d::c2d;
use crate::inplace::ensure_len;
use crate::linear_model::{input, LinearModel, NX};
use crate::mpc::{Mpc, MpcInput, MpcSettings, PredictionModel, SolveStatus};
use crate::settings::{Actuation, Settings};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// MPC prediction model at Ts (eq. 39 / 44-45): AFS: states [beta, r, phi, p], input delta_f,
/// outputs [LTR, phi]; ARS+DBC: states [beta, r, phi, p, Y, psi], inputs [delta_r, T_rl - T_rr]
/// (the differential acts as +T on the left wheel or -T on the right one: same yaw moment
/// t_w/(2 R_w) dT), outputs [Y, LTR], the brake input in kN m
/// ([`MPC_BRAKE_UNIT`](super::MPC_BRAKE_UNIT)).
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
    let act = act.actuator();
    let (a, b, bw) = act.model(lm);
    let n0 = act.n_states();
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
    let ucols = act.inputs;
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
    let scale = act.mpc_unit;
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
        .zip(scale)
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
    // the tracked output (AFS phi, ARS+DBC Y) and the LTR
    let (row, state) = act.mpc_tracked;
    c[(row, state)] = 1.0;
    let ltr_row = act.mpc_ltr_row;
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
/// kN m, [`MPC_BRAKE_UNIT`](super::MPC_BRAKE_UNIT), so its bounds are converted here).
pub fn mpc_settings(s: &Settings) -> MpcSettings {
    let act = s.actuation.actuator();
    let nu = act.nu();
    let (umax, rate) = act.limits(s);
    let (mut umax, mut rate) = (umax[..nu].to_vec(), rate[..nu].to_vec());
    for (k, unit) in act.mpc_unit.iter().enumerate() {
        umax[k] /= unit;
        rate[k] /= unit;
    }
    let (q_y, r_du) = act.mpc_weights(s);
    let soft = vec![(act.mpc_ltr_row, s.ltr_limit)];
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
        per_point_slack: s.mpc_slack_per_point,
    }
}

/// The lateral error Y - Y_ref the ARS+DBC MPC acts on, saturated at +-`lateral_error_max`: a
/// reference governor. Without it a reference far ahead (a lane change faster than the truck can
/// follow) makes the MPC drive the truck to its LTR limit with no margin left for the driver's
/// steer, which the LTR constraint cannot foresee (S3 with the lane change in 3 s: peak |LTR|
/// 1.24 and a wheel lifted for 0.36 s; with 1.5 m, 0.87 and none). The LQC servo saturates its
/// own error at `ars_lqc_lateral_error_max` (in its `sample`), together with its steady target:
/// without the target the saturated integral action leaves 5-6 m of lane error at 15 s in S3.
fn lateral_error(s: &Settings, m: &Measurements) -> f64 {
    (m.y_pos - m.y_ref).clamp(-s.lateral_error_max, s.lateral_error_max)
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
    /// Buffers sized for `mpc` with the controlled inputs of `act`.
    fn new(mpc: &Mpc, act: &Actuator) -> Scratch {
        let nu = act.nu();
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

/// The running MPC: the solver (its model and settings shared; it drops its solver cache on
/// clone) and the buffers of its per-sample data.
#[derive(Serialize, Deserialize)]
pub(super) struct MpcLaw {
    mpc: Mpc,
    #[serde(skip)]
    scratch: Scratch,
}

impl Clone for MpcLaw {
    fn clone(&self) -> Self {
        MpcLaw {
            mpc: self.mpc.clone(),
            scratch: self.scratch.clone(),
        }
    }

    /// The solver copied into the destination's (sharing its model, reusing its active-row
    /// buffer), the destination's buffers kept.
    fn clone_from(&mut self, source: &Self) {
        let MpcLaw { mpc, scratch: _ } = source;
        self.mpc.clone_from(mpc);
    }
}

impl MpcLaw {
    pub fn new(mpc: Mpc, act: &Actuator) -> MpcLaw {
        MpcLaw {
            scratch: Scratch::new(&mpc, act),
            mpc,
        }
    }

    /// Take the solver of a new design (gain scheduling); the buffers are kept.
    pub fn redesign(&mut self, new: MpcLaw) {
        self.mpc = new.mpc;
    }

    /// One sample: solve the QP for the first move into `u_ctrl`, the solver's report into
    /// `out` (a failed solve holds the previous input and is logged).
    pub fn sample(
        &mut self,
        k: &SampleInput,
        u_ctrl: &mut [f64],
        out: &mut Outputs,
        events: &mut Vec<String>,
    ) {
        let (s, m, act, w_hat) = (k.s, k.m, k.act, k.w_hat);
        let mpc = &mut self.mpc;
        let n0 = act.n_states();
        let sc = &mut self.scratch;
        // [x_hat, (Y, psi), (driver steer: the forecast's initial value)]
        ensure_len(&mut sc.x0, mpc.model().a.nrows());
        sc.x0.fill(0.0);
        sc.x0.as_mut_slice()[..NX].copy_from_slice(k.x_hat);
        if act.lane {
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
        sc.y_ref.fill(0.0);
        if act.lane {
            sc.y_ref[act.mpc_tracked.0] = m.y_pos - lateral_error(s, m);
        }
        // the MPC's brake input is in kN m (MPC_BRAKE_UNIT)
        let unit = act.mpc_unit;
        let nu = unit.len();
        ensure_len(&mut sc.u_prev, nu);
        ensure_len(&mut sc.u_off, nu);
        for (j, un) in unit.iter().enumerate() {
            sc.u_prev[j] = u_ctrl.get(j).copied().unwrap_or(f64::NAN) / un;
            sc.u_off[j] = k.offset.get(j).copied().unwrap_or(f64::NAN) / un;
        }
        let n_seq = mpc.settings().hc * mpc.model().b.ncols();
        sc.seq.resize(n_seq, 0.0);
        let rep = mpc.solve_into(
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
        for j in 0..n_out.min(2) {
            u[j] = sc.seq[j];
            if n_out == nu {
                u[j] *= unit[j];
            }
        }
        out.solver_status = match rep.status {
            SolveStatus::Solved => 1,
            SolveStatus::AlmostSolved => 2,
            SolveStatus::Failed => -1,
        };
        if rep.status == SolveStatus::Failed {
            events.push("MPC solve failed: previous input held".into());
        }
        out.solver_iterations = rep.iterations as i32;
        out.solve_time = if rep.solve_time_s.is_finite() {
            rep.solve_time_s
        } else {
            0.0
        };
        let u = &u[..n_out.min(2)];
        if n_out == u_ctrl.len() && u.iter().all(|v| v.is_finite()) {
            u_ctrl.copy_from_slice(u);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::MPC_BRAKE_UNIT;
    use super::*;
    use crate::settings::ControllerKind;

    fn settings() -> Settings {
        Settings::defaults().unwrap()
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
}
