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
//! the linear LTR formula of the control design (wind and bank enter through
//! F_y and a_y): sum (Fz_r - Fz_l) = (2/t_w)[k phi + b p + r m_s (a_y - h p') + h_u m_u a_y
//! - r F_w - (m_s r + m_u h_u) g theta] for small angles.
//!
//! Axle loads: the total ground reaction is m g cos theta + m_s a_s,z (the sprung CG's
//! vertical acceleration a_s,z = -h (cos phi p^2 + sin phi p')), split statically by
//! l_r/L and l_f/L, plus the longitudinal load transfer h_cg sum(F_x) / L
//! (h_cg = (m_s (r + h cos phi) + m_u h_u) / m, no aerodynamic drag).
//!
//! **Each axle on its own bank** (road.rs): axle j stands on the road banked by theta_j and
//! the body's road frame is banked by theta_c. The axle's balance above is taken in the
//! axle's own road frame, so gravity's lateral component on its unsprung mass is
//! m_uj g sin theta_j and its vertical load share m g cos theta_j; the suspension deflection
//! is the body's roll relative to that axle, phi_j = phi + theta_j - theta_c (the body's
//! absolute roll is phi - theta_c, the rigid axle's -theta_j), with rate
//! p_j = p + theta_j' - theta_c'. The axle's lateral acceleration in its own frame differs
//! from a_y only in second order (a_y cos(theta_j - theta_c)), and the normal-force
//! components that the axles' different tilts give along the body's y cancel to first
//! order with the static split (Fz_f (theta_f - theta_c) + Fz_r (theta_r - theta_c) =
//! (m g / L^2)(l_r l_f - l_f l_r)(theta_f - theta_r) = 0), so both are neglected:
//!
//!   Fz_r - Fz_l = (2/t_w) [k_j phi_j + b_j p_j + r F_y,j - (r - h_u) m_uj (a_y - g sin theta_j)].
//!
//! **Tyre roll compliance** (`tyre_roll_compliance`): the tyres are vertical springs, so the
//! axle rolls relative to its road by phi_aj (> 0 in the phi sense: right side down) with
//!   (t_w/2)(Fz_r - Fz_l) = k_tj phi_aj        (k_tj the axle's tyre roll stiffness),
//! and the load difference follows from the state phi_aj instead of from the balance. The
//! suspension deflection becomes phi_j - phi_aj. The rolled axle's CG moves to -y by
//! h_u phi_aj and the roll centre, where the body's weight share W_sj (W_sf = m_s g l_r / L,
//! W_sr = m_s g l_f / L) rests on the axle, by r phi_aj: their weights add
//! (m_uj g h_u + W_sj r) phi_aj to the left side of the axle balance above, which with the
//! massless-axle roll (no unsprung roll inertia, as in the rigid balance) becomes
//!   k_tj,eff phi_aj = k_j (phi_j - phi_aj) + b_j (p_j - phi_aj') + A_j,
//!   k_tj,eff = k_tj - r W_sj - h_u m_uj g,   A_j = r F_y,j - (r - h_u) m_uj (a_y - g sin theta_j),
//! a first-order equation for phi_aj (time constant b_j / (k_j + k_tj,eff): 41 ms front,
//! 25 ms rear by default):
//!   phi_aj' = [k_j (phi_j - phi_aj) + b_j p_j + A_j - k_tj,eff phi_aj] / b_j.
//! The moment the suspension passes to the body is then M_sj = k_j (phi_j - phi_aj) +
//! b_j (p_j - phi_aj') = k_tj,eff phi_aj - A_j. As k_tj -> infinity, phi_aj -> 0 and
//! k_tj phi_aj -> the rigid balance. The body's roll about the roll axis is unchanged; the
//! roll axis' lateral motion -r phi_aj'' is neglected in its acceleration (as r theta'' is).

use crate::params::{Params, G};

/// What the load balance needs from the motion.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadInputs {
    /// Body roll angle relative to the road under the body [rad] and rate [rad/s] (for the
    /// sprung CG's vertical acceleration and height).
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
    /// Road bank under the front and the rear axle [rad].
    pub theta: [f64; 2],
    /// Body roll relative to the road at each axle, phi_j [rad], and its rate p_j [rad/s]
    /// (both phi and p without the axle delay).
    pub susp: [(f64, f64); 2],
    /// Tyre roll phi_aj of each axle [rad] when the tyres are compliant (None: rigid).
    pub tyre_roll: Option<[f64; 2]>,
}

/// The effective tyre roll stiffness of each axle, k_tj,eff = k_tj - r W_sj - h_u m_uj g
/// [N m/rad] (module doc).
pub fn tyre_roll_stiffness_eff(p: &Params) -> [f64; 2] {
    let l = p.wheelbase();
    let w_s = [p.m_s * G * p.l_r / l, p.m_s * G * p.l_f / l];
    [
        p.k_tf - p.r * w_s[0] - p.h_u * p.m_uf * G,
        p.k_tr - p.r * w_s[1] - p.h_u * p.m_ur * G,
    ]
}

/// A_j = r F_y,j - (r - h_u) m_uj (a_y - g sin theta_j): the lateral forces' moment that
/// axle j carries to the ground besides the suspension's (module doc) [N m].
pub fn axle_lateral_moment(p: &Params, fy: f64, m_u: f64, a_y: f64, theta: f64) -> f64 {
    axle_lateral_moment_s(p, fy, m_u, a_y, theta.sin())
}

