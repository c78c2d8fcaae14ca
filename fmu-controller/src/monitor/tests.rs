//! Monitor tests on synthetic but physically consistent signals: the controller's own linear
//! single-track roll model ([`crate::linear_model`]) driven by steer, wind and a road bank, its
//! outputs turned into the truck's sensors (absolute gyro p - theta', suspension roll phi,
//! yaw rate, specific force a_y + g (phi - theta)) with the paper's noise on the roll
//! channels.

use super::*;
use crate::c2d::c2d;
use crate::linear_model::{LinearModel, NU, NX};
use crate::vehicle::Vehicle;
use nalgebra::{DMatrix, DVector};

const H: f64 = 0.01;

/// xorshift64* + Box-Muller: deterministic Gaussian numbers without a crate.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545F4914F6CDD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Smooth random bank: a new Gaussian knot every 1/rate s (mean, std), joined by quintic
/// smoothstep (continuous theta, theta', theta''), as the plant's bank_profile 2.
struct Bank {
    knots: Vec<f64>,
    rate: f64,
    ramp: Option<(f64, f64)>,
}
impl Bank {
    fn random(rng: &mut Rng, mean: f64, std: f64, rate: f64, t_end: f64) -> Bank {
        let n = (t_end * rate) as usize + 3;
        let knots = (0..n).map(|_| mean + std * rng.normal()).collect();
        Bank {
            knots,
            rate,
            ramp: None,
        }
    }
    fn none() -> Bank {
        Bank {
            knots: vec![0.0; 2],
            rate: 1.0,
            ramp: None,
        }
    }
    /// 0 -> `to` over `dur` s from t = 0 (S3), quintic.
    fn ramp(to: f64, dur: f64) -> Bank {
        Bank {
            knots: vec![],
            rate: 1.0,
            ramp: Some((to, dur)),
        }
    }
    /// (theta, theta', theta'').
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let q = |s: f64| {
            let s = s.clamp(0.0, 1.0);
            (
                s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
                30.0 * s * s * (1.0 - s) * (1.0 - s),
                60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
            )
        };
        if let Some((to, dur)) = self.ramp {
            let (a, b, c) = q(t / dur);
            return (to * a, to * b / dur, to * c / (dur * dur));
        }
        let x = (t * self.rate).max(0.0);
        let i = (x as usize).min(self.knots.len().saturating_sub(2));
        let (k0, k1) = (self.knots[i], self.knots[i + 1]);
        let (a, b, c) = q(x - i as f64);
        let d = k1 - k0;
        (k0 + d * a, d * b * self.rate, d * c * self.rate * self.rate)
    }
}

/// A scenario: driver steer, wind force and bank as functions of time, at speed vx.
struct Scenario {
    name: &'static str,
    vx: f64,
    steer: Box<dyn Fn(f64) -> f64>,
    wind: Box<dyn Fn(f64) -> f64>,
    bank: Bank,
}

/// The linear truck at one speed, ZOH-discretized with [u (4); w (3)] held over a step.
struct Truck {
    lm: LinearModel,
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
    x: DVector<f64>,
}
impl Truck {
    fn new(vx: f64) -> Truck {
        let lm = LinearModel::new(&Vehicle::default_truck(), vx).unwrap();
        let mut b = DMatrix::zeros(NX, NU + 3);
        b.view_mut((0, 0), (NX, NU)).copy_from(&lm.b);
        b.view_mut((0, NU), (NX, 3)).copy_from(&lm.bw);
        let (ad, bd) = c2d(&lm.a, &b, H);
        Truck {
            lm,
            ad,
            bd,
            x: DVector::zeros(NX),
        }
    }
    /// Sensors (truth) at the current state with inputs u (front steer) and w.
    fn sensors(&self, delta: f64, fw: f64, bank: (f64, f64, f64)) -> [f64; 4] {
        let mut u = DVector::zeros(NU);
        u[0] = delta;
        let w = DVector::from_column_slice(&[fw, bank.0, bank.2]);
        let y = &self.lm.c_meas * &self.x + &self.lm.d_meas * &u + &self.lm.dw_meas * &w;
        // y = [p, phi, r, a_y] relative to the road, kinematic a_y
        [y[0] - bank.1, y[1], y[2], y[3] + G * (y[1] - bank.0)]
    }
    fn advance(&mut self, delta: f64, fw: f64, bank: (f64, f64, f64)) {
        let mut v = DVector::zeros(NU + 3);
        v[0] = delta;
        v[NU] = fw;
        v[NU + 1] = bank.0;
        v[NU + 2] = bank.2;
        self.x = &self.ad * &self.x + &self.bd * v;
    }
}

