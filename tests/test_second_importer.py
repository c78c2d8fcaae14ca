"""A second, independent importer: the Rust `fmi` crate (rust-fmi 0.8, tests/rust-import) loads
the packaged FMUs, runs them, and writes every output at every communication point to a CSV.
The same runs through fmpy must give the same numbers, bit for bit (same binary, same inputs,
same call sequence; only the wall-clock output `solve_time` is left out). The fmpy side is the
package's one coupling loop (truckroll.cosim.run_closed_loop), so this also checks that loop against
an importer written independently of it.

This checks, beyond fmpy: that another importer's XML parser (fmi-schema, strict about unknown
attributes and elements) accepts modelDescription.xml, that the shared library loads and
instantiates through another loader with another callback struct, and that the results do not
depend on the importer.
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace

import pytest

from truckroll.cosim import run_closed_loop

H = 0.01
STOP = 3.0  # through the S1 wind step at 2 s
S1_PLANT = {"wind_profile": 1, "wind_t0": 2.0, "wind_v0": 220 / 3.6,
            "noise_power_roll_rate": 0.0, "noise_power_roll_angle": 0.0}
NONDETERMINISTIC = {"ctrl.solve_time", "solve_time"}


def run_rust(exe: Path, args: list[str], out: Path) -> dict[str, list[float]]:
    proc = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=600)
    if proc.returncode < 0:
        pytest.fail(f"rust-import crashed with signal {-proc.returncode}\n{proc.stderr[-4000:]}",
                    pytrace=False)
    assert proc.returncode == 0, f"rust-import {args[0]} failed:\n{proc.stderr[-4000:]}"
    return read_csv(out)


def read_csv(path: Path) -> dict[str, list[float]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: [float(r[i]) for r in body] for i, h in enumerate(head)}


def run_fmpy(plant_path: Path, ctrl_path: Path | None) -> dict[str, list[float]]:
    """The same run through fmpy: the package's coupling loop (truckroll.cosim.run_closed_loop, the
    loop of every other Python run; doStep with the step H at every step, as the Rust importer),
    its log in the Rust importer's columns: time, every plant output, "ctrl." + every controller
    output (the applied commands and Y_ref are left out)."""
    scenario = SimpleNamespace(name="second importer", plant_params=dict(S1_PLANT))
    run = run_closed_loop(plant_path, ctrl_path, scenario, None, t_end=STOP, dt=H, constant_step=True)
    plant_out = run.meta["plant_outputs"]
    cols = {"time": run["time"], **{n: run[n] for n in plant_out}}
    for n in run.meta["controller_outputs"]:
        cols["ctrl." + n] = run["ctrl_" + n if n in plant_out else n]
    return {k: [float(x) for x in v] for k, v in cols.items()}


def assert_same(rust: dict, py: dict):
    assert list(rust) == list(py), f"columns differ:\n{list(rust)}\n{list(py)}"
    diffs = []
    for name in rust:
        if name in NONDETERMINISTIC:
            continue
        a, b = rust[name], py[name]
        assert len(a) == len(b), name
        assert all(math.isfinite(x) for x in a), f"{name}: non-finite value in the Rust run"
        bad = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        if bad:
            worst = max(abs(a[i] - b[i]) for i in bad)
            diffs.append(f"{name}: {len(bad)} of {len(a)} differ, first at row {bad[0]}, "
                         f"max |diff| {worst:.3g}")
    assert diffs == [], "\n".join(diffs)


def set_args(flag: str, params: dict) -> list[str]:
    out = []
    for k, v in params.items():
        out += [flag, f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}"]
    return out


def test_plant_same_in_both_importers(rust_importer, plant_fmu, tmp_path):
    out = tmp_path / "plant_rust.csv"
    rust = run_rust(rust_importer, ["plant", str(plant_fmu), "--stop", str(STOP),
                                    "--step", str(H), *set_args("--set-plant", S1_PLANT),
                                    str(out)], out)
    py = run_fmpy(plant_fmu, None)
    assert len(rust["time"]) == round(STOP / H) + 1
    assert_same(rust, py)
    # The run is not trivial: the wind step at 2 s moves the truck.
    wind = rust["wind_force"]
    assert max(abs(x) for x in wind[:150]) == 0.0 < max(abs(x) for x in wind[-50:])
    assert max(abs(x) for x in rust["LTR"][-90:]) > 0.1


def test_coupled_loop_same_in_both_importers(rust_importer, plant_fmu, controller_fmu,
                                             tmp_path):
    out = tmp_path / "coupled_rust.csv"
    rust = run_rust(rust_importer, ["coupled", str(plant_fmu), str(controller_fmu), str(out),
                                    "--stop", str(STOP), "--step", str(H),
                                    *set_args("--set-plant", S1_PLANT)], out)
    py = run_fmpy(plant_fmu, controller_fmu)
    assert_same(rust, py)
    assert max(abs(x) for x in rust["ctrl.delta_f_cmd"][-90:]) > 0.0, "controller never acted"


def _valgrind() -> str:
    exe = shutil.which("valgrind")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("valgrind is missing (.ci/run installs it)", pytrace=False)
        pytest.skip("valgrind not installed (apt-get install valgrind)")
    return exe


def _memcheck(args: list[str]) -> subprocess.CompletedProcess:
    # Errors only (invalid reads/writes, uses of uninitialised values, bad frees): the
    # per-process model tables the FMUs cache in statics show up as "lost" once the importer
    # unloads the library, which is not a per-instance leak.
    return subprocess.run([_valgrind(), "-q", "--error-exitcode=99", "--leak-check=no", *args],
                          capture_output=True, text=True, timeout=1200)


@pytest.mark.slow
def test_coupled_run_is_memcheck_clean(rust_importer, plant_fmu, controller_fmu, tmp_path):
    out = tmp_path / "vg.csv"
    proc = _memcheck([str(rust_importer), "coupled", str(plant_fmu), str(controller_fmu),
                      str(out), "--stop", "0.5", "--step", str(H),
                      *set_args("--set-plant", {**S1_PLANT, "wind_t0": 0.1})])
    assert proc.returncode == 0, proc.stderr[-6000:]
    assert len(read_csv(out)["time"]) == 51


@pytest.mark.slow
@pytest.mark.parametrize("name", ["TruckPlant", "RolloverController"])
def test_refused_calls_are_memcheck_clean(rust_importer, fmu_paths, name, tmp_path):
    """Refusals (unknown vr, NaN, bad steps, corrupted states) and the state round trip,
    through the second importer's API, under valgrind: every refusal is an error, no memory
    error anywhere."""
    report = tmp_path / "abuse.txt"
    proc = _memcheck([str(rust_importer), "abuse", str(fmu_paths[name]), str(report)])
    assert proc.returncode == 0, proc.stderr[-6000:]
    text = report.read_text()
    assert "replays bit for bit" in text and text.count("refused as expected") >= 9, text