/// [`axle_lateral_moment`] with sin(theta) given.
pub fn axle_lateral_moment_s(p: &Params, fy: f64, m_u: f64, a_y: f64, sin_theta: f64) -> f64 {
    p.r * fy - (p.r - p.h_u) * m_u * (a_y - G * sin_theta)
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

/// The trigonometry of a load balance that stays fixed while the dynamics' load fixed point
/// iterates (roll angle and axle banks do not change within an evaluation): computed once per
/// evaluation instead of once per pass, with the same values.
#[derive(Debug, Clone, Copy)]
pub struct Trig {
    /// (sin, cos) of the body roll phi.
    pub phi: (f64, f64),
    /// sin and cos of each axle's bank theta_j.
    pub sin_theta: [f64; 2],
    pub cos_theta: [f64; 2],
}

impl Trig {
    /// The trigonometric values for q's roll angle and banks.
    pub fn of(q: &LoadInputs) -> Trig {
        Trig::with_phi(q.phi.sin_cos(), q.theta)
    }

    /// The values for a roll angle whose (sin, cos) is known and the banks `theta`.
    pub fn with_phi(phi: (f64, f64), theta: [f64; 2]) -> Trig {
        Trig {
            phi,
            sin_theta: theta.map(f64::sin),
            cos_theta: theta.map(f64::cos),
        }
    }
}

/// The axle moment balances (module doc).
pub fn vertical_loads(p: &Params, q: &LoadInputs) -> Loads {
    vertical_loads_with(p, q, &Trig::of(q))
}

/// [`vertical_loads`] with the roll and bank trigonometry precomputed ([`Trig::of`]).
pub fn vertical_loads_with(p: &Params, q: &LoadInputs, trig: &Trig) -> Loads {
    LoadFrame::new(p, q, trig).loads(p, &Pass::of(q))
}

/// What changes from one pass of the dynamics' load fixed point to the next (the rest of
/// [`LoadInputs`] is fixed over an evaluation and lives in a [`LoadFrame`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Pass {
    pub p_dot: f64,
    pub a_y: f64,
    pub fy_front: f64,
    pub fy_rear: f64,
    pub fx_total: f64,
}

impl Pass {
    /// The per-pass part of `q`.
    pub fn of(q: &LoadInputs) -> Pass {
        Pass {
            p_dot: q.p_dot,
            a_y: q.a_y,
            fy_front: q.fy_front,
            fy_rear: q.fy_rear,
            fx_total: q.fx_total,
        }
    }
}

/// The parts of the load balance that stay fixed while the load fixed point iterates (the roll
/// angle and rate, the banks, the suspension deflections, the tyre roll), each computed with the
/// same operations in the same order as the whole balance, so [`LoadFrame::loads`] gives the same
/// bits as evaluating it from scratch each pass; a pass then costs a few multiplications.
#[derive(Debug, Clone, Copy)]
pub struct LoadFrame {
    l: f64,
    sphi: f64,
    /// cos(phi) p^2 of the sprung CG's vertical acceleration
    c_pp: f64,
    /// m g cos(theta_j)
    mg_cos: [f64; 2],
    h_cg: f64,
    /// the left/right load difference of each axle with compliant tyres (fixed by the state
    /// phi_aj); None: rigid, from the balance each pass
    d_tyre: Option<[f64; 2]>,
    susp: [(f64, f64); 2],
    sin_theta: [f64; 2],
}

impl LoadFrame {
    /// The fixed part of the balance for `q`'s angles, rates and tyre roll.
    pub fn new(p: &Params, q: &LoadInputs, trig: &Trig) -> LoadFrame {
        let m = p.m();
        let (sphi, cphi) = trig.phi;
        LoadFrame {
            l: p.wheelbase(),
            sphi,
            c_pp: cphi * q.p * q.p,
            mg_cos: [m * G * trig.cos_theta[0], m * G * trig.cos_theta[1]],
            h_cg: (p.m_s * (p.r + p.h * cphi) + p.m_u() * p.h_u) / m,
            d_tyre: q.tyre_roll.map(|phi_a| {
                [
                    2.0 / p.t_w * p.k_tf * phi_a[0],
                    2.0 / p.t_w * p.k_tr * phi_a[1],
                ]
            }),
            susp: q.susp,
            sin_theta: trig.sin_theta,
        }
    }

    /// The loads of one pass.
    pub fn loads(&self, p: &Params, q: &Pass) -> Loads {
        let l = self.l;
        let a_sz = -p.h * (self.c_pp + self.sphi * q.p_dot);
        let w = |mg_cos: f64| mg_cos + p.m_s * a_sz;
        let f_axle = [
            w(self.mg_cos[0]) * p.l_r / l - self.h_cg * q.fx_total / l,
            w(self.mg_cos[1]) * p.l_f / l + self.h_cg * q.fx_total / l,
        ];
        let d = match self.d_tyre {
            Some(d) => d,
            None => {
                let delta =
                    |k: f64, b: f64, fy: f64, mu: f64, (phi, pr): (f64, f64), sin_th: f64| {
                        let gs = G * sin_th;
                        2.0 / p.t_w
                            * (k * phi + b * pr + p.r * fy - (p.r - p.h_u) * mu * (q.a_y - gs))
                    };
                [
                    delta(
                        p.k_f,
                        p.b_f,
                        q.fy_front,
                        p.m_uf,
                        self.susp[0],
                        self.sin_theta[0],
                    ),
                    delta(
                        p.k_r,
                        p.b_r,
                        q.fy_rear,
                        p.m_ur,
                        self.susp[1],
                        self.sin_theta[1],
                    ),
                ]
            }
        };
        let fz = [
            0.5 * (f_axle[0] - d[0]),
            0.5 * (f_axle[0] + d[0]),
            0.5 * (f_axle[1] - d[1]),
            0.5 * (f_axle[1] + d[1]),
        ];
        let ltr = (d[0] + d[1]) / (f_axle[0] + f_axle[1]);
        Loads { fz, ltr }
    }
}
