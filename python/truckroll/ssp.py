"""The S1 closed loop (TruckPlant + RolloverController, MPC) as an SSP 1.0 package, written to what
fmpy 0.3.32's `fmpy.ssp.simulate_ssp` actually does.

What fmpy 0.3.32 supports (read from fmpy/ssp/ssd.py and fmpy/ssp/simulation.py):

- `read_ssd` validates SystemStructure.ssd against the SSP 1.0 schema and reads components
  (`source` inside the zip), connectors (name and kind; the type element is ignored), connections
  (a LinearTransformation is parsed but never applied) and ParameterBindings (inline
  `ssd:ParameterValues/ssv:ParameterSet` or a `source` .ssv in the zip) into
  `element.parameterBindings`. DefaultExperiment and any step size are NOT read.
- `simulate_ssp(ssp, start_time=0, stop_time=None, step_size=None, parameter_set=None)` ignores the
  ParameterBindings of the .ssd. It applies only its `parameter_set` argument: every parameter whose
  name starts with a component's name, as `<component>.<variable>`, is set on that component after
  fmi2SetupExperiment (start time only, no stop time) and before fmi2EnterInitializationMode. Values
  arrive as the strings of the .ssv: Real `float(s)` (exact for a `repr`-written double), Integer
  `int(s)`, but Boolean `s != 0.0`, which is True for "false" as well. So the package may bind a
  Boolean only to true (`build_ssd` refuses false), and the component names must not be prefixes of
  one another ("plant", "controller"). Without arguments it runs to 1 s with a step of stop/100.
- Master algorithm (fixed step, Jacobi): every connector value starts at 0.0 (not at the FMUs'
  initial outputs). Per step, for each component in document order: set its input connectors, doStep
  (time, h), read its output connectors; only after all components stepped are the connections
  propagated. So each FMU steps over [t_k, t_k + h] with the other's outputs at t_k, as the scripted
  harness (harness.cosim) does, with four differences:
  (a) the first step sees 0.0 on every coupled input (harness: the initialized outputs, so the
      controller's first step sees vx = 0 instead of vx0, the measured roll rate/angle without the
      noise mean, ...);
  (b) time is accumulated, `time += h` (harness: t_k = k*dt, h = t_{k+1} - t_k): communication
      points differ by up to 3e-13 s over 15 s;
  (c) the row stamped t_k holds the connector values after the step, i.e. at t_{k+1};
  (d) `while time < stop_time` with the accumulated time does one extra step (1501 for 15 s).
  Input connectors left unconnected break `get_connections` (a stale loop variable), so every input
  connector is connected; unconnected *output* connectors are allowed and are recorded, which is how
  the package logs LTR and the other signals. The controller's Y_ref stays at its start value 0
  (S1 has no lateral reference).
- Each call extracts the SSP and both FMUs to fresh temporary directories.

Where fmpy is silent the package keeps to SSP 1.0: the bindings are one system-level ParameterBinding
with an inline ssv:ParameterSet whose names are the hierarchical names `plant.<var>` /
`controller.<var>` (the SSD schema's ParameterBinding documentation: names of the elements'
variables, element name and a dot prepended). The bound variables are not declared as connectors:
SSP requires connectors only for what connections use, and fmpy would record a "parameter"
connector as a constant 0.0 column in its results, which misleads. DefaultExperiment gives 0..15 s; the communication step
(0.01 s, the README's "Coupling") is in an Annotation of DefaultExperiment (SSP 1.0 has no standard
place for a master step), which `read_experiment` reads back.

For OMSimulator 2.x (read from its SSD import, src/OMSimulatorLib/Model.cpp, System.cpp and
SystemWC.cpp of github.com/OpenModelica/OMSimulator): it ignores that annotation and takes the system
type and the step from its own vendor annotation on the System, `ssc:Annotation
type="org.openmodelica"` / `oms:Annotations` / `oms:SimulationInformation` / `oms:FixedStepMaster
description="oms-ma" stepSize=...`; without it the import stops ("[NewSystem] internal error"), and
without a step it runs at 1e-3 s. The package carries both annotations with the same step
(`read_oms_step` reads OMSimulator's back); fmpy ignores both.
"""

from __future__ import annotations

import math
import zipfile
from decimal import Decimal
from collections.abc import Mapping
from pathlib import Path
from xml.etree import ElementTree as ET

