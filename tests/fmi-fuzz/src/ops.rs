//! The fuzzer's call alphabet: one [`Op`] is one (or, for `Instantiate` into a used slot,
//! two) `fmi2*` calls. Instances, FMU states and byte buffers are named by slot numbers so
//! that dropping calls from a sequence (shrinking) keeps it meaningful: an empty instance
//! slot is passed as a NULL component, an empty state slot as a NULL state. Sequences are
//! written one JSON object per line; Reals are strings (`"NaN"`, `"inf"`, `"1e300"`) so that
//! non-finite values round-trip.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An f64 that serializes as its shortest round-tripping text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct R(pub f64);

impl Serialize for R {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}

impl<'de> Deserialize<'de> for R {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<R, D::Error> {
        let s = String::deserialize(d)?;
        s.parse::<f64>().map(R).map_err(serde::de::Error::custom)
    }
}

pub const N_INST: usize = 3;
pub const N_STATE: usize = 3;
pub const N_BUF: usize = 2;

/// The GUID argument of `fmi2Instantiate`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Guid {
    Good,
    Null,
    Empty,
    /// The good GUID without its last character.
    Truncated,
    /// The good GUID with one character changed.
    Altered,
}

/// `fmi2Instantiate`'s callbacks argument.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Callbacks {
    /// The fuzzer's logger.
    Logger,
    /// A struct whose logger is NULL.
    NullLogger,
    /// `functions == NULL`.
    NullStruct,
}

/// A `currentCommunicationPoint`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Time {
    /// The instance's time as the fuzzer tracks it.
    Now,
    /// The instance's time plus this offset.
    Offset(R),
    /// This value.
    Abs(R),
}

/// How serialized bytes are damaged before `fmi2DeSerializeFMUstate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Mutation {
    None,
    /// Flip bit `bit` of byte `pos % len` (the CRC must catch it).
    FlipBit {
        pos: usize,
        bit: u8,
    },
    /// Keep the first `len % n` bytes.
    Truncate {
        len: usize,
    },
    /// Append bytes.
    Extend {
        extra: Vec<u8>,
    },
    /// `len` pseudo-random bytes from `seed` (no frame at all).
    Random {
        len: usize,
        seed: u64,
    },
    /// Flip a bit of the payload and recompute the CRC-32 (reaches the decoder: tests the
    /// model's deserialization and whatever it does with a corrupted but framed state).
    FlipFixCrc {
        pos: usize,
        bit: u8,
    },
    /// Overwrite a payload byte with `value` and recompute the CRC-32.
    SetFixCrc {
        pos: usize,
        value: u8,
    },
    /// NULL pointer with the announced size.
    Null,
    /// A valid pointer, size 0.
    Empty,
}

/// A value for fmi2SetString.
pub type Str = Option<String>;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op")]
pub enum Op {
    Info,
    Instantiate {
        i: usize,
        name: Option<String>,
        guid: Guid,
        fmu_type: i32,
        resource: bool,
        cb: Callbacks,
        logging_on: bool,
    },
    Free {
        i: usize,
    },
    /// `cats`: indices into the declared categories, or `None` for an unknown name;
    /// `null_array`: categories == NULL with nCategories = cats.len().
    DebugLogging {
        i: usize,
        on: bool,
        cats: Vec<Option<usize>>,
        null_array: bool,
    },
    Setup {
        i: usize,
        tol_def: bool,
        tol: R,
        start: R,
        stop_def: bool,
        stop: R,
    },
    EnterInit {
        i: usize,
    },
    ExitInit {
        i: usize,
    },
    Terminate {
        i: usize,
    },
    Reset {
        i: usize,
    },
    GetReal {
        i: usize,
        vrs: Vec<u32>,
        null_vr: bool,
        null_val: bool,
    },
    GetInteger {
        i: usize,
        vrs: Vec<u32>,
        null_vr: bool,
        null_val: bool,
    },
    GetBoolean {
        i: usize,
        vrs: Vec<u32>,
        null_vr: bool,
        null_val: bool,
    },
    GetString {
        i: usize,
        vrs: Vec<u32>,
        null_vr: bool,
        null_val: bool,
    },
    SetReal {
        i: usize,
        vrs: Vec<u32>,
        vals: Vec<R>,
        null_vr: bool,
        null_val: bool,
    },
    SetInteger {
        i: usize,
        vrs: Vec<u32>,
        vals: Vec<i32>,
        null_vr: bool,
        null_val: bool,
    },
    SetBoolean {
        i: usize,
        vrs: Vec<u32>,
        vals: Vec<i32>,
        null_vr: bool,
        null_val: bool,
    },
    SetString {
        i: usize,
        vrs: Vec<u32>,
        vals: Vec<Str>,
        null_vr: bool,
        null_val: bool,
    },
    DoStep {
        i: usize,
        t: Time,
        h: R,
        no_prior: bool,
    },
    CancelStep {
        i: usize,
    },
    /// `which`: 0 fmi2GetStatus, 1 Real, 2 Integer, 3 Boolean, 4 String.
    GetStatus {
        i: usize,
        which: u8,
        kind: i32,
        null_out: bool,
    },
    GetState {
        i: usize,
        s: usize,
        null_ptr: bool,
    },
    SetState {
        i: usize,
        s: usize,
    },
    FreeState {
        i: usize,
        s: usize,
        null_ptr: bool,
    },
    StateSize {
        i: usize,
        s: usize,
        null_size: bool,
    },
    /// Buffer of `size + delta` bytes (delta may be negative).
    Serialize {
        i: usize,
        s: usize,
        b: usize,
        delta: i64,
        null_buf: bool,
    },
    Deserialize {
        i: usize,
        b: usize,
        s: usize,
        m: Mutation,
        null_ptr: bool,
    },
    /// 0 GetDirectionalDerivative, 1 SetRealInputDerivatives, 2 GetRealOutputDerivatives,
    /// 3 EnterEventMode, 4 SetTime, 5 GetDerivatives.
    Unsupported {
        i: usize,
        which: u8,
    },
}

