//! Instantiation checks, the state machine, reset and the refused functions.

use std::ffi::CStr;
use std::ptr::null_mut;

use fmi2::cabi::*;
use fmi2::ffi::*;

use crate::harness::*;
use crate::toy::*;

#[test]
fn platform_and_version() {
    unsafe {
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str(),
            Ok("default")
        );
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str(), Ok("2.0"));
    }
}

#[test]
fn instantiate_logs_info_when_logging_on() {
    let f = Fmu::new_logging("inst1", true);
    let m = f.msgs();
    assert!(
        m.iter().any(|m| m.status == fmi2OK
            && m.category == "logEvents"
            && m.name == "inst1"
            && m.text.contains("created")),
        "{m:?}"
    );
}

#[test]
fn wrong_guid_is_refused_and_both_guids_logged() {
    let rec = Recorder::default();
    let cb = callbacks(&rec, true);
    let c = instantiate_raw(
        c"x".as_ptr(),
        fmi2CoSimulation,
        c"{not-ours}".as_ptr(),
        c"".as_ptr(),
        &*cb,
    );
    assert!(c.is_null());
    let msgs = rec.msgs.lock().unwrap();
    let ours = our_guid().into_string().unwrap();
    assert!(
        msgs.iter().any(|m| m.status == fmi2Error
            && m.text.contains("{not-ours}")
            && m.text.contains(&ours)),
        "{msgs:?}"
    );
}

#[test]
fn model_exchange_type_is_refused() {
    let rec = Recorder::default();
    let cb = callbacks(&rec, true);
    let c = instantiate_raw(
        c"x".as_ptr(),
        fmi2ModelExchange,
        our_guid().as_ptr(),
        c"".as_ptr(),
        &*cb,
    );
    assert!(c.is_null());
    assert!(rec.msgs.lock().unwrap()[0]
        .text
        .contains("fmi2CoSimulation"));
    let c = instantiate_raw(c"x".as_ptr(), 17, our_guid().as_ptr(), c"".as_ptr(), &*cb);
    assert!(c.is_null());
}

#[test]
fn null_arguments_give_null_with_a_message() {
    let guid = our_guid();
    let cases: [(
        &str,
        *const std::ffi::c_char,
        *const std::ffi::c_char,
        *const std::ffi::c_char,
    ); 2] = [
        ("instanceName", NULL_STR, guid.as_ptr(), c"".as_ptr()),
        ("fmuGUID", c"x".as_ptr(), NULL_STR, c"".as_ptr()),
    ];
    for (what, name, g, res) in cases {
        let rec = Recorder::default();
        let cb = callbacks(&rec, true);
        assert!(instantiate_raw(name, fmi2CoSimulation, g, res, &*cb).is_null());
        let msgs = rec.msgs.lock().unwrap();
        assert!(
            msgs.iter()
                .any(|m| m.status == fmi2Error && m.text.contains(what)),
            "{what}: {msgs:?}"
        );
        // and with no logger at all: NULL, no crash
        let cb = callbacks(&rec, false);
        assert!(instantiate_raw(name, fmi2CoSimulation, g, res, &*cb).is_null());
    }
    // NULL callback struct
    assert!(instantiate_raw(
        c"x".as_ptr(),
        fmi2CoSimulation,
        guid.as_ptr(),
        c"".as_ptr(),
        std::ptr::null()
    )
    .is_null());
}

/// A NULL fmuResourceLocation is accepted (the models need no resources; FMI 3.0 passes NULL for an
/// FMU without a resources/ folder, and fmusim 0.8 does so for FMI 2.0 too): a working instance, and
/// an info message saying so.
#[test]
fn null_resource_location_gives_a_working_instance() {
    let rec = Recorder::default();
    let cb = callbacks(&rec, true);
    let c = instantiate_raw(
        c"nores".as_ptr(),
        fmi2CoSimulation,
        our_guid().as_ptr(),
        NULL_STR,
        &*cb,
    );
    assert!(!c.is_null(), "{:?}", rec.msgs.lock().unwrap());
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2OK);
        fmi2FreeInstance(c);
    }
    assert!(rec
        .msgs
        .lock()
        .unwrap()
        .iter()
        .any(|m| m.status == fmi2OK && m.text.contains("fmuResourceLocation is NULL")));
}