/// Fault types of the issue's matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    Stuck,
    Zero,
    Bias,
    Noise10,
    Drift,
    Dropout,
    /// All four sensors read exactly 0 from t0 on (not in the matrix: the issue's dead sensors).
    Dead,
}
const FAULTS: [Fault; 6] = [
    Fault::Stuck,
    Fault::Zero,
    Fault::Bias,
    Fault::Noise10,
    Fault::Drift,
    Fault::Dropout,
];

/// Bias of each channel: 2 deg/s, 2 deg, 2 deg/s, 1 m/s^2 (the issue's).
const BIAS: [f64; 4] = [2.0 * DEG, 2.0 * DEG, 2.0 * DEG, 1.0];
/// Drift rate per second: 0.1 deg/s per s, 0.1 deg/s, 0.1 deg/s per s, 0.02 m/s^2 per s.
const DRIFT: [f64; 4] = [0.1 * DEG, 0.1 * DEG, 0.1 * DEG, 0.02];
/// 10x noise std per sample: 10x the paper's 0.059 on the roll channels and on the yaw rate
/// (noise-free by default: 10x the paper's roll-rate noise), 0.5 m/s^2 on the accelerometer
/// (10x a 0.05 m/s^2 sensor).
const NOISE10: [f64; 4] = [0.59 * DEG, 0.59 * DEG, 0.59 * DEG, 0.5];
/// The paper's noise: mean 0.1 deg(/s), std 0.059 deg(/s) per 0.01 s, on roll rate and angle.
const PAPER_MEAN: f64 = 0.1 * DEG;
const PAPER_STD: f64 = 0.059 * DEG;

struct RunResult {
    /// (time, bits, detector) of the first fault event.
    first_fault: Option<(f64, i32, Detector)>,
    events: Vec<(f64, MonitorEvent)>,
    max_cmd_deg: f64,
    gain_min_after: f64,
}

/// Run a scenario for t_end s through the monitor, with an optional fault (channel, type,
/// start) and an optional controller command law cmd(t, gain) (the controller's own steer).
fn run(
    sc: &Scenario,
    t_end: f64,
    fault: Option<(usize, Fault, f64)>,
    seed: u64,
    innovations: bool,
    mut cmd_law: impl FnMut(f64, &[f64; 4]) -> f64,
) -> RunResult {
    let mut truck = Truck::new(sc.vx);
    let mut mon = Monitor::new(MonitorSettings::default());
    let mut rng = Rng(seed.wrapping_mul(2654435761).wrapping_add(12345));
    let n = (t_end / H).round() as usize;
    let mut held = [0.0; 4];
    let mut events = Vec::new();
    let mut first_fault = None;
    let mut cmd_applied = 0.0;
    let mut max_cmd: f64 = 0.0;
    let mut gain_min_after: f64 = 1.0;
    let mut obs = [0.0; 4];
    for k in 0..n {
        let t = k as f64 * H;
        let bank = sc.bank.at(t);
        let fw = (sc.wind)(t);
        let driver = (sc.steer)(t);
        let delta = driver + cmd_applied;
        let truth = truck.sensors(delta, fw, bank);
        let mut y = truth;
        y[0] += PAPER_MEAN + PAPER_STD * rng.normal();
        y[1] += PAPER_MEAN + PAPER_STD * rng.normal();
        if let Some((ch, f, t0)) = fault {
            let on = t >= t0;
            if !on {
                held = y;
            } else {
                match f {
                    Fault::Stuck => y[ch] = held[ch],
                    Fault::Zero => y[ch] = 0.0,
                    Fault::Bias => y[ch] += BIAS[ch],
                    Fault::Noise10 => y[ch] += NOISE10[ch] * rng.normal(),
                    Fault::Drift => y[ch] += DRIFT[ch] * (t - t0),
                    Fault::Dropout => {
                        if t < t0 + 0.5 {
                            y = [0.0; 4];
                        }
                    }
                    Fault::Dead => y = [0.0; 4],
                }
            }
        }
        // a stand-in innovation: the measurement minus a first-order tracker of the
        // measurement (like the observer it absorbs constant offsets; noise and jumps pass)
        let nu: [f64; 4] = std::array::from_fn(|i| y[i] - obs[i]);
        for i in 0..4 {
            obs[i] += 0.3 * (y[i] - obs[i]);
        }
        let _ = truth;
        let input = MonitorInput {
            roll_rate: y[0],
            roll_angle: y[1],
            yaw_rate: y[2],
            lat_acc: y[3],
            vx: sc.vx,
            steer_cmd: [cmd_applied, 0.0],
            driver_steer: driver,
            innovations: if innovations { Some(nu) } else { None },
            expected_yaw_rate: None,
        };
        let out = mon.step(H, &input);
        assert!(out.gain.is_finite() && (0.0..=1.0).contains(&out.gain));
        for e in out.events.iter() {
            events.push((t, *e));
            if let MonitorEvent::Fault { bits, detector, .. } = e {
                if first_fault.is_none() {
                    first_fault = Some((t, *bits, *detector));
                }
            }
        }
        if first_fault.is_some() {
            gain_min_after = gain_min_after.min(out.gain);
        }
        let c = cmd_law(t, &y);
        cmd_applied = out.gain * c;
        max_cmd = max_cmd.max(cmd_applied.abs());
        truck.advance(delta, fw, bank);
    }
    RunResult {
        first_fault,
        events,
        max_cmd_deg: max_cmd / DEG,
        gain_min_after,
    }
}

