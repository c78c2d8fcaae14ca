//! LinearTruck: a test FMU of another structure than TruckPlant, for the controller fit's tests
//! (docs/fit.md, "A truck of another structure").
//!
//! A linear single-track lateral-yaw-roll truck at constant speed `vx0` with first-order tyre
//! relaxation, a pure crosswind-pressure force, a static road bank and ideal sensors. It has the
//! plant's interface names (inputs `delta_f`, `delta_r`, `brake_torque_rl`, `brake_torque_rr`,
//! `wind_speed`, `road_bank`; outputs the `*_meas` sensors, `LTR`, `wheel_lift`, ...) and the
//! controller's parameter names for what they mean in both (m_s, h, r, C_f, k_f, ...), so a test
//! knows its truth in the controller's terms.
//!
//! Equations (x forward, y left, z up; phi > 0 moves the sprung CG to -y, the README's convention;
//! states v_y, r, phi, p, the axle side forces F_yf, F_yr, heading psi, lateral position Y):
//!
//! ```text
//! slip:        alpha_f = delta_f - (v_y + l_f r) / v_x,   alpha_r = delta_r - (v_y - l_r r) / v_x
//! relaxation:  F_yf' = (v_x / sigma_f) (C_f alpha_f - F_yf)      (and the same at the rear)
//! wind:        F_w = 1/2 rho C_y S_w v_w |v_w|                    (crosswind pressure only)
//! lateral:     m a_y - m_s h p' = F_yf + F_yr + F_w + m g theta,  a_y = v_y' + v_x r
//! yaw:         I_zz r' - I_xz p' = l_f F_yf - l_r F_yr + l_w F_w + t_w/(2 R_w) (T_rl - T_rr)
//! roll:        (I_xx + m_s h^2) p' - I_xz r' - m_s h a_y
//!                  = (m_s g h - k_phi) phi - b_phi p - (h_w - r) F_w - m_s g h theta
//! ```
//!
//! (Newton-Euler about the roll axis at height r, small angles; the bank theta is held, so the
//! road's roll acceleration is zero.) The LTR comes from the moment balance of the whole truck
//! about the track centre at ground level (the tyres' vertical load difference times t_w/2
//! balances the inertial, gravity and wind moments):
//!
//! ```text
//! LTR = 2/(m g t_w) [ (m_s (r + h) + m_u h_u)(a_y - g theta) + m_s g h phi
//!                     - m_s (r + h) h p' - (I_xx p' - I_xz r') - h_w F_w ]
//! ```
//!
//! Sensors (a truck's IMU, noise-free): gyro p, suspension roll phi, yaw rate r, and the
//! accelerometer's specific force a_y + g (phi - theta). A wheel lifts when |LTR| >= 1.
//! Integration: RK4 with a 1 ms internal step.

fmi2::export_fmu!(LinearTruck);

use fmi2::{InstanceInfo, Logger, Model, ModelResult};
use model_description::{
    Causality, DefaultExperiment, Dependencies, Initial, ModelDescription, VarType, Variability,
    Variable,
};
use serde::{Deserialize, Serialize};

/// Standard gravity [m/s^2].
pub const G: f64 = 9.81;
const INTERNAL_STEP: f64 = 1e-3;

/// Parameters, in value-reference order (vr = index).
pub const PARAMS: &[(&str, f64, &str)] = &[
    ("m_s", 9000.0, "Sprung mass [kg]"),
    ("m_uf", 600.0, "Front unsprung mass [kg]"),
    ("m_ur", 900.0, "Rear unsprung mass [kg]"),
    ("I_xx", 15000.0, "Sprung roll inertia about its CG [kg m2]"),
    ("I_xz", 2500.0, "Roll-yaw product of inertia [kg m2]"),
    ("I_zz", 28000.0, "Yaw inertia [kg m2]"),
    ("h", 1.0, "Sprung CG above the roll axis [m]"),
    ("r", 0.9, "Roll axis above ground [m]"),
    ("h_u", 0.5, "Unsprung CG above ground [m]"),
    ("l_f", 1.7, "CG to front axle [m]"),
    ("l_r", 1.9, "CG to rear axle [m]"),
    ("t_w", 2.0, "Track width [m]"),
    ("C_f", 450e3, "Front axle cornering stiffness [N/rad]"),
    ("C_r", 600e3, "Rear axle cornering stiffness [N/rad]"),
    ("k_f", 300e3, "Front suspension roll stiffness [N m/rad]"),
    ("k_r", 420e3, "Rear suspension roll stiffness [N m/rad]"),
    ("b_f", 60e3, "Front suspension roll damping [N m s/rad]"),
    ("b_r", 60e3, "Rear suspension roll damping [N m s/rad]"),
    ("R_w", 0.5, "Wheel radius [m]"),
    ("l_w", 0.3, "Side-pressure centre ahead of the CG [m]"),
    ("h_w", 2.0, "Side-pressure centre above ground [m]"),
    (
        "C_y_S_w",
        30.0,
        "Side-force coefficient times reference area [m2]",
    ),
    ("rho_air", 1.225, "Air density [kg/m3]"),
    ("sigma_f", 0.8, "Front tyre relaxation length [m]"),
    ("sigma_r", 0.8, "Rear tyre relaxation length [m]"),
    ("vx0", 55.0 / 3.6, "Constant longitudinal speed [m/s]"),
];
const NP: usize = 26;

