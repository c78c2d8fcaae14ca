//! The generic layer with misbehaving models (called through `fmi2::api` directly, since
//! the exported symbols of this test binary belong to the toy model).

use std::ffi::CString;
use std::ptr::null_mut;

use fmi2::cabi::*;
use fmi2::ffi::*;
use fmi2::{api, InstanceInfo, Logger, Model, ModelInfo, ModelResult, SharedInfo};
use model_description::ModelDescription;
use serde::{Deserialize, Serialize, Serializer};

use crate::harness::*;
use crate::toy::{Lag, Y};

/// Where the model misbehaves, chosen by the instance name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Where {
    Nowhere,
    New,
    Get,
    Clone,
    Serialize,
    Drop,
}

#[derive(Debug, Deserialize)]
struct Faulty {
    at: Where,
    y: f64,
    /// Only the instance made by `new` panics when dropped (clones do not).
    #[serde(skip)]
    armed: bool,
}

impl Drop for Faulty {
    fn drop(&mut self) {
        if self.at == Where::Drop && self.armed && !std::thread::panicking() {
            panic!("deliberate panic in drop");
        }
    }
}

impl Clone for Faulty {
    fn clone(&self) -> Self {
        assert!(self.at != Where::Clone, "deliberate panic in clone");
        Faulty {
            at: self.at,
            y: self.y,
            armed: false,
        }
    }
}

impl Serialize for Faulty {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        assert!(self.at != Where::Serialize, "deliberate panic in serialize");
        (self.at, self.y).serialize(s)
    }
}

impl Model for Faulty {
    fn model_description() -> ModelDescription {
        let mut md = Lag::model_description();
        md.model_identifier = "Faulty";
        md
    }
    fn new(info: &InstanceInfo) -> Self {
        let at = match info.instance_name.as_str() {
            "new" => panic!("deliberate panic in new"),
            "get" => Where::Get,
            "clone" => Where::Clone,
            "serialize" => Where::Serialize,
            "drop" => Where::Drop,
            _ => Where::Nowhere,
        };
        Faulty {
            at,
            y: 0.5,
            armed: true,
        }
    }
    fn get_real(&self, vr: u32) -> Option<f64> {
        assert!(self.at != Where::Get, "deliberate panic in get_real");
        Some(if vr == Y { self.y } else { 1.0 })
    }
    fn set_real(&mut self, _vr: u32, _value: f64) -> ModelResult {
        Ok(())
    }
    fn exit_initialization(&mut self, _t: f64, _log: &mut dyn Logger) -> ModelResult {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Logger) -> ModelResult {
        self.y += h;
        Ok(())
    }
}

fn faulty_md() -> ModelInfo {
    ModelInfo::new(Faulty::model_description())
}
static FAULTY_INFO: SharedInfo = SharedInfo::new(faulty_md);

fn dup_md() -> ModelInfo {
    let mut md = Lag::model_description();
    md.variables[1].value_reference = md.variables[0].value_reference;
    ModelInfo::new(md)
}
static DUP_INFO: SharedInfo = SharedInfo::new(dup_md);

fn make(info: &'static SharedInfo, name: &str, rec: &Recorder) -> fmi2Component {
    let cb = callbacks(rec, true);
    let name = CString::new(name).unwrap();
    let guid = CString::new(info.acquire().guid.clone()).unwrap();
    unsafe {
        api::instantiate::<Faulty>(
            info,
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &*cb,
            0,
            0,
        )
    }
}

fn errors(rec: &Recorder) -> String {
    let m = rec.msgs.lock().unwrap();
    let all: Vec<String> = m.iter().map(|m| m.text.clone()).collect();
    all.join("\n")
}

unsafe fn init(c: fmi2Component) {
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Faulty>(c), fmi2OK);
        assert_eq!(api::exit_initialization_mode::<Faulty>(c), fmi2OK);
    }
}

#[test]
fn a_panic_in_new_gives_null() {
    let rec = Recorder::default();
    assert!(make(&FAULTY_INFO, "new", &rec).is_null());
    assert!(
        errors(&rec).contains("deliberate panic in new"),
        "{}",
        errors(&rec)
    );
}

#[test]
fn an_invalid_table_refuses_instantiation() {
    let rec = Recorder::default();
    assert!(make(&DUP_INFO, "x", &rec).is_null());
    assert!(
        errors(&rec).contains("used by both 'u' and 'y'"),
        "{}",
        errors(&rec)
    );
}

