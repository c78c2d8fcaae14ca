//! The default truck, declared once: every vehicle and aerodynamic parameter with its FMI name,
//! unit, default, accepted range [min, max], description and the source of the default. Both
//! FMUs' variable tables (TruckPlant's vehicle and aero rows, RolloverController's internal-model
//! rows), the plant's and the controller's default parameter sets and the MPC's test fixtures take
//! these numbers from here; to change a default or a bound, edit its row below (one edit, both FMUs).
//!
//! Vehicle numbers: the single-unit truck of Gaspar, Szaszi and Bokor (2005), as tabulated by Vu,
//! Sename, Dugard and Gaspar (IFAC AAC 2016, Table 2). Values that neither source gives are marked
//! **assumption** with the reasoning. All SI (kg, m, s, N, rad).
//!
//! The ranges are plausibility bounds the FMI layer enforces on `fmi2SetReal`; both FMUs accept the
//! same range, so a value one FMU takes the other takes too (relations between parameters are
//! checked at initialization by each model).

/// Standard gravity \[m/s^2\].
pub const G: f64 = 9.81;

/// One parameter of the truck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruckParam {
    /// The FMI variable name (the same in both FMUs).
    pub name: &'static str,
    /// The SI unit, as declared in the model descriptions (`None`: dimensionless).
    pub unit: Option<&'static str>,
    /// The default (the start value in both model descriptions).
    pub default: f64,
    /// The accepted range.
    pub min: f64,
    pub max: f64,
    /// What it is, with its source in parentheses (the model descriptions' `description`).
    pub description: &'static str,
    /// Where the default comes from.
    pub source: &'static str,
}

