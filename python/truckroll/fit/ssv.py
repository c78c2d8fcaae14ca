"""SSP 1.0 parameter-value files (.ssv): read a truck's PLANT_PARAMS, write the controller's fitted set,
and the closed-loop SSP of the user's truck with the controller that applies it.

An .ssv is `ssv:ParameterSet` (namespace http://ssp-standard.org/SSP1/SystemStructureParameterValues)
with `ssv:Parameters/ssv:Parameter name=...` holding one typed value element (`ssv:Real`,
`ssv:Integer`, `ssv:Boolean`, `ssv:String`, `ssv:Enumeration`) with its `value` attribute (SSP 1.0,
SystemStructureParameterValues.xsd). The closed-loop SSP is truckroll/ssp.py's package (its
`build_ssd`, imported, not changed) with the user's truck as the plant component.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from truckroll import ssp as study_ssp

from .experiments import FitInputError

SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ET.register_namespace("ssv", SSV_NS)
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


def read_ssv(path) -> dict[str, object]:
    """name -> value (float, int, bool or str) of an SSP 1.0 parameter-value file; FitInputError with
    the reason if it is not one."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise FitInputError(f"cannot read the parameter file {path}: {e}") from e
    if root.tag != f"{{{SSV_NS}}}ParameterSet":
        raise FitInputError(f"{path} is not an SSP 1.0 parameter-value file (root {root.tag}, want ssv:ParameterSet)")
    out: dict[str, object] = {}
    for p in root.iter(f"{{{SSV_NS}}}Parameter"):
        name = p.get("name")
        vals = [c for c in p if c.tag.split("}")[-1] in _TYPES]
        if not name or len(vals) != 1 or vals[0].get("value") is None:
            raise FitInputError(f"{path}: parameter {name!r} needs exactly one typed value element with a value")
        typ, s = vals[0].tag.split("}")[-1], vals[0].get("value")
        try:
            if typ == "Real":
                v: object = float(s)
                if not math.isfinite(v):
                    raise ValueError("not finite")
            elif typ in ("Integer", "Enumeration"):
                v = int(s)
            elif typ == "Boolean":
                if s not in ("true", "false", "1", "0"):
                    raise ValueError("not a boolean")
                v = s in ("true", "1")
            else:
                v = s
        except ValueError as e:
            raise FitInputError(f"{path}: parameter {name!r}: bad {typ} value {s!r} ({e})") from None
        out[name] = v
    return out


def ssv_bytes(params: dict[str, float], name: str, units: dict[str, str] | None = None) -> bytes:
    """An SSP 1.0 .ssv of Real parameters (repr-written, so float() reads each back exactly)."""
    root = ET.Element(f"{{{SSV_NS}}}ParameterSet", {"version": "1.0", "name": name})
    plist = ET.SubElement(root, f"{{{SSV_NS}}}Parameters")
    for n, v in params.items():
        p = ET.SubElement(plist, f"{{{SSV_NS}}}Parameter", {"name": n})
        attrs = {"value": repr(float(v))}
        if units and units.get(n):
            attrs["unit"] = units[n]
        ET.SubElement(p, f"{{{SSV_NS}}}Real", attrs)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write_closed_loop_ssp(out: Path, truck_fmu, controller_fmu, plant_params: dict, controller_params: dict,
                          t_end: float = study_ssp.T_END, dt: float = study_ssp.DT) -> Path:
    """The closed loop (the README's coupling) of the user's truck and the controller with
    controller_params bound, as truckroll/ssp.py builds it; the truck goes in as
    resources/<its file name>."""
    ssd = study_ssp.build_ssd(truck_fmu, controller_fmu, plant_params=plant_params,
                              controller_params=controller_params, t_end=t_end, dt=dt, name="FittedLoop")
    source = f"resources/{Path(truck_fmu).name}"
    if source != study_ssp.PLANT_SOURCE:
        ssd = ssd.replace(f'source="{study_ssp.PLANT_SOURCE}"'.encode(), f'source="{source}"'.encode())
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(truck_fmu, source)
        z.write(controller_fmu, study_ssp.CONTROLLER_SOURCE)
    return out
