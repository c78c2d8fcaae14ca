"""Studies built on the co-simulation harness (tests/harness), read-only users of it.

- `ssp`: the S1 closed loop as an SSP 1.0 package (SystemStructure.ssd + both FMUs) that
  `fmpy.ssp.simulate_ssp` (fmpy 0.3.32) runs, and the reading side of it.
- `crosswind`: the critical crosswind speed against vehicle speed, by bisection per point, run
  serially or on a Dask cluster.
"""
