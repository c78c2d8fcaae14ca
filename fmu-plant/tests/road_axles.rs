//! The road per axle (the rear axle meets the bank a wheelbase after the front) and tyre roll
//! compliance, against analytic results and against the plant recorded before they existed.
//! Run with `cargo test -p fmu-plant --release --test road_axles -- --nocapture` to see the
//! figures.

mod common;

use common::*;
use fmu_plant::params::{Params, DEG, G, KMH};
use fmu_plant::variables::{value_reference, ROWS};
use fmu_plant::TruckPlant;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// The Real outputs the plant had before the road per axle (commit 5d24754, "plant
/// sensors:"): the fingerprint hashes exactly these, in this order.
const OUTPUTS_BEFORE: &[&str] = &[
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
    "wind_force",
    "bank_angle",
    "bank_accel",
    "delta_f_driver",
    "delta_f_actual",
    "delta_r_actual",
    "wind_speed_total",
    "drive_torque",
    "roll_rate_meas",
    "roll_angle_meas",
    "yaw_rate_meas",
    "lateral_acceleration_meas",
    "roll_rate_rel_meas",
    "lateral_acceleration_kin_meas",
    "roll_rate_abs",
    "roll_angle_abs",
    "lateral_specific_force",
];

/// FNV-1a over the bits of every output above, `wheel_lift` and the 15 states the plant had
/// then, at every communication point of a 0.01 s run.
fn fingerprint(p: Params, t_end: f64, drive: fn(f64, &mut TruckPlant)) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |v: u64| {
        for b in v.to_le_bytes() {
            hash ^= b as u64;
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    let vrs: Vec<u32> = OUTPUTS_BEFORE
        .iter()
        .map(|n| value_reference(n).unwrap_or_else(|| panic!("no output {n}")))
        .collect();
    let h = 0.01;
    let n = (t_end / h).round() as usize;
    let mut m = TruckPlant::with_params(p);
    drive(0.0, &mut m);
    m.initialize(0.0).unwrap();
    for k in 0..=n {
        for &vr in &vrs {
            mix(ROWS.get_real(&m, vr).unwrap_or(f64::NAN).to_bits());
        }
        mix(m.y.wheel_lift as u64);
        for v in &m.x[..15] {
            mix(v.to_bits());
        }
        if k == n {
            break;
        }
        drive(k as f64 * h, &mut m);
        m.step(h).unwrap();
    }
    hash
}

type Drive = fn(f64, &mut TruckPlant);

/// S1, S2, S3 (noise on, as the defaults) and a run driven through every input.
fn scenarios() -> Vec<(&'static str, Params, Drive, u64)> {
    let mut s1 = Params::DEFAULT;
    s1.wind_profile = 1;
    let mut s2 = Params::DEFAULT;
    s2.wind_profile = 2;
    s2.wind_v0 = 165.0 * KMH;
    s2.bank_profile = 2;
    let mut s3 = Params::DEFAULT;
    s3.wind_profile = 1;
    s3.wind_v0 = 36.0 * KMH;
    s3.bank_profile = 1;
    s3.bank_mean = 10.0 * DEG;
    s3.driver_profile = 1;
    vec![
        ("S1", s1, |_, _| {}, 0xe6f143341e72461e),
        ("S2", s2, |_, _| {}, 0x14b2aea508cd9364),
        ("S3", s3, |_, _| {}, 0xd4a73690e3fc74d3),
        (
            "inputs",
            Params::DEFAULT,
            |t, m| {
                m.u.road_bank = 3.0 * DEG * (2.0 * PI * 1.3 * t).sin() + 1.0 * DEG;
                m.u.delta_f = 1.5 * DEG * (2.0 * PI * 0.4 * t).sin();
                m.u.brake_torque_rl = if t > 2.0 { 3000.0 } else { 0.0 };
                m.u.wind_speed = if t > 1.0 { 20.0 } else { 0.0 };
            },
            0x5af9045fb7470086,
        ),
    ]
}

/// With `road_axle_delay` and `tyre_roll_compliance` off the plant is the plant of commit
/// 5d24754 bit for bit: the fingerprints were recorded from that commit (x86_64 Linux, glibc
/// libm; another libm may round sin/cos differently and then needs a new recording).
#[test]
fn without_delay_and_compliance_the_plant_is_unchanged_bit_for_bit() {
    for (name, mut p, drive, want) in scenarios() {
        p.road_axle_delay = false;
        p.tyre_roll_compliance = false;
        let got = fingerprint(p, 6.0, drive);
        println!("{name:7}: fingerprint {got:#018x} (recorded {want:#018x})");
        assert_eq!(got, want, "{name}");
    }
}

/// A bank step through the `road_bank` input at t = 1 s reaches the rear axle when the truck
/// has travelled a wheelbase further, L / v_x = 0.228 s later: bank_angle_rear, and the rear
/// axle's load split (its own bank enters its balance) respond then, not before.
#[test]
fn a_bank_step_reaches_the_rear_axle_a_wheelbase_later() {
    let p = quiet();
    let th = 3.0 * DEG;
    let (t_step, h) = (1.0f64, 0.01);
    let mut t = 0.0f64;
    let mut front_at = None;
    let mut rear_at = None;
    let mut rear_split = vec![];
    let mut x_step = 0.0;
    let pl = run(p, 2.0, h, |pl| {
        if front_at.is_none() && pl.y.bank_angle > 0.0 {
            front_at = Some(t);
        }
        if rear_at.is_none() && pl.y.bank_angle_rear > 0.0 {
            rear_at = Some(t);
        }
        rear_split.push((t, pl.y.fz.3 - pl.y.fz.2));
        // the input steps for the communication step that starts at t_step
        if (t - t_step).abs() < 1e-9 {
            x_step = pl.y.x_pos;
        }
        if t >= t_step - 1e-9 {
            pl.u.road_bank = th;
        }
        t += h;
    });
    let (front_at, rear_at) = (front_at.unwrap(), rear_at.unwrap());
    let v = pl.y.longitudinal_velocity;
    let delay = p.wheelbase() / v;
    // the rear axle crosses the step at the first communication point with X >= X_step + L
    println!(
        "bank step 3 deg at {t_step} s: front axle from {front_at:.2} s, rear axle from \
         {rear_at:.2} s (delay {:.3} s; L / v_x = {delay:.4} s); X at step {x_step:.3} m",
        rear_at - t_step
    );
    assert!((front_at - (t_step + h)).abs() < 1e-9);
    assert!(rear_at - t_step >= delay - 1e-9 && rear_at - t_step < delay + h + 1e-9);
    // the rear load split moves little in the step before the rear meets the bank, then jumps:
    // the rear axle rolls with its road (left side down) under the body, which its roll
    // inertia holds, so the rear suspension deflects and loads the RIGHT wheel at first (the
    // static effect of +theta, left wheels loaded, comes after the roll has settled)
    let split_at = |tt: f64| {
        rear_split
            .iter()
            .find(|(ti, _)| (ti - tt).abs() < 1e-9)
            .map(|x| x.1)
            .unwrap()
    };
    let jump_rear = split_at(rear_at) - split_at(rear_at - h);
    let jump_before = split_at(rear_at - h) - split_at(rear_at - 2.0 * h);
    println!(
        "  rear load split Fz_rr - Fz_rl: change {jump_before:.0} N in the step before, \
         {jump_rear:.0} N in the step the rear meets the bank"
    );
    assert!(jump_rear.abs() > 3.0 * jump_before.abs());
    assert!(jump_rear > 0.0);
}

/// The built-in profile reaches the rear axle at t - L / v_x (road.rs), theta_r(t) =
/// theta_f(t - L/v_x) with the quintic step in closed form.
#[test]
fn the_profile_reaches_the_rear_axle_at_t_minus_l_over_v() {
    let mut p = quiet();
    p.bank_profile = 1;
    p.bank_t0 = 0.5;
    p.bank_rise = 0.4;
    p.bank_mean = 4.0 * DEG;
    let step = |t: f64| {
        let u = ((t - p.bank_t0) / p.bank_rise).clamp(0.0, 1.0);
        p.bank_mean * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
    };
    let l = p.wheelbase();
    let mut t = 0.0;
    let mut err = 0.0f64;
    run(p, 2.0, 0.01, |pl| {
        let t_r = t - l / pl.y.longitudinal_velocity;
        err = err
            .max((pl.y.bank_angle_rear - step(t_r)).abs())
            .max((pl.y.bank_angle - step(t)).abs());
        t += 0.01;
    });
    println!("profile step: max |theta_r - theta_f(t - L/v_x)| {err:.1e} rad");
    assert!(err < 1e-12);
}

/// Amplitude and phase of the f-Hz component of a signal sampled at h (least squares over a
/// whole number of periods).
fn fourier(xs: &[(f64, f64)], f: f64) -> (f64, f64) {
    let (mut s, mut c) = (0.0, 0.0);
    for &(t, x) in xs {
        s += x * (2.0 * PI * f * t).sin();
        c += x * (2.0 * PI * f * t).cos();
    }
    let n = xs.len() as f64;
    ((2.0 / n) * (s * s + c * c).sqrt(), c.atan2(s))
}

/// Roll response to a 2 Hz bank sine (the built-in sine profile, with its theta' and
/// theta'') with and without the axle delay: the amplitude ratios of the 2 Hz component of
/// the roll angle phi and the absolute roll angle phi - theta_c, over 10 s after a 10 s
/// transient.
fn roll_ratio_2hz(p: Params) -> (f64, f64) {
    let f = 2.0;
    let h = 0.01;
    let go = |delay: bool| {
        let mut q = p;
        q.road_axle_delay = delay;
        q.bank_profile = 3;
        q.bank_t0 = 0.0;
        q.bank_mean = 0.5 * DEG;
        q.bank_rate = f;
        let mut t = 0.0;
        let (mut phi, mut abs) = (vec![], vec![]);
        run(q, 20.0, h, |pl| {
            if t > 10.0 - 1e-9 {
                phi.push((t, pl.y.roll_angle));
                abs.push((t, pl.y.roll_angle_abs));
            }
            t += h;
        });
        (phi, abs)
    };
    let (a0, b0) = go(false);
    let (a1, b1) = go(true);
    let r = |x: &[(f64, f64)], y: &[(f64, f64)]| fourier(y, f).0 / fourier(x, f).0;
    (r(&a0, &a1), r(&b0, &b1))
}

/// Symmetric truck (l_f = l_r, k_f = k_r, b_f = b_r, rigid tyres): the body feels the bank only
/// through the average theta_c = (theta_f + theta_r)/2 (no suspension twist), so every roll
/// response at 2 Hz is attenuated by |(1 + e^{-j w L/v})/2| = |cos(w L / (2 v))|. With the
/// default (asymmetric) truck the CG-weighted |l_r + l_f e^{-j w L/v}| / L is the gravity and
/// lateral-force part; the suspensions' twist k_f(theta_f - theta_c) + k_r(theta_r - theta_c)
/// adds the rest.
#[test]
fn a_2hz_bank_sine_is_attenuated_as_the_averaged_bank_predicts() {
    let mut p = quiet();
    p.tyre_roll_compliance = false;
    let l = p.wheelbase();
    p.l_f = 0.5 * l;
    p.l_r = 0.5 * l;
    p.k_f = 0.5 * (Params::DEFAULT.k_f + Params::DEFAULT.k_r);
    p.k_r = p.k_f;
    let w = 2.0 * PI * 2.0;
    let tau = l / p.vx0;
    let predicted = (0.5 * w * tau).cos().abs();
    let (ratio_phi, ratio_abs) = roll_ratio_2hz(p);
    println!(
        "2 Hz bank sine, symmetric truck: roll amplitude with/without the axle delay {ratio_phi:.4} \
         (absolute roll {ratio_abs:.4}); |(1 + e^(-j w L/v))/2| = {predicted:.4} (L/v {tau:.4} s)"
    );
    // Near the notch (2.19 Hz) the delayed response is 1/7 of the undelayed one, so the
    // second-order per-axle effects (tyre load sensitivity of the left/right split, rolling
    // resistance) that do not go through theta_c show up 7 times larger in the ratio.
    assert!((ratio_phi / predicted - 1.0).abs() < 0.01);
    assert!((ratio_abs / predicted - 1.0).abs() < 0.01);

    let d = quiet();
    let cg = (d.l_r * d.l_r + d.l_f * d.l_f + 2.0 * d.l_r * d.l_f * (w * tau).cos()).sqrt() / l;
    let (ratio_phi, ratio_abs) = roll_ratio_2hz(d);
    println!(
        "2 Hz bank sine, default truck: roll amplitude ratio {ratio_phi:.4} (absolute roll \
         {ratio_abs:.4}); CG-weighted |l_r + l_f e^(-j w L/v)|/L = {cg:.4}, plain average {predicted:.4}"
    );
    assert!(ratio_phi < 0.5 && ratio_abs < 0.5);
}

/// S2's bank (smoothed random knots at 2 Hz, mean 2 deg, variance 2 deg^2, no wind) with and
/// without the delay and the tyre compliance: RMS roll and peak |LTR|.
#[test]
fn s2_bank_excitation_with_and_without_the_axle_delay() {
    for (delay, comp) in [(false, false), (true, false), (false, true), (true, true)] {
        let mut p = quiet();
        p.bank_profile = 2;
        p.road_axle_delay = delay;
        p.tyre_roll_compliance = comp;
        let (mut n, mut sum2, mut mean, mut peak) = (0.0, 0.0, 0.0, 0.0f64);
        let mut t = 0.0;
        run(p, 15.0, 0.01, |pl| {
            if t > 2.0 {
                n += 1.0;
                mean += pl.y.roll_angle_abs;
                sum2 += pl.y.roll_angle_abs * pl.y.roll_angle_abs;
            }
            peak = peak.max(pl.y.ltr.abs());
            t += 0.01;
        });
        let m = mean / n;
        let sd = (sum2 / n - m * m).sqrt();
        println!(
            "S2 bank only, axle delay {delay:5}, tyre compliance {comp:5}: absolute roll std \
             {:.3} deg, peak |LTR| {peak:.3}",
            sd / DEG
        );
    }
}

/// Steady cornering with compliant tyres against the closed-form quasi-static statics
/// (small angles, no bank or wind; F_yf = m a_y l_r / L and F_yr = m a_y l_f / L from the
/// steady yaw balance; a_y taken from the plant):
///   body:   (k_phi - m_s g h) phi - k_f phi_af - k_r phi_ar = m_s h a_y
///   axle j: -k_j phi + (k_j + k_tj - r W_sj - h_u m_uj g) phi_aj = r F_yj - (r - h_u) m_uj a_y
///   LTR = (2/t_w)(k_tf phi_af + k_tr phi_ar) / (m g);
/// rigid: LTR = (2/t_w)(k_phi phi + sum_j [r F_yj - (r - h_u) m_uj a_y]) / (m g),
/// phi = m_s h a_y / (k_phi - m_s g h).
#[test]
fn tyre_compliance_matches_the_quasi_static_statics() {
    let statics = |p: &Params, a_y: f64, compliant: bool| {
        let (m, l) = (p.m(), p.wheelbase());
        let fy = [m * a_y * p.l_r / l, m * a_y * p.l_f / l];
        let a = [
            p.r * fy[0] - (p.r - p.h_u) * p.m_uf * a_y,
            p.r * fy[1] - (p.r - p.h_u) * p.m_ur * a_y,
        ];
        let k_eff = p.k_phi() - p.m_s * G * p.h;
        if !compliant {
            let phi = p.m_s * p.h * a_y / k_eff;
            return (2.0 / p.t_w * (p.k_phi() * phi + a[0] + a[1]) / (m * G), phi);
        }
        let w_s = [p.m_s * G * p.l_r / l, p.m_s * G * p.l_f / l];
        let kt = [
            p.k_tf - p.r * w_s[0] - p.h_u * p.m_uf * G,
            p.k_tr - p.r * w_s[1] - p.h_u * p.m_ur * G,
        ];
        let mat = Matrix3::new(
            k_eff,
            -p.k_f,
            -p.k_r,
            -p.k_f,
            p.k_f + kt[0],
            0.0,
            -p.k_r,
            0.0,
            p.k_r + kt[1],
        );
        let z = mat
            .lu()
            .solve(&Vector3::new(p.m_s * p.h * a_y, a[0], a[1]))
            .unwrap();
        (
            2.0 / p.t_w * (p.k_tf * z[1] + p.k_tr * z[2]) / (m * G),
            z[0],
        )
    };
    let mut res = vec![];
    for comp in [false, true] {
        let mut p = quiet();
        p.tyre_roll_compliance = comp;
        let pl = run(p, 12.0, 0.01, |pl| pl.u.delta_f = 2.0 * DEG);
        let (ltr, phi) = statics(&p, pl.y.lateral_acceleration, comp);
        println!(
            "steady cornering 2 deg, compliant tyres {comp:5}: a_y {:.4} m/s2, LTR {:.4} vs \
             statics {ltr:.4} ({:+.2} %), phi {:.3} vs {:.3} deg, axle roll {:.3} / {:.3} deg",
            pl.y.lateral_acceleration,
            pl.y.ltr,
            100.0 * (pl.y.ltr / ltr - 1.0),
            pl.y.roll_angle / DEG,
            phi / DEG,
            pl.y.axle_roll_front / DEG,
            pl.y.axle_roll_rear / DEG
        );
        assert!((pl.y.ltr / ltr - 1.0).abs() < 0.01);
        assert!((pl.y.roll_angle / phi - 1.0).abs() < 0.01);
        res.push((pl.y.ltr, ltr));
    }
    let (plant, an) = (res[1].0 / res[0].0 - 1.0, res[1].1 / res[0].1 - 1.0);
    println!(
        "  tyre compliance raises the steady LTR by {:.2} % (statics {:.2} %)",
        100.0 * plant,
        100.0 * an
    );
    assert!(plant > 0.02 && (plant - an).abs() < 0.005);
}

/// The 220 km/h wind step (S1) without control, rigid and compliant tyres.
#[test]
fn tyre_compliance_in_the_typhoon_step() {
    let mut out = vec![];
    for comp in [false, true] {
        let mut p = quiet();
        p.wind_profile = 1;
        p.tyre_roll_compliance = comp;
        let (peak, lift, pl) = peak_ltr(p, 15.0);
        println!(
            "wind step 220 km/h, compliant tyres {comp:5}: peak |LTR| {peak:.4}, wheel lifted \
             {lift:.2} s, final LTR {:.4}",
            pl.y.ltr
        );
        out.push(peak);
    }
    println!(
        "  tyre compliance raises the peak |LTR| by {:.1} %",
        100.0 * (out[1] / out[0] - 1.0)
    );
    assert!(out[1] > 1.02 * out[0]);
}

/// A run with a varying bank input (so the road history holds samples) saved mid-run,
/// serialized and restored replays bit for bit; the history stays bounded.
#[test]
fn road_history_is_part_of_the_fmu_state() {
    let mut m = TruckPlant::with_params(Params::DEFAULT);
    m.initialize(0.0).unwrap();
    let drive = |m: &mut TruckPlant, k: usize| {
        m.u.road_bank = 2.0 * DEG * (0.37 * k as f64).sin();
    };
    for k in 0..300 {
        drive(&mut m, k);
        m.step(0.01).unwrap();
    }
    let held = m.road.len();
    let saved = m.clone();
    let bytes = postcard::to_stdvec(&m).unwrap();
    let go = |mut m: TruckPlant| {
        let mut v = vec![];
        for k in 300..500 {
            drive(&mut m, k);
            m.step(0.01).unwrap();
            v.push((m.y.ltr.to_bits(), m.y.bank_angle_rear.to_bits(), m.x));
        }
        v
    };
    let first = go(m);
    let again = go(saved);
    let restored: TruckPlant = postcard::from_bytes(&bytes).unwrap();
    let third = go(restored);
    println!(
        "road history: {held} samples held at 3 s ({:.1} m of road), {} bytes serialized; replay identical",
        Params::DEFAULT.wheelbase(),
        bytes.len()
    );
    assert!(held > 0 && held < 40);
    assert!(first == again && first == third);
}
