//! The plant through the `fmi2::Model` trait: the variable table against the README's interface
//! contract, get/set by value reference, seeds and noise, FMU-state replay, communication
//! step sizes and failure handling.

mod common;

use common::*;
use fmi2::{InstanceInfo, LogLevel, Logger, Model};
use fmu_plant::dynamics::ix;
use fmu_plant::params::{Params, DEG, KMH};
use fmu_plant::variables::value_reference;
use fmu_plant::TruckPlant;
use model_description::{Causality, VarType};
use std::collections::HashSet;

struct NoLog;
impl Logger for NoLog {
    fn log(&mut self, _level: LogLevel, _msg: &str) {}
}

fn info() -> InstanceInfo {
    InstanceInfo {
        instance_name: "t".into(),
        resource_location: String::new(),
    }
}

fn vr(name: &str) -> u32 {
    value_reference(name).unwrap_or_else(|| panic!("no variable {name}"))
}

#[test]
fn table_has_the_contract_names_and_is_consistent() {
    let md = TruckPlant::model_description();
    let inputs = [
        "delta_f",
        "delta_r",
        "brake_torque_rl",
        "brake_torque_rr",
        "wind_speed",
        "road_bank",
    ];
    let outputs = [
        "LTR",
        "roll_angle",
        "roll_rate",
        "yaw_rate",
        "heading",
        "lateral_velocity",
        "lateral_acceleration",
        "X",
        "Y",
        "longitudinal_velocity",
        "Fz_fl",
        "Fz_fr",
        "Fz_rl",
        "Fz_rr",
        "wheel_lift",
        "wind_force",
        "bank_angle",
        "delta_f_driver",
        "roll_rate_meas",
        "roll_angle_meas",
        "yaw_rate_meas",
        "lateral_acceleration_meas",
        "roll_rate_rel_meas",
        "lateral_acceleration_kin_meas",
        "roll_rate_abs",
        "roll_angle_abs",
        "lateral_specific_force",
        "roll_angle_susp",
        "bank_angle_rear",
        "axle_roll_front",
        "axle_roll_rear",
        "delta_f_actual",
        "delta_r_actual",
        "wind_speed_total",
        "bank_accel",
    ];
    let params = [
        "m_s",
        "m_uf",
        "m_ur",
        "I_xx",
        "I_xz",
        "I_zz",
        "h",
        "r",
        "h_u",
        "l_f",
        "l_r",
        "t_w",
        "C_f",
        "C_r",
        "k_f",
        "k_r",
        "b_f",
        "b_r",
        "k_tf",
        "k_tr",
        "mu",
        "R_w",
        "J_w",
        "C_y",
        "S_w",
        "rho_air",
        "l_w",
        "h_w",
        "vx0",
        "speed_hold",
        "steer_max",
        "steer_rate_max",
        "internal_step",
        "wind_profile",
        "wind_t0",
        "wind_v0",
        "wind_amp",
        "wind_freq",
        "bank_profile",
        "bank_t0",
        "bank_mean",
        "bank_std",
        "bank_rate",
        "bank_seed",
        "driver_profile",
        "driver_t0",
        "driver_peak",
        "driver_duration",
        "noise_power_roll_rate",
        "noise_power_roll_angle",
        "noise_mean_roll_rate",
        "noise_mean_roll_angle",
        "noise_sample_time",
        "seed",
        "noise_power_yaw_rate",
        "noise_mean_yaw_rate",
        "noise_power_lateral_acceleration",
        "noise_mean_lateral_acceleration",
        "road_axle_delay",
        "tyre_roll_compliance",
    ];
    for (names, c) in [
        (&inputs[..], Causality::Input),
        (&outputs[..], Causality::Output),
        (&params[..], Causality::Parameter),
    ] {
        for n in names {
            let v = md.by_name(n).unwrap_or_else(|| panic!("missing {n}"));
            assert_eq!(v.causality, c, "{n}");
            assert!(!v.description.is_empty());
        }
    }
    let mut vrs = HashSet::new();
    let mut names = HashSet::new();
    let units: HashSet<&str> = md.units.iter().map(|u| u.name).collect();
    for v in &md.variables {
        assert!(
            vrs.insert(v.value_reference),
            "duplicate vr {}",
            v.value_reference
        );
        assert!(names.insert(v.name), "duplicate name {}", v.name);
        if let VarType::Real {
            start,
            min,
            max,
            unit,
            ..
        } = &v.var_type
        {
            if let Some(u) = unit {
                assert!(units.contains(u), "unit {u} of {} undefined", v.name);
            }
            if let (Some(s), Some(lo), Some(hi)) = (start, min, max) {
                assert!(lo <= s && s <= hi, "{} start outside [min, max]", v.name);
            }
            if v.causality == Causality::Output {
                assert!(start.is_none());
            }
        }
    }
    println!("{} variables, {} units", md.variables.len(), md.units.len());
}

