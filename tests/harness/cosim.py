"""Couple the packaged TruckPlant and RolloverController FMUs with fmpy, as a user would.

The coupling is the one of the variable-name contract (the README's interface, "Coupling"):

    plant.roll_rate_meas            -> ctrl.roll_rate_meas
    plant.roll_angle_meas           -> ctrl.roll_angle_meas
    plant.yaw_rate_meas             -> ctrl.yaw_rate_meas
    plant.lateral_acceleration_meas -> ctrl.lateral_acceleration_meas
    plant.Y                         -> ctrl.Y_meas
    plant.heading                   -> ctrl.heading_meas
    plant.longitudinal_velocity     -> ctrl.vx
    plant.delta_f_driver            -> ctrl.delta_f_driver
    scenario Y_ref(t)               -> ctrl.Y_ref
    ctrl.delta_f_cmd                -> plant.delta_f
    ctrl.delta_r_cmd                -> plant.delta_r
    ctrl.brake_torque_rl_cmd        -> plant.brake_torque_rl
    ctrl.brake_torque_rr_cmd        -> plant.brake_torque_rr

Scheme: Jacobi at a fixed communication step dt. At each communication point t_k both FMUs' outputs
are read, each FMU's inputs are set from the *other* FMU's outputs at t_k, and both step to t_k + dt.
So the plant steps over [t_k, t_k+1] with the controller outputs that the controller computed in its
previous step, i.e. the commands reach the plant one communication step late (10 ms by default).

Every FMU is unzipped once per process (cached by path, size and mtime) and instantiated once per run.
Parameters are set by name (value references from `fmpy.read_model_description`) after
`fmi2SetupExperiment` and before `fmi2EnterInitializationMode`; an unknown name is an error, never
silently ignored.
"""

from __future__ import annotations

import atexit
import math
import os
import shutil
import tempfile
import time as _time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from .callbacks import make_callbacks

#: plant output -> controller input (the README's "Coupling").
PLANT_TO_CTRL: dict[str, str] = {
    "roll_rate_meas": "roll_rate_meas",
    "roll_angle_meas": "roll_angle_meas",
    "yaw_rate_meas": "yaw_rate_meas",
    "lateral_acceleration_meas": "lateral_acceleration_meas",
    "Y": "Y_meas",
    "heading": "heading_meas",
    "longitudinal_velocity": "vx",
    "delta_f_driver": "delta_f_driver",
}

#: The plant's road-relative roll rate and kinematic lateral acceleration, coupled instead of the
#: truck's IMU readings (`roll_rate_meas`: body gyro; `lateral_acceleration_meas`: specific force)
#: when the controller's observer model assumes those sensors (`obs_model` 0, the paper's, or 1).
ROAD_RELATIVE_SENSORS: dict[str, str] = {
    "roll_rate_rel_meas": "roll_rate_meas",
    "lateral_acceleration_kin_meas": "lateral_acceleration_meas",
}


def plant_to_ctrl_for(controller_params: Mapping[str, object] | None) -> dict[str, str]:
    """The plant -> controller couplings for a controller with these parameters: the truck's sensors,
    or the road-relative ones (ROAD_RELATIVE_SENSORS) when `obs_model` is 0 or 1."""
    obs_model = (controller_params or {}).get("obs_model")
    if obs_model is None or int(obs_model) == 2:
        return dict(PLANT_TO_CTRL)
    legacy = {ctrl_in: out for out, ctrl_in in ROAD_RELATIVE_SENSORS.items()}
    return {legacy.get(i, o): i for o, i in PLANT_TO_CTRL.items()}


#: controller output -> plant input (the README's "Coupling").
CTRL_TO_PLANT: dict[str, str] = {
    "delta_f_cmd": "delta_f",
    "delta_r_cmd": "delta_r",
    "brake_torque_rl_cmd": "brake_torque_rl",
    "brake_torque_rr_cmd": "brake_torque_rr",
}

#: plant inputs a scenario may drive directly (added to the plant's built-in profiles).
EXTRA_PLANT_INPUTS = ("wind_speed", "road_bank")

#: prefix of the logged plant-input values (what was actually set on the plant for [t_k, t_k+1]).
CMD_PREFIX = "cmd_"


class CosimError(RuntimeError):
    """A run could not be carried out (bad name, non-finite output, FMU error)."""


