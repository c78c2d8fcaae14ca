//! The FMU's shared library, opened with libloading, and the `fmi2*` functions as typed
//! function pointers; the logger callback handed to `fmi2Instantiate`.
//!
//! The logger: FMI 2.0's `fmi2CallbackLogger` is variadic (`..., fmi2String message, ...)`)
//! and stable Rust cannot *define* a variadic function. [`logger`] is a non-variadic
//! `extern "C" fn(env, instanceName, status, category, message, arg0)` transmuted to the
//! variadic type. On x86_64 System V (the only platform this fuzzer targets: the FMUs ship
//! `binaries/linux64` only) the first six integer/pointer arguments of a variadic call travel
//! in the same registers (rdi, rsi, rdx, rcx, r8, r9) as for a non-variadic one, and `al`
//! (the vector-register count) is ignored by a non-variadic callee, so this is sound there.
//! The fmi2 layer always calls `logger(env, name, status, category, "%s", text)`, so `arg0`
//! is the text when the format is exactly "%s"; any other format is reported as is (its
//! arguments cannot be read without va_list support).

use std::ffi::{c_char, c_int, c_void, CStr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use libloading::Library;

pub type Comp = *mut c_void;
pub type Status = c_int;
pub type Vr = u32;

pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const PENDING: Status = 5;

pub type Logger = Option<
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...),
>;

#[repr(C)]
pub struct CCallbacks {
    pub logger: Logger,
    pub allocate: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub env: *mut c_void,
}

/// What one instance's logger saw (the `componentEnvironment` points to it).
#[derive(Default)]
pub struct Sink {
    pub categories: Vec<String>,
    pub print: bool,
    pub messages: AtomicU64,
    /// The first protocol violation: unknown category, status out of range, NULL strings.
    pub violation: std::sync::Mutex<Option<String>>,
}

