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
//! 5. the logger only sees declared categories, valid statuses and non-NULL strings.
//!
//! The fuzzer keeps a shadow of each instance's state machine. Where the outcome of a
//! valid call legitimately depends on the model (a step, initialization, a set the model may
//! refuse, a decoded corrupted state) it accepts either outcome and follows it.

use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::atomic::Ordering;

use serde::{Deserialize, Serialize};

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
        let a = self.api();
        let func = op.function();
        match op {
            Op::Info => {
                // SAFETY: no arguments; static strings.
                let (tp, v) = unsafe {
                    (
                        CStr::from_ptr((a.types_platform)()),
                        CStr::from_ptr((a.version)()),
                    )
                };
                self.stats.calls += 2;
                if tp.to_bytes() != b"default" || v.to_bytes() != b"2.0" {
                    return Err(fail(
                        "info",
                        func,
                        format!("types platform {tp:?}, version {v:?}"),
                    ));
                }
            }
            Op::Instantiate {
                i,
                name,
                guid,
                fmu_type,
                resource,
                cb,
                logging_on,
            } => {
                let i = *i;
                let valid = name.is_some()
                    && *guid == Guid::Good
                    && *fmu_type == 1
                    && *resource
                    && *cb != Callbacks::NullStruct;
                if valid {
                    // an invalid instantiation must return NULL: it keeps the slot's instance
                    self.free_slot(i);
                }
                let g = &self.f.md.guid;
                let gs = match guid {
                    Guid::Good => Some(g.clone()),
                    Guid::Null => None,
                    Guid::Empty => Some(String::new()),
                    Guid::Truncated => Some(g[..g.len().saturating_sub(1)].to_string()),
                    Guid::Altered => {
                        let mut b: Vec<char> = g.chars().collect();
                        if b.len() > 1 {
                            b[1] = if b[1] == 'a' { 'b' } else { 'a' };
                        }
                        Some(b.into_iter().collect())
                    }
                };
                let cs = |s: &Option<String>| {
                    s.as_ref()
                        .map(|s| CString::new(s.replace('\0', "")).unwrap_or_default())
                };
                let (cname, cguid) = (cs(name), cs(&gs));
                let cres =
                    resource.then(|| CString::new(self.f.resource_uri.clone()).unwrap_or_default());
                let sink = self.new_sink();
                let cbs = match cb {
                    Callbacks::NullStruct => None,
                    k => Some(Box::new(crate::api::CCallbacks {
                        logger: if *k == Callbacks::Logger {
                            variadic_logger()
                        } else {
                            None
                        },
                        allocate: None,
                        free: None,
                        step_finished: None,
                        env: &*sink as *const Sink as *mut c_void,
                    })),
                };
                let ptr = |c: &Option<CString>| c.as_ref().map_or(std::ptr::null(), |c| c.as_ptr());
                let cbp = cbs
                    .as_ref()
                    .map_or(std::ptr::null(), |b| &**b as *const crate::api::CCallbacks);
                // SAFETY: NUL-terminated strings or NULL; cbp NULL or a live struct whose env
                // outlives the instance (kept in the slot).
                let c = unsafe {
                    (a.instantiate)(
                        ptr(&cname),
                        *fmu_type,
                        ptr(&cguid),
                        ptr(&cres),
                        cbp,
                        0,
                        *logging_on as c_int,
                    )
                };
                self.stats.calls += 1;
                if let Ok(mut v) = sink.violation.lock() {
                    if let Some(m) = v.take() {
                        return Err(fail("logger-protocol", func, m));
                    }
                }
                let tag = if c.is_null() { "NULL" } else { "instance" };
                *self
                    .stats
                    .hist
                    .entry(format!("{func} -> {tag}"))
                    .or_default()
                    .get_mut(0)
                    .unwrap_or(&mut 0) += 1;
                if c.is_null() == valid {
                    let m = format!(
                        "returned {tag} for name {name:?}, guid {guid:?}, fmuType {fmu_type}, resource {resource}, callbacks {cb:?}"
                    );
                    if !c.is_null() {
                        // SAFETY: just created.
                        unsafe { (a.free_instance)(c) };
                    }
                    return Err(fail(
                        if valid {
                            "refused-valid-call"
                        } else {
                            "accepted-invalid-call"
                        },
                        func,
                        m,
                    ));
                }
                if !c.is_null() {
                    self.stats.instances += 1;
                    self.inst[i] = Some(Inst {
                        c,
                        sink,
                        _cb: cbs,
                        sh: FRESH,
                    });
                }
            }
            Op::Free { i } => {
                if self.inst[*i].is_some() {
                    self.free_slot(*i);
                } else {
                    // SAFETY: NULL must be a no-op.
                    unsafe { (a.free_instance)(std::ptr::null_mut()) };
                    self.rec(func, OK)?;
                }
            }
            Op::DebugLogging {
                i,
                on,
                cats,
                null_array,
            } => {
                let names: Vec<CString> = cats
                    .iter()
                    .map(|c| match c {
                        Some(k) if !self.f.md.categories.is_empty() => CString::new(
                            self.f.md.categories[k % self.f.md.categories.len()].clone(),
                        )
                        .unwrap_or_default(),
                        _ => c"noSuchCategory".to_owned(),
                    })
                    .collect();
                let ptrs: Vec<*const c_char> = names.iter().map(|c| c.as_ptr()).collect();
                let all_known =
                    cats.iter().all(|c| c.is_some()) && !self.f.md.categories.is_empty();
                let valid_args = all_known && (!null_array || cats.is_empty());
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let before = self.snap(i);
                // SAFETY: ptrs has cats.len() entries.
                let s = unsafe {
                    (a.set_debug_logging)(c, *on as c_int, ptrs.len(), p(&ptrs, *null_array))
                };
                let s = self.rec(func, s)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ if valid_args => Exp::Ok,
                    _ => Exp::Error,
                };
                self.check(func, s, exp, "categories")?;
                if s == ERROR {
                    self.unchanged(i, before, func, "categories")?;
                }
            }
            Op::Setup {
                i,
                tol_def,
                tol,
                start,
                stop_def,
                stop,
            } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let args_ok = start.0.is_finite()
                    && (!tol_def || (tol.0.is_finite() && tol.0 > 0.0))
                    && (!stop_def || (stop.0.is_finite() && stop.0 >= start.0));
                let before = self.snap(i);
                // SAFETY: plain values.
                let s = unsafe {
                    (a.setup_experiment)(
                        c,
                        *tol_def as c_int,
                        tol.0,
                        start.0,
                        *stop_def as c_int,
                        stop.0,
                    )
                };
                let s = self.rec(func, s)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if sh.st == St::Instantiated && args_ok => Exp::Ok,
                    _ => Exp::Error,
                };
                self.check(
                    func,
                    s,
                    exp,
                    &format!("state {:?}, start {:?}", sh.map(|x| x.st), start.0),
                )?;
                if s == OK {
                    self.set_shadow(
                        i,
                        Shadow {
                            st: St::Instantiated,
                            time: start.0,
                            start: start.0,
                        },
                    );
                } else if s == ERROR {
                    self.unchanged(i, before, func, "setup")?;
                }
            }
            Op::EnterInit { i } | Op::Terminate { i } | Op::CancelStep { i } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let (need, next, f) = match op {
                    Op::EnterInit { .. } => (Some(St::Instantiated), St::Init, a.enter_init),
                    Op::Terminate { .. } => (Some(St::StepComplete), St::Terminated, a.terminate),
                    _ => (None, St::Unknown, a.cancel_step),
                };
                let before = self.snap(i);
                // SAFETY: c is NULL or live.
                let s = self.rec(func, unsafe { f(c) })?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if Some(sh.st) == need => Exp::Ok,
                    _ => Exp::Error,
                };
                self.check(func, s, exp, &format!("state {:?}", sh.map(|x| x.st)))?;
                if s == OK {
                    if let Some(mut sh) = sh.filter(|x| known(x.st)) {
                        sh.st = next;
                        self.set_shadow(i, sh);
                    }
                } else if s == ERROR {
                    self.unchanged(i, before, func, "wrong state")?;
                }
            }
            Op::ExitInit { i } | Op::Reset { i } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let is_exit = matches!(op, Op::ExitInit { .. });
                let valid = sh.is_some_and(|x| {
                    if is_exit {
                        x.st == St::Init
                    } else {
                        known(x.st)
                    }
                });
                let before = if valid { None } else { self.snap(i) };
                // SAFETY: c is NULL or live.
                let s = self.rec(func, unsafe {
                    if is_exit {
                        (a.exit_init)(c)
                    } else {
                        (a.reset)(c)
                    }
                })?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ if valid => Exp::Any,
                    _ => Exp::Error,
                };
                self.check(func, s, exp, &format!("state {:?}", sh.map(|x| x.st)))?;
                if let Some(mut sh) = sh {
                    if s == OK && !is_exit {
                        self.set_shadow(i, FRESH);
                    } else if s == OK && known(sh.st) {
                        sh.st = St::StepComplete;
                        sh.time = sh.start;
                        self.set_shadow(i, sh);
                    } else if s == ERROR && valid {
                        sh.st = St::Error; // model failure
                        self.set_shadow(i, sh);
                    } else if s == ERROR {
                        self.unchanged(i, before, func, "wrong state")?;
                    } else if s != OK {
                        self.set_shadow(i, UNKNOWN);
                    }
                }
            }
            Op::GetReal {
                i,
                vrs,
                null_vr,
                null_val,
            }
            | Op::GetInteger {
                i,
                vrs,
                null_vr,
                null_val,
            }
            | Op::GetBoolean {
                i,
                vrs,
                null_vr,
                null_val,
            }
            | Op::GetString {
                i,
                vrs,
                null_vr,
                null_val,
            } => {
                let kind = match op {
                    Op::GetReal { .. } => Kind::Real,
                    Op::GetInteger { .. } => Kind::Integer,
                    Op::GetBoolean { .. } => Kind::Boolean,
                    _ => Kind::String,
                };
                let (i, c, n) = (*i, self.comp(*i), vrs.len());
                // both arrays NULL: sometimes announce an absurd count (nothing can be read)
                let nn = if *null_vr && *null_val && n % 2 == 1 {
                    usize::MAX / 8
                } else {
                    n
                };
                let sh = self.shadow(i);
                let args_ok = (n == 0 || (!null_vr && !null_val))
                    && vrs.iter().all(|&v| self.f.md.typed(v, kind).is_some());
                let before = if args_ok { None } else { self.snap(i) };
                let mut reals = vec![-7.7e77f64; n];
                let mut ints = vec![-77_777i32; n];
                let mut strs = vec![std::ptr::null::<c_char>(); n];
                // SAFETY: arrays of n elements or NULL.
                let s = unsafe {
                    match kind {
                        Kind::Real => {
                            (a.get_real)(c, p(vrs, *null_vr), nn, pm(&mut reals, *null_val))
                        }
                        Kind::Integer => {
                            (a.get_integer)(c, p(vrs, *null_vr), nn, pm(&mut ints, *null_val))
                        }
                        Kind::Boolean => {
                            (a.get_boolean)(c, p(vrs, *null_vr), nn, pm(&mut ints, *null_val))
                        }
                        Kind::String => {
                            (a.get_string)(c, p(vrs, *null_vr), nn, pm(&mut strs, *null_val))
                        }
                    }
                };
                let s = self.rec(func, s)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if gettable(sh.st) && args_ok => {
                        if sh.st == St::Error {
                            Exp::Any
                        } else {
                            Exp::Ok
                        }
                    }
                    _ => Exp::Error,
                };
                self.check(
                    func,
                    s,
                    exp,
                    &format!("state {:?}, vrs {:?}", sh.map(|x| x.st), &vrs[..n.min(6)]),
                )?;
                if s == OK || s == WARNING {
                    if let Some(k) = reals.iter().position(|x| !x.is_finite()) {
                        return Err(fail(
                            "non-finite-output",
                            func,
                            format!("vr {} = {} returned with status {s}", vrs[k], reals[k]),
                        ));
                    }
                    if kind == Kind::Boolean {
                        if let Some(k) = ints.iter().position(|x| *x != 0 && *x != 1) {
                            return Err(fail(
                                "bad-boolean",
                                func,
                                format!("vr {} = {}", vrs[k], ints[k]),
                            ));
                        }
                    }
                } else if s == ERROR {
                    if exp == Exp::Any && sh.is_some_and(|x| known(x.st)) {
                        // a model failure in a get: the layer puts the instance in the error state
                        self.set_shadow(
                            i,
                            Shadow {
                                st: St::Error,
                                ..sh.unwrap_or(UNKNOWN)
                            },
                        );
                    } else {
                        self.unchanged(i, before, func, "bad get arguments or state")?;
                    }
                }
            }
            Op::SetReal {
                i,
                vrs,
                null_vr,
                null_val,
                ..
            }
            | Op::SetInteger {
                i,
                vrs,
                null_vr,
                null_val,
                ..
            }
            | Op::SetBoolean {
                i,
                vrs,
                null_vr,
                null_val,
                ..
            }
            | Op::SetString {
                i,
                vrs,
                null_vr,
                null_val,
                ..
            } => {
                let (i, c, n) = (*i, self.comp(*i), vrs.len());
                // both arrays NULL: sometimes announce an absurd count (nothing can be read)
                let nn = if *null_vr && *null_val && n % 2 == 1 {
                    usize::MAX / 8
                } else {
                    n
                };
                let sh = self.shadow(i);
                let st = sh.map_or(St::Unknown, |x| x.st);
                let md = &self.f.md;
                let (kind, vals_ok) = match op {
                    Op::SetReal { vals, .. } => (
                        Kind::Real,
                        vrs.iter().zip(vals).all(|(&v, x)| {
                            md.typed(v, Kind::Real).is_some_and(|var| {
                                x.0.is_finite()
                                    && var.min.is_none_or(|m| x.0 >= m)
                                    && var.max.is_none_or(|m| x.0 <= m)
                            })
                        }),
                    ),
                    Op::SetInteger { vals, .. } => (
                        Kind::Integer,
                        vrs.iter().zip(vals).all(|(&v, x)| {
                            md.typed(v, Kind::Integer).is_some_and(|var| {
                                var.min.is_none_or(|m| *x as f64 >= m)
                                    && var.max.is_none_or(|m| *x as f64 <= m)
                            })
                        }),
                    ),
                    Op::SetBoolean { .. } => (Kind::Boolean, true),
                    _ => (Kind::String, true),
                };
                let args_ok = (n == 0 || (!null_vr && !null_val))
                    && vals_ok
                    && vrs
                        .iter()
                        .all(|&v| md.typed(v, kind).is_some_and(|var| var.settable(st)));
                let before = self.snap(i);
                let strs: Vec<CString>;
                // SAFETY: arrays of n elements or NULL.
                let s = unsafe {
                    match op {
                        Op::SetReal { vals, .. } => {
                            let v: Vec<f64> = vals.iter().map(|x| x.0).collect();
                            (a.set_real)(c, p(vrs, *null_vr), nn, p(&v, *null_val))
                        }
                        Op::SetInteger { vals, .. } => {
                            (a.set_integer)(c, p(vrs, *null_vr), nn, p(vals, *null_val))
                        }
                        Op::SetBoolean { vals, .. } => {
                            (a.set_boolean)(c, p(vrs, *null_vr), nn, p(vals, *null_val))
                        }
                        Op::SetString { vals, .. } => {
                            strs = vals
                                .iter()
                                .map(|s| {
                                    CString::new(s.clone().unwrap_or_default()).unwrap_or_default()
                                })
                                .collect();
                            let ptrs: Vec<*const c_char> = vals
                                .iter()
                                .zip(&strs)
                                .map(|(v, c)| {
                                    if v.is_some() {
                                        c.as_ptr()
                                    } else {
                                        std::ptr::null()
                                    }
                                })
                                .collect();
                            (a.set_string)(c, p(vrs, *null_vr), nn, p(&ptrs, *null_val))
                        }
                        _ => ERROR,
                    }
                };
                let s = self.rec(func, s)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if settable_state(sh.st) && args_ok => Exp::Any,
                    _ => Exp::Error,
                };
                self.check(
                    func,
                    s,
                    exp,
                    &format!("state {st:?}, vrs {:?}", &vrs[..n.min(6)]),
                )?;
                if s == ERROR && exp == Exp::Error {
                    self.unchanged(i, before, func, "bad set arguments, variable or state")?;
                } else if s == ERROR {
                    // the model refused a valid value: nothing may have changed, else unknown
                    if before.is_some() && self.snap(i) != before {
                        self.set_shadow(i, UNKNOWN);
                    }
                } else if s == OK && exp == Exp::Any && known(st) && gettable(st) {
                    self.readback(i, op)?;
                }
            }
            Op::DoStep { i, t, h, no_prior } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let now = sh.map_or(0.0, |x| if x.time.is_nan() { 0.0 } else { x.time });
                let tc = match t {
                    Time::Now => now,
                    Time::Offset(d) => now + d.0,
                    Time::Abs(x) => x.0,
                };
                let h = h.0;
                let args_ok = h.is_finite()
                    && h > 0.0
                    && tc.is_finite()
                    && (tc - now).abs() <= 1e-9 * now.abs().max(1.0);
                let before = if args_ok { None } else { self.snap(i) };
                // SAFETY: plain values.
                let s = self.rec(func, unsafe { (a.do_step)(c, tc, h, *no_prior as c_int) })?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if sh.st == St::StepComplete && args_ok => Exp::Any,
                    _ => Exp::Error,
                };
                self.check(
                    func,
                    s,
                    exp,
                    &format!(
                        "state {:?}, t {tc:?} (instance at {now:?}), h {h:?}",
                        sh.map(|x| x.st)
                    ),
                )?;
                if let Some(mut sh) = sh {
                    if s == OK && known(sh.st) {
                        let want = tc + h;
                        let got = self.time_of(i);
                        if got != Some(want) {
                            return Err(fail("time", func, format!("OK step from {tc:?} by {h:?}: fmi2LastSuccessfulTime = {got:?}, expected {want:?}")));
                        }
                        sh.time = want;
                        self.set_shadow(i, sh);
                    } else if s == ERROR && exp == Exp::Error {
                        self.unchanged(i, before, func, "bad step arguments or state")?;
                    } else if s == ERROR && known(sh.st) {
                        sh.st = St::Error;
                        self.set_shadow(i, sh);
                    } else if s != OK {
                        self.set_shadow(i, UNKNOWN);
                    }
                }
            }
            Op::GetStatus {
                i,
                which,
                kind,
                null_out,
            } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let mut st_out: Status = -99;
                let mut r_out = f64::NAN;
                let mut i_out: c_int = -99;
                let mut s_out: *const c_char = std::ptr::null();
                let before = self.snap(i);
                // SAFETY: one writable element or NULL.
                let s = unsafe {
                    match which {
                        0 => (a.get_status)(
                            c,
                            *kind,
                            if *null_out {
                                std::ptr::null_mut()
                            } else {
                                &mut st_out
                            },
                        ),
                        1 => (a.get_real_status)(
                            c,
                            *kind,
                            if *null_out {
                                std::ptr::null_mut()
                            } else {
                                &mut r_out
                            },
                        ),
                        2 => (a.get_integer_status)(
                            c,
                            *kind,
                            if *null_out {
                                std::ptr::null_mut()
                            } else {
                                &mut i_out
                            },
                        ),
                        3 => (a.get_boolean_status)(
                            c,
                            *kind,
                            if *null_out {
                                std::ptr::null_mut()
                            } else {
                                &mut i_out
                            },
                        ),
                        _ => (a.get_string_status)(
                            c,
                            *kind,
                            if *null_out {
                                std::ptr::null_mut()
                            } else {
                                &mut s_out
                            },
                        ),
                    }
                };
                let s = self.rec(func, s)?;
                let answer = (*which == 1 && *kind == 2) || (*which == 3 && *kind == 3);
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if status_state(sh.st) && !null_out && answer => Exp::Ok,
                    Some(sh) if status_state(sh.st) && !null_out && (0..=3).contains(kind) => {
                        Exp::Any
                    }
                    _ => Exp::Error,
                };
                self.check(
                    func,
                    s,
                    exp,
                    &format!("state {:?}, kind {kind}", sh.map(|x| x.st)),
                )?;
                if exp == Exp::Any && sh.is_some_and(|x| known(x.st)) && s != DISCARD {
                    return Err(fail(
                        "status-query",
                        func,
                        format!(
                            "kind {kind} has no answer here but returned {}",
                            STATUS_NAMES[s as usize]
                        ),
                    ));
                }
                if s == OK {
                    if let Some(sh) = sh.filter(|x| known(x.st)) {
                        if *which == 1 && r_out.to_bits() != sh.time.to_bits() {
                            return Err(fail(
                                "time",
                                func,
                                format!(
                                    "fmi2LastSuccessfulTime = {r_out:?}, the fuzzer expects {:?}",
                                    sh.time
                                ),
                            ));
                        }
                        if *which == 3 && i_out != 0 {
                            return Err(fail(
                                "status-query",
                                func,
                                format!("fmi2Terminated = {i_out}"),
                            ));
                        }
                    }
                }
                if s != OK {
                    self.unchanged(i, before, func, "status query")?;
                }
            }
            Op::GetState { i, s, null_ptr } => {
                let (i, c, si) = (*i, self.comp(*i), *s);
                let sh = self.shadow(i);
                let mut ptr = self.states[si]
                    .as_ref()
                    .map_or(std::ptr::null_mut(), |x| x.ptr);
                // SAFETY: &mut ptr is writable; ptr NULL or a live state.
                let st = unsafe {
                    (a.get_state)(
                        c,
                        if *null_ptr {
                            std::ptr::null_mut()
                        } else {
                            &mut ptr
                        },
                    )
                };
                let st = self.rec(func, st)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(_) if *null_ptr => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ => Exp::Ok,
                };
                self.check(func, st, exp, "")?;
                if st == OK {
                    if ptr.is_null() {
                        return Err(fail(
                            "fmu-state",
                            func,
                            "fmi2OK but *FMUstate is NULL".into(),
                        ));
                    }
                    self.states[si] = Some(Saved {
                        ptr,
                        sh: sh.unwrap_or(UNKNOWN),
                    });
                }
            }
            Op::SetState { i, s } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let saved = self.states[*s].as_ref().map(|x| (x.ptr, x.sh));
                let before = self.snap(i);
                // SAFETY: NULL or a live state.
                let st = unsafe { (a.set_state)(c, saved.map_or(std::ptr::null_mut(), |x| x.0)) };
                let st = self.rec(func, st)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(_) if saved.is_none() => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ => Exp::Ok,
                };
                self.check(func, st, exp, "")?;
                if st == OK {
                    self.set_shadow(i, saved.map_or(UNKNOWN, |x| x.1));
                } else {
                    self.unchanged(i, before, func, "NULL state")?;
                }
            }
            Op::FreeState { i, s, null_ptr } => {
                let (i, c, si) = (*i, self.comp(*i), *s);
                let sh = self.shadow(i);
                let mut ptr = self.states[si]
                    .as_ref()
                    .map_or(std::ptr::null_mut(), |x| x.ptr);
                // SAFETY: &mut ptr writable; ptr NULL or live.
                let st = unsafe {
                    (a.free_state)(
                        c,
                        if *null_ptr {
                            std::ptr::null_mut()
                        } else {
                            &mut ptr
                        },
                    )
                };
                let st = self.rec(func, st)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(_) if *null_ptr => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ => Exp::Ok,
                };
                self.check(func, st, exp, "")?;
                if st == OK {
                    if !ptr.is_null() {
                        return Err(fail(
                            "fmu-state",
                            func,
                            "fmi2OK but *FMUstate was not set to NULL".into(),
                        ));
                    }
                    self.states[si] = None;
                }
            }
            Op::StateSize { i, s, null_size } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let ptr = self.states[*s]
                    .as_ref()
                    .map_or(std::ptr::null_mut(), |x| x.ptr);
                let mut size = 0usize;
                // SAFETY: &mut size writable or NULL.
                let st = unsafe {
                    (a.state_size)(
                        c,
                        ptr,
                        if *null_size {
                            std::ptr::null_mut()
                        } else {
                            &mut size
                        },
                    )
                };
                let st = self.rec(func, st)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(_) if *null_size || ptr.is_null() => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ => Exp::Ok,
                };
                self.check(func, st, exp, "")?;
                if st == OK && size < 32 {
                    return Err(fail(
                        "fmu-state",
                        func,
                        format!("size {size} is below the frame size"),
                    ));
                }
            }
            Op::Serialize {
                i,
                s,
                b,
                delta,
                null_buf,
            } => {
                let (i, c) = (*i, self.comp(*i));
                let sh = self.shadow(i);
                let saved = self.states[*s].as_ref().map(|x| (x.ptr, x.sh));
                let ptr = saved.map_or(std::ptr::null_mut(), |x| x.0);
                let mut need = 0usize;
                self.stats.oracle_calls += 1;
                // SAFETY: writable size.
                let ok_size = unsafe { (a.state_size)(c, ptr, &mut need) } == OK;
                let claim = (need as i64 + delta).clamp(0, 1 << 24) as usize;
                let mut buf = vec![0u8; claim];
                // SAFETY: buf has `claim` bytes (or NULL is passed).
                let st =
                    unsafe { (a.serialize)(c, ptr, pm(&mut buf, *null_buf) as *mut c_char, claim) };
                let st = self.rec(func, st)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(_) if ptr.is_null() || *null_buf || (ok_size && claim < need) => {
                        Exp::Error
                    }
                    Some(sh) if !known(sh.st) || !ok_size => Exp::Any,
                    _ => Exp::Ok,
                };
                self.check(
                    func,
                    st,
                    exp,
                    &format!("buffer {claim} bytes, state needs {need}"),
                )?;
                if st == OK {
                    buf.truncate(need);
                    self.bufs[*b] = Some(Buf {
                        bytes: buf,
                        sh: saved.map_or(UNKNOWN, |x| x.1),
                    });
                }
            }
            Op::Deserialize {
                i,
                b,
                s,
                m,
                null_ptr,
            } => {
                let (i, c, si) = (*i, self.comp(*i), *s);
                let sh = self.shadow(i);
                let (orig, bsh) = self.bufs[*b]
                    .as_ref()
                    .map_or((Vec::new(), UNKNOWN), |x| (x.bytes.clone(), x.sh));
                let (bytes, must_fail, clean) = mutate(&orig, m);
                let old = self.states[si].as_ref().map(|x| (x.ptr, x.sh));
                let mut ptr = old.map_or(std::ptr::null_mut(), |x| x.0);
                let (bp, n) = match m {
                    Mutation::Null => (std::ptr::null(), bytes.len().max(16)),
                    _ => (bytes.as_ptr(), bytes.len()),
                };
                // SAFETY: bp has n readable bytes (or is NULL); &mut ptr writable.
                let st = unsafe {
                    (a.deserialize)(
                        c,
                        bp as *const c_char,
                        n,
                        if *null_ptr {
                            std::ptr::null_mut()
                        } else {
                            &mut ptr
                        },
                    )
                };
                let st = self.rec(func, st)?;
                let exp = match sh {
                    None => Exp::Error,
                    Some(_) if *null_ptr || must_fail => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    _ if clean && !orig.is_empty() => Exp::Ok,
                    _ => Exp::Any,
                };
                self.check(
                    func,
                    st,
                    exp,
                    &format!("{} bytes after mutation {m:?}", bytes.len()),
                )?;
                if st == OK {
                    if ptr.is_null() {
                        return Err(fail(
                            "fmu-state",
                            func,
                            "fmi2OK but *FMUstate is NULL".into(),
                        ));
                    }
                    let sh = if clean { bsh } else { UNKNOWN };
                    self.states[si] = Some(Saved { ptr, sh });
                } else if let Some((p0, _)) = old {
                    if ptr != p0 {
                        return Err(fail(
                            "fmu-state",
                            func,
                            "fmi2Error but *FMUstate was changed".into(),
                        ));
                    }
                }
            }
            Op::Unsupported { i, which } => {
                let (i, c) = (*i, self.comp(*i));
                let before = self.snap(i);
                let null = std::ptr::null_mut();
                // SAFETY: the functions refuse without touching the (NULL, 0) arguments.
                let s = unsafe {
                    match which {
                        0 => (a.get_directional_derivative)(
                            c, null, 0, null, 0, null as _, null as _,
                        ),
                        1 => (a.set_real_input_derivatives)(c, null, 0, null as _, null as _),
                        2 => (a.get_real_output_derivatives)(c, null, 0, null as _, null as _),
                        3 => (a.enter_event_mode)(c),
                        4 => (a.set_time)(c, 0.0),
                        _ => (a.get_derivatives)(c, null as _, 0),
                    }
                };
                let s = self.rec(func, s)?;
                self.check(func, s, Exp::Error, "unsupported function")?;
                self.unchanged(i, before, func, "unsupported function")?;
            }
        }
        Ok(())
    }

    /// After an OK set: the values read back (last write wins).
    fn readback(&mut self, i: usize, op: &Op) -> Result<(), Failure> {
        let (c, a) = (self.comp(i), self.api());
        let mut want: BTreeMap<u32, f64> = BTreeMap::new();
        let kind = match op {
            Op::SetReal { vrs, vals, .. } => {
                vrs.iter().zip(vals).for_each(|(v, x)| {
                    want.insert(*v, x.0);
                });
                Kind::Real
            }
            Op::SetInteger { vrs, vals, .. } => {
                vrs.iter().zip(vals).for_each(|(v, x)| {
                    want.insert(*v, *x as f64);
                });
                Kind::Integer
            }
            Op::SetBoolean { vrs, vals, .. } => {
                vrs.iter().zip(vals).for_each(|(v, x)| {
                    want.insert(*v, (*x != 0) as i32 as f64);
                });
                Kind::Boolean
            }
            _ => return Ok(()),
        };
        let vrs: Vec<u32> = want.keys().copied().collect();
        let mut r = vec![0.0; vrs.len()];
        let mut n = vec![0; vrs.len()];
        self.stats.oracle_calls += 1;
        // SAFETY: arrays of vrs.len().
        let s = unsafe {
            match kind {
                Kind::Real => (a.get_real)(c, vrs.as_ptr(), vrs.len(), r.as_mut_ptr()),
                Kind::Integer => (a.get_integer)(c, vrs.as_ptr(), vrs.len(), n.as_mut_ptr()),
                _ => (a.get_boolean)(c, vrs.as_ptr(), vrs.len(), n.as_mut_ptr()),
            }
        };
        if s != OK {
            return Err(fail(
                "readback",
                op.function(),
                format!("get after an OK set returned {s}"),
            ));
        }
        for (k, v) in vrs.iter().enumerate() {
            let got = if kind == Kind::Real {
                r[k]
            } else {
                n[k] as f64
            };
            if got != want[v] {
                let name = self.f.md.typed(*v, kind).map_or("?", |x| x.name.as_str());
                return Err(fail(
                    "readback",
                    op.function(),
                    format!("'{name}' (vr {v}): set {:?}, read back {got:?}", want[v]),
                ));
            }
        }
        Ok(())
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

/// Apply a mutation: (bytes, the layer must refuse them, the bytes are the original).
pub fn mutate(orig: &[u8], m: &Mutation) -> (Vec<u8>, bool, bool) {
    let n = orig.len();
    let mut v = orig.to_vec();
    let fix_crc = |v: &mut Vec<u8>| {
        if v.len() >= 32 {
            let end = v.len() - 4;
            let crc = crc32fast::hash(&v[..end]);
            v[end..].copy_from_slice(&crc.to_le_bytes());
        }
    };
    match m {
        Mutation::None => (v, n == 0, true),
        Mutation::FlipBit { pos, bit } => {
            if n > 0 {
                v[pos % n] ^= 1 << (bit % 8);
            }
            (v, true, false)
        }
        Mutation::Truncate { len } => {
            let k = len % (n + 1);
            v.truncate(k);
            (v, k < n || n == 0, k == n)
        }
        Mutation::Extend { extra } => {
            v.extend_from_slice(extra);
            (v, true, extra.is_empty())
        }
        Mutation::Random { len, seed } => {
            use rand::{RngCore, SeedableRng};
            let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(*seed);
            let mut b = vec![0u8; *len];
            r.fill_bytes(&mut b);
            // random bytes starting with the frame magic "RSFMI2ST" are not random enough to count
            let must = !b.starts_with(b"RSFMI2ST");
            (b, must, false)
        }
        Mutation::FlipFixCrc { pos, bit } | Mutation::SetFixCrc { pos, value: bit } => {
            // payload = bytes 28 .. n-4 (fmi2/src/snapshot.rs frame: 28-byte header, CRC-32 trailer)
            if n > 32 {
                let k = 28 + pos % (n - 32);
                if matches!(m, Mutation::FlipFixCrc { .. }) {
                    v[k] ^= 1 << (bit % 8);
                } else {
                    v[k] = *bit;
                }
                fix_crc(&mut v);
            }
            let same = v == orig;
            (v, n == 0, same)
        }
        Mutation::Null => (v, true, false),
        Mutation::Empty => (Vec::new(), true, false),
    }
}
