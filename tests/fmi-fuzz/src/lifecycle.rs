//! `--lifecycle K`: K times instantiate, initialize, step, get/set/serialize/deserialize the
//! FMU state, reset, re-initialize, terminate and free -- the sequence run under valgrind
//! (`--leak-check=full`) to find leaks and invalid accesses. Every call must return fmi2OK.

use std::ffi::{c_void, CString};

use crate::api::*;
use crate::md::Kind;

fn ok(what: &str, s: Status) -> Result<(), String> {
    if s == OK {
        Ok(())
    } else {
        Err(format!("{what} returned {s}"))
    }
}

/// A valid value for input `v` at time t: a slow sine inside [min, max] around the start.
fn input_value(v: &crate::md::Var, t: f64) -> f64 {
    let lo = v.min.unwrap_or(-1.0);
    let hi = v.max.unwrap_or(1.0);
    let s = v.start.unwrap_or(0.0).clamp(lo, hi);
    let amp = 0.01 * (hi - lo).min(2.0);
    (s + amp * (2.0 * t).sin()).clamp(lo, hi)
}

/// Returns (calls, checksum of every output read): the checksum depends only on the FMU and
/// the arguments, so concurrent runs (`--threads`) must agree with each other.
pub fn run(f: &Fmu, iterations: usize, steps: usize) -> Result<(u64, u64), String> {
    let a = &f.api;
    let md = &f.md;
    let inputs: Vec<&crate::md::Var> = md
        .of(Kind::Real)
        .filter(|v| v.causality == "input")
        .collect();
    let in_vrs: Vec<u32> = inputs.iter().map(|v| v.vr).collect();
    let out_vrs: Vec<u32> = md
        .of(Kind::Real)
        .filter(|v| v.causality == "output")
        .map(|v| v.vr)
        .collect();
    // outputs that measure wall-clock time (the controller's solve_time) are not in the checksum
    let timed: Vec<bool> = md
        .of(Kind::Real)
        .filter(|v| v.causality == "output")
        .map(|v| v.name.contains("solve_time"))
        .collect();
    let name = CString::new("lifecycle").map_err(|e| e.to_string())?;
    let guid = CString::new(md.guid.clone()).map_err(|e| e.to_string())?;
    let res = CString::new(f.resource_uri.clone()).map_err(|e| e.to_string())?;
    let mut calls = 0u64;
    let mut sum = crc32fast::Hasher::new();
    for it in 0..iterations {
        let sink = Box::new(Sink {
            categories: md.categories.clone(),
            ..Default::default()
        });
        let cb = CCallbacks {
            logger: variadic_logger(),
            allocate: None,
            free: None,
            step_finished: None,
            env: &*sink as *const Sink as *mut c_void,
        };
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c =
            unsafe { (a.instantiate)(name.as_ptr(), 1, guid.as_ptr(), res.as_ptr(), &cb, 0, 1) };
        if c.is_null() {
            return Err(format!("iteration {it}: fmi2Instantiate returned NULL"));
        }
        let mut outs = vec![0.0; out_vrs.len()];
        let mut s1: *mut c_void = std::ptr::null_mut();
        let mut s2: *mut c_void = std::ptr::null_mut();
        let h = 0.01;
        // SAFETY: c is live; every array has the announced length.
        let r: Result<(), String> = (|| unsafe {
            ok(
                "fmi2SetDebugLogging",
                (a.set_debug_logging)(c, 1, 0, std::ptr::null()),
            )?;
            for round in 0..2 {
                ok(
                    "fmi2SetupExperiment",
                    (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
                )?;
                ok("fmi2EnterInitializationMode", (a.enter_init)(c))?;
                ok("fmi2ExitInitializationMode", (a.exit_init)(c))?;
                calls += 3;
                let n = if round == 0 { steps } else { 10 };
                let mut t = 0.0;
                for k in 0..n {
                    let vals: Vec<f64> = inputs.iter().map(|v| input_value(v, t)).collect();
                    ok(
                        "fmi2SetReal",
                        (a.set_real)(c, in_vrs.as_ptr(), in_vrs.len(), vals.as_ptr()),
                    )?;
                    ok("fmi2DoStep", (a.do_step)(c, t, h, 1))?;
                    t += h;
                    ok(
                        "fmi2GetReal",
                        (a.get_real)(c, out_vrs.as_ptr(), out_vrs.len(), outs.as_mut_ptr()),
                    )?;
                    calls += 3;
                    outs.iter()
                        .zip(&timed)
                        .filter(|(_, wall_clock)| !**wall_clock)
                        .for_each(|(x, _)| sum.update(&x.to_bits().to_le_bytes()));
                    if outs.iter().any(|x| !x.is_finite()) {
                        return Err(format!("non-finite output at t = {t}"));
                    }
                    if round == 0 && k % 100 == 0 {
                        ok("fmi2GetFMUstate", (a.get_state)(c, &mut s1))?;
                        calls += 1;
                    }
                    if round == 0 && k == n / 2 {
                        let mut size = 0usize;
                        ok(
                            "fmi2SerializedFMUstateSize",
                            (a.state_size)(c, s1, &mut size),
                        )?;
                        let mut buf = vec![0u8; size];
                        ok(
                            "fmi2SerializeFMUstate",
                            (a.serialize)(c, s1, buf.as_mut_ptr() as _, size),
                        )?;
                        ok(
                            "fmi2DeSerializeFMUstate",
                            (a.deserialize)(c, buf.as_ptr() as _, size, &mut s2),
                        )?;
                        ok("fmi2SetFMUstate", (a.set_state)(c, s2))?;
                        let mut t_state = 0.0;
                        ok("fmi2GetRealStatus", (a.get_real_status)(c, 2, &mut t_state))?;
                        calls += 5;
                        t = t_state;
                    }
                }
                if round == 0 {
                    ok("fmi2SetFMUstate", (a.set_state)(c, s1))?;
                    ok("fmi2FreeFMUstate", (a.free_state)(c, &mut s1))?;
                    ok("fmi2FreeFMUstate", (a.free_state)(c, &mut s2))?;
                    ok("fmi2Reset", (a.reset)(c))?;
                    calls += 4;
                }
            }
            ok("fmi2Terminate", (a.terminate)(c))?;
            calls += 1;
            Ok(())
        })();
        // SAFETY: live instance, freed once.
        unsafe { (a.free_instance)(c) };
        calls += 1;
        r.map_err(|e| format!("iteration {it}: {e}"))?;
        let violation = sink.violation.lock().ok().and_then(|v| v.clone());
        if let Some(m) = violation {
            return Err(format!("iteration {it}: logger protocol: {m}"));
        }
    }
    Ok((calls, sum.finalize() as u64))
}