class NonFiniteOutput(CosimError):
    """An FMU returned NaN or inf on an output."""


# --------------------------------------------------------------------------------------------------
# Unzip once per process
# --------------------------------------------------------------------------------------------------

_EXTRACTED: dict[tuple, tuple] = {}
_TMPDIRS: list[str] = []


@atexit.register
def _cleanup() -> None:
    for d in _TMPDIRS:
        shutil.rmtree(d, ignore_errors=True)


def release_unpacked() -> int:
    """Delete this process's unzipped FMUs and forget them; returns how many were released.

    The directories are also removed at interpreter exit; this is for long-lived worker processes
    (a Dask worker that its nanny terminates never reaches atexit). A later `unpack` unzips again."""
    n = len(_EXTRACTED)
    _cleanup()
    _TMPDIRS.clear()
    _EXTRACTED.clear()
    return n


def unpack(fmu_path) -> tuple:
    """(unzip directory, fmpy ModelDescription) of an .fmu, extracted once per process.

    The cache key holds the file's size and mtime, so a rebuilt FMU is unpacked again."""
    p = Path(fmu_path).resolve()
    if not p.is_file():
        raise CosimError(f"FMU not found: {p} (build it with `cargo run --release -p packaging`)")
    st = p.stat()
    key = (str(p), st.st_size, st.st_mtime_ns)
    hit = _EXTRACTED.get(key)
    if hit is None:
        d = tempfile.mkdtemp(prefix=f"harness_{p.stem}_")
        _TMPDIRS.append(d)
        extract(str(p), unzipdir=d)
        md = read_model_description(d, validate=False)
        hit = (d, md)
        _EXTRACTED[key] = hit
    return hit


# --------------------------------------------------------------------------------------------------
# One FMU instance with name-based access
# --------------------------------------------------------------------------------------------------


@dataclass
class _Var:
    name: str
    vr: int
    type: str  # Real, Integer, Boolean, Enumeration, String
    causality: str
    variability: str