#[test]
fn get_set_by_value_reference() {
    let mut m = TruckPlant::new(&info());
    let md = TruckPlant::model_description();
    // every parameter reads back its start value, and takes a new one
    for v in &md.variables {
        match (&v.var_type, v.causality) {
            (VarType::Real { start: Some(s), .. }, Causality::Parameter | Causality::Input) => {
                assert_eq!(m.get_real(v.value_reference), Some(*s), "{}", v.name);
                m.set_real(v.value_reference, *s * 0.5).unwrap();
                assert_eq!(m.get_real(v.value_reference), Some(*s * 0.5));
                m.set_real(v.value_reference, *s).unwrap();
            }
            (VarType::Integer { start: Some(s), .. }, _) => {
                assert_eq!(m.get_integer(v.value_reference), Some(*s));
            }
            (VarType::Boolean { start: Some(s), .. }, _) => {
                assert_eq!(m.get_boolean(v.value_reference), Some(*s));
            }
            _ => {}
        }
    }
    assert!(m.set_real(vr("LTR"), 0.3).is_err());
    assert!(m.set_boolean(vr("wheel_lift"), true).is_err());
    assert!(m.get_real(99_999).is_none());
    assert!(m.set_integer(vr("wind_profile"), 7).is_err());
    m.set_integer(vr("wind_profile"), 1).unwrap();
    m.set_real(vr("wind_v0"), 220.0 * KMH).unwrap();
    m.exit_initialization(0.0, &mut NoLog).unwrap();
    let mut t = 0.0;
    for _ in 0..300 {
        m.do_step(t, 0.01, &mut NoLog).unwrap();
        t += 0.01;
    }
    let ltr = m.get_real(vr("LTR")).unwrap();
    let fw = m.get_real(vr("wind_force")).unwrap();
    let (fl, fr) = (
        m.get_real(vr("Fz_fl")).unwrap(),
        m.get_real(vr("Fz_fr")).unwrap(),
    );
    println!("via value references at t = 3 s: LTR {ltr:.3}, F_w {fw:.0} N, Fz_fl {fl:.0}, Fz_fr {fr:.0}");
    assert!(ltr < -0.5 && fw > 8e4 && fl > fr);
    assert!(
        m.do_step(t + 1.0, 0.01, &mut NoLog).is_err(),
        "wrong communication point"
    );
}

fn noisy_run(seed: i32) -> Vec<(f64, f64, f64)> {
    let mut p = Params::DEFAULT;
    p.seed = seed;
    p.wind_profile = 2;
    p.wind_v0 = 165.0 * KMH;
    p.bank_profile = 2;
    let mut out = vec![];
    run(p, 5.0, 0.01, |pl| {
        out.push((pl.y.roll_rate_meas, pl.y.roll_angle_meas, pl.y.bank_angle))
    });
    out
}

#[test]
fn same_seed_same_run_and_noise_statistics() {
    let a = noisy_run(11);
    let b = noisy_run(11);
    let c = noisy_run(12);
    assert!(a.iter().zip(&b).all(|(x, y)| x.0.to_bits() == y.0.to_bits()
        && x.1.to_bits() == y.1.to_bits()
        && x.2.to_bits() == y.2.to_bits()));
    assert!(a.iter().zip(&c).any(|(x, y)| x.0 != y.0));
    // measured minus true: mean 0.1 deg/s, std sqrt(3.5e-5 / 0.01) deg/s = 0.0592 deg/s
    let p = Params::DEFAULT;
    let mut d = vec![];
    run(p, 60.0, 0.01, |pl| {
        d.push((pl.y.roll_rate_meas - pl.y.roll_rate_abs) / DEG)
    });
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    println!("roll-rate noise: mean {mean:.4} deg/s (0.1), std {sd:.4} deg/s (0.0592)");
    assert!((mean - 0.1).abs() < 0.005);
    assert!((sd / (3.5e-3f64).sqrt() - 1.0).abs() < 0.05);
}

