//! Random call sequences. An episode is a function of (seed, episode number, excluded
//! classes) only, so the supervisor can regenerate exactly what a child process ran.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::md::{Kind, Md};
use crate::ops::*;

/// The PRNG of episode `e` of a run with seed `seed`.
pub fn episode_rng(seed: u64, e: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(e);
    r
}

/// One episode: a setup prefix (usually a good instance brought to stepping) and random ops.
pub fn episode(md: &Md, seed: u64, e: u64, exclude: &[String]) -> Vec<Op> {
    let mut r = episode_rng(seed, e);
    let mut ops = Vec::new();
    if r.random_bool(0.9) {
        ops.push(good_instantiate(0, r.random_bool(0.5)));
        if r.random_bool(0.5) {
            ops.push(Op::Setup {
                i: 0,
                tol_def: false,
                tol: R(0.0),
                start: R(0.0),
                stop_def: false,
                stop: R(0.0),
            });
        }
        // a few parameter/input sets before initialization
        for _ in 0..r.random_range(0..4) {
            let op = gen_set(&mut r, md, 0);
            if !exclude.contains(&op.class()) {
                ops.push(op);
            }
        }
        ops.push(Op::EnterInit { i: 0 });
        ops.push(Op::ExitInit { i: 0 });
    }
    let n = match r.random_range(0..10) {
        0 => r.random_range(1..20),
        1..=7 => r.random_range(20..200),
        _ => r.random_range(200..600),
    };
    for _ in 0..n {
        let mut op = gen_op(&mut r, md);
        for _ in 0..20 {
            if !op.iter().any(|o| exclude.contains(&o.class())) {
                break;
            }
            op = gen_op(&mut r, md);
        }
        ops.extend(op.into_iter().filter(|o| !exclude.contains(&o.class())));
    }
    ops
}

pub fn good_instantiate(i: usize, logging_on: bool) -> Op {
    Op::Instantiate {
        i,
        name: Some(format!("inst{i}")),
        guid: Guid::Good,
        fmu_type: 1,
        resource: true,
        cb: Callbacks::Logger,
        logging_on,
    }
}

fn slot(r: &mut ChaCha8Rng) -> usize {
    // instance 0 most of the time: deeper sequences on one instance
    if r.random_bool(0.8) {
        0
    } else {
        r.random_range(0..N_INST)
    }
}

/// A Real: mostly ordinary, sometimes hostile.
fn real(r: &mut ChaCha8Rng) -> f64 {
    match r.random_range(0..20) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => {
            if r.random_bool(0.5) {
                1e300
            } else {
                -1e300
            }
        }
        4 => f64::MIN_POSITIVE / 4.0,
        5 => -0.0,
        6 => 0.0,
        7..=9 => r.random_range(-1.0..1.0) * 10f64.powi(r.random_range(-12..12)),
        _ => r.random_range(-10.0..10.0),
    }
}

fn vr_of(r: &mut ChaCha8Rng, md: &Md, kind: Kind) -> u32 {
    let vars: Vec<u32> = md.of(kind).map(|v| v.vr).collect();
    match r.random_range(0..20) {
        0 => u32::MAX,
        1 => r.random_range(0..u32::MAX),
        2 | 3 => r.random_range(0..(md.vars.len() as u32 * 2 + 4)),
        4 => md.vars[r.random_range(0..md.vars.len())].vr, // possibly another type
        _ if !vars.is_empty() => vars[r.random_range(0..vars.len())],
        _ => r.random_range(0..300),
    }
}

fn vrs(r: &mut ChaCha8Rng, md: &Md, kind: Kind) -> Vec<u32> {
    let n = match r.random_range(0..20) {
        0 => 0,
        1 => md.of(kind).count(),
        2 => r.random_range(10..60),
        3..=7 => r.random_range(2..6),
        _ => 1,
    };
    if n == md.of(kind).count() && n > 0 && r.random_bool(0.5) {
        return md.of(kind).map(|v| v.vr).collect();
    }
    (0..n).map(|_| vr_of(r, md, kind)).collect()
}

/// A value for variable `vr` (in range most of the time).
fn real_for(r: &mut ChaCha8Rng, md: &Md, vr: u32) -> f64 {
    let Some(v) = md.typed(vr, Kind::Real) else {
        return real(r);
    };
    let (lo, hi) = (v.min, v.max);
    let start = v.start.unwrap_or(0.0);
    match r.random_range(0..20) {
        0..=1 => real(r),
        2 => lo.unwrap_or(-1e6),
        3 => hi.unwrap_or(1e6),
        4 => lo.map_or(-1e300, next_down),
        5 => hi.map_or(1e300, next_up),
        6..=8 => start,
        _ => {
            // near the start value, clipped into [min, max]
            let scale = if start.abs() > 0.0 { start.abs() } else { 1.0 };
            let x = start + scale * r.random_range(-0.5..0.5);
            x.clamp(lo.unwrap_or(f64::MIN), hi.unwrap_or(f64::MAX))
        }
    }
}

fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::MIN_POSITIVE
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

