//! The design assembly: everything derived from the model at one speed, built at initialization
//! and again by gain scheduling: the linear model, the observer design, the DRC gains and the
//! control law of the parameters ([`Law`]).

use super::lqc::LqcLaw;
use super::mpc::{mpc_settings, prediction_model, MpcLaw};
use super::servo::{ars_servo, ServoLaw};
use super::Law;
use crate::drc::{drc_gains, Drc};
use crate::linear_model::{input, LinearModel};
use crate::lqc::LqcDesign;
use crate::mpc::{Mpc, SolverTuning};
use crate::observer::{ObsOptions, ObserverDesign};
use crate::qfilter::QFilter;
use crate::settings::{Actuation, ControllerKind, Settings};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Everything derived from the model at one speed (rebuilt by gain scheduling) but the law's
/// own design, which its [`Law`] holds. Immutable once built and shared (`Arc`), so a copy
/// allocates nothing.
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct Designs {
    pub vx: f64,
    pub lm: Arc<LinearModel>,
    pub drc_gains: [f64; 3],
}

/// A design at one speed: the shared part, the control law (its design, with fresh states) and
/// the observer's design.
pub(super) struct Built {
    pub designs: Designs,
    pub law: Law,
    pub obs: ObserverDesign,
}

impl Designs {
    /// Every design for the settings `s` at the speed `vx`.
    pub fn build(s: &Settings, vx: f64) -> Result<Built, String> {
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
        let act = s.actuation.actuator();
        let drc_gains = drc_gains(&lm, act.drc_input())?;
        let law = match (s.controller, s.actuation) {
            (ControllerKind::Off, _) => Law::Off,
            (ControllerKind::Lqc, Actuation::Afs) => Law::Lqc(LqcLaw::new(LqcDesign::new(
                &lm,
                input::DELTA_F,
                s.ts,
                s.lqc_q1,
                s.lqc_q2,
                s.lqc_r,
            )?)),
            (ControllerKind::Lqc, Actuation::ArsDbc) => {
                Law::Servo(ServoLaw::new(ars_servo(&lm, s)?))
            }
            (ControllerKind::Mpc, _) => Law::Mpc(MpcLaw::new(
                Mpc::with_tuning(
                    prediction_model(&lm, s.actuation, s.ts, s.driver_forecast_tau),
                    mpc_settings(s),
                    SolverTuning {
                        unconstrained_shortcut: s.mpc_certified_shortcuts,
                        ..SolverTuning::default()
                    },
                )?,
                act,
            )),
        };
        Ok(Built {
            designs: Designs {
                vx,
                lm: Arc::new(lm),
                drc_gains,
            },
            law,
            obs,
        })
    }
}

/// The DRC with fresh Q-filters of (gain, tau) per disturbance [F_w, theta, P_b].
pub(super) fn new_drc(gains: [f64; 3], qf: [(f64, f64); 3]) -> Drc {
    Drc::new(gains, qf.map(|(g, tau)| QFilter::new(g, tau)))
}