impl Op {
    /// The exported function this op calls (for histograms and failure signatures).
    pub fn function(&self) -> &'static str {
        match self {
            Op::Info => "fmi2GetTypesPlatform/Version",
            Op::Instantiate { .. } => "fmi2Instantiate",
            Op::Free { .. } => "fmi2FreeInstance",
            Op::DebugLogging { .. } => "fmi2SetDebugLogging",
            Op::Setup { .. } => "fmi2SetupExperiment",
            Op::EnterInit { .. } => "fmi2EnterInitializationMode",
            Op::ExitInit { .. } => "fmi2ExitInitializationMode",
            Op::Terminate { .. } => "fmi2Terminate",
            Op::Reset { .. } => "fmi2Reset",
            Op::GetReal { .. } => "fmi2GetReal",
            Op::GetInteger { .. } => "fmi2GetInteger",
            Op::GetBoolean { .. } => "fmi2GetBoolean",
            Op::GetString { .. } => "fmi2GetString",
            Op::SetReal { .. } => "fmi2SetReal",
            Op::SetInteger { .. } => "fmi2SetInteger",
            Op::SetBoolean { .. } => "fmi2SetBoolean",
            Op::SetString { .. } => "fmi2SetString",
            Op::DoStep { .. } => "fmi2DoStep",
            Op::CancelStep { .. } => "fmi2CancelStep",
            Op::GetStatus { which, .. } => match which {
                0 => "fmi2GetStatus",
                1 => "fmi2GetRealStatus",
                2 => "fmi2GetIntegerStatus",
                3 => "fmi2GetBooleanStatus",
                _ => "fmi2GetStringStatus",
            },
            Op::GetState { .. } => "fmi2GetFMUstate",
            Op::SetState { .. } => "fmi2SetFMUstate",
            Op::FreeState { .. } => "fmi2FreeFMUstate",
            Op::StateSize { .. } => "fmi2SerializedFMUstateSize",
            Op::Serialize { .. } => "fmi2SerializeFMUstate",
            Op::Deserialize { .. } => "fmi2DeSerializeFMUstate",
            Op::Unsupported { which, .. } => match which {
                0 => "fmi2GetDirectionalDerivative",
                1 => "fmi2SetRealInputDerivatives",
                2 => "fmi2GetRealOutputDerivatives",
                3 => "fmi2EnterEventMode",
                4 => "fmi2SetTime",
                _ => "fmi2GetDerivatives",
            },
        }
    }

    /// A coarse class used to exclude a known failure from further generation
    /// (`--exclude`): the function, plus the step-size class for fmi2DoStep.
    pub fn class(&self) -> String {
        match self {
            Op::DoStep { h, .. } => {
                let c = if !h.0.is_finite() || h.0 <= 0.0 {
                    "invalid"
                } else if h.0 > 1e9 {
                    "huge"
                } else if h.0 > 1.0 {
                    "large"
                } else {
                    "normal"
                };
                format!("fmi2DoStep:{c}")
            }
            Op::SetReal { vals, .. } => {
                if vals.iter().any(|v| !v.0.is_finite()) {
                    "fmi2SetReal:nonfinite".into()
                } else if vals.iter().any(|v| v.0.abs() > 1e100) {
                    "fmi2SetReal:huge".into()
                } else {
                    "fmi2SetReal".into()
                }
            }
            Op::Deserialize { m, .. } => match m {
                Mutation::FlipFixCrc { .. } | Mutation::SetFixCrc { .. } => {
                    "fmi2DeSerializeFMUstate:fixcrc".into()
                }
                _ => "fmi2DeSerializeFMUstate".into(),
            },
            o => o.function().into(),
        }
    }
}

/// Classes that ordinary sequences need (instantiate, initialize, step, set): never excluded.
const BOILERPLATE: &[&str] = &[
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Reset",
    "fmi2DoStep:normal",
    "fmi2SetReal",
];

/// What to exclude from further generation after `min` (a minimized failing sequence)
/// failed: the classes of its ops that are not boilerplate (each op of a minimized sequence
/// is needed for the failure), or, if all are, the class of its last op.
pub fn exclusion_classes(min: &[Op]) -> Vec<String> {
    let mut v: Vec<String> = min
        .iter()
        .map(Op::class)
        .filter(|c| !BOILERPLATE.contains(&c.as_str()))
        .collect();
    v.dedup();
    if v.is_empty() {
        v.extend(min.last().map(Op::class));
    }
    v
}

/// A sequence as text: `#` comment lines, then one op per line.
pub fn write_seq(header: &[String], ops: &[Op]) -> String {
    let mut s = String::new();
    for h in header {
        for line in h.lines() {
            s.push_str("# ");
            s.push_str(line);
            s.push('\n');
        }
    }
    for op in ops {
        s.push_str(&serde_json::to_string(op).unwrap_or_default());
        s.push('\n');
    }
    s
}

/// Parse [`write_seq`] output; returns the header (`# key: value` lines) and the ops.
pub fn read_seq(text: &str) -> Result<(Vec<String>, Vec<Op>), String> {
    let mut header = Vec::new();
    let mut ops = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        if let Some(c) = l.strip_prefix('#') {
            header.push(c.trim().to_string());
            continue;
        }
        ops.push(serde_json::from_str(l).map_err(|e| format!("line {}: {e}", n + 1))?);
    }
    Ok((header, ops))
}
