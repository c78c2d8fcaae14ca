//! The body-fixed sensors against analytic results: the accelerometer's specific force on a
//! bank (standing and cornering), the roll gyro under a bank ramp. Run with
//! `cargo test -p fmu-plant --release --test sensors -- --nocapture` to see the figures.

mod common;

use common::*;
use fmu_plant::params::{Params, DEG, G};
use nalgebra::{Rotation3, Vector3};

/// Static lean on a bank from the exact roll balance with a_y = 0, p = p' = 0 and no
/// wind: m_s g h sin(phi - theta) = k_phi phi (Newton's method from phi = 0).
fn static_lean(p: &Params, theta: f64) -> f64 {
    let mgh = p.m_s * G * p.h;
    let mut phi = 0.0;
    for _ in 0..50 {
        let f = mgh * (phi - theta).sin() - p.k_phi() * phi;
        let df = mgh * (phi - theta).cos() - p.k_phi();
        phi -= f / df;
    }
    phi
}

/// Specific force along the body's lateral axis, computed in the level frame by rotations
/// (an independent path from the plant's closed form): the road frame is the level frame
/// rolled by -theta about x, the body the road frame rolled by phi; the roll-axis point
/// accelerates by a_y along the road's y axis; f = a - g_vec with g_vec = (0, 0, -g).
fn specific_force_by_rotation(a_y: f64, phi: f64, theta: f64) -> f64 {
    let road = Rotation3::from_axis_angle(&Vector3::x_axis(), -theta);
    let body = road * Rotation3::from_axis_angle(&Vector3::x_axis(), phi);
    let a = road * Vector3::new(0.0, a_y, 0.0);
    let f = a - Vector3::new(0.0, 0.0, -G);
    f.dot(&(body * Vector3::y()))
}

#[test]
fn accelerometer_on_a_standing_truck_reads_g_sin_of_the_absolute_lean() {
    // 1 m/s straight (the lowest vx0), so a_y is negligible: the truck stands on the bank.
    // Rigid tyres for the closed-form lean; the compliant truck's reading is checked below.
    let mut p = quiet();
    p.vx0 = 1.0;
    p.tyre_roll_compliance = false;
    let th = 4.0 * DEG;
    let pl = run(p, 15.0, 0.01, |pl| pl.u.road_bank = th);
    let y = &pl.y;
    let phi_st = static_lean(&p, th);
    let f_an = G * (phi_st - th).sin();
    println!(
        "standing on a 4 deg bank: a_y {:.2e} m/s2, lean {:.4} deg (static {:.4}), \
         f_y {:.5} m/s2 vs g sin(phi - theta) {:.5} ({:.3} %), kinematic a_y reads {:.2e}",
        y.lateral_acceleration,
        y.roll_angle / DEG,
        phi_st / DEG,
        y.lateral_acceleration_meas,
        f_an,
        100.0 * ((y.lateral_acceleration_meas - f_an) / f_an).abs(),
        y.lateral_acceleration_kin_meas
    );
    assert!(y.lateral_acceleration.abs() < 1e-3);
    assert!(((y.roll_angle - phi_st) / phi_st).abs() < 1e-3);
    assert!(((y.lateral_acceleration_meas - f_an) / f_an).abs() < 1e-3);
    // the body leans downhill in space: the accelerometer reads towards -y
    assert!(y.lateral_acceleration_meas < -0.9 * G * th.sin());
    assert!((y.roll_angle_abs - (y.roll_angle - th)).abs() < 1e-15);
    // compliant tyres: the body leans further (the axles roll on their tyres too), and the
    // accelerometer still reads g sin(phi - theta) of the body's lean
    p.tyre_roll_compliance = true;
    let pl = run(p, 15.0, 0.01, |pl| pl.u.road_bank = th);
    let y = &pl.y;
    let f_an = G * (y.roll_angle - th).sin();
    println!(
        "  compliant tyres: lean {:.4} deg (axles {:.4} / {:.4} deg on their tyres), f_y {:.5} vs \
         g sin(phi - theta) {:.5}",
        y.roll_angle / DEG,
        y.axle_roll_front / DEG,
        y.axle_roll_rear / DEG,
        y.lateral_acceleration_meas,
        f_an
    );
    assert!(y.roll_angle < phi_st);
    assert!(((y.lateral_acceleration_meas - f_an) / f_an).abs() < 1e-3);
}

