//! Runs [`Op`]s against the loaded FMU and checks the oracles:
//! 1. every status is an fmi2Status value, and never fmi2Fatal (a panic of the layer);
//! 2. after an fmi2OK/fmi2Warning get, no Real is NaN/inf and every Boolean is 0 or 1;
//! 3. a call that the FMI 2.0 rules (and the layer's documented checks) make invalid -- wrong
//!    state, NULL array, unknown value reference, NaN or out-of-[min,max] value, bad step
//!    size or communication point, corrupted serialized state -- returns fmi2Error and leaves
//!    every variable of the instance (and its time) bitwise unchanged;
//! 4. calls that cannot fail when valid (mode changes, gets, FMU-state handling, status
//!    queries) return fmi2OK; a valid set reads back; an OK step advances the time to
//!    exactly currentCommunicationPoint + h (fmi2GetRealStatus(fmi2LastSuccessfulTime));
//! 5. the logger only sees declared categories, valid statuses and non-NULL strings;
//! 6. a valid step that returns fmi2Error (refused, e.g. above the model's largest step, or
//!    failed and rolled back) leaves every value unchanged; a probe (set an input to the
//!    value it has) then tells whether the instance went to the error state.
//!
//! The fuzzer keeps a shadow of each instance's state machine. Where the outcome of a
//! valid call legitimately depends on the model (a step, initialization, a set the model may
//! refuse, a decoded corrupted state) it accepts either outcome and follows it.

use std::collections::BTreeMap;
use std::ffi::c_void;
use std::sync::atomic::Ordering;

use serde::{Deserialize, Serialize};

mod fmu_state;
mod lifecycle_ops;
mod stepping;
mod values;

use crate::api::*;
use crate::md::Kind;
use crate::ops::*;

/// The fuzzer's view of an instance's state machine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum St {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
    /// Not known (after an ambiguous failure or a decoded corrupted state).
    Unknown,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shadow {
    pub st: St,
    pub time: f64,
    pub start: f64,
}

const FRESH: Shadow = Shadow {
    st: St::Instantiated,
    time: 0.0,
    start: 0.0,
};
const UNKNOWN: Shadow = Shadow {
    st: St::Unknown,
    time: f64::NAN,
    start: f64::NAN,
};

struct Inst {
    c: Comp,
    sink: Box<Sink>,
    _cb: Option<Box<CCallbacks>>,
    sh: Shadow,
}

struct Saved {
    ptr: *mut c_void,
    sh: Shadow,
}

struct Buf {
    bytes: Vec<u8>,
    sh: Shadow,
}

/// An oracle violation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Failure {
    pub kind: String,
    pub func: String,
    pub msg: String,
}

/// Counters of a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Stats {
    pub calls: u64,
    pub oracle_calls: u64,
    pub instances: u64,
    pub episodes: u64,
    pub log_messages: u64,
    /// function -> counts of status 0..=5 (OK .. Pending).
    pub hist: BTreeMap<String, [u64; 6]>,
}

impl Stats {
    pub fn add(&mut self, o: &Stats) {
        self.calls += o.calls;
        self.oracle_calls += o.oracle_calls;
        self.instances += o.instances;
        self.episodes += o.episodes;
        self.log_messages += o.log_messages;
        for (k, v) in &o.hist {
            let e = self.hist.entry(k.clone()).or_default();
            for (a, b) in e.iter_mut().zip(v) {
                *a += b;
            }
        }
    }
    pub fn totals(&self) -> [u64; 6] {
        let mut t = [0; 6];
        for v in self.hist.values() {
            for (a, b) in t.iter_mut().zip(v) {
                *a += b;
            }
        }
        t
    }
}

pub const STATUS_NAMES: [&str; 6] = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"];

#[derive(Clone, Copy, PartialEq)]
enum Exp {
    /// fmi2OK or fmi2Warning.
    Ok,
    /// fmi2Error, and nothing changed.
    Error,
    /// Anything valid.
    Any,
}