/// Inputs (vr = NP + index).
pub const INPUTS: &[(&str, &str)] = &[
    ("delta_f", "Front road-wheel steer [rad]"),
    ("delta_r", "Rear road-wheel steer [rad]"),
    ("brake_torque_rl", "Rear-left brake torque [N m]"),
    ("brake_torque_rr", "Rear-right brake torque [N m]"),
    ("wind_speed", "Lateral wind speed [m/s] (> 0 pushes +y)"),
    ("road_bank", "Road bank [rad] (held)"),
];
const NI: usize = 6;

/// Real outputs (vr = NP + NI + index); then the Boolean `wheel_lift`.
pub const OUTPUTS: &[(&str, &str)] = &[
    ("roll_rate_meas", "Gyro roll rate p [rad/s]"),
    ("roll_angle_meas", "Suspension roll angle phi [rad]"),
    ("yaw_rate_meas", "Yaw rate r [rad/s]"),
    (
        "lateral_acceleration_meas",
        "Specific force a_y + g (phi - theta) [m/s2]",
    ),
    ("roll_rate", "Roll rate p [rad/s]"),
    ("roll_angle", "Roll angle phi [rad]"),
    ("yaw_rate", "Yaw rate r [rad/s]"),
    (
        "lateral_acceleration",
        "Lateral acceleration a_y = v_y' + v_x r [m/s2]",
    ),
    ("lateral_velocity", "Lateral velocity v_y [m/s]"),
    ("longitudinal_velocity", "Longitudinal speed v_x [m/s]"),
    ("heading", "Heading psi [rad]"),
    ("X", "Longitudinal position [m]"),
    ("Y", "Lateral position [m]"),
    ("LTR", "Load transfer ratio (ground-moment balance)"),
    ("wind_force", "Lateral wind force F_w [N]"),
    ("bank_angle", "Road bank theta [rad]"),
    ("delta_f_driver", "Driver steer (none: 0) [rad]"),
];
const NO: usize = 17;
const VR_LIFT: u32 = (NP + NI + NO) as u32;

/// Continuous states: v_y, r, phi, p, F_yf, F_yr, psi, Y.
type State = [f64; 8];

/// The model instance.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LinearTruck {
    p: Vec<f64>,
    u: [f64; NI],
    x: State,
    t: f64,
    y: Vec<f64>,
    lift: bool,
}

fn par(p: &[f64], name: &str) -> f64 {
    PARAMS
        .iter()
        .position(|(n, _, _)| *n == name)
        .map(|i| p[i])
        .unwrap_or(f64::NAN)
}

/// What one evaluation of the equations gives: the state derivative and the outputs' parts.
struct Eval {
    dx: State,
    a_y: f64,
    f_w: f64,
    ltr: f64,
}

/// Solve the 3x3 system M z = b (Cramer's rule; M is the positive-definite mass matrix).
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Result<[f64; 3], String> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if !(d.is_finite() && d.abs() > 0.0) {
        return Err("singular mass matrix (check m_s, h, I_xx, I_xz, I_zz)".into());
    }
    let mut z = [0.0; 3];
    for (j, zj) in z.iter_mut().enumerate() {
        let mut mj = m;
        for i in 0..3 {
            mj[i][j] = b[i];
        }
        *zj = det(mj) / d;
    }
    Ok(z)
}

