//! Logging: loggingOn, categories, errors always, messages never a format string.

use fmi2::cabi::*;
use fmi2::ffi::*;

use crate::harness::*;
use crate::toy::*;

fn infos(f: &Fmu) -> usize {
    f.msgs().iter().filter(|m| m.status == fmi2OK).count()
}

fn set_logging(f: &Fmu, on: bool, cats: &[&std::ffi::CStr]) -> fmi2Status {
    let ptrs: Vec<fmi2String> = cats.iter().map(|c| c.as_ptr()).collect();
    unsafe { fmi2SetDebugLogging(f.c, on as fmi2Boolean, ptrs.len(), ptrs.as_ptr()) }
}

#[test]
fn logging_off_sends_errors_only() {
    let f = Fmu::initialized("off", 0.0); // loggingOn = false
    assert_eq!(infos(&f), 0);
    f.expect_error(f.step(1.0, 0.1), &["currentCommunicationPoint"]);
}

#[test]
fn categories_filter_info_messages() {
    let f = Fmu::new_logging("cats", true);
    assert!(infos(&f) > 0);
    f.clear();
    // only warnings: info suppressed
    assert_eq!(set_logging(&f, true, &[c"logStatusWarning"]), fmi2OK);
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK) };
    assert_eq!(infos(&f), 0);
    // logEvents: the model's own info message arrives
    assert_eq!(set_logging(&f, true, &[c"logEvents"]), fmi2OK);
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK) };
    let m = f.msgs();
    assert!(
        m.iter()
            .any(|m| m.text == "Lag: initialized" && m.category == "logEvents"),
        "{m:?}"
    );
    // logAll and nCategories = 0 enable everything; loggingOn = false disables
    f.clear();
    assert_eq!(set_logging(&f, true, &[c"logAll"]), fmi2OK);
    unsafe { assert_eq!(fmi2Terminate(f.c), fmi2OK) };
    assert_eq!(infos(&f), 1);
    assert_eq!(set_logging(&f, false, &[]), fmi2OK);
    unsafe { assert_eq!(fmi2Reset(f.c), fmi2OK) };
    assert_eq!(infos(&f), 1);
    assert_eq!(set_logging(&f, true, &[]), fmi2OK);
    unsafe { assert_eq!(fmi2Reset(f.c), fmi2OK) };
    assert_eq!(infos(&f), 2);
}

#[test]
fn unknown_categories_are_refused_and_change_nothing() {
    let f = Fmu::new_logging("unknown", true);
    f.clear();
    f.expect_error(
        set_logging(&f, false, &[c"logEvents", c"logBogus"]),
        &["logBogus", "logEvents"],
    );
    // loggingOn is still true with all categories
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK) };
    assert_eq!(infos(&f), 1);
    f.expect_error(
        unsafe { fmi2SetDebugLogging(f.c, 1, 2, std::ptr::null()) },
        &["categories is NULL"],
    );
    let ptrs = [std::ptr::null()];
    f.expect_error(
        unsafe { fmi2SetDebugLogging(f.c, 1, 1, ptrs.as_ptr()) },
        &["NULL"],
    );
}

#[test]
fn percent_signs_in_messages_are_text() {
    // a name with printf directives must come through verbatim (the logger asserts fmt == "%s")
    let f = Fmu::new_logging("%s%n%d", true);
    f.expect_error(f.set_real(&[424242], &[1.0]), &["424242"]);
    assert!(f.msgs().is_empty());
    let f2 = Fmu::new_logging("%s%n%d", true);
    assert!(f2.msgs().iter().all(|m| m.name == "%s%n%d"));
    let _ = U;
}
