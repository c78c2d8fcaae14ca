"""Couple the packaged TruckPlant and RolloverController FMUs with fmpy, as a user would.

The coupling is the closed-loop contract's (contract/closed_loop.json, `coupling`; the README's
interface, "Coupling"): PLANT_TO_CTRL (the plant's measurements, speed and driver steer to the
controller), the scenario's Y_ref(t) to ctrl.Y_ref, CTRL_TO_PLANT (the four commands back), and for
the paper's observer ROAD_RELATIVE_SENSORS (see `plant_to_ctrl_for`).

Scheme: Jacobi at a fixed communication step dt (the contract's `communication_step_s` by default). At each communication point t_k both FMUs' outputs
are read, each FMU's inputs are set from the *other* FMU's outputs at t_k, and both step to t_k + dt.
So the plant steps over [t_k, t_k+1] with the controller outputs that the controller computed in its
previous step, i.e. the commands reach the plant one communication step late (10 ms by default).

Every FMU is unzipped once per process (cached by path, size and mtime) and instantiated once per run.
Parameters are set by name (value references from `fmpy.read_model_description`) after
`fmi2SetupExperiment` and before `fmi2EnterInitializationMode`; an unknown name is an error
(`CosimError` naming the FMU and the variable), never silently ignored: `Instance.set` is the one
set-by-name of the package.

This is the package's one coupling loop (`run_closed_loop`): the README example, the scenario runs
of `make reproduce`, the crosswind study, the controller fit, the soak and the tests all go through
it. Per communication step it makes one FMI get call per FMU and variable type (plant: Real and
Boolean outputs; controller: Real, Integer and Boolean outputs), one fmi2SetReal per FMU and the two
fmi2DoStep calls, on value-reference and value arrays built once per run (`Port`: ctypes arrays
passed to the FMU's own functions, so no list is converted per call); the values land in numpy
views of those arrays and are copied into the log with one indexed assignment per type.
"""

from __future__ import annotations

import atexit
import ctypes
import math
import shutil
import tempfile
import time as _time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from .callbacks import make_callbacks
from .contract import CONTRACT
from .paths import default_fmu_dir

__all__ = [
    "CMD_PREFIX",
    "COMMUNICATION_STEP",
    "CTRL_TO_PLANT",
    "EXTRA_PLANT_INPUTS",
    "PLANT_TO_CTRL",
    "ROAD_RELATIVE_SENSORS",
    "CosimError",
    "Instance",
    "NonFiniteOutput",
    "Port",
    "RunResult",
    "StepTimes",
    "default_fmu_dir",
    "fmu_defaults",
    "plant_to_ctrl_for",
    "release_unpacked",
    "run_closed_loop",
    "unpack",
]

#: plant output -> controller input (the contract's `coupling.plant_to_controller`).
PLANT_TO_CTRL: dict[str, str] = dict(CONTRACT.coupling.plant_to_controller)

#: The plant's road-relative roll rate and kinematic lateral acceleration, coupled instead of the
#: truck's IMU readings (`roll_rate_meas`: body gyro; `lateral_acceleration_meas`: specific force)
#: when the controller's observer model assumes those sensors (`obs_model` 0, the paper's, or 1: the
#: contract's `coupling.road_relative_sensors`).
ROAD_RELATIVE_SENSORS: dict[str, str] = dict(CONTRACT.coupling.road_relative)

#: the obs_model values that take ROAD_RELATIVE_SENSORS
_ROAD_RELATIVE_OBS_MODELS: tuple[int, ...] = CONTRACT.coupling.road_relative_obs_models

#: controller output -> plant input (the contract's `coupling.controller_to_plant`).
CTRL_TO_PLANT: dict[str, str] = dict(CONTRACT.coupling.controller_to_plant)

#: the communication step [s] (the contract's `coupling.communication_step_s`, Jacobi)
COMMUNICATION_STEP: float = CONTRACT.coupling.communication_step_s


def plant_to_ctrl_for(controller_params: Mapping[str, object] | None) -> dict[str, str]:
    """The plant -> controller couplings for a controller with these parameters: the truck's sensors,
    or the road-relative ones (ROAD_RELATIVE_SENSORS) when `obs_model` is 0 or 1."""
    obs_model = (controller_params or {}).get("obs_model")
    if obs_model is None or int(obs_model) not in _ROAD_RELATIVE_OBS_MODELS:  # type: ignore[call-overload]
        return dict(PLANT_TO_CTRL)
    legacy = {ctrl_in: out for out, ctrl_in in ROAD_RELATIVE_SENSORS.items()}
    return {legacy.get(i, o): i for o, i in PLANT_TO_CTRL.items()}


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