#[test]
fn zero_noise_is_exact_truth() {
    let p = quiet();
    let mut q = p;
    q.wind_profile = 1;
    q.bank_profile = 2;
    run(q, 4.0, 0.01, |pl| {
        let y = &pl.y;
        assert_eq!(y.roll_rate_meas.to_bits(), y.roll_rate_abs.to_bits());
        assert_eq!(y.roll_rate_rel_meas.to_bits(), y.roll_rate.to_bits());
        assert_eq!(y.roll_angle_meas.to_bits(), y.roll_angle_susp.to_bits());
        assert_eq!(
            y.yaw_rate_meas.to_bits(),
            (y.yaw_rate * y.roll_angle.cos()).to_bits()
        );
        assert_eq!(
            y.lateral_acceleration_meas.to_bits(),
            y.lateral_specific_force.to_bits()
        );
        assert_eq!(
            y.lateral_acceleration_kin_meas.to_bits(),
            y.lateral_acceleration.to_bits()
        );
    });
}

/// The old readings kept as new outputs carry the same noise samples as the sensors they
/// replaced (same channel, same values).
#[test]
fn relative_and_kinematic_readings_share_the_sensor_noise() {
    let mut p = Params::DEFAULT;
    p.noise_power_lateral_acceleration = 1e-3;
    p.noise_mean_lateral_acceleration = 0.05;
    p.bank_profile = 2;
    p.wind_profile = 2;
    p.wind_v0 = 165.0 * KMH;
    let mut worst: f64 = 0.0;
    run(p, 3.0, 0.01, |pl| {
        let y = &pl.y;
        let n_rate = y.roll_rate_meas - y.roll_rate_abs;
        let n_rel = y.roll_rate_rel_meas - y.roll_rate;
        let n_lat = y.lateral_acceleration_meas - y.lateral_specific_force;
        let n_kin = y.lateral_acceleration_kin_meas - y.lateral_acceleration;
        worst = worst.max((n_rate - n_rel).abs()).max((n_lat - n_kin).abs());
        assert!(n_lat.abs() > 0.0);
    });
    println!("noise of old and new readings: max difference {worst:.2e}");
    assert!(worst < 1e-12);
}

#[test]
fn fmu_state_replays_bit_for_bit() {
    let mut p = Params::DEFAULT;
    p.wind_profile = 2;
    p.wind_v0 = 165.0 * KMH;
    p.bank_profile = 2;
    let mut m = TruckPlant::with_params(p);
    m.initialize(0.0).unwrap();
    for _ in 0..250 {
        m.step(0.01).unwrap();
    }
    let saved = m.clone();
    let bytes = postcard::to_stdvec(&m).unwrap();
    let go = |mut m: TruckPlant| {
        let mut v = vec![];
        for k in 0..250 {
            m.u.brake_torque_rr = if k > 100 { 2000.0 } else { 0.0 };
            m.step(0.01).unwrap();
            v.push((m.y.ltr.to_bits(), m.y.roll_rate_meas.to_bits(), m.x));
        }
        v
    };
    let first = go(m);
    let again = go(saved);
    let restored: TruckPlant = postcard::from_bytes(&bytes).unwrap();
    let third = go(restored);
    assert!(first == again && first == third);
    println!(
        "state replay: {} bytes serialized, 250 steps identical",
        bytes.len()
    );
}

