"""The identification runs on a truck FMU (docs/fit.md, "Experiments"): the truck alone (no
controller), driven through its inputs by harness.cosim.run_closed_loop, from straight driving at
constant speed.

- steer: a multisine of front road-wheel steer (random phases from `seed`, 12 log-spaced lines
  0.05-1 Hz), its amplitude set so that the default model's steady LTR per steer would give |LTR| of
  `ltr_target` (0.25) at the signal's peak, at most 2 deg;
- brake: the same kind of multisine on the rear brake-torque difference T_rl - T_rr (3 kN m peak)
  about a common 1.5 kN m, so both torques stay >= 0 (the known yaw moment that fixes the scale);
- wind: two wind pulses of 70 km/h (2-6 s and 8-10 s) on the `wind_speed` input.
Each run is 1 s of straight driving (the channels' offsets, e.g. a gyro bias, are their means over
it), then the excitation, 12 s in all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from truckroll import cosim

from . import model

#: what the truck must have (the README's plant interface)
REQUIRED_INPUTS = ("delta_f",)
REQUIRED_OUTPUTS = ("roll_rate_meas", "roll_angle_meas", "yaw_rate_meas", "lateral_acceleration_meas",
                    "longitudinal_velocity")
BRAKE_INPUTS = ("brake_torque_rl", "brake_torque_rr")
WIND_INPUT = "wind_speed"

DT = 0.01
T_END = 12.0
T_QUIET = 1.0  # straight driving before the excitation
DEG = math.pi / 180.0
KMH = 1.0 / 3.6
STEER_MAX = 2.0 * DEG
BRAKE_AMP = 3000.0
BRAKE_MEAN = 1500.0
WIND_PULSE = 70.0 * KMH


class FitInputError(ValueError):
    """Bad input to the fit: the truck FMU, its parameters or the experiments (a clear message)."""


class WheelLift(FitInputError):
    """The truck lifted a wheel during an identification run."""


@dataclass(frozen=True)
class Experiment:
    kind: str  # "steer", "brake", "wind"
    seed: int
    vx_kmh: float | None  # set through the truck's vx0 parameter; None: the truck's own speed
    amplitude: float  # steer [rad], brake difference [N m], wind [m/s]

    @property
    def name(self) -> str:
        v = "own" if self.vx_kmh is None else f"{self.vx_kmh:g}kmh"
        return f"{self.kind}-s{self.seed}-{v}"


@dataclass
class Record:
    """One run's logged inputs and outputs (numpy arrays, plain data for Dask)."""

    experiment: Experiment
    time: np.ndarray
    u: np.ndarray  # N x 5: delta_f, delta_r, T_rl, T_rr, wind-on shape (F_w / F_0)
    y: np.ndarray  # N x 5: model.CHANNELS (LTR column NaN if the truck has no LTR)
    vx: float  # mean measured speed [m/s]
    offsets: np.ndarray = field(default_factory=lambda: np.zeros(5))


def multisine(t: np.ndarray, seed: int, t0: float = T_QUIET, f_lo: float = 0.05, f_hi: float = 1.0,
              n: int = 12) -> np.ndarray:
    """sum_i sin(2 pi f_i (t - t0) + phi_i), f_i log-spaced in [f_lo, f_hi], phases uniform from the
    seed, faded in over 0.5 s after t0 (raised cosine) and scaled to peak 1; 0 before t0."""
    rng = np.random.default_rng(seed)
    f = np.geomspace(f_lo, f_hi, n)
    ph = rng.uniform(0, 2 * np.pi, n)
    s = t - t0
    x = np.sin(2 * np.pi * f[None, :] * s[:, None] + ph[None, :]).sum(axis=1)
    fade = np.clip(s / 0.5, 0.0, 1.0)
    x = x * 0.5 * (1 - np.cos(np.pi * fade))
    x[s < 0] = 0.0
    return x / np.max(np.abs(x))


def wind_shape(t: np.ndarray) -> np.ndarray:
    """1 during the two wind pulses (2-6 s, 8-10 s), else 0."""
    return (((t >= 2.0) & (t < 6.0)) | ((t >= 8.0) & (t < 10.0))).astype(float)