_EXTRACTED: dict[tuple, tuple[str, Any]] = {}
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


def unpack(fmu_path: str | Path) -> tuple[str, Any]:
    """(unzip directory, fmpy ModelDescription) of an .fmu, extracted once per process.

    The cache key holds the file's size and mtime, so a rebuilt FMU is unpacked again."""
    p = Path(fmu_path).resolve()
    if not p.is_file():
        raise CosimError(f"FMU not found: {p} (build it with `make fmus`)")
    st = p.stat()
    key = (str(p), st.st_size, st.st_mtime_ns)
    hit = _EXTRACTED.get(key)
    if hit is None:
        d = tempfile.mkdtemp(prefix=f"truckroll_{p.stem}_")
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


#: FMI type -> (C value type, fmpy's get/set function suffix)
_CTYPES: dict[str, tuple[type, str]] = {
    "Real": (ctypes.c_double, "Real"),
    "Integer": (ctypes.c_int, "Integer"),
    "Enumeration": (ctypes.c_int, "Integer"),
    "Boolean": (ctypes.c_int, "Boolean"),
}


class Port:
    """Variables of one FMI type of one instance, read or written with one FMI call.

    The value-reference array and the value array are ctypes arrays built once; `values` is a numpy
    view of the value array (float64 for Real, int32 for Integer and Boolean), so `get()` leaves the
    FMU's values in it and `set()` sends what was written into it. The call goes to the FMU's own
    fmi2Get*/fmi2Set* (fmpy's loaded function, argument types declared by fmpy) and raises fmpy's
    FMICallException on a status above fmi2Warning, as fmpy's own wrappers do."""

    def __init__(self, inst: Instance, names: Sequence[str], typ: str, write: bool, out: np.ndarray | None = None):
        ctype, suffix = _CTYPES[typ]
        n = len(names)
        self.names = list(names)
        self.type = typ
        self._vrs = (ctypes.c_uint * n)(*[inst.var(x).vr for x in names])
        if out is not None:
            # the values live in `out` (a contiguous float64 view, e.g. a slice of a log row): the FMU
            # reads and writes them in place
            if typ != "Real" or out.dtype != np.float64 or out.shape != (n,) or not out.flags.c_contiguous:
                raise ValueError("out must be a contiguous float64 array of one value per Real variable")
            self._vals = (ctype * n).from_address(out.ctypes.data)
            self.values = out
        else:
            self._vals = (ctype * n)()
            self.values = np.ctypeslib.as_array(self._vals)
        self._n = n
        self._comp = inst.fmu.component
        self._fname = f"fmi2{'Set' if write else 'Get'}{suffix}"
        self._fn = getattr(inst.fmu.dll, self._fname)

    def get(self) -> np.ndarray:
        """Read the variables into `values` (and return it)."""
        res = self._fn(self._comp, self._vrs, self._n, self._vals)
        if res > 1:
            raise FMICallException(function=self._fname, status=res)
        return self.values

    def set(self) -> None:
        """Send `values` to the FMU."""
        res = self._fn(self._comp, self._vrs, self._n, self._vals)
        if res > 1:
            raise FMICallException(function=self._fname, status=res)


