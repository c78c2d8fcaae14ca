"""Fit the RolloverController's internal model to a truck FMU (docs/fit.md).

- `model`: the controller's linear single-track roll model (its equations, in numpy) and its
  simulation on logged inputs.
- `truck_model`: the identification model: the controller's model plus tyre roll compliance and tyre
  relaxation, whose parameters are fitted as nuisances.
- `params`: which controller parameters are fitted, from which experiment, and which keep their value.
- `experiments`: the identification runs on the truck FMU (steer, differential brake, wind).
- `lsq`: the least-squares fit, its uncertainties and residual.
- `ssv`: SSP 1.0 parameter-value files (read PLANT_PARAMS, write the fitted set) and the closed-loop SSP.
- `check`: S1-S3 closed loop with the fitted, true and default parameters.
- `tasks`: the Dask tasks and their progress lines.
- `run`: the whole tool (all-or-nothing output).
"""
