//! Small linear truck models for the MPC's tests (`tests/mpc.rs`), the `mpc_dump` cross-check and the
//! `bench_mpc` timing.
//!
//! These are fixtures of the right size and dynamics, not the controller's internal model (that lives in
//! the controller's own linear model). Convention of the README: x forward, y left, z up, `phi`
//! right-hand about x (so `phi > 0` moves the sprung CG to -y), `F_w > 0` pushes +y, `theta > 0` gives gravity
//! a `+g theta` component along +y.
//!
//! Single-track lateral-yaw-roll model, states `[beta, r, phi, p]`, linear tyres
//! `F_yf = C_f (delta_f - beta - l_f r / v)`, `F_yr = C_r (delta_r - beta + l_r r / v)`,
//! lateral acceleration `a_y = v (beta' + r)`. Newton-Euler, derived here:
//!
//! ```text
//! lateral: m a_y - m_s h p'                    = F_yf + F_yr + F_w + m g theta
//!   (the sprung CG sits at -h phi, so its lateral acceleration is a_y - h p')
//! yaw:     I_zz r' - I_xz p'                   = l_f F_yf - l_r F_yr + l_w F_w + M_z
//! roll:    (I_xx + m_s h^2) p' - I_xz r' - m_s h a_y
//!                                              = (m_s g h - k) phi - b p - (h_w - r_a) F_w - m_s g h theta
//!   (about the roll axis at height r_a: gravity on the displaced CG gives +m_s g h phi, the d'Alembert
//!    force -m_s (a_y - h p') at height h gives +m_s h (a_y - h p'), the wind at h_w - r_a above the axis
//!    -(h_w - r_a) F_w, the bank component -m_s g h theta)
//! ```
//!
//! LTR (the README, moment balance of the axles in suspension form):
//! `LTR = 2/(m g t_w) [k phi + b p + r_a m_s (a_y - h p') + h_u m_u a_y - r_a F_w - (m_s r_a + m_u h_u) g theta]`,
//! which has a direct feedthrough from the steer through `a_y` and `p'`.
//! Differential braking (ARS+DBC model): a brake torque `T` on a rear wheel of radius `R_w` gives a
//! longitudinal force `-T/R_w` at `y = +-t_w/2`, so `M_z = t_w/(2 R_w) (T_bl - T_br)`.
//! Discretization: zero-order hold by the matrix exponential of `[[A, B], [0, 0]] Ts`.

use nalgebra::{DMatrix, DVector, RowDVector};

use fmu_controller::mpc::{MpcSettings, PredictionModel};

/// Truck data: the default truck of [`truck_params`] with its front and rear masses, roll
/// stiffnesses and dampings summed, and its side-force area `C_y S_w` (35.2 m^2, the plant's).
#[derive(Clone, Debug)]
pub struct TruckParams {
    pub m_s: f64,
    pub m_u: f64,
    pub i_xx: f64,
    pub i_xz: f64,
    pub i_zz: f64,
    pub h: f64,
    pub r_a: f64,
    pub h_u: f64,
    pub l_f: f64,
    pub l_r: f64,
    pub t_w: f64,
    pub c_f: f64,
    pub c_r: f64,
    pub k: f64,
    pub b: f64,
    pub r_w: f64,
    pub v: f64,
    pub g: f64,
    pub rho_air: f64,
    pub cy_s: f64,
    pub h_w: f64,
    pub l_w: f64,
}

impl Default for TruckParams {
    /// The default truck ([`truck_params`], the plant's and the controller's definition), at 55 km/h.
    fn default() -> Self {
        use truck_params as t;
        TruckParams {
            m_s: t::M_S.default,
            m_u: t::M_UF.default + t::M_UR.default,
            i_xx: t::I_XX.default,
            i_xz: t::I_XZ.default,
            i_zz: t::I_ZZ.default,
            h: t::H.default,
            r_a: t::R.default,
            h_u: t::H_U.default,
            l_f: t::L_F.default,
            l_r: t::L_R.default,
            t_w: t::T_W.default,
            c_f: t::C_F.default,
            c_r: t::C_R.default,
            k: t::K_F.default + t::K_R.default,
            b: t::B_F.default + t::B_R.default,
            r_w: t::R_W.default,
            v: 55.0 / 3.6,
            g: t::G,
            rho_air: t::RHO_AIR.default,
            cy_s: t::C_Y.default * t::S_W.default,
            h_w: t::H_W.default,
            l_w: t::L_W.default,
        }
    }
}

impl TruckParams {
    /// Crosswind side force (eq. 12 with no force without crosswind): `1/2 rho C_y S (v^2 + v_w^2)`.
    pub fn wind_force(&self, v_w: f64) -> f64 {
        if v_w > 0.0 {
            0.5 * self.rho_air * self.cy_s * (self.v * self.v + v_w * v_w)
        } else {
            0.0
        }
    }
}

