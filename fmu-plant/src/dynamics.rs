//! The 8-DoF equations of motion: longitudinal v_x, lateral v_y, yaw rate r, roll (phi, p)
//! of the sprung mass about the roll axis, four wheel spins; plus X, Y, heading, the two
//! steer actuators, the speed-hold integrator, the travelled distance (road.rs) and the two
//! axles' roll on their tyres (loads.rs).
//!
//! Frames: the "yaw frame" moves with the truck in the road plane (x forward, y left,
//! z up) and turns with the yaw rate r. The sprung mass m_s rolls by phi about the roll
//! axis, a longitudinal line at height r_a (= parameter `r`) above the road; its CG is at
//! rho = (0, -h sin phi, r_a + h cos phi) from the ground point O under the unrolled CG
//! (phi > 0 moves it to -y). The unsprung masses (axles) do not roll, their CG at height
//! h_u; all masses are lumped at x = 0 for the dynamics (l_f, l_r are the whole-vehicle
//! CG distances, as in the paper and the linear model), and the inertia tensor is taken in
//! the unrolled frame (|phi| small). Gravity in the yaw frame on a road banked by theta is
//! g (0, sin theta, -cos theta).
//!
//! Sprung-CG acceleration in the yaw frame (a_O = (v_x' - r v_y, v_y' + r v_x, 0)):
//!   a_s = a_O + r' e_z x rho + r e_z x (r e_z x rho) + 2 r e_z x rho' + rho''
//!   a_s,x = v_x' - r v_y + h sin phi r' + 2 r h p cos phi
//!   a_s,y = v_y' + r v_x + h sin phi (r^2 + p^2) - h cos phi p'
//!   a_s,z = -h (cos phi p^2 + sin phi p')
//!
//! Newton (whole truck): m a_O,x + m_s (a_s,x - a_O,x) = sum F_x,
//!                       m a_O,y + m_s (a_s,y - a_O,y) = sum F_y + F_w + m g sin theta.
//! Euler, yaw about O: I_zz r' - I_xz p' + m_s (rho x a_s)_z = M_z + l_w F_w,
//!   (rho x a_s)_z = h sin phi a_s,x.
//! Euler, sprung roll about the roll axis (eq. 4 derived): sum M = I alpha + rho_R x m_s a_s
//! with rho_R = (0, -h sin phi, h cos phi). phi is the roll relative to the road. A bank
//! theta > 0 gives gravity a +y component, i.e. the road is rolled by -theta about x, so the
//! body's absolute roll angle is phi - theta (gravity's moment below is m_s g h sin(phi -
//! theta), the same angle) and its absolute roll acceleration p' - theta'' (P_b = theta'',
//! eq. 6). The road's roll is taken about the roll axis (the roll axis' own lateral
//! acceleration r theta'' is neglected):
//!   (I_xx + m_s h^2)(p' - theta'') - I_xz r' - m_s h cos phi (v_y' + r v_x)
//!     - m_s h^2 r^2 sin phi cos phi
//!   = m_s g h sin(phi - theta) - k_phi phi - b_phi p - (h_w - r_a) cos phi F_w.
//! So P_b enters the roll equation's right-hand side as +(I_xx + m_s h^2) P_b: a quick bank
//! increase first rolls the body relative to the road by +theta (it stays upright in space),
//! opposite to the static lean -m_s g h theta / (k_phi - m_s g h).
//! For small angles this is the reference linear model exactly:
//!   (I_xx + m_s h^2) p' - I_xz r' - m_s h a_y = (m_s g h - k) phi - b p - (h_w - r) F_w
//!                                               - m_s g h theta.
//!
//! The four accelerations follow from the symmetric positive-definite mass matrix
//!   [ m            0            m_s h sphi             0          ] [v_x']
//!   [ 0            m            0                      -m_s h cphi] [v_y']
//!   [ m_s h sphi   0            I_zz + m_s h^2 sphi^2  -I_xz      ] [r'  ]
//!   [ 0            -m_s h cphi  -I_xz                  I_xx+m_s h^2] [p'  ]
//! (Cholesky). Wheels (eq. 5): J_w w_i' = T_drive,i - T_brake,i - T_roll,i - R_w F_x,i.
//! Kinematics (eq. 7, exact in the heading): X' = v_x cos psi - v_y sin psi,
//! Y' = v_x sin psi + v_y cos psi, psi' = r.
//!
//! Road per axle and tyre roll (road.rs, loads.rs): theta above is the bank under the body
//! theta_c = (l_r theta_f + l_f theta_r) / L (the yaw frame's bank: gravity, the body's
//! absolute roll phi - theta_c, the road-roll inertia (I_xx + m_s h^2) theta_c''). The
//! suspension term k_phi phi + b_phi p of the roll equation is the sum of the two axles'
//! suspension moments M_sj. Rigid axles: M_sj = k_j phi_j + b_j p_j with the body's roll
//! relative to axle j, phi_j = phi + theta_j - theta_c, p_j = p + theta_j' - theta_c', so
//!   sum M_sj = k_phi phi + b_phi p + sum_j [k_j (theta_j - theta_c) + b_j (theta_j' - theta_c')]
//! (the road's twist between the axles winds up the suspensions). Compliant tyres:
//! M_sj = k_tj,eff phi_aj - A_j with the axle roll states phi_aj (loads.rs), which carry the
//! lateral force a_y through A_j: it is taken from the previous pass of the load/tyre loop
//! below, which then also waits for a_y to settle (to 1e-9 g).
//!
//! Loads and tyre forces depend on each other (the loads need a_y and p', which need the
//! tyre forces, which need the loads); a fixed-point iteration resolves this algebraic loop
//! at every evaluation. It starts from the static split and stops when no load moves by more
//! than 1e-9 m g; the map contracts (by a factor of about 0.2-0.4 per pass under large load
//! transfer, faster in the linear tyre range where the axle's lateral force does not depend
//! on the left/right split), so it takes 2-12 passes (at most 20).

