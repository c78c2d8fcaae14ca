//! Physics checks of the 8-DoF plant against independent results (analytic steady states,
//! the ground-form moment balance, and an independent linear model), printing the figures.
//! Run with `cargo test -p fmu-plant --release -- --nocapture` to see them.

mod common;

use common::linear::Linear;
use common::*;
use fmu_plant::dynamics::ix;
use fmu_plant::params::{Params, DEG, G, KMH};
use fmu_plant::TruckPlant;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// LTR from the whole-truck moment balance about the ground centre line in a steady state
/// (no roll or yaw acceleration) -- the "ground form", a different moment reference than the
/// plant's per-axle suspension form:
/// (t_w/2) sum(Fz_r - Fz_l) = m_s (r + h cos phi)(a_s,y - g sin theta)
///     + m_u h_u (a_y - g sin theta) + m_s g h sin phi cos theta - h_w F_w,
/// a_s,y = a_y + h sin phi r_yaw^2, normalised by m g cos theta. With tyre roll compliance
/// each axle j is rolled by phi_aj on its tyres, which moves its unsprung CG by h_u phi_aj
/// and the roll centre carrying the sprung weight share W_sj (m_s g l_r / L front,
/// m_s g l_f / L rear) by r phi_aj towards -y: + sum_j (W_sj r + m_uj g h_u) phi_aj.
fn ground_form_ltr(p: &Params, pl: &TruckPlant) -> f64 {
    let y = &pl.y;
    let (phi, th, ay, r) = (
        y.roll_angle,
        y.bank_angle,
        y.lateral_acceleration,
        y.yaw_rate,
    );
    let asy = ay + p.h * phi.sin() * r * r;
    let mom = p.m_s * (p.r + p.h * phi.cos()) * (asy - G * th.sin())
        + p.m_u() * p.h_u * (ay - G * th.sin())
        + p.m_s * G * p.h * phi.sin() * th.cos()
        - p.h_w * y.wind_force
        + (p.m_s * G * p.l_r / p.wheelbase() * p.r + p.m_uf * G * p.h_u) * y.axle_roll_front
        + (p.m_s * G * p.l_f / p.wheelbase() * p.r + p.m_ur * G * p.h_u) * y.axle_roll_rear;
    2.0 / p.t_w * mom / (p.m() * G * th.cos())
}

/// Steady roll angle from the roll equation with p' = r' = 0 (small angles), the
/// suspensions deflected by phi - phi_aj (phi_aj the axles' tyre roll, 0 on rigid tyres):
/// phi = [m_s h (a_y - g theta) - (h_w - r) F_w + k_f phi_af + k_r phi_ar] / (k_phi - m_s g h).
fn quasi_static_roll(p: &Params, pl: &TruckPlant) -> f64 {
    let y = &pl.y;
    (p.m_s * p.h * (y.lateral_acceleration - G * y.bank_angle) - (p.h_w - p.r) * y.wind_force
        + p.k_f * y.axle_roll_front
        + p.k_r * y.axle_roll_rear)
        / (p.k_phi() - p.m_s * G * p.h)
}

/// The independent linear model has rigid axles: compare it with the plant's rigid-tyre
/// variant.
fn rigid(mut p: Params) -> Params {
    p.tyre_roll_compliance = false;
    p
}