from fmpy import read_model_description

from truckroll.cosim import CTRL_TO_PLANT, PLANT_TO_CTRL
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    # OMSimulator's vendor annotations (its schema/oms.xsd names this target namespace)
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
for _p, _u in NS.items():
    ET.register_namespace(_p, _u)

#: component names in the system (neither is a prefix of the other: see the module docstring)
PLANT = "plant"
CONTROLLER = "controller"
PLANT_SOURCE = "resources/TruckPlant.fmu"
CONTROLLER_SOURCE = "resources/RolloverController.fmu"

#: annotation type holding the fixed communication step
STEP_ANNOTATION = "org.rollover-fmu.fixedStepMaster"

#: OMSimulator's annotation type; it reads the system type and the step only from here
OMS_ANNOTATION = "org.openmodelica"
#: OMSimulator's fixed-step co-simulation master ("weakly coupled" system)
OMS_MASTER = "oms-ma"
#: relative tolerance written with the master (required by OMSimulator's schema; OMSimulator's
#: default, unused by a fixed-step master of co-simulation FMUs)
OMS_RELATIVE_TOLERANCE = 1e-4

#: outputs exposed (unconnected) so that simulate_ssp records them
PLANT_LOGGED = (
    "LTR",
    "wheel_lift",
    "roll_angle",
    "roll_rate",
    "yaw_rate",
    "lateral_acceleration",
    "lateral_velocity",
    "wind_force",
    "X",
)
CONTROLLER_LOGGED = ("wind_force_est", "bank_angle_est", "LTR_est", "solver_status")

T_END = 15.0
DT = 0.01


def s1_parameters() -> tuple[dict[str, object], dict[str, object]]:
    """(plant, controller) parameters of S1 with the MPC row, as the scripted run sets them:
    the scenario's plant parameters (step wind 220 km/h at 2 s, sensor noise and seed), and the MPC
    configuration plus S1's controller parameters (actuation, the MPC Q-filters)."""
    scen = SCENARIOS["S1"]
    cfg = CONTROLLER_BY_NAME["MPC"]
    plant = dict(scen.plant_params)
    ctrl = dict(cfg.params)
    ctrl.update(scen.controller_params(cfg))
    return plant, ctrl


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _fmt(typ: str, value) -> str:
    """The .ssv literal of a value of FMI type `typ` (Real: repr, which float() reads back exactly)."""
    if typ == "Real":
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"non-finite Real parameter value {value!r}")
        return repr(x)
    if typ in ("Integer", "Enumeration"):
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(f"Integer parameter value {value!r} is not integral")
        return str(int(value))
    if typ == "Boolean":
        if not bool(value):
            raise ValueError(
                "fmpy 0.3.32 sets a Boolean parameter with `value != 0.0` on the string, so a false "
                "binding would arrive as true; leave the Boolean at its default instead"
            )
        return "true"
    raise ValueError(f"unsupported parameter type {typ}")


def _decimal(x: float) -> str:
    """`x` as an xs:decimal literal (no exponent) that parses back to the same double."""
    return format(Decimal(repr(float(x))), "f")


def _oms_annotations(system, dt: float) -> None:
    """The System's annotation for OMSimulator 2.x: `ssc:Annotation type="org.openmodelica"` with
    `oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster` (description "oms-ma", the
    step). OMSimulator takes the system's type from it (without it the import fails: "NewSystem:
    internal error") and the communication step (else 1e-3 s). Its SSD reader matches prefixed
    names literally ("ssc:Annotation", "oms:FixedStepMaster") and reads only the first
    ssc:Annotation of the System's ssd:Annotations, so this one is written first and alone."""
    anns = ET.SubElement(system, _q("ssd", "Annotations"))
    ann = ET.SubElement(anns, _q("ssc", "Annotation"), {"type": OMS_ANNOTATION})
    oms = ET.SubElement(ann, _q("oms", "Annotations"))
    info = ET.SubElement(oms, _q("oms", "SimulationInformation"))
    ET.SubElement(
        info,
        _q("oms", "FixedStepMaster"),
        {"description": OMS_MASTER, "stepSize": _decimal(dt), "relativeTolerance": _decimal(OMS_RELATIVE_TOLERANCE)},
    )


def _variables(fmu_path) -> dict[str, object]:
    md = read_model_description(str(fmu_path), validate=False)
    return {v.name: v for v in md.modelVariables}