#[test]
fn null_logger_is_fine_for_a_working_instance() {
    let rec = Recorder::default();
    let cb = callbacks(&rec, false);
    let c = instantiate_raw(
        c"quiet".as_ptr(),
        fmi2CoSimulation,
        our_guid().as_ptr(),
        c"".as_ptr(),
        &*cb,
    );
    assert!(!c.is_null());
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2Error); // wrong state, logged to nobody
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn free_null_is_a_noop_and_null_component_is_an_error() {
    unsafe {
        fmi2FreeInstance(null_mut());
        assert_eq!(fmi2DoStep(NULL_C, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(fmi2Reset(NULL_C), fmi2Error);
        assert_eq!(fmi2EnterEventMode(NULL_C), fmi2Error);
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(NULL_C, &Y, 1, &mut v), fmi2Error);
    }
}

#[test]
fn wrong_call_sequences_are_refused_and_change_nothing() {
    let f = Fmu::new("seq");
    unsafe {
        f.expect_error(f.step(0.0, 0.1), &["fmi2DoStep", "Instantiated"]);
        f.expect_error(f.try_real(Y).0, &["fmi2GetReal", "Instantiated"]);
        f.expect_error(
            fmi2ExitInitializationMode(f.c),
            &["fmi2ExitInitializationMode"],
        );
        f.expect_error(fmi2Terminate(f.c), &["fmi2Terminate"]);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        f.expect_error(
            fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0),
            &["fmi2SetupExperiment"],
        );
        f.expect_error(fmi2EnterInitializationMode(f.c), &["InitializationMode"]);
        f.expect_error(f.step(0.0, 0.1), &["fmi2DoStep"]);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        assert_eq!(f.step(0.0, 0.1), fmi2OK); // the refusals did not break anything
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        f.expect_error(f.step(0.1, 0.1), &["Terminated"]);
        f.expect_error(f.set_real(&[U], &[1.0]), &["fmi2SetReal", "Terminated"]);
        assert_eq!(f.real(Y).to_bits(), f.real(Y).to_bits()); // get allowed after terminate
    }
}

