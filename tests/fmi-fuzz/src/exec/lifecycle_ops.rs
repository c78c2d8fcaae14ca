//! Instantiate, free, logging setup, experiment setup, mode changes, reset, info.

use std::ffi::{c_char, c_int, c_void, CStr, CString};

use super::*;
use crate::api::*;
use crate::ops::*;

impl Exec<'_> {
    /// Instantiation, free, logging and mode-change ops.
    pub(super) fn run_lifecycle(&mut self, op: &Op) -> Result<(), Failure> {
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
                // a NULL fmuResourceLocation is accepted (the models need no resources)
                let valid = name.is_some()
                    && *guid == Guid::Good
                    && *fmu_type == 1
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
            _ => {}
        }
        Ok(())
    }
}
