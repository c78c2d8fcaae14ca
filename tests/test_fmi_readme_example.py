"""The fmpy coupling example in README.md runs as written against the packaged FMUs, and prints the
figure the same loop gives through the harness (an oracle, not just a finite number).

The oracle: the README's loop (controller first, its new command applied to the plant over the
same step: Gauss-Seidel, 500 steps of 0.01 s, S1's 220 km/h step wind at 2 s, MPC, every other
parameter at its default; read from the example's code) driven through the harness's name-based `Instance` (tests/harness/cosim.py:
its own value-reference lookup, typed setters and getters), and the peak |LTR| compared to the
printed one to its three printed decimals (the runs are deterministic). The harness's own
coupling (`run_closed_loop`, Jacobi: the command reaches the plant one step later) is not a
comparison for it: that 10 ms delay alone moves this peak by about 0.1.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys

import ast

from harness.cosim import Instance

H, N = 0.01, 500  # the README loop's step and number of steps (checked in its text below)


def readme_python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def readme_setup(code: str) -> dict:
    """What the README's example sets, read from its code: the load(...) keyword parameters of
    the plant and the controller and the two coupling dicts (so the oracle follows the example)."""
    tree = ast.parse(code)
    out = {}

    def value(node):
        return eval(compile(ast.Expression(node), "<README>", "eval"), {})  # README constants only

    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict):
            for tgt in node.targets:
                if isinstance(tgt, ast.Name) and tgt.id in ("plant_to_ctrl", "ctrl_to_plant"):
                    out[tgt.id] = value(node.value)
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "load" and len(node.args) >= 2:
            name = value(node.args[1])
            out[name] = {kw.arg: value(kw.value) for kw in node.keywords}
    assert {"plant", "ctrl", "plant_to_ctrl", "ctrl_to_plant"} <= set(out), out
    assert f"range({N})" in code and f"h, peak = {H}" in code, "the README loop's step or length changed"
    return out


def _readme_loop_through_the_harness(plant_fmu, controller_fmu, setup: dict) -> float:
    p2c, c2p = setup["plant_to_ctrl"], setup["ctrl_to_plant"]
    plant = Instance(plant_fmu, "plant")
    ctrl = Instance(controller_fmu, "ctrl")
    try:
        for inst, params in ((plant, setup["plant"]), (ctrl, setup["ctrl"])):
            inst.fmu.setupExperiment(startTime=0.0)
            inst.fmu.enterInitializationMode()
            inst.set(params, allowed=("parameter",))
            inst.fmu.exitInitializationMode()
        get_p = plant.getter(list(p2c))
        set_c = ctrl.setter(list(p2c.values()) + ["Y_ref"])
        get_c = ctrl.getter(list(c2p))
        set_p = plant.setter(list(c2p.values()))
        ltr = plant.getter(["LTR"])
        peak = 0.0
        for k in range(N):
            t = k * H
            set_c(get_p() + [0.0])
            ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            set_p(get_c())
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            peak = max(peak, abs(ltr()[0]))
        return peak
    finally:
        plant.free()
        ctrl.free()


def test_readme_coupling_example_runs(repo_root, fmu_paths, tmp_path):
    blocks = readme_python_blocks((repo_root / "README.md").read_text())
    assert len(blocks) == 1, "README.md should hold exactly one python example"
    script = tmp_path / "readme_example.py"
    script.write_text(blocks[0])
    proc = subprocess.run([sys.executable, str(script)], cwd=repo_root, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    m = re.search(r"peak \|LTR\| with MPC: (\S+)", proc.stdout)
    assert m, proc.stdout
    printed = float(m.group(1))
    assert math.isfinite(printed)

    setup = readme_setup(blocks[0])
    oracle = _readme_loop_through_the_harness(fmu_paths["TruckPlant"], fmu_paths["RolloverController"], setup)
    print(f"README example prints {printed:.3f}; the same loop through the harness {oracle:.6f}")
    assert f"{oracle:.3f}" == m.group(1), f"README example printed {m.group(1)}, the same loop gives {oracle:.6f}"