/// Every Real/Integer/Boolean value of an instance and its time.
#[derive(PartialEq, Debug)]
struct Snap {
    reals: Vec<u64>,
    ints: Vec<i32>,
    bools: Vec<i32>,
    time: Option<u64>,
}

pub struct Exec<'a> {
    f: &'a Fmu,
    inst: Vec<Option<Inst>>,
    states: Vec<Option<Saved>>,
    bufs: Vec<Option<Buf>>,
    pub stats: Stats,
    real_vrs: Vec<u32>,
    int_vrs: Vec<u32>,
    bool_vrs: Vec<u32>,
    pub print_log: bool,
    /// FUZZ_TRACE=1: every op and the shadow states on stderr.
    pub trace: bool,
    last_status: Status,
}

fn fail(kind: &str, func: &str, msg: String) -> Failure {
    Failure {
        kind: kind.into(),
        func: func.into(),
        msg,
    }
}

fn known(st: St) -> bool {
    st != St::Unknown
}
fn gettable(st: St) -> bool {
    matches!(st, St::Init | St::StepComplete | St::Terminated | St::Error)
}
fn settable_state(st: St) -> bool {
    matches!(st, St::Instantiated | St::Init | St::StepComplete)
}
fn status_state(st: St) -> bool {
    matches!(st, St::StepComplete | St::Terminated | St::Error)
}

/// `ptr` or NULL.
fn p<T>(v: &[T], null: bool) -> *const T {
    if null {
        std::ptr::null()
    } else {
        v.as_ptr()
    }
}
fn pm<T>(v: &mut [T], null: bool) -> *mut T {
    if null {
        std::ptr::null_mut()
    } else {
        v.as_mut_ptr()
    }
}

impl<'a> Exec<'a> {
    pub fn new(f: &'a Fmu) -> Exec<'a> {
        let vrs = |k| f.md.of(k).map(|v| v.vr).collect();
        Exec {
            f,
            inst: (0..N_INST).map(|_| None).collect(),
            states: (0..N_STATE).map(|_| None).collect(),
            bufs: (0..N_BUF).map(|_| None).collect(),
            stats: Stats::default(),
            real_vrs: vrs(Kind::Real),
            int_vrs: vrs(Kind::Integer),
            bool_vrs: vrs(Kind::Boolean),
            print_log: false,
            trace: std::env::var_os("FUZZ_TRACE").is_some(),
            last_status: -1,
        }
    }

    fn api(&self) -> &'a Api {
        &self.f.api
    }

    fn comp(&self, i: usize) -> Comp {
        self.inst[i].as_ref().map_or(std::ptr::null_mut(), |x| x.c)
    }

    fn shadow(&self, i: usize) -> Option<Shadow> {
        self.inst[i].as_ref().map(|x| x.sh)
    }

    fn set_shadow(&mut self, i: usize, sh: Shadow) {
        if let Some(x) = self.inst[i].as_mut() {
            x.sh = sh;
        }
    }

    /// Record a status of a fuzzed call; oracle 1.
    fn rec(&mut self, func: &str, s: Status) -> Result<Status, Failure> {
        self.stats.calls += 1;
        self.last_status = s;
        if !(OK..=PENDING).contains(&s) {
            return Err(fail(
                "bad-status",
                func,
                format!("returned {s}, not an fmi2Status value"),
            ));
        }
        self.stats.hist.entry(func.into()).or_default()[s as usize] += 1;
        if s == FATAL {
            return Err(fail(
                "fatal",
                func,
                "returned fmi2Fatal (an internal panic of the FMI layer)".into(),
            ));
        }
        Ok(s)
    }