use crate::loads::{axle_lateral_moment_s, tyre_roll_stiffness_eff};
use crate::loads::{LoadFrame, LoadInputs, Loads, Pass, Trig};
use crate::params::{Params, G};
use crate::profiles;
use crate::road::{self, Banks, RoadHistory};
use crate::tyre::{slip_angle, slip_ratio, slip_speed_floor, Shapes, Tyre};
use crate::wind;
use crate::Inputs;
use nalgebra::{Matrix4, Vector4};

/// Number of states.
pub const NX: usize = 18;
/// State indices.
pub mod ix {
    pub const VX: usize = 0;
    pub const VY: usize = 1;
    pub const R: usize = 2;
    pub const PHI: usize = 3;
    pub const P: usize = 4;
    /// Wheel spins fl, fr, rl, rr at W0..W0+4.
    pub const W0: usize = 5;
    pub const X: usize = 9;
    pub const Y: usize = 10;
    pub const PSI: usize = 11;
    pub const DF: usize = 12;
    pub const DR: usize = 13;
    /// Speed-hold integrator of the speed error [m].
    pub const INT: usize = 14;
    /// Travelled distance s [m], s' = v_x (road.rs: where the rear axle is on the road).
    pub const S: usize = 15;
    /// Tyre roll of the front and rear axle phi_af, phi_ar [rad] (loads.rs; 0 and constant
    /// with rigid tyres).
    pub const PHI_AF: usize = 16;
    pub const PHI_AR: usize = 17;
}

/// The state vector.
pub type State = [f64; NX];

/// Maximum fixed-point passes for the load/tyre loop.
const MAX_PASSES: usize = 20;

/// Result of one evaluation of the equations of motion.
#[derive(Debug, Clone, Copy, Default)]
pub struct Eval {
    /// State derivative.
    pub dx: State,
    /// Vertical loads (unclamped) and LTR.
    pub loads: Loads,
    /// Crosswind side force F_w [N] and the total wind speed [m/s].
    pub f_w: f64,
    pub v_w: f64,
    /// Bank (theta, theta', theta'') under the front axle, the rear axle and the body.
    pub banks: Banks,
    /// Suspension deflection of each axle: the body's roll relative to the axle [rad].
    pub susp: [f64; 2],
    /// Lateral acceleration a_y = v_y' + r v_x [m/s^2].
    pub a_y: f64,
    /// Driver profile steer [rad].
    pub delta_driver: f64,
    /// Speed-hold drive torque, rear axle total [N m].
    pub drive_torque: f64,
    /// Load/tyre loop passes used.
    pub passes: usize,
}