fn no_cmd(_: f64, _: &[f64; 4]) -> f64 {
    0.0
}

const V55: f64 = 55.0 / 3.6;

/// The healthy scenarios: steady cornering to 6 m/s^2, an S1-like crosswind step, S2-like
/// sine wind on a random 2 Hz bank, an S3-like 10 deg bank ramp with a lane change and a
/// steer pulse, a slalom.
fn scenarios(seed: u64) -> Vec<Scenario> {
    let mut rng = Rng(seed + 99);
    vec![
        Scenario {
            name: "steady cornering",
            vx: V55,
            steer: Box::new(|t| 5.5 * DEG * (t / 3.0).min(1.0)),
            wind: Box::new(|_| 0.0),
            bank: Bank::none(),
        },
        Scenario {
            name: "crosswind step",
            vx: V55,
            steer: Box::new(|_| 0.0),
            wind: Box::new(|t| if t >= 2.0 { 30e3 } else { 0.0 }),
            bank: Bank::none(),
        },
        Scenario {
            name: "sine wind, random bank",
            vx: V55,
            steer: Box::new(|t| 0.5 * DEG * (0.1 * t).sin()),
            wind: Box::new(|t| {
                if t >= 2.0 {
                    20e3 + 8e3 * (2.0 * std::f64::consts::PI * 0.25 * (t - 2.0)).sin()
                } else {
                    0.0
                }
            }),
            bank: Bank::random(&mut rng, 2.0 * DEG, 2f64.sqrt() * DEG, 2.0, 400.0),
        },
        Scenario {
            name: "bank ramp 10 deg + lane change",
            vx: 10.0,
            steer: Box::new(|t| {
                let lc = if (3.0..8.0).contains(&t) {
                    2.0 * DEG * (2.0 * std::f64::consts::PI * (t - 3.0) / 5.0).sin()
                } else {
                    0.0
                };
                let pulse = if (2.0..2.5).contains(&t) {
                    8.0 * DEG * (std::f64::consts::PI * (t - 2.0) / 0.5).sin()
                } else {
                    0.0
                };
                lc + pulse
            }),
            wind: Box::new(|t| if t >= 0.0 { 2e3 } else { 0.0 }),
            bank: Bank::ramp(10.0 * DEG, 1.0),
        },
        Scenario {
            name: "slalom",
            vx: 20.0,
            steer: Box::new(|t| 2.5 * DEG * (2.0 * std::f64::consts::PI * 0.5 * t).sin()),
            wind: Box::new(|_| 0.0),
            bank: Bank::none(),
        },
    ]
}

/// The excited scenario the fault matrix runs in (besides steady cornering): sine wind, a
/// slow weave and a random bank.
fn moving(seed: u64) -> Scenario {
    let mut s = scenarios(seed).swap_remove(2);
    s.steer = Box::new(|t| 1.5 * DEG * (2.0 * std::f64::consts::PI * 0.2 * t).sin());
    s.name = "wind+weave+bank";
    s
}

#[test]
fn monitor_no_false_alarm_on_healthy_signals() {
    let mut worst = [0.0f64; 6];
    for seed in 0..6u64 {
        for sc in scenarios(seed) {
            // seed 0's random-bank run is the 1 h soak
            let t_end = match (sc.name.contains("random"), seed) {
                (true, 0) => 3600.0,
                (true, _) => 300.0,
                _ => 30.0,
            };
            let r = run(&sc, t_end, None, seed, true, no_cmd);
            eprintln!(
                "healthy {:32} seed {seed}: {} events, first fault {:?}",
                sc.name,
                r.events.len(),
                r.first_fault
            );
            assert!(
                r.first_fault.is_none(),
                "false alarm in {} (seed {seed}): {:?}",
                sc.name,
                r.events
            );
            worst[0] = worst[0].max(sc.vx);
        }
    }
}