macro_rules! truck {
    ($($(#[$doc:meta])* $id:ident = $name:literal, $unit:expr, $default:expr, [$min:expr, $max:expr],
       $desc:literal, $source:literal;)*) => {
        $(
            $(#[$doc])*
            pub const $id: TruckParam = TruckParam {
                name: $name,
                unit: $unit,
                default: $default,
                min: $min,
                max: $max,
                description: concat!($desc, " (", $source, ")"),
                source: $source,
            };
        )*
        /// Every parameter of the truck, in declaration order.
        pub const ALL: &[TruckParam] = &[$($id),*];
    };
}

const KG: Option<&str> = Some("kg");
const KGM2: Option<&str> = Some("kg.m2");
const M: Option<&str> = Some("m");
const N_RAD: Option<&str> = Some("N/rad");
const NM_RAD: Option<&str> = Some("N.m/rad");
const NMS_RAD: Option<&str> = Some("N.m.s/rad");

truck! {
    // ---- vehicle (Gaspar et al. 2005 via Vu et al. 2016, Table 2) ----
    /// Sprung mass m_s \[kg\] (Table 2: 12487).
    M_S = "m_s", KG, 12487.0, [1.0, 1e6], "Sprung mass", "Gaspar 2005 / Vu 2016 Table 2";
    /// Front unsprung mass m_uf \[kg\] (Table 2: 706).
    M_UF = "m_uf", KG, 706.0, [0.0, 1e5], "Front unsprung mass", "Table 2";
    /// Rear unsprung mass m_ur \[kg\] (Table 2: 1000).
    M_UR = "m_ur", KG, 1000.0, [0.0, 1e5], "Rear unsprung mass", "Table 2";
    /// Sprung-mass roll inertia about its CG, I_xx \[kg m^2\] (Table 2: 24201).
    I_XX = "I_xx", KGM2, 24201.0, [1.0, 1e8], "Sprung-mass roll inertia about its CG", "Table 2";
    /// Sprung-mass roll-yaw product of inertia I_xz \[kg m^2\] (Table 2: 4200).
    I_XZ = "I_xz", KGM2, 4200.0, [-1e8, 1e8], "Sprung-mass roll-yaw product of inertia", "Table 2";
    /// Yaw inertia I_zz \[kg m^2\] (Table 2: 34917).
    I_ZZ = "I_zz", KGM2, 34917.0, [1.0, 1e8], "Yaw inertia", "Table 2";
    /// Sprung-mass CG height above the roll axis h \[m\] (Table 2: 1.15).
    H = "h", M, 1.15, [0.0, 10.0], "Sprung-mass CG height above the roll axis", "Table 2";
    /// Roll-axis height above ground r \[m\] (Table 2: 0.83).
    R = "r", M, 0.83, [0.0, 10.0], "Roll-axis height above ground", "Table 2";
    /// Unsprung-mass CG height above ground h_u \[m\] (Table 2: 0.53).
    H_U = "h_u", M, 0.53, [0.0, 10.0], "Unsprung-mass CG height above ground", "Table 2";
    /// CG to front axle l_f \[m\] (Table 2: 1.95).
    L_F = "l_f", M, 1.95, [0.01, 20.0], "CG to front axle", "Table 2";
    /// CG to rear axle l_r \[m\] (Table 2: 1.54).
    L_R = "l_r", M, 1.54, [0.01, 20.0], "CG to rear axle", "Table 2";
    /// Track width t_w \[m\] (Table 2: 1.86).
    T_W = "t_w", M, 1.86, [0.1, 10.0], "Track width", "Table 2";
    /// Front-axle cornering stiffness C_f \[N/rad\] at static load (Table 2: 582 kN/rad).
    C_F = "C_f", N_RAD, 582e3, [1.0, 1e8], "Front-axle cornering stiffness at static load", "Table 2";
    /// Rear-axle cornering stiffness C_r \[N/rad\] at static load (Table 2: 783 kN/rad).
    C_R = "C_r", N_RAD, 783e3, [1.0, 1e8], "Rear-axle cornering stiffness at static load", "Table 2";
    /// Front suspension roll stiffness k_f \[N m/rad\] (Table 2: 380 kN m/rad).
    K_F = "k_f", NM_RAD, 380e3, [0.0, 1e9], "Front suspension roll stiffness", "Table 2";
    /// Rear suspension roll stiffness k_r \[N m/rad\] (Table 2: 684 kN m/rad).
    K_R = "k_r", NM_RAD, 684e3, [0.0, 1e9], "Rear suspension roll stiffness", "Table 2";
    /// Front suspension roll damping b_f \[N m s/rad\] (Table 2: 100 kN m s/rad).
    B_F = "b_f", NMS_RAD, 100e3, [0.0, 1e9], "Front suspension roll damping", "Table 2";
    /// Rear suspension roll damping b_r \[N m s/rad\] (Table 2: 100 kN m s/rad).
    B_R = "b_r", NMS_RAD, 100e3, [0.0, 1e9], "Rear suspension roll damping", "Table 2";
    /// Front tyre roll stiffness k_tf \[N m/rad\] (Table 2: 2060 kN m/rad): the axle's roll on its
    /// tyres, (t_w/2)(Fz_fr - Fz_fl) = k_tf phi_af, with the plant's `tyre_roll_compliance`.
    K_TF = "k_tf", NM_RAD, 2060e3, [0.0, 1e10],
        "Front tyre roll stiffness: (t_w/2)(Fz_fr - Fz_fl) = k_tf phi_af with tyre_roll_compliance; raises the 2 deg steady-cornering LTR by 5.2 % and the 220 km/h wind-step peak |LTR| by 15 %",
        "Table 2";
    /// Rear tyre roll stiffness k_tr \[N m/rad\] (Table 2: 3337 kN m/rad). See [`K_TF`].
    K_TR = "k_tr", NM_RAD, 3337e3, [0.0, 1e10],
        "Rear tyre roll stiffness: (t_w/2)(Fz_rr - Fz_rl) = k_tr phi_ar with tyre_roll_compliance (see k_tf)",
        "Table 2";
    /// Road friction coefficient mu \[-\] (Table 2: 1.0).
    MU = "mu", None, 1.0, [0.05, 2.0], "Road friction coefficient", "Table 2";
    /// Wheel rolling radius R_w \[m\] (0.5 m; a 335/65R22.5 truck tyre has 0.499 m).
    R_W = "R_w", M, 0.5, [0.05, 5.0], "Wheel rolling radius", "335/65R22.5: 0.499 m";
    /// Wheel spin inertia J_w \[kg m^2\] per wheel. **Assumption**: 12 kg m^2, a 22.5 in truck wheel
    /// with tyre (about 100 kg, radius of gyration about 0.35 m) plus hub and brake drum; no source
    /// in the paper.
    J_W = "J_w", KGM2, 12.0, [0.1, 1e3], "Wheel spin inertia per wheel", "assumption: 12 kg m2";

    // ---- aerodynamics (eqs. 12-14) ----
    /// Side-force coefficient C_y \[-\] at the plateau of the attack angle, referred to [`S_W`].
    /// **Assumption**: 4.4 on the frontal area, the order of published high-sided lorry/box-van
    /// data at large yaw angles (Baker 1991, J. Fluids Struct. 5, 69-90, side-force coefficients of
    /// about 4-6 on frontal area beyond 40-60 deg), chosen so C_y*S = 35 m^2, with which the
    /// uncontrolled truck lifts a wheel in S1 as in the paper.
    C_Y = "C_y", None, 4.4, [0.0, 20.0], "Side-force coefficient on S_w at large attack angles", "assumption: 4.4";
    /// Aerodynamic reference (frontal) area S_w \[m^2\]. **Assumption**: 8.0 (2.5 m x 3.2 m).
    S_W = "S_w", Some("m2"), 8.0, [0.0, 100.0], "Aerodynamic reference (frontal) area", "assumption: 8 m2";
    /// Air density rho \[kg/m^3\] (ISA sea level 1.225).
    RHO_AIR = "rho_air", Some("kg/m3"), 1.225, [0.5, 2.0], "Air density", "ISA sea level";
    /// Side-pressure centre ahead of the CG l_w \[m\]. **Assumption**: 0.5 m (box body centred
    /// slightly ahead of the CG). The wind's yaw moment is l_w F_w.
    L_W = "l_w", M, 0.5, [-20.0, 20.0], "Side-pressure centre ahead of the CG: the wind's yaw moment l_w F_w", "assumption: 0.5 m";
    /// Side-pressure centre height above ground h_w \[m\]. **Assumption**: 2.2 m, the centre of a
    /// side area from about 0.8 m to 3.6 m. The wind's roll moment about the roll axis is
    /// -(h_w - r) F_w.
    H_W = "h_w", M, 2.2, [0.0, 20.0], "Side-pressure centre height above ground: the wind's roll moment -(h_w - r) F_w", "assumption: 2.2 m";
}

/// The parameter of this name, if the truck has one.
pub fn by_name(name: &str) -> Option<&'static TruckParam> {
    ALL.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_defaults_within_bounds() {
        for (i, p) in ALL.iter().enumerate() {
            assert!(
                ALL[..i].iter().all(|q| q.name != p.name),
                "{} twice",
                p.name
            );
            assert!(p.min <= p.default && p.default <= p.max, "{}", p.name);
            assert!(p.description.ends_with(')') && p.description.contains(p.source));
        }
        assert_eq!(by_name("m_s"), Some(&M_S));
        assert_eq!(by_name("steer_max"), None);
    }
}
