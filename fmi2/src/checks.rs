//! Argument checks at the C boundary, driven by the variable table. All of them run before
//! the model is touched.

use model_description::{Causality, VarType, Variability, Variable};

use crate::info::{Kind, ModelInfo};
use crate::machine::MachineState;

/// `nvr` elements at `ptr` as a slice; NULL is allowed only for `nvr == 0`.
///
/// # Safety
/// A non-NULL `ptr` points to `nvr` readable elements.
pub(crate) unsafe fn input_slice<'a, T>(
    ptr: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(format!("{what} is NULL but {n} elements were announced"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!("{n} elements of {what} cannot exist"));
    }
    // SAFETY: non-NULL, size checked; the importer promises `n` elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// `n` writable elements at `ptr`; NULL is allowed only for `n == 0`.
///
/// # Safety
/// A non-NULL `ptr` points to `n` writable elements.
pub(crate) unsafe fn output_slice<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(format!("{what} is NULL but {n} elements were requested"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!("{n} elements of {what} cannot exist"));
    }
    // SAFETY: non-NULL, size checked; the importer promises `n` elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// May variable `vr` of type `kind` be set in state `state`? (FMI 2.0 sec. 4.2.4, as used
/// here: inputs from instantiation on; tunable parameters also after initialization; fixed
/// parameters only before `fmi2ExitInitializationMode`; never outputs, calculated parameters,
/// locals, the independent variable or constants.)
pub(crate) fn settable(
    info: &ModelInfo,
    vr: u32,
    kind: Kind,
    state: MachineState,
) -> Result<&Variable, String> {
    let var = info.typed(vr, kind)?;
    let name = var.name;
    if var.variability == Variability::Constant {
        return Err(format!(
            "'{name}' (vr {vr}) is a constant and cannot be set"
        ));
    }
    match var.causality {
        Causality::Input => Ok(var),
        Causality::Parameter => {
            let before_init = matches!(
                state,
                MachineState::Instantiated | MachineState::InitializationMode
            );
            if var.variability == Variability::Tunable || before_init {
                Ok(var)
            } else {
                Err(format!(
                    "'{name}' (vr {vr}) is a fixed parameter and cannot be set after initialization \
                     (state {state:?})"
                ))
            }
        }
        c => Err(format!(
            "'{name}' (vr {vr}) has causality {c:?} and cannot be set"
        )),
    }
}

/// A Real value must be finite and inside the declared [min, max].
pub(crate) fn check_real(var: &Variable, value: f64) -> Result<(), String> {
    let (name, vr) = (var.name, var.value_reference);
    if !value.is_finite() {
        return Err(format!(
            "'{name}' (vr {vr}) = {value} is not a finite number"
        ));
    }
    if let VarType::Real { min, max, unit, .. } = var.var_type {
        let unit = unit.map(|u| format!(" {u}")).unwrap_or_default();
        if let Some(lo) = min.filter(|lo| value < *lo) {
            return Err(format!(
                "'{name}' (vr {vr}) = {value}{unit} is below its min {lo}{unit}"
            ));
        }
        if let Some(hi) = max.filter(|hi| value > *hi) {
            return Err(format!(
                "'{name}' (vr {vr}) = {value}{unit} is above its max {hi}{unit}"
            ));
        }
    }
    Ok(())
}

/// An Integer value must be inside the declared [min, max].
pub(crate) fn check_integer(var: &Variable, value: i32) -> Result<(), String> {
    let (name, vr) = (var.name, var.value_reference);
    if let VarType::Integer { min, max, .. } = var.var_type {
        if let Some(lo) = min.filter(|lo| value < *lo) {
            return Err(format!(
                "'{name}' (vr {vr}) = {value} is below its min {lo}"
            ));
        }
        if let Some(hi) = max.filter(|hi| value > *hi) {
            return Err(format!(
                "'{name}' (vr {vr}) = {value} is above its max {hi}"
            ));
        }
    }
    Ok(())
}
