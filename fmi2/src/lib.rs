//! The FMI 2.0 co-simulation C ABI, written once for every model of this workspace.
//!
//! A model crate implements the plain-Rust trait [`Model`] (variable table, get/set by value
//! reference, `exit_initialization`, `do_step`; `Clone + Serialize + Deserialize` for FMU
//! states), puts [`standard_log_categories()`] into its `ModelDescription::log_categories`,
//! and calls the macro once in its `lib.rs`:
//!
//! ```ignore
//! fmi2::export_fmu!(crate::MyModel);
//! ```
//!
//! The model crate is built as `crate-type = ["cdylib", "rlib"]` and contains no
//! `extern "C"` of its own. Its `cdylib` then exports every `fmi2*` symbol of the FMI 2.0
//! common and co-simulation API (and the Model Exchange functions as refusals): they are
//! defined once in [`cabi`] and call the generic bodies in [`api`] instantiated for the
//! model, which the macro registers when the library is loaded ([`exports`] says why it is
//! done so: a binary may link several model crates, e.g. `packaging`, without duplicate
//! symbols).
//!
//! What the layer does so that models need not: the state machine of the standard
//! ([`MachineState`]), NULL/size checks, unknown or mistyped value references,
//! causality/variability rules, non-finite and out-of-[min,max] values (the whole array is
//! checked before any element is applied), step-size and communication-point checks,
//! finite-output checks after every step (a failed step restores the model), outputs readable
//! in Initialization Mode (computed on an initialized copy, `preview.rs`), logging through
//! the importer's callback (respecting `loggingOn` and the enabled categories), a panic
//! barrier on every function, and FMU-state get/set/serialize (postcard, framed with magic,
//! version, GUID hash, length and CRC-32). Instances are independent and may be used from
//! different threads; the only process-wide value is the read-only [`ModelInfo`], shared by the
//! live instances through a [`SharedInfo`] and freed with the last one (a library unloaded after
//! its last `fmi2FreeInstance` leaves nothing allocated behind).
//!
//! Errors (model failures, bad arguments, wrong call sequences) return `fmi2Error`. Bad
//! arguments and wrong call sequences change nothing; a model failure (failed or non-finite
//! step, model panic) puts the instance into the error state, from which `fmi2Reset`,
//! `fmi2SetFMUstate` or `fmi2FreeInstance` lead out. A panic of this layer itself makes the
//! instance fatal (`fmi2Fatal`).

pub mod allocator;
pub mod api;
mod barrier;
pub mod cabi;
mod checks;
mod export;
pub mod exports;
pub mod ffi;
mod info;
mod instance;
mod logging;
mod machine;
pub mod model;
mod preview;
pub mod provenance;
mod snapshot;

pub use info::{InfoHandle, Kind, ModelInfo, SharedInfo};
pub use logging::{
    standard_log_categories, LOG_ALL, LOG_EVENTS, LOG_STATUS_DISCARD, LOG_STATUS_ERROR,
    LOG_STATUS_FATAL, LOG_STATUS_WARNING,
};
pub use machine::MachineState;
pub use model::*;