/// The residuals' healthy peaks against their thresholds (printed: the margins).
#[test]
fn monitor_healthy_residual_margins() {
    let s = MonitorSettings::default();
    eprintln!(
        "{:34} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}",
        "scenario", "yawlat", "roll", "nz p", "nz phi", "nz r", "nz a"
    );
    for sc in scenarios(1) {
        let mut truck = Truck::new(sc.vx);
        let mut mon = Monitor::new(s);
        let mut rng = Rng(7);
        let mut peak = [0.0f64; 6];
        for k in 0..(60.0 / H) as usize {
            let t = k as f64 * H;
            let bank = sc.bank.at(t);
            let (fw, d) = ((sc.wind)(t), (sc.steer)(t));
            let mut y = truck.sensors(d, fw, bank);
            y[0] += PAPER_MEAN + PAPER_STD * rng.normal();
            y[1] += PAPER_MEAN + PAPER_STD * rng.normal();
            let out = mon.step(
                H,
                &MonitorInput {
                    roll_rate: y[0],
                    roll_angle: y[1],
                    yaw_rate: y[2],
                    lat_acc: y[3],
                    vx: sc.vx,
                    driver_steer: d,
                    ..Default::default()
                },
            );
            assert_eq!(out.sensor_fault, 0, "{}", sc.name);
            let g = mon.diagnostics();
            peak[0] = peak[0].max(g.yaw_lat_residual.abs() / s.yaw_lat_threshold);
            peak[1] = peak[1].max(g.roll_residual.abs() / s.roll_threshold);
            for i in 0..4 {
                peak[2 + i] = peak[2 + i].max(g.noise_std[i] / s.noise_std_max[i]);
            }
            truck.advance(d, fw, bank);
        }
        eprintln!(
            "{:34} {:>9.3} {:>9.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}   (peak / threshold)",
            sc.name, peak[0], peak[1], peak[2], peak[3], peak[4], peak[5]
        );
        assert!(peak.iter().all(|p| *p < 0.8), "{}: {peak:?}", sc.name);
    }
}

/// The fault matrix: each sensor x each fault type x two scenarios; detection latencies
/// printed as a table. Asserted: every fault the redundancy can see is found within its bound;
/// the rest is printed as "not detected" (see the module doc).
#[test]
fn monitor_fault_matrix_latency_table() {
    let t0 = 10.0;
    let t_end = 70.0;
    let mut rows = Vec::new();
    for (sname, sc) in [
        ("cornering", scenarios(3).swap_remove(0)),
        ("moving", moving(3)),
    ] {
        for f in FAULTS {
            let chans: Vec<usize> = if f == Fault::Dropout {
                vec![0]
            } else {
                (0..4).collect()
            };
            for ch in chans {
                let r = run(&sc, t_end, Some((ch, f, t0)), 5, false, no_cmd);
                let lat = r.first_fault.map(|(t, b, d)| (t - t0, b, d));
                // events once per transition: a bit is reported again only after a recovery
                let mut latched = 0;
                for (_, e) in &r.events {
                    match e {
                        MonitorEvent::Fault { bits, .. } => {
                            assert_eq!(latched & bits, 0, "{sname} {f:?} {ch}: {:?}", r.events);
                            latched |= bits;
                        }
                        MonitorEvent::Recovered { .. } => latched = 0,
                        _ => {}
                    }
                }
                rows.push((sname, f, ch, lat, r.gain_min_after));
            }
        }
    }
    eprintln!("\nDetection latency (fault at t = 10 s, run to 70 s, paper noise, 55 km/h):");
    eprintln!("| scenario | fault | sensor | latency [s] | bits | detector | gain after |");
    eprintln!("|---|---|---|---|---|---|---|");
    for (sname, f, ch, lat, g) in &rows {
        let sensor = if *f == Fault::Dropout {
            "all"
        } else {
            CHANNEL_NAMES[*ch]
        };
        match lat {
            Some((l, b, d)) => {
                eprintln!("| {sname} | {f:?} | {sensor} | {l:.2} | {b:#04x} | {d:?} | {g:.2} |")
            }
            None => eprintln!("| {sname} | {f:?} | {sensor} | not detected | - | - | - |"),
        }
    }
    // what must be found, and how fast
    for (sname, f, ch, lat, _) in &rows {
        let must: Option<f64> = match (f, ch) {
            // a noise-free channel stuck while nothing moves (steady cornering) is not seen
            (Fault::Stuck, &YAW_RATE) | (Fault::Stuck, &LAT_ACC) if *sname == "cornering" => None,
            (Fault::Stuck, _) | (Fault::Zero, _) => Some(1.2),
            (Fault::Noise10, _) => Some(1.5),
            (Fault::Dropout, _) => Some(0.7),
            (Fault::Bias, &ROLL_RATE) => Some(20.0),
            _ => None,
        };
        if let Some(bound) = must {
            let l = lat.map(|x| x.0);
            assert!(
                l.is_some_and(|l| l >= 0.0 && l <= bound),
                "{sname} {f:?} on {}: latency {l:?} (bound {bound} s)",
                CHANNEL_NAMES[*ch]
            );
        }
        if let Some((l, _, _)) = lat {
            assert!(*l >= 0.0, "{sname} {f:?} {ch}: alarm before the fault");
        }
    }
}

