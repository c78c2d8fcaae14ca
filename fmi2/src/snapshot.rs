//! FMU states: in memory a boxed clone of the model plus the layer's [`SimState`]; as bytes a
//! framed postcard payload:
//!
//! ```text
//! offset  size  content
//! 0       8     magic b"RSFMI2ST"
//! 8       4     format version (u32 little endian)
//! 12      8     first 8 bytes of SHA-256(GUID)
//! 20      8     payload length n (u64 little endian)
//! 28      n     postcard((SimState, model))
//! 28+n    4     CRC-32 (IEEE) of bytes 0..28+n (u32 little endian)
//! ```
//! Anything that does not match exactly (foreign FMU, other version, truncated, extended,
//! flipped bit) is rejected before serde sees the payload.

use serde::{de::DeserializeOwned, Serialize};

use crate::instance::SimState;
use crate::machine::MachineState;

pub(crate) const MAGIC: [u8; 8] = *b"RSFMI2ST";
pub(crate) const FORMAT_VERSION: u32 = 1;
const HEADER: usize = 28;
const TRAILER: usize = 4;

/// Marks a live in-memory FMU state.
pub(crate) const STATE_MAGIC: u64 = 0x4649_5354_4154_4532;

/// What `fmi2FMUstate` points to.
pub(crate) struct Snapshot<M> {
    pub magic: u64,
    pub sim: SimState,
    pub model: M,
}

/// The framed bytes of an FMU state.
pub(crate) fn encode<M: Serialize>(
    guid_hash: &[u8; 8],
    sim: &SimState,
    model: &M,
) -> Result<Vec<u8>, String> {
    let payload = postcard::to_stdvec(&(sim, model))
        .map_err(|e| format!("cannot serialize the state: {e}"))?;
    let mut out = Vec::with_capacity(HEADER + payload.len() + TRAILER);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(guid_hash);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

fn le_u32(b: &[u8]) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[..4]);
    u32::from_le_bytes(a)
}

fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// Check the frame and decode the state.
pub(crate) fn decode<M: DeserializeOwned>(
    guid_hash: &[u8; 8],
    bytes: &[u8],
) -> Result<(SimState, M), String> {
    let n = bytes.len();
    if n < HEADER + TRAILER {
        return Err(format!(
            "{n} bytes are too short for a serialized FMU state (at least {})",
            HEADER + TRAILER
        ));
    }
    if bytes[..8] != MAGIC {
        return Err("the bytes are not a serialized FMU state of this FMU (bad magic)".into());
    }
    let version = le_u32(&bytes[8..12]);
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized FMU state format version {version} is not supported (this FMU writes {FORMAT_VERSION})"
        ));
    }
    if bytes[12..20] != guid_hash[..] {
        return Err("the serialized FMU state belongs to another FMU (GUID hash differs)".into());
    }
    let len = le_u64(&bytes[20..28]);
    let expected = (HEADER + TRAILER) as u64 + len;
    if n as u64 != expected {
        return Err(format!(
            "serialized FMU state is {n} bytes but its header announces {expected} (truncated or extended)"
        ));
    }
    let body_end = n - TRAILER;
    let stored = le_u32(&bytes[body_end..]);
    let actual = crc32fast::hash(&bytes[..body_end]);
    if stored != actual {
        return Err(format!(
            "serialized FMU state is corrupted (CRC-32 {actual:#010x}, stored {stored:#010x})"
        ));
    }
    let (state, rest): ((SimState, M), &[u8]) = postcard::take_from_bytes(&bytes[HEADER..body_end])
        .map_err(|e| format!("serialized FMU state does not decode: {e}"))?;
    if !rest.is_empty() {
        return Err(format!(
            "serialized FMU state has {} undecoded payload bytes",
            rest.len()
        ));
    }
    let sim = state.0;
    if !sim.time.is_finite() || sim.machine == MachineState::Fatal {
        return Err("serialized FMU state holds an invalid time or state".into());
    }
    Ok(state)
}
