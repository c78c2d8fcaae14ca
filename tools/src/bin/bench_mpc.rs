//! Timing of the MPC QP (Clarabel) at the AFS size (1 input, Hp 20, Hc 9, outputs [LTR, phi], soft LTR)
//! and the ARS+DBC sizes (3 inputs `[delta_r, T_bl, T_br]`, and 2 inputs `[delta_r, T_diff]` as the
//! controller uses them; outputs [Y, LTR], soft LTR; AFS and the 2-input form also with one slack per
//! horizon point, the controller's default `mpc_slack_per_point`), along a closed loop of the fixture
//! prediction model itself with changing disturbances, for several Clarabel settings.
//!
//! Every variant solves the same QP at every step (the loop applies the tuned variant's input), so their
//! times, iterations and first moves compare like for like. Run it with
//! `cargo run --release -p rollover-tools --bin bench_mpc [steps]`.

use std::time::Instant;

use fmu_controller::mpc::{Mpc, MpcInput, MpcSettings, PredictionModel, SolveStatus, SolverTuning};
use nalgebra::DVector;
use rollover_tools::fixture::{
    afs_model, afs_settings, ars_dbc_model, ars_dbc_settings, step, TruckParams,
};

/// Small deterministic PRNG (xorshift64*) with a Box-Muller normal, so the run is reproducible.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

/// Piecewise-linear random bank: a new Gaussian value (mean 2 deg, variance 2 deg^2) every 0.5 s.
fn bank_knots(n: usize, rng: &mut Rng) -> Vec<f64> {
    (0..n)
        .map(|_| (2.0 + 2f64.sqrt() * rng.normal()).to_radians())
        .collect()
}

fn bank_at(knots: &[f64], t: f64) -> f64 {
    let s = t / 0.5;
    let i = (s.floor() as usize).min(knots.len() - 2);
    let f = (s - i as f64).clamp(0.0, 1.0);
    knots[i] * (1.0 - f) + knots[i + 1] * f
}

/// AFS disturbances `[F_w, theta]` at time `t`: 220 km/h step at 2 s, then from 30 s a 165 +- 55 km/h
/// 0.25 Hz sine wind on the random bank, from 60 s the bank alone, from 80 s a 10 deg bank with 20 m/s wind.
fn afs_w(p: &TruckParams, knots: &[f64], t: f64) -> DVector<f64> {
    let kmh = 1.0 / 3.6;
    let (vw, th) = if t < 2.0 {
        (0.0, 0.0)
    } else if t < 30.0 {
        (220.0 * kmh, 0.0)
    } else if t < 60.0 {
        let v = 165.0 + 55.0 * (2.0 * std::f64::consts::PI * 0.25 * t).sin();
        (v * kmh, bank_at(knots, t))
    } else if t < 80.0 {
        (0.0, bank_at(knots, t))
    } else {
        (20.0, 10f64.to_radians())
    };
    DVector::from_vec(vec![p.wind_force(vw), th])
}

/// ARS+DBC disturbances `[delta_f_driver, F_w, theta]` and the reference `[Y_ref, 0]` at time `t`:
/// 36 km/h wind, 10 deg bank, a 10 deg half-sine driver pulse (1 s) every 10 s from 2 s, and a lane
/// change 0 <-> 10 m every 10 s from 0.5 s.
fn ars_w(p: &TruckParams, t: f64) -> (DVector<f64>, DVector<f64>) {
    let tp = (t - 1.5).rem_euclid(10.0);
    let drv = if t > 1.5 && tp < 1.0 {
        10f64.to_radians() * (std::f64::consts::PI * tp).sin()
    } else {
        0.0
    };
    let w = DVector::from_vec(vec![drv, p.wind_force(36.0 / 3.6), 10f64.to_radians()]);
    let lane = ((t - 0.5) / 10.0).floor();
    let y_ref = if t >= 0.5 && (lane as i64) % 2 == 0 {
        10.0
    } else {
        0.0
    };
    (w, DVector::from_vec(vec![y_ref, 0.0]))
}

struct Stats {
    times_us: Vec<f64>,
    iters: Vec<u32>,
    failed: usize,
    almost: usize,
    du_vs_ref: Vec<f64>,
}