class Instance:
    """An instantiated co-simulation FMU, addressed by variable names.

    Log messages from the FMU's logger callback are collected in `messages` as (status, category,
    text) tuples (status 0 ok ... 4 fatal)."""

    def __init__(self, fmu_path, instance_name: str, logging_on: bool = False):
        self.unzipdir, self.md = unpack(fmu_path)
        if self.md.coSimulation is None:
            raise CosimError(f"{fmu_path} has no co-simulation interface")
        self.vars: dict[str, _Var] = {
            v.name: _Var(v.name, v.valueReference, v.type, v.causality, v.variability) for v in self.md.modelVariables
        }
        self.messages: list[tuple] = []
        self._callbacks = make_callbacks(self.messages)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        self._alive = True

    # ---- names -------------------------------------------------------------------------------
    def names(self, causality: str) -> list[str]:
        """Variable names of one causality, in modelDescription order."""
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def var(self, name: str) -> _Var:
        try:
            return self.vars[name]
        except KeyError:
            raise CosimError(
                f"{self.md.modelName}: no variable named {name!r} (known: {', '.join(sorted(self.vars))})"
            ) from None

    def start_value(self, name: str):
        """The declared start value (typed), or None."""
        for v in self.md.modelVariables:
            if v.name == name:
                return _typed(v.type, v.start) if v.start is not None else None
        raise CosimError(f"{self.md.modelName}: no variable named {name!r}")

    def declared_range(self, name: str):
        """(min, max) declared in the modelDescription (None where absent)."""
        for v in self.md.modelVariables:
            if v.name == name:
                lo = float(v.min) if v.min is not None else None
                hi = float(v.max) if v.max is not None else None
                return lo, hi
        raise CosimError(f"{self.md.modelName}: no variable named {name!r}")

    # ---- typed set/get by name ----------------------------------------------------------------
    def set(self, values: Mapping[str, object], allowed=("parameter", "input")) -> None:
        """Set variables by name, grouped by type (one FMI call per type)."""
        groups: dict[str, tuple] = {}
        for name, value in values.items():
            v = self.var(name)
            if v.causality not in allowed:
                raise CosimError(f"{self.md.modelName}: {name!r} has causality {v.causality}, not settable here")
            vrs, vals = groups.setdefault(v.type, ([], []))
            vrs.append(v.vr)
            vals.append(value)
        for typ, (vrs, vals) in groups.items():
            if typ == "Real":
                self.fmu.setReal(vrs, [float(x) for x in vals])
            elif typ in ("Integer", "Enumeration"):
                self.fmu.setInteger(vrs, [int(x) for x in vals])
            elif typ == "Boolean":
                self.fmu.setBoolean(vrs, [bool(x) for x in vals])
            elif typ == "String":
                self.fmu.setString(vrs, [str(x).encode() for x in vals])
            else:
                raise CosimError(f"unsupported variable type {typ}")

    def getter(self, names: Iterable[str]) -> Callable[[], list[float]]:
        """A function returning the values of `names` (as floats, in that order), one FMI call per type."""
        names = list(names)
        by_type: dict[str, tuple] = {}
        for i, n in enumerate(names):
            v = self.var(n)
            idx, vrs = by_type.setdefault(v.type, ([], []))
            idx.append(i)
            vrs.append(v.vr)
        fmu = self.fmu
        plan = []
        for typ, (idx, vrs) in by_type.items():
            if typ == "Real":
                plan.append((idx, fmu.getReal, vrs))
            elif typ in ("Integer", "Enumeration"):
                plan.append((idx, fmu.getInteger, vrs))
            elif typ == "Boolean":
                plan.append((idx, fmu.getBoolean, vrs))
            else:
                raise CosimError(f"cannot log variable {typ} {names}")
        n = len(names)

        def get() -> list[float]:
            out = [0.0] * n
            for idx, f, vrs in plan:
                for i, x in zip(idx, f(vrs)):
                    out[i] = float(x)
            return out

        return get

    def setter(self, names: Iterable[str], allowed=("input",)) -> Callable[[list[float]], None]:
        """A function setting `names` from a list of values (in that order), one FMI call per type."""
        names = list(names)
        by_type: dict[str, tuple] = {}
        for i, n in enumerate(names):
            v = self.var(n)
            if v.causality not in allowed:
                raise CosimError(f"{self.md.modelName}: {n!r} has causality {v.causality}, not settable here")
            idx, vrs = by_type.setdefault(v.type, ([], []))
            idx.append(i)
            vrs.append(v.vr)
        fmu = self.fmu
        plan = []
        for typ, (idx, vrs) in by_type.items():
            if typ == "Real":
                plan.append((idx, fmu.setReal, vrs, float))
            elif typ in ("Integer", "Enumeration"):
                plan.append((idx, fmu.setInteger, vrs, int))
            elif typ == "Boolean":
                plan.append((idx, fmu.setBoolean, vrs, bool))
            else:
                raise CosimError(f"cannot set variable {typ} {names}")

        def set_(values: list[float]) -> None:
            for idx, f, vrs, conv in plan:
                f(vrs, [conv(values[i]) for i in idx])

        return set_

    def get(self, name: str) -> float:
        return self.getter([name])()[0]

    # ---- lifecycle ----------------------------------------------------------------------------
    def free(self) -> None:
        if self._alive:
            self._alive = False
            try:
                self.fmu.terminate()
            except Exception:
                pass
            self.fmu.freeInstance()


def _typed(typ: str, s):
    if typ == "Real":
        return float(s)
    if typ in ("Integer", "Enumeration"):
        return int(s)
    if typ == "Boolean":
        return s in (True, "true", "1", 1)
    return s


# --------------------------------------------------------------------------------------------------
# The run
# --------------------------------------------------------------------------------------------------


class RunResult(dict):
    """dict name -> numpy array (time, every plant output, every controller output, the applied
    commands `cmd_<plant input>` and `Y_ref`), with run information in `.meta`."""

    meta: dict


def _scenario_inputs(scenario, t: float) -> dict[str, float]:
    f = getattr(scenario, "inputs", None)
    return dict(f(t)) if f is not None else {}


def _y_ref(scenario, t: float) -> float:
    f = getattr(scenario, "y_ref", None)
    return float(f(t)) if f is not None else 0.0


