//! Tyre forces: Pacejka Magic Formula (pure slip, lateral and longitudinal) combined
//! through the friction ellipse (paper sec. 2.2, eq. 8), and the slip kinematics
//! (eqs. 9-11).
//!
//! Magic Formula (Pacejka, Tyre and Vehicle Dynamics, 3rd ed., eq. 4.49):
//!   F = D sin(C atan(B x - E (B x - atan(B x)))),
//! with peak D = mu F_z and initial slope dF/dx|0 = B C D. The slope is set to the
//! tyre's stiffness, which scales with load: per wheel, lateral C_alpha(F_z) =
//! (C_axle / 2) F_z / F_z0 (C_axle = C_f or C_r of Table 2, F_z0 the static wheel load),
//! so at static load the axle's linear limit is exactly C_f, C_r and B = C_axle /
//! (2 C mu F_z0) does not depend on the load. Longitudinal: C_x(F_z) = `cx_norm` F_z.

/// Lateral shape factor C (Pacejka's typical value for lateral force, 1.3).
pub const SHAPE_LAT: f64 = 1.3;
/// Longitudinal shape factor C (Pacejka's typical value for longitudinal force, 1.65).
pub const SHAPE_LON: f64 = 1.65;
/// Curvature factor E, lateral and longitudinal. **Assumption**: 0 (no curvature data
/// for this tyre; E = 0 gives the plain sine-arctangent shape).
pub const CURV: f64 = 0.0;

/// Magic Formula F = D sin(C atan(B x - E (B x - atan(B x)))).
pub fn magic_formula(b: f64, c: f64, d: f64, e: f64, x: f64) -> f64 {
    let bx = b * x;
    d * (c * (bx - e * (bx - bx.atan())).atan()).sin()
}

/// Lowest slip-ratio denominator [m/s] (low-speed regularisation of eqs. 10-11).
pub const V_SLIP_MIN: f64 = 3.0;

/// The slip-ratio denominator floor [m/s] for a given RK4 step: the wheel-spin mode has the
/// eigenvalue lambda = R_w^2 C_x / (J_w v) (C_x = cx_norm F_z); holding v >= R_w^2 C_x h /
/// (2 J_w) keeps lambda h <= 2, inside classical RK4's real stability interval (|lambda h| <
/// 2.78). `fz_max` bounds the load (twice the larger static wheel load is used). With the
/// defaults and h = 1 ms this is 8.1 m/s, well below the 15.3 m/s of the scenarios, so the
/// slip there is exactly eqs. 10-11; below it (slow driving) the slip is underestimated.
pub fn slip_speed_floor(r_w: f64, cx_norm: f64, fz_max: f64, j_w: f64, h: f64) -> f64 {
    (r_w * r_w * cx_norm * fz_max * h / (2.0 * j_w)).max(V_SLIP_MIN)
}

/// Longitudinal slip ratio from eqs. 10-11: s = 1 - v/(R w) when driving (R w >= v) and
/// s = R w / v - 1 when braking (R w <= v); both are (R w - v) / max(R w, v). The
/// denominator is held at >= `v_floor` (see [`slip_speed_floor`]) so nothing divides by
/// zero at standstill and the wheel-spin mode stays stable.
pub fn slip_ratio(r_w: f64, omega: f64, v_long: f64, v_floor: f64) -> f64 {
    let rw = r_w * omega;
    (rw - v_long) / rw.max(v_long).max(v_floor)
}

/// Slip angle of a wheel (eq. 9, taken per wheel): alpha = delta - atan(v_y,i / v_x,i),
/// with (v_x,i, v_y,i) the body-frame velocity of the wheel centre. v_x,i is held >=
/// 0.1 m/s (forward driving only), so the angle stays defined at standstill.
pub fn slip_angle(delta: f64, v_xi: f64, v_yi: f64) -> f64 {
    delta - v_yi.atan2(v_xi.max(0.1))
}

/// The tyre description of one wheel.
#[derive(Debug, Clone, Copy)]
pub struct Tyre {
    /// Cornering stiffness of this wheel at `fz0` [N/rad] (half the axle's).
    pub c_alpha0: f64,
    /// Static load at which `c_alpha0` holds [N].
    pub fz0: f64,
    /// Normalised longitudinal slip stiffness C_x/F_z [-].
    pub cx_norm: f64,
    /// Friction coefficient.
    pub mu: f64,
}

impl Tyre {
    /// The load-independent part of the Magic Formula for a wheel's slips: the shapes
    /// sin(C atan(B x - E (B x - atan(B x)))) of the lateral (x = alpha) and longitudinal
    /// (x = s) force, each force being D = mu F_z times its shape. B does not depend on the load
    /// (module doc), so the shapes hold for every load: the vertical-load fixed point of the
    /// dynamics evaluates them once per evaluation, not once per pass (the transcendental
    /// functions were three quarters of the plant's time).
    pub fn shapes(&self, alpha: f64, slip: f64) -> Shapes {
        let b_lat = self.c_alpha0 / (SHAPE_LAT * self.mu * self.fz0);
        let b_lon = self.cx_norm / (SHAPE_LON * self.mu);
        Shapes {
            lateral: magic_formula(b_lat, SHAPE_LAT, 1.0, CURV, alpha),
            longitudinal: magic_formula(b_lon, SHAPE_LON, 1.0, CURV, slip),
        }
    }

    /// Pure lateral force F_y0(alpha) at load fz (>= 0) [N], in the wheel frame.
    /// Initial slope C_alpha(F_z) = c_alpha0 F_z / F_z0, peak mu F_z.
    pub fn lateral(&self, fz: f64, alpha: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        self.mu * fz * self.shapes(alpha, 0.0).lateral
    }