impl Stats {
    fn new() -> Self {
        Stats {
            times_us: Vec::new(),
            iters: Vec::new(),
            failed: 0,
            almost: 0,
            du_vs_ref: Vec::new(),
        }
    }
    fn quantile(v: &mut [f64], q: f64) -> f64 {
        v.sort_by(f64::total_cmp);
        let i = ((v.len() as f64 - 1.0) * q).round() as usize;
        v[i]
    }
    fn line(&mut self, name: &str) -> String {
        let mut t = self.times_us.clone();
        let med = Self::quantile(&mut t, 0.5);
        let p99 = Self::quantile(&mut t, 0.99);
        let max = t.last().copied().unwrap_or(f64::NAN);
        let mut it: Vec<f64> = self.iters.iter().map(|&i| i as f64).collect();
        let it_med = Self::quantile(&mut it, 0.5);
        let it_max = it.last().copied().unwrap_or(f64::NAN);
        let it_mean = it.iter().sum::<f64>() / it.len() as f64;
        let mut du = self.du_vs_ref.clone();
        let du_med = Self::quantile(&mut du, 0.5);
        let du_p99 = Self::quantile(&mut du, 0.99);
        let du_max = du.last().copied().unwrap_or(f64::NAN);
        format!(
            "{name:<34} median {med:7.1} us  p99 {p99:7.1} us  max {max:7.1} us | iter median {it_med:4.0} mean {it_mean:5.2} max {it_max:3.0} | per iter {:5.1} us | failed {} almost {} | |u0 - u0_ref| median {du_med:.1e} p99 {du_p99:.1e} max {du_max:.1e}",
            med / it_med.max(1.0),
            self.failed,
            self.almost,
        )
    }
}

fn variants() -> Vec<(&'static str, SolverTuning)> {
    let d = SolverTuning::clarabel_defaults();
    let ir_off = SolverTuning {
        iterative_refinement: false,
        ..d.clone()
    };
    let ir_tol = SolverTuning {
        tol: 1e-6,
        ..ir_off.clone()
    };
    let tuned = SolverTuning::default();
    let tuned_static = SolverTuning {
        static_regularization: true,
        ..tuned.clone()
    };
    let tuned_noeq = SolverTuning {
        equilibration: false,
        ..tuned.clone()
    };
    let tuned_1e5 = SolverTuning {
        tol: 1e-5,
        ..tuned.clone()
    };
    let tuned_1e7 = SolverTuning {
        tol: 1e-7,
        ..tuned.clone()
    };
    let tuned_1e6 = SolverTuning {
        tol: 1e-6,
        ..tuned.clone()
    };
    let reference = SolverTuning {
        tol: 1e-10,
        ..d.clone()
    };
    let tuned_no_repair = SolverTuning {
        active_set_repairs: 0,
        ..tuned.clone()
    };
    let tuned_every = SolverTuning {
        unconstrained_shortcut: false,
        ..tuned.clone()
    };
    vec![
        ("tuned (default, tol 1e-8)", tuned),
        ("reference (defaults, tol 1e-10)", reference),
        ("Clarabel defaults", d),
        ("IR off", ir_off),
        ("IR off, tol 1e-6 (static on)", ir_tol),
        ("tuned + static reg on", tuned_static),
        ("tuned, equilibration off", tuned_noeq),
        ("tuned, tol 1e-5", tuned_1e5),
        ("tuned, tol 1e-7", tuned_1e7),
        ("tuned, tol 1e-6", tuned_1e6),
        ("tuned, shortcuts without repairs", tuned_no_repair),
        ("tuned, Clarabel every step", tuned_every),
    ]
}

