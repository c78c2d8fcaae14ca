"""Run-time behaviour of both FMUs at the FMI C boundary (the FMI requirements), through fmpy's
FMU2Slave and the raw ctypes functions it loads (so error statuses come back as numbers instead
of exceptions, and NULL pointers can be passed as `None`).

Every case runs in a child Python process (this file, run as a script), so a segmentation
fault or an abort inside an FMU fails that one test, with the signal in the message, instead of
killing pytest. A case passes when the child exits 0.

Conventions checked in every case: a call that is refused returns fmi2Error and sends at least
one message through the importer's logger callback, and is a *refusal*, not a model failure: the
message does not put the instance into the error state, no output changed, and the instance is
still in the state it was in, so the next valid call of that state succeeds WITHOUT fmi2Reset
(`continues`: a step-complete instance steps on from its time, an instance in initialization mode
exits it, an instantiated one is set up and initialized). Afterwards it can also be reset and run
again (`recovers`). A model failure (fmi2Error with the instance in the error state, e.g. a step the
model cannot take) fails these checks even though it returns fmi2Error with a message.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
from ctypes import byref, c_double, c_int, c_size_t, c_uint, c_void_p

# -------------------------------------------------------------------------------------------
# Child side: the harness and the cases. Imported by the child only (and by pytest, which
# only needs the case names).

fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending = range(6)
fmi2CoSimulation = 1
STATUS_NAME = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
H = 0.01  # communication step, as in the coupled runs
CHILD_TIMEOUT_S = 300  # one case in its process; the slowest takes a few seconds

# Parameters that make a short run exercise the dynamics (and the sensor-noise generator, so
# that state save/restore must carry the random-number state). Unknown names are skipped here;
# the validation tests report missing names.
RUN_PARAMS = {
    "TruckPlant": {
        "wind_profile": 1, "wind_t0": 0.05, "wind_v0": 220 / 3.6,
        "noise_power_roll_rate": 1e-6, "noise_power_roll_angle": 1e-6,
        "noise_sample_time": 0.01, "seed": 7,
    },
    "RolloverController": {},
}


def controller_inputs(k: int) -> dict[str, float]:
    """A deterministic, plausible measurement history for the controller (55 km/h, a roll and
    yaw transient), so the observer and the MPC have something to do."""
    t = k * H
    return {
        "roll_rate_meas": 0.05 * math.sin(2.0 * t),
        "roll_angle_meas": 0.02 * (1.0 - math.cos(2.0 * t)),
        "yaw_rate_meas": 0.03 * math.sin(1.3 * t),
        "lateral_acceleration_meas": 1.5 * math.sin(1.3 * t),
        "Y_meas": 0.1 * t,
        "heading_meas": 0.01 * t,
        "vx": 55 / 3.6,
        "delta_f_driver": 0.0,
        "Y_ref": 0.0,
    }


def plant_inputs(k: int) -> dict[str, float]:
    t = k * H
    return {"delta_f": 0.02 * math.sin(3.0 * t), "delta_r": 0.0, "brake_torque_rl": 0.0,
            "brake_torque_rr": 0.0, "wind_speed": 0.0, "road_bank": 0.0}


INPUTS = {"TruckPlant": plant_inputs, "RolloverController": controller_inputs}


from truckroll.callbacks import make_callbacks  # noqa: E402  (no fmpy logger proxy: see there)


class Messages(list):
    """(status, category, message) tuples from the logger callback."""

    def since(self, n: int) -> list:
        return self[n:]


class Fmu:
    """One extracted FMU (one shared library) and helpers around its raw C functions."""

    def __init__(self, path: str):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.path = path
        self.md = read_model_description(path)
        self.name = self.md.coSimulation.modelIdentifier
        self.unzip = extract(path, unzipdir=tempfile.mkdtemp(prefix="fmi-behaviour-"))
        self.FMU2Slave = FMU2Slave
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        outs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.out_real = [v.valueReference for v in outs if v.type == "Real"]
        self.out_int = [v.valueReference for v in outs if v.type in ("Integer", "Enumeration")]
        self.out_bool = [v.valueReference for v in outs if v.type == "Boolean"]
        # Wall-clock outputs differ between identical runs by nature.
        self.out_real_det = [v.valueReference for v in outs
                             if v.type == "Real" and v.name != "solve_time"]
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.real_inputs = [n for n in self.inputs if self.vars[n].type == "Real"]

    def close(self):
        shutil.rmtree(self.unzip, ignore_errors=True)


#: lifecycle state after an fmi2OK/fmi2Warning of each tracked call (FMI 2.0 sec. 4.2.4)
_MODE_AFTER = {
    "fmi2SetupExperiment": "setup",
    "fmi2EnterInitializationMode": "init",
    "fmi2ExitInitializationMode": "step",
    "fmi2DoStep": "step",
    "fmi2SetFMUstate": None,  # keeps the mode
    "fmi2Terminate": "terminated",
    "fmi2Reset": "instantiated",
}


class _TrackedRaw:
    """The FMU's ctypes functions; the lifecycle calls on this instance's component update
    `inst.mode` when they succeed, so that `continues` knows which call must work next."""

    def __init__(self, dll, inst):
        self._dll = dll
        self._inst = inst

    def __getattr__(self, name):
        f = getattr(self._dll, name)
        if name not in _MODE_AFTER:
            return f
        inst = self._inst

        def call(*args):
            st = f(*args)
            if st <= fmi2Warning and args and args[0] is not None and args[0] == inst.c:
                mode = _MODE_AFTER[name]
                if mode is not None:
                    inst.mode = mode
            return st

        return call


class Instance:
    """An fmi2Component with its own logger; `raw.fmi2X(...)` returns the status number."""

    def __init__(self, fmu: Fmu, name: str = "inst", guid: str | None = None,
                 logging_on: bool = True, fmu_type: int = fmi2CoSimulation,
                 resource: bytes | None | str = "default"):
        self.fmu = fmu
        self.slave = fmu.FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.unzip,
                                   modelIdentifier=fmu.name, instanceName=name)
        self.raw = _TrackedRaw(self.slave.dll, self)
        self.log = Messages()
        self.mode = "instantiated"  # lifecycle state, kept by _TrackedRaw from the OK calls

        cb = make_callbacks(self.log)
        self.callbacks = cb  # keep alive
        if resource == "default":
            from pathlib import Path
            resource = Path(fmu.unzip, "resources").as_uri().encode()
        g = fmu.md.guid if guid is None else guid
        self.c = self.raw.fmi2Instantiate(name.encode(), fmu_type, g.encode(), resource,
                                          byref(cb), 0, int(logging_on))

    # --- life cycle ---------------------------------------------------------------------------
    def start(self, params: dict | None = None, in_init: dict | None = None):
        """setupExperiment(0) + parameters + initialization; raises on any refusal."""
        ok(self, self.raw.fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), "SetupExperiment")
        self.set_values(RUN_PARAMS[self.fmu.name] if params is None else params)
        ok(self, self.raw.fmi2EnterInitializationMode(self.c), "EnterInitializationMode")
        self.set_values(in_init or {})
        ok(self, self.raw.fmi2ExitInitializationMode(self.c), "ExitInitializationMode")
        self.t = 0.0
        self.k = 0
        return self

    def free(self):
        if self.c:
            self.raw.fmi2FreeInstance(self.c)
            self.c = None

    # --- values -------------------------------------------------------------------------------
    def set_values(self, values: dict):
        for name, value in values.items():
            if name not in self.fmu.vars:
                continue
            v = self.fmu.vars[name]
            vr = (c_uint * 1)(v.valueReference)
            if v.type == "Real":
                st = self.raw.fmi2SetReal(self.c, vr, 1, (c_double * 1)(value))
            elif v.type == "Boolean":
                st = self.raw.fmi2SetBoolean(self.c, vr, 1, (c_int * 1)(int(bool(value))))
            else:
                st = self.raw.fmi2SetInteger(self.c, vr, 1, (c_int * 1)(int(value)))
            ok(self, st, f"set {name}={value}")

    def set_real(self, name: str, value: float) -> int:
        vr = (c_uint * 1)(self.fmu.vr[name])
        return self.raw.fmi2SetReal(self.c, vr, 1, (c_double * 1)(value))

    def get_reals(self, vrs: list[int]) -> tuple[int, list[float]]:
        arr = (c_double * len(vrs))()
        st = self.raw.fmi2GetReal(self.c, (c_uint * len(vrs))(*vrs), len(vrs), arr)
        return st, list(arr)

    def get_real(self, name: str) -> float:
        st, v = self.get_reals([self.fmu.vr[name]])
        ok(self, st, f"get {name}")
        return v[0]

    def outputs(self, deterministic: bool = True) -> tuple:
        """Every output value (Real, Integer, Boolean), as exact bit patterns for Reals."""
        reals = self.fmu.out_real_det if deterministic else self.fmu.out_real
        st, r = self.get_reals(reals)
        ok(self, st, "GetReal(outputs)")
        n_i, n_b = len(self.fmu.out_int), len(self.fmu.out_bool)
        ints = (c_int * max(n_i, 1))()
        bools = (c_int * max(n_b, 1))()
        if n_i:
            ok(self, self.raw.fmi2GetInteger(self.c, (c_uint * n_i)(*self.fmu.out_int), n_i, ints),
               "GetInteger(outputs)")
        if n_b:
            ok(self, self.raw.fmi2GetBoolean(self.c, (c_uint * n_b)(*self.fmu.out_bool), n_b,
                                             bools), "GetBoolean(outputs)")
        return (tuple(struct.pack("<d", x) for x in r), tuple(ints[:n_i]), tuple(bools[:n_b]))

    def assert_outputs_finite(self):
        """If the FMU hands out its outputs at all, none is NaN/inf."""
        st, r = self.get_reals(self.fmu.out_real)
        if st <= fmi2Warning:
            bad = [n for n, x in zip(self.out_names(), r) if not math.isfinite(x)]
            assert not bad, f"{self.fmu.name}: non-finite outputs {bad}"
        return st

    def out_names(self):
        by_vr = {v.valueReference: v.name for v in self.fmu.md.modelVariables
                 if v.type == "Real"}
        return [by_vr[vr] for vr in self.fmu.out_real]

    # --- stepping -----------------------------------------------------------------------------
    def step(self, n: int = 1, record: bool = False) -> list:
        rows = []
        inputs = INPUTS[self.fmu.name]
        for _ in range(n):
            self.set_values({k: v for k, v in inputs(self.k).items() if k in self.fmu.inputs})
            ok(self, self.raw.fmi2DoStep(self.c, self.k * H, H, 1), f"DoStep k={self.k}")
            self.k += 1
            self.t = self.k * H
            if record:
                rows.append(self.outputs())
        return rows


def ok(inst: Instance, status: int, what: str):
    if status > fmi2Warning:
        msgs = "\n".join(m for _, _, m in inst.log[-5:])
        raise AssertionError(f"{inst.fmu.name}: {what} returned {STATUS_NAME[status]}; "
                             f"last messages:\n{msgs}")


#: what fmi2/src/instance.rs logs when a model failure (not a refusal) ends in the error state
MODEL_FAILURE_MARK = "error state"


def refused(inst: Instance, status: int, what: str, n_before: int):
    """The call returned fmi2Error and logged at least one message, and it was a refusal: no
    message says the instance went to the error state (a model failure)."""
    new = inst.log.since(n_before)
    assert status == fmi2Error, (f"{inst.fmu.name}: {what} returned {STATUS_NAME[status]} "
                                 f"(want Error); messages: {new}")
    assert new, f"{inst.fmu.name}: {what} returned Error but logged nothing"
    assert all(m.strip() and m.strip() != "%s" for _, _, m in new), f"unformatted: {new}"
    failed = [m for _, _, m in new if MODEL_FAILURE_MARK in m.lower()]
    assert not failed, (f"{inst.fmu.name}: {what} was not refused: the model failed and the "
                        f"instance went to the error state: {failed}")


def _readable_outputs(inst: Instance):
    """Every Real output's bits, or None where the instance does not hand them out."""
    if not inst.c:
        return None
    st, r = inst.get_reals(inst.fmu.out_real_det)
    return tuple(struct.pack("<d", x) for x in r) if st == fmi2OK else None