fn int_for(r: &mut ChaCha8Rng, md: &Md, vr: u32) -> i32 {
    let v = md.typed(vr, Kind::Integer);
    let lo = v.and_then(|v| v.min).unwrap_or(-10.0) as i64;
    let hi = v.and_then(|v| v.max).unwrap_or(10.0) as i64;
    match r.random_range(0..12) {
        0 => i32::MIN,
        1 => i32::MAX,
        2 => (lo - 1).clamp(i32::MIN as i64, i32::MAX as i64) as i32,
        3 => (hi + 1).clamp(i32::MIN as i64, i32::MAX as i64) as i32,
        4 => r.random(),
        _ => {
            let (a, b) = (lo.max(-1000), hi.min(1000));
            if a <= b {
                r.random_range(a..=b) as i32
            } else {
                0
            }
        }
    }
}

fn arr_nulls(r: &mut ChaCha8Rng) -> (bool, bool) {
    (r.random_bool(0.03), r.random_bool(0.03))
}

fn gen_set(r: &mut ChaCha8Rng, md: &Md, i: usize) -> Op {
    let (null_vr, null_val) = arr_nulls(r);
    match r.random_range(0..10) {
        0..=6 => {
            let vrs = vrs(r, md, Kind::Real);
            let vals = vrs.iter().map(|&v| R(real_for(r, md, v))).collect();
            Op::SetReal {
                i,
                vrs,
                vals,
                null_vr,
                null_val,
            }
        }
        7 | 8 => {
            let vrs = vrs(r, md, Kind::Integer);
            let vals = vrs.iter().map(|&v| int_for(r, md, v)).collect();
            Op::SetInteger {
                i,
                vrs,
                vals,
                null_vr,
                null_val,
            }
        }
        _ => {
            let vrs = vrs(r, md, Kind::Boolean);
            let vals = vrs
                .iter()
                .map(|_| [0, 1, 1, 0, 2, -1, i32::MAX][r.random_range(0..7)])
                .collect();
            Op::SetBoolean {
                i,
                vrs,
                vals,
                null_vr,
                null_val,
            }
        }
    }
}

fn step_size(r: &mut ChaCha8Rng) -> f64 {
    match r.random_range(0..100) {
        0..=59 => r.random_range(1e-3..0.05),
        60..=69 => 0.01,
        70..=74 => r.random_range(0.05..1.0),
        75..=77 => 0.0,
        78..=80 => -r.random_range(1e-6..1.0),
        81 => f64::NAN,
        82 => f64::INFINITY,
        83 => f64::NEG_INFINITY,
        84 => -0.0,
        85 => f64::MIN_POSITIVE,
        86 => 5e-324,
        87 => 1e-12,
        88 => r.random_range(1.0..5.0),
        89 => [1e12, 1e300, f64::MAX][r.random_range(0..3)],
        _ => 1e-6 * r.random_range(1.0..100.0),
    }
}

fn gen_mutation(r: &mut ChaCha8Rng) -> Mutation {
    match r.random_range(0..20) {
        0..=5 => Mutation::None,
        6..=7 => Mutation::FlipBit {
            pos: r.random::<u32>() as usize,
            bit: r.random_range(0..8),
        },
        8 => Mutation::Truncate {
            len: r.random::<u32>() as usize,
        },
        9 => Mutation::Extend {
            extra: (0..r.random_range(1..9)).map(|_| r.random()).collect(),
        },
        10 => Mutation::Random {
            len: r.random_range(0..4096),
            seed: r.random(),
        },
        11..=14 => Mutation::FlipFixCrc {
            pos: r.random::<u32>() as usize,
            bit: r.random_range(0..8),
        },
        15..=17 => Mutation::SetFixCrc {
            pos: r.random::<u32>() as usize,
            value: [0, 0xff, 0x80, 0x7f, r.random()][r.random_range(0..5)],
        },
        18 => Mutation::Null,
        _ => Mutation::Empty,
    }
}

/// One random op; a good instantiation or a reset is usually followed by initialization
/// (so that sequences reach the stepping state often).
pub fn gen_op(r: &mut ChaCha8Rng, md: &Md) -> Vec<Op> {
    let op = gen_one(r, md);
    let reinit = matches!(
        &op,
        Op::Reset { .. }
            | Op::Instantiate {
                guid: Guid::Good,
                ..
            }
    ) && r.random_bool(0.75);
    let i = match &op {
        Op::Reset { i } | Op::Instantiate { i, .. } => *i,
        _ => 0,
    };
    let mut v = vec![op];
    if reinit {
        v.push(Op::EnterInit { i });
        if r.random_bool(0.5) {
            v.push(gen_set(r, md, i));
        }
        v.push(Op::ExitInit { i });
    }
    v
}

