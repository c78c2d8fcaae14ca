//! A binary that links two exported models (as `packaging` links both FMU crates): it links
//! without duplicate symbols, and its C functions refuse to pick a model.

#[path = "abi/toy.rs"]
mod toy;

use fmi2::cabi::*;
use fmi2::ffi::*;
use fmi2::Model;

/// A second model type: the toy under another name.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Other(toy::Lag);

impl Model for Other {
    fn model_description() -> model_description::ModelDescription {
        let mut md = toy::Lag::model_description();
        md.model_identifier = "Other";
        md
    }
    fn new(info: &fmi2::InstanceInfo) -> Self {
        Other(toy::Lag::new(info))
    }
    fn get_real(&self, vr: u32) -> Option<f64> {
        self.0.get_real(vr)
    }
    fn set_real(&mut self, vr: u32, value: f64) -> fmi2::ModelResult {
        self.0.set_real(vr, value)
    }
    fn exit_initialization(&mut self, t: f64, log: &mut dyn fmi2::Logger) -> fmi2::ModelResult {
        self.0.exit_initialization(t, log)
    }
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn fmi2::Logger) -> fmi2::ModelResult {
        self.0.do_step(t, h, log)
    }
}

fmi2::export_fmu!(Other);

#[test]
fn two_models_in_one_binary_serve_no_c_calls() {
    assert!(matches!(
        fmi2::exports::registered(),
        fmi2::exports::Registered::Several
    ));
    let functions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid =
        std::ffi::CString::new(model_description::guid(&Other::model_description())).unwrap();
    unsafe {
        let c = fmi2Instantiate(
            c"x".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &functions,
            0,
            1,
        );
        assert!(c.is_null());
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1.0, 0), fmi2Error);
        fmi2FreeInstance(std::ptr::null_mut());
    }
    // the Rust side of both models is unaffected
    assert_ne!(
        model_description::guid(&Other::model_description()),
        model_description::guid(&toy::Lag::model_description())
    );
}
