"""Write the S1 closed loop (TruckPlant + RolloverController with MPC) as an SSP 1.0 package.

    python -m truckroll.make_ssp --out target/fmu/ClosedLoop.ssp

The package holds SystemStructure.ssd and both FMUs under resources/. fmpy 0.3.32 runs it with
its bindings applied as (see truckroll/ssp.py for what fmpy does and does not read):

    from truckroll import ssp
    result = ssp.simulate("target/fmu/ClosedLoop.ssp")      # 15 s, step 0.01 s

or, by hand:

    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd
    ps = read_ssd(path).system.parameterBindings[0].parameterValues[0]
    simulate_ssp(path, stop_time=15.0, step_size=0.01, parameter_set=ps)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from truckroll.cosim import default_fmu_dir
from truckroll import ssp


def main(argv=None) -> int:
    fmu_dir = default_fmu_dir()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=fmu_dir / "ClosedLoop.ssp", help="the .ssp to write")
    ap.add_argument("--plant", type=Path, default=fmu_dir / "TruckPlant.fmu")
    ap.add_argument("--controller", type=Path, default=fmu_dir / "RolloverController.fmu")
    ap.add_argument("--t-end", type=float, default=ssp.T_END, help="DefaultExperiment stop time [s]")
    ap.add_argument("--dt", type=float, default=ssp.DT, help="communication step [s]")
    args = ap.parse_args(argv)
    for p in (args.plant, args.controller):
        if not p.is_file():
            ap.error(f"FMU not found: {p} (build with `make fmus`)")
    out = ssp.write_ssp(args.out, args.plant, args.controller, t_end=args.t_end, dt=args.dt)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
