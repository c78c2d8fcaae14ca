//! Link arguments for this crate's test and tool binaries only (not the cdylib).
//!
//! Both model crates (`fmu-plant`, `fmu-controller`) export the FMI 2.0 C symbols
//! (`fmi2DoStep`, ...) through `fmi2::export_fmu!`. The closed-loop tests and the benchmark link
//! both rlibs into one executable and drive the models through the Rust `fmi2::Model` trait
//! only, never through those C symbols; without this flag the linker rejects the duplicate
//! definitions. The FMU shared library (the cdylib) is linked without it.
fn main() {
    println!("cargo:rustc-link-arg-tests=-Wl,--allow-multiple-definition");
    println!("cargo:rustc-link-arg-bins=-Wl,--allow-multiple-definition");
    println!("cargo:rerun-if-changed=build.rs");
}