/// Continuous 4-state model: `x' = a x + [b_f b_r b_m] [delta_f delta_r M_z] + bw [F_w theta]`,
/// and the LTR row `ltr = cl x + dl [delta_f delta_r M_z] + dlw [F_w theta]`.
struct Continuous {
    a: DMatrix<f64>,
    bu: DMatrix<f64>,
    bw: DMatrix<f64>,
    cl: RowDVector<f64>,
    dl: RowDVector<f64>,
    dlw: RowDVector<f64>,
}

fn continuous(p: &TruckParams) -> Continuous {
    let m = p.m_s + p.m_u;
    let (v, g, h) = (p.v, p.g, p.h);
    #[rustfmt::skip]
    let mm = DMatrix::from_row_slice(4, 4, &[
        m * v, 0.0, 0.0, -p.m_s * h,
        0.0, p.i_zz, 0.0, -p.i_xz,
        -p.m_s * h * v, -p.i_xz, 0.0, p.i_xx + p.m_s * h * h,
        0.0, 0.0, 1.0, 0.0,
    ]);
    #[rustfmt::skip]
    let ff = DMatrix::from_row_slice(4, 4, &[
        -(p.c_f + p.c_r), -m * v + (p.c_r * p.l_r - p.c_f * p.l_f) / v, 0.0, 0.0,
        p.c_r * p.l_r - p.c_f * p.l_f, -(p.c_f * p.l_f * p.l_f + p.c_r * p.l_r * p.l_r) / v, 0.0, 0.0,
        0.0, p.m_s * h * v, p.m_s * g * h - p.k, -p.b,
        0.0, 0.0, 0.0, 1.0,
    ]);
    #[rustfmt::skip]
    let gu = DMatrix::from_row_slice(4, 3, &[
        p.c_f, p.c_r, 0.0,
        p.c_f * p.l_f, -p.c_r * p.l_r, 1.0,
        0.0, 0.0, 0.0,
        0.0, 0.0, 0.0,
    ]);
    #[rustfmt::skip]
    let ww = DMatrix::from_row_slice(4, 2, &[
        1.0, m * g,
        p.l_w, 0.0,
        -(p.h_w - p.r_a), -p.m_s * g * h,
        0.0, 0.0,
    ]);
    // mm is invertible for any physical parameter set (positive masses and inertias); the fixture uses
    // the defaults, so a failure here is a programming error in a test fixture.
    let mi = mm.try_inverse().unwrap_or_else(|| DMatrix::identity(4, 4));
    let a = &mi * ff;
    let bu = &mi * gu;
    let bw = &mi * ww;
    // a_y = v (beta' + r), p' = row 3 of the derivative
    let mut ay_x = a.row(0) * v;
    ay_x[1] += v;
    let ay_u = bu.row(0) * v;
    let ay_w = bw.row(0) * v;
    let c = 2.0 / (m * g * p.t_w);
    let k_ay = p.r_a * p.m_s + p.h_u * p.m_u;
    let k_pd = p.r_a * p.m_s * h;
    let mut cl = (&ay_x * k_ay - a.row(3) * k_pd) * c;
    cl[2] += c * p.k;
    cl[3] += c * p.b;
    let dl = (&ay_u * k_ay - bu.row(3) * k_pd) * c;
    let mut dlw = (&ay_w * k_ay - bw.row(3) * k_pd) * c;
    dlw[0] -= c * p.r_a;
    dlw[1] -= c * (p.m_s * p.r_a + p.m_u * p.h_u) * g;
    Continuous {
        a,
        bu,
        bw,
        cl,
        dl,
        dlw,
    }
}

