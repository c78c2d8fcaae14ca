"""The declared ModelStructure of both packaged FMUs against what their binaries do (through fmpy).

FMI 2.0 sec. 2.2.8: `ModelStructure/Outputs/Unknown@dependencies` lists the inputs an output
depends on directly (a changed input changes the output at the same communication point, without
a step); `ModelStructure/InitialUnknowns/Unknown@dependencies` the inputs and parameters an
output's value in Initialization Mode depends on; an absent attribute means "every known".

Oracle: the binaries themselves, perturbed one known at a time.
- Outputs: after a few steps of a disturbed run, each input is perturbed and every output is read
  back without stepping. An output that does not declare the input must keep its value bit for
  bit; one that declares it must move. (No output of either FMU declares an input: the outputs
  change only in fmi2DoStep.) That the perturbation is not dead is checked too: after one step
  from the same FMU state some output differs from the unperturbed step.
- InitialUnknowns: in Initialization Mode, under several parameter configurations (defaults;
  every profile and noise active at the start; other bank profiles), each input and parameter is
  perturbed on a fresh instance and every initial unknown is read. Undeclared: bit-identical.
  Declared: every declared input moves its Real unknown in at least one configuration (a Boolean
  flips only at a threshold); declared parameters that no configuration moves are printed (a
  structural dependency such as `speed_ki` through its `> 0` branch is not excited by a small
  perturbation), not failed.
- And the values read there are the initialized ones (checked against fmi2ExitInitializationMode
  and against the independent figures: the plant's initial speed is vx0 = 55 km/h and its static
  wheel loads sum to m g).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from fmpy.fmi2 import FMU2Slave

from truckroll import cosim

G = 9.81

#: plant configurations for the initial unknowns (on top of the defaults)
PLANT_CONFIGS = {
    "defaults": {},
    "all active at t0": {
        "wind_profile": 2, "wind_t0": -1.0, "wind_v0": 20.0, "wind_amp": 5.0, "wind_freq": 0.3,
        "bank_profile": 3, "bank_t0": -0.3, "bank_mean": 0.03, "bank_rate": 0.7,
        "driver_profile": 1, "driver_t0": 0.1, "driver_peak": 0.05, "driver_duration": 0.5,
        "noise_power_roll_rate": 1e-6, "noise_power_roll_angle": 1e-6, "noise_power_yaw_rate": 1e-6,
        "noise_power_lateral_acceleration": 1e-4, "noise_mean_roll_rate": 1e-3,
        "noise_mean_roll_angle": 1e-3, "noise_mean_yaw_rate": 1e-3, "noise_mean_lateral_acceleration": 1e-2,
        "wind_speed": 3.0, "road_bank": 0.02, "delta_f": 0.01, "brake_torque_rl": 100.0,
    },
    "random bank": {"bank_profile": 2, "bank_t0": -1.0, "bank_mean": 0.03, "bank_std": 0.02, "wind_profile": 1, "wind_t0": -1.0, "wind_v0": 15.0},
    "step bank": {"bank_profile": 1, "bank_t0": -0.5, "bank_mean": 0.05, "speed_hold": False},
}
# with rigid tyres the initial loads see the lateral forces (with compliant ones only the axle roll
# states, zero at the start, transfer load)
PLANT_CONFIGS["all active, rigid tyres"] = PLANT_CONFIGS["all active at t0"] | {"tyre_roll_compliance": False}
PLANT_CONFIGS["random bank, rigid tyres"] = PLANT_CONFIGS["random bank"] | {"tyre_roll_compliance": False}
PLANT_CONFIGS["step bank, rigid tyres, no axle delay"] = PLANT_CONFIGS["step bank"] | {"tyre_roll_compliance": False, "road_axle_delay": False}
# a drive torque at its limit from the start
PLANT_CONFIGS["saturated drive"] = {"drive_torque_max": 100.0}
CONTROLLER_CONFIGS = {"defaults": {}, "LQC, ARS+DBC": {"controller": 1, "actuation": 2, "vx": 15.0}}


@dataclass
class Fmu:
    inst: cosim.Instance  # the package's instance: set by name (unknown names are an error), typed reads
    md: object
    slave: FMU2Slave
    vars: dict  # fmpy's variables (start, min, max)

    def set(self, values: dict) -> None:
        self.inst.set(values)

    def read(self, names) -> dict:
        names = list(names)
        return dict(zip(names, self.inst.getter(names)()))

    def fresh_init_mode(self, config: dict) -> None:
        self.slave.reset()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.set(config)

    def value(self, name, config):
        """The known's value in `config` (its start value if the configuration leaves it)."""
        v = self.vars[name]
        if name in config:
            return config[name]
        conv = {"Real": float, "Integer": int, "Boolean": lambda s: s in (True, "true", "1")}[v.type]
        return conv(v.start)


def perturbed(v, x):
    """A nearby valid value of variable `v` (inside [min, max]; integers +-1; booleans flipped)."""
    if v.type == "Boolean":
        return not x
    lo = float(v.min) if v.min is not None else -math.inf
    hi = float(v.max) if v.max is not None else math.inf
    if v.type == "Integer":
        return x + 1 if x + 1 <= hi else x - 1
    d = 1e-3 * abs(x) if x != 0.0 else 1e-3 * min(1.0, (hi - lo) if math.isfinite(hi - lo) else 1.0)
    return x + d if x + d <= hi else x - d


def open_fmu(path) -> Fmu:
    inst = cosim.Instance(path, "structure")
    return Fmu(inst, inst.md, inst.fmu, {v.name: v for v in inst.md.modelVariables})


@pytest.fixture(scope="module", params=["TruckPlant", "RolloverController"])
def fmu(request, fmu_paths):
    f = open_fmu(fmu_paths[request.param])
    yield request.param, f
    f.slave.freeInstance()


