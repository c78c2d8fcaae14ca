"""The fmpy coupling example in README.md runs as written against the packaged FMUs."""

from __future__ import annotations

import math
import re
import subprocess
import sys


def readme_python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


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
    assert math.isfinite(float(m.group(1)))
