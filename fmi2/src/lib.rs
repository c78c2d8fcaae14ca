//! The FMI 2.0 co-simulation C ABI, written once for every model of this workspace.
pub mod model;
pub use model::*;
