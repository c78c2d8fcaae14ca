//! [`export_fmu!`]: the one macro line a model crate writes.

/// Export the FMI 2.0 co-simulation C API for a [`crate::Model`] type.
///
/// ```ignore
/// fmi2::export_fmu!(crate::MyModel);
/// ```
///
/// Call it once, in the model crate's `lib.rs` (built as `cdylib` + `rlib`). It generates a
/// `static SharedInfo` (the variable table and its GUID, built by the first `fmi2Instantiate`
/// and freed with the last instance, so that unloading the library loses nothing),
/// the model's [`crate::exports::Exports`] table (every `fmi2*` body instantiated for the
/// model type) and a load-time constructor that registers the table (after placing std's
/// lazily allocated buffers in the library's static memory: [`crate::allocator`]). The `#[no_mangle]`
/// `fmi2*` symbols themselves are defined once in [`crate::cabi`] and exported by the
/// model's `cdylib`; so a binary may link several model crates without duplicate symbols
/// (its C functions then refuse to serve; see [`crate::exports`]).
///
/// Load-time constructors: `.init_array` (Linux and other ELF systems), `__mod_init_func`
/// (macOS), `.CRT$XCU` (Windows); only Linux is tested.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        const _: () = {
            fn build_info() -> $crate::ModelInfo {
                $crate::ModelInfo::new(<$model as $crate::Model>::model_description())
            }

            static INFO: $crate::SharedInfo = $crate::SharedInfo::new(build_info);

            static EXPORTS: $crate::exports::Exports =
                $crate::exports::Exports::of::<$model>(&INFO);

            extern "C" fn register() {
                $crate::allocator::preload_std_statics();
                $crate::exports::register(&EXPORTS);
            }

            #[used]
            #[cfg_attr(
                any(
                    target_os = "linux",
                    target_os = "android",
                    target_os = "freebsd",
                    target_os = "netbsd",
                    target_os = "openbsd",
                    target_os = "dragonfly",
                    target_os = "illumos",
                    target_os = "solaris"
                ),
                unsafe(link_section = ".init_array")
            )]
            #[cfg_attr(
                target_vendor = "apple",
                unsafe(link_section = "__DATA,__mod_init_func")
            )]
            #[cfg_attr(windows, unsafe(link_section = ".CRT$XCU"))]
            static REGISTER: extern "C" fn() = register;
        };
    };
}