def expect_refused(inst: Instance, what: str, call):
    n = len(inst.log)
    before = _readable_outputs(inst)
    mode = inst.mode
    st = call()
    refused(inst, st, what, n)
    inst.assert_outputs_finite()
    after = _readable_outputs(inst)
    if before is not None and after is not None:
        assert after == before, f"{inst.fmu.name}: refused {what} changed an output"
    assert inst.mode == mode, f"{inst.fmu.name}: refused {what} changed the mode {mode} -> {inst.mode}"
    return st


def last_time(inst: Instance) -> float:
    """The instance's own time (fmi2GetRealStatus(fmi2LastSuccessfulTime))."""
    r = c_double(math.nan)
    ok(inst, inst.raw.fmi2GetRealStatus(inst.c, 2, byref(r)), "GetRealStatus(LastSuccessfulTime)")
    assert math.isfinite(r.value), r.value
    return r.value


def continues(inst: Instance, steps: int = 3):
    """After a refusal, WITHOUT fmi2Reset: the instance is still in its state, so the next valid
    call of that state succeeds, and then it runs on (steps from its own time, outputs finite)."""
    mode = inst.mode
    if mode == "terminated":
        st, _ = inst.get_reals(inst.fmu.out_real_det)
        ok(inst, st, "GetReal after a refusal in the terminated state")
        return
    if mode == "instantiated":
        ok(inst, inst.raw.fmi2SetupExperiment(inst.c, 0, 0.0, 0.0, 0, 0.0),
           "SetupExperiment after a refusal (no reset)")
    if mode in ("instantiated", "setup"):
        ok(inst, inst.raw.fmi2EnterInitializationMode(inst.c),
           "EnterInitializationMode after a refusal (no reset)")
    if mode in ("instantiated", "setup", "init"):
        ok(inst, inst.raw.fmi2ExitInitializationMode(inst.c),
           "ExitInitializationMode after a refusal (no reset)")
    t = last_time(inst) if mode == "step" else 0.0
    inputs = INPUTS[inst.fmu.name]
    for j in range(steps):
        inst.set_values({k: v for k, v in inputs(j).items() if k in inst.fmu.inputs})
        ok(inst, inst.raw.fmi2DoStep(inst.c, t, H, 1),
           f"DoStep(t={t:.4g}) after a refusal in mode {mode} (no reset)")
        t += H
    assert abs(last_time(inst) - t) <= 1e-9 * max(1.0, t), "the step after a refusal did not advance the time"
    assert inst.assert_outputs_finite() == fmi2OK


