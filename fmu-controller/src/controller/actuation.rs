//! The actuation descriptor: what differs between AFS and ARS+DBC, in one place. Which inputs of
//! the linear model the controller commands, their limits and MPC weights and units, the model
//! the laws predict with (the ARS+DBC laws track the lane: the extended model with Y and psi),
//! the MPC's outputs, and how the command maps onto the four output variables.

use super::Outputs;
use crate::linear_model::{input, LinearModel, NX};
use crate::settings::{Actuation, Settings};
use nalgebra::DMatrix;

/// Unit of the brake-differential input inside the ARS+DBC MPC: kN m. The QP in N m (weight
/// 0.1 per (kN m)^2 = 1e-7 per (N m)^2, next to the steer's 0.1 per rad^2 and outputs of order 1)
/// has a Hessian condition number of about 3.7e12, near the limit of double precision for the
/// interior-point KKT solves; in kN m the Hessian is balanced (the same optimum, fewer iterations).
/// The controller keeps N m everywhere else and converts at the MPC boundary.
pub const MPC_BRAKE_UNIT: f64 = 1e3;

/// What an actuation drives ([`Actuation::actuator`]).
#[derive(Debug, PartialEq)]
pub struct Actuator {
    /// The controlled inputs, as the linear model's input columns they act through: AFS
    /// delta_f alone; ARS+DBC [delta_r, T_rl - T_rr] (the differential acts as +T on the left
    /// wheel or -T on the right one: same yaw moment t_w/(2 R_w) dT, so it uses the T_rl column).
    pub inputs: &'static [usize],
    /// Each controlled input's unit inside the MPC (the brake differential in kN m,
    /// [`MPC_BRAKE_UNIT`]).
    pub mpc_unit: &'static [f64],
    /// The laws track the lane: their model is the extended one, states [beta, r, phi, p, Y, psi]
    /// ([`LinearModel::extended`]), with the measured Y and heading.
    pub lane: bool,
    /// Row of the LTR among the MPC's two outputs.
    pub mpc_ltr_row: usize,
    /// The MPC's other output: (row, the state it reads). AFS the roll angle phi, ARS+DBC the
    /// lateral position Y.
    pub mpc_tracked: (usize, usize),
}

const AFS: Actuator = Actuator {
    inputs: &[input::DELTA_F],
    mpc_unit: &[1.0],
    lane: false,
    mpc_ltr_row: 0,
    mpc_tracked: (1, 2),
};

const ARS_DBC: Actuator = Actuator {
    inputs: &[input::DELTA_R, input::T_RL],
    mpc_unit: &[1.0, MPC_BRAKE_UNIT],
    lane: true,
    mpc_ltr_row: 1,
    mpc_tracked: (0, NX),
};

impl Actuation {
    /// The descriptor of this actuation.
    pub fn actuator(self) -> &'static Actuator {
        match self {
            Actuation::Afs => &AFS,
            Actuation::ArsDbc => &ARS_DBC,
        }
    }
}

/// (magnitude limit, rate limit, MPC move weight) of one controlled input (a linear-model input
/// column of [`Actuator::inputs`]); the move weights per rad^2 (steer) and per (kN m)^2 (brake).
fn input_settings(col: usize, s: &Settings) -> (f64, f64, f64) {
    match col {
        input::DELTA_F => (s.steer_max, s.steer_rate_max, s.mpc_weight_du),
        input::DELTA_R => (
            s.rear_steer_max,
            s.rear_steer_rate_max,
            s.ars_weight_du_steer,
        ),
        _ => (s.brake_max, s.brake_rate_max, s.ars_weight_du_brake),
    }
}

impl Actuator {
    /// Number of controlled inputs.
    pub fn nu(&self) -> usize {
        self.inputs.len()
    }

    /// The input of the linear model the DRC acts through (the first controlled input).
    pub fn drc_input(&self) -> usize {
        self.inputs[0]
    }

    /// States of the laws' model: [beta, r, phi, p] and, tracking the lane, [Y, psi].
    pub fn n_states(&self) -> usize {
        NX + 2 * self.lane as usize
    }

    /// The laws' continuous model (A, B, B_w) with all four inputs: the linear model's, or the
    /// extended one when tracking the lane.
    pub fn model(&self, lm: &LinearModel) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        if self.lane {
            lm.extended()
        } else {
            (lm.a.clone(), lm.b.clone(), lm.bw.clone())
        }
    }

    /// (magnitude, rate) limit per controlled input (the first [`Actuator::nu`] entries).
    pub fn limits(&self, s: &Settings) -> ([f64; 2], [f64; 2]) {
        let (mut umax, mut rate) = ([0.0; 2], [0.0; 2]);
        for (k, &col) in self.inputs.iter().enumerate() {
            (umax[k], rate[k], _) = input_settings(col, s);
        }
        (umax, rate)
    }

    /// The MPC's weights (Tables 2-3): on its outputs (LTR dimensionless, roll per rad^2, Y per
    /// m^2) and on the moves of each controlled input.
    pub fn mpc_weights(&self, s: &Settings) -> (Vec<f64>, Vec<f64>) {
        let q_y = if self.lane {
            vec![s.ars_weight_y, s.ars_weight_ltr]
        } else {
            vec![s.mpc_weight_ltr, s.mpc_weight_roll]
        };
        let r_du = self
            .inputs
            .iter()
            .map(|&c| input_settings(c, s).2)
            .collect();
        (q_y, r_du)
    }

    /// The output variables of the limited command `cmd` (one value per controlled input); the
    /// inputs this actuation does not drive are zero.
    pub fn write_outputs(&self, cmd: &[f64], out: &mut Outputs) {
        out.delta_f = 0.0;
        out.delta_r = 0.0;
        out.t_rl = 0.0;
        out.t_rr = 0.0;
        for (&col, &v) in self.inputs.iter().zip(cmd) {
            match col {
                input::DELTA_F => out.delta_f = v,
                input::DELTA_R => out.delta_r = v,
                _ => {
                    // brake torques >= 0 from the signed differential T_rl - T_rr
                    out.t_rl = v.max(0.0);
                    out.t_rr = (-v).max(0.0);
                }
            }
        }
    }
}
