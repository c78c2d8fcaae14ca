"""PNG figures in the manner of the paper's Figs. 7-9 (matplotlib, Agg backend).

One figure per scenario, the controller rows overlaid:
- S1, S2 (AFS): LTR, front steer command, wind force true vs estimated, bank angle true vs estimated,
  yaw rate, and heading (holding LTR at zero in a steady crosswind is a steady downwind turn).
- S3 (ARS+DBC): LTR, Y vs Y_ref, rear steer command, rear brake torques, yaw rate, driver's front steer,
  wind force and bank angle true vs estimated.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .scenarios import CONTROLLER_BY_NAME

STYLE = {
    "OFF": dict(color="0.45", ls="-", lw=1.4),
    "LQC": dict(color="tab:blue", ls="-", lw=1.4),
    "LQC_noDRC": dict(color="tab:cyan", ls="--", lw=1.1),
    "MPC": dict(color="tab:red", ls="-", lw=1.4),
    "MPC_paper": dict(color="tab:orange", ls="--", lw=1.1),
    "LQC_paper": dict(color="tab:purple", ls="-.", lw=1.1),
}
EST_RUNS = ("LQC", "MPC")  # whose observer estimates are drawn against the truth


def _style(name: str) -> dict:
    cfg = CONTROLLER_BY_NAME.get(name)
    return dict(STYLE.get(name, dict(lw=1.0)), label=cfg.label if cfg else name)


def _deg(x) -> np.ndarray:
    return np.degrees(np.asarray(x, float))


def _signal_panels(ax, runs, key, scale=1.0, names=None):
    for name, r in runs.items():
        if names is not None and name not in names:
            continue
        if key in r:
            ax.plot(r["time"], np.asarray(r[key], float) * scale, **_style(name))


def _estimates(ax, runs, true_key, est_key, scale, unit, title):
    drawn = False
    for name in EST_RUNS:
        r = runs.get(name)
        if r is None or est_key not in r:
            continue
        if not drawn:
            ax.plot(r["time"], np.asarray(r[true_key], float) * scale, color="k", lw=2.2, alpha=0.5, label="true")
            drawn = True
        st = _style(name)
        st["label"] = f"est. ({_style(name)['label']})"
        st["lw"] = 1.0
        ax.plot(r["time"], np.asarray(r[est_key], float) * scale, **st)
    ax.set_title(title)
    ax.set_ylabel(unit)
    if drawn:
        ax.legend(fontsize=7, loc="best")


def _finish(fig, axes, title, path):
    for ax in np.ravel(axes):
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("t [s]")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.975))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_afs(runs: Mapping[str, Mapping[str, np.ndarray]], scenario, path: Path) -> Path:
    """S1/S2 figure (Figs. 7 and 8)."""
    fig, axes = plt.subplots(3, 2, figsize=(12, 10))
    ax = axes[0, 0]
    _signal_panels(ax, runs, "LTR")
    for y in (-1, 1):
        ax.axhline(y, color="k", lw=0.7, ls=":")
    ax.set_title("LTR")
    ax.legend(fontsize=7, loc="best")
    ax = axes[0, 1]
    _signal_panels(ax, runs, "cmd_delta_f", 180 / math.pi, names=[n for n in runs if n != "OFF"])
    ax.set_title("front steer command delta_f")
    ax.set_ylabel("deg")
    ax.legend(fontsize=7, loc="best")
    _estimates(axes[1, 0], runs, "wind_force", "wind_force_est", 1e-3, "kN", "wind force F_w: true vs DOB")
    _estimates(axes[1, 1], runs, "bank_angle", "bank_angle_est", 180 / math.pi, "deg", "road bank theta: true vs DOB")
    ax = axes[2, 0]
    _signal_panels(ax, runs, "yaw_rate", 180 / math.pi)
    ax.set_title("yaw rate")
    ax.set_ylabel("deg/s")
    ax = axes[2, 1]
    _signal_panels(ax, runs, "heading", 180 / math.pi)
    ax.set_title("heading")
    ax.set_ylabel("deg")
    _finish(fig, axes, scenario.title, path)
    return path


def plot_ars(runs: Mapping[str, Mapping[str, np.ndarray]], scenario, path: Path) -> Path:
    """S3 figure (Fig. 9)."""
    fig, axes = plt.subplots(4, 2, figsize=(12, 13))
    ax = axes[0, 0]
    _signal_panels(ax, runs, "LTR")
    for y in (-1, 1):
        ax.axhline(y, color="k", lw=0.7, ls=":")
    ax.set_title("LTR")
    ax.legend(fontsize=7, loc="best")
    ax = axes[0, 1]
    any_run = next(iter(runs.values()))
    if "Y_ref" in any_run:
        ax.plot(any_run["time"], any_run["Y_ref"], color="k", lw=2.2, alpha=0.5, label="Y_ref")
    _signal_panels(ax, runs, "Y")
    ax.set_title("lateral position Y vs Y_ref")
    ax.set_ylabel("m")
    ax.legend(fontsize=7, loc="best")
    ax = axes[1, 0]
    _signal_panels(ax, runs, "cmd_delta_r", 180 / math.pi, names=[n for n in runs if n != "OFF"])
    ax.set_title("rear steer command delta_r")
    ax.set_ylabel("deg")
    ax.legend(fontsize=7, loc="best")
    ax = axes[1, 1]
    for name in runs:
        if name == "OFF":
            continue
        r = runs[name]
        st = _style(name)
        if "cmd_brake_torque_rl" in r:
            ax.plot(r["time"], r["cmd_brake_torque_rl"], **dict(st, label=f"{st['label']} RL"))
        if "cmd_brake_torque_rr" in r:
            ax.plot(r["time"], r["cmd_brake_torque_rr"], **dict(st, ls=":", label=f"{st['label']} RR"))
    ax.set_title("rear brake torques (RL solid, RR dotted)")
    ax.set_ylabel("N m")
    ax.legend(fontsize=6, loc="best", ncol=2)
    ax = axes[2, 0]
    _signal_panels(ax, runs, "yaw_rate", 180 / math.pi)
    ax.set_title("yaw rate")
    ax.set_ylabel("deg/s")
    ax = axes[2, 1]
    if "delta_f_driver" in any_run:
        ax.plot(any_run["time"], _deg(any_run["delta_f_driver"]), color="k", lw=1.4, label="driver")
    ax.set_title("driver front steer (disturbance)")
    ax.set_ylabel("deg")
    _estimates(axes[3, 0], runs, "wind_force", "wind_force_est", 1e-3, "kN", "wind force F_w: true vs DOB")
    _estimates(axes[3, 1], runs, "bank_angle", "bank_angle_est", 180 / math.pi, "deg", "road bank theta: true vs DOB")
    _finish(fig, axes, scenario.title, path)
    return path


def plot_scenario(runs: dict[str, Mapping[str, np.ndarray]], scenario, out_dir: Path) -> Path:
    """Write <out_dir>/<scenario>.png and return its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{scenario.name}.png"
    if getattr(scenario, "actuation", 1) == 2:
        return plot_ars(runs, scenario, path)
    return plot_afs(runs, scenario, path)