/// Dead sensors (all exactly zero, from the start, at speed) while a controller winds its
/// command up: the response test stops it under 1 deg at 5-10 deg/s (the MPC's windup on
/// dead sensors in issue 11: 20 deg in 2-4 s), near 2 deg at the 30 deg/s rate limit. Below
/// v_on (0-6 m/s) the gain is 0 anyway. Also: a sensor that dies mid-run (a healthy one
/// before) with the same windup.
#[test]
fn monitor_no_response_bounds_the_authority() {
    for (vx, rate, bound) in [
        (8.5, 10.0, 1.0),
        (15.0, 10.0, 1.0),
        (25.0, 10.0, 1.0),
        (30.0, 10.0, 1.0),
        (15.0, 5.0, 1.0),
        (15.0, 30.0, 2.5),
    ] {
        let mut mon = Monitor::new(MonitorSettings::default());
        let mut cmd_applied: f64 = 0.0;
        let mut max_cmd: f64 = 0.0;
        let mut fault = None;
        let mut all_bits = 0;
        for k in 0..1000 {
            let t = k as f64 * H;
            let out = mon.step(
                H,
                &MonitorInput {
                    vx,
                    steer_cmd: [cmd_applied, 0.0],
                    ..Default::default()
                },
            );
            for e in out.events.iter() {
                if let MonitorEvent::Fault { bits, .. } = e {
                    fault.get_or_insert((t, *bits));
                    all_bits |= bits;
                }
            }
            // a controller winding up to the 20 deg limit at `rate`
            let want = (rate * DEG * t).min(20.0 * DEG);
            cmd_applied = out.gain * want;
            max_cmd = max_cmd.max(cmd_applied.abs());
        }
        eprintln!(
            "dead sensors at {vx} m/s, command windup {rate} deg/s: fault {fault:?}, largest command {:.2} deg",
            max_cmd / DEG
        );
        // the response test fires (the stuck test too: the sensors are flat while the steer moves)
        assert!(
            fault.is_some() && all_bits & NO_RESPONSE_BIT != 0,
            "{all_bits:#x}"
        );
        assert!(max_cmd < bound * DEG, "{}", max_cmd / DEG);
    }
    // sensors that die while the truck moves, and a controller that then winds up at
    // 10 deg/s: the zero test stops it at once
    let r = run(
        &moving(2),
        20.0,
        Some((0, Fault::Dead, 10.0)),
        2,
        false,
        |t, _| {
            if t >= 10.0 {
                (10.0 * DEG * (t - 10.0)).min(20.0 * DEG)
            } else {
                0.0
            }
        },
    );
    eprintln!(
        "sensors die at 10 s, windup 10 deg/s: first fault {:?}, largest command {:.2} deg",
        r.first_fault, r.max_cmd_deg
    );
    assert!(r.first_fault.is_some_and(|(t, _, _)| t < 10.1));
    assert!(r.max_cmd_deg < 1.0);
    // standstill, the driver turns the wheel 30 deg with noise-free sensors all at 0: no
    // alarm (the truck does not move)
    let mut mon = Monitor::new(MonitorSettings::default());
    for k in 0..1000 {
        let o = mon.step(
            H,
            &MonitorInput {
                vx: 0.0,
                driver_steer: 30.0 * DEG * (k as f64 * H * 0.5).sin(),
                ..Default::default()
            },
        );
        assert!(o.events.is_empty() && o.sensor_fault == 0, "{k}: {o:?}");
    }
    // below v_on: nothing at all
    for vx in [0.0, 3.0, 7.9] {
        let mut mon = Monitor::new(MonitorSettings::default());
        for k in 0..1000 {
            let want = (10.0 * DEG * k as f64 * H).min(20.0 * DEG);
            let o = mon.step(
                H,
                &MonitorInput {
                    vx,
                    steer_cmd: [0.0, 0.0],
                    ..Default::default()
                },
            );
            assert_eq!(o.gain * want, 0.0);
        }
    }
    // a truck that responds: no alarm with the same command law
    let sc = Scenario {
        name: "responding",
        vx: V55,
        steer: Box::new(|_| 0.0),
        wind: Box::new(|_| 0.0),
        bank: Bank::none(),
    };
    let r = run(&sc, 20.0, None, 1, false, |t, _| {
        4.0 * DEG * (2.0 * std::f64::consts::PI * 0.3 * t).sin()
    });
    assert!(r.first_fault.is_none(), "{:?}", r.events);
    assert!(r.max_cmd_deg > 3.9);
}

fn input(vx: f64) -> MonitorInput {
    MonitorInput {
        vx,
        roll_rate: 0.001,
        roll_angle: 0.001,
        ..Default::default()
    }
}

