//! Vertical tyre loads from the moment balance of each axle, the load transfer ratio
//! (eq. 15) and wheel lift.
//!
//! Axle j (front f / rear r), unsprung mass m_uj with CG at height h_u, roll centre (where
//! the sprung body's lateral force acts) at the roll-axis height r, left wheel at
//! y = +t_w/2, right at -t_w/2. Forces on the axle: tyre loads Fz_l, Fz_r and tyre lateral
//! forces F_y,j (at the ground), gravity m_uj g (sin theta along +y, -cos theta along z),
//! the sprung body's reaction -F_Rj at height r and the suspension roll moment
//! +(k_j phi + b_j p) (the body feels -(k_j phi + b_j p)). Moments about the axle's ground
//! centre (x axis), d'Alembert with the axle's lateral acceleration a_y (no unsprung roll):
//!
//!   (t_w/2)(Fz_l - Fz_r) + r F_Rj + k_j phi + b_j p - h_u m_uj g sin theta = -h_u m_uj a_y.
//!
//! The axle's lateral balance m_uj a_y = F_y,j + m_uj g sin theta - F_Rj gives F_Rj, so
//!
//!   Fz_r - Fz_l = (2/t_w) [k_j phi + b_j p + r F_y,j - (r - h_u) m_uj (a_y - g sin theta)].
//!
//! Summed over both axles and with the lateral balance of the whole truck this is exactly
//! the linear LTR formula of NAMES.md / design.md sec. 8 (wind and bank enter through
//! F_y and a_y): sum (Fz_r - Fz_l) = (2/t_w)[k phi + b p + r m_s (a_y - h p') + h_u m_u a_y
//! - r F_w - (m_s r + m_u h_u) g theta] for small angles.
//!
//! Axle loads: the total ground reaction is m g cos theta + m_s a_s,z (the sprung CG's
//! vertical acceleration a_s,z = -h (cos phi p^2 + sin phi p')), split statically by
//! l_r/L and l_f/L, plus the longitudinal load transfer h_cg sum(F_x) / L
//! (h_cg = (m_s (r + h cos phi) + m_u h_u) / m, no aerodynamic drag).

use crate::params::{Params, G};

/// What the load balance needs from the motion.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadInputs {
    /// Roll angle [rad] and rate [rad/s].
    pub phi: f64,
    pub p: f64,
    /// Roll acceleration [rad/s^2].
    pub p_dot: f64,
    /// Lateral acceleration of the axles a_y = v_y' + r v_x [m/s^2].
    pub a_y: f64,
    /// Body-frame lateral tyre force of the front and rear axle [N].
    pub fy_front: f64,
    pub fy_rear: f64,
    /// Sum of the body-frame longitudinal tyre forces [N].
    pub fx_total: f64,
    /// Road bank [rad].
    pub theta: f64,
}

/// Vertical loads, wheel order fl, fr, rl, rr.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Loads {
    /// Unclamped loads [N] (< 0: the balance would need the ground to pull: lifted).
    pub fz: [f64; 4],
    /// LTR (eq. 15) from the unclamped loads; |LTR| > 1 when a side has lifted.
    pub ltr: f64,
}

impl Loads {
    /// Loads the tyres see: max(F_z, 0).
    pub fn clamped(&self) -> [f64; 4] {
        self.fz.map(|f| f.max(0.0))
    }
    /// True while any wheel is off the ground (unclamped load <= 0).
    pub fn wheel_lift(&self) -> bool {
        self.fz.iter().any(|&f| f <= 0.0)
    }
}

/// The axle moment balances (module doc).
pub fn vertical_loads(p: &Params, q: &LoadInputs) -> Loads {
    let m = p.m();
    let l = p.wheelbase();
    let (sphi, cphi) = q.phi.sin_cos();
    let a_sz = -p.h * (cphi * q.p * q.p + sphi * q.p_dot);
    let w = m * G * q.theta.cos() + p.m_s * a_sz;
    let h_cg = (p.m_s * (p.r + p.h * cphi) + p.m_u() * p.h_u) / m;
    let f_axle = [
        w * p.l_r / l - h_cg * q.fx_total / l,
        w * p.l_f / l + h_cg * q.fx_total / l,
    ];
    let gs = G * q.theta.sin();
    let delta = |k: f64, b: f64, fy: f64, mu: f64| {
        2.0 / p.t_w * (k * q.phi + b * q.p + p.r * fy - (p.r - p.h_u) * mu * (q.a_y - gs))
    };
    let d = [
        delta(p.k_f, p.b_f, q.fy_front, p.m_uf),
        delta(p.k_r, p.b_r, q.fy_rear, p.m_ur),
    ];
    let fz = [
        0.5 * (f_axle[0] - d[0]),
        0.5 * (f_axle[0] + d[0]),
        0.5 * (f_axle[1] - d[1]),
        0.5 * (f_axle[1] + d[1]),
    ];
    let ltr = (d[0] + d[1]) / (f_axle[0] + f_axle[1]);
    Loads { fz, ltr }
}
