//! Get/set checks: NULLs, value references, types, causality/variability, NaN/inf, min/max.

use std::ptr::{null, null_mut};

use fmi2::cabi::*;
use fmi2::ffi::*;

use crate::harness::*;
use crate::toy::*;

#[test]
fn null_arrays_are_refused_unless_empty() {
    let f = Fmu::initialized("nulls", 0.0);
    unsafe {
        let v = [1.0];
        f.expect_error(fmi2SetReal(f.c, null(), 1, v.as_ptr()), &["vr is NULL"]);
        f.expect_error(fmi2SetReal(f.c, &U, 1, null()), &["value is NULL"]);
        let mut out = 0.0;
        f.expect_error(fmi2GetReal(f.c, null(), 1, &mut out), &["vr is NULL"]);
        f.expect_error(fmi2GetReal(f.c, &Y, 1, null_mut()), &["value is NULL"]);
        f.expect_error(fmi2SetInteger(f.c, &FAULT, 1, null()), &["NULL"]);
        f.expect_error(fmi2GetBoolean(f.c, &HOLD, 1, null_mut()), &["NULL"]);
        assert_eq!(fmi2SetReal(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2GetReal(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2GetInteger(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetBoolean(f.c, null(), 0, null()), fmi2OK);
    }
    assert_eq!(f.real(U), 0.0);
}

#[test]
fn unknown_and_mistyped_value_references() {
    let f = Fmu::initialized("vrs", 0.0);
    f.expect_error(f.set_real(&[99], &[1.0]), &["unknown value reference 99"]);
    f.expect_error(f.try_real(1234).0, &["unknown value reference 1234"]);
    f.expect_error(f.set_integer(&[U], &[1]), &["'u'", "a Real, not a Integer"]);
    f.expect_error(
        f.set_real(&[FAULT], &[1.0]),
        &["'fault'", "Integer, not a Real"],
    );
    f.expect_error(f.set_boolean(&[K], &[1]), &["'K'", "not a Boolean"]);
    let mut i = 0;
    f.expect_error(unsafe { fmi2GetInteger(f.c, &Y, 1, &mut i) }, &["'y'"]);
}

#[test]
fn strings_none_exist() {
    let f = Fmu::initialized("str", 0.0);
    unsafe {
        let mut s: fmi2String = null();
        let v = [c"a".as_ptr()];
        assert_eq!(fmi2GetString(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetString(f.c, null(), 0, null()), fmi2OK);
        f.expect_error(fmi2GetString(f.c, &Y, 1, &mut s), &["'y'", "not a String"]);
        f.expect_error(
            fmi2SetString(f.c, &77, 1, v.as_ptr()),
            &["unknown value reference 77", "no String"],
        );
    }
}

#[test]
fn causality_and_variability_rules() {
    let f = Fmu::new("rules");
    // after instantiation: inputs and both parameters may be set; outputs never
    assert_eq!(f.set_real(&[U, T, K], &[1.0, 0.5, 3.0]), fmi2OK);
    f.expect_error(f.set_real(&[Y], &[1.0]), &["'y'", "Output"]);
    f.expect_error(
        f.set_real(&[T_HALF], &[1.0]),
        &["'T_half'", "CalculatedParameter"],
    );
    f.expect_error(f.set_integer(&[STEPS], &[3]), &["'steps'"]);
    f.init(0.0);
    // after initialization: fixed parameter refused, tunable and inputs fine
    f.expect_error(
        f.set_real(&[T], &[2.0]),
        &["'T'", "fixed parameter", "after initialization"],
    );
    assert_eq!(f.real(T), 0.5);
    assert_eq!(f.set_real(&[K], &[4.0]), fmi2OK);
    assert_eq!(f.set_real(&[U], &[-2.0]), fmi2OK);
    assert_eq!(f.set_integer(&[FAULT], &[0]), fmi2OK);
    assert_eq!(f.set_boolean(&[HOLD], &[1]), fmi2OK);
    assert_eq!(
        (f.real(K), f.real(U), f.boolean(HOLD)),
        (4.0, -2.0, fmi2True)
    );
    assert_eq!(f.real(T_HALF), 0.5 * std::f64::consts::LN_2);
}

#[test]
fn non_finite_and_out_of_range_values_change_nothing() {
    let f = Fmu::initialized("vals", 0.0);
    assert_eq!(f.set_real(&[U, K], &[5.0, 1.5]), fmi2OK);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        // the bad value is second: the first must not have been applied
        f.expect_error(
            f.set_real(&[U, K], &[7.0, bad]),
            &["'K'", &format!("{bad}"), "not a finite"],
        );
        assert_eq!((f.real(U), f.real(K)), (5.0, 1.5));
    }
    f.expect_error(
        f.set_real(&[U], &[100.5]),
        &["'u'", "100.5", "above its max 100"],
    );
    f.expect_error(
        f.set_real(&[K, U], &[1.0, -101.0]),
        &["'u'", "-101", "below its min -100"],
    );
    assert_eq!((f.real(U), f.real(K)), (5.0, 1.5));
    assert_eq!(f.set_real(&[U], &[100.0]), fmi2OK); // the bound itself is allowed
    f.expect_error(
        f.set_integer(&[FAULT], &[4]),
        &["'fault'", "4", "above its max 3"],
    );
    f.expect_error(f.set_integer(&[FAULT], &[-1]), &["below its min 0"]);
    assert_eq!(f.integer(FAULT), 0);
}

#[test]
fn a_model_refusal_rolls_back_earlier_elements() {
    let f = Fmu::initialized("rollback", 0.0);
    assert_eq!(f.set_real(&[U], &[5.0]), fmi2OK);
    f.expect_error(f.set_real(&[U, K], &[6.0, 7.0]), &["K = 7 is refused"]);
    assert_eq!((f.real(U), f.real(K)), (5.0, 2.0));
    assert_eq!(f.step(0.0, 0.1), fmi2OK); // not an error state
}

#[test]
fn booleans_any_nonzero_is_true() {
    let f = Fmu::initialized("bools", 0.0);
    for (v, expect) in [(2, fmi2True), (0, fmi2False), (-1, fmi2True), (1, fmi2True)] {
        assert_eq!(f.set_boolean(&[HOLD], &[v]), fmi2OK);
        assert_eq!(f.boolean(HOLD), expect);
    }
}

#[test]
fn repeated_and_multiple_value_references_in_one_call() {
    let f = Fmu::initialized("multi", 0.0);
    assert_eq!(f.set_real(&[U, U, K], &[1.0, 2.0, 3.0]), fmi2OK);
    let vrs = [U, K, T, Y];
    let mut out = [0.0; 4];
    assert_eq!(
        unsafe { fmi2GetReal(f.c, vrs.as_ptr(), 4, out.as_mut_ptr()) },
        fmi2OK
    );
    assert_eq!(out, [2.0, 3.0, 1.0, 0.0]);
}
