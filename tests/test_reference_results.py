"""What each FMU carries for a user who has only the .fmu: the reference result (laid out as the FMI
project's Reference FMUs carry theirs: extra/org.fmi-standard.fmi-ls-ref/ with a manifest, an output
file and here an input file), the documentation page with the coupling table, the figures, and the
metadata attributes.

The oracle for the reference result is an independent importer: fmpy's `simulate_fmu` replays
`<id>_in.csv` on the packaged binary and must give `<id>_out.csv` bit for bit; the coupling the page
documents must be the harness's own (python/truckroll/cosim.py).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv

from truckroll.cosim import CTRL_TO_PLANT, PLANT_TO_CTRL

REF_DIR = "extra/org.fmi-standard.fmi-ls-ref"
NOT_REPRODUCIBLE = {"solve_time"}


def entries(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as z:
        return {n: z.read(n) for n in z.namelist()}


def test_manifest_names_the_result_and_input_files(any_fmu):
    files = entries(any_fmu)
    root = ET.fromstring(files[f"{REF_DIR}/fmi-ls-manifest.xml"])
    ns = "{http://fmi-standard.org/fmi-ls-manifest}"
    assert root.tag == "fmiReferences"
    assert root.get(f"{ns}fmi-ls-name") == "org.fmi-standard.fmi-ls-ref"
    related = {r.get("role"): r.get("source") for r in root.iter("Related")}
    assert related == {"input": f"{any_fmu.stem}_in.csv", "result": f"{any_fmu.stem}_out.csv"}
    for source in related.values():
        assert f"{REF_DIR}/{source}" in files


def test_the_reference_covers_every_input_and_output(any_fmu, tmp_path):
    md = read_model_description(str(any_fmu))
    files = entries(any_fmu)
    header = lambda name: files[f"{REF_DIR}/{name}"].decode().split("\n", 1)[0].split(",")  # noqa: E731
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.name not in NOT_REPRODUCIBLE]
    assert header(f"{any_fmu.stem}_in.csv") == ["time"] + inputs
    assert header(f"{any_fmu.stem}_out.csv") == ["time"] + outputs
    de = md.defaultExperiment
    out = read_csv_bytes(files[f"{REF_DIR}/{any_fmu.stem}_out.csv"], tmp_path)
    n = round((float(de.stopTime) - float(de.startTime)) / float(de.stepSize))
    assert len(out) == n + 1
    assert out["time"][0] == float(de.startTime) and out["time"][-1] == pytest.approx(float(de.stopTime))


def read_csv_bytes(data: bytes, tmp_path: Path, name: str = "x.csv"):
    p = tmp_path / name
    p.write_bytes(data)
    return read_csv(str(p))


def test_fmpy_replays_the_reference_bit_for_bit(any_fmu, tmp_path):
    files = entries(any_fmu)
    inputs = read_csv_bytes(files[f"{REF_DIR}/{any_fmu.stem}_in.csv"], tmp_path, "in.csv")
    ref = read_csv_bytes(files[f"{REF_DIR}/{any_fmu.stem}_out.csv"], tmp_path, "out.csv")
    cols = [c for c in ref.dtype.names if c != "time"]
    res = simulate_fmu(str(any_fmu), input=inputs, output=cols, output_interval=0.01)
    assert np.array_equal(res["time"], ref["time"])
    differ = {c: float(np.max(np.abs(res[c].astype(float) - ref[c].astype(float))))
              for c in cols if not np.array_equal(res[c].astype(float), ref[c].astype(float))}
    assert not differ, f"{any_fmu.stem}: fmpy's replay differs from the reference: {differ}"


def test_the_reference_run_is_a_closed_loop_that_does_something(plant_fmu, controller_fmu, tmp_path):
    """The two files are one closed loop: the controller's inputs are the plant's outputs at the same
    points, the plant's commands the controller's outputs; the wind lifts |LTR| and the controller
    answers (no wheel lifts with the default MPC)."""
    p = entries(plant_fmu)
    c = entries(controller_fmu)
    p_in = read_csv_bytes(p[f"{REF_DIR}/TruckPlant_in.csv"], tmp_path, "p_in.csv")
    p_out = read_csv_bytes(p[f"{REF_DIR}/TruckPlant_out.csv"], tmp_path, "p_out.csv")
    c_in = read_csv_bytes(c[f"{REF_DIR}/RolloverController_in.csv"], tmp_path, "c_in.csv")
    c_out = read_csv_bytes(c[f"{REF_DIR}/RolloverController_out.csv"], tmp_path, "c_out.csv")
    for a, b in PLANT_TO_CTRL.items():
        assert np.array_equal(p_out[a], c_in[b]), (a, b)
    for a, b in CTRL_TO_PLANT.items():
        assert np.array_equal(c_out[a], p_in[b]), (a, b)
    peak = float(np.max(np.abs(p_out["LTR"])))
    assert 0.2 < peak < 1.0, peak
    assert not p_out["wheel_lift"].astype(bool).any()
    assert np.max(np.abs(c_out["delta_f_cmd"])) > np.radians(1.0)


def test_the_page_says_how_to_connect_it(any_fmu):
    files = entries(any_fmu)
    html = files["documentation/index.html"].decode()
    # Every connection of the harness's coupling, as a row of the coupling table.
    rows = re.findall(r"<tr><td>\d+</td><td>(.*?)</td><td>(.*?)</td>", html)
    pairs = {(re.sub(r"<[^>]+>", "", a), re.sub(r"<[^>]+>", "", b)) for a, b in rows}
    expected = {(f"TruckPlant.{a}", f"RolloverController.{b}") for a, b in PLANT_TO_CTRL.items()}
    expected |= {(f"RolloverController.{a}", f"TruckPlant.{b}") for a, b in CTRL_TO_PLANT.items()}
    assert pairs == expected
    assert "communication step" in html.lower() and "0.01 s" in html
    assert "LTR = (Fz_right - Fz_left) / sum Fz" in html
    # The figures it shows are in the archive and are SVG documents.
    for src in re.findall(r'<img src="([^"]+)"', html):
        svg = ET.fromstring(files[f"documentation/{src}"])
        assert svg.tag == "{http://www.w3.org/2000/svg}svg", src
    assert {"closed_loop.svg", "result.svg"} <= set(re.findall(r'<img src="([^"]+)"', html))
    assert 'href="licenses/README.txt"' in html and "documentation/licenses/README.txt" in files


def test_one_author_copyright_licence_and_a_date(fmu_paths):
    mds = [read_model_description(str(p)) for p in fmu_paths.values()]
    for attr in ("author", "copyright", "license", "generationTool", "generationDateAndTime"):
        values = {getattr(md, attr) for md in mds}
        assert len(values) == 1 and None not in values and "" not in values, (attr, values)
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", mds[0].generationDateAndTime)