def recovers(inst: Instance, steps: int = 3):
    """After a refusal: the instance goes on without a reset (`continues`); then reset and a new
    run work and give finite outputs."""
    continues(inst, steps)
    assert inst.raw.fmi2Reset(inst.c) == fmi2OK, inst.log[-3:]
    inst.start()
    inst.step(steps)
    assert inst.assert_outputs_finite() == fmi2OK


def fresh_with(fmu: Fmu, params: dict) -> Instance:
    inst = Instance(fmu)
    assert inst.c, f"{fmu.name}: instantiation failed: {inst.log}"
    return inst.start(params)


def fresh(fmu: Fmu, steps: int = 5) -> Instance:
    inst = Instance(fmu)
    assert inst.c, f"{fmu.name}: instantiation failed: {inst.log}"
    inst.start()
    inst.step(steps)
    return inst


# --- the cases --------------------------------------------------------------------------------

def case_instantiate_rejects_bad_arguments(fmu: Fmu):
    bad_guid = Instance(fmu, guid="{00000000-0000-0000-0000-000000000000}")
    assert not bad_guid.c, "a wrong GUID was accepted"
    assert any("guid" in m.lower() for _, _, m in bad_guid.log), bad_guid.log

    me = Instance(fmu, fmu_type=0)
    assert not me.c, "fmi2ModelExchange accepted by a co-simulation-only FMU"
    assert me.log, "ModelExchange refusal not logged"

    empty = Instance(fmu, guid="")
    assert not empty.c and empty.log

    noname = Instance(fmu)
    noname.free()
    c = noname.raw.fmi2Instantiate(None, fmi2CoSimulation, fmu.md.guid.encode(), None,
                                   byref(noname.callbacks), 0, 1)
    assert not c, "NULL instanceName accepted"
    assert noname.log

    # A missing resourceLocation is accepted (these FMUs need no resources; FMI 3.0 passes NULL
    # for an FMU without resources/, and so does fmusim 0.8 for FMI 2.0), and the instance works.
    nores = Instance(fmu, resource=None)
    assert nores.c, f"NULL resourceLocation refused: {nores.log}"
    nores.start()
    nores.step(3)
    nores.assert_outputs_finite()
    nores.free()

    # NULL callback struct: refused (nothing to log to), no crash.
    c = noname.raw.fmi2Instantiate(b"x", fmi2CoSimulation, fmu.md.guid.encode(), None, None,
                                   0, 1)
    if c:
        noname.raw.fmi2FreeInstance(c)