/// Zero-order-hold discretization of `x' = a x + b u` by the exponential of the augmented matrix.
pub fn c2d(a: &DMatrix<f64>, b: &DMatrix<f64>, ts: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(a);
    aug.view_mut((0, n), (n, m)).copy_from(b);
    let e = (aug * ts).exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// AFS model at `ts`: x `[beta, r, phi, p]`, u `[delta_f]` (rad), w `[F_w (N), theta (rad)]`,
/// y `[LTR, phi]`.
pub fn afs_model(p: &TruckParams, ts: f64) -> PredictionModel {
    let c = continuous(p);
    let mut bcat = DMatrix::zeros(4, 3);
    bcat.column_mut(0).copy_from(&c.bu.column(0));
    bcat.view_mut((0, 1), (4, 2)).copy_from(&c.bw);
    let (ad, bd) = c2d(&c.a, &bcat, ts);
    let mut cy = DMatrix::zeros(2, 4);
    cy.row_mut(0).copy_from(&c.cl);
    cy[(1, 2)] = 1.0;
    let mut d = DMatrix::zeros(2, 1);
    d[(0, 0)] = c.dl[0];
    let mut f = DMatrix::zeros(2, 2);
    f.row_mut(0).copy_from(&c.dlw);
    PredictionModel {
        a: ad,
        b: bd.columns(0, 1).into_owned(),
        e: bd.columns(1, 2).into_owned(),
        c: cy,
        d,
        f,
    }
}

/// ARS+DBC model at `ts` (eqs. 44-47 in spirit): x `[beta, r, phi, p, psi, Y]`,
/// u `[delta_r (rad), T_bl (kN m), T_br (kN m)]`, w `[delta_f_driver (rad), F_w (N), theta (rad)]`,
/// y `[Y, LTR]`. Heading and lateral position: `psi' = r`, `Y' = v (beta + psi)` (small angles).
pub fn ars_dbc_model(p: &TruckParams, ts: f64) -> PredictionModel {
    let c = continuous(p);
    let n = 6;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (4, 4)).copy_from(&c.a);
    a[(4, 1)] = 1.0;
    a[(5, 0)] = p.v;
    a[(5, 4)] = p.v;
    // brake torques in kN m: M_z = 1000 t_w / (2 R_w) (T_bl - T_br)
    let mz = 1000.0 * p.t_w / (2.0 * p.r_w);
    let mut bcat = DMatrix::zeros(n, 6);
    for i in 0..4 {
        bcat[(i, 0)] = c.bu[(i, 1)];
        bcat[(i, 1)] = c.bu[(i, 2)] * mz;
        bcat[(i, 2)] = -c.bu[(i, 2)] * mz;
        bcat[(i, 3)] = c.bu[(i, 0)];
        bcat[(i, 4)] = c.bw[(i, 0)];
        bcat[(i, 5)] = c.bw[(i, 1)];
    }
    let (ad, bd) = c2d(&a, &bcat, ts);
    let mut cy = DMatrix::zeros(2, n);
    cy[(0, 5)] = 1.0;
    cy.view_mut((1, 0), (1, 4)).copy_from(&c.cl);
    let mut d = DMatrix::zeros(2, 3);
    d[(1, 0)] = c.dl[1];
    d[(1, 1)] = c.dl[2] * mz;
    d[(1, 2)] = -c.dl[2] * mz;
    let mut f = DMatrix::zeros(2, 3);
    f[(1, 0)] = c.dl[0];
    f[(1, 1)] = c.dlw[0];
    f[(1, 2)] = c.dlw[1];
    PredictionModel {
        a: ad,
        b: bd.columns(0, 3).into_owned(),
        e: bd.columns(3, 3).into_owned(),
        c: cy,
        d,
        f,
    }
}

/// Table 2 (AFS): Hp 20, Hc 9, Ts 0.05 s, |delta_f| <= 20 deg, S_q 4.5 / 2.5 (LTR / phi in rad),
/// S_r 0.1 (rad), soft |LTR| <= 1; rate 10 deg/s (the fixture's choice); slack 1e4 eps^2 + 1e3 eps.
pub fn afs_settings() -> MpcSettings {
    let d = 20f64.to_radians();
    MpcSettings {
        hp: 20,
        hc: 9,
        ts: 0.05,
        q_y: vec![4.5, 2.5],
        r_du: vec![0.1],
        u_min: vec![-d],
        u_max: vec![d],
        du_max: vec![10f64.to_radians()],
        soft_limits: vec![(0, 1.0)],
        slack_quadratic: 1e4,
        slack_linear: 1e3,
        per_point_slack: false,
    }
}

/// Table 3 (ARS+DBC): |delta_r| <= 30 deg, 20 deg/s; |rho| <= 1.5 kN m, 1 kN m/s; S_q 0.00221 / 0.00951
/// (Y in m / LTR); S_r 0.1, 0.1 (rad, kN m); soft |LTR| <= 1.
pub fn ars_dbc_settings() -> MpcSettings {
    let d = 30f64.to_radians();
    MpcSettings {
        hp: 20,
        hc: 9,
        ts: 0.05,
        q_y: vec![0.00221, 0.00951],
        r_du: vec![0.1, 0.1, 0.1],
        u_min: vec![-d, -1.5, -1.5],
        u_max: vec![d, 1.5, 1.5],
        du_max: vec![20f64.to_radians(), 1.0, 1.0],
        soft_limits: vec![(1, 1.0)],
        slack_quadratic: 1e4,
        slack_linear: 1e3,
        per_point_slack: false,
    }
}

/// One step of the model itself: `(x+, y)` for input `u` and disturbance `w`.
pub fn step(
    m: &PredictionModel,
    x: &DVector<f64>,
    u: &DVector<f64>,
    w: &DVector<f64>,
) -> (DVector<f64>, DVector<f64>) {
    let y = &m.c * x + &m.d * u + &m.f * w;
    let xn = &m.a * x + &m.b * u + &m.e * w;
    (xn, y)
}