impl LinearTruck {
    fn eval(&self, x: &State) -> Result<Eval, String> {
        let p = &self.p;
        let g = |n| par(p, n);
        let (ms, mu) = (g("m_s"), g("m_uf") + g("m_ur"));
        let m = ms + mu;
        let (h, ra, hu) = (g("h"), g("r"), g("h_u"));
        let (lf, lr, tw) = (g("l_f"), g("l_r"), g("t_w"));
        let (ixx, ixz, izz) = (g("I_xx"), g("I_xz"), g("I_zz"));
        let (k, b) = (g("k_f") + g("k_r"), g("b_f") + g("b_r"));
        let v = g("vx0");
        let [df, dr, trl, trr, vw, th] = self.u;
        let [vy, r, phi, pr, fyf, fyr, psi, _y] = *x;
        // slip angles and the relaxation of the axle forces
        let af = df - (vy + lf * r) / v;
        let ar = dr - (vy - lr * r) / v;
        let dfyf = v / g("sigma_f") * (g("C_f") * af - fyf);
        let dfyr = v / g("sigma_r") * (g("C_r") * ar - fyr);
        // crosswind pressure
        let f_w = 0.5 * g("rho_air") * g("C_y_S_w") * vw * vw.abs();
        let mz = tw / (2.0 * g("R_w")) * (trl - trr);
        let j = ixx + ms * h * h;
        // unknowns z = [v_y', r', p'] with a_y = v_y' + v r
        let mm = [[m, 0.0, -ms * h], [0.0, izz, -ixz], [-ms * h, -ixz, j]];
        let rhs = [
            fyf + fyr + f_w + m * G * th - m * v * r,
            lf * fyf - lr * fyr + g("l_w") * f_w + mz,
            (ms * G * h - k) * phi - b * pr - (g("h_w") - ra) * f_w - ms * G * h * th
                + ms * h * v * r,
        ];
        let [dvy, dr_, dp] = solve3(mm, rhs)?;
        let a_y = dvy + v * r;
        let hh = ms * (ra + h) + mu * hu;
        let ltr = 2.0 / (m * G * tw)
            * (hh * (a_y - G * th) + ms * G * h * phi
                - ms * (ra + h) * h * dp
                - (ixx * dp - ixz * dr_)
                - g("h_w") * f_w);
        let dx = [dvy, dr_, pr, dp, dfyf, dfyr, r, v * (vy / v + psi)];
        Ok(Eval { dx, a_y, f_w, ltr })
    }

    fn outputs(&mut self) -> Result<(), String> {
        let e = self.eval(&self.x)?;
        let [vy, r, phi, pr, _, _, psi, y] = self.x;
        let th = self.u[5];
        let v = par(&self.p, "vx0");
        self.y = vec![
            pr,
            phi,
            r,
            e.a_y + G * (phi - th),
            pr,
            phi,
            r,
            e.a_y,
            vy,
            v,
            psi,
            v * self.t,
            y,
            e.ltr,
            e.f_w,
            th,
            0.0,
        ];
        self.lift = e.ltr.abs() >= 1.0;
        if self.y.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(format!("non-finite output at t = {}", self.t))
        }
    }

    fn rk4(&self, x: &State, h: f64) -> Result<State, String> {
        let add = |a: &State, k: &State, s: f64| {
            let mut o = *a;
            for i in 0..8 {
                o[i] += s * k[i];
            }
            o
        };
        let k1 = self.eval(x)?.dx;
        let k2 = self.eval(&add(x, &k1, h / 2.0))?.dx;
        let k3 = self.eval(&add(x, &k2, h / 2.0))?.dx;
        let k4 = self.eval(&add(x, &k3, h))?.dx;
        let mut o = *x;
        for i in 0..8 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(o)
    }
}

fn real(start: Option<f64>) -> VarType {
    VarType::Real {
        start,
        min: None,
        max: None,
        unit: None,
        display_unit: None,
    }
}