def case_calls_in_the_wrong_state(fmu: Fmu):
    inst = Instance(fmu)
    assert inst.c
    # Instantiated: no stepping, no exit before enter.
    expect_refused(inst, "DoStep before initialization",
                   lambda: inst.raw.fmi2DoStep(inst.c, 0.0, H, 1))
    recovers(inst)

    inst2 = Instance(fmu)
    expect_refused(inst2, "ExitInitializationMode before Enter",
                   lambda: inst2.raw.fmi2ExitInitializationMode(inst2.c))
    recovers(inst2)

    # Initialization mode: no stepping, no second enter.
    inst3 = Instance(fmu)
    ok(inst3, inst3.raw.fmi2SetupExperiment(inst3.c, 0, 0.0, 0.0, 0, 0.0), "setup")
    ok(inst3, inst3.raw.fmi2EnterInitializationMode(inst3.c), "enter")
    expect_refused(inst3, "DoStep in initialization mode",
                   lambda: inst3.raw.fmi2DoStep(inst3.c, 0.0, H, 1))
    recovers(inst3)

    inst4 = Instance(fmu)
    ok(inst4, inst4.raw.fmi2SetupExperiment(inst4.c, 0, 0.0, 0.0, 0, 0.0), "setup")
    ok(inst4, inst4.raw.fmi2EnterInitializationMode(inst4.c), "enter")
    expect_refused(inst4, "EnterInitializationMode twice",
                   lambda: inst4.raw.fmi2EnterInitializationMode(inst4.c))
    recovers(inst4)

    # Step complete: no setup experiment, no (re-)initialization.
    inst5 = fresh(fmu)
    expect_refused(inst5, "SetupExperiment after initialization",
                   lambda: inst5.raw.fmi2SetupExperiment(inst5.c, 0, 0.0, 0.0, 0, 0.0))
    recovers(inst5)
    inst6 = fresh(fmu)
    expect_refused(inst6, "EnterInitializationMode after initialization",
                   lambda: inst6.raw.fmi2EnterInitializationMode(inst6.c))
    recovers(inst6)

    # Terminated: no more steps.
    inst7 = fresh(fmu)
    ok(inst7, inst7.raw.fmi2Terminate(inst7.c), "Terminate")
    expect_refused(inst7, "DoStep after Terminate",
                   lambda: inst7.raw.fmi2DoStep(inst7.c, inst7.t, H, 1))
    recovers(inst7)
    for i in (inst, inst2, inst3, inst4, inst5, inst6, inst7):
        i.free()


