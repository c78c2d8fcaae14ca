"""The fmpy coupling example in README.md runs as written against the packaged FMUs, and prints the
figure the harness's own coupling gives (an oracle, not just a finite number).

The oracle: `harness.cosim.run_closed_loop` (the loop behind `make reproduce` and docs/results.md:
Jacobi, both FMUs read at t and then stepped, a command acting one step later) with the parameters
the README's example sets (read from its code), 5 s at 0.01 s, and the peak |LTR| compared to the
printed one to its three printed decimals (the runs are deterministic). The harness goes its own way
to the same values: name-based value-reference lookup, typed vectorized setters and getters.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys

import ast

from truckroll.cosim import run_closed_loop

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


def _readme_setup_through_the_harness(plant_fmu, controller_fmu, setup: dict) -> float:
    from types import SimpleNamespace

    from truckroll.cosim import CTRL_TO_PLANT, plant_to_ctrl_for

    # the example couples what the harness couples (else the comparison would not be one)
    assert setup["plant_to_ctrl"] == plant_to_ctrl_for(setup["ctrl"]), setup["plant_to_ctrl"]
    assert setup["ctrl_to_plant"] == dict(CTRL_TO_PLANT), setup["ctrl_to_plant"]
    scenario = SimpleNamespace(name="README", plant_params=dict(setup["plant"]), y_ref=lambda t: 0.0)
    cfg = SimpleNamespace(name="README", params=dict(setup["ctrl"]))
    run = run_closed_loop(plant_fmu, controller_fmu, scenario, cfg, t_end=H * N, dt=H, logging_on=False)
    return float(max(abs(x) for x in run["LTR"][1:]))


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
    oracle = _readme_setup_through_the_harness(fmu_paths["TruckPlant"], fmu_paths["RolloverController"], setup)
    print(f"README example prints {printed:.3f}; the same loop through the harness {oracle:.6f}")
    assert f"{oracle:.3f}" == m.group(1), f"README example printed {m.group(1)}, the same loop gives {oracle:.6f}"
