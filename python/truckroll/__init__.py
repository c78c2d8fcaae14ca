"""fmpy co-simulation harness for the TruckPlant and RolloverController FMUs.

- `cosim`: couple the two packaged FMUs (or run the plant alone) with fmpy's FMU2Slave, as a user would.
- `scenarios`: the paper's scenarios S1, S2, S3 and the controller configurations (rows of the results).
- `metrics`: the per-run figures reported in docs/results.md.
- `plots`: PNG figures in the manner of the paper's Figs. 7-9.
"""