def case_null_pointers(fmu: Fmu):
    vr1 = (c_uint * 1)(fmu.out_real[0])
    val1 = (c_double * 1)()
    int1 = (c_int * 1)()
    checks = [
        ("GetReal(vr=NULL)", lambda i: i.raw.fmi2GetReal(i.c, None, 1, val1)),
        ("GetReal(value=NULL)", lambda i: i.raw.fmi2GetReal(i.c, vr1, 1, None)),
        ("SetReal(vr=NULL)", lambda i: i.raw.fmi2SetReal(i.c, None, 1, val1)),
        ("SetReal(value=NULL)", lambda i: i.raw.fmi2SetReal(
            i.c, (c_uint * 1)(fmu.vr[fmu.real_inputs[0]]), 1, None)),
        ("GetInteger(NULL, NULL)", lambda i: i.raw.fmi2GetInteger(i.c, None, 1, None)),
        ("SetInteger(NULL, NULL)", lambda i: i.raw.fmi2SetInteger(i.c, None, 1, None)),
        ("GetBoolean(NULL, NULL)", lambda i: i.raw.fmi2GetBoolean(i.c, None, 1, None)),
        ("SetBoolean(NULL, NULL)", lambda i: i.raw.fmi2SetBoolean(i.c, None, 1, None)),
        ("GetString(NULL, NULL)", lambda i: i.raw.fmi2GetString(i.c, None, 1, None)),
        ("SetString(NULL, NULL)", lambda i: i.raw.fmi2SetString(i.c, None, 1, None)),
        ("GetFMUstate(NULL)", lambda i: i.raw.fmi2GetFMUstate(i.c, None)),
        ("DeSerializeFMUstate(NULL bytes)", lambda i: i.raw.fmi2DeSerializeFMUstate(
            i.c, None, 64, byref(c_void_p()))),
        ("GetStatus(value=NULL)", lambda i: i.raw.fmi2GetStatus(i.c, 0, None)),
        ("GetRealStatus(value=NULL)", lambda i: i.raw.fmi2GetRealStatus(i.c, 2, None)),
    ]
    for what, call in checks:
        inst = fresh(fmu)
        expect_refused(inst, what, lambda: call(inst))
        recovers(inst)
        inst.free()

    # SerializedFMUstateSize with a NULL size pointer, and SetFMUstate(NULL).
    inst = fresh(fmu)
    s = c_void_p()
    ok(inst, inst.raw.fmi2GetFMUstate(inst.c, byref(s)), "GetFMUstate")
    expect_refused(inst, "SerializedFMUstateSize(size=NULL)",
                   lambda: inst.raw.fmi2SerializedFMUstateSize(inst.c, s, None))
    recovers(inst)
    expect_refused(inst, "SetFMUstate(NULL)", lambda: inst.raw.fmi2SetFMUstate(inst.c, None))
    recovers(inst)
    inst.raw.fmi2FreeFMUstate(inst.c, byref(s))
    inst.free()

    # nvr = 0 with NULL arrays is an empty request: must not crash (OK or a refusal).
    inst = fresh(fmu)
    for f in ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2GetBoolean"):
        assert getattr(inst.raw, f)(inst.c, None, 0, None) in (fmi2OK, fmi2Error)
    inst.free()

    # A NULL component: nothing to log to, must return an error and not crash.
    raw = Instance(fmu).raw
    assert raw.fmi2DoStep(None, 0.0, H, 1) == fmi2Error
    assert raw.fmi2GetReal(None, vr1, 1, val1) == fmi2Error
    assert raw.fmi2SetInteger(None, None, 1, int1) == fmi2Error
    assert raw.fmi2Reset(None) == fmi2Error
    assert raw.fmi2Terminate(None) == fmi2Error
    raw.fmi2FreeInstance(None)


def case_unknown_value_references(fmu: Fmu):
    known = {v.valueReference for v in fmu.md.modelVariables}
    unknown = max(known) + 1000
    real_vr = fmu.out_real[0]
    checks = [
        ("GetReal(unknown vr)", lambda i: i.raw.fmi2GetReal(
            i.c, (c_uint * 1)(unknown), 1, (c_double * 1)())),
        ("SetReal(unknown vr)", lambda i: i.raw.fmi2SetReal(
            i.c, (c_uint * 1)(unknown), 1, (c_double * 1)(1.0))),
        ("GetInteger(unknown vr)", lambda i: i.raw.fmi2GetInteger(
            i.c, (c_uint * 1)(unknown), 1, (c_int * 1)())),
        ("GetBoolean(unknown vr)", lambda i: i.raw.fmi2GetBoolean(
            i.c, (c_uint * 1)(unknown), 1, (c_int * 1)())),
        ("GetInteger(vr of a Real)", lambda i: i.raw.fmi2GetInteger(
            i.c, (c_uint * 1)(real_vr), 1, (c_int * 1)())),
        ("SetReal(an output)", lambda i: i.raw.fmi2SetReal(
            i.c, (c_uint * 1)(real_vr), 1, (c_double * 1)(0.5))),
        ("GetReal(one good, one unknown vr)", lambda i: i.raw.fmi2GetReal(
            i.c, (c_uint * 2)(real_vr, unknown), 2, (c_double * 2)())),
        ("GetReal(vr = 0xFFFFFFFF)", lambda i: i.raw.fmi2GetReal(
            i.c, (c_uint * 1)(0xFFFFFFFF), 1, (c_double * 1)())),
    ]
    for what, call in checks:
        inst = fresh(fmu)
        before = inst.get_reals(fmu.out_real_det)[1]
        expect_refused(inst, what, lambda: call(inst))
        if what == "SetReal(an output)":
            st, after = inst.get_reals(fmu.out_real_det)
            if st == fmi2OK:
                assert after == before, "a refused SetReal changed an output"
        recovers(inst)
        inst.free()