/// Solve L L' x = b for the lower Cholesky factor `l` of the 4x4 mass matrix: the same forward
/// and back substitution as nalgebra's `Cholesky::solve`, operation for operation (column axpy
/// forward, then dot products from the bottom up, each accumulated from 0 in index order), so the
/// result is bit-identical (test `chol_solve4_is_nalgebras_solve_bit_for_bit`). Written out
/// because the generic solve, with its dynamically sized views and bounds bookkeeping, was 18 % of
/// the plant's time for a 4x4 system solved 7-8 times per evaluation (the load fixed point).
fn chol_solve4(l: &Matrix4<f64>, b: &Vector4<f64>) -> Vector4<f64> {
    let mut x = *b;
    for i in 0..4 {
        let c = x[i] / l[(i, i)];
        x[i] = c;
        for j in i + 1..4 {
            x[j] += -c * l[(j, i)];
        }
    }
    for i in (0..4).rev() {
        let mut dot = 0.0;
        for k in i + 1..4 {
            dot += l[(k, i)] * x[k];
        }
        x[i] = (x[i] - dot) / l[(i, i)];
    }
    x
}

/// Wheel positions from the CG: x (fl, fr, rl, rr).
fn wheel_x(p: &Params) -> [f64; 4] {
    [p.l_f, p.l_f, -p.l_r, -p.l_r]
}
/// Wheel positions from the CG: y (left +t_w/2).
fn wheel_y(p: &Params) -> [f64; 4] {
    let t = 0.5 * p.t_w;
    [t, -t, t, -t]
}

/// The tyres: each wheel gets half its axle's cornering stiffness at its static load.
pub fn tyres(p: &Params) -> [Tyre; 4] {
    let front = Tyre {
        c_alpha0: 0.5 * p.c_f,
        fz0: p.fz0_front(),
        cx_norm: p.cx_norm,
        mu: p.mu,
    };
    let rear = Tyre {
        c_alpha0: 0.5 * p.c_r,
        fz0: p.fz0_rear(),
        ..front
    };
    [front, front, rear, rear]
}

/// Smooth sign for torques that oppose the wheel spin (brake, rolling resistance):
/// tanh(w / w0). The regularisation speed w0 is at least 1 rad/s (R_w w0 = 0.5 m/s) and
/// large enough that the locked-wheel stiffness T / (J_w w0) stays below 1 / internal_step.
fn spin_sign(omega: f64, torque: f64, p: &Params) -> f64 {
    let w0 = (torque.abs() * p.internal_step / p.j_w).max(1.0);
    (omega / w0).tanh()
}

/// Steady slip ratio that a wheel needs to carry the normalised force f = F_x / F_z,
/// inverted from the linear range (used only for the initial state).
fn omega_for(p: &Params, v: f64, f_norm: f64) -> f64 {
    let s = f_norm / p.cx_norm;
    if s < 0.0 {
        v * (1.0 + s) / p.r_w
    } else {
        v / (p.r_w * (1.0 - s))
    }
}

/// Initial state: straight running at vx0, wheels at their rolling-resistance slip,
/// speed-hold integrator at the torque that balances rolling resistance.
pub fn initial_state(p: &Params) -> State {
    let mut x = [0.0; NX];
    let v = p.vx0;
    x[ix::VX] = v;
    let hold = p.speed_hold;
    // Front wheels carry -f_r F_z; with the speed hold the rear wheels push the front
    // wheels' share: f_r F_z0f per rear wheel (so sum F_x = 0).
    let wf = omega_for(p, v, -p.f_roll);
    let fr_norm = if hold {
        p.f_roll * p.fz0_front() / p.fz0_rear()
    } else {
        -p.f_roll
    };
    let wr = omega_for(p, v, fr_norm);
    x[ix::W0] = wf;
    x[ix::W0 + 1] = wf;
    x[ix::W0 + 2] = wr;
    x[ix::W0 + 3] = wr;
    if hold && p.speed_ki > 0.0 {
        x[ix::INT] = p.f_roll * p.m() * G * p.r_w / p.speed_ki;
    }
    x
}