    fn check(&self, func: &str, s: Status, exp: Exp, why: &str) -> Result<(), Failure> {
        match exp {
            Exp::Ok if s != OK && s != WARNING => Err(fail(
                "refused-valid-call",
                func,
                format!(
                    "returned {} for a valid call ({why})",
                    STATUS_NAMES[s as usize]
                ),
            )),
            Exp::Error if s != ERROR => Err(fail(
                "accepted-invalid-call",
                func,
                format!(
                    "returned {} for an invalid call ({why}); expected fmi2Error",
                    STATUS_NAMES[s as usize]
                ),
            )),
            _ => Ok(()),
        }
    }

    /// All values of instance `i` (oracle calls, not counted as fuzzed calls).
    fn snap(&mut self, i: usize) -> Option<Snap> {
        let sh = self.shadow(i)?;
        if !gettable(sh.st) {
            return None;
        }
        let (c, a) = (self.comp(i), self.api());
        let mut reals = vec![0.0; self.real_vrs.len()];
        let mut ints = vec![0; self.int_vrs.len()];
        let mut bools = vec![0; self.bool_vrs.len()];
        self.stats.oracle_calls += 3;
        // SAFETY: arrays of the announced lengths; c is a live instance.
        let ok = unsafe {
            (a.get_real)(c, self.real_vrs.as_ptr(), reals.len(), reals.as_mut_ptr()) == OK
                && (a.get_integer)(c, self.int_vrs.as_ptr(), ints.len(), ints.as_mut_ptr()) == OK
                && (a.get_boolean)(c, self.bool_vrs.as_ptr(), bools.len(), bools.as_mut_ptr()) == OK
        };
        if !ok {
            return None;
        }
        let time = status_state(sh.st)
            .then(|| self.time_of(i))
            .flatten()
            .map(f64::to_bits);
        Some(Snap {
            reals: reals.iter().map(|x| x.to_bits()).collect(),
            ints,
            bools,
            time,
        })
    }

    fn time_of(&mut self, i: usize) -> Option<f64> {
        let mut t = f64::NAN;
        self.stats.oracle_calls += 1;
        // SAFETY: one writable f64.
        let s = unsafe { (self.api().get_real_status)(self.comp(i), 2, &mut t) };
        (s == OK).then_some(t)
    }

    /// Oracle 3 after an fmi2Error: nothing changed.
    fn unchanged(
        &mut self,
        i: usize,
        before: Option<Snap>,
        func: &str,
        why: &str,
    ) -> Result<(), Failure> {
        let Some(b) = before else { return Ok(()) };
        let Some(a) = self.snap(i) else {
            return Err(fail("changed-on-error", func, format!("after fmi2Error ({why}) the instance no longer answers fmi2GetReal/Integer/Boolean")));
        };
        if a != b {
            let mut what = Vec::new();
            for (k, (x, y)) in b.reals.iter().zip(&a.reals).enumerate() {
                if x != y {
                    what.push(format!(
                        "Real vr {} {} -> {}",
                        self.real_vrs[k],
                        f64::from_bits(*x),
                        f64::from_bits(*y)
                    ));
                }
            }
            if a.ints != b.ints || a.bools != b.bools {
                what.push("an Integer or Boolean".into());
            }
            if a.time != b.time {
                what.push(format!(
                    "time {:?} -> {:?}",
                    b.time.map(f64::from_bits),
                    a.time.map(f64::from_bits)
                ));
            }
            what.truncate(5);
            return Err(fail(
                "changed-on-error",
                func,
                format!(
                    "fmi2Error ({why}) but the instance changed: {}",
                    what.join("; ")
                ),
            ));
        }
        Ok(())
    }

    /// Is instance `i` in a state where inputs may be set (not the error state)? Sets the
    /// first Real input to the value it has (no change either way); `None` if the FMU has no
    /// Real input or its value cannot be read.
    fn probe_settable(&mut self, i: usize) -> Option<bool> {
        let vr = self
            .f
            .md
            .of(Kind::Real)
            .find(|v| v.causality == "input")
            .map(|v| v.vr)?;
        let (c, a) = (self.comp(i), self.api());
        let mut x = 0.0;
        self.stats.oracle_calls += 2;
        // SAFETY: one value reference, one value.
        unsafe {
            if (a.get_real)(c, &vr, 1, &mut x) != OK {
                return None;
            }
            Some((a.set_real)(c, &vr, 1, &x) == OK)
        }
    }