def case_nonfinite_inputs(fmu: Fmu):
    for name in fmu.real_inputs:
        for bad in (math.nan, math.inf, -math.inf):
            inst = fresh(fmu)
            old = inst.get_real(name)
            expect_refused(inst, f"SetReal({name}={bad})", lambda: inst.set_real(name, bad))
            st, v = inst.get_reals([fmu.vr[name]])
            if st == fmi2OK:
                assert v[0] == old, f"{name}: refused value stored ({v[0]})"
            recovers(inst)
            inst.free()
    # A non-finite parameter before initialization.
    param = next(v.name for v in fmu.md.modelVariables
                 if v.causality == "parameter" and v.type == "Real")
    inst = Instance(fmu)
    ok(inst, inst.raw.fmi2SetupExperiment(inst.c, 0, 0.0, 0.0, 0, 0.0), "setup")
    expect_refused(inst, f"SetReal({param}=nan) before init", lambda: inst.set_real(param, math.nan))
    recovers(inst)
    inst.free()


def case_bad_step_sizes_and_communication_points(fmu: Fmu):
    bad = [
        ("DoStep(h=0)", lambda i: i.raw.fmi2DoStep(i.c, i.t, 0.0, 1)),
        ("DoStep(h<0)", lambda i: i.raw.fmi2DoStep(i.c, i.t, -H, 1)),
        ("DoStep(h=nan)", lambda i: i.raw.fmi2DoStep(i.c, i.t, math.nan, 1)),
        ("DoStep(h=inf)", lambda i: i.raw.fmi2DoStep(i.c, i.t, math.inf, 1)),
        ("DoStep(t ahead)", lambda i: i.raw.fmi2DoStep(i.c, i.t + 0.5, H, 1)),
        ("DoStep(t behind)", lambda i: i.raw.fmi2DoStep(i.c, i.t - 3 * H, H, 1)),
        ("DoStep(t=nan)", lambda i: i.raw.fmi2DoStep(i.c, math.nan, H, 1)),
    ]
    for what, call in bad:
        inst = fresh(fmu, steps=5)
        expect_refused(inst, what, lambda: call(inst))
        recovers(inst)
        inst.free()
    # A variable step size is declared (canHandleVariableCommunicationStepSize): accepted.
    inst = fresh(fmu, steps=2)
    t = inst.t
    for h in (0.003, 0.02, 0.0101):
        ok(inst, inst.raw.fmi2DoStep(inst.c, t, h, 1), f"DoStep(h={h})")
        t += h
    assert inst.assert_outputs_finite() == fmi2OK
    inst.free()


def case_unsupported_functions(fmu: Fmu):
    vr = (c_uint * 1)(fmu.out_real[0])
    order = (c_int * 1)(1)
    val = (c_double * 1)()
    checks = [
        ("SetRealInputDerivatives", lambda i: i.raw.fmi2SetRealInputDerivatives(
            i.c, (c_uint * 1)(fmu.vr[fmu.real_inputs[0]]), 1, order, (c_double * 1)(0.0))),
        ("GetRealOutputDerivatives", lambda i: i.raw.fmi2GetRealOutputDerivatives(
            i.c, vr, 1, order, val)),
        ("GetDirectionalDerivative", lambda i: i.raw.fmi2GetDirectionalDerivative(
            i.c, vr, 1, (c_uint * 1)(fmu.vr[fmu.real_inputs[0]]), 1, (c_double * 1)(1.0), val)),
    ]
    for what, call in checks:
        inst = fresh(fmu)
        expect_refused(inst, what, lambda: call(inst))
        recovers(inst)
        inst.free()
    # The status family must answer without crashing (values, when given, are sane).
    inst = fresh(fmu)
    st = c_int(-1)
    r = c_double(math.nan)
    i_ = c_int(0)
    b = c_int(0)
    s = ctypes.c_char_p()
    inst.raw.fmi2GetStatus(inst.c, 0, byref(st))
    if inst.raw.fmi2GetRealStatus(inst.c, 2, byref(r)) == fmi2OK:
        assert math.isfinite(r.value) and abs(r.value - inst.t) < 1e-9, r.value
    inst.raw.fmi2GetIntegerStatus(inst.c, 0, byref(i_))
    inst.raw.fmi2GetBooleanStatus(inst.c, 3, byref(b))
    inst.raw.fmi2GetStringStatus(inst.c, 1, byref(s))
    inst.raw.fmi2CancelStep(inst.c)
    inst.free()