/// Activation: on at v_on, off below v_off (hysteresis), the gain fades linearly over
/// fade_time, the observer restart is asked for once with the command at zero, and the gain
/// waits restart_settle_time before fading in. Speeds change at 5 m/s^2 (0.05 m/s a step).
#[test]
fn monitor_speed_activation_hysteresis_and_fade() {
    let s = MonitorSettings::default();
    let mut m = Monitor::new(s);
    let mut outs: Vec<(f64, MonitorOutput)> = vec![];
    let mut vx = 3.0;
    let mut go = |m: &mut Monitor, to: f64, hold: usize, outs: &mut Vec<(f64, MonitorOutput)>| {
        while vx != to {
            let d: f64 = to - vx;
            vx = if d.abs() <= 0.05 {
                to
            } else {
                vx + 0.05 * d.signum()
            };
            outs.push((vx, m.step(H, &input(vx))));
        }
        for _ in 0..hold {
            outs.push((vx, m.step(H, &input(vx))));
        }
    };
    go(&mut m, 3.0, 1, &mut outs);
    go(&mut m, 7.95, 10, &mut outs);
    assert!(outs
        .iter()
        .all(|(_, o)| !o.active && o.gain == 0.0 && o.events.is_empty()));
    let k_on = outs.len();
    go(&mut m, 8.0, 0, &mut outs);
    go(&mut m, 7.0, 100, &mut outs); // hysteresis: stays on at 7 m/s
    let (v, o) = outs[k_on];
    assert!(
        v == 8.0 && o.active && o.restart_observer && o.gain == 0.0,
        "{o:?}"
    );
    assert!(matches!(
        o.events.iter().next(),
        Some(MonitorEvent::Activated { .. })
    ));
    let after = &outs[k_on + 1..];
    assert!(after
        .iter()
        .all(|(_, o)| o.active && !o.restart_observer && o.events.is_empty()));
    let gains: Vec<f64> = outs[k_on..].iter().map(|(_, o)| o.gain).collect();
    let first_up = gains.iter().position(|g| *g > 0.0).unwrap();
    let full = gains.iter().position(|g| *g >= 1.0).unwrap();
    eprintln!("gain > 0 after {first_up} steps, 1 after {full}");
    assert!((29..=31).contains(&first_up), "{first_up}");
    let fade = (full - first_up + 1) as f64 * H;
    assert!((0.49..=0.51).contains(&fade), "{fade}");
    // linear fade
    let d1 = gains[first_up + 10] - gains[first_up + 9];
    assert!((d1 - H / s.fade_time).abs() < 1e-12);
    // below v_off: off at the first sample under 6 m/s, one event, fades out over 0.5 s
    let k_down = outs.len();
    go(&mut m, 5.0, 60, &mut outs);
    let down = &outs[k_down..];
    let k_off = down.iter().position(|(_, o)| !o.active).unwrap();
    assert!(down[k_off].0 < 6.0 && down[k_off - 1].0 >= 6.0);
    let n_ev: usize = down.iter().map(|(_, o)| o.events.len()).sum();
    assert_eq!(n_ev, 1);
    assert!(matches!(
        down[k_off].1.events.iter().next(),
        Some(MonitorEvent::Deactivated { .. })
    ));
    let k_zero = down.iter().position(|(_, o)| o.gain == 0.0).unwrap();
    assert!(
        (49..=51).contains(&(k_zero - k_off + 1)),
        "{}",
        k_zero - k_off
    );
    // a start at speed: full gain at once, no restart (start_active)
    let mut m = Monitor::new(s);
    let o = m.step(H, &input(V55));
    assert!(o.active && o.gain == 1.0 && !o.restart_observer);
}

/// Recovery: a fault fades the gain to 0; it stays there while the sensor is bad and for
/// recovery_time after; then one Recovered event, a restart, the fade in; events exactly once.
#[test]
fn monitor_recovery_after_plausible_time_and_events_once() {
    let s = MonitorSettings::default();
    let mut m = Monitor::new(s);
    let mut rng = Rng(3);
    let mut log: Vec<(usize, MonitorEvent)> = vec![];
    let mut restart_at = vec![];
    let mut gain = vec![];
    let mut faults = vec![];
    for k in 0..1500 {
        let t = k as f64 * H;
        let mut inp = MonitorInput {
            vx: V55,
            roll_rate: PAPER_MEAN + PAPER_STD * rng.normal(),
            roll_angle: PAPER_MEAN + PAPER_STD * rng.normal(),
            ..Default::default()
        };
        // the speed signal reads 100 m/s between 2 and 4 s (out of range)
        if (2.0..4.0).contains(&t) {
            inp.vx = 100.0;
        }
        let o = m.step(H, &inp);
        for e in o.events.iter() {
            log.push((k, *e));
        }
        if o.restart_observer {
            restart_at.push(k);
        }
        gain.push(o.gain);
        faults.push(o.sensor_fault);
    }
    for (k, e) in &log {
        eprintln!("{:.2} s: {e}", *k as f64 * H);
    }
    let kinds: Vec<&str> = log
        .iter()
        .map(|(_, e)| match e {
            MonitorEvent::Activated { .. } => "on",
            MonitorEvent::Fault { .. } => "fault",
            MonitorEvent::Recovered { .. } => "recovered",
            _ => "other",
        })
        .collect();
    // the jump into range and back out of it are rate + range hits of the same bit: one event
    assert_eq!(kinds, ["on", "fault", "recovered"], "{log:?}");
    assert!(log[0].1.to_string().contains("controller active"));
    assert!(log[1].1.to_string().contains("vx"), "{}", log[1].1);
    let k_fault = log[1].0;
    let k_rec = log[2].0;
    assert_eq!(k_fault, 200);
    // bad until 4 s, plausible from 4.0 s (the jump back is a rate hit at 4.0 s): 2 s more
    let t_rec = k_rec as f64 * H;
    assert!((5.99..=6.03).contains(&t_rec), "{t_rec}");
    assert!(faults[k_fault..k_rec].iter().all(|b| *b == 1 << SPEED));
    assert_eq!(faults[k_rec], 0);
    // gain: 1 -> 0 within 0.5 s of the fault, 0 until the restart, then settle + fade
    assert!(gain[k_fault + 50] == 0.0);
    assert!(gain[k_fault..k_rec].iter().all(|g| *g <= gain[k_fault]));
    assert_eq!(restart_at, vec![k_rec]);
    assert!(gain[k_rec + 29] == 0.0 && gain[k_rec + 31] > 0.0);
    assert!(gain[k_rec + 82] >= 1.0);
}

