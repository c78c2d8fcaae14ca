//! The standard coupling of the two FMUs (the README's "Coupling"): the one list that the
//! reference run ([`crate::reference`]) connects and that the documentation page and its
//! closed-loop figure show. It is the closed-loop contract's coupling (contract/closed_loop.json,
//! which the co-simulation drivers read); tests/contract.rs checks the two agree.

/// Which FMU a variable belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Plant,
    Controller,
}

impl Side {
    /// The FMU's modelIdentifier.
    pub fn model_identifier(self) -> &'static str {
        match self {
            Side::Plant => "TruckPlant",
            Side::Controller => "RolloverController",
        }
    }
}

/// One connection: an output of `from` to the input `to_var` of the other FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Link {
    pub from: Side,
    pub from_var: &'static str,
    pub to_var: &'static str,
}

const fn plant(from_var: &'static str, to_var: &'static str) -> Link {
    Link {
        from: Side::Plant,
        from_var,
        to_var,
    }
}

const fn ctrl(from_var: &'static str, to_var: &'static str) -> Link {
    Link {
        from: Side::Controller,
        from_var,
        to_var,
    }
}

/// Every connection of the closed loop: 8 measurements to the controller, 4 commands back.
pub const LINKS: [Link; 12] = [
    plant("roll_rate_meas", "roll_rate_meas"),
    plant("roll_angle_meas", "roll_angle_meas"),
    plant("yaw_rate_meas", "yaw_rate_meas"),
    plant("lateral_acceleration_meas", "lateral_acceleration_meas"),
    plant("Y", "Y_meas"),
    plant("heading", "heading_meas"),
    plant("longitudinal_velocity", "vx"),
    plant("delta_f_driver", "delta_f_driver"),
    ctrl("delta_f_cmd", "delta_f"),
    ctrl("delta_r_cmd", "delta_r"),
    ctrl("brake_torque_rl_cmd", "brake_torque_rl"),
    ctrl("brake_torque_rr_cmd", "brake_torque_rr"),
];

/// Inputs that no connection drives: (FMU, input, what to give it).
pub const FREE_INPUTS: [(Side, &str, &str); 3] = [
    (
        Side::Plant,
        "wind_speed",
        "lateral wind [m/s], added to the built-in wind profile (0 if unused)",
    ),
    (
        Side::Plant,
        "road_bank",
        "road bank angle [rad], added to the built-in bank profile (0 if unused)",
    ),
    (
        Side::Controller,
        "Y_ref",
        "reference lateral position [m] for the path-keeping term (0: hold the lane)",
    ),
];

/// The communication step the controller is designed for [s] (its `Ts`).
pub const COMMUNICATION_STEP: f64 = 0.01;