def run_closed_loop(
    plant_fmu,
    controller_fmu,
    scenario,
    controller_cfg,
    t_end: float = 15.0,
    dt: float = 0.01,
    plant_params: Mapping[str, object] | None = None,
    log_every: int = 1,
    progress: Callable[[float, float], None] | None = None,
    controller_params: Mapping[str, object] | None = None,
    check_finite: bool = True,
    hook: Callable[[int, float, Instance, Instance | None], None] | None = None,
    logging_on: bool = True,
) -> RunResult:
    """Run one scenario with one controller configuration and return the logged signals.

    plant_fmu, controller_fmu: paths of the .fmu files; controller_fmu None runs the plant alone, its
      inputs then come from `scenario.inputs(t)` (missing inputs are 0).
    scenario: an object with `plant_params` (dict), optionally `controller_params(cfg)` -> dict,
      `y_ref(t)` [m] and `inputs(t)` -> dict of plant inputs (coupled: only wind_speed/road_bank).
      See scenarios.py.
    controller_cfg: an object with `name` and `params` (controller parameters by name), or None.
    plant_params / controller_params: overrides applied after the scenario's.
    log_every: log every n-th communication point (the last point is always logged).
    progress: called as progress(t, t_end) about every simulated second.
    hook: called as hook(k, t_k, plant, ctrl) after the inputs are set and before the steps
      (robustness tests use it to attempt bad sets).
    logging_on: fmi2Instantiate's loggingOn; the messages are in result.meta and, on an FMI error,
      in the CosimError raised.
    """
    if dt <= 0 or t_end <= 0:
        raise CosimError(f"need dt > 0 and t_end > 0 (dt={dt}, t_end={t_end})")
    n_steps = int(round(t_end / dt))
    if abs(n_steps * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise CosimError(f"t_end={t_end} is not a multiple of dt={dt}")
    log_every = max(1, int(log_every))
    wall0 = _time.perf_counter()

    p_params = dict(getattr(scenario, "plant_params", {}) or {})
    p_params.update(plant_params or {})
    c_params: dict[str, object] = {}
    if controller_fmu is not None:
        c_params.update(getattr(controller_cfg, "params", {}) or {})
        cp = getattr(scenario, "controller_params", None)
        if cp is not None:
            c_params.update(cp(controller_cfg))
        c_params.update(controller_params or {})

    plant = Instance(plant_fmu, "plant", logging_on=logging_on)
    ctrl: Instance | None = None
    try:
        if controller_fmu is not None:
            ctrl = Instance(controller_fmu, "controller", logging_on=logging_on)
        return _run(
            plant,
            ctrl,
            scenario,
            controller_cfg,
            t_end,
            dt,
            n_steps,
            p_params,
            c_params,
            log_every,
            progress,
            check_finite,
            hook,
            wall0,
        )
    except FMICallException as e:
        # name the FMU and quote its own error messages (fmpy's exception only has the status)
        errs = [
            f"{who}: {m[2]}"
            for who, inst in (("plant", plant), ("controller", ctrl))
            if inst is not None
            for m in inst.messages
            if m[0] >= 3
        ]
        raise CosimError(
            f"{e} at {getattr(scenario, 'name', scenario)}/"
            f"{getattr(controller_cfg, 'name', 'plant_only')}; FMU log: {' | '.join(errs[-4:])}"
        ) from e
    finally:
        plant.free()
        if ctrl is not None:
            ctrl.free()


def _run(
    plant,
    ctrl,
    scenario,
    controller_cfg,
    t_end,
    dt,
    n_steps,
    p_params,
    c_params,
    log_every,
    progress,
    check_finite,
    hook,
    wall0,
) -> RunResult:
    """The body of run_closed_loop on instantiated FMUs."""
    coupled = ctrl is not None

    # ---- setup, parameters, initialization ----------------------------------------------
    plant.fmu.setupExperiment(startTime=0.0, stopTime=t_end)
    plant.set(p_params, allowed=("parameter",))
    if coupled:
        ctrl.fmu.setupExperiment(startTime=0.0, stopTime=t_end)
        ctrl.set(c_params, allowed=("parameter",))

    plant_in_names = plant.names("input")
    plant_out_names = plant.names("output")
    ctrl_out_names = ctrl.names("output") if coupled else []

    p2c = plant_to_ctrl_for(c_params) if coupled else {}
    c2p = {o: i for o, i in CTRL_TO_PLANT.items() if coupled}
    for o in p2c:
        plant.var(o)
    for i in p2c.values():
        ctrl.var(i)
    for o, i in c2p.items():
        ctrl.var(o)
        plant.var(i)

    def plant_inputs(t: float, yc: dict[str, float] | None) -> dict[str, float]:
        extra = _scenario_inputs(scenario, t)
        u = {n: 0.0 for n in plant_in_names}
        if coupled:
            bad = [k for k in extra if k in c2p.values()]
            if bad:
                raise CosimError(f"scenario drives coupled plant inputs {bad}; those come from the controller")
            if yc is not None:
                for o, i in c2p.items():
                    u[i] = yc[o]
        for k, v in extra.items():
            plant.var(k)
            u[k] = float(v)
        return u

    plant.fmu.enterInitializationMode()
    if coupled:
        ctrl.fmu.enterInitializationMode()
    plant.set(plant_inputs(0.0, None), allowed=("input",))
    plant.fmu.exitInitializationMode()
    if coupled:
        ctrl.set({"Y_ref": _y_ref(scenario, 0.0)}, allowed=("input",))
        ctrl.fmu.exitInitializationMode()

    get_p = plant.getter(plant_out_names)
    get_c = ctrl.getter(ctrl_out_names) if coupled else None
    set_p = plant.setter(plant_in_names)
    ctrl_in_order = list(p2c.values()) + ["Y_ref"]
    set_c = ctrl.setter(ctrl_in_order) if coupled else None
    p2c_items = list(p2c.items())

    # ---- log buffers ---------------------------------------------------------------------
    ctrl_keys = [(n if n not in plant_out_names else "ctrl_" + n) for n in ctrl_out_names]
    cmd_keys = [CMD_PREFIX + n for n in plant_in_names]
    columns = ["time"] + plant_out_names + ctrl_keys + cmd_keys + (["Y_ref"] if coupled else [])
    n_log = n_steps // log_every + 2
    buf = np.empty((n_log, len(columns)))
    row = 0
    next_progress = 1.0

    def check(names, vals, who, t):
        if check_finite and not all(map(math.isfinite, vals)):
            bad = [n for n, v in zip(names, vals) if not math.isfinite(v)]
            raise NonFiniteOutput(f"{who} output(s) {bad} not finite at t={t:.4f} s")

    for k in range(n_steps + 1):
        t = k * dt
        yp_vals = get_p()
        check(plant_out_names, yp_vals, "plant", t)
        yp = dict(zip(plant_out_names, yp_vals))
        yc = None
        yc_vals: list[float] = []
        if coupled:
            yc_vals = get_c()
            check(ctrl_out_names, yc_vals, "controller", t)
            yc = dict(zip(ctrl_out_names, yc_vals))
        u = plant_inputs(t, yc)
        yref = _y_ref(scenario, t)
        last = k == n_steps
        if k % log_every == 0 or last:
            buf[row, 0] = t
            vals = yp_vals + yc_vals + [u[n] for n in plant_in_names] + ([yref] if coupled else [])
            buf[row, 1:] = vals
            row += 1
        if last:
            break
        set_p([u[n] for n in plant_in_names])
        if coupled:
            set_c([yp[o] for o, _ in p2c_items] + [yref])
        if hook is not None:
            hook(k, t, plant, ctrl)
        h = (k + 1) * dt - t
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        if coupled:
            ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        if progress is not None and t + h >= next_progress - 1e-9:
            progress(t + h, t_end)
            next_progress += 1.0

    out = RunResult({c: buf[:row, j].copy() for j, c in enumerate(columns)})
    out.meta = {
        "scenario": getattr(scenario, "name", str(scenario)),
        "controller": getattr(controller_cfg, "name", "plant_only") if coupled else "plant_only",
        "dt": dt,
        "t_end": t_end,
        "wall_s": _time.perf_counter() - wall0,
        "plant_params": p_params,
        "controller_params": c_params,
        "plant_messages": list(plant.messages),
        "controller_messages": list(ctrl.messages) if coupled else [],
        "plant_outputs": plant_out_names,
        "controller_outputs": ctrl_out_names,
    }
    return out


def fmu_defaults(fmu_path) -> dict[str, object]:
    """Declared start values of an FMU's parameters, by name (typed)."""
    _, md = unpack(fmu_path)
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.start is not None:
            out[v.name] = _typed(v.type, v.start)
    return out


def default_fmu_dir() -> Path:
    """target/fmu of the repository holding this file (tests/harness/cosim.py)."""
    env = os.environ.get("FMU_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "target" / "fmu"
