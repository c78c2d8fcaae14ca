"""The paper's three scenarios (the scenarios of docs/results.md) and the controller configurations (rows of the results).

All numbers are SI at the FMU boundary (m/s, rad); the paper's km/h and degrees are converted here.

S1, step wind (paper Fig. 7): wind_profile 1 (step), v_w = 220 km/h from t = 2 s; straight road, no bank.
    Q-filters (paper rows only) eqs. 48-49: LQC M_w = 1.5/(0.02 s + 1), MPC O_w = 1.1/(0.02 s + 1), bank and P_b filters 0.
S2, sine wind on a random bank (paper Fig. 8): wind_profile 2 (sine) with mean 165 km/h, frequency 0.25 Hz
    and amplitude 55 km/h (the paper gives no amplitude: our choice, 1/3 of the mean, so that the wind
    stays between 110 and 220 km/h, i.e. within the paper's typhoon range); bank_profile 2 (smoothed
    random Gaussian), mean 2 deg, variance 2 deg^2 (std sqrt(2) deg), a new value at 2 Hz, bank_seed 7.
    Both disturbances start at t = 2 s (as in S1; the paper says LQC's oscillation starts at 2 s).
    Q-filters (paper rows only) eqs. 50-51: LQC wind 1.2/0.02, bank and P_b 1.1/0.01; MPC wind 1.1/0.02, bank and P_b 1/0.01.
S3, ARS + DBC (paper Fig. 9): actuation 2 (rear steer + rear differential braking), wind step 36 km/h at
    t = 0 and road bank 10 deg from t = 0 (the plant's bank "step" is a quintic smooth step over
    bank_rise, 1 s by default, so that theta' and P_b = theta'' exist); the driver's front-steer
    pulse (driver_profile 1, raised cosine) peaks at 10 deg at t = 2 s and lasts 0.5 s (the plant's
    default; the paper gives no duration, but says the uncontrolled truck stays below LTR 1 in S3:
    with 0.5 s the pulse alone peaks at |LTR| 0.94, with 1 s it lifts the wheels at 1.8); lateral reference Y_ref from 0 to 10 m starting at 0.5 s.
    A 10 m step of Y_ref is infeasible for a truck, so it is smoothed as a minimum-jerk (quintic)
    transition over 5 s (0.5 s to 5.5 s): Y_ref = 10 m * (10 s^3 - 15 s^4 + 6 s^5), s = (t - 0.5)/5;
    its peak lateral acceleration is 5.77 * 10 / 25 = 2.3 m/s^2. Q-filters: the paper gives none for
    S3; the controller defaults are used. Limits: Table 3 (the controller's ARS_DBC defaults).

Sensor noise (paper sec. 3.5, the sensor model): mean 0.1 and power spectral density 3.5e-5 on the
measured roll rate and roll angle, read in degrees (deg/s and deg), sample time 0.01 s; in SI (rad),
see `SENSOR_NOISE`. Same seed every run.

The numbers of the three scenarios (disturbance parameters, sensor noise, Q-filters, lateral
references, durations and onsets) are the closed-loop contract's (contract/closed_loop.json, read by
`truckroll.contract`; the Rust driver reads the same file); this module builds `SCENARIOS` from it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from truckroll.contract import CONTRACT, CONTRACT_PATH, ContractError, ScenarioSpec, min_jerk, raised_cosine

__all__ = ["CONTROLLERS", "CONTROLLER_BY_NAME", "ControllerConfig", "DEG", "KMH", "PAPER_PARAMS", "SCENARIOS",
           "SENSOR_NOISE", "Scenario", "controllers_for", "min_jerk", "raised_cosine"]

KMH = 1.0 / 3.6
DEG = math.pi / 180.0

#: Sensor noise of paper sec. 3.5 in SI: mean 0.1 deg (/s), PSD 3.5e-5 deg^2 (/s^2) s, band-limited
#: white noise with sample time 0.01 s (variance = power / sample time), fixed seed (the contract's
#: `sensor_noise.paper`, which every scenario uses).
SENSOR_NOISE: dict[str, object] = dict(CONTRACT.scenarios["S1"].sensor_noise)


@dataclass(frozen=True)
class ControllerConfig:
    """One row of the results: a controller and its disturbance treatment."""

    name: str  # file-name safe id, e.g. "MPC_paper"
    kind: str  # "off", "lqc" or "mpc"
    params: dict[str, object]
    label: str  # legend text
    paper: bool = False  # the paper's configuration: the scenario's Q-filters (eqs. 48-51) apply

    def __hash__(self):  # dict field: hash by name
        return hash(self.name)


#: The paper's configuration (Tables 1-3 and eq. 44) where the controller's defaults differ from it:
#: the paper's observer (obs_model 0: roll relative to the road, constant wind and bank, pole
#: placement at Table 1's poles, no gyro-bias state) on the sensors it assumes (road-relative roll
#: rate, kinematic lateral acceleration: harness.cosim.plant_to_ctrl_for), the driver's steer held
#: over the horizon (eq. 44), Hc 9, |LTR| <= 1, LQC R 2, Table 3's lane and LTR weights, and without
#: our safety monitor (which the paper does not have; with it, the paper observer's large innovations
#: in S2 switch the LQC off for part of the run).
PAPER_PARAMS: dict[str, object] = dict(CONTRACT.paper_controller)  # contract: paper_controller.params

#: Rows: OFF = controller 0 (zero command; the observer still runs). LQC and MPC are the controller's
#: shipped defaults (the truck-IMU Kalman observer, offset-free MPC, no scenario-specific tuning);
#: LQC_noDRC the same LQC without the disturbance compensation; LQC_paper and MPC_paper the paper's
#: configuration (PAPER_PARAMS, the paper's MPC form: disturbance-free prediction plus additive DRC,
#: and the scenario's Q-filters).
CONTROLLERS: list[ControllerConfig] = [
    ControllerConfig("OFF", "off", {"controller": 0}, "OFF"),
    ControllerConfig("LQC", "lqc", {"controller": 1, "drc": True}, "LQC (defaults)"),
    ControllerConfig("LQC_noDRC", "lqc", {"controller": 1, "drc": False}, "LQC, no DRC"),
    ControllerConfig("MPC", "mpc", {"controller": 2, "mpc_disturbance": 1}, "MPC (defaults)"),
    ControllerConfig("LQC_paper", "lqc", {"controller": 1, "drc": True, **PAPER_PARAMS}, "LQC paper (Table 2, DRC)",
                     paper=True),
    ControllerConfig("MPC_paper", "mpc", {"controller": 2, "mpc_disturbance": 0, "drc": True, **PAPER_PARAMS},
                     "MPC paper (eq. 40 DRC, eq. 44)", paper=True),
]
CONTROLLER_BY_NAME = {c.name: c for c in CONTROLLERS}


@dataclass(frozen=True)
class Scenario:
    name: str
    title: str
    plant_params: dict[str, object]
    filters: dict[str, dict[str, float]]  # controller kind -> Q-filter parameters
    actuation: int  # 1 AFS, 2 ARS_DBC
    t_onset: float  # when the disturbance starts [s] (metrics "after the disturbance starts")
    obs_settle: float  # observer-error window starts at t_onset + obs_settle [s]
    y_ref: Callable[[float], float] = field(default=lambda t: 0.0)
    t_end: float = 15.0  # the run's length [s] (the contract's duration_s)
    lane_change_end: float | None = None  # S3: when Y_ref reaches its final value [s]
    ltr_push_sign: float | None = None  # sign of the LTR the disturbance causes (None: mixed)

    def controller_params(self, cfg: ControllerConfig | None) -> dict[str, object]:
        """Scenario-specific controller parameters: the actuation, and for the paper's rows the
        Q-filters of cfg's kind (the default rows run on the controller's own defaults)."""
        p: dict[str, object] = {"actuation": self.actuation}
        if cfg is not None and cfg.paper:
            p.update(self.filters.get(cfg.kind, {}))
        return p

    def __hash__(self):
        return hash(self.name)


def _from_contract(spec: ScenarioSpec) -> Scenario:
    """A scenario of the contract: its disturbances and sensor noise, the paper rows' Q-filters, the
    actuation, onset, reference and length."""
    if set(spec.controller) != {"actuation"}:
        raise ContractError(f"{CONTRACT_PATH}: scenarios.{spec.name}.controller: Scenario takes the actuation "
                            f"only, the contract sets {sorted(spec.controller)}")
    return Scenario(
        name=spec.name,
        title=spec.title,
        plant_params={**spec.plant, **spec.sensor_noise},
        filters={kind: dict(qf) for kind, qf in spec.paper_qfilters.items()},
        actuation=int(spec.controller["actuation"]),
        t_onset=spec.t_onset_s,
        obs_settle=CONTRACT.metrics.obs_settle_s,
        y_ref=spec.y_ref,
        t_end=spec.duration_s,
        lane_change_end=spec.y_ref.end,
        ltr_push_sign=spec.ltr_push_sign,
    )


SCENARIOS: dict[str, Scenario] = {name: _from_contract(spec) for name, spec in CONTRACT.scenarios.items()}


def controllers_for(scenario: Scenario) -> list[ControllerConfig]:
    """The rows run for a scenario (every configuration for each)."""
    return list(CONTROLLERS)
