//! Building the shared libraries with a nested `cargo build --release --lib`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fmus::FmuSpec;

/// Where cargo and the workspace are.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// The cargo executable (`$CARGO`, set by `cargo run`; else `cargo` on PATH).
    pub cargo: PathBuf,
    /// The workspace root (`$CARGO_MANIFEST_DIR/..`).
    pub root: PathBuf,
    /// `$CARGO_TARGET_DIR` if set (a relative one is taken from the current directory, as
    /// cargo does), else `<root>/target`. (A `build.target-dir` in `.cargo/config.toml`
    /// is not read; set CARGO_TARGET_DIR instead.)
    pub target_dir: PathBuf,
}

impl Workspace {
    /// From the environment `cargo run` provides (falling back to the values at compile
    /// time, so the binary also works when started directly).
    pub fn from_env() -> Self {
        let manifest = std::env::var_os("CARGO_MANIFEST_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")));
        let root = manifest
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| manifest.clone());
        let target_dir = match std::env::var_os("CARGO_TARGET_DIR") {
            Some(t) if !t.is_empty() => {
                let t = PathBuf::from(t);
                if t.is_absolute() {
                    t
                } else {
                    std::env::current_dir()
                        .map(|d| d.join(&t))
                        .unwrap_or_else(|_| root.join(&t))
                }
            }
            _ => root.join("target"),
        };
        let cargo = std::env::var_os("CARGO")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("cargo"));
        Self {
            cargo,
            root,
            target_dir,
        }
    }

    /// `<target>/release/lib<lib_name>.so`.
    pub fn shared_object(&self, spec: &FmuSpec) -> PathBuf {
        self.target_dir
            .join("release")
            .join(format!("lib{}.so", spec.lib_name))
    }

    /// Run `cargo build --release --lib -p <package>...` in the workspace root.
    pub fn build(&self, specs: &[FmuSpec]) -> Result<(), String> {
        let mut cmd = Command::new(&self.cargo);
        cmd.current_dir(&self.root)
            .args(["build", "--release", "--lib"])
            .env("CARGO_TARGET_DIR", &self.target_dir);
        for s in specs {
            cmd.args(["-p", s.package]);
        }
        eprintln!("packaging: running {cmd:?}");
        let status = cmd
            .status()
            .map_err(|e| format!("cannot run {}: {e}", self.cargo.display()))?;
        if status.success() {
            Ok(())
        } else {
            Err(format!("cargo build failed ({status})"))
        }
    }
}
