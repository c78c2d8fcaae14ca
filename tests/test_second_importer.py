"""A second, independent importer: the Rust `fmi` crate (rust-fmi 0.8, tests/rust-import) loads
the packaged FMUs, runs them, and writes every output at every communication point to a CSV.
The same runs through fmpy must give the same numbers, bit for bit (same binary, same inputs,
same call sequence; only the wall-clock output `solve_time` is left out).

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

import pytest
from test_fmi_behaviour import make_callbacks

H = 0.01
STOP = 3.0  # through the S1 wind step at 2 s
S1_PLANT = {"wind_profile": 1, "wind_t0": 2.0, "wind_v0": 220 / 3.6,
            "noise_power_roll_rate": 0.0, "noise_power_roll_angle": 0.0}
# the README's "Coupling" (plant output -> controller input, controller output -> plant input).
PLANT_TO_CTRL = [("roll_rate_meas", "roll_rate_meas"), ("roll_angle_meas", "roll_angle_meas"),
                 ("yaw_rate_meas", "yaw_rate_meas"),
                 ("lateral_acceleration_meas", "lateral_acceleration_meas"),
                 ("Y", "Y_meas"), ("heading", "heading_meas"), ("longitudinal_velocity", "vx"),
                 ("delta_f_driver", "delta_f_driver")]
CTRL_TO_PLANT = [("delta_f_cmd", "delta_f"), ("delta_r_cmd", "delta_r"),
                 ("brake_torque_rl_cmd", "brake_torque_rl"),
                 ("brake_torque_rr_cmd", "brake_torque_rr")]
NONDETERMINISTIC = {"ctrl.solve_time", "solve_time"}


@pytest.fixture(scope="module")
def rust_importer(repo_root) -> Path:
    if shutil.which("cargo") is None:
        pytest.fail("cargo not found", pytrace=False)
    manifest = repo_root / "tests" / "rust-import" / "Cargo.toml"
    proc = subprocess.run(["cargo", "build", "--release", "--manifest-path", str(manifest)],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, (
        "building tests/rust-import failed (it needs libclang for bindgen: "
        f"apt-get install libclang-dev)\n{proc.stderr[-6000:]}")
    exe = repo_root / "tests" / "rust-import" / "target" / "release" / "rust-import"
    assert exe.exists()
    return exe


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


class FmpyRun:
    """An fmpy FMU2Slave with the same call sequence as tests/rust-import."""

    def __init__(self, path: Path, name: str, params: dict, tmp: Path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        unzip = extract(str(path), unzipdir=str(tmp / name))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        # Own callbacks: fmpy's default ones go through its process-wide logger proxy (see
        # test_fmi_behaviour.make_callbacks), which other tests in this process may have
        # pointed at a logger that no longer exists.
        self.log: list = []
        self.fmu.instantiate(loggingOn=True, callbacks=make_callbacks(self.log))
        for k, v in params.items():
            var = self.vars[k]
            if var.type == "Real":
                self.fmu.setReal([var.valueReference], [float(v)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(v)])
            else:
                self.fmu.setInteger([var.valueReference], [int(v)])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]

    def vr(self, name):
        return self.vars[name].valueReference

    def record(self, prefix: str, row: dict):
        for v in self.outputs:
            if v.type == "Real":
                x = self.fmu.getReal([v.valueReference])[0]
            elif v.type == "Boolean":
                x = float(bool(self.fmu.getBoolean([v.valueReference])[0]))
            else:
                x = float(self.fmu.getInteger([v.valueReference])[0])
            row[prefix + v.name] = x

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def run_fmpy(plant_path: Path, ctrl_path: Path | None, tmp: Path) -> dict[str, list[float]]:
    plant = FmpyRun(plant_path, "plant", S1_PLANT, tmp)
    ctrl = FmpyRun(ctrl_path, "ctrl", {}, tmp) if ctrl_path else None
    cols: dict[str, list[float]] = {}

    def record(t):
        row = {"time": t}
        plant.record("", row)
        if ctrl:
            ctrl.record("ctrl.", row)
        for k, v in row.items():
            cols.setdefault(k, []).append(v)

    record(0.0)
    n = round(STOP / H)
    for k in range(n):
        t = k * H
        if ctrl:
            # Jacobi, as the harness: both FMUs' outputs at t are read before either steps
            to_ctrl = [(q, plant.fmu.getReal([plant.vr(p)])) for p, q in PLANT_TO_CTRL]
            to_plant = [(p, ctrl.fmu.getReal([ctrl.vr(q)])) for q, p in CTRL_TO_PLANT]
            for q, x in to_ctrl:
                ctrl.fmu.setReal([ctrl.vr(q)], x)
            ctrl.fmu.setReal([ctrl.vr("Y_ref")], [0.0])
            for p, x in to_plant:
                plant.fmu.setReal([plant.vr(p)], x)
        plant.fmu.doStep(t, H)
        if ctrl:
            ctrl.fmu.doStep(t, H)
        record((k + 1) * H)
    plant.close()
    if ctrl:
        ctrl.close()
    return cols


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
    py = run_fmpy(plant_fmu, None, tmp_path)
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
    py = run_fmpy(plant_fmu, controller_fmu, tmp_path)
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
