//! Link arguments for this crate's test and tool binaries.
//!
//! Both model crates (`fmu-plant`, `fmu-controller`) export the FMI 2.0 C symbols
//! (`fmi2DoStep`, ...) through `fmi2::export_fmu!`. The closed-loop tests and the tools link
//! both rlibs into one executable and drive the models through the Rust `fmi2::Model` trait
//! (or, in `tests/no_alloc_fmi.rs`, through the fmi2 crate's C-ABI bodies, `fmi2::api`), never
//! through those exported symbols; without this flag the linker rejects the duplicate definitions.
//! The FMUs' shared libraries are built from the model crates alone, without it.
fn main() {
    println!("cargo:rustc-link-arg-tests=-Wl,--allow-multiple-definition");
    println!("cargo:rustc-link-arg-bins=-Wl,--allow-multiple-definition");
    println!("cargo:rerun-if-changed=build.rs");
}
