//! FMU-state ops (get/set/free/size/serialize/deserialize) and byte mutations.

use std::ffi::c_char;

use super::*;
use crate::api::*;
use crate::ops::*;

impl Exec<'_> {
    /// Calls `fmi2GetFMUstate` or `fmi2FreeFMUstate` (the same C signature) on instance `i` with
    /// slot `si`'s state pointer (or a NULL `FMUstate*` if `null_ptr`), records the status and checks
    /// it against the expectation both share: error without an instance or with a NULL pointer,
    /// anything in an unknown machine state, OK otherwise. Returns the status and the pointer as the
    /// FMU left it.
    fn state_ptr_call(
        &mut self,
        f: unsafe extern "C" fn(Comp, *mut *mut c_void) -> Status,
        func: &str,
        i: usize,
        si: usize,
        null_ptr: bool,
    ) -> Result<(Status, *mut c_void), Failure> {
        let c = self.comp(i);
        let sh = self.shadow(i);
        let mut ptr = self.states[si]
            .as_ref()
            .map_or(std::ptr::null_mut(), |x| x.ptr);
        let arg = if null_ptr {
            std::ptr::null_mut()
        } else {
            &mut ptr as *mut *mut c_void
        };
        // SAFETY: `arg` is NULL or points to `ptr`, which is NULL or a live state of this FMU.
        let st = unsafe { f(c, arg) };
        let st = self.rec(func, st)?;
        let exp = match sh {
            None => Exp::Error,
            Some(_) if null_ptr => Exp::Error,
            Some(sh) if !known(sh.st) => Exp::Any,
            _ => Exp::Ok,
        };
        self.check(func, st, exp, "")?;
        Ok((st, ptr))
    }

    /// The FMU-state ops.
    pub(super) fn run_fmu_state(&mut self, op: &Op) -> Result<(), Failure> {
        let a = self.api();
        let func = op.function();
        match op {
            Op::GetState { i, s, null_ptr } => {
                let (i, si) = (*i, *s);
                let sh = self.shadow(i);
                let (st, ptr) = self.state_ptr_call(a.get_state, func, i, si, *null_ptr)?;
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
                let (i, si) = (*i, *s);
                let (st, ptr) = self.state_ptr_call(a.free_state, func, i, si, *null_ptr)?;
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
            _ => {}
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
