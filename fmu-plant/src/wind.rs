//! Crosswind side force (paper eqs. 12-14), body-fixed (lateral in the body frame).
//!
//! Eq. 12 reads F_w = 1/2 C_y rho S (v_x^2 + v_w^2): taken literally it gives a side force
//! at v_w = 0 (no crosswind, only the head wind of driving), which is unphysical and has no
//! sign. The quasi-steady aerodynamic form is F_w = 1/2 rho S V_rel^2 C_y(beta_w), with the
//! relative air speed V_rel^2 = v_x^2 + v_w^2 (a wind perpendicular to the road: eq. 12's
//! bracket) and the attack angle beta_w = atan(v_w / v_x) (eq. 14). For the coefficient we
//! use a shape s(beta) that rises from 0 and is flat beyond `beta_sat`, as measured on
//! box bodies (side force grows roughly linearly with yaw angle and levels off at large
//! angles; Baker 1991, J. Fluids Struct. 5:69-90):
//!
//!   C_y(beta) = C_y s(beta),  s(beta) = sin(pi/2 * beta / beta_sat) for |beta| < beta_sat,
//!                             s(beta) = sign(beta) for |beta| >= beta_sat,
//!
//! which is C^1 (s' = 0 at beta_sat), odd in v_w (so F_w = 0 at v_w = 0 and F_w > 0 for
//! v_w > 0: wind towards +y pushes +y), and equal to eq. 12 exactly at the paper's attack
//! angles with the default beta_sat = 60 deg (220 km/h at 55 km/h: 75.96 deg; 165 km/h:
//! 71.56 deg). The moments follow eq. 13 with the arms of the pressure centre: yaw
//! l_w F_w (l_w ahead of the CG), roll about the roll axis (h_w - r) F_w (h_w above ground).

/// Attack angle beta_w = atan(v_w / v_x) (eq. 14) [rad]; v_x held >= 0.1 m/s so the angle
/// is defined at standstill (then +-90 deg for any crosswind).
pub fn attack_angle(v_x: f64, v_w: f64) -> f64 {
    v_w.atan2(v_x.abs().max(0.1))
}

/// Shape s(beta) of the side-force coefficient (see the module doc).
pub fn coefficient_shape(beta: f64, beta_sat: f64) -> f64 {
    if beta.abs() >= beta_sat {
        beta.signum()
    } else {
        (std::f64::consts::FRAC_PI_2 * beta / beta_sat).sin()
    }
}

/// Side force F_w [N] = 1/2 rho C_y S_w (v_x^2 + v_w^2) s(beta_w) (eqs. 12, 14; module doc).
pub fn side_force(rho: f64, c_y: f64, s_w: f64, beta_sat: f64, v_x: f64, v_w: f64) -> f64 {
    if v_w == 0.0 {
        return 0.0;
    }
    let beta = attack_angle(v_x, v_w);
    0.5 * rho * c_y * s_w * (v_x * v_x + v_w * v_w) * coefficient_shape(beta, beta_sat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{DEG, KMH};

    #[test]
    fn zero_without_wind_odd_and_eq12_at_the_paper_angles() {
        let (rho, cy, s, bs) = (1.225, 4.4, 8.0, 60.0 * DEG);
        let vx = 55.0 * KMH;
        assert_eq!(side_force(rho, cy, s, bs, vx, 0.0), 0.0);
        for vw_kmh in [220.0, 165.0, 36.0] {
            let vw = vw_kmh * KMH;
            let f = side_force(rho, cy, s, bs, vx, vw);
            assert_eq!(side_force(rho, cy, s, bs, vx, -vw), -f);
            let eq12 = 0.5 * cy * rho * s * (vx * vx + vw * vw);
            println!(
                "v_w {vw_kmh} km/h: beta {:.2} deg, F_w {:.1} N, eq. 12 {:.1} N",
                attack_angle(vx, vw) / DEG,
                f,
                eq12
            );
            if vw_kmh > 100.0 {
                assert_eq!(f, eq12);
            } else {
                assert!(f > 0.0 && f < eq12);
            }
        }
        let b = attack_angle(vx, 220.0 * KMH) / DEG;
        assert!((b - 75.96).abs() < 0.01);
        let b = attack_angle(vx, 165.0 * KMH) / DEG;
        assert!((b - 71.57).abs() < 0.01);
    }
}