/// A fault that keeps coming back trips the monitor after max_faults: no more fade-ins until
/// the truck has been slow.
#[test]
fn monitor_trips_after_repeated_faults() {
    let mut m = Monitor::new(MonitorSettings::default());
    let mut trips = 0;
    let mut recovered = 0;
    for k in 0..4000 {
        let t = k as f64 * H;
        // a 0.1 s out-of-range glitch of the speed signal every 3 s
        let glitch = (t % 3.0) < 0.1 && t > 1.0;
        let inp = MonitorInput {
            vx: if glitch { 100.0 } else { V55 },
            roll_rate: 0.001,
            roll_angle: 0.001,
            ..Default::default()
        };
        let o = m.step(H, &inp);
        for e in o.events.iter() {
            match e {
                MonitorEvent::Tripped { .. } => trips += 1,
                MonitorEvent::Recovered { .. } => recovered += 1,
                _ => {}
            }
        }
        if trips > 0 {
            assert_eq!(o.gain.max(0.0), o.gain);
        }
    }
    assert_eq!(trips, 1);
    assert_eq!(recovered, 2, "two recoveries before the third fault trips");
    assert_eq!(m.gain(), 0.0);
    // slow, then fast again: re-armed
    for _ in 0..10 {
        m.step(H, &input(3.0));
    }
    let mut g = 0.0;
    for _ in 0..400 {
        g = m.step(H, &input(V55)).gain;
    }
    assert_eq!(g, 1.0);
}

#[test]
fn monitor_serde_round_trip_and_clone_replay() {
    let mut m = Monitor::new(MonitorSettings::default());
    let mut rng = Rng(11);
    let inp = |k: usize, rng: &mut Rng| MonitorInput {
        vx: V55,
        roll_rate: PAPER_MEAN + PAPER_STD * rng.normal() + if k > 300 { 1.0 } else { 0.0 },
        roll_angle: PAPER_MEAN + PAPER_STD * rng.normal(),
        yaw_rate: 0.01 * (k as f64 * 0.01).sin(),
        lat_acc: 0.15 * (k as f64 * 0.01).sin(),
        innovations: Some([0.001; 4]),
        ..Default::default()
    };
    for k in 0..250 {
        let i = inp(k, &mut rng);
        m.step(H, &i);
    }
    let bytes = postcard::to_allocvec(&m).unwrap();
    let mut back: Monitor = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(back, m);
    let mut cl = m.clone();
    for k in 250..600 {
        let i = inp(k, &mut rng);
        let a = m.step(H, &i);
        let b = back.step(H, &i);
        let c = cl.step(H, &i);
        assert_eq!(a, b);
        assert_eq!(a, c);
    }
    assert_ne!(
        m.last_output().sensor_fault,
        0,
        "the 1 rad/s step is a fault"
    );
    eprintln!("monitor state: {} bytes (postcard)", bytes.len());
    let s = MonitorSettings::default();
    let sb = postcard::to_allocvec(&s).unwrap();
    assert_eq!(postcard::from_bytes::<MonitorSettings>(&sb).unwrap(), s);
}