class Instance:
    """An instantiated co-simulation FMU, addressed by variable names.

    Log messages from the FMU's logger callback are collected in `messages` as (status, category,
    text) tuples (status 0 ok ... 4 fatal)."""

    def __init__(self, fmu_path: str | Path, instance_name: str, logging_on: bool = False):
        self.unzipdir, self.md = unpack(fmu_path)
        if self.md.coSimulation is None:
            raise CosimError(f"{fmu_path} has no co-simulation interface")
        self.vars: dict[str, _Var] = {
            v.name: _Var(v.name, v.valueReference, v.type, v.causality, v.variability) for v in self.md.modelVariables
        }
        self.messages: list[tuple[int, str, str]] = []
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
        """The variable of that name; CosimError (naming the FMU and the known names) if none."""
        try:
            return self.vars[name]
        except KeyError:
            raise CosimError(
                f"{self.md.modelName}: no variable named {name!r} (known: {', '.join(sorted(self.vars))})"
            ) from None

    def start_value(self, name: str) -> object:
        """The declared start value (typed), or None."""
        for v in self.md.modelVariables:
            if v.name == name:
                return _typed(v.type, v.start) if v.start is not None else None
        raise CosimError(f"{self.md.modelName}: no variable named {name!r}")

    def declared_range(self, name: str) -> tuple[float | None, float | None]:
        """(min, max) declared in the modelDescription (None where absent)."""
        for v in self.md.modelVariables:
            if v.name == name:
                lo = float(v.min) if v.min is not None else None
                hi = float(v.max) if v.max is not None else None
                return lo, hi
        raise CosimError(f"{self.md.modelName}: no variable named {name!r}")

    # ---- typed set/get by name ----------------------------------------------------------------
    def _check_settable(self, name: str, allowed: Iterable[str]) -> _Var:
        v = self.var(name)
        if v.causality not in allowed:
            raise CosimError(f"{self.md.modelName}: {name!r} has causality {v.causality}, not settable here")
        return v

    def set(self, values: Mapping[str, object], allowed: Iterable[str] = ("parameter", "input")) -> None:
        """Set variables by name, grouped by type (one FMI call per type). An unknown name, or one
        whose causality is not in `allowed`, is a CosimError and nothing is set."""
        allowed = tuple(allowed)
        groups: dict[str, tuple[list[int], list[object]]] = {}
        for name, value in values.items():
            v = self._check_settable(name, allowed)
            vrs, vals = groups.setdefault(v.type, ([], []))
            vrs.append(v.vr)
            vals.append(value)
        for typ, (vrs, vals) in groups.items():
            if typ == "Real":
                self.fmu.setReal(vrs, [float(x) for x in vals])  # type: ignore[arg-type]
            elif typ in ("Integer", "Enumeration"):
                self.fmu.setInteger(vrs, [int(x) for x in vals])  # type: ignore[call-overload]
            elif typ == "Boolean":
                self.fmu.setBoolean(vrs, [bool(x) for x in vals])
            elif typ == "String":
                self.fmu.setString(vrs, [str(x).encode() for x in vals])
            else:
                raise CosimError(f"unsupported variable type {typ}")

    def ports(self, names: Iterable[str], write: bool = False) -> list[tuple[Port, np.ndarray]]:
        """One Port per FMI type among `names`, each with the positions of its variables in `names`."""
        names = list(names)
        by_type: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            typ = self.var(n).type
            if typ not in _CTYPES:
                raise CosimError(f"{self.md.modelName}: cannot {'set' if write else 'read'} {typ} variable {n!r}")
            by_type.setdefault(typ, []).append(i)
        return [
            (Port(self, [names[i] for i in idx], typ, write), np.asarray(idx, dtype=np.intp))
            for typ, idx in by_type.items()
        ]

    def getter(self, names: Iterable[str]) -> Callable[[], list[float]]:
        """A function returning the values of `names` (as floats, in that order), one FMI call per type."""
        names = list(names)
        plan = self.ports(names)
        out = np.zeros(len(names))

        def get() -> list[float]:
            for port, idx in plan:
                out[idx] = port.get()
            return out.tolist()

        return get

    def setter(self, names: Iterable[str], allowed: Iterable[str] = ("input",)) -> Callable[[Sequence[float]], None]:
        """A function setting `names` from a sequence of values (in that order), one FMI call per type."""
        names = list(names)
        allowed = tuple(allowed)
        for n in names:
            self._check_settable(n, allowed)
        plan = self.ports(names, write=True)

        def set_(values: Sequence[float]) -> None:
            v = np.asarray(values, dtype=float)
            for port, idx in plan:
                port.values[:] = (v[idx] != 0) if port.type == "Boolean" else v[idx]
                port.set()

        return set_

    def get(self, name: str) -> float:
        """One variable's value as a float."""
        return self.getter([name])()[0]

    def do_step(self) -> Callable[[float, float], None]:
        """fmi2DoStep(t, h) of this instance (noSetFMUStatePriorToCurrentPoint true, as fmpy's
        doStep), called directly; FMICallException on a status above fmi2Warning."""
        fn = self.fmu.dll.fmi2DoStep
        comp = self.fmu.component

        def step(t: float, h: float) -> None:
            res = fn(comp, t, h, 1)
            if res > 1:
                raise FMICallException(function="fmi2DoStep", status=res)

        return step

    # ---- lifecycle ----------------------------------------------------------------------------
    def free(self) -> None:
        """fmi2Terminate (errors ignored) and fmi2FreeInstance, once."""
        if self._alive:
            self._alive = False
            try:
                self.fmu.terminate()
            except Exception:
                pass
            self.fmu.freeInstance()