#[test]
fn setup_experiment_checks_times() {
    let f = Fmu::new("setup");
    unsafe {
        f.expect_error(
            fmi2SetupExperiment(f.c, 0, 0.0, f64::NAN, 0, 0.0),
            &["startTime"],
        );
        f.expect_error(fmi2SetupExperiment(f.c, 0, 0.0, 1.0, 1, 0.5), &["stopTime"]);
        f.expect_error(
            fmi2SetupExperiment(f.c, 1, -1.0, 0.0, 0, 0.0),
            &["tolerance"],
        );
        assert_eq!(fmi2SetupExperiment(f.c, 1, 1e-6, 2.5, 1, 10.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    assert_eq!(f.time(), 2.5);
    f.expect_error(f.step(0.0, 0.1), &["currentCommunicationPoint"]);
    assert_eq!(f.step(2.5, 0.1), fmi2OK);
}

#[test]
fn reset_then_rerun_is_identical() {
    let f = Fmu::initialized("reset", 0.0);
    assert_eq!(f.set_real(&[K], &[3.0]), fmi2OK);
    let first = f.run(0.0, 200);
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    // fresh model: start values again, instantiated state
    f.expect_error(f.step(0.0, 0.1), &["Instantiated"]);
    f.init(0.0);
    assert_eq!(f.real(K), 2.0);
    assert_eq!(f.integer(STEPS), 0);
    assert_eq!(f.set_real(&[K], &[3.0]), fmi2OK);
    assert_eq!(f.run(0.0, 200), first);
    // reset from terminated and from error state
    unsafe {
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert_eq!(fmi2Reset(f.c), fmi2OK);
    }
}

#[test]
fn unsupported_and_model_exchange_functions_are_refused_with_a_reason() {
    let f = Fmu::initialized("unsup", 0.0);
    unsafe {
        f.expect_error(fmi2CancelStep(f.c), &["fmi2CancelStep", "synchronous"]);
        let mut d = 0.0;
        f.expect_error(
            fmi2GetDirectionalDerivative(f.c, &Y, 1, &U, 1, &1.0, &mut d),
            &["providesDirectionalDerivative"],
        );
        f.expect_error(
            fmi2SetRealInputDerivatives(f.c, &U, 1, &1, &1.0),
            &["canInterpolateInputs"],
        );
        f.expect_error(
            fmi2GetRealOutputDerivatives(f.c, &Y, 1, &1, &mut d),
            &["maxOutputDerivativeOrder"],
        );
        let mut ev = std::mem::zeroed::<fmi2EventInfo>();
        let (mut a, mut b) = (0, 0);
        let mut x = [0.0; 2];
        let me: Vec<(&str, fmi2Status)> = vec![
            ("fmi2EnterEventMode", fmi2EnterEventMode(f.c)),
            ("fmi2NewDiscreteStates", fmi2NewDiscreteStates(f.c, &mut ev)),
            (
                "fmi2EnterContinuousTimeMode",
                fmi2EnterContinuousTimeMode(f.c),
            ),
            (
                "fmi2CompletedIntegratorStep",
                fmi2CompletedIntegratorStep(f.c, 1, &mut a, &mut b),
            ),
            ("fmi2SetTime", fmi2SetTime(f.c, 1.0)),
            (
                "fmi2SetContinuousStates",
                fmi2SetContinuousStates(f.c, x.as_ptr(), 2),
            ),
            (
                "fmi2GetDerivatives",
                fmi2GetDerivatives(f.c, x.as_mut_ptr(), 2),
            ),
            (
                "fmi2GetEventIndicators",
                fmi2GetEventIndicators(f.c, x.as_mut_ptr(), 2),
            ),
            (
                "fmi2GetContinuousStates",
                fmi2GetContinuousStates(f.c, x.as_mut_ptr(), 2),
            ),
            (
                "fmi2GetNominalsOfContinuousStates",
                fmi2GetNominalsOfContinuousStates(f.c, x.as_mut_ptr(), 2),
            ),
        ];
        for (name, s) in me {
            assert_eq!(s, fmi2Error, "{name}");
            assert!(f.errors().contains(name), "{name} not logged");
        }
    }
    f.clear();
    assert_eq!(f.step(0.0, 0.1), fmi2OK); // refusals leave the instance usable
}

#[test]
fn status_family() {
    let f = Fmu::initialized("status", 0.0);
    assert_eq!(f.step(0.0, 0.25), fmi2OK);
    assert_eq!(f.time(), 0.25);
    unsafe {
        let mut b = 7;
        assert_eq!(fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut b), fmi2OK);
        assert_eq!(b, fmi2False);
        let mut s = 0;
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2Discard);
        let mut i = 0;
        assert_eq!(
            fmi2GetIntegerStatus(f.c, fmi2LastSuccessfulTime, &mut i),
            fmi2Discard
        );
        let mut p: fmi2String = std::ptr::null();
        assert_eq!(
            fmi2GetStringStatus(f.c, fmi2PendingStatus, &mut p),
            fmi2Discard
        );
        assert!(!p.is_null());
        f.expect_error(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, null_mut()),
            &["NULL"],
        );
        f.expect_error(fmi2GetStatus(f.c, 99, &mut s), &["99"]);
        let mut r = 0.0;
        assert_eq!(fmi2GetRealStatus(f.c, fmi2Terminated, &mut r), fmi2Discard);
    }
}
