"""The main job's script on a shortened horizon: every output written, every figure finite."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from truckroll.metrics import REQUIRED_KEYS, all_finite
from truckroll.scenarios import CONTROLLERS, SCENARIOS

T_END = 3.0


@pytest.mark.slow
def test_reproduce_short_horizon(tmp_path, plant_fmu, controller_fmu, child_env):
    out = tmp_path / "results"
    cmd = [
        sys.executable,
        "-m",
        "truckroll.reproduce",
        "--out",
        str(out),
        "--t-end",
        str(T_END),
        "--plant",
        str(plant_fmu),
        "--controller",
        str(controller_fmu),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=child_env, timeout=600)
    print(proc.stdout)
    assert proc.returncode == 0, f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"

    rows = json.loads((out / "metrics.json").read_text())
    assert isinstance(rows, list)
    pairs = {(m["scenario"], m["controller"]) for m in rows}
    want = {(s, c.name) for s in SCENARIOS for c in CONTROLLERS}
    assert pairs == want
    for m in rows:
        missing = [k for k in REQUIRED_KEYS if k not in m]
        assert not missing, (m["scenario"], m["controller"], missing)
        assert all_finite(m), m
        for k in REQUIRED_KEYS[2:]:
            assert isinstance(m[k], (int, float)) and math.isfinite(m[k]), (k, m[k])

    n_rows = int(round(T_END / 0.01)) + 1
    for s, c in want:
        path = out / f"{s}_{c}.csv"
        assert path.is_file(), path
        with path.open() as f:
            r = list(csv.reader(f))
        header, body = r[0], r[1:]
        for col in ("time", "LTR", "Y", "wind_force", "cmd_delta_f", "delta_f_cmd", "wind_force_est"):
            assert col in header, (path, col)
        assert len(body) == n_rows, (path, len(body))
        assert all(math.isfinite(float(x)) for row in body for x in row)

    for s in SCENARIOS:
        png = out / f"{s}.png"
        assert png.is_file(), png
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, (png, len(data))

    # the printed table has every row
    for s, c in want:
        assert any(line.startswith(s) and f" {c} " in f" {line} " for line in proc.stdout.splitlines()), (s, c)