impl Model for LinearTruck {
    fn model_description() -> ModelDescription {
        let mut variables = Vec::new();
        for (i, (name, start, d)) in PARAMS.iter().enumerate() {
            variables.push(Variable {
                name,
                value_reference: i as u32,
                description: d,
                causality: Causality::Parameter,
                variability: Variability::Fixed,
                initial: Some(Initial::Exact),
                var_type: real(Some(*start)),
                dependencies: Dependencies::default(),
            });
        }
        for (i, (name, d)) in INPUTS.iter().enumerate() {
            variables.push(Variable {
                name,
                value_reference: (NP + i) as u32,
                description: d,
                causality: Causality::Input,
                variability: Variability::Continuous,
                initial: None,
                var_type: real(Some(0.0)),
                dependencies: Dependencies::default(),
            });
        }
        for (i, (name, d)) in OUTPUTS.iter().enumerate() {
            variables.push(Variable {
                name,
                value_reference: (NP + NI + i) as u32,
                description: d,
                causality: Causality::Output,
                variability: Variability::Continuous,
                initial: Some(Initial::Calculated),
                var_type: real(None),
                // outputs change only in fmi2DoStep (no direct feedthrough); initial unknowns
                // left undeclared (depend on everything, as FMI 2.0 reads an absent list)
                dependencies: Dependencies {
                    output: Some(Vec::new()),
                    initial: None,
                },
            });
        }
        variables.push(Variable {
            name: "wheel_lift",
            value_reference: VR_LIFT,
            description: "A wheel has lifted: |LTR| >= 1",
            causality: Causality::Output,
            variability: Variability::Discrete,
            initial: Some(Initial::Calculated),
            var_type: VarType::Boolean { start: None },
            dependencies: Dependencies {
                output: Some(Vec::new()),
                initial: None,
            },
        });
        ModelDescription {
            model_name: "LinearTruck",
            model_identifier: "LinearTruck",
            description: "Test truck: linear single-track roll model with tyre relaxation (controller-fit tests)",
            author: fmi2::provenance::AUTHOR,
            version: env!("CARGO_PKG_VERSION"),
            copyright: fmi2::provenance::COPYRIGHT,
            license: fmi2::provenance::LICENSE,
            generation_tool: "linear-truck (Rust)",
            units: Vec::new(),
            log_categories: fmi2::standard_log_categories(),
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 15.0,
                tolerance: None,
                step_size: 0.01,
            },
            variables,
        }
    }

    fn new(_info: &InstanceInfo) -> Self {
        LinearTruck {
            p: PARAMS.iter().map(|(_, s, _)| *s).collect(),
            u: [0.0; NI],
            x: [0.0; 8],
            t: 0.0,
            y: vec![0.0; NO],
            lift: false,
        }
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        let i = vr as usize;
        if i < NP {
            self.p.get(i).copied()
        } else if i < NP + NI {
            self.u.get(i - NP).copied()
        } else {
            self.y.get(i - NP - NI).copied()
        }
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult {
        let i = vr as usize;
        if i < NP {
            self.p[i] = value;
            Ok(())
        } else if i < NP + NI {
            self.u[i - NP] = value;
            Ok(())
        } else {
            Err(format!("value reference {vr} is not settable"))
        }
    }

    fn get_boolean(&self, vr: u32) -> Option<bool> {
        (vr == VR_LIFT).then_some(self.lift)
    }

    fn exit_initialization(&mut self, start_time: f64, _log: &mut dyn Logger) -> ModelResult {
        for (i, (name, _, _)) in PARAMS.iter().enumerate() {
            let v = self.p[i];
            let may_be_zero = matches!(*name, "I_xz" | "l_w" | "h_w" | "C_y_S_w" | "h_u");
            if !v.is_finite() || v < 0.0 || (v == 0.0 && !may_be_zero) {
                return Err(format!("parameter {name} must be finite and > 0 (got {v})"));
            }
        }
        self.t = start_time;
        self.x = [0.0; 8];
        self.outputs()
    }

    fn max_step_size(&self) -> f64 {
        10.0
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Logger) -> ModelResult {
        let n = (h / INTERNAL_STEP).ceil().max(1.0) as usize;
        let dt = h / n as f64;
        let mut x = self.x;
        for _ in 0..n {
            x = self.rk4(&x, dt)?;
        }
        let old = (self.x, self.t);
        self.x = x;
        self.t += h;
        if let Err(e) = self.outputs() {
            (self.x, self.t) = old;
            return Err(e);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truck() -> LinearTruck {
        let info = InstanceInfo {
            instance_name: "t".into(),
            resource_location: String::new(),
        };
        LinearTruck::new(&info)
    }

    /// The steady turn at a small steer: with relaxed forces, the lateral and yaw balances of the
    /// linear single-track model solved by hand (Cramer's rule on beta, r with F_y = C alpha)
    /// give the yaw rate; the integrated model settles to it.
    #[test]
    fn steady_yaw_rate_equals_the_hand_solved_single_track() {
        let mut t = truck();
        t.u[0] = 0.01;
        let mut x = [0.0; 8];
        for _ in 0..20000 {
            x = t.rk4(&x, 1e-3).unwrap();
        }
        let g = |n| par(&t.p, n);
        let (m, v) = (g("m_s") + g("m_uf") + g("m_ur"), g("vx0"));
        let (cf, cr, lf, lr) = (g("C_f"), g("C_r"), g("l_f"), g("l_r"));
        let (a11, a12) = (cf + cr, m * v + (cf * lf - cr * lr) / v);
        let (a21, a22) = (cf * lf - cr * lr, (cf * lf * lf + cr * lr * lr) / v);
        let (b1, b2) = (cf * 0.01, cf * lf * 0.01);
        let r = (a11 * b2 - a21 * b1) / (a11 * a22 - a12 * a21);
        assert!((x[1] - r).abs() < 1e-6 * r.abs(), "{} vs {r}", x[1]);
    }
}