def _typed(typ: str, s: object) -> object:
    if typ == "Real":
        return float(s)  # type: ignore[arg-type]
    if typ in ("Integer", "Enumeration"):
        return int(s)  # type: ignore[call-overload]
    if typ == "Boolean":
        return s in (True, "true", "1", 1)
    return s


# --------------------------------------------------------------------------------------------------
# The run
# --------------------------------------------------------------------------------------------------


class RunResult(dict):
    """dict name -> numpy array (time, every plant output, every controller output, the applied
    commands `cmd_<plant input>` and `Y_ref`), with run information in `.meta`."""

    meta: dict[str, Any]


class ScenarioLike(Protocol):
    """What run_closed_loop reads of a scenario (every attribute optional): `name`, `plant_params`
    (dict), `controller_params(cfg)` -> dict, `y_ref(t)` [m], `inputs(t)` -> dict of plant inputs."""

    name: str


@dataclass
class StepTimes:
    """Per communication step k (t_k -> t_k+1): wall time and thread CPU time of each FMU's
    fmi2DoStep, filled by run_closed_loop(step_times=...) (arrays of n_steps)."""

    plant_s: np.ndarray
    ctrl_s: np.ndarray
    ctrl_cpu_s: np.ndarray
    plant_cpu_s: np.ndarray

    @classmethod
    def allocate(cls, n_steps: int) -> StepTimes:
        """Arrays of NaN, written now (the pages are touched before the run)."""
        return cls(*(np.full(n_steps, np.nan) for _ in range(4)))


def _scenario_inputs(scenario: object, t: float) -> dict[str, float]:
    f = getattr(scenario, "inputs", None)
    return dict(f(t)) if f is not None else {}


def _y_ref(scenario: object, t: float) -> float:
    f = getattr(scenario, "y_ref", None)
    return float(f(t)) if f is not None else 0.0


#: a per-step observer: observe(k, t_k, value) with value(name) the logged value at t_k; a true
#: return ends the run after the row of t_k (`meta["stopped_at"]`)
Observer = Callable[[int, float, Callable[[str], float]], object]