unsafe fn text(p: *const c_char) -> Option<String> {
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// The non-variadic logger (see the module documentation for why this is sound on x86_64).
unsafe extern "C" fn logger(
    env: *mut c_void,
    name: *const c_char,
    status: Status,
    category: *const c_char,
    fmt: *const c_char,
    arg0: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the `Sink` the executor passed and keeps alive for the instance.
    let sink = unsafe { &*(env as *const Sink) };
    sink.messages.fetch_add(1, Ordering::Relaxed);
    let (name, cat, fmt) = unsafe { (text(name), text(category), text(fmt)) };
    let msg = match fmt.as_deref() {
        Some("%s") => unsafe { text(arg0) },
        other => other.map(str::to_owned),
    };
    let mut bad = None;
    if !(OK..=PENDING).contains(&status) {
        bad = Some(format!("logger called with status {status}"));
    }
    match &cat {
        None => bad = Some("logger called with a NULL category".into()),
        Some(c) if !sink.categories.iter().any(|k| k == c) => {
            bad = Some(format!("logger called with undeclared category '{c}'"))
        }
        _ => {}
    }
    if name.is_none() || msg.is_none() {
        bad = Some("logger called with a NULL instance name or message".into());
    }
    if let Some(b) = bad {
        if let Ok(mut v) = sink.violation.lock() {
            v.get_or_insert(b);
        }
    }
    if sink.print {
        eprintln!(
            "[log {} {} {}] {}",
            name.unwrap_or_default(),
            status,
            cat.unwrap_or_default(),
            msg.unwrap_or_default()
        );
    }
}

/// The logger as the standard's (variadic) callback type.
pub fn variadic_logger() -> Logger {
    type Plain = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    let f: Plain = logger;
    // SAFETY: x86_64 System V calling convention, see the module documentation.
    Some(unsafe {
        std::mem::transmute::<
            Plain,
            unsafe extern "C" fn(
                *mut c_void,
                *const c_char,
                Status,
                *const c_char,
                *const c_char,
                ...
            ),
        >(f)
    })
}

macro_rules! api {
    ($($field:ident: $sym:literal => fn($($a:ty),*) $(-> $r:ty)?;)*) => {
        /// Every function the fuzzer calls.
        pub struct Api {
            _lib: Library,
            $(pub $field: unsafe extern "C" fn($($a),*) $(-> $r)?,)*
        }
        impl Api {
            /// dlopen `so` and resolve every symbol.
            pub fn load(so: &Path) -> Result<Api, String> {
                // SAFETY: loading the FMU runs its initializers; that is what we test.
                let lib = unsafe { Library::new(so) }.map_err(|e| format!("dlopen {}: {e}", so.display()))?;
                $(
                    // SAFETY: the FMI 2.0 signature of this symbol.
                    let $field = unsafe {
                        *lib.get::<unsafe extern "C" fn($($a),*) $(-> $r)?>($sym)
                            .map_err(|e| format!("symbol {}: {e}", String::from_utf8_lossy($sym)))?
                    };
                )*
                Ok(Api { _lib: lib, $($field,)* })
            }
        }
    };
}

api! {
    types_platform: b"fmi2GetTypesPlatform" => fn() -> *const c_char;
    version: b"fmi2GetVersion" => fn() -> *const c_char;
    instantiate: b"fmi2Instantiate" => fn(*const c_char, c_int, *const c_char, *const c_char, *const CCallbacks, c_int, c_int) -> Comp;
    free_instance: b"fmi2FreeInstance" => fn(Comp);
    set_debug_logging: b"fmi2SetDebugLogging" => fn(Comp, c_int, usize, *const *const c_char) -> Status;
    setup_experiment: b"fmi2SetupExperiment" => fn(Comp, c_int, f64, f64, c_int, f64) -> Status;
    enter_init: b"fmi2EnterInitializationMode" => fn(Comp) -> Status;
    exit_init: b"fmi2ExitInitializationMode" => fn(Comp) -> Status;
    terminate: b"fmi2Terminate" => fn(Comp) -> Status;
    reset: b"fmi2Reset" => fn(Comp) -> Status;
    get_real: b"fmi2GetReal" => fn(Comp, *const Vr, usize, *mut f64) -> Status;
    get_integer: b"fmi2GetInteger" => fn(Comp, *const Vr, usize, *mut c_int) -> Status;
    get_boolean: b"fmi2GetBoolean" => fn(Comp, *const Vr, usize, *mut c_int) -> Status;
    get_string: b"fmi2GetString" => fn(Comp, *const Vr, usize, *mut *const c_char) -> Status;
    set_real: b"fmi2SetReal" => fn(Comp, *const Vr, usize, *const f64) -> Status;
    set_integer: b"fmi2SetInteger" => fn(Comp, *const Vr, usize, *const c_int) -> Status;
    set_boolean: b"fmi2SetBoolean" => fn(Comp, *const Vr, usize, *const c_int) -> Status;
    set_string: b"fmi2SetString" => fn(Comp, *const Vr, usize, *const *const c_char) -> Status;
    get_state: b"fmi2GetFMUstate" => fn(Comp, *mut *mut c_void) -> Status;
    set_state: b"fmi2SetFMUstate" => fn(Comp, *mut c_void) -> Status;
    free_state: b"fmi2FreeFMUstate" => fn(Comp, *mut *mut c_void) -> Status;
    state_size: b"fmi2SerializedFMUstateSize" => fn(Comp, *mut c_void, *mut usize) -> Status;
    serialize: b"fmi2SerializeFMUstate" => fn(Comp, *mut c_void, *mut c_char, usize) -> Status;
    deserialize: b"fmi2DeSerializeFMUstate" => fn(Comp, *const c_char, usize, *mut *mut c_void) -> Status;
    do_step: b"fmi2DoStep" => fn(Comp, f64, f64, c_int) -> Status;
    cancel_step: b"fmi2CancelStep" => fn(Comp) -> Status;
    get_status: b"fmi2GetStatus" => fn(Comp, c_int, *mut Status) -> Status;
    get_real_status: b"fmi2GetRealStatus" => fn(Comp, c_int, *mut f64) -> Status;
    get_integer_status: b"fmi2GetIntegerStatus" => fn(Comp, c_int, *mut c_int) -> Status;
    get_boolean_status: b"fmi2GetBooleanStatus" => fn(Comp, c_int, *mut c_int) -> Status;
    get_string_status: b"fmi2GetStringStatus" => fn(Comp, c_int, *mut *const c_char) -> Status;
    get_directional_derivative: b"fmi2GetDirectionalDerivative" => fn(Comp, *const Vr, usize, *const Vr, usize, *const f64, *mut f64) -> Status;
    set_real_input_derivatives: b"fmi2SetRealInputDerivatives" => fn(Comp, *const Vr, usize, *const c_int, *const f64) -> Status;
    get_real_output_derivatives: b"fmi2GetRealOutputDerivatives" => fn(Comp, *const Vr, usize, *const c_int, *mut f64) -> Status;
    enter_event_mode: b"fmi2EnterEventMode" => fn(Comp) -> Status;
    set_time: b"fmi2SetTime" => fn(Comp, f64) -> Status;
    get_derivatives: b"fmi2GetDerivatives" => fn(Comp, *mut f64, usize) -> Status;
}

/// An FMU opened for fuzzing: its description, its library and where it was unpacked.
pub struct Fmu {
    pub md: crate::md::Md,
    pub api: Api,
    /// `file://` URI of `dir/resources`.
    pub resource_uri: String,
}

/// Unpack `path` (an .fmu, or an already unpacked directory) into `dest` if needed.
pub fn unpack(path: &Path, dest: &Path) -> Result<PathBuf, String> {
    if path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::create_dir_all(dest).map_err(|e| e.to_string())?;
    z.extract(dest)
        .map_err(|e| format!("unzip {}: {e}", path.display()))?;
    Ok(dest.to_path_buf())
}

impl Fmu {
    /// Open an unpacked FMU directory.
    pub fn open(dir: &Path) -> Result<Fmu, String> {
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml"))
            .map_err(|e| format!("{}/modelDescription.xml: {e}", dir.display()))?;
        let md = crate::md::Md::parse(&xml)?;
        let so = dir
            .join("binaries/linux64")
            .join(format!("{}.so", md.model_identifier));
        let api = Api::load(&so)?;
        let abs = std::fs::canonicalize(dir).map_err(|e| e.to_string())?;
        Ok(Fmu {
            md,
            api,
            resource_uri: format!("file://{}/resources", abs.display()),
        })
    }
}
