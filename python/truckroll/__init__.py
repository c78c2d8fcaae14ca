"""truckroll: the Python side of the TruckPlant and RolloverController FMUs.

Library (what a study is scripted with):

- `cosim`: couple the two packaged FMUs (or run a plant alone) with fmpy's FMU2Slave, as a user
  would; `run_closed_loop` is the package's one coupling loop, `Instance` its one set-by-name.
- `scenarios`: the paper's scenarios S1, S2, S3 and the controller configurations (rows of the results).
- `metrics`: the per-run figures reported in docs/results.md.
- `plots`: PNG figures in the manner of the paper's Figs. 7-9.
- `faults`: sensor faults injected between the plant and the controller (a loop hook).
- `crosswind`: the critical-crosswind study (bisection per point, serial or on Dask).
- `ssp`: the S1 closed loop as an SSP 1.0 package, and what fmpy's SSP support reads of it.
- `fit`: fit the controller's internal model to a truck FMU.
- `runs`: a per-process cache of scenario runs (the tests share their 15-s runs through it).

Commands (`python -m truckroll.<name>`, behind the repository's make targets): `reproduce`
(make reproduce), `robustness`, `make_ssp`, `gen_docs` and `pin` (make pin), `study` (make study),
`fit` (make fit), and the benchmarks `soak`, `bench_table`, `bench_qp_solvers`, `bench_loop` (where
the time of one closed-loop run goes).

Installed editable by `make venv` (`pip install -e python`); the commands find the repository's
FMUs, baseline and docs from the source tree (`truckroll.paths`).
"""

__version__ = "0.1.0"