/// Closed loop of `model` under `dist(k) -> (w, y_ref)`; every variant solves the same QP at each step.
fn bench(
    title: &str,
    model: &PredictionModel,
    settings: &MpcSettings,
    steps: usize,
    dist: &dyn Fn(f64) -> (DVector<f64>, DVector<f64>),
) -> Result<(), String> {
    let vars = variants();
    let mut mpcs: Vec<Mpc> = vars
        .iter()
        .map(|(_, t)| Mpc::with_tuning(model.clone(), settings.clone(), t.clone()))
        .collect::<Result<_, _>>()?;
    // setup: condensation + Clarabel setup, what a rebuild (after a clone) costs
    let mut setups: Vec<f64> = (0..200)
        .map(|_| mpcs[0].setup_time().map(|s| s * 1e6))
        .collect::<Result<_, _>>()?;
    let setup_med = Stats::quantile(&mut setups, 0.5);
    let t0 = Instant::now();
    let built = Mpc::new(model.clone(), settings.clone())?;
    let new_us = t0.elapsed().as_secs_f64() * 1e6;
    drop(built);

    let nu = model.b.ncols();
    let mut stats: Vec<Stats> = vars.iter().map(|_| Stats::new()).collect();
    let mut x = DVector::zeros(model.a.nrows());
    let mut u = DVector::zeros(nu);
    let off = DVector::zeros(nu);
    let mut slack_steps = 0;
    for k in 0..steps {
        let t = k as f64 * settings.ts;
        let (w, y_ref) = dist(t);
        let input = MpcInput {
            x0: &x,
            w: &w,
            u_prev: &u,
            y_ref: &y_ref,
            u_offset: &off,
        };
        let outs: Vec<_> = mpcs.iter_mut().map(|m| m.solve(&input)).collect();
        let u_ref = outs[1].u.clone(); // tight tolerance as the accuracy reference
        for (s, o) in stats.iter_mut().zip(&outs) {
            s.times_us.push(o.solve_time_s * 1e6);
            s.iters.push(o.iterations);
            match o.status {
                SolveStatus::Failed => s.failed += 1,
                SolveStatus::AlmostSolved => s.almost += 1,
                SolveStatus::Solved => {}
            }
            s.du_vs_ref.push((&o.u - &u_ref).amax());
        }
        if outs[0].slack > 1e-6 {
            slack_steps += 1;
        }
        u = outs[0].u.clone();
        let (xn, _) = step(model, &x, &u, &w);
        x = xn;
        if !x.iter().all(|v| v.is_finite()) {
            return Err("closed loop diverged".into());
        }
    }
    let n_eps = if settings.per_point_slack {
        settings.hp
    } else {
        1
    };
    let nz = settings.hc * nu + n_eps;
    let m = 4 * settings.hc * nu + 2 * settings.hp * settings.soft_limits.len() + n_eps;
    let shortcut = stats[0].iters.iter().filter(|&&i| i == 0).count();
    println!(
        "== {title}: n = {nz}, m = {m}, {steps} solves, {slack_steps} with slack > 0, \
         {shortcut} where no constraint binds the unconstrained optimum (no Clarabel call)"
    );
    println!("setup (condense + Clarabel setup): median {setup_med:.1} us; first Mpc::new {new_us:.1} us");
    for (s, (name, _)) in stats.iter_mut().zip(&vars) {
        println!("{}", s.line(name));
    }
    println!("Clarabel timers of the last tuned solve:");
    mpcs[0].print_last_solve_timers();
    Ok(())
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let p = TruckParams::default();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let knots = bank_knots(steps / 10 + 4, &mut rng);
    let afs = afs_model(&p, 0.05);
    let afs_dist = |t: f64| (afs_w(&p, &knots, t), DVector::zeros(2));
    let ars = ars_dbc_model(&p, 0.05);
    let ars_dist = |t: f64| ars_w(&p, t);
    // the controller's ARS+DBC form: rear steer and one signed brake differential (T_bl = -T_br)
    let mut ars2 = ars.clone();
    ars2.b = ars.b.columns(0, 2).into_owned();
    ars2.b
        .column_mut(1)
        .copy_from(&(ars.b.column(1) - ars.b.column(2)));
    ars2.d = ars.d.columns(0, 2).into_owned();
    ars2.d
        .column_mut(1)
        .copy_from(&(ars.d.column(1) - ars.d.column(2)));
    let mut s2 = ars_dbc_settings();
    for v in [&mut s2.r_du, &mut s2.u_min, &mut s2.u_max, &mut s2.du_max] {
        v.truncate(2);
    }
    // the soft LTR limit with one slack per horizon point (the controller's default)
    let per_point = |mut s: MpcSettings| {
        s.per_point_slack = true;
        s
    };
    let r = bench("AFS", &afs, &afs_settings(), steps, &afs_dist)
        .and_then(|_| {
            bench(
                "AFS, one slack per horizon point",
                &afs,
                &per_point(afs_settings()),
                steps,
                &afs_dist,
            )
        })
        .and_then(|_| {
            bench(
                "ARS+DBC, 3 inputs",
                &ars,
                &ars_dbc_settings(),
                steps,
                &ars_dist,
            )
        })
        .and_then(|_| {
            bench(
                "ARS+DBC, 2 inputs (steer, brake differential)",
                &ars2,
                &s2.clone(),
                steps,
                &ars_dist,
            )
        })
        .and_then(|_| {
            bench(
                "ARS+DBC, 2 inputs, one slack per horizon point",
                &ars2,
                &per_point(s2),
                steps,
                &ars_dist,
            )
        });
    if let Err(e) = r {
        eprintln!("bench_mpc: {e}");
        std::process::exit(1);
    }
}
