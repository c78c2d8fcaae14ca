"""The closed-loop contract (`contract/closed_loop.json` at the repository root), read once.

The file holds what the two FMUs agree on in a closed loop: the coupling map (both directions and the
road-relative sensor variant), the communication step and scheme, the scenarios S1-S3 and the
parameters of the reported figures. The Rust driver (tools/src/contract.rs) and the second importer
(tests/rust-import) read the same file; `cosim`, `scenarios` and `metrics` take their maps,
scenarios and constants from `CONTRACT` here.

Parameter values keep the file's order and types: a JSON number with a decimal point or an exponent
is an FMI Real (float), one without an Integer (int), true/false a Boolean.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from truckroll.paths import REPO_ROOT

#: where the contract lives (the package is an editable install from the repository)
CONTRACT_PATH: Path = REPO_ROOT / "contract" / "closed_loop.json"

Params = dict[str, "int | float | bool"]
Links = dict[str, str]


class ContractError(ValueError):
    """The contract file is missing or malformed."""


@dataclass(frozen=True)
class Profile:
    """A lateral reference Y_ref(t) [m]: kind "zero", "min_jerk" or "raised_cosine"."""

    kind: str
    t0: float = 0.0
    duration: float = 1.0
    amplitude: float = 0.0

    def __call__(self, t: float) -> float:
        if self.kind == "min_jerk":
            return min_jerk(t, self.t0, self.duration, self.amplitude)
        if self.kind == "raised_cosine":
            return raised_cosine(t, self.t0, self.duration, self.amplitude)
        return 0.0

    @property
    def end(self) -> float | None:
        """When the reference reaches its final value [s] (None for "zero")."""
        return None if self.kind == "zero" else self.t0 + self.duration


def min_jerk(t: float, t0: float, duration: float, amplitude: float) -> float:
    """Quintic minimum-jerk transition from 0 (t <= t0) to `amplitude` (t >= t0 + duration)."""
    s = (t - t0) / duration
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return amplitude
    return amplitude * s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def raised_cosine(t: float, t0: float, duration: float, amplitude: float) -> float:
    """Raised-cosine transition from 0 (t < t0) to `amplitude` (t > t0 + duration)."""
    if t < t0:
        return 0.0
    if t > t0 + duration:
        return amplitude
    return amplitude / 2.0 * (1.0 - math.cos(math.pi * (t - t0) / duration))


@dataclass(frozen=True)
class Coupling:
    scheme: str  # "jacobi": both FMUs read at t_k, then both step to t_k + h
    communication_step_s: float
    plant_to_controller: Links  # plant output -> controller input
    road_relative: Links  # plant output -> controller input, replacing the default link to that input
    road_relative_obs_models: tuple[int, ...]  # the obs_model values that take road_relative
    controller_to_plant: Links  # controller output -> plant input
    reference_input: str  # the controller input Y_ref(t) drives


@dataclass(frozen=True)
class ScenarioSpec:
    name: str
    title: str
    duration_s: float
    t_onset_s: float
    ltr_push_sign: float | None
    plant: Params  # disturbance-profile parameters
    sensor_noise: Params
    controller: Params  # every row's controller parameters in this scenario
    paper_qfilters: dict[str, Params]  # controller kind -> the paper rows' Q-filters
    y_ref: Profile
    y_ref_variants: dict[str, Profile]


@dataclass(frozen=True)
class MetricParams:
    ltr_band: float
    settle_hold_s: float
    obs_settle_s: float
    wind_force_floor_n: float
    lane_half_width_m: float
    lane_final_window_s: float


@dataclass(frozen=True)
class Contract:
    version: int
    coupling: Coupling
    scenarios: dict[str, ScenarioSpec]
    paper_controller: Params  # the paper rows' controller parameters (where the defaults differ)
    metrics: MetricParams


def _get(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise ContractError(f"{CONTRACT_PATH}: {where} has no {key!r}")
    return d[key]


def _num(d: Any, key: str, where: str) -> float:
    v = _get(d, key, where)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ContractError(f"{CONTRACT_PATH}: {where}.{key} = {v!r} is no number")
    return float(v)


def _links(pairs: Any, where: str) -> Links:
    ok = isinstance(pairs, list) and all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) for x in p) for p in pairs)
    if not ok:
        raise ContractError(f"{CONTRACT_PATH}: {where} should be a list of [output, input] name pairs")
    return {a: b for a, b in pairs}


def _params(d: Any, where: str) -> Params:
    if not isinstance(d, dict) or not all(isinstance(v, (int, float, bool)) for v in d.values()):
        raise ContractError(f"{CONTRACT_PATH}: {where} should map parameter names to numbers or booleans")
    return dict(d)


def _profile(d: Any, where: str) -> Profile:
    kind = _get(d, "kind", where)
    if kind == "zero":
        return Profile("zero")
    if kind not in ("min_jerk", "raised_cosine"):
        raise ContractError(f"{CONTRACT_PATH}: {where}.kind {kind!r} is none of zero, min_jerk, raised_cosine")
    return Profile(kind, _num(d, "t0", where), _num(d, "duration", where), _num(d, "amplitude", where))


def _coupling(d: Any) -> Coupling:
    rr = _get(d, "road_relative_sensors", "coupling")
    scheme = _get(d, "scheme", "coupling")
    if scheme != "jacobi":
        raise ContractError(f"{CONTRACT_PATH}: coupling.scheme {scheme!r}: only 'jacobi' is implemented")
    return Coupling(
        scheme=scheme,
        communication_step_s=_num(d, "communication_step_s", "coupling"),
        plant_to_controller=_links(_get(d, "plant_to_controller", "coupling"), "coupling.plant_to_controller"),
        road_relative=_links(_get(rr, "plant_to_controller", "coupling.road_relative_sensors"),
                             "coupling.road_relative_sensors.plant_to_controller"),
        road_relative_obs_models=tuple(int(m) for m in _get(rr, "obs_models", "coupling.road_relative_sensors")),
        controller_to_plant=_links(_get(d, "controller_to_plant", "coupling"), "coupling.controller_to_plant"),
        reference_input=str(_get(d, "reference_input", "coupling")),
    )


def _scenario(name: str, d: Any, noise: dict[str, Any]) -> ScenarioSpec:
    where = f"scenarios.{name}"
    noise_name = _get(d, "sensor_noise", where)
    sign = _get(d, "ltr_push_sign", where)
    qf = _get(d, "paper_qfilters", where)
    return ScenarioSpec(
        name=name,
        title=str(_get(d, "title", where)),
        duration_s=_num(d, "duration_s", where),
        t_onset_s=_num(d, "t_onset_s", where),
        ltr_push_sign=None if sign is None else _num(d, "ltr_push_sign", where),
        plant=_params(_get(d, "plant", where), f"{where}.plant"),
        sensor_noise=_params(_get(_get(noise, noise_name, "sensor_noise"), "plant", f"sensor_noise.{noise_name}"),
                             f"sensor_noise.{noise_name}.plant"),
        controller=_params(_get(d, "controller", where), f"{where}.controller"),
        paper_qfilters={k: _params(v, f"{where}.paper_qfilters.{k}") for k, v in qf.items()},
        y_ref=_profile(_get(d, "y_ref", where), f"{where}.y_ref"),
        y_ref_variants={k: _profile(v, f"{where}.y_ref_variants.{k}")
                        for k, v in d.get("y_ref_variants", {}).items()},
    )


def _metrics(d: Any) -> MetricParams:
    names = ("ltr_band", "settle_hold_s", "obs_settle_s", "wind_force_floor_n", "lane_half_width_m",
             "lane_final_window_s")
    return MetricParams(**{n: _num(d, n, "metrics") for n in names})


def parse(data: Any) -> Contract:
    """The contract from the file's parsed JSON; ContractError naming the field if malformed."""
    noise = _get(data, "sensor_noise", "the contract")
    scenarios = _get(data, "scenarios", "the contract")
    if not isinstance(scenarios, dict):
        raise ContractError(f"{CONTRACT_PATH}: scenarios should be an object of name -> scenario")
    return Contract(
        version=int(_get(data, "version", "the contract")),
        coupling=_coupling(_get(data, "coupling", "the contract")),
        scenarios={n: _scenario(n, s, noise) for n, s in scenarios.items()},
        paper_controller=_params(_get(_get(data, "paper_controller", "the contract"), "params", "paper_controller"),
                                 "paper_controller.params"),
        metrics=_metrics(_get(data, "metrics", "the contract")),
    )


def load(path: Path = CONTRACT_PATH) -> Contract:
    """Read and check the contract file."""
    try:
        text = path.read_text()
    except OSError as e:
        raise ContractError(f"the closed-loop contract {path} cannot be read ({e}); truckroll expects the "
                            "repository checkout it is installed from (make venv: pip install -e python)") from e
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ContractError(f"{path}: not valid JSON: {e}") from e
    return parse(data)


#: the repository's contract, read at import
CONTRACT: Contract = load()
