//! The internal model's vehicle parameters: the subset of the shared truck ([`truck_params`]:
//! names, units, defaults, bounds and sources, the same as TruckPlant's) the linear model uses.

use serde::{Deserialize, Serialize};

/// Standard gravity [m/s^2] (the truck's, [`truck_params::G`]).
pub const G: f64 = truck_params::G;

/// Vehicle parameters used by the linear model (SI units). `Default` is the blank set (zeros);
/// the default truck is [`Vehicle::default_truck`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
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
    /// The default truck ([`truck_params`], the same definition as TruckPlant's).
    pub fn default_truck() -> Vehicle {
        use truck_params as t;
        Vehicle {
            m_s: t::M_S.default,
            m_uf: t::M_UF.default,
            m_ur: t::M_UR.default,
            i_xx: t::I_XX.default,
            i_xz: t::I_XZ.default,
            i_zz: t::I_ZZ.default,
            h: t::H.default,
            r: t::R.default,
            h_u: t::H_U.default,
            l_f: t::L_F.default,
            l_r: t::L_R.default,
            t_w: t::T_W.default,
            c_f: t::C_F.default,
            c_r: t::C_R.default,
            k_f: t::K_F.default,
            k_r: t::K_R.default,
            b_f: t::B_F.default,
            b_r: t::B_R.default,
            r_w: t::R_W.default,
            l_w: t::L_W.default,
            h_w: t::H_W.default,
        }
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
