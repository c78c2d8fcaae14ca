"""Where the repository's files are, seen from the package.

The package is installed editable from the repository (`make venv`: `pip install -e python`), so its
source stays in `<repository>/python/truckroll/` and the repository root is two levels up. The
commands that read or write the repository's own files (the pinned baseline, the generated docs,
the default FMUs) use these paths; `FMU_DIR` in the environment overrides where the FMUs are.
"""

from __future__ import annotations

import os
from pathlib import Path

#: the repository root (python/truckroll/paths.py -> python/truckroll -> python -> root)
REPO_ROOT: Path = Path(__file__).resolve().parents[2]

#: the package's parent directory (what a Dask worker without the install puts on sys.path)
PACKAGE_PARENT: Path = Path(__file__).resolve().parents[1]

#: the pinned figures (tests/baseline/, checked by tests/test_pinned_figures.py)
BASELINE_DIR: Path = REPO_ROOT / "tests" / "baseline"


def default_fmu_dir() -> Path:
    """Where `make fmus` writes TruckPlant.fmu and RolloverController.fmu (target/fmu of the
    repository), or $FMU_DIR if set."""
    env = os.environ.get("FMU_DIR")
    if env:
        return Path(env)
    return REPO_ROOT / "target" / "fmu"