def case_debug_logging(fmu: Fmu):
    # loggingOn = false: a normal run sends no messages; an error is still reported.
    quiet = Instance(fmu, logging_on=False)
    quiet.start()
    quiet.step(5)
    assert not [m for m in quiet.log if m[0] < fmi2Error], f"loggingOn=false: {quiet.log}"
    n = len(quiet.log)
    st = quiet.set_real(fmu.real_inputs[0], math.nan)
    assert st == fmi2Error and quiet.log.since(n), "errors must be reported even when quiet"
    quiet.free()
    # loggingOn = true: the life cycle is reported (category logEvents).
    loud = fresh(fmu)
    assert [m for m in loud.log if m[0] == fmi2OK], "loggingOn=true: no messages at all"
    loud.free()

    inst = fresh(fmu)
    cats = (ctypes.c_char_p * 1)(b"noSuchCategory")
    n = len(inst.log)
    st = inst.raw.fmi2SetDebugLogging(inst.c, 1, 1, cats)
    assert st in (fmi2Warning, fmi2Error), f"unknown log category accepted ({STATUS_NAME[st]})"
    assert inst.log.since(n), "unknown log category refused without a message"
    inst.free()
    inst = fresh(fmu)
    declared = [c.name.encode() for c in fmu.md.logCategories]
    assert declared, "no log categories declared"
    arr = (ctypes.c_char_p * len(declared))(*declared)
    ok(inst, inst.raw.fmi2SetDebugLogging(inst.c, 1, len(declared), arr), "SetDebugLogging")
    ok(inst, inst.raw.fmi2SetDebugLogging(inst.c, 0, 0, None), "SetDebugLogging(off)")
    inst.free()


def case_fixed_parameter_after_initialization(fmu: Fmu):
    fixed = [v for v in fmu.md.modelVariables
             if v.causality == "parameter" and v.variability == "fixed" and v.type == "Real"]
    assert fixed, "no fixed Real parameter"
    for v in fixed[:5]:
        inst = fresh(fmu)
        old = inst.get_real(v.name)
        expect_refused(inst, f"SetReal(fixed {v.name}) after initialization",
                       lambda: inst.set_real(v.name, old * 1.01 + 0.001))
        st, now = inst.get_reals([v.valueReference])
        if st == fmi2OK:
            assert now[0] == old, f"{v.name} changed to {now[0]} by a refused call"
        recovers(inst)
        inst.free()
    # Allowed in initialization mode.
    inst = Instance(fmu)
    ok(inst, inst.raw.fmi2SetupExperiment(inst.c, 0, 0.0, 0.0, 0, 0.0), "setup")
    ok(inst, inst.raw.fmi2EnterInitializationMode(inst.c), "enter")
    v = fixed[0]
    start = float(v.start)
    ok(inst, inst.set_real(v.name, start), f"SetReal({v.name}) in initialization mode")
    inst.free()