def run_closed_loop(
    plant_fmu: str | Path,
    controller_fmu: str | Path | None,
    scenario: object = None,
    controller_cfg: object = None,
    t_end: float = 15.0,
    dt: float = COMMUNICATION_STEP,
    plant_params: Mapping[str, object] | None = None,
    log_every: int = 1,
    progress: Callable[[float, float], None] | None = None,
    controller_params: Mapping[str, object] | None = None,
    check_finite: bool = True,
    hook: Callable[[int, float, Instance, Instance | None], None] | None = None,
    logging_on: bool = True,
    observe: Observer | None = None,
    step_times: StepTimes | None = None,
    plant_outputs: Sequence[str] | None = None,
    controller_outputs: Sequence[str] | None = None,
    constant_step: bool = False,
) -> RunResult:
    """Run one scenario with one controller configuration and return the logged signals.

    plant_fmu, controller_fmu: paths of the .fmu files; controller_fmu None runs the plant alone, its
      inputs then come from `scenario.inputs(t)` (missing inputs are 0).
    scenario: None, or an object with (each optional) `name`, `plant_params` (dict),
      `controller_params(cfg)` -> dict, `y_ref(t)` [m] and `inputs(t)` -> dict of plant inputs
      (coupled: only wind_speed/road_bank). See scenarios.py.
    controller_cfg: None, or an object with `name` and `params` (controller parameters by name).
    plant_params / controller_params: overrides applied after the scenario's.
    log_every: log every n-th communication point (the last point is always logged).
    progress: called as progress(t, t_end) about every simulated second.
    hook: called as hook(k, t_k, plant, ctrl) after the inputs are set and before the steps
      (robustness tests use it to attempt bad sets).
    logging_on: fmi2Instantiate's loggingOn; the messages are in result.meta and, on an FMI error,
      in the CosimError raised.
    observe: called as observe(k, t_k, value) at every communication point after its values are read,
      `value(name)` giving any logged column at t_k (e.g. "LTR", "wheel_lift", "solve_time"); a true
      return ends the run there (the row of t_k is logged, meta["stopped_at"] = t_k).
    step_times: StepTimes.allocate(n_steps) to have each fmi2DoStep timed.
    plant_outputs / controller_outputs: the outputs to read and log (None: every output); the
      coupled ones are always read and logged. Fewer outputs, fewer values per FMI call.
    constant_step: fmi2DoStep's step size is dt at every step (as tests/rust-import steps); by
      default it is t_k+1 - t_k on the grid t_k = k dt, which differs from dt in the last bits.
    """
    if not (dt > 0 and t_end > 0):
        raise CosimError(f"need dt > 0 and t_end > 0 (dt={dt}, t_end={t_end})")
    n_steps = int(round(t_end / dt))
    if n_steps <= 0 or abs(n_steps * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise CosimError(f"t_end={t_end} is not a multiple of dt={dt}")
    if step_times is not None and len(step_times.plant_s) < n_steps:
        raise CosimError(f"step_times holds {len(step_times.plant_s)} steps, the run has {n_steps}")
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
            observe,
            step_times,
            wall0,
            plant_outputs,
            controller_outputs,
            constant_step,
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


def _selection(inst: Instance, outputs: list[str], wanted: Sequence[str], coupled: Mapping[str, str]) -> list[str]:
    """The outputs to read: `wanted` and the coupled ones, in modelDescription order."""
    bad = [n for n in wanted if n not in outputs]
    if bad:
        raise CosimError(f"{inst.md.modelName}: no output(s) {bad}")
    keep = set(wanted) | set(coupled)
    return [n for n in outputs if n in keep]


def _cols(offset: int, idx: np.ndarray) -> slice | np.ndarray:
    """Columns offset+idx, as a slice where they are contiguous (a cheaper numpy assignment)."""
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(offset + int(idx[0]), offset + int(idx[0]) + idx.size)
    return offset + idx


def _out_ports(inst: Instance, names: list[str], cur: np.ndarray, offset: int) -> list[tuple[Port, slice | np.ndarray | None]]:
    """Output ports of `names` (columns offset.. of `cur`): (port, None) where the port reads straight
    into `cur`, (port, columns) where its values are copied there after each read."""
    out: list[tuple[Port, slice | np.ndarray | None]] = []
    for port, idx in inst.ports(names):
        cols = _cols(offset, idx)
        if port.type == "Real" and isinstance(cols, slice):
            out.append((Port(inst, port.names, "Real", False, out=cur[cols]), None))
        else:
            out.append((port, cols))
    return out


def _real_port(inst: Instance, names: list[str], what: str, write: bool) -> Port:
    """A single Real port for coupled signals (the coupling contract: every coupled signal is Real)."""
    bad = [n for n in names if inst.var(n).type != "Real"]
    if bad:
        raise CosimError(f"{inst.md.modelName}: {what} {bad} not Real (the coupling carries Real signals)")
    return Port(inst, names, "Real", write)


def _run(
    plant: Instance,
    ctrl: Instance | None,
    scenario: object,
    controller_cfg: object,
    t_end: float,
    dt: float,
    n_steps: int,
    p_params: dict[str, object],
    c_params: dict[str, object],
    log_every: int,
    progress: Callable[[float, float], None] | None,
    check_finite: bool,
    hook: Callable[[int, float, Instance, Instance | None], None] | None,
    observe: Observer | None,
    step_times: StepTimes | None,
    wall0: float,
    plant_outputs: Sequence[str] | None = None,
    controller_outputs: Sequence[str] | None = None,
    constant_step: bool = False,
) -> RunResult:
    """The body of run_closed_loop on instantiated FMUs."""
    coupled = ctrl is not None

    # ---- setup, parameters, initialization ----------------------------------------------
    plant.fmu.setupExperiment(startTime=0.0, stopTime=t_end)
    plant.set(p_params, allowed=("parameter",))
    if ctrl is not None:
        ctrl.fmu.setupExperiment(startTime=0.0, stopTime=t_end)
        ctrl.set(c_params, allowed=("parameter",))

    plant_in_names = plant.names("input")
    plant_out_names = plant.names("output")
    ctrl_out_names = ctrl.names("output") if ctrl is not None else []

    p2c = plant_to_ctrl_for(c_params) if coupled else {}
    c2p = dict(CTRL_TO_PLANT) if coupled else {}
    if plant_outputs is not None:
        plant_out_names = _selection(plant, plant_out_names, plant_outputs, p2c)
    if controller_outputs is not None and ctrl is not None:
        ctrl_out_names = _selection(ctrl, ctrl_out_names, controller_outputs, c2p)
    for o in p2c:
        plant.var(o)
    for o, i in c2p.items():
        plant.var(i)
    if ctrl is not None:
        for i in p2c.values():
            ctrl.var(i)
        for o in c2p:
            ctrl.var(o)

    # ---- the plant's inputs: u[j] for plant_in_names[j] ----------------------------------------
    in_index = {n: j for j, n in enumerate(plant_in_names)}
    known_extra: set[str] = set()
    has_inputs = getattr(scenario, "inputs", None) is not None

    def extra_inputs(t: float, u: np.ndarray) -> None:
        extra = _scenario_inputs(scenario, t)
        for k, v in extra.items():
            if k not in known_extra:
                if coupled and k in c2p.values():
                    raise CosimError(
                        f"scenario drives coupled plant inputs {[k]}; those come from the controller"
                    )
                plant.var(k)
                if k not in in_index:
                    raise CosimError(f"{plant.md.modelName}: {k!r} is not an input")
                known_extra.add(k)
            u[in_index[k]] = float(v)

    u = np.zeros(len(plant_in_names))

    plant.fmu.enterInitializationMode()
    if ctrl is not None:
        ctrl.fmu.enterInitializationMode()
    if has_inputs:
        extra_inputs(0.0, u)
    plant.set(dict(zip(plant_in_names, u.tolist())), allowed=("input",))
    plant.fmu.exitInitializationMode()
    if ctrl is not None:
        ctrl.set({"Y_ref": _y_ref(scenario, 0.0)}, allowed=("input",))
        ctrl.fmu.exitInitializationMode()

    # ---- columns of the log and of the current row -------------------------------------------
    ctrl_keys = [(n if n not in plant_out_names else "ctrl_" + n) for n in ctrl_out_names]
    cmd_keys = [CMD_PREFIX + n for n in plant_in_names]
    columns = ["time"] + plant_out_names + ctrl_keys + cmd_keys + (["Y_ref"] if coupled else [])
    col = {c: j for j, c in enumerate(columns)}
    n_p, n_c, n_u = len(plant_out_names), len(ctrl_out_names), len(plant_in_names)
    p0, c0, u0 = 1, 1 + n_p, 1 + n_p + n_c
    out_end = u0  # outputs are columns 1 .. out_end-1 (checked for finiteness)
    cur = np.zeros(len(columns))  # the row of t_k
    p_cur = cur[p0 : p0 + n_p]
    c_cur = cur[c0 : c0 + n_c]
    u_cur = cur[u0 : u0 + n_u]

    # one port per type and FMU for the outputs, with their columns in `cur`: Real outputs whose
    # columns are contiguous are read straight into `cur`, the others copied there
    p_get = _out_ports(plant, plant_out_names, cur, p0)
    c_get = _out_ports(ctrl, ctrl_out_names, cur, c0) if ctrl is not None else []

    # the plant's inputs in one Real call where they are all Real (the coupled ones must be): then
    # they are sent straight from the cmd_ columns of `cur`
    for n in plant_in_names:
        plant._check_settable(n, ("input",))
    p_set = plant.ports(plant_in_names, write=True) if plant_in_names else []
    single_p_set = len(p_set) == 1 and p_set[0][0].type == "Real"
    if single_p_set:
        p_set = [(Port(plant, plant_in_names, "Real", True, out=u_cur), p_set[0][1])]

    # coupled signals: controller outputs -> plant inputs, plant outputs -> controller inputs
    c2p_src = np.asarray([ctrl_out_names.index(o) for o in c2p], dtype=np.intp)
    c2p_dst = np.asarray([in_index[i] for i in c2p.values()], dtype=np.intp)
    if ctrl is not None:
        _real_port(ctrl, list(c2p), "outputs", write=False)
        _real_port(plant, list(c2p.values()), "inputs", write=True)
        c_in = _real_port(ctrl, list(p2c.values()) + ["Y_ref"], "inputs", write=True)
        for n in c_in.names:
            ctrl._check_settable(n, ("input",))
        _real_port(plant, list(p2c), "outputs", write=False)
        p2c_src = np.asarray([plant_out_names.index(o) for o in p2c], dtype=np.intp)
        c_in_vals = c_in.values
        n_p2c = len(p2c)
    y_ref_f = getattr(scenario, "y_ref", None)

    set_p = p_set[0][0].set if single_p_set else None
    step_p = plant.do_step()
    step_c = ctrl.do_step() if ctrl is not None else None

    # ---- log buffers ---------------------------------------------------------------------
    n_log = n_steps // log_every + 2
    buf = np.empty((n_log, len(columns)))
    row = 0
    next_progress = 1.0
    stopped_at: float | None = None
    isfinite = np.isfinite

    def value(name: str) -> float:
        return float(cur[col[name]])

    perf = _time.perf_counter
    cpu = _time.thread_time

    gets = p_get + c_get
    direct = [port.get for port, cols in gets if cols is None]
    copied = [(port.get, cols) for port, cols in gets if cols is not None]
    outs = cur[1:out_end]
    for k in range(n_steps + 1):
        t = k * dt
        cur[0] = t
        for get in direct:
            get()
        for get, cols in copied:
            cur[cols] = get()
        if check_finite and not isfinite(outs).all():
            for who, names, vals in (("plant", plant_out_names, p_cur), ("controller", ctrl_out_names, c_cur)):
                bad = [n for n, v in zip(names, vals.tolist()) if not math.isfinite(v)]
                if bad:
                    raise NonFiniteOutput(f"{who} output(s) {bad} not finite at t={t:.4f} s")
        # the plant's inputs for [t_k, t_k+1]: the controller's commands, the scenario's inputs, 0
        if has_inputs:
            u_cur[:] = 0.0
        if coupled:
            u_cur[c2p_dst] = c_cur[c2p_src]
        if has_inputs:
            extra_inputs(t, u_cur)
        if coupled:
            yref = float(y_ref_f(t)) if y_ref_f is not None else 0.0
            cur[-1] = yref
        last = k == n_steps
        stop = observe is not None and bool(observe(k, t, value)) and not last
        if k % log_every == 0 or last or stop:
            buf[row] = cur
            row += 1
        if last:
            break
        if stop:
            stopped_at = t
            break
        if single_p_set:
            set_p()  # straight from u_cur
        else:
            for port, idx in p_set:
                port.values[:] = (u_cur[idx] != 0) if port.type == "Boolean" else u_cur[idx]
                port.set()
        if coupled:
            c_in_vals[:n_p2c] = p_cur[p2c_src]
            c_in_vals[n_p2c] = yref
            c_in.set()
        if hook is not None:
            hook(k, t, plant, ctrl)
        h = dt if constant_step else (k + 1) * dt - t
        if step_times is None:
            step_p(t, h)
            if step_c is not None:
                step_c(t, h)
        else:
            cpu0 = cpu()
            t0 = perf()
            step_p(t, h)
            t1 = perf()
            cpu1 = cpu()
            if step_c is not None:
                step_c(t, h)
            cpu2 = cpu()
            t2 = perf()
            step_times.plant_s[k] = t1 - t0
            step_times.ctrl_s[k] = t2 - t1
            step_times.plant_cpu_s[k] = cpu1 - cpu0
            step_times.ctrl_cpu_s[k] = cpu2 - cpu1
        if progress is not None and t + h >= next_progress - 1e-9:
            progress(t + h, t_end)
            next_progress += 1.0

    out = RunResult({c: buf[:row, j].copy() for j, c in enumerate(columns)})
    out.meta = {
        "scenario": getattr(scenario, "name", str(scenario)),
        "controller": getattr(controller_cfg, "name", "plant_only") if coupled else "plant_only",
        "dt": dt,
        "t_end": t_end,
        "stopped_at": stopped_at,
        "wall_s": _time.perf_counter() - wall0,
        "plant_params": p_params,
        "controller_params": c_params,
        "plant_messages": list(plant.messages),
        "controller_messages": list(ctrl.messages) if ctrl is not None else [],
        "plant_outputs": plant_out_names,
        "controller_outputs": ctrl_out_names,
    }
    return out


def fmu_defaults(fmu_path: str | Path) -> dict[str, object]:
    """Declared start values of an FMU's parameters, by name (typed)."""
    _, md = unpack(fmu_path)
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.start is not None:
            out[v.name] = _typed(v.type, v.start)
    return out