#[test]
fn any_communication_step_lands_exactly() {
    // A smooth disturbance (sine wind from zero, no lift-off), so that differences between
    // sub-step grids are RK4 truncation error only.
    let mut p = quiet();
    p.wind_profile = 2;
    p.wind_t0 = 0.0;
    p.wind_v0 = 0.0;
    p.wind_amp = 30.0;
    p.wind_freq = 0.5;
    let final_state = |h: f64, n: usize| {
        let mut m = TruckPlant::with_params(p);
        m.initialize(0.0).unwrap();
        for _ in 0..n {
            m.step(h).unwrap();
        }
        (m.t, m.x, m.y.ltr)
    };
    let (t_a, xa, la) = final_state(0.01, 300);
    let (t_b, xb, lb) = final_state(0.25, 12);
    let (t_c, xc, lc) = final_state(3.0 / 7.0, 7); // not a multiple of the 1 ms sub-step
    let (t_d, xd, ld) = final_state(0.0004, 7500); // shorter than a sub-step
    println!(
        "t = 3 s via h = 0.01 / 0.25 / 3/7 / 0.0004: LTR {la:.9} / {lb:.9} / {lc:.9} / {ld:.9}; \
         Y {:.9} / {:.9} / {:.9} / {:.9}",
        xa[ix::Y],
        xb[ix::Y],
        xc[ix::Y],
        xd[ix::Y]
    );
    for t in [t_a, t_b, t_c, t_d] {
        assert!((t - 3.0).abs() < 1e-12);
    }
    assert!((la - lb).abs() < 1e-9 && (xa[ix::Y] - xb[ix::Y]).abs() < 1e-9);
    assert!((la - lc).abs() < 1e-6 && (xa[ix::Y] - xc[ix::Y]).abs() < 1e-6);
    assert!((la - ld).abs() < 1e-6 && (xa[ix::Y] - xd[ix::Y]).abs() < 1e-6);
}

#[test]
fn non_finite_is_an_error_and_changes_nothing() {
    let mut m = TruckPlant::with_params(quiet());
    m.initialize(0.0).unwrap();
    m.step(0.01).unwrap();
    let before = (m.x, m.t);
    m.u.wind_speed = f64::NAN;
    assert!(m.step(0.01).is_err());
    assert_eq!((m.x, m.t), before);
    m.u.wind_speed = 0.0;
    m.x[ix::VY] = f64::INFINITY;
    assert!(m.step(0.01).is_err());
    assert!(m.step(-0.01).is_err() && m.step(0.0).is_err());
    let mut bad = quiet();
    bad.internal_step = 0.0;
    assert!(TruckPlant::with_params(bad).initialize(0.0).is_err());
}

#[test]
fn outputs_stay_finite_in_extreme_conditions() {
    // hurricane from the side, icy road, full brakes on one wheel, full steer: the truck
    // lifts and slides; every output must stay finite.
    let mut p = quiet();
    p.mu = 0.3;
    p.wind_profile = 1;
    p.wind_t0 = 0.5;
    p.wind_v0 = 80.0;
    let mut worst: f64 = 0.0;
    run(p, 10.0, 0.01, |pl| {
        pl.u.brake_torque_rl = 20_000.0;
        pl.u.delta_f = 0.5;
        let y = pl.y;
        for v in [
            y.ltr,
            y.roll_angle,
            y.yaw_rate,
            y.x_pos,
            y.y_pos,
            y.fz.0,
            y.lateral_acceleration,
        ] {
            assert!(v.is_finite());
        }
        worst = worst.max(y.ltr.abs());
    });
    println!("extreme run: peak |LTR| {worst:.2}, outputs finite");
    // braking to a standstill from low speed without the speed hold: finite, and stopped
    let mut p = quiet();
    p.vx0 = 3.0;
    p.speed_hold = false;
    let pl = run(p, 20.0, 0.01, |pl| {
        pl.u.brake_torque_rl = 3000.0;
        pl.u.brake_torque_rr = 3000.0;
        pl.u.delta_f = 0.1;
        assert!(pl.x.iter().all(|v| v.is_finite()));
    });
    println!(
        "braked to standstill: v_x {:.4} m/s, wheel speeds {:?}",
        pl.y.longitudinal_velocity,
        &pl.x[ix::W0..ix::W0 + 4]
    );
    assert!(pl.y.longitudinal_velocity.abs() < 0.05);
}

#[test]
fn table_passes_the_fmi_rules_and_round_trips_through_xml() {
    let md = TruckPlant::model_description();
    if let Err(problems) = model_description::validate(&md) {
        panic!("table problems: {problems:#?}");
    }
    let xml = model_description::to_xml(&md);
    if let Err(problems) = model_description::check_schema(&xml) {
        panic!("schema problems: {problems:#?}");
    }
    let doc = model_description::parse(&xml).unwrap();
    if let Err(d) = doc.matches(&md) {
        panic!("XML does not match the table: {d:#?}");
    }
    println!(
        "modelDescription.xml: {} bytes, GUID {}",
        xml.len(),
        model_description::guid(&md)
    );
}