def _connector(parent, name: str, kind: str, typ: str) -> None:
    c = ET.SubElement(parent, _q("ssd", "Connector"), {"name": name, "kind": kind})
    tag = {"Enumeration": "Integer"}.get(typ, typ)
    ET.SubElement(c, _q("ssc", tag))


def _component(elements, name: str, source: str, variables, inputs, outputs) -> None:
    comp = ET.SubElement(
        elements,
        _q("ssd", "Component"),
        {"name": name, "type": "application/x-fmu-sharedlibrary", "source": source, "implementation": "CoSimulation"},
    )
    conns = ET.SubElement(comp, _q("ssd", "Connectors"))
    for kind, names in (("input", inputs), ("output", outputs)):
        for n in names:
            v = variables.get(n)
            if v is None:
                raise ValueError(f"{source}: no variable {n!r}")
            if v.causality != kind:
                raise ValueError(f"{source}: {n!r} has causality {v.causality}, expected {kind}")
            _connector(conns, n, kind, v.type)


def build_ssd(
    plant_fmu,
    controller_fmu,
    plant_params: Mapping[str, object] | None = None,
    controller_params: Mapping[str, object] | None = None,
    t_end: float = T_END,
    dt: float = DT,
    name: str = "ClosedLoop",
) -> bytes:
    """SystemStructure.ssd (SSP 1.0) of the closed loop: both components, every coupling connection
    of the README (harness.cosim.PLANT_TO_CTRL / CTRL_TO_PLANT), the parameters as one system-level
    binding. Defaults: S1 with MPC (`s1_parameters`)."""
    if plant_params is None or controller_params is None:
        p0, c0 = s1_parameters()
        plant_params = p0 if plant_params is None else plant_params
        controller_params = c0 if controller_params is None else controller_params
    if not (dt > 0 and t_end > 0 and math.isfinite(dt) and math.isfinite(t_end)):
        raise ValueError(f"need finite t_end > 0 and dt > 0 (t_end={t_end}, dt={dt})")
    pv = _variables(plant_fmu)
    cv = _variables(controller_fmu)

    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": name})
    system = ET.SubElement(
        root,
        _q("ssd", "System"),
        {"name": name, "description": "TruckPlant + RolloverController closed loop (the README's coupling)"},
    )
    # --- parameter binding (system level, hierarchical names) ---------------------------------
    bindings = ET.SubElement(system, _q("ssd", "ParameterBindings"))
    binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"))
    values = ET.SubElement(binding, _q("ssd", "ParameterValues"))
    pset = ET.SubElement(values, _q("ssv", "ParameterSet"), {"version": "1.0", "name": "S1_MPC"})
    plist = ET.SubElement(pset, _q("ssv", "Parameters"))
    for comp, params, variables in ((PLANT, plant_params, pv), (CONTROLLER, controller_params, cv)):
        for n, value in params.items():
            v = variables.get(n)
            if v is None or v.causality != "parameter":
                raise ValueError(f"{comp}: {n!r} is not a parameter of the FMU")
            p = ET.SubElement(plist, _q("ssv", "Parameter"), {"name": f"{comp}.{n}"})
            tag = {"Enumeration": "Integer"}.get(v.type, v.type)
            ET.SubElement(p, _q("ssv", tag), {"value": _fmt(v.type, value)})

    # --- components ----------------------------------------------------------------------------
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    plant_out = list(PLANT_TO_CTRL) + [n for n in PLANT_LOGGED if n not in PLANT_TO_CTRL]
    ctrl_out = list(CTRL_TO_PLANT) + [n for n in CONTROLLER_LOGGED if n not in CTRL_TO_PLANT]
    _component(elements, PLANT, PLANT_SOURCE, pv, list(CTRL_TO_PLANT.values()), plant_out)
    _component(elements, CONTROLLER, CONTROLLER_SOURCE, cv, list(PLANT_TO_CTRL.values()), ctrl_out)

    # --- connections ---------------------------------------------------------------------------
    connections = ET.SubElement(system, _q("ssd", "Connections"))
    for a, b in PLANT_TO_CTRL.items():
        ET.SubElement(
            connections,
            _q("ssd", "Connection"),
            {"startElement": PLANT, "startConnector": a, "endElement": CONTROLLER, "endConnector": b},
        )
    for a, b in CTRL_TO_PLANT.items():
        ET.SubElement(
            connections,
            _q("ssd", "Connection"),
            {"startElement": CONTROLLER, "startConnector": a, "endElement": PLANT, "endConnector": b},
        )

    # --- OMSimulator's system annotation (last child of System in the SSD schema's order) --------
    _oms_annotations(system, dt)

    # --- default experiment, with the communication step as an annotation ----------------------
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {"startTime": "0.0", "stopTime": repr(float(t_end))})
    ann = ET.SubElement(exp, _q("ssd", "Annotations"))
    a = ET.SubElement(ann, _q("ssc", "Annotation"), {"type": STEP_ANNOTATION})
    ET.SubElement(a, "FixedStepMaster", {"stepSize": repr(float(dt))})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write_ssp(out, plant_fmu, controller_fmu, **kwargs) -> Path:
    """Write the SSP zip: SystemStructure.ssd, resources/TruckPlant.fmu, resources/RolloverController.fmu."""
    out = Path(out)
    ssd = build_ssd(plant_fmu, controller_fmu, **kwargs)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".part")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(plant_fmu, PLANT_SOURCE)
        z.write(controller_fmu, CONTROLLER_SOURCE)
    tmp.replace(out)
    return out