    /// Oracle 5 on every live sink.
    fn check_sinks(&mut self) -> Result<(), Failure> {
        for x in self.inst.iter().flatten() {
            if let Ok(mut v) = x.sink.violation.lock() {
                if let Some(m) = v.take() {
                    return Err(fail("logger-protocol", "logger callback", m));
                }
            }
        }
        Ok(())
    }

    fn new_sink(&self) -> Box<Sink> {
        Box::new(Sink {
            categories: self.f.md.categories.clone(),
            print: self.print_log,
            ..Default::default()
        })
    }

    fn free_slot(&mut self, i: usize) {
        if let Some(x) = self.inst[i].take() {
            // SAFETY: a live instance, freed once.
            unsafe { (self.api().free_instance)(x.c) };
            let _ = self.rec("fmi2FreeInstance", OK);
            self.stats.log_messages += x.sink.messages.load(Ordering::Relaxed);
        }
    }

    /// Run one op.
    pub fn run(&mut self, op: &Op) -> Result<(), Failure> {
        let r = self.run_inner(op);
        if self.trace {
            let st: Vec<String> = self
                .inst
                .iter()
                .map(|x| {
                    x.as_ref()
                        .map_or("-".into(), |x| format!("{:?}@{}", x.sh.st, x.sh.time))
                })
                .collect();
            eprintln!(
                "{} -> {} {:?} [{}]",
                serde_json::to_string(op).unwrap_or_default(),
                self.last_status,
                r.as_ref().err().map(|f| &f.kind),
                st.join(" ")
            );
        }
        r.and_then(|()| self.check_sinks())
    }

    fn run_inner(&mut self, op: &Op) -> Result<(), Failure> {
        match op {
            Op::Info
            | Op::Instantiate { .. }
            | Op::Free { .. }
            | Op::DebugLogging { .. }
            | Op::Setup { .. }
            | Op::EnterInit { .. }
            | Op::Terminate { .. }
            | Op::CancelStep { .. }
            | Op::ExitInit { .. }
            | Op::Reset { .. } => self.run_lifecycle(op),
            Op::GetReal { .. }
            | Op::GetInteger { .. }
            | Op::GetBoolean { .. }
            | Op::GetString { .. }
            | Op::SetReal { .. }
            | Op::SetInteger { .. }
            | Op::SetBoolean { .. }
            | Op::SetString { .. } => self.run_values(op),
            Op::DoStep { .. } | Op::GetStatus { .. } | Op::Unsupported { .. } => {
                self.run_stepping(op)
            }
            Op::GetState { .. }
            | Op::SetState { .. }
            | Op::FreeState { .. }
            | Op::StateSize { .. }
            | Op::Serialize { .. }
            | Op::Deserialize { .. } => self.run_fmu_state(op),
        }
    }

    /// Free every FMU state and instance (end of an episode).
    pub fn cleanup(&mut self) -> Result<(), Failure> {
        self.bufs.iter_mut().for_each(|b| *b = None);
        if self.states.iter().any(|s| s.is_some()) {
            let k = match self.inst.iter().position(|x| x.is_some()) {
                Some(k) => k,
                None => {
                    self.run(&crate::gen::good_instantiate(0, false))?;
                    0
                }
            };
            for si in 0..N_STATE {
                if let Some(mut sv) = self.states[si].take() {
                    // SAFETY: live state, live instance.
                    let s = unsafe { (self.api().free_state)(self.comp(k), &mut sv.ptr) };
                    let s = self.rec("fmi2FreeFMUstate", s)?;
                    self.check("fmi2FreeFMUstate", s, Exp::Ok, "cleanup")?;
                }
            }
        }
        for i in 0..N_INST {
            self.free_slot(i);
        }
        Ok(())
    }
}
