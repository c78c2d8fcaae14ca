"""Session fixtures shared by the whole harness: the repository root and the packaged FMUs.

The FMUs are (re)built once per session with `cargo run --release -p packaging` when a file is
missing or older than any Rust source, manifest or the lock file of the workspace, so `pytest`
always tests what the sources say.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
FMU_DIR = REPO_ROOT / "target" / "fmu"
PLANT_FMU = FMU_DIR / "TruckPlant.fmu"
CONTROLLER_FMU = FMU_DIR / "RolloverController.fmu"

# What packaging reads: the crates that end up inside the FMUs (not tools/, which none of them links).
SOURCE_DIRS = ["fmi2", "modelDescription", "truck-params", "fmu-plant", "fmu-controller", "packaging"]


def newest_source_mtime(root: Path = REPO_ROOT) -> float:
    """Modification time of the newest Rust source or manifest that goes into the FMUs."""
    files = [root / "Cargo.toml", root / "Cargo.lock"]
    for d in SOURCE_DIRS:
        base = root / d
        files += list(base.rglob("*.rs")) + list(base.rglob("Cargo.toml"))
    return max((f.stat().st_mtime for f in files if f.exists()), default=0.0)


def fmus_stale(paths=(PLANT_FMU, CONTROLLER_FMU)) -> bool:
    if not all(p.exists() for p in paths):
        return True
    oldest = min(p.stat().st_mtime for p in paths)
    return oldest < newest_source_mtime()


def build_fmus() -> None:
    """`cargo run --release -p packaging`, failing the session with cargo's output."""
    cmd = ["cargo", "run", "--release", "-p", "packaging"]
    proc = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(
            f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}",
            pytrace=False,
        )


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def fmu_paths() -> dict[str, Path]:
    """Both packaged FMUs, built once per session if missing or stale."""
    if fmus_stale():
        build_fmus()
    missing = [str(p) for p in (PLANT_FMU, CONTROLLER_FMU) if not p.exists()]
    if missing:
        pytest.fail(f"packaging ran but did not write {missing}", pytrace=False)
    return {"TruckPlant": PLANT_FMU, "RolloverController": CONTROLLER_FMU}


@pytest.fixture(scope="session")
def plant_fmu(fmu_paths) -> Path:
    return fmu_paths["TruckPlant"]


@pytest.fixture(scope="session")
def controller_fmu(fmu_paths) -> Path:
    return fmu_paths["RolloverController"]


@pytest.fixture(params=["TruckPlant", "RolloverController"])
def any_fmu(request, fmu_paths) -> Path:
    """Each FMU in turn, for tests that hold for both."""
    return fmu_paths[request.param]


@pytest.fixture(scope="session")
def child_env() -> dict[str, str]:
    """Environment for a child Python that imports the test modules (tests/ on the path; truckroll is
    installed in the venv)."""
    env = dict(os.environ)
    tests = str(REPO_ROOT / "tests")
    env["PYTHONPATH"] = tests + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("PYTHONFAULTHANDLER", "1")
    return env


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory, plant_fmu, controller_fmu, child_env) -> Path:
    """`python -m truckroll.reproduce` as `make reproduce` runs it (full horizon, every row), once per
    session into a temporary folder; returns the folder (metrics.json, one CSV per run)."""
    import subprocess
    import sys

    out = tmp_path_factory.mktemp("reproduce")
    cmd = [sys.executable, "-m", "truckroll.reproduce", "--out", str(out),
           "--plant", str(plant_fmu), "--controller", str(controller_fmu)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=child_env, timeout=1800, cwd=REPO_ROOT)
    if proc.returncode != 0 or not (out / "metrics.json").is_file():
        pytest.fail(f"truckroll.reproduce failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}",
                    pytrace=False)
    return out


@pytest.fixture(scope="session")
def rust_importer() -> Path:
    """tests/rust-import (the second importer, on the Rust `fmi` crate), built once per session."""
    import shutil

    if shutil.which("cargo") is None:
        pytest.fail("cargo not found", pytrace=False)
    manifest = REPO_ROOT / "tests" / "rust-import" / "Cargo.toml"
    proc = subprocess.run(["cargo", "build", "--release", "--manifest-path", str(manifest)],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, (
        "building tests/rust-import failed (it needs libclang for bindgen: "
        f"apt-get install libclang-dev)\n{proc.stderr[-6000:]}")
    exe = REPO_ROOT / "tests" / "rust-import" / "target" / "release" / "rust-import"
    assert exe.exists()
    return exe


@pytest.fixture(scope="session")
def controller_dump():
    """`cargo run --release -p rollover-tools --bin NAME` (lqc_dump, dob_dump) parsed as JSON, run
    once per session and shared by the test modules that check the dumps against scipy/numpy."""
    cache: dict[str, dict] = {}

    def get(bin_name: str) -> dict:
        if bin_name not in cache:
            out = subprocess.run(
                ["cargo", "run", "--quiet", "--release", "-p", "rollover-tools", "--bin", bin_name],
                cwd=REPO_ROOT, check=True, capture_output=True, text=True, timeout=1200,
            )
            cache[bin_name] = json.loads(out.stdout)
        return cache[bin_name]

    return get
