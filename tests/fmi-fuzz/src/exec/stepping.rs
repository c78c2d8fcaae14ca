//! fmi2DoStep, the fmi2GetStatus family and the unsupported functions.

use std::ffi::{c_char, c_int};

use super::*;
use crate::api::*;
use crate::ops::*;

impl Exec<'_> {
    /// Steps, status queries and refused functions.
    pub(super) fn run_stepping(&mut self, op: &Op) -> Result<(), Failure> {
        let a = self.api();
        let func = op.function();
        match op {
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
                let before = self.snap(i);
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
                        // A refused step (e.g. above the model's largest step size) and a
                        // failed one (restored to the state before the step, instance in
                        // the error state) both leave every value unchanged; a probe tells
                        // which state the instance is in.
                        self.unchanged(i, before, func, "refused or failed step")?;
                        sh.st = match self.probe_settable(i) {
                            Some(true) => St::StepComplete,
                            Some(false) => St::Error,
                            None => St::Unknown,
                        };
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
            _ => {}
        }
        Ok(())
    }
}
