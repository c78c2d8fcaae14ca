//! Who made the FMUs and under which licence: one set of values for every FMU of the
//! workspace (each model's variable table takes them from here), so the archives cannot
//! disagree. The licence is the workspace's `license` (root `Cargo.toml`); its text is the
//! repository's `LICENSE`, which packaging copies into each FMU's `documentation/licenses/`.

/// `author` of every FMU.
pub const AUTHOR: &str = "rollover-fmu project";

/// `copyright` of every FMU.
pub const COPYRIGHT: &str = "Copyright (c) 2026 the rollover-fmu project authors";

/// `license` of every FMU: the workspace's SPDX expression, with where the texts are.
pub const LICENSE: &str = concat!(
    env!("CARGO_PKG_LICENSE"),
    " (this project; the licences of the linked crates: documentation/licenses/)"
);

/// `generationTool` of every FMU.
pub const GENERATION_TOOL: &str = concat!(
    "rollover-fmu ",
    env!("CARGO_PKG_VERSION"),
    " packaging (Rust; model-description writer)"
);
