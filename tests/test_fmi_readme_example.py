"""The coupling example in README.md runs as written against the packaged FMUs (the truckroll
package, as a user scripts it), and prints the figure an independent importer gives for the same
loop (an oracle, not just a finite number).

The oracle: the second importer (tests/rust-import, on the Rust `fmi` crate, written without the
Python package) runs the same closed loop, the README's "Coupling" with Jacobi steps, with the
parameters the README's example sets (read from its code), over the example's horizon at its step;
the peak |LTR| of its CSV after the first step must be what the example prints, to its three
printed decimals (the runs are deterministic; tests/test_second_importer.py checks that both
importers agree bit for bit on every output).

The README writes the coupling out for its readers (the "Coupling" paragraph) and the example's step
and S1 parameters literally, for a user to copy; test_readme_coupling_is_the_contracts checks that
those copies say what the closed-loop contract (contract/closed_loop.json) says.
"""

from __future__ import annotations

import ast
import csv
import math
import re
import subprocess
import sys

from truckroll.contract import CONTRACT


def readme_python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def readme_setup(code: str) -> dict:
    """The keyword arguments of the example's run_closed_loop(...) call, read from its code (README
    constants only), so that the oracle follows the example."""
    calls = [
        n for n in ast.walk(ast.parse(code))
        if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "run_closed_loop"
    ]
    assert len(calls) == 1, "the README example should call run_closed_loop once"
    kw = {k.arg: eval(compile(ast.Expression(k.value), "<README>", "eval"), {}) for k in calls[0].keywords}
    assert {"t_end", "dt", "plant_params", "controller_params"} <= set(kw), kw
    return kw


def readme_coupling(text: str) -> tuple[float, dict[str, str], dict[str, str], set[str]]:
    """(communication step, plant -> controller, controller -> plant, road-relative plant outputs) as
    the README's "Coupling" paragraph states them."""
    para = re.search(r"\*\*Coupling\*\* \(communication step (\S+) s\): (.*?)\n\n", text, flags=re.S)
    assert para, "README.md should hold the **Coupling** paragraph"
    body = " ".join(para.group(2).split())
    links, road = body.split(".", 1)[0], body.split(".", 1)[1]
    p2c: dict[str, str] = {}
    c2p: dict[str, str] = {}
    side = p2c  # the clauses from "controller ..." on are the commands back
    for clause in links.split(";"):
        lhs, rhs = clause.split("->")
        if lhs.strip().startswith("controller"):
            side = c2p
        outs, ins = re.findall(r"`([^`]+)`", lhs), re.findall(r"`([^`]+)`", rhs)
        if "same names" in rhs:
            ins = outs
        assert len(outs) == len(ins) > 0, clause
        side.update(zip(outs, ins))
    m = re.search(r"couple the plant's (.*?) to it instead", road)
    assert m, "the Coupling paragraph should name the road-relative sensors"
    return float(para.group(1)), p2c, c2p, set(re.findall(r"`([^`]+)`", m.group(1)))


def test_readme_coupling_is_the_contracts(repo_root):
    """The README's copies of the contract (its Coupling paragraph, the example's step and S1 wind)
    are the contract's."""
    text = (repo_root / "README.md").read_text()
    step, p2c, c2p, road = readme_coupling(text)
    coupling = CONTRACT.coupling
    assert step == coupling.communication_step_s
    assert p2c == coupling.plant_to_controller
    assert c2p == coupling.controller_to_plant
    assert road == set(coupling.road_relative)
    setup = readme_setup(readme_python_blocks(text)[0])
    assert setup["dt"] == coupling.communication_step_s
    # the example's "typhoon step of scenario S1" (220 / 3.6 as a user writes it) is the contract's S1
    assert setup["plant_params"] == CONTRACT.scenarios["S1"].plant


def _rust_peak(exe, plant_fmu, controller_fmu, setup: dict, out) -> float:
    def sets(flag: str, params: dict) -> list[str]:
        args = []
        for k, v in params.items():
            args += [flag, f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}"]
        return args

    cmd = [str(exe), "coupled", str(plant_fmu), str(controller_fmu), str(out), "--stop", repr(float(setup["t_end"])),
           "--step", repr(float(setup["dt"])), *sets("--set-plant", setup["plant_params"]),
           *sets("--set-ctrl", setup["controller_params"])]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == round(setup["t_end"] / setup["dt"]) + 1
    return max(abs(float(r["LTR"])) for r in rows[1:])


def test_readme_coupling_example_runs(repo_root, fmu_paths, rust_importer, tmp_path):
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
    oracle = _rust_peak(rust_importer, fmu_paths["TruckPlant"], fmu_paths["RolloverController"], setup,
                        tmp_path / "readme_rust.csv")
    print(f"README example prints {printed:.3f}; the same loop through the Rust importer {oracle:.6f}")
    assert f"{oracle:.3f}" == m.group(1), f"README example printed {m.group(1)}, the Rust importer gives {oracle:.6f}"
