//! Integration tests of the FMI 2.0 C ABI: a toy model exported with `fmi2::export_fmu!`,
//! driven through the `extern "C"` functions as an importer would.

mod harness;
mod toy;

mod t_generic;
mod t_instantiate;
mod t_logging;
mod t_state;
mod t_step;
mod t_threads;
mod t_values;
