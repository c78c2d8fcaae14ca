"""Sensor faults injected between the plant and the controller (a harness hook, so the FMUs are the
packaged ones, coupled as a user would, and only the signal on the wire is wrong).

A fault acts on one controller input (`roll_rate_meas`, `roll_angle_meas`, `yaw_rate_meas`,
`lateral_acceleration_meas`), or on all four (`dropout`), from `t0` on:

- stuck: the value at t0 held;
- zero: reads 0;
- bias: + 2 deg/s (rates), 2 deg (roll angle), 1 m/s^2 (lateral acceleration);
- noise10: ten times the paper's noise (per-sample std 0.059 deg(/s) on the roll channels): 9x more
  added (std 0.53 deg/s on the yaw rate, 0.5 m/s^2 on the lateral acceleration, which are noise-free
  by default), a fixed seed;
- drift: a ramp of 0.1 deg/s per s (rates, roll angle) or 0.02 m/s^2 per s from t0;
- dropout: all four sensors read 0 for 0.5 s from t0, then recover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DEG = math.pi / 180.0
SENSORS = ("roll_rate_meas", "roll_angle_meas", "yaw_rate_meas", "lateral_acceleration_meas")
KINDS = ("stuck", "zero", "bias", "noise10", "drift")

#: per sensor: bias, extra noise std, drift rate (SI)
_BIAS = {"roll_rate_meas": 2 * DEG, "roll_angle_meas": 2 * DEG, "yaw_rate_meas": 2 * DEG, "lateral_acceleration_meas": 1.0}
_NOISE = {
    "roll_rate_meas": 9 * 0.0592 * DEG,
    "roll_angle_meas": 9 * 0.0592 * DEG,
    "yaw_rate_meas": 9 * 0.0592 * DEG,
    "lateral_acceleration_meas": 0.5,
}
_DRIFT = {"roll_rate_meas": 0.1 * DEG, "roll_angle_meas": 0.1 * DEG, "yaw_rate_meas": 0.1 * DEG, "lateral_acceleration_meas": 0.02}
DROPOUT_S = 0.5


@dataclass
class Fault:
    kind: str  # one of KINDS, or "dropout"
    sensor: str | None  # one of SENSORS (None for dropout)
    t0: float = 3.0
    seed: int = 11

    @property
    def label(self) -> str:
        return "dropout (all, 0.5 s)" if self.kind == "dropout" else f"{self.sensor} {self.kind}"

    def hook(self):
        """A harness hook (cosim.run_closed_loop(hook=...)) that overwrites the controller's input(s)."""
        rng = np.random.default_rng(self.seed)
        held: dict[str, float] = {}
        names = SENSORS if self.kind == "dropout" else (self.sensor,)

        def hook(k, t, plant, ctrl):
            if ctrl is None or t < self.t0 - 1e-9:
                return
            vals = {}
            for n in names:
                # what the coupling just set: the controller's input as the plant measured it
                v = ctrl.get(n)
                if n not in held:
                    held[n] = v
                if self.kind == "dropout":
                    if t < self.t0 + DROPOUT_S - 1e-9:
                        vals[n] = 0.0
                elif self.kind == "stuck":
                    vals[n] = held[n]
                elif self.kind == "zero":
                    vals[n] = 0.0
                elif self.kind == "bias":
                    vals[n] = v + _BIAS[n]
                elif self.kind == "noise10":
                    vals[n] = v + _NOISE[n] * float(rng.standard_normal())
                elif self.kind == "drift":
                    vals[n] = v + _DRIFT[n] * (t - self.t0)
                else:
                    raise ValueError(self.kind)
            if vals:
                ctrl.set(vals, allowed=("input",))

        return hook


def matrix(t0: float = 3.0) -> list[Fault]:
    """Every sensor x every kind, and the all-sensor dropout."""
    return [Fault(k, s, t0) for s in SENSORS for k in KINDS] + [Fault("dropout", None, t0)]


def detection_latency(run, t0: float) -> float | None:
    """Time from t0 until the controller's `sensor_fault` output is first non-zero (None: never)."""
    t = np.asarray(run["time"], float)
    sf = np.asarray(run["sensor_fault"], float)
    idx = np.nonzero((t >= t0 - 1e-9) & (sf != 0))[0]
    return float(t[idx[0]] - t0) if idx.size else None