#[test]
fn accelerometer_in_steady_cornering_on_a_bank() {
    let p = quiet();
    let th = 4.0 * DEG;
    let pl = run(p, 12.0, 0.01, |pl| {
        pl.u.road_bank = th;
        pl.u.delta_f = 2.0 * DEG;
    });
    let y = &pl.y;
    let f_rot = specific_force_by_rotation(y.lateral_acceleration, y.roll_angle, th);
    let f_small = y.lateral_acceleration + G * (y.roll_angle - th);
    println!(
        "cornering 2 deg on a 4 deg bank: a_y {:.4} m/s2, phi {:.3} deg; f_y {:.5} vs rotation \
         {:.5} (diff {:.1e}), small-angle a_y + g(phi - theta) {:.5} ({:.3} %)",
        y.lateral_acceleration,
        y.roll_angle / DEG,
        y.lateral_acceleration_meas,
        f_rot,
        (y.lateral_acceleration_meas - f_rot).abs(),
        f_small,
        100.0 * ((y.lateral_acceleration_meas - f_small) / f_small).abs()
    );
    assert!((y.lateral_acceleration_meas - f_rot).abs() < 1e-12);
    assert!(((y.lateral_acceleration_meas - f_small) / f_small).abs() < 0.01);
    // the yaw gyro reads the yaw rate projected on the rolled body's z axis
    assert!((y.yaw_rate_meas - y.yaw_rate * y.roll_angle.cos()).abs() < 1e-15);
    assert!(y.yaw_rate_meas < y.yaw_rate);
}

#[test]
fn roll_gyro_reads_the_absolute_roll_rate_under_a_bank_ramp() {
    // quintic bank step 0 -> 3 deg over 0.5 s from t = 0.5 s: theta' known in closed form.
    // With the axle delay the bank rate under the body is (l_r theta'(t) + l_f theta'(t_r))/L,
    // t_r = t - L / v_x (road.rs); without it theta'(t).
    let mut p = quiet();
    p.bank_profile = 1;
    p.bank_t0 = 0.5;
    p.bank_rise = 0.5;
    p.bank_mean = 3.0 * DEG;
    let theta_dot = |t: f64| {
        let u = ((t - p.bank_t0) / p.bank_rise).clamp(0.0, 1.0);
        p.bank_mean * 30.0 * u * u * (1.0 - u) * (1.0 - u) / p.bank_rise
    };
    let l = p.wheelbase();
    let body_rate = |t: f64, v: f64| (p.l_r * theta_dot(t) + p.l_f * theta_dot(t - l / v)) / l;
    let mut q = p;
    q.road_axle_delay = false;
    let mut err_q = 0.0f64;
    let mut tq = 0.0;
    run(q, 3.0, 0.01, |pl| {
        err_q = err_q.max((pl.y.roll_rate_meas - (pl.y.roll_rate - theta_dot(tq))).abs());
        tq += 0.01;
    });
    let (mut err, mut peak_th, mut peak_meas, mut peak_rel) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut t = 0.0;
    run(p, 3.0, 0.01, |pl| {
        let y = &pl.y;
        let th_dot_c = body_rate(t, y.longitudinal_velocity);
        err = err.max((y.roll_rate_meas - (y.roll_rate - th_dot_c)).abs());
        peak_th = peak_th.max(theta_dot(t).abs());
        peak_meas = peak_meas.max(y.roll_rate_meas.abs());
        peak_rel = peak_rel.max(y.roll_rate.abs());
        t += 0.01;
    });
    println!(
        "bank ramp 3 deg in 0.5 s: peak theta' {:.3} deg/s; roll gyro p - theta' peak {:.3} deg/s, \
         road-relative p peak {:.3} deg/s; max |gyro - (p - theta'_analytic)| {:.1e} rad/s \
         ({:.1e} without the axle delay)",
        peak_th / DEG,
        peak_meas / DEG,
        peak_rel / DEG,
        err,
        err_q
    );
    assert!(err < 1e-12 && err_q < 1e-12);
    assert!(peak_th > 5.0 * DEG);
}