def check_interface(md_vars: dict) -> dict:
    """The truck's optional inputs and outputs that the experiments use; FitInputError naming what is
    missing if a required one is absent or has the wrong causality."""
    missing = [n for n in REQUIRED_INPUTS if md_vars.get(n) != "input"]
    missing += [n for n in REQUIRED_OUTPUTS if md_vars.get(n) != "output"]
    if missing:
        raise FitInputError(
            "the truck FMU lacks the plant interface the fit needs: "
            + ", ".join(f"{n} ({'input' if n in REQUIRED_INPUTS else 'output'})" for n in missing)
            + " (the README's TruckPlant interface names)"
        )
    return {
        "brake": all(md_vars.get(n) == "input" for n in BRAKE_INPUTS),
        "wind": md_vars.get(WIND_INPUT) == "input",
        "ltr": md_vars.get("LTR") == "output",
        "lift": md_vars.get("wheel_lift") == "output",
        "vx0": md_vars.get("vx0") == "parameter",
    }


def design(caps: dict, seeds, speeds_kmh, base: dict, vx_default: float) -> list[Experiment]:
    """The runs: per seed, a steer run at every speed, a brake run and a wind run at the first speed
    (when the truck has those inputs). Speeds only where the truck has a vx0 parameter."""
    speeds = list(speeds_kmh) if caps["vx0"] else [None]
    out = []
    for s in seeds:
        for v in speeds:
            vx = (v * KMH) if v is not None else vx_default
            g = abs(model.ltr_dc_gain_steer(base, vx))
            out.append(Experiment("steer", s, v, min(STEER_MAX, 0.25 / g)))
        if caps["brake"]:
            out.append(Experiment("brake", s, speeds[0], BRAKE_AMP))
        if caps["wind"]:
            out.append(Experiment("wind", s, speeds[0], WIND_PULSE))
    return out


class _Inputs:
    """The scenario object harness.cosim reads: plant parameters and the inputs at t."""

    def __init__(self, exp: Experiment, plant_params: dict, vx0: bool):
        self.name = exp.name
        self.plant_params = dict(plant_params)
        if exp.vx_kmh is not None and vx0:
            self.plant_params["vx0"] = exp.vx_kmh * KMH
        t = np.arange(0.0, T_END + DT / 2, DT)
        self._k = {round(x / DT): i for i, x in enumerate(t)}
        self.sig = {}
        if exp.kind == "steer":
            self.sig["delta_f"] = exp.amplitude * multisine(t, exp.seed)
        elif exp.kind == "brake":
            d = exp.amplitude * multisine(t, 1000 + exp.seed)
            on = (t >= T_QUIET).astype(float)
            self.sig["brake_torque_rl"] = on * BRAKE_MEAN + 0.5 * d
            self.sig["brake_torque_rr"] = on * BRAKE_MEAN - 0.5 * d
        elif exp.kind == "wind":
            self.sig[WIND_INPUT] = exp.amplitude * wind_shape(t)
        else:
            raise FitInputError(f"unknown experiment kind {exp.kind!r}")

    def inputs(self, t: float) -> dict:
        i = self._k[round(t / DT)]
        return {n: float(s[i]) for n, s in self.sig.items()}


def run(truck_fmu, exp: Experiment, plant_params: dict, caps: dict) -> Record:
    """One identification run; WheelLift if a wheel lifts (or |LTR| >= 1 where the truck has no
    wheel_lift output)."""
    sc = _Inputs(exp, plant_params, caps["vx0"])
    res = cosim.run_closed_loop(truck_fmu, None, sc, None, t_end=T_END, dt=DT, logging_on=False)
    t = res["time"]
    lift = None
    if caps["lift"]:
        hit = np.nonzero(np.asarray(res["wheel_lift"]) > 0.5)[0]
        lift = hit[0] if hit.size else None
    elif caps["ltr"]:
        hit = np.nonzero(np.abs(res["LTR"]) >= 1.0)[0]
        lift = hit[0] if hit.size else None
    if lift is not None:
        raise WheelLift(
            f"the truck lifted a wheel in identification run {exp.name} at t = {t[lift]:.2f} s "
            f"(amplitude {exp.amplitude:g}); the fit needs the truck on its wheels: lower the "
            "excitation (--amplitude-scale) or check the truck's parameters"
        )
    u = np.zeros((t.size, 5))
    for j, n in enumerate(("delta_f", "delta_r", "brake_torque_rl", "brake_torque_rr")):
        key = cosim.CMD_PREFIX + n
        if key in res:
            u[:, j] = res[key]
    if exp.kind == "wind":
        u[:, 4] = wind_shape(t)
    y = np.full((t.size, 5), np.nan)
    for j, n in enumerate(model.CHANNELS):
        if n in res:
            y[:, j] = res[n]
    quiet = t < T_QUIET - 1e-9
    off = np.nanmean(y[quiet], axis=0) if quiet.any() else np.zeros(5)
    off = np.where(np.isfinite(off), off, 0.0)
    return Record(exp, t, u, y - off, float(np.mean(res["longitudinal_velocity"])), off)
