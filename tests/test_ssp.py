"""The SSP 1.0 package of the S1 closed loop (python -m truckroll.make_ssp, truckroll.ssp) against the
scripted closed loop (harness.cosim.run_closed_loop).

fmpy 0.3.32's SSP master is Jacobi at a fixed step, like the harness, with four differences listed
in study/ssp.py: (a) coupled inputs are 0.0 on the first step, (b) time is accumulated by repeated
addition, (c) a result row stamped t_k holds the values at t_k + h, (d) one extra step at the end.
(c) and (d) are bookkeeping (rows are aligned here); (a) is reproduced on the harness side with a
hook; (b) vanishes when the step is a power of two (k*h is then exact and equals the accumulated
sum), and then the two runs must agree bit for bit. At the contract's 0.01 s the communication points
differ by up to 3e-13 s, and the difference is bounded, not zero.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd, validate_tree
from lxml import etree

from truckroll import cosim
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS
from truckroll import ssp

T_END = 15.0


@pytest.fixture(scope="module")
def snapshot(tmp_path_factory, plant_fmu, controller_fmu):
    """A copy of both FMUs, so the package and the scripted runs use the same files even if the
    packaged ones are rebuilt meanwhile (other sessions may run `cargo run -p packaging`)."""
    d = tmp_path_factory.mktemp("fmus")
    return shutil.copy2(plant_fmu, d / "TruckPlant.fmu"), shutil.copy2(controller_fmu, d / "RolloverController.fmu")


@pytest.fixture(scope="module")
def package(tmp_path_factory, snapshot):
    out = tmp_path_factory.mktemp("ssp") / "ClosedLoop.ssp"
    return ssp.write_ssp(out, *snapshot)


def _harness(plant_fmu, controller_fmu, dt, first_step_as_fmpy):
    return cosim.run_closed_loop(
        plant_fmu,
        controller_fmu,
        SCENARIOS["S1"],
        CONTROLLER_BY_NAME["MPC"],
        t_end=T_END,
        dt=dt,
        hook=ssp.fmpy_first_step_hook if first_step_as_fmpy else None,
    )


def _require_stable_loop(h):
    """The 0.01-s comparisons bound how far communication points 3e-13 s apart drive two runs apart.
    That bound is only meaningful for a closed loop that keeps its wheels down: past a lift (or an
    unstable controller) any difference grows, and only the bit-for-bit test below is informative."""
    peak = float(np.max(np.abs(h["LTR"])))
    lifted = float(np.sum(h["wheel_lift"])) * (h["time"][1] - h["time"][0])
    assert peak < 1.0 and lifted == 0.0, (
        f"the scripted S1/MPC loop itself is not stable (peak |LTR| {peak:.3f}, wheel lifted {lifted:.2f} s):"
        " see test_closed_loop; the SSP package is checked bit for bit by test_bit_for_bit_with_exact_step"
    )


def _aligned(h, r, name):
    """(harness, ssp) series of `name` on the common grid t_1 .. t_N (see the module docstring)."""
    n = len(h["time"]) - 1
    col = (ssp.PLANT if name in ssp.PLANT_LOGGED else ssp.CONTROLLER) + "." + name
    assert len(r) >= n, f"fmpy ran {len(r)} steps, the harness {n}"
    np.testing.assert_allclose(r["time"][:n] + (h["time"][1] - h["time"][0]), h["time"][1 : n + 1], atol=1e-9)
    return h[name][1 : n + 1].astype(float), r[col][:n].astype(float)


# --------------------------------------------------------------------------------------------------
# The package itself
# --------------------------------------------------------------------------------------------------


def test_package_layout_and_schema(package):
    with zipfile.ZipFile(package) as z:
        assert sorted(z.namelist()) == sorted(["SystemStructure.ssd", ssp.PLANT_SOURCE, ssp.CONTROLLER_SOURCE])
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    # the official SSP 1.0 schemas (Modelica Association), as fmpy ships them; raises on a violation
    validate_tree(root, "SystemStructureDescription.xsd")
    # the inline parameter set is not checked by the SSD schema (xs:any, lax): check it against SSV 1.0
    (pset,) = root.findall(".//{http://ssp-standard.org/SSP1/SystemStructureParameterValues}ParameterSet")
    validate_tree(pset, "SystemStructureParameterValues.xsd")
    assert ssp.read_experiment(package) == (0.0, 15.0, 0.01)


def test_omsimulator_annotation(package):
    """The System carries the vendor annotation OMSimulator 2.x needs (its system type and step),
    as its SSD reader finds it: the first ssc:Annotation of the System's ssd:Annotations has type
    org.openmodelica and holds oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster with a
    non-empty description (OMSimulator's fixed-step master "oms-ma") and the package's step; the
    names carry exactly these prefixes (OMSimulator matches prefixed names literally); the
    attributes are the ones OMSimulator's schema/oms.xsd requires, as xs:decimal literals. The
    schema check of the whole SSD (SSP 1.0) is test_package_layout_and_schema."""
    with zipfile.ZipFile(package) as z:
        raw = z.read("SystemStructure.ssd").decode("utf-8")
    root = etree.fromstring(raw.encode("utf-8"))
    ns = {k: v for k, v in ssp.NS.items()}
    (system,) = root.findall("ssd:System", ns)
    assert etree.QName(system[-1]).localname == "Annotations"  # the schema's place: System's last child
    anns = system.findall("ssd:Annotations/ssc:Annotation", ns)
    assert [a.get("type") for a in anns] == ["org.openmodelica"]
    (oms,) = anns[0]
    assert oms.tag == f"{{{ssp.NS['oms']}}}Annotations"
    (info,) = oms
    assert info.tag == f"{{{ssp.NS['oms']}}}SimulationInformation"
    (fsm,) = info
    assert fsm.tag == f"{{{ssp.NS['oms']}}}FixedStepMaster"
    assert set(fsm.attrib) == {"description", "stepSize", "relativeTolerance"}
    assert fsm.get("description") == "oms-ma"
    decimal = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)$")
    assert decimal.match(fsm.get("stepSize")) and decimal.match(fsm.get("relativeTolerance")), fsm.attrib
    for literal in ("<ssd:System ", "<ssd:Annotations>", '<ssc:Annotation type="org.openmodelica">',
                    "<oms:Annotations>", "<oms:SimulationInformation>", "<oms:FixedStepMaster "):
        assert literal in raw, literal
    # the same step in both annotations, and the project's own annotation is still there
    assert ssp.read_oms_step(package) == ssp.read_experiment(package)[2] == 0.01


@pytest.mark.parametrize("dt", [2.0**-7, 1e-5, 0.01, 1.0 / 3.0])
def test_oms_step_is_the_exact_double(tmp_path, snapshot, dt):
    """The step is written as a decimal without exponent that reads back as the same double."""
    pkg = ssp.write_ssp(tmp_path / "s.ssp", *snapshot, dt=dt, t_end=1.0)
    assert ssp.read_oms_step(pkg) == ssp.read_experiment(pkg)[2] == dt


def test_connections_are_the_coupling_contract(package):
    ssd = read_ssd(str(package))
    got = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    want = {(ssp.PLANT, a, ssp.CONTROLLER, b) for a, b in cosim.PLANT_TO_CTRL.items()}
    want |= {(ssp.CONTROLLER, a, ssp.PLANT, b) for a, b in cosim.CTRL_TO_PLANT.items()}
    assert got == want and len(got) == 12
    comps = {c.name: c for c in ssd.system.elements}
    assert comps[ssp.PLANT].source == ssp.PLANT_SOURCE
    assert comps[ssp.CONTROLLER].source == ssp.CONTROLLER_SOURCE
    # every input connector is connected (fmpy's get_connections needs it)
    for comp in comps.values():
        for con in comp.connectors:
            if con.kind == "input":
                assert any(e == comp.name and n == con.name for _, _, e, n in got), con.name


def test_bindings_are_the_s1_parameters(package):
    ps = ssp.parameter_set(package)
    plant, ctrl = ssp.s1_parameters()
    want = {f"{ssp.PLANT}.{k}": v for k, v in plant.items()} | {f"{ssp.CONTROLLER}.{k}": v for k, v in ctrl.items()}
    got = {p.name: (p.type, p.value) for p in ps.parameters}
    assert set(got) == set(want)
    for name, v in want.items():
        typ, s = got[name]
        if typ == "Real":
            assert float(s) == float(v), name  # exact: written with repr
        elif typ == "Integer":
            assert int(s) == int(v), name
        else:
            assert typ == "Boolean" and s == "true" and v is True, name
    assert want["plant.wind_profile"] == 1 and want["plant.wind_t0"] == 2.0
    assert want["plant.wind_v0"] == pytest.approx(220.0 / 3.6, rel=1e-15) and want["controller.controller"] == 2


def test_false_boolean_binding_is_refused(snapshot):
    _, ctrl = ssp.s1_parameters()
    ctrl["drc"] = False
    with pytest.raises(ValueError, match="Boolean"):
        ssp.build_ssd(*snapshot, controller_params=ctrl)


def test_fmpy_applies_only_the_parameter_set_argument(package):
    """fmpy 0.3.32 ignores the .ssd's bindings: without parameter_set no wind is ever applied."""
    from fmpy.ssp.simulation import simulate_ssp

    bare = simulate_ssp(str(package), stop_time=3.0, step_size=0.01)
    bound = ssp.simulate(package, stop_time=3.0)
    assert np.all(bare["plant.wind_force"] == 0.0)
    late = bound["time"] >= 2.1
    assert np.all(bound["plant.wind_force"][late] > 1e4)


def test_make_ssp_cli(tmp_path, snapshot, repo_root):
    plant_fmu, controller_fmu = snapshot
    out = tmp_path / "x" / "ClosedLoop.ssp"
    cmd = [sys.executable, "-m", "truckroll.make_ssp", "--out", str(out)]
    cmd += ["--plant", str(plant_fmu), "--controller", str(controller_fmu)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=repo_root)
    assert proc.returncode == 0, proc.stderr
    with zipfile.ZipFile(out) as z, zipfile.ZipFile(ssp.write_ssp(tmp_path / "y.ssp", plant_fmu, controller_fmu)) as y:
        assert z.read("SystemStructure.ssd") == y.read("SystemStructure.ssd")


# --------------------------------------------------------------------------------------------------
# simulate_ssp against the scripted loop
# --------------------------------------------------------------------------------------------------


def test_bit_for_bit_with_exact_step(tmp_path, snapshot):
    """Step 2^-7 s: the accumulated and the multiplied times are the same doubles, and the
    harness's first step sees fmpy's zeros; then every recorded signal is identical over 15 s."""
    plant_fmu, controller_fmu = snapshot
    dt = 2.0**-7
    pkg = ssp.write_ssp(tmp_path / "exact.ssp", plant_fmu, controller_fmu, dt=dt, t_end=T_END)
    r = ssp.simulate(pkg)
    h = _harness(plant_fmu, controller_fmu, dt, first_step_as_fmpy=True)
    assert len(r) == len(h["time"]) - 1 == 1920
    for name in ssp.PLANT_LOGGED + ssp.CONTROLLER_LOGGED:
        a, b = _aligned(h, r, name)
        assert np.array_equal(a, b), f"{name}: max |diff| {np.max(np.abs(a - b))}"
    a, _ = _aligned(h, r, "LTR")
    assert np.max(np.abs(a)) > 0.3  # the wind did act (the comparison is not of two quiet runs)


@pytest.fixture(scope="module")
def ssp_run(package):
    return ssp.simulate(package)


def test_contract_step_same_first_step(ssp_run, snapshot):
    """Step 0.01 s: only the communication points differ (<= 3e-13 s, by accumulation). Bound:
    |dLTR| <= 1e-9 (measured about 2e-11; a time shift of 3e-13 s times LTR rates of order 10 1/s
    gives 3e-12 per step, which the loop may amplify a few times)."""
    h = _harness(*snapshot, 0.01, first_step_as_fmpy=True)
    _require_stable_loop(h)
    a, b = _aligned(h, ssp_run, "LTR")
    assert np.max(np.abs(a - b)) <= 1e-9
    la, lb = _aligned(h, ssp_run, "wheel_lift")
    assert np.array_equal(la, lb)


def test_contract_step_plain_harness(ssp_run, snapshot):
    """The plain harness (first step with the initialized outputs) against fmpy (zeros): the
    difference is a start-up transient (the controller's first step sees vx = 0 and measurements 0)
    that decays: each later window's max |dLTR| is below the earlier one's, and S1's figures
    (peak |LTR|, wheel lift) agree."""
    h = _harness(*snapshot, 0.01, first_step_as_fmpy=False)
    _require_stable_loop(h)
    a, b = _aligned(h, ssp_run, "LTR")
    t = h["time"][1:]
    d = np.abs(a - b)
    windows = [(0.0, 1.0), (1.0, 2.0), (2.0, 5.0), (5.0, 15.01)]
    peaks = [float(d[(t >= lo) & (t < hi)].max()) for lo, hi in windows]
    print("max |dLTR| per window", dict(zip(map(str, windows), peaks)))
    assert all(x > y for x, y in zip(peaks, peaks[1:])), peaks
    assert abs(np.max(np.abs(a)) - np.max(np.abs(b))) <= peaks[2]
    la, lb = _aligned(h, ssp_run, "wheel_lift")
    assert np.array_equal(la, lb)
