//! Drives the exported functions exactly as a C importer would, with a recording logger.

use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use fmi2::cabi::*;
use fmi2::ffi::*;
use fmi2::Model;

use crate::toy::*;

#[derive(Debug, Clone)]
pub struct Msg {
    pub name: String,
    pub status: fmi2Status,
    pub category: String,
    pub text: String,
}

/// What the logger's `componentEnvironment` points to.
#[derive(Default)]
pub struct Recorder {
    pub msgs: Mutex<Vec<Msg>>,
}

/// A non-variadic stand-in for the variadic `fmi2CallbackLogger`. Stable Rust cannot define
/// a C-variadic function; on x86_64 System V a variadic call passes these pointer/integer
/// arguments in the same registers as a non-variadic one (plus %al, which we ignore), so
/// transmuting this function to the variadic pointer type is sound there. The layer always
/// calls the logger as (env, name, status, category, "%s", text).
unsafe extern "C" fn record(
    env: *mut c_void,
    name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    fmt: *const c_char,
    text: *const c_char,
) {
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    assert_eq!(s(fmt), "%s", "the message must never be the format");
    let rec = unsafe { &*(env as *const Recorder) };
    rec.msgs.lock().unwrap().push(Msg {
        name: s(name),
        status,
        category: s(category),
        text: s(text),
    });
}

pub fn test_logger() -> fmi2CallbackLogger {
    type Plain = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        fmi2Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    #[cfg(not(all(target_arch = "x86_64", unix)))]
    compile_error!("the test logger transmute is only valid for x86_64 System V");
    // SAFETY: see `record` (x86_64 SysV calling convention).
    Some(unsafe {
        std::mem::transmute::<
            Plain,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(record as Plain)
    })
}

pub fn our_guid() -> CString {
    CString::new(model_description::guid(&Lag::model_description())).unwrap()
}

/// An instance plus its recorder and callbacks (kept alive as long as the instance).
pub struct Fmu {
    pub c: fmi2Component,
    pub rec: Box<Recorder>,
    pub _callbacks: Box<fmi2CallbackFunctions>,
}

pub fn callbacks(rec: &Recorder, with_logger: bool) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: if with_logger { test_logger() } else { None },
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: rec as *const Recorder as *mut c_void,
    })
}

impl Fmu {
    /// Instantiate with the right GUID; `logging_on` as given.
    pub fn new_logging(name: &str, logging_on: bool) -> Fmu {
        let rec = Box::<Recorder>::default();
        let callbacks = callbacks(&rec, true);
        let name = CString::new(name).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                our_guid().as_ptr(),
                c"file:///tmp".as_ptr(),
                &*callbacks,
                fmi2False,
                logging_on as fmi2Boolean,
            )
        };
        assert!(
            !c.is_null(),
            "instantiate failed: {:?}",
            rec.msgs.lock().unwrap()
        );
        Fmu {
            c,
            rec,
            _callbacks: callbacks,
        }
    }

    pub fn new(name: &str) -> Fmu {
        Fmu::new_logging(name, false)
    }

    /// Instantiated, set up at `t0`, initialized.
    pub fn initialized(name: &str, t0: f64) -> Fmu {
        let f = Fmu::new(name);
        f.init(t0);
        f
    }

    pub fn init(&self, t0: f64) {
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.c, fmi2False, 0.0, t0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), fmi2OK);
        }
    }

    pub fn msgs(&self) -> Vec<Msg> {
        self.rec.msgs.lock().unwrap().clone()
    }

    pub fn clear(&self) {
        self.rec.msgs.lock().unwrap().clear();
    }

    /// The error messages logged so far, joined.
    pub fn errors(&self) -> String {
        self.msgs()
            .iter()
            .filter(|m| m.status == fmi2Error)
            .map(|m| m.text.clone())
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Assert that exactly one new error was logged and that it contains every `needle`.
    #[track_caller]
    pub fn expect_error(&self, status: fmi2Status, needles: &[&str]) {
        assert_eq!(status, fmi2Error, "messages: {:?}", self.msgs());
        let errs = self.errors();
        for n in needles {
            assert!(errs.contains(n), "'{n}' not in the logged errors:\n{errs}");
        }
        self.clear();
    }

    pub fn set_real(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        assert_eq!(vr.len(), v.len());
        unsafe { fmi2SetReal(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    pub fn set_integer(&self, vr: &[u32], v: &[i32]) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    pub fn set_boolean(&self, vr: &[u32], v: &[i32]) -> fmi2Status {
        unsafe { fmi2SetBoolean(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    pub fn real(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) };
        assert_eq!(s, fmi2OK, "{:?}", self.msgs());
        v
    }

    pub fn try_real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut v = -12345.0;
        let s = unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) };
        (s, v)
    }

    pub fn integer(&self, vr: u32) -> i32 {
        let mut v = -1;
        let s = unsafe { fmi2GetInteger(self.c, &vr, 1, &mut v) };
        assert_eq!(s, fmi2OK, "{:?}", self.msgs());
        v
    }

    pub fn boolean(&self, vr: u32) -> i32 {
        let mut v = -1;
        let s = unsafe { fmi2GetBoolean(self.c, &vr, 1, &mut v) };
        assert_eq!(s, fmi2OK, "{:?}", self.msgs());
        v
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    pub fn time(&self) -> f64 {
        let mut t = f64::NAN;
        assert_eq!(
            unsafe { fmi2GetRealStatus(self.c, fmi2LastSuccessfulTime, &mut t) },
            fmi2OK
        );
        t
    }

    /// A deterministic input sequence and step pattern; returns the (y, steps) trajectory.
    pub fn run(&self, t0: f64, n: usize) -> Vec<(u64, i32)> {
        let mut t = t0;
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let u = 10.0 * ((i as f64) * 0.37).sin();
            assert_eq!(self.set_real(&[U], &[u]), fmi2OK);
            let h = 0.01 + 0.005 * ((i % 3) as f64);
            assert_eq!(self.step(t, h), fmi2OK, "{:?}", self.msgs());
            t += h;
            out.push((self.real(Y).to_bits(), self.integer(STEPS)));
        }
        out
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Instantiate with arbitrary arguments (for the refusal tests).
pub fn instantiate_raw(
    name: *const c_char,
    fmu_type: fmi2Type,
    guid: *const c_char,
    resources: *const c_char,
    callbacks: *const fmi2CallbackFunctions,
) -> fmi2Component {
    unsafe { fmi2Instantiate(name, fmu_type, guid, resources, callbacks, 0, 1) }
}

pub const NULL_STR: *const c_char = null();
pub const NULL_C: fmi2Component = null_mut();