#[test]
fn straight_running_stays_straight() {
    let mut worst = [0.0f64; 4];
    for p in [quiet(), Params::DEFAULT] {
        run(p, 15.0, 0.01, |pl| {
            worst[0] = worst[0].max(pl.y.ltr.abs());
            worst[1] = worst[1].max(pl.y.y_pos.abs());
            worst[2] = worst[2].max(pl.y.heading.abs());
            worst[3] = worst[3].max((pl.y.longitudinal_velocity - p.vx0).abs());
        });
    }
    println!(
        "no disturbance, 15 s: max |LTR| {:.3e}, |Y| {:.3e} m, |psi| {:.3e} rad, |v_x - vx0| {:.3e} m/s",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(worst[0] < 1e-9 && worst[1] < 1e-9 && worst[2] < 1e-9);
    assert!(worst[3] < 1e-3, "speed hold keeps vx0");
}

#[test]
fn small_steady_steer_matches_single_track() {
    let p = quiet();
    let delta = 0.5 * DEG;
    let pl = run(p, 12.0, 0.01, |pl| pl.u.delta_f = delta);
    let v = pl.y.longitudinal_velocity;
    let l = p.wheelbase();
    // linear single-track steady state: delta = L/R + K_us a_y,
    // K_us = (m / L)(l_r / C_f - l_f / C_r); r = v delta / (L + K_us v^2).
    let k_us = p.m() / l * (p.l_r / p.c_f - p.l_f / p.c_r);
    let r_lin = v * delta / (l + k_us * v * v);
    let ay_lin = v * r_lin;
    println!(
        "steady steer 0.5 deg at {:.2} m/s: K_us {:.3e} rad/(m/s2); yaw rate {:.5} vs {:.5} rad/s ({:.2} %), a_y {:.4} vs {:.4} m/s2 ({:.2} %)",
        v,
        k_us,
        pl.y.yaw_rate,
        r_lin,
        100.0 * rel(pl.y.yaw_rate, r_lin),
        pl.y.lateral_acceleration,
        ay_lin,
        100.0 * rel(pl.y.lateral_acceleration, ay_lin)
    );
    assert!(rel(pl.y.yaw_rate, r_lin) < 0.03);
    assert!(rel(pl.y.lateral_acceleration, ay_lin) < 0.03);
    // Most of the 1 % is physical: rolling resistance grows with the load, so the loaded
    // outer wheels drag more and make a yaw moment to the outside (about 100 N m here).
    // Without rolling resistance the single-track result is met much more closely.
    let mut p0 = p;
    p0.f_roll = 0.0;
    let pl0 = run(p0, 12.0, 0.01, |pl| pl.u.delta_f = delta);
    let r_lin0 =
        pl0.y.longitudinal_velocity * delta / (l + k_us * pl0.y.longitudinal_velocity.powi(2));
    println!(
        "  without rolling resistance: yaw rate {:.5} vs {:.5} rad/s ({:.2} %)",
        pl0.y.yaw_rate,
        r_lin0,
        100.0 * rel(pl0.y.yaw_rate, r_lin0)
    );
    assert!(rel(pl0.y.yaw_rate, r_lin0) < 0.005);
}

#[test]
fn steady_cornering_ltr_matches_moment_balance() {
    let p = quiet();
    let pl = run(p, 12.0, 0.01, |pl| pl.u.delta_f = 2.0 * DEG);
    let ltr_g = ground_form_ltr(&p, &pl);
    let phi_qs = quasi_static_roll(&p, &pl);
    println!(
        "steady cornering 2 deg: a_y {:.3} m/s2, LTR {:.4} vs ground-form {:.4} ({:.2} %), phi {:.3} vs quasi-static {:.3} deg ({:.2} %)",
        pl.y.lateral_acceleration,
        pl.y.ltr,
        ltr_g,
        100.0 * rel(pl.y.ltr, ltr_g),
        pl.y.roll_angle / DEG,
        phi_qs / DEG,
        100.0 * rel(pl.y.roll_angle, phi_qs)
    );
    // the independent linear model's steady state (the control design LTR formula), against
    // the plant with rigid tyres like the model
    let mut lin = Linear::new(p, p.vx0);
    for _ in 0..1200 {
        lin.step(0.01, 0.001, 2.0 * DEG, 0.0, 0.0);
    }
    let lo = lin.out(2.0 * DEG, 0.0, 0.0);
    let pl_rigid = run(rigid(p), 12.0, 0.01, |pl| pl.u.delta_f = 2.0 * DEG);
    println!(
        "  linear model: a_y {:.3} m/s2, LTR {:.4} ({:.2} % from the rigid-tyre plant {:.4}); \
         compliant tyres add {:.2} %",
        lo.a_y,
        lo.ltr,
        100.0 * rel(pl_rigid.y.ltr, lo.ltr),
        pl_rigid.y.ltr,
        100.0 * (pl.y.ltr / pl_rigid.y.ltr - 1.0)
    );
    assert!(rel(pl_rigid.y.ltr, lo.ltr) < 0.03);
    assert!(pl.y.ltr > 0.2, "a left turn loads the right wheels");
    assert!(rel(pl.y.ltr, ltr_g) < 0.01);
    assert!(rel(pl.y.roll_angle, phi_qs) < 0.02);
}

#[test]
fn constant_bank_gives_static_load_transfer() {
    let p = quiet();
    let th = 4.0 * DEG;
    let pl = run(p, 12.0, 0.01, |pl| pl.u.road_bank = th);
    let ltr_g = ground_form_ltr(&p, &pl);
    let phi_qs = quasi_static_roll(&p, &pl);
    // purely static (a_y = 0) small-angle value for reference
    let k_eff = p.k_phi() - p.m_s * G * p.h;
    let phi_st = -p.m_s * p.h * G * th / k_eff;
    let ltr_st =
        2.0 / (p.m() * G * p.t_w) * (p.k_phi() * phi_st - (p.m_s * p.r + p.m_u() * p.h_u) * G * th);
    println!(
        "bank 4 deg: a_y {:.4} m/s2; LTR {:.4} vs ground-form {:.4} ({:.2} %), static (a_y = 0) {:.4}; phi {:.3} vs {:.3} deg",
        pl.y.lateral_acceleration,
        pl.y.ltr,
        ltr_g,
        100.0 * rel(pl.y.ltr, ltr_g),
        ltr_st,
        pl.y.roll_angle / DEG,
        phi_qs / DEG
    );
    assert!(pl.y.ltr < 0.0, "+theta pushes +y, loads the left wheels");
    assert!(rel(pl.y.ltr, ltr_g) < 0.01);
    assert!(rel(pl.y.roll_angle, phi_qs) < 0.02);
}

#[test]
fn typhoon_step_lifts_wheels_and_gale_does_not() {
    let mut p = quiet();
    p.wind_profile = 1;
    p.wind_v0 = 220.0 * KMH;
    let (peak, lift, pl) = peak_ltr(p, 15.0);
    println!(
        "wind step 220 km/h: F_w {:.1} kN, peak |LTR| {:.3}, lifted {:.2} s, final LTR {:.3}",
        pl.y.wind_force / 1e3,
        peak,
        lift,
        pl.y.ltr
    );
    // the linear model of the same step (no tyre saturation, no lift-off clamping)
    let mut lin = Linear::new(p, p.vx0);
    let mut lin_peak: f64 = 0.0;
    for k in 0..1500 {
        let fw = if k as f64 * 0.01 >= p.wind_t0 {
            pl.y.wind_force
        } else {
            0.0
        };
        lin.step(0.01, 0.001, 0.0, fw, 0.0);
        lin_peak = lin_peak.max(lin.out(0.0, fw, 0.0).ltr.abs());
    }
    println!("  linear model, same F_w: peak |LTR| {lin_peak:.3}");
    assert!(peak > 1.0 && lift > 0.0);
    assert!(pl.y.ltr < 0.0, "+y wind gives LTR < 0");
    p.wind_v0 = 36.0 * KMH;
    let (peak36, lift36, pl) = peak_ltr(p, 15.0);
    println!(
        "wind step 36 km/h: F_w {:.2} kN, peak |LTR| {:.3}, lifted {:.2} s",
        pl.y.wind_force / 1e3,
        peak36,
        lift36
    );
    assert!(peak36 < 1.0 && lift36 == 0.0);
}

#[test]
fn braking_rear_left_yaws_left() {
    let p = quiet();
    let tb = 4000.0;
    let mut r_at_3 = 0.0;
    let mut min_r: f64 = 0.0;
    let mut t = 0.0;
    run(p, 3.0, 0.01, |pl| {
        pl.u.brake_torque_rl = if t >= 1.0 { tb } else { 0.0 };
        t += 0.01;
        min_r = min_r.min(pl.y.yaw_rate);
        r_at_3 = pl.y.yaw_rate;
    });
    // linear single-track steady yaw rate under a yaw moment M = (t_w/2) T_b / R_w
    let v = p.vx0;
    let mz = 0.5 * p.t_w * tb / p.r_w;
    let (a11, a12) = (
        -(p.c_f + p.c_r) / v,
        (p.c_r * p.l_r - p.c_f * p.l_f) / v - p.m() * v,
    );
    let (a21, a22) = (
        (p.c_r * p.l_r - p.c_f * p.l_f) / v,
        -(p.c_f * p.l_f * p.l_f + p.c_r * p.l_r * p.l_r) / v,
    );
    // a11 vy + a12 r = 0; a21 vy + a22 r = -M
    let r_lin = -mz * a11 / (a11 * a22 - a12 * a21);
    println!(
        "brake rear-left {tb} N m: yaw rate after 2 s {:.5} rad/s, linear steady {:.5} ({:.1} %)",
        r_at_3,
        r_lin,
        100.0 * rel(r_at_3, r_lin)
    );
    assert!(min_r > -1e-12, "never yaws right");
    assert!(r_at_3 > 0.0 && rel(r_at_3, r_lin) < 0.15);
}

/// Small-amplitude response (wind step through the input plus a sine steer) against the
/// independent linear model: max error over the run relative to the signal's peak.
#[test]
fn small_amplitude_matches_linear_model() {
    let p = rigid(quiet());
    let h = 0.01;
    let mut lin = Linear::new(p, p.vx0);
    let mut plant = TruckPlant::with_params(p);
    plant.initialize(0.0).unwrap();
    let names = ["yaw rate", "roll angle", "roll rate", "a_y", "LTR"];
    let mut err = [0.0f64; 5];
    let mut peak = [0.0f64; 5];
    let n = 800;
    for k in 0..n {
        let t = k as f64 * h;
        let dcmd = 0.5 * DEG * (2.0 * std::f64::consts::PI * 0.4 * t).sin();
        plant.u.delta_f = dcmd;
        plant.u.wind_speed = if t >= 0.5 { 8.0 } else { 0.0 };
        // F_w is a function of the plant's inputs and v_x (tested in wind.rs); hold it.
        let fw_now = fmu_plant::wind::side_force(
            p.rho_air,
            p.c_y,
            p.s_w,
            p.wind_beta_sat,
            plant.y.longitudinal_velocity,
            plant.u.wind_speed,
        );
        plant.step(h).unwrap();
        lin.step(h, 0.001, dcmd, fw_now, 0.0);
        let lo = lin.out(dcmd, fw_now, 0.0);
        let a = [
            plant.y.yaw_rate,
            plant.y.roll_angle,
            plant.y.roll_rate,
            plant.y.lateral_acceleration,
            plant.y.ltr,
        ];
        let b = [lin.z[1], lin.z[2], lin.z[3], lo.a_y, lo.ltr];
        for i in 0..5 {
            err[i] = err[i].max((a[i] - b[i]).abs());
            peak[i] = peak[i].max(b[i].abs());
        }
    }
    for i in 0..5 {
        println!(
            "small amplitude vs linear: {:10} peak {:.4e}, max error {:.3e} ({:.2} % of peak)",
            names[i],
            peak[i],
            err[i],
            100.0 * err[i] / peak[i]
        );
    }
    for i in 0..5 {
        assert!(err[i] / peak[i] < 0.03, "{}", names[i]);
    }
}

#[test]
fn wheel_speeds_and_steer_limits() {
    // steer command far beyond the limits: actual steer stays within +-steer_max and its rate
    // within +-steer_rate_max.
    let p = quiet();
    let mut prev = 0.0;
    let mut max_rate: f64 = 0.0;
    let mut max_abs: f64 = 0.0;
    run(p, 3.0, 0.01, |pl| {
        pl.u.delta_f = 1.0;
        let d = pl.y.delta_f_actual;
        max_rate = max_rate.max((d - prev).abs() / 0.01);
        max_abs = max_abs.max(d.abs());
        prev = d;
        assert!(pl.x[ix::W0..ix::W0 + 4].iter().all(|w| w.is_finite()));
    });
    println!(
        "steer 57 deg commanded: max |delta| {:.3} deg (limit 30), max rate {:.3} deg/s (limit 30)",
        max_abs / DEG,
        max_rate / DEG
    );
    assert!(max_abs <= p.steer_max * (1.0 + 1e-12));
    assert!(max_rate <= p.steer_rate_max * (1.0 + 1e-9));
}

/// A quick bank change first rolls the body relative to the road towards +theta (the body
/// stays nearly upright in space: absolute roll phi - theta), then it settles at the static
/// lean, which is negative.
#[test]
fn fast_bank_change_rolls_the_body_with_the_road_first() {
    let mut p = quiet();
    p.bank_profile = 1;
    p.bank_t0 = 0.5;
    p.bank_rise = 0.05;
    p.bank_mean = 3.0 * DEG;
    let mut early_max: f64 = 0.0;
    let mut t = 0.0;
    let pl = run(p, 8.0, 0.01, |pl| {
        if t <= 0.6 {
            early_max = early_max.max(pl.y.roll_angle);
        }
        t += 0.01;
    });
    let phi_qs = quasi_static_roll(&p, &pl);
    println!(
        "bank 0 -> 3 deg in 50 ms: early roll {:.3} deg (towards +theta), final {:.3} deg (quasi-static {:.3})",
        early_max / DEG,
        pl.y.roll_angle / DEG,
        phi_qs / DEG
    );
    assert!(early_max > 0.3 * p.bank_mean);
    assert!(pl.y.roll_angle < 0.0 && rel(pl.y.roll_angle, phi_qs) < 0.02);
}

/// The paper's scenarios without control: the figures the report quotes.
#[test]
fn scenario_peaks_uncontrolled() {
    let s1 = {
        let mut p = quiet();
        p.wind_profile = 1;
        p
    };
    let s2 = {
        let mut p = quiet();
        p.wind_profile = 2;
        p.wind_v0 = 165.0 * KMH;
        p.bank_profile = 2;
        p
    };
    let s3 = {
        let mut p = quiet();
        p.wind_profile = 1;
        p.wind_v0 = 36.0 * KMH;
        p.bank_profile = 1;
        p.bank_t0 = 0.0;
        p.bank_mean = 10.0 * DEG;
        p.driver_profile = 1;
        p
    };
    let s2_wind_only = {
        let mut p = s2;
        p.bank_profile = 0;
        p
    };
    let s2_bank_only = {
        let mut p = s2;
        p.wind_profile = 0;
        p
    };
    let s3_driver_only = {
        let mut p = s3;
        p.wind_profile = 0;
        p.bank_profile = 0;
        p
    };
    for (name, p) in [
        ("S1", s1),
        ("S2", s2),
        ("S2 wind only", s2_wind_only),
        ("S2 bank only", s2_bank_only),
        ("S3", s3),
        ("S3 driver only", s3_driver_only),
    ] {
        let (peak, lift, pl) = peak_ltr(p, 15.0);
        println!(
            "{name:15} uncontrolled: peak |LTR| {peak:.3}, wheel lifted {lift:.2} s; at 15 s Y {:.1} m, heading {:.1} deg",
            pl.y.y_pos,
            pl.y.heading / DEG
        );
        if name == "S1" {
            assert!(peak > 1.0);
        }
    }
}