    /// Pure longitudinal force F_x0(s) at load fz (>= 0) [N], in the wheel frame.
    /// Initial slope cx_norm F_z, peak mu F_z.
    pub fn longitudinal(&self, fz: f64, slip: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        self.mu * fz * self.shapes(0.0, slip).longitudinal
    }

    /// Combined forces (F_x, F_y) in the wheel frame through the friction ellipse
    /// (eq. 8): the longitudinal force is the pure-slip one (|F_x0| <= mu F_z by the
    /// Magic Formula's peak), the lateral force takes what the ellipse leaves,
    ///   F_y = F_y0 sqrt(1 - (F_x / (mu F_z))^2),
    /// so F_x^2 + F_y^2 <= F_y0^2 + F_x^2 (1 - F_y0^2/(mu F_z)^2) <= (mu F_z)^2 always.
    /// A lifted wheel (fz <= 0) makes no force.
    pub fn forces(&self, fz: f64, alpha: f64, slip: f64) -> (f64, f64) {
        self.forces_from(fz, &self.shapes(alpha, slip))
    }

    /// [`Tyre::forces`] at load fz from the slips' [`Shapes`].
    pub fn forces_from(&self, fz: f64, sh: &Shapes) -> (f64, f64) {
        if fz <= 0.0 {
            return (0.0, 0.0);
        }
        let d = self.mu * fz;
        let fx = d * sh.longitudinal;
        let fy0 = d * sh.lateral;
        let ratio = fx / d;
        let fy = fy0 * (1.0 - ratio * ratio).max(0.0).sqrt();
        (fx, fy)
    }
}

/// The Magic Formula's load-independent shapes for one wheel's slip angle and slip ratio
/// ([`Tyre::shapes`]): force = mu F_z x shape.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shapes {
    pub lateral: f64,
    pub longitudinal: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tyre() -> Tyre {
        Tyre {
            c_alpha0: 291e3,
            fz0: 30_700.0,
            cx_norm: 10.0,
            mu: 1.0,
        }
    }

    #[test]
    fn initial_slope_is_the_cornering_stiffness_scaled_with_load() {
        let t = tyre();
        let a = 1e-6;
        for fz in [15_000.0, 30_700.0, 45_000.0] {
            let slope = t.lateral(fz, a) / a;
            let want = t.c_alpha0 * fz / t.fz0;
            println!("Fz {fz}: slope {slope:.1} want {want:.1}");
            assert!((slope / want - 1.0).abs() < 1e-6);
            let sx = t.longitudinal(fz, a) / a;
            assert!((sx / (10.0 * fz) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn peak_is_mu_fz_and_ellipse_holds() {
        let t = tyre();
        let fz = 30_700.0;
        let mut peak: f64 = 0.0;
        for i in 0..2000 {
            let a = i as f64 * 1e-3;
            peak = peak.max(t.lateral(fz, a));
            for s in [-1.0, -0.3, -0.05, 0.0, 0.05, 0.3, 1.0] {
                let (fx, fy) = t.forces(fz, a, s);
                assert!(fx.hypot(fy) <= t.mu * fz * (1.0 + 1e-12));
            }
        }
        println!("lateral peak {peak:.1} vs mu Fz {fz}");
        assert!((peak / fz - 1.0).abs() < 1e-4);
        assert_eq!(t.forces(0.0, 0.1, 0.1), (0.0, 0.0));
        assert_eq!(t.forces(-10.0, 0.1, 0.1), (0.0, 0.0));
    }

    /// The forces from the load-independent shapes are the Magic Formula at each load, bit for
    /// bit: F = mu F_z sin(C atan(B x)) (E = 0), with the ellipse on the lateral force.
    #[test]
    fn forces_from_shapes_are_the_formula_at_any_load() {
        let t = tyre();
        let (b_lat, b_lon) = (
            t.c_alpha0 / (SHAPE_LAT * t.mu * t.fz0),
            t.cx_norm / (SHAPE_LON * t.mu),
        );
        for a in [-0.3, -0.02, 0.0, 1e-4, 0.05, 0.4] {
            for sl in [-0.5, -0.01, 0.0, 0.003, 0.2] {
                let sh = t.shapes(a, sl);
                for fz in [1.0, 12_000.0, 30_700.0, 61_000.0] {
                    let d = t.mu * fz;
                    let fx = d * (SHAPE_LON * (b_lon * sl).atan()).sin();
                    let fy0 = d * (SHAPE_LAT * (b_lat * a).atan()).sin();
                    let fy = fy0 * (1.0 - (fx / d).powi(2)).max(0.0).sqrt();
                    assert_eq!(t.forces_from(fz, &sh), (fx, fy), "fz {fz} alpha {a} s {sl}");
                }
            }
        }
    }

    #[test]
    fn slip_ratio_matches_eqs_10_11() {
        // driving: s = 1 - v/(R w)
        let s = slip_ratio(0.5, 32.0, 15.0, V_SLIP_MIN);
        assert!((s - (1.0 - 15.0 / 16.0)).abs() < 1e-15);
        // braking: s = R w / v - 1
        let s = slip_ratio(0.5, 28.0, 15.0, V_SLIP_MIN);
        assert!((s - (14.0 / 15.0 - 1.0)).abs() < 1e-15);
        // standstill: finite
        assert_eq!(slip_ratio(0.5, 0.0, 0.0, V_SLIP_MIN), 0.0);
        assert!(slip_ratio(0.5, 0.0, 1.0, V_SLIP_MIN).is_finite());
    }
}