def read_oms_step(ssp) -> float:
    """The communication step as OMSimulator reads it: the first ssc:Annotation of the System's
    ssd:Annotations, of type org.openmodelica, its oms:Annotations/oms:SimulationInformation/
    oms:FixedStepMaster@stepSize (with a non-empty description: the system type)."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    first = root.find("ssd:System/ssd:Annotations/ssc:Annotation", NS)
    if first is None or first.get("type") != OMS_ANNOTATION:
        raise ValueError(f"{ssp}: the System's first annotation is not {OMS_ANNOTATION}")
    fsm = first.find("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    if fsm is None or not fsm.get("description"):
        raise ValueError(f"{ssp}: no oms:FixedStepMaster with a description in the {OMS_ANNOTATION} annotation")
    return float(fsm.get("stepSize"))


def read_experiment(ssp) -> tuple[float, float, float]:
    """(start time, stop time, communication step) from the package's DefaultExperiment."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is None:
        raise ValueError(f"{ssp}: no DefaultExperiment")
    step = None
    for a in exp.findall("ssd:Annotations/ssc:Annotation", NS):
        if a.get("type") == STEP_ANNOTATION:
            fsm = a.find("FixedStepMaster")
            if fsm is not None:
                step = float(fsm.get("stepSize"))
    if step is None:
        raise ValueError(f"{ssp}: no {STEP_ANNOTATION} annotation with the step size")
    return float(exp.get("startTime", 0.0)), float(exp.get("stopTime")), step


def parameter_set(ssp):
    """The system-level ParameterSet of the package, as fmpy reads it (fmpy.ssp.ssd.ParameterSet),
    ready for `simulate_ssp(..., parameter_set=...)`."""
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp))
    sets = [pv for b in ssd.system.parameterBindings for pv in b.parameterValues]
    if len(sets) != 1:
        raise ValueError(f"{ssp}: expected one system-level parameter set, found {len(sets)}")
    return sets[0]


def simulate(ssp, stop_time: float | None = None):
    """Run the package with fmpy.ssp.simulate_ssp, its bindings applied and its step and stop time
    (stop_time overrides). Returns fmpy's structured array (row t_k holds values at t_k + step)."""
    from fmpy.ssp.simulation import simulate_ssp

    t0, t1, h = read_experiment(ssp)
    return simulate_ssp(
        str(ssp),
        start_time=t0,
        stop_time=t1 if stop_time is None else stop_time,
        step_size=h,
        parameter_set=parameter_set(ssp),
    )


def fmpy_first_step_hook(k: int, t: float, plant, ctrl) -> None:
    """harness.cosim hook reproducing difference (a) of fmpy's master: on the first step every
    coupled input is 0.0 (fmpy's connectors start at 0.0, not at the initialized outputs)."""
    if k == 0:
        plant.set({i: 0.0 for i in CTRL_TO_PLANT.values()}, allowed=("input",))
        if ctrl is not None:
            ctrl.set({i: 0.0 for i in PLANT_TO_CTRL.values()}, allowed=("input",))
