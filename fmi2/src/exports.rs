//! The table of one model's C-function bodies, and its registration.
//!
//! Why a table: a model crate is both a `cdylib` (the FMU binary) and an `rlib` (for tests
//! and for `packaging`, which needs the variable table). If each model crate defined the
//! `#[no_mangle] fmi2*` symbols itself, any binary linking two model crates would fail with
//! duplicate symbols. So the symbols are defined once, in this crate ([`crate::cabi`]), and
//! dispatch to the [`Exports`] of the model that [`crate::export_fmu!`] registered when the
//! library was loaded (a load-time constructor, `.init_array` on ELF). In an FMU binary
//! exactly one model registers. In a binary that links several model crates (packaging, a
//! test) they all register, the C functions refuse to pick one (NULL / fmi2Error), and
//! nothing else is affected: such binaries use the Rust API, not the C one.
//!
//! The registry is written only by those load-time constructors (write-once per model);
//! there is no other process-wide mutable state but the model's [`SharedInfo`] (its table,
//! held while instances live).

use std::sync::atomic::{AtomicBool, AtomicPtr, Ordering};

use crate::api;
use crate::ffi::*;
use crate::info::SharedInfo;
use crate::model::Model;

/// The model-specific bodies of the C functions (generic functions of [`crate::api`]
/// instantiated for one model type).
#[allow(clippy::type_complexity)]
pub struct Exports {
    /// The model's table and GUID (the macro's [`SharedInfo`]).
    pub info: &'static SharedInfo,
    pub instantiate: unsafe fn(
        &'static SharedInfo,
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub free_instance: unsafe fn(fmi2Component),
    pub refuse: unsafe fn(fmi2Component, &str, &str) -> fmi2Status,
    pub set_debug_logging:
        unsafe fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub setup_experiment: unsafe fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status,
    pub enter_initialization_mode: unsafe fn(fmi2Component) -> fmi2Status,
    pub exit_initialization_mode: unsafe fn(fmi2Component) -> fmi2Status,
    pub terminate: unsafe fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe fn(fmi2Component) -> fmi2Status,
    pub get_real:
        unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    pub set_real:
        unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    pub get_integer:
        unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status,
    pub set_integer: unsafe fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
    ) -> fmi2Status,
    pub get_boolean:
        unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status,
    pub set_boolean: unsafe fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Boolean,
    ) -> fmi2Status,
    pub get_string:
        unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status,
    pub set_string:
        unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status,
    pub get_fmu_state: unsafe fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size: unsafe fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state:
        unsafe fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize_fmu_state:
        unsafe fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
    pub do_step: unsafe fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub cancel_step: unsafe fn(fmi2Component) -> fmi2Status,
    pub get_status: unsafe fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status,
    pub get_real_status: unsafe fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status,
    pub get_integer_status:
        unsafe fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status,
    pub get_boolean_status:
        unsafe fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status,
    pub get_string_status: unsafe fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status,
    pub get_directional_derivative: unsafe fn(fmi2Component) -> fmi2Status,
    pub set_real_input_derivatives: unsafe fn(fmi2Component) -> fmi2Status,
    pub get_real_output_derivatives: unsafe fn(fmi2Component) -> fmi2Status,
}

impl Exports {
    /// The table for model `M`.
    pub const fn of<M: Model>(info: &'static SharedInfo) -> Exports {
        Exports {
            info,
            instantiate: api::instantiate::<M>,
            free_instance: api::free_instance::<M>,
            refuse: api::refuse::<M>,
            set_debug_logging: api::set_debug_logging::<M>,
            setup_experiment: api::setup_experiment::<M>,
            enter_initialization_mode: api::enter_initialization_mode::<M>,
            exit_initialization_mode: api::exit_initialization_mode::<M>,
            terminate: api::terminate::<M>,
            reset: api::reset::<M>,
            get_real: api::get_real::<M>,
            set_real: api::set_real::<M>,
            get_integer: api::get_integer::<M>,
            set_integer: api::set_integer::<M>,
            get_boolean: api::get_boolean::<M>,
            set_boolean: api::set_boolean::<M>,
            get_string: api::get_string::<M>,
            set_string: api::set_string::<M>,
            get_fmu_state: api::get_fmu_state::<M>,
            set_fmu_state: api::set_fmu_state::<M>,
            free_fmu_state: api::free_fmu_state::<M>,
            serialized_fmu_state_size: api::serialized_fmu_state_size::<M>,
            serialize_fmu_state: api::serialize_fmu_state::<M>,
            deserialize_fmu_state: api::deserialize_fmu_state::<M>,
            do_step: api::do_step::<M>,
            cancel_step: api::cancel_step::<M>,
            get_status: api::get_status::<M>,
            get_real_status: api::get_real_status::<M>,
            get_integer_status: api::get_integer_status::<M>,
            get_boolean_status: api::get_boolean_status::<M>,
            get_string_status: api::get_string_status::<M>,
            get_directional_derivative: api::get_directional_derivative::<M>,
            set_real_input_derivatives: api::set_real_input_derivatives::<M>,
            get_real_output_derivatives: api::get_real_output_derivatives::<M>,
        }
    }
}

static REGISTERED: AtomicPtr<Exports> = AtomicPtr::new(std::ptr::null_mut());
static SEVERAL: AtomicBool = AtomicBool::new(false);

/// Register a model's table (called by the load-time constructor of [`crate::export_fmu!`]).
pub fn register(exports: &'static Exports) {
    let p = exports as *const Exports as *mut Exports;
    if let Err(prev) =
        REGISTERED.compare_exchange(std::ptr::null_mut(), p, Ordering::AcqRel, Ordering::Acquire)
    {
        if prev != p {
            SEVERAL.store(true, Ordering::Release);
        }
    }
}

/// Which model the C functions of this binary serve.
#[derive(Clone, Copy)]
pub enum Registered {
    One(&'static Exports),
    None,
    Several,
}

/// The registered model, if exactly one.
pub fn registered() -> Registered {
    if SEVERAL.load(Ordering::Acquire) {
        return Registered::Several;
    }
    let p = REGISTERED.load(Ordering::Acquire);
    if p.is_null() {
        Registered::None
    } else {
        // SAFETY: only `register` stores, and only `&'static Exports`.
        Registered::One(unsafe { &*p })
    }
}