#[test]
fn a_panic_in_a_getter_is_an_error_state() {
    let rec = Recorder::default();
    let c = make(&FAULTY_INFO, "get", &rec);
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Faulty>(c), fmi2OK);
        // exit checks the outputs, so the getter panics there
        assert_eq!(api::exit_initialization_mode::<Faulty>(c), fmi2Error);
        assert!(errors(&rec).contains("deliberate panic in get_real"));
        let mut v = 0.0;
        assert_eq!(api::get_real::<Faulty>(c, &Y, 1, &mut v), fmi2Error);
        assert_eq!(api::reset::<Faulty>(c), fmi2OK); // still alive
        api::free_instance::<Faulty>(c);
    }
}

#[test]
fn a_panic_in_clone_fails_the_step_and_get_state() {
    let rec = Recorder::default();
    let c = make(&FAULTY_INFO, "clone", &rec);
    unsafe {
        init(c);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(api::get_fmu_state::<Faulty>(c, &mut s), fmi2Error);
        assert!(s.is_null());
        assert_eq!(api::do_step::<Faulty>(c, 0.0, 0.1, 0), fmi2Error);
        assert!(errors(&rec).contains("deliberate panic in clone"));
        let mut v = 0.0;
        assert_eq!(api::get_real::<Faulty>(c, &Y, 1, &mut v), fmi2OK);
        assert_eq!(v, 0.5); // the step never ran
        api::free_instance::<Faulty>(c);
    }
}

#[test]
fn a_panic_in_serialize_is_an_error_not_an_abort() {
    let rec = Recorder::default();
    let c = make(&FAULTY_INFO, "serialize", &rec);
    unsafe {
        init(c);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(api::get_fmu_state::<Faulty>(c, &mut s), fmi2OK);
        let mut n = 0usize;
        assert_eq!(
            api::serialized_fmu_state_size::<Faulty>(c, s, &mut n),
            fmi2Error
        );
        assert!(errors(&rec).contains("deliberate panic in serialize"));
        assert_eq!(api::do_step::<Faulty>(c, 0.0, 0.1, 0), fmi2OK);
        assert_eq!(api::free_fmu_state::<Faulty>(c, &mut s), fmi2OK);
        api::free_instance::<Faulty>(c);
    }
}

#[test]
fn a_state_of_another_fmu_is_rejected() {
    // serialized by the toy (Lag), offered to Faulty (same variables, other GUID)
    let f = Fmu::initialized("lag", 0.0);
    let mut s: fmi2FMUstate = null_mut();
    let mut n = 0usize;
    let bytes = unsafe {
        assert_eq!(fmi2GetFMUstate(f.c, &mut s), fmi2OK);
        assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut n), fmi2OK);
        let mut b = vec![0u8; n];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, b.as_mut_ptr() as *mut fmi2Byte, n),
            fmi2OK
        );
        fmi2FreeFMUstate(f.c, &mut s);
        b
    };
    let rec = Recorder::default();
    let c = make(&FAULTY_INFO, "other", &rec);
    unsafe {
        let mut p: fmi2FMUstate = null_mut();
        let st =
            api::deserialize_fmu_state::<Faulty>(c, bytes.as_ptr() as *const fmi2Byte, n, &mut p);
        assert_eq!(st, fmi2Error);
        assert!(p.is_null());
        assert!(errors(&rec).contains("another FMU"), "{}", errors(&rec));
        api::free_instance::<Faulty>(c);
    }
}

#[test]
fn a_panic_outside_a_guarded_model_call_makes_the_instance_fatal_not_the_process() {
    // SetFMUstate drops the current model outside the model guards: the layer's own barrier
    // catches the panic, answers fmi2Fatal and refuses everything afterwards.
    let rec = Recorder::default();
    let c = make(&FAULTY_INFO, "drop", &rec);
    unsafe {
        init(c);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(api::get_fmu_state::<Faulty>(c, &mut s), fmi2OK);
        assert_eq!(api::set_fmu_state::<Faulty>(c, s), fmi2Fatal);
        assert!(
            errors(&rec).contains("deliberate panic in drop"),
            "{}",
            errors(&rec)
        );
        assert_eq!(api::do_step::<Faulty>(c, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(api::reset::<Faulty>(c), fmi2Error);
        assert!(errors(&rec).contains("state Fatal"));
        api::free_instance::<Faulty>(c);
    }
}