/// Speed-hold drive torque (rear axle total) and the integrator's derivative: PI on
/// e = vx0 - v_x, saturated at +-drive_torque_max, integration stopped while saturated
/// in the direction of the error (anti-windup).
fn speed_hold(p: &Params, x: &State) -> (f64, f64) {
    if !p.speed_hold {
        return (0.0, 0.0);
    }
    let e = p.vx0 - x[ix::VX];
    let raw = p.speed_kp * e + p.speed_ki * x[ix::INT];
    let t = raw.clamp(-p.drive_torque_max, p.drive_torque_max);
    let winding = (raw > p.drive_torque_max && e > 0.0) || (raw < -p.drive_torque_max && e < 0.0);
    (t, if winding { 0.0 } else { e })
}

/// Steer actuator: command limited to +-steer_max, first-order servo with time constant
/// steer_tau, rate limited to +-steer_rate_max.
fn steer_rate(p: &Params, command: f64, actual: f64) -> f64 {
    let cmd = command.clamp(-p.steer_max, p.steer_max);
    ((cmd - actual) / p.steer_tau).clamp(-p.steer_rate_max, p.steer_rate_max)
}

/// Evaluate the equations of motion at (t, x) with inputs u held; `road` holds the bank
/// input the front axle met (road.rs).
pub fn evaluate(
    p: &Params,
    u: &Inputs,
    road: &RoadHistory,
    t: f64,
    x: &State,
) -> Result<Eval, String> {
    let (vx, vy, r, phi, pr) = (x[ix::VX], x[ix::VY], x[ix::R], x[ix::PHI], x[ix::P]);
    let m = p.m();
    let (sphi, cphi) = phi.sin_cos();

    // Disturbances and driver.
    let v_w = u.wind_speed + profiles::wind(p, t);
    let f_w = wind::side_force(p.rho_air, p.c_y, p.s_w, p.wind_beta_sat, vx, v_w);
    let banks = road::banks(p, u, road, t, x);
    // The yaw frame's bank (under the body) and each axle's.
    let (theta, ddth) = (banks.body.0, banks.body.2);
    let theta_axle = [banks.front.0, banks.rear.0];
    // Body roll relative to the road at each axle (phi_j, p_j), and the twist the road's
    // bank difference puts into the rigid-axle suspensions (module doc).
    let (susp_rel, twist) = if p.road_axle_delay {
        let rel = |b: road::Bank| (phi + (b.0 - theta), pr + (b.1 - banks.body.1));
        let (f, r) = (rel(banks.front), rel(banks.rear));
        let twist = p.k_f * (banks.front.0 - theta)
            + p.k_r * (banks.rear.0 - theta)
            + p.b_f * (banks.front.1 - banks.body.1)
            + p.b_r * (banks.rear.1 - banks.body.1);
        ([f, r], twist)
    } else {
        ([(phi, pr); 2], 0.0)
    };
    let compliant = p.tyre_roll_compliance;
    let phi_a = [x[ix::PHI_AF], x[ix::PHI_AR]];
    let tyre_roll = compliant.then_some(phi_a);
    let k_t_eff = tyre_roll_stiffness_eff(p);
    let m_uj = [p.m_uf, p.m_ur];
    let delta_driver = profiles::driver(p, t);

    // Actuators.
    let (df, dr) = (x[ix::DF], x[ix::DR]);
    let (t_drive, d_int) = speed_hold(p, x);
    let brakes = [
        0.0,
        0.0,
        u.brake_torque_rl.max(0.0),
        u.brake_torque_rr.max(0.0),
    ];
    let drive = [0.0, 0.0, 0.5 * t_drive, 0.5 * t_drive];

    // Wheel kinematics (velocity of each wheel centre, wheel frame).
    let xs = wheel_x(p);
    let ys = wheel_y(p);
    let tyres = tyres(p);
    let v_floor = slip_speed_floor(
        p.r_w,
        p.cx_norm,
        2.0 * p.fz0_front().max(p.fz0_rear()),
        p.j_w,
        p.internal_step,
    );
    let mut alpha = [0.0; 4];
    let mut slip = [0.0; 4];
    let mut sc = [(0.0, 0.0); 4];
    let mut shapes = [Shapes::default(); 4];
    // (sin, cos) of the front and rear road-wheel steer, once per axle
    let sc_axle = [df.sin_cos(), dr.sin_cos()];
    for i in 0..4 {
        let delta = if i < 2 { df } else { dr };
        let vxi = vx - ys[i] * r;
        let vyi = vy + xs[i] * r;
        let (sd, cd) = sc_axle[i / 2];
        sc[i] = (sd, cd);
        alpha[i] = slip_angle(delta, vxi, vyi);
        slip[i] = slip_ratio(p.r_w, x[ix::W0 + i], vxi * cd + vyi * sd, v_floor);
        shapes[i] = tyres[i].shapes(alpha[i], slip[i]);
    }

    // Mass matrix (module doc), constant over the fixed-point loop.
    let msh = p.m_s * p.h;
    let mm = Matrix4::new(
        m,
        0.0,
        msh * sphi,
        0.0,
        0.0,
        m,
        0.0,
        -msh * cphi,
        msh * sphi,
        0.0,
        p.i_zz + msh * p.h * sphi * sphi,
        -p.i_xz,
        0.0,
        -msh * cphi,
        -p.i_xz,
        p.i_xx + msh * p.h,
    );
    let chol = mm
        .cholesky()
        .ok_or_else(|| "mass matrix not positive definite".to_string())?
        .unpack();

    // Fixed point: loads -> tyre forces -> accelerations -> loads. What does not change
    // over the passes is computed once: the trigonometry of the loads and of the moments.
    let q0 = LoadInputs {
        phi,
        p: pr,
        theta: theta_axle,
        susp: susp_rel,
        tyre_roll,
        ..Default::default()
    };
    let trig = Trig::with_phi((sphi, cphi), theta_axle);
    let (sin_theta, sin_phi_abs) = (theta.sin(), (phi - theta).sin());
    let frame = LoadFrame::new(p, &q0, &trig);
    let mut loads = frame.loads(p, &Pass::default());
    let mut acc = Vector4::zeros();
    let mut fxw = [0.0; 4];
    let mut fy_last = [0.0; 2];
    let mut passes = 0;
    for pass in 1..=MAX_PASSES {
        passes = pass;
        let fz = loads.clamped();
        let (mut fx_sum, mut fy_sum, mut mz) = (0.0, 0.0, 0.0);
        let mut fy_axle = [0.0; 2];
        for i in 0..4 {
            let (fx_w, fy_w) = tyres[i].forces_from(fz[i], &shapes[i]);
            fxw[i] = fx_w;
            let (sd, cd) = sc[i];
            let fxb = fx_w * cd - fy_w * sd;
            let fyb = fx_w * sd + fy_w * cd;
            fx_sum += fxb;
            fy_sum += fyb;
            fy_axle[i / 2] += fyb;
            mz += xs[i] * fyb - ys[i] * fxb;
        }
        // Suspension moments on the body (module doc): [spring, damper, twist] for rigid
        // axles, [sum M_sj, 0, 0] with compliant tyres (a_y from the previous pass).
        let a_y_prev = acc[1] + r * vx;
        let susp = if compliant {
            let m_s: f64 = (0..2)
                .map(|j| {
                    k_t_eff[j] * phi_a[j]
                        - axle_lateral_moment_s(p, fy_axle[j], m_uj[j], a_y_prev, trig.sin_theta[j])
                })
                .sum();
            [m_s, 0.0, 0.0]
        } else {
            [p.k_phi() * phi, p.b_phi() * pr, twist]
        };
        let rhs = Vector4::new(
            fx_sum + m * r * vy - 2.0 * msh * r * pr * cphi,
            fy_sum + f_w + m * G * sin_theta - m * r * vx - msh * sphi * (r * r + pr * pr),
            mz + p.l_w * f_w + msh * sphi * (r * vy - 2.0 * r * p.h * pr * cphi),
            msh * G * sin_phi_abs - susp[0] - susp[1] - susp[2] - (p.h_w - p.r) * cphi * f_w
                + msh * cphi * r * vx
                + msh * p.h * r * r * sphi * cphi
                + (p.i_xx + msh * p.h) * ddth,
        );
        acc = chol_solve4(&chol, &rhs);
        let new = frame.loads(
            p,
            &Pass {
                p_dot: acc[3],
                a_y: acc[1] + r * vx,
                fy_front: fy_axle[0],
                fy_rear: fy_axle[1],
                fx_total: fx_sum,
            },
        );
        let change = new
            .fz
            .iter()
            .zip(loads.fz.iter())
            .fold(0.0f64, |a, (n, o)| a.max((n - o).abs()));
        loads = new;
        fy_last = fy_axle;
        let a_y_settled = !compliant || (acc[1] + r * vx - a_y_prev).abs() <= 1e-9 * G;
        if change <= 1e-9 * m * G && a_y_settled {
            break;
        }
    }

    let total = loads.fz.iter().sum::<f64>();
    if total < 0.1 * m * G {
        return Err(format!(
            "total vertical tyre load {total:.0} N at t = {t}: the truck is leaving the ground, \
             beyond the range of this model"
        ));
    }

    // Wheel spins (eq. 5).
    let fz = loads.clamped();
    let mut dx = [0.0; NX];
    for i in 0..4 {
        let w = x[ix::W0 + i];
        let t_roll = p.f_roll * fz[i] * p.r_w;
        let t_opp = brakes[i] * spin_sign(w, brakes[i], p) + t_roll * spin_sign(w, t_roll, p);
        dx[ix::W0 + i] = (drive[i] - t_opp - p.r_w * fxw[i]) / p.j_w;
    }
    let psi = x[ix::PSI];
    let (spsi, cpsi) = psi.sin_cos();
    dx[ix::VX] = acc[0];
    dx[ix::VY] = acc[1];
    dx[ix::R] = acc[2];
    dx[ix::PHI] = pr;
    dx[ix::P] = acc[3];
    dx[ix::X] = vx * cpsi - vy * spsi;
    dx[ix::Y] = vx * spsi + vy * cpsi;
    dx[ix::PSI] = r;
    dx[ix::DF] = steer_rate(p, u.delta_f + delta_driver, df);
    dx[ix::DR] = steer_rate(p, u.delta_r, dr);
    dx[ix::INT] = d_int;
    dx[ix::S] = vx;
    // Suspension deflection (body relative to each axle) and, with compliant tyres, the
    // axle roll rates phi_aj' = [k_j (phi_j - phi_aj) + b_j p_j + A_j - k_tj,eff phi_aj] / b_j
    // (loads.rs).
    let mut susp = [susp_rel[0].0, susp_rel[1].0];
    if compliant {
        let a_y = acc[1] + r * vx;
        let (k, b) = ([p.k_f, p.k_r], [p.b_f, p.b_r]);
        for j in 0..2 {
            let a_j = axle_lateral_moment_s(p, fy_last[j], m_uj[j], a_y, trig.sin_theta[j]);
            let (phi_j, p_j) = susp_rel[j];
            dx[ix::PHI_AF + j] =
                (k[j] * (phi_j - phi_a[j]) + b[j] * p_j + a_j - k_t_eff[j] * phi_a[j]) / b[j];
            susp[j] = phi_j - phi_a[j];
        }
    }

    if dx.iter().any(|v| !v.is_finite()) {
        return Err(format!("state derivative is not finite at t = {t}"));
    }
    Ok(Eval {
        dx,
        loads,
        f_w,
        v_w,
        banks,
        susp,
        a_y: acc[1] + r * vx,
        delta_driver,
        drive_torque: t_drive,
        passes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit-identity with nalgebra's Cholesky solve, on random SPD matrices of the mass matrix's
    /// scales (entries from 1e0 to 1e5 and mixed signs) and random right-hand sides: the plant's
    /// results do not move by a single bit with the hand-written substitution.
    #[test]
    fn chol_solve4_is_nalgebras_solve_bit_for_bit() {
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for k in 0..20_000 {
            let scale = 10f64.powi(k % 6);
            let g = Matrix4::from_fn(|_, _| rnd() * scale);
            let a = g * g.transpose() + Matrix4::identity() * (1e-3 * scale * scale);
            let b = Vector4::from_fn(|_, _| rnd() * 1e4);
            let chol = a.cholesky().unwrap();
            let want = chol.solve(&b);
            let got = chol_solve4(&chol.unpack(), &b);
            for i in 0..4 {
                assert_eq!(got[i].to_bits(), want[i].to_bits(), "case {k}, row {i}");
            }
        }
    }
}
