//! Building the shared libraries with a nested cargo build of the `fmu-release` profile
//! (the release code generation without debug info and local symbols, see the root
//! `Cargo.toml`).
//!
//! Two toolchains: [`Toolchain::Portable`] (the default) links with `cargo zigbuild` against
//! the glibc 2.17 symbol versions, so the FMUs load on any x86_64 Linux from 2012 on (RHEL 7,
//! Ubuntu 14.04, Debian 8 and later); [`Toolchain::Native`] is a plain `cargo build`, whose
//! binaries need the build machine's glibc (or newer).

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fmus::FmuSpec;

/// The cargo profile of the FMU shared libraries (root `Cargo.toml`).
pub const PROFILE: &str = "fmu-release";

/// The Rust target of `binaries/linux64`.
pub const TARGET: &str = "x86_64-unknown-linux-gnu";

/// The oldest glibc the portable binaries need: cargo-zigbuild's target suffix.
pub const PORTABLE_GLIBC: &str = "2.17";

/// How the shared libraries are linked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Toolchain {
    /// `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17` (zig as the linker, glibc 2.17
    /// symbol versions). cargo-zigbuild and zig come from `requirements.txt` (`make venv`).
    #[default]
    Portable,
    /// `cargo build` with the host's linker and glibc.
    Native,
}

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

    /// Where cargo writes the library: `<target>/x86_64-unknown-linux-gnu/fmu-release/
    /// lib<lib_name>.so` (portable) or `<target>/fmu-release/lib<lib_name>.so` (native).
    pub fn built_object(&self, spec: &FmuSpec, toolchain: Toolchain) -> PathBuf {
        let dir = match toolchain {
            Toolchain::Portable => self.target_dir.join(TARGET).join(PROFILE),
            Toolchain::Native => self.target_dir.join(PROFILE),
        };
        dir.join(format!("lib{}.so", spec.lib_name))
    }

    /// The default folder of the packaged archives, `target/fmu`.
    pub fn fmu_dir(&self) -> PathBuf {
        self.target_dir.join("fmu")
    }

    /// Where `make fmus` writes `spec`'s archive: `target/fmu/<modelIdentifier>.fmu`.
    pub fn packaged_fmu(&self, spec: &FmuSpec) -> PathBuf {
        self.fmu_dir()
            .join(format!("{}.fmu", spec.model_identifier()))
    }

    /// The library that goes into the FMU: [`Self::built_object`] without debug info, in the
    /// `stripped/` folder beside it ([`Self::strip`] writes it).
    pub fn shared_object(&self, spec: &FmuSpec, toolchain: Toolchain) -> PathBuf {
        let built = self.built_object(spec, toolchain);
        let name = built.file_name().map(PathBuf::from).unwrap_or_default();
        built
            .parent()
            .map(|d| d.join("stripped").join(&name))
            .unwrap_or(name)
    }

    /// `objcopy --strip-debug` (`$OBJCOPY` if set; binutils, which the Rust toolchain's C
    /// linker brings) from each built library to its [`Self::shared_object`]: the debug
    /// sections go, the symbol table stays.
    pub fn strip(&self, specs: &[FmuSpec], toolchain: Toolchain) -> Result<(), String> {
        let objcopy = std::env::var_os("OBJCOPY")
            .filter(|o| !o.is_empty())
            .unwrap_or_else(|| OsString::from("objcopy"));
        for s in specs {
            let (from, to) = (
                self.built_object(s, toolchain),
                self.shared_object(s, toolchain),
            );
            if let Some(dir) = to.parent() {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            }
            let status = Command::new(&objcopy)
                .arg("--strip-debug")
                .arg(&from)
                .arg(&to)
                .status()
                .map_err(|e| {
                    format!(
                        "cannot run {}: {e} (binutils; or set OBJCOPY)",
                        objcopy.to_string_lossy()
                    )
                })?;
            if !status.success() {
                return Err(format!(
                    "{} --strip-debug {} failed ({status})",
                    objcopy.to_string_lossy(),
                    from.display()
                ));
            }
        }
        Ok(())
    }

    /// The cargo-zigbuild executable: `$CARGO_ZIGBUILD` if set, else the one `make venv`
    /// installs in `<root>/.venv/bin`, else `cargo-zigbuild` on PATH; with the directory to
    /// put first on PATH for it (where `python3 -m ziglang` finds zig).
    fn zigbuild(&self) -> (PathBuf, Option<PathBuf>) {
        if let Some(z) = std::env::var_os("CARGO_ZIGBUILD").filter(|z| !z.is_empty()) {
            let z = PathBuf::from(z);
            let dir = z.parent().map(Path::to_path_buf);
            return (z, dir);
        }
        let venv_bin = self.root.join(".venv").join("bin");
        let venv = venv_bin.join("cargo-zigbuild");
        if venv.is_file() {
            (venv, Some(venv_bin))
        } else {
            (PathBuf::from("cargo-zigbuild"), None)
        }
    }

    /// The rustc flags of the FMU build: the caller's (`CARGO_ENCODED_RUSTFLAGS`, else
    /// `RUSTFLAGS`), then `--remap-path-prefix` for the workspace root and the cargo home,
    /// so the source paths compiled into the binaries (panic locations) do not depend on
    /// where the repository was cloned or who built it: two builds of one commit in
    /// different folders give the same bytes. Encoded as `CARGO_ENCODED_RUSTFLAGS` (0x1f
    /// between flags: paths may hold spaces).
    pub fn rustflags(&self) -> String {
        let mut flags: Vec<String> = match std::env::var("CARGO_ENCODED_RUSTFLAGS") {
            Ok(f) if !f.is_empty() => f.split('\x1f').map(str::to_owned).collect(),
            _ => std::env::var("RUSTFLAGS")
                .unwrap_or_default()
                .split_whitespace()
                .map(str::to_owned)
                .collect(),
        };
        let cargo_home = std::env::var_os("CARGO_HOME")
            .filter(|h| !h.is_empty())
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")));
        let mut remaps = vec![(self.root.clone(), "/build/rollover-fmu")];
        if let Some(home) = cargo_home {
            remaps.push((home, "/build/cargo"));
        }
        for (from, to) in remaps {
            flags.push(format!("--remap-path-prefix={}={to}", from.display()));
        }
        flags.join("\x1f")
    }

    /// Build the shared libraries of `specs` in the workspace root with `toolchain`.
    pub fn build(&self, specs: &[FmuSpec], toolchain: Toolchain) -> Result<(), String> {
        let mut cmd = match toolchain {
            Toolchain::Native => {
                let mut c = Command::new(&self.cargo);
                c.arg("build");
                c
            }
            Toolchain::Portable => {
                let (zigbuild, dir) = self.zigbuild();
                let mut c = Command::new(&zigbuild);
                c.arg("zigbuild")
                    .arg("--target")
                    .arg(format!("{TARGET}.{PORTABLE_GLIBC}"))
                    // cargo-zigbuild runs cargo itself: the same one as this build.
                    .env("CARGO", &self.cargo);
                if let Some(dir) = dir {
                    let mut path = OsString::from(dir.as_os_str());
                    if let Some(old) = std::env::var_os("PATH") {
                        path.push(":");
                        path.push(old);
                    }
                    c.env("PATH", path);
                }
                c
            }
        };
        cmd.current_dir(&self.root)
            .args(["--profile", PROFILE, "--lib", "--locked"])
            .env("CARGO_TARGET_DIR", &self.target_dir)
            .env("CARGO_ENCODED_RUSTFLAGS", self.rustflags())
            .env_remove("RUSTFLAGS");
        for s in specs {
            cmd.args(["-p", s.package]);
        }
        eprintln!("packaging: running {cmd:?}");
        let status = cmd.status().map_err(|e| match toolchain {
            Toolchain::Portable => format!(
                "cannot run {:?}: {e}\n  the portable build needs cargo-zigbuild and zig \
                 (`make venv` installs both from requirements.txt); `--native` links against \
                 this machine's glibc instead",
                cmd.get_program()
            ),
            Toolchain::Native => format!("cannot run {}: {e}", self.cargo.display()),
        })?;
        if status.success() {
            Ok(())
        } else {
            Err(format!("{:?} failed ({status})", cmd.get_program()))
        }
    }
}