fn gen_one(r: &mut ChaCha8Rng, md: &Md) -> Op {
    let i = slot(r);
    let s = r.random_range(0..N_STATE);
    let b = r.random_range(0..N_BUF);
    match r.random_range(0..1000) {
        0..=19 => {
            if r.random_bool(0.6) {
                good_instantiate(i, r.random_bool(0.5))
            } else {
                Op::Instantiate {
                    i,
                    name: [
                        None,
                        Some(String::new()),
                        Some("x".into()),
                        Some("ünïcødé name".into()),
                    ][r.random_range(0..4)]
                    .clone(),
                    guid: [
                        Guid::Good,
                        Guid::Null,
                        Guid::Empty,
                        Guid::Truncated,
                        Guid::Altered,
                    ][r.random_range(0..5)],
                    fmu_type: [1, 1, 0, 2, -1, i32::MAX][r.random_range(0..6)],
                    resource: r.random_bool(0.8),
                    cb: [
                        Callbacks::Logger,
                        Callbacks::NullLogger,
                        Callbacks::NullStruct,
                    ][r.random_range(0..3)],
                    logging_on: r.random(),
                }
            }
        }
        20..=24 => Op::Free { i },
        25..=29 => Op::Reset { i },
        30..=44 => {
            let n = r.random_range(0..4);
            let cats = (0..n)
                .map(|_| {
                    if r.random_bool(0.85) {
                        Some(r.random_range(0..md.categories.len().max(1)))
                    } else {
                        None
                    }
                })
                .collect();
            Op::DebugLogging {
                i,
                on: r.random(),
                cats,
                null_array: r.random_bool(0.1),
            }
        }
        45..=64 => Op::Setup {
            i,
            tol_def: r.random(),
            tol: R(if r.random_bool(0.7) { 1e-6 } else { real(r) }),
            start: R(if r.random_bool(0.6) { 0.0 } else { real(r) }),
            stop_def: r.random(),
            stop: R(if r.random_bool(0.6) { 100.0 } else { real(r) }),
        },
        65..=79 => Op::EnterInit { i },
        80..=94 => Op::ExitInit { i },
        95..=99 => Op::Terminate { i },
        100..=149 => Op::Reset { i },
        150..=249 => {
            let (null_vr, null_val) = arr_nulls(r);
            Op::GetReal {
                i,
                vrs: vrs(r, md, Kind::Real),
                null_vr,
                null_val,
            }
        }
        250..=279 => {
            let (null_vr, null_val) = arr_nulls(r);
            Op::GetInteger {
                i,
                vrs: vrs(r, md, Kind::Integer),
                null_vr,
                null_val,
            }
        }
        280..=299 => {
            let (null_vr, null_val) = arr_nulls(r);
            Op::GetBoolean {
                i,
                vrs: vrs(r, md, Kind::Boolean),
                null_vr,
                null_val,
            }
        }
        300..=309 => {
            let (null_vr, null_val) = arr_nulls(r);
            Op::GetString {
                i,
                vrs: vrs(r, md, Kind::String),
                null_vr,
                null_val,
            }
        }
        310..=319 => {
            let (null_vr, null_val) = arr_nulls(r);
            let vrs = vrs(r, md, Kind::String);
            let vals = vrs
                .iter()
                .map(|_| {
                    if r.random_bool(0.2) {
                        None
                    } else {
                        Some("s".into())
                    }
                })
                .collect();
            Op::SetString {
                i,
                vrs,
                vals,
                null_vr,
                null_val,
            }
        }
        320..=499 => gen_set(r, md, i),
        500..=779 => {
            let t = match r.random_range(0..40) {
                0 => Time::Offset(R(r.random_range(-1e-12..1e-12))),
                1 => Time::Offset(R([1e-3, -1e-3, 1.0, -1.0, 1e-6][r.random_range(0..5)])),
                2 => Time::Abs(R(real(r))),
                _ => Time::Now,
            };
            Op::DoStep {
                i,
                t,
                h: R(step_size(r)),
                no_prior: r.random(),
            }
        }
        780..=789 => Op::CancelStep { i },
        790..=829 => Op::GetStatus {
            i,
            which: r.random_range(0..5),
            kind: if r.random_bool(0.9) {
                r.random_range(0..4)
            } else {
                [-1, 4, i32::MAX][r.random_range(0..3)]
            },
            null_out: r.random_bool(0.05),
        },
        830..=869 => Op::GetState {
            i,
            s,
            null_ptr: r.random_bool(0.03),
        },
        870..=894 => Op::SetState { i, s },
        895..=919 => Op::FreeState {
            i,
            s,
            null_ptr: r.random_bool(0.03),
        },
        920..=934 => Op::StateSize {
            i,
            s,
            null_size: r.random_bool(0.05),
        },
        935..=959 => Op::Serialize {
            i,
            s,
            b,
            delta: [0, 0, 0, 0, -1, -4, 1, 16, -1_000_000][r.random_range(0..9)],
            null_buf: r.random_bool(0.05),
        },
        960..=989 => Op::Deserialize {
            i,
            b,
            s,
            m: gen_mutation(r),
            null_ptr: r.random_bool(0.03),
        },
        990..=995 => Op::Unsupported {
            i,
            which: r.random_range(0..6),
        },
        _ => Op::Info,
    }
}
