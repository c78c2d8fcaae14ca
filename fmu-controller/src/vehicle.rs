//! The internal model's vehicle parameters (same names, meanings and defaults as TruckPlant's:
//! the single-unit truck of Gaspar, Szaszi and Bokor 2005, the default truck).

use crate::variables::R;
use serde::{Deserialize, Serialize};

/// Standard gravity [m/s^2].
pub const G: f64 = 9.81;

/// Vehicle parameters used by the linear model (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// Sprung mass [kg].
    pub m_s: f64,
    /// Front and rear unsprung masses [kg].
    pub m_uf: f64,
    pub m_ur: f64,
    /// Sprung roll inertia about its CG, roll-yaw product, yaw inertia [kg m^2].
    pub i_xx: f64,
    pub i_xz: f64,
    pub i_zz: f64,
    /// Sprung CG above the roll axis [m].
    pub h: f64,
    /// Roll axis above ground [m].
    pub r: f64,
    /// Unsprung CG above ground [m].
    pub h_u: f64,
    /// CG to front / rear axle [m].
    pub l_f: f64,
    pub l_r: f64,
    /// Track width [m].
    pub t_w: f64,
    /// Axle cornering stiffnesses [N/rad].
    pub c_f: f64,
    pub c_r: f64,
    /// Suspension roll stiffness and damping, front and rear [N m/rad], [N m s/rad].
    pub k_f: f64,
    pub k_r: f64,
    pub b_f: f64,
    pub b_r: f64,
    /// Wheel radius [m] (brake torque to longitudinal tyre force).
    pub r_w: f64,
    /// Wind pressure centre: ahead of the CG [m], height above ground [m].
    pub l_w: f64,
    pub h_w: f64,
}

impl Vehicle {
    /// Read the vehicle parameters out of the FMU's Real storage.
    pub fn from_reals(x: &[f64]) -> Vehicle {
        let g = |id: R| x[id as usize];
        Vehicle {
            m_s: g(R::Ms),
            m_uf: g(R::Muf),
            m_ur: g(R::Mur),
            i_xx: g(R::Ixx),
            i_xz: g(R::Ixz),
            i_zz: g(R::Izz),
            h: g(R::H),
            r: g(R::Rra),
            h_u: g(R::Hu),
            l_f: g(R::Lf),
            l_r: g(R::Lr),
            t_w: g(R::Tw),
            c_f: g(R::Cf),
            c_r: g(R::Cr),
            k_f: g(R::Kf),
            k_r: g(R::Kr),
            b_f: g(R::Bf),
            b_r: g(R::Br),
            r_w: g(R::Rw),
            l_w: g(R::Lw),
            h_w: g(R::Hw),
        }
    }

    /// The default truck.
    pub fn default_truck() -> Vehicle {
        Vehicle::from_reals(&crate::variables::real_starts())
    }

    /// Unsprung mass m_u = m_uf + m_ur [kg].
    pub fn m_u(&self) -> f64 {
        self.m_uf + self.m_ur
    }
    /// Total mass m = m_s + m_u [kg].
    pub fn m(&self) -> f64 {
        self.m_s + self.m_u()
    }
    /// Total suspension roll stiffness k_phi = k_f + k_r [N m/rad].
    pub fn k_phi(&self) -> f64 {
        self.k_f + self.k_r
    }
    /// Total suspension roll damping b_phi = b_f + b_r [N m s/rad].
    pub fn b_phi(&self) -> f64 {
        self.b_f + self.b_r
    }
}
