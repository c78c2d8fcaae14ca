"""Closed-loop check of a fit: S1-S3 (harness.scenarios) with the controller given the fitted, the true
(where known) and the default vehicle parameters, LQC and MPC rows; peak |LTR|, the steady LTR of the
last 3 s, wheel lift (harness.metrics).

A truck with TruckPlant's profile parameters (wind_profile, bank_profile, driver_profile and the
sensor-noise ones) runs the scenarios as they are. Any other truck runs S1 through its `wind_speed`
input (the 220 km/h step at 2 s); S2 and S3 need the plant's bank and driver profiles and are left out
for it (said in the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from truckroll import cosim, metrics
from truckroll.scenarios import CONTROLLER_BY_NAME, KMH, SCENARIOS

ROWS = ("LQC", "MPC")
SETS = ("default", "true", "fitted")
STEADY_WINDOW_S = 3.0


@dataclass(frozen=True)
class WindInputS1:
    """S1 through the truck's wind_speed input (for a truck without the plant's wind profile)."""

    name: str = "S1"
    plant_params: tuple = ()
    actuation: int = 1
    t_onset: float = 2.0
    obs_settle: float = 2.0
    ltr_push_sign: float = -1.0
    lane_change_end: float | None = None

    def controller_params(self, cfg):
        return SCENARIOS["S1"].controller_params(cfg)

    def inputs(self, t: float) -> dict:
        return {"wind_speed": 220.0 * KMH if t >= 2.0 - 1e-9 else 0.0}

    def y_ref(self, t: float) -> float:
        return 0.0


def scenarios_for(truck_params: set[str]) -> dict:
    """The scenarios this truck can run (see the module docstring)."""
    needs = set().union(*(s.plant_params for s in SCENARIOS.values()))
    if needs <= truck_params:
        return dict(SCENARIOS)
    return {"S1": WindInputS1()}


def run_one(truck_fmu, controller_fmu, scen_name: str, row: str, vehicle: dict, plant_params: dict,
            own_profiles: bool) -> dict:
    """One closed-loop run; the metrics dict plus steady_ltr (mean LTR over the last 3 s)."""
    scen = SCENARIOS[scen_name] if own_profiles else WindInputS1()
    cfg = CONTROLLER_BY_NAME[row]
    pp = dict(scen.plant_params) if own_profiles else {}
    pp.update(plant_params)
    res = cosim.run_closed_loop(truck_fmu, controller_fmu, scen, cfg, t_end=15.0, plant_params=pp,
                                controller_params=vehicle, log_every=1, logging_on=False)
    m = metrics.compute(res, scen, row)
    t = res["time"]
    m["steady_ltr"] = float(np.mean(res["LTR"][t >= t[-1] - STEADY_WINDOW_S]))
    m["lifted"] = bool(m["lift_s"] > 0)
    keep = ("peak_abs_ltr", "steady_ltr", "lift_s", "lifted", "final_ltr", "wind_force_est_rel_err")
    out = {k: m[k] for k in keep}
    out["trace"] = {"time": t[::5].tolist(), "LTR": res["LTR"][::5].tolist()}
    return out


def table(results: dict) -> str:
    """Markdown table: scenario x row, per parameter set peak |LTR| / steady LTR / lift."""
    sets = [s for s in SETS if any(k[2] == s for k in results)]
    head = "| scenario | row | " + " | ".join(f"{s}: peak abs LTR, steady LTR, lift" for s in sets)
    lines = [head + " | fitted/true peak |", "|" + "---|" * (len(sets) + 3)]
    for sc in sorted({k[0] for k in results}):
        for row in ROWS:
            cells = []
            for s in sets:
                m = results.get((sc, row, s))
                cells.append("-" if m is None else
                             f"{m['peak_abs_ltr']:.3f}, {m['steady_ltr']:+.3f}, {'yes' if m['lifted'] else 'no'}")
            f, t = results.get((sc, row, "fitted")), results.get((sc, row, "true"))
            ratio = f"{f['peak_abs_ltr'] / t['peak_abs_ltr']:.3f}" if f and t else "-"
            lines.append(f"| {sc} | {row} | " + " | ".join(cells) + f" | {ratio} |")
    return "\n".join(lines)


def figure(results: dict, path) -> None:
    """LTR traces: one panel per scenario and row, one line per parameter set."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scs = sorted({k[0] for k in results})
    fig, axes = plt.subplots(len(scs), len(ROWS), figsize=(11, 2.8 * len(scs)), squeeze=False, sharex=True)
    colors = {"default": "tab:gray", "true": "k", "fitted": "tab:red"}
    styles = {"default": "-", "true": "--", "fitted": "-"}
    for i, sc in enumerate(scs):
        for j, row in enumerate(ROWS):
            ax = axes[i][j]
            for s in SETS:
                m = results.get((sc, row, s))
                if m is not None:
                    ax.plot(m["trace"]["time"], m["trace"]["LTR"], styles[s], color=colors[s], lw=1.2,
                            label=f"{s} (peak {m['peak_abs_ltr']:.2f})")
            ax.set_title(f"{sc}, {row}", fontsize=10)
            ax.set_ylabel("LTR")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
