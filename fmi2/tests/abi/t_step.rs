//! fmi2DoStep: argument checks, analytic response, model failures and panics.

use fmi2::cabi::*;
use fmi2::ffi::*;

use crate::harness::*;
use crate::toy::*;

#[test]
fn step_response_matches_the_analytic_solution() {
    // T y' = K u - y, y(0) = 0, u = 3 from t = 0: y(t) = K u (1 - exp(-t/T)).
    let f = Fmu::new("analytic");
    assert_eq!(f.set_real(&[T, K, U], &[0.4, 1.5, 3.0]), fmi2OK);
    f.init(0.0);
    let mut t = 0.0;
    for i in 0..300 {
        let h = [0.001, 0.013, 0.007][i % 3]; // variable step size
        assert_eq!(f.step(t, h), fmi2OK);
        t += h;
        let exact = 1.5 * 3.0 * (1.0 - (-t / 0.4f64).exp());
        assert!(
            (f.real(Y) - exact).abs() < 1e-12,
            "t={t}: {} vs {exact}",
            f.real(Y)
        );
    }
    assert_eq!(f.integer(STEPS), 300);
}

#[test]
fn bad_step_sizes_and_communication_points_are_refused() {
    let f = Fmu::initialized("h", 0.0);
    assert_eq!(f.set_real(&[U], &[1.0]), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    let y = f.real(Y);
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY, -0.0] {
        f.expect_error(f.step(0.1, h), &["communicationStepSize", &format!("{h}")]);
    }
    // Beyond the model's max_step_size (1000 s for the toy): refused before the model runs.
    for h in [1000.5, 1e300] {
        f.expect_error(f.step(0.1, h), &["exceeds this model's largest step"]);
    }
    for t in [f64::NAN, f64::INFINITY] {
        f.expect_error(f.step(t, 0.1), &["currentCommunicationPoint"]);
    }
    f.expect_error(f.step(0.2, 0.1), &["currentCommunicationPoint 0.2", "0.1"]);
    f.expect_error(f.step(0.0, 0.1), &["currentCommunicationPoint 0"]);
    f.expect_error(f.step(0.1 + 1e-6, 0.1), &["currentCommunicationPoint"]);
    // nothing changed, and the instance is not in the error state
    assert_eq!((f.real(Y), f.time(), f.integer(STEPS)), (y, 0.1, 1));
    // a rounding difference far below the tolerance is accepted; the next point is t + h
    assert_eq!(f.step(0.1 + 1e-13, 0.1), fmi2OK);
    assert_eq!(f.time(), 0.1 + 1e-13 + 0.1);
    // the largest step itself is accepted
    assert_eq!(f.step(f.time(), 1000.0), fmi2OK);
}

#[test]
fn a_non_finite_output_fails_the_step_and_keeps_the_previous_outputs() {
    let f = Fmu::initialized("nan", 0.0);
    assert_eq!(f.set_real(&[U], &[1.0]), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    let (y, n) = (f.real(Y), f.integer(STEPS));
    assert_eq!(f.set_integer(&[FAULT], &[2]), fmi2OK);
    f.expect_error(f.step(0.1, 0.1), &["output 'y'", "NaN", "error state"]);
    // previous outputs kept (model restored, including its step counter), never NaN
    assert_eq!((f.real(Y), f.integer(STEPS), f.time()), (y, n, 0.1));
    // error state: stepping and setting refused, reset leads out
    f.expect_error(f.step(0.1, 0.1), &["Error"]);
    f.expect_error(f.set_real(&[U], &[0.0]), &["Error"]);
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
}

#[test]
fn a_model_error_fails_the_step() {
    let f = Fmu::initialized("err", 0.0);
    assert_eq!(f.set_integer(&[FAULT], &[3]), fmi2OK);
    f.expect_error(f.step(0.0, 0.1), &["deliberate failure", "error state"]);
    assert_eq!(f.integer(STEPS), 0);
}

#[test]
fn a_panicking_model_does_not_abort_the_process() {
    let f = Fmu::initialized("panic", 0.0);
    assert_eq!(f.set_real(&[U], &[2.0]), fmi2OK);
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    let y = f.real(Y);
    assert_eq!(f.set_integer(&[FAULT], &[1]), fmi2OK);
    f.expect_error(
        f.step(0.5, 0.5),
        &["panicked", "deliberate panic in do_step at t = 0.5"],
    );
    assert_eq!((f.real(Y), f.integer(STEPS)), (y, 1)); // restored
    f.expect_error(f.step(0.5, 0.5), &["Error"]);
    // an FMU state taken before leads out of the error state too
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    f.init(0.0);
    assert_eq!(f.set_real(&[U], &[2.0]), fmi2OK);
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    assert_eq!(f.real(Y), y);
}
