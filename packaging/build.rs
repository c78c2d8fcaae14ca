//! Link flag for the packager's binary and tests.
//!
//! `packaging` links every model crate as an rlib to call `model_description()`. Each
//! model crate also carries the FMI C exports (`fmi2::export_fmu!`: `#[no_mangle]
//! fmi2DoStep`, ...), which rustc keeps alive in any executable that links it, so two
//! model crates in one executable define every `fmi2*` symbol twice and the link fails.
//! The packager never calls those functions; the linker may keep either copy.
//! (The alternative is a cargo feature in each model crate that gates the exports and
//! that `packaging` turns off.)
fn main() {
    println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
}