def declared(unknowns):
    """{unknown name: set of dependency names, or None when undeclared}."""
    return {u.variable.name: None if u.dependencies is None else {d.name for d in u.dependencies} for u in unknowns}


def test_every_output_and_initial_unknown_declares_its_dependencies(fmu):
    _, f = fmu
    outs, init = declared(f.md.outputs), declared(f.md.initialUnknowns)
    assert outs and init
    assert all(d is not None for d in outs.values()), [n for n, d in outs.items() if d is None]
    assert all(d is not None for d in init.values()), [n for n, d in init.items() if d is None]
    inputs = {v.name for v in f.md.modelVariables if v.causality == "input"}
    knowns = inputs | {v.name for v in f.md.modelVariables if v.causality == "parameter"}
    for n, d in outs.items():
        assert d <= inputs, f"{n}: output dependencies {d - inputs} are not inputs"
    for n, d in init.items():
        assert d <= knowns, f"{n}: initial dependencies {d - knowns} are not inputs or parameters"


def test_no_output_moves_with_an_input_it_does_not_declare(fmu):
    model, f = fmu
    config = PLANT_CONFIGS["all active at t0"] if model == "TruckPlant" else CONTROLLER_CONFIGS["LQC, ARS+DBC"]
    outs = declared(f.md.outputs)
    inputs = [v.name for v in f.md.modelVariables if v.causality == "input"]
    f.fresh_init_mode({k: v for k, v in config.items()})
    f.slave.exitInitializationMode()
    h = 0.01
    for k in range(20):
        f.slave.doStep(k * h, h)
    t = 20 * h
    s0 = f.slave.getFMUstate()
    base = f.read(outs)
    f.slave.doStep(t, h)
    # the wall-clock solve time differs between any two steps: not a sign of a live input
    stepped = [o for o in outs if o != "solve_time"]
    base_next = f.read(stepped)
    live = []
    for name in inputs:
        f.slave.setFMUstate(s0)
        x = f.value(name, config) if name in config else f.read([name])[name]
        f.set({name: perturbed(f.vars[name], x)})
        now = f.read(outs)
        for o, deps in outs.items():
            moved = now[o] != base[o]
            assert moved == (name in deps), f"{model}: output {o} {'moved' if moved else 'did not move'} when input {name} was set without a step (declared: {sorted(deps)})"
        f.slave.doStep(t, h)
        if f.read(stepped) != base_next:
            live.append(name)
    f.slave.freeFMUstate(s0)
    f.slave.reset()
    print(f"{model}: inputs acting in the next step: {live}")
    assert live, "no input perturbation changed any output after a step: the perturbations are dead"


def test_initial_unknowns_move_exactly_with_their_declared_knowns(fmu):
    model, f = fmu
    configs = PLANT_CONFIGS if model == "TruckPlant" else CONTROLLER_CONFIGS
    init = declared(f.md.initialUnknowns)
    knowns = [v.name for v in f.md.modelVariables if v.causality in ("input", "parameter")]
    moved_pairs: set[tuple[str, str]] = set()
    refused = []
    for cname, config in configs.items():
        f.fresh_init_mode(config)
        base = f.read(init)
        for name in knowns:
            f.fresh_init_mode(config)
            f.set({name: perturbed(f.vars[name], f.value(name, config))})
            try:
                now = f.read(init)
            except Exception:  # the perturbed parameters do not initialize (e.g. Hc > Hp): not a dependency read
                refused.append((cname, name))
                continue
            for u, deps in init.items():
                if now[u] != base[u]:
                    assert name in deps, f"{model} [{cname}]: initial unknown {u} moved with {name}, which it does not declare"
                    moved_pairs.add((u, name))
    f.slave.reset()
    inputs = {v.name for v in f.md.modelVariables if v.causality == "input"}
    never = sorted((u, n) for u, deps in init.items() for n in deps if (u, n) not in moved_pairs)
    print(f"{model}: {len(moved_pairs)} declared (unknown, known) pairs moved; refused perturbations: {refused}")
    print(f"{model}: declared parameter dependencies no configuration here excites: {[p for p in never if p[1] not in inputs]}")
    # every declared input moves its unknown (a Boolean can only flip at a threshold: exempt)
    never_inputs = [(u, n) for u, n in never if n in inputs and f.vars[u].type != "Boolean"]
    assert not never_inputs, f"{model}: declared input dependencies that no configuration moved: {never_inputs}"


def test_outputs_in_initialization_mode_are_the_initialized_ones(fmu):
    model, f = fmu
    configs = PLANT_CONFIGS if model == "TruckPlant" else CONTROLLER_CONFIGS
    init = list(declared(f.md.initialUnknowns))
    for config in configs.values():
        f.fresh_init_mode(config)
        during = f.read(init)
        f.slave.exitInitializationMode()
        after = f.read(init)
        assert during == after
    f.fresh_init_mode({})
    v = f.read(init)
    if model == "TruckPlant":
        assert v["longitudinal_velocity"] == pytest.approx(55 / 3.6, rel=1e-12)
        m = sum(float(f.vars[n].start) for n in ("m_s", "m_uf", "m_ur"))
        fz = [v[n] for n in ("Fz_fl", "Fz_fr", "Fz_rl", "Fz_rr")]
        assert min(fz) > 0 and sum(fz) == pytest.approx(m * G, rel=1e-9)
        print({n: v[n] for n in ("longitudinal_velocity", "Fz_fl", "Fz_fr", "Fz_rl", "Fz_rr", "LTR")})
    else:
        assert v["delta_f_cmd"] == 0.0 and v["active"] == 1
    f.slave.reset()
