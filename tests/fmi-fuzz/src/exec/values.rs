//! fmi2Get*/fmi2Set* ops and the read-back check after an OK set.

use std::collections::BTreeMap;
use std::ffi::{c_char, CString};

use super::*;
use crate::api::*;
use crate::md::Kind;
use crate::ops::*;

impl Exec<'_> {
    /// The typed get and set ops.
    pub(super) fn run_values(&mut self, op: &Op) -> Result<(), Failure> {
        let a = self.api();
        let func = op.function();
        match op {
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
                // An output (or calculated parameter) read in Initialization Mode is computed from
                // an initialized copy of the model with the current parameters; parameters that
                // exit_initialization refuses (say Hc > Hp) make that read fail as exit_initialization
                // itself will: fmi2Error is then the FMU's honest answer, so either status is valid.
                let computed_in_init = vrs.iter().any(|&v| {
                    self.f.md.typed(v, kind).is_some_and(|var| {
                        matches!(var.causality.as_str(), "output" | "calculatedParameter")
                    })
                });
                let exp = match sh {
                    None => Exp::Error,
                    Some(sh) if !known(sh.st) => Exp::Any,
                    Some(sh) if sh.st == St::Init && args_ok && computed_in_init => Exp::Any,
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
            _ => {}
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
}
