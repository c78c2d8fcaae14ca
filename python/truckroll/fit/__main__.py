"""Fit the RolloverController's internal model to a truck FMU (docs/fit.md).

    python -m truckroll.fit --plant path/to/truck.fmu [--plant-params truck.ssv] [--out results/fit]

(`make fit PLANT=... [PLANT_PARAMS=...]`). Writes the fitted controller parameters as an SSP 1.0
.ssv, the closed-loop SSP, fit.json, fit.md and check.png into --out, all or nothing; a bad input
is one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from truckroll.fit import params
from truckroll.fit.experiments import FitInputError
from truckroll.fit.run import SEEDS, SPEEDS_KMH, fit_truck
from truckroll import cosim
from truckroll.cosim import default_fmu_dir


def truth_of(truck_fmu, plant_params: dict) -> dict | None:
    """The truck's own values of the controller's vehicle parameters, where it declares every one of
    them under the controller's names (TruckPlant and the tests' LinearTruck do: the same name means
    the same quantity); None otherwise (the truth is then unknown)."""
    try:
        vals = {**cosim.fmu_defaults(truck_fmu), **plant_params}
    except Exception:
        return None
    if not all(n in vals for n in params.MODEL_PARAMS):
        return None
    return params.truck_plant_truth(vals)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m truckroll.fit", description=__doc__.split("\n\n")[0])
    ap.add_argument("--plant", type=Path, required=True, help="the truck FMU (FMI 2.0 co-simulation)")
    ap.add_argument("--plant-params", type=Path, help="SSP 1.0 .ssv with the truck's parameters")
    ap.add_argument("--controller", type=Path, default=default_fmu_dir() / "RolloverController.fmu")
    ap.add_argument("--out", type=Path, default=Path("results/fit"))
    ap.add_argument("--workers", type=int, default=2, help="local Dask workers (0: run in this process)")
    ap.add_argument("--scheduler", help="tcp://host:8786 of an existing Dask scheduler")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    ap.add_argument("--speeds", type=float, nargs="+", default=list(SPEEDS_KMH), help="km/h (trucks with vx0)")
    ap.add_argument("--amplitude-scale", type=float, default=1.0, help="scale every excitation")
    ap.add_argument("--no-check", action="store_true", help="skip the closed-loop check")
    ap.add_argument("--no-truth", action="store_true", help="do not compare with the truck's own parameters")
    a = ap.parse_args(argv)
    try:
        from truckroll.fit.ssv import read_ssv

        pp = read_ssv(a.plant_params) if a.plant_params else {}
        truth = None if a.no_truth or not a.plant.is_file() else truth_of(a.plant, pp)
        s = fit_truck(a.plant, a.controller, a.out, a.plant_params, truth=truth, workers=a.workers,
                      scheduler=a.scheduler, seeds=a.seeds, speeds_kmh=a.speeds, do_check=not a.no_check,
                      amplitude_scale=a.amplitude_scale)
    except FitInputError as e:
        print(f"fit: {e}; nothing written", file=sys.stderr)
        return 2
    print((a.out / "fit.md").read_text())
    print(f"total {s['timing_s']['total']:.1f} s (identification {s['timing_s']['identification_runs']:.1f} s, "
          f"fit {s['timing_s']['fit']:.1f} s, closed loop {s['timing_s']['closed_loop_check']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