def case_fmu_state_replay(fmu: Fmu):
    inst = fresh(fmu, steps=20)
    s = c_void_p()
    ok(inst, inst.raw.fmi2GetFMUstate(inst.c, byref(s)), "GetFMUstate")
    k0 = inst.k
    a = inst.step(60, record=True)
    ok(inst, inst.raw.fmi2SetFMUstate(inst.c, s), "SetFMUstate")
    inst.k = k0
    b = inst.step(60, record=True)
    assert a == b, "set FMU state: replay differs"

    # Serialize, then deserialize into the same and into another instance.
    size = c_size_t()
    ok(inst, inst.raw.fmi2SerializedFMUstateSize(inst.c, s, byref(size)), "SerializedSize")
    assert size.value > 0
    buf = ctypes.create_string_buffer(size.value)
    ok(inst, inst.raw.fmi2SerializeFMUstate(inst.c, s, buf, size), "Serialize")
    blob = buf.raw
    ok(inst, inst.raw.fmi2FreeFMUstate(inst.c, byref(s)), "FreeFMUstate")
    assert s.value is None, "FreeFMUstate did not set the pointer to NULL"

    for target in ("same", "other"):
        t = inst if target == "same" else fresh(fmu, steps=3)
        s2 = c_void_p()
        ok(t, t.raw.fmi2DeSerializeFMUstate(t.c, ctypes.create_string_buffer(blob, len(blob)),
                                            len(blob), byref(s2)), "DeSerialize")
        ok(t, t.raw.fmi2SetFMUstate(t.c, s2), "SetFMUstate(deserialized)")
        t.k = k0
        c = t.step(60, record=True)
        assert c == a, f"deserialized state ({target} instance): replay differs"
        # Serializing the restored state gives the same bytes.
        size2 = c_size_t()
        ok(t, t.raw.fmi2SerializedFMUstateSize(t.c, s2, byref(size2)), "size")
        buf2 = ctypes.create_string_buffer(size2.value)
        ok(t, t.raw.fmi2SerializeFMUstate(t.c, s2, buf2, size2), "Serialize again")
        assert buf2.raw == blob, "serialize(deserialize(bytes)) != bytes"
        t.raw.fmi2FreeFMUstate(t.c, byref(s2))
        if t is not inst:
            t.free()

    # Corrupted, truncated, empty, foreign bytes: refused with a message, nothing changed.
    import random

    rng = random.Random(1)
    corrupt = []
    for pos in (len(blob) // 2, len(blob) - 1, 0, 8, rng.randrange(len(blob))):
        b2 = bytearray(blob)
        b2[pos] ^= 0x5A
        corrupt.append((f"byte {pos} flipped", bytes(b2)))
    corrupt += [("truncated", blob[: len(blob) // 2]), ("one byte short", blob[:-1]),
                ("random", bytes(rng.randrange(256) for _ in range(len(blob)))),
                ("one byte", b"\x00"), ("extra byte", blob + b"\x00"),
                ("shorter than the header", blob[:24]), ("one byte short of a frame", blob[:31])]
    for what, data in corrupt:
        i = fresh(fmu, steps=4)
        before = i.outputs()
        s3 = c_void_p()
        expect_refused(i, f"DeSerializeFMUstate({what})",
                       lambda: i.raw.fmi2DeSerializeFMUstate(
                           i.c, ctypes.create_string_buffer(data, len(data)), len(data),
                           byref(s3)))
        assert s3.value is None, f"{what}: a state was handed out for refused bytes"
        st, _ = i.get_reals(fmu.out_real_det)
        if st == fmi2OK:
            assert i.outputs() == before, f"{what}: refused bytes changed the instance"
        recovers(i)
        i.free()
    inst.free()


def case_reset_then_rerun(fmu: Fmu):
    inst = fresh(fmu, steps=0)
    a = inst.step(80, record=True)
    ok(inst, inst.raw.fmi2Reset(inst.c), "Reset")
    inst.start()
    b = inst.step(80, record=True)
    assert a == b, "reset + rerun differs from the first run"
    ok(inst, inst.raw.fmi2Terminate(inst.c), "Terminate")
    ok(inst, inst.raw.fmi2Reset(inst.c), "Reset after Terminate")
    inst.start()
    c = inst.step(80, record=True)
    assert a == c, "terminate + reset + rerun differs"
    other = fresh(fmu, steps=0)
    assert other.step(80, record=True) == a, "a new instance differs from the first run"
    inst.free()
    other.free()


# Different set-ups per instance, so that state shared between instances (a static, a
# cache keyed on the wrong thing) shows up as a difference.
VARIANTS = {
    "TruckPlant": [{**RUN_PARAMS["TruckPlant"], "wind_v0": v, "seed": s}
                   for v, s in ((220 / 3.6, 7), (30.0, 8), (45.0, 9), (10.0, 10))],
    "RolloverController": [{"controller": c, "actuation": a}
                           for c, a in ((2, 1), (1, 1), (2, 2), (1, 2))],
}


def case_instances_and_threads(fmu: Fmu):
    n_steps = 150
    variants = VARIANTS[fmu.name]

    def run_alone(params):
        x = fresh_with(fmu, params)
        rows = x.step(n_steps, record=True)
        x.free()
        return rows

    refs = [run_alone(p) for p in variants]
    assert len({tuple(r[-1][0]) for r in refs}) > 1, "the variants do not differ: weak test"
    assert run_alone(variants[0]) == refs[0], "the same run twice differs"

    # Interleaved in one thread, each instance with its own set-up.
    xs = [fresh_with(fmu, p) for p in variants]
    rows = [[] for _ in xs]
    for _ in range(n_steps):
        for i, x in enumerate(xs):
            rows[i] += x.step(1, record=True)
    for i, r in enumerate(rows):
        assert r == refs[i], f"interleaved instance {i} ({variants[i]}) differs from alone"
    for x in xs:
        x.free()

    # Concurrently from several threads (ctypes releases the GIL during the calls), twice
    # as many threads as cores, each with its own set-up.
    n_threads = 2 * len(variants)
    results: list = [None] * n_threads
    errors: list = []
    barrier = threading.Barrier(n_threads)

    def work(j):
        try:
            x = Instance(fmu, name=f"thread{j}")
            barrier.wait()
            x.start(variants[j % len(variants)])
            results[j] = x.step(n_steps, record=True)
            x.free()
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(f"thread {j}: {e!r}")

    threads = [threading.Thread(target=work, args=(j,)) for j in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors
    for j, r in enumerate(results):
        assert r == refs[j % len(variants)], f"thread {j} differs from the single-instance run"


CASES = {name[len("case_"):]: fn for name, fn in list(globals().items())
         if name.startswith("case_")}


def child_main(case: str, path: str) -> int:
    fmu = Fmu(path)
    try:
        CASES[case](fmu)
    finally:
        fmu.close()
    print(f"case {case} on {fmu.name}: ok")
    return 0


# -------------------------------------------------------------------------------------------
# Parent side: pytest.

if __name__ != "__main__":
    import pytest

    @pytest.mark.parametrize("case", sorted(CASES))
    @pytest.mark.parametrize("fmu_name", ["TruckPlant", "RolloverController"])
    def test_fmi_boundary(fmu_paths, child_env, fmu_name, case):
        try:
            proc = subprocess.run(
                [sys.executable, os.path.abspath(__file__), case, str(fmu_paths[fmu_name])],
                env=child_env, capture_output=True, text=True, timeout=CHILD_TIMEOUT_S)
        except subprocess.TimeoutExpired as e:
            pytest.fail(f"{fmu_name} {case}: HUNG (no exit within {CHILD_TIMEOUT_S} s)\n"
                        f"{(e.stderr or b'')[-3000:]!r}", pytrace=False)
        out = (proc.stdout[-3000:] + "\n" + proc.stderr[-6000:]).strip()
        if proc.returncode < 0:
            pytest.fail(f"{fmu_name} {case}: the process CRASHED with signal "
                        f"{-proc.returncode}\n{out}", pytrace=False)
        assert proc.returncode == 0, f"{fmu_name} {case}: exit {proc.returncode}\n{out}"


if __name__ == "__main__":
    sys.exit(child_main(sys.argv[1], sys.argv[2]))