/// Never NaN, never a panic, gain in [0, 1] with extreme inputs and steps.
#[test]
fn monitor_never_nan_with_extreme_inputs() {
    let vals = [
        0.0,
        1e6,
        -1e6,
        1e300,
        -1e300,
        f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
        8.0,
        3.0,
    ];
    let hs = [0.01, 1e-9, 1e6, 0.0, -1.0, f64::NAN, 0.05, 1e300];
    let mut m = Monitor::new(MonitorSettings::default());
    let mut k = 0usize;
    for _ in 0..3 {
        for &a in &vals {
            for &b in &vals {
                for &h in &hs {
                    k += 1;
                    let inp = MonitorInput {
                        roll_rate: a,
                        roll_angle: b,
                        yaw_rate: a,
                        lat_acc: b,
                        vx: if k.is_multiple_of(3) { a } else { b },
                        steer_cmd: [a, b],
                        driver_steer: b,
                        innovations: if k.is_multiple_of(2) {
                            Some([a, b, a, b])
                        } else {
                            None
                        },
                        expected_yaw_rate: if k.is_multiple_of(5) { Some(a) } else { None },
                    };
                    let o = m.step(h, &inp);
                    assert!(o.gain.is_finite() && (0.0..=1.0).contains(&o.gain));
                    let d = m.diagnostics();
                    let all = [
                        d.yaw_lat_residual,
                        d.roll_residual,
                        d.cmd_spread,
                        d.expected_yaw_spread,
                        d.yaw_spread,
                    ];
                    assert!(all.iter().all(|v| v.is_finite()), "{d:?}");
                    assert!(d
                        .noise_std
                        .iter()
                        .chain(&d.innovation)
                        .chain(&d.spread)
                        .all(|v| v.is_finite()));
                    for e in o.events.iter() {
                        let _ = e.to_string();
                    }
                }
            }
        }
    }
    // and it still serializes
    let b = postcard::to_allocvec(&m).unwrap();
    let _: Monitor = postcard::from_bytes(&b).unwrap();
}

#[test]
fn monitor_settings_validate() {
    let s = MonitorSettings::default();
    assert_eq!(s.validate(), Ok(()));
    let mut b = s;
    b.v_off = 9.0;
    assert!(b.validate().unwrap_err().contains("v_off"));
    let mut b = s;
    b.stuck_band[2] = f64::NAN;
    assert!(b.validate().is_err());
    let mut b = s;
    b.roll_tau = 0.0;
    assert!(b.validate().is_err());
    // the built-in yaw gain: v / (L (1 + K v^2)) = 3.76 1/s at 55 km/h
    let g = s.yaw_gain(V55);
    assert!((g - V55 / (3.49 * (1.0 + 6.3e-4 * V55 * V55))).abs() < 1e-12);
    assert!(s.yaw_gain(1e300).is_finite());
}

/// Innovations: a large RMS innovation on one sensor fires that sensor's bit after the
/// persistence; they are ignored for restart_settle_time after an observer restart (the
/// restarted observer's own transient is no fault).
#[test]
fn monitor_innovations_per_sensor_and_holdoff_after_restart() {
    let s = MonitorSettings::default();
    let mut rng = Rng(5);
    let base = |rng: &mut Rng, vx: f64| MonitorInput {
        vx,
        roll_rate: PAPER_MEAN + PAPER_STD * rng.normal(),
        roll_angle: PAPER_MEAN + PAPER_STD * rng.normal(),
        ..Default::default()
    };
    for ch in 0..4 {
        let mut m = Monitor::new(s);
        let mut fired = None;
        for k in 0..300usize {
            let mut inp = base(&mut rng, V55);
            let mut nu = [0.0; 4];
            if k >= 100 {
                // 3x the alarm scale, alternating sign (no bias for the other detectors)
                nu[ch] = 3.0 * s.innov_scale[ch] * if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            }
            inp.innovations = Some(nu);
            for e in m.step(H, &inp).events.iter() {
                if let MonitorEvent::Fault { bits, detector, .. } = e {
                    fired.get_or_insert((k, *bits, *detector));
                }
            }
        }
        let (k, bits, det) = fired.unwrap();
        eprintln!(
            "innovation on {}: fault after {:.2} s",
            CHANNEL_NAMES[ch],
            (k - 100) as f64 * H
        );
        assert_eq!((bits, det), (1 << ch, Detector::Innovation));
        assert!((k - 100) as f64 * H <= 0.5);
    }
    // hold-off: the same innovations right after an activation with restart are ignored
    let mut m = Monitor::new(s);
    let mut vx = 5.0;
    let mut restart_k = None;
    for k in 0..400 {
        vx = (vx + 0.05f64).min(V55);
        let mut inp = base(&mut rng, vx);
        let big = restart_k.is_some_and(|r| k < r + 25);
        inp.innovations = Some(if big {
            [3.0 * s.innov_scale[0], 0.0, 0.0, 0.0]
        } else {
            [0.0; 4]
        });
        let o = m.step(H, &inp);
        if o.restart_observer {
            restart_k = Some(k);
        }
        assert_eq!(o.sensor_fault, 0, "step {k}");
    }
    assert!(restart_k.is_some());
}
