"""Write AUVPlantTracker.ssp from the built AUVPlant.fmu and AUVTracker.fmu (build step).

    python make_ssp.py --component plant=AUVPlant.fmu --component tracker=AUVTracker.fmu \
        --name AUVPlantTracker --generation-tool "auvtrack 0.1.0" OUT.ssp

Everything in the package is derived from the FMUs' modelDescription.xml (docs/fmu.md,
section "The SSP of AUVPlant and AUVTracker"):

- SystemStructure.ssd (SSP 1.0): one component per ``--component NAME=FMU`` (the FMU
  packed as ``resources/<file>``), a connector per input and output of the FMU with its
  type and unit, and the units from the FMUs' UnitDefinitions;
- connections: each input of a component is fed by the output of the same name of another
  component (plant ``x ... r`` -> tracker ``x ... r``, tracker ``F_u, F_r`` -> plant);
  an input no component feeds (the plant's disturbance and current inputs) becomes an
  input connector of the system of the same name, connected without ``startElement``
  (boundary connections name only the connector); the DefaultExperiment's stop time is
  the FMUs';
- resources/<name>.ssv: a parameter set holding every Real and Integer parameter of the
  components, ``<component>.<parameter>``, at the FMU's start value (the FMUs' defaults
  are the paper scenario), bound to the system by a ParameterBinding. Boolean, String and
  Enumeration parameters are left out: importers that apply parameter sets numerically
  (fmpy 0.3.32) cannot set them from their SSP literals.

Only the Python standard library is used, so the build needs nothing beyond the
interpreter.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
for _prefix, _uri in (("ssc", SSC), ("ssd", SSD), ("ssv", SSV)):
    ET.register_namespace(_prefix, _uri)

#: The SSP version written (the one fmpy's schema validation accepts).
SSP_VERSION = "1.0"
#: The FMI types a connector may have; SSP's ssc types of the same names.
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")
#: A fixed timestamp for the archive members: the same FMUs give the same bytes.
ZIP_TIME = (2020, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class Variable:
    name: str
    causality: str
    type: str
    unit: str
    start: str
    description: str


@dataclass(frozen=True)
class Fmu:
    component: str  # the component's name in the system
    filename: str
    variables: Tuple[Variable, ...]
    units: Tuple[ET.Element, ...]  # the FMU's <Unit> elements
    stop_time: str  # its DefaultExperiment's stopTime ("" if none)

    def having(self, causality: str) -> List[Variable]:
        return [v for v in self.variables if v.causality == causality]


def read_fmu(component: str, filename: str) -> Fmu:
    with zipfile.ZipFile(filename) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    variables = []
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        typed = next((child for child in sv if child.tag in TYPES), None)
        if typed is None:
            raise ValueError(f"{filename}: variable {sv.get('name')} has no type element")
        variables.append(Variable(sv.get("name"), sv.get("causality", "local"), typed.tag,
                                  typed.get("unit", ""), typed.get("start", ""),
                                  sv.get("description", "")))
    experiment = root.find("DefaultExperiment")
    return Fmu(component, filename, tuple(variables),
               tuple(root.iterfind("UnitDefinitions/Unit")),
               experiment.get("stopTime", "") if experiment is not None else "")


def connections(fmus: Sequence[Fmu]) -> Tuple[List[Tuple[str, str, str, str]],
                                               List[Variable]]:
    """(start element, start connector, end element, end connector) of every input, and
    the system's input connectors (inputs no component feeds; start element "")."""
    wires, boundary = [], []
    for fmu in fmus:
        for v in fmu.having("input"):
            sources = [o.component for o in fmus if o is not fmu
                       and any(w.name == v.name for w in o.having("output"))]
            if len(sources) > 1:
                raise ValueError(f"{fmu.component}.{v.name}: fed by several components "
                                 f"({', '.join(sources)})")
            if sources:
                wires.append((sources[0], v.name, fmu.component, v.name))
            else:
                if any(b.name == v.name for b in boundary):
                    raise ValueError(f"system input {v.name}: inputs of several components")
                boundary.append(v)
                wires.append(("", v.name, fmu.component, v.name))
    return wires, boundary


def _connector(parent: ET.Element, v: Variable, kind: str) -> None:
    c = ET.SubElement(parent, f"{{{SSD}}}Connector", name=v.name, kind=kind)
    if v.description:
        c.set("description", v.description)
    typed = ET.SubElement(c, f"{{{SSC}}}{v.type}")
    if v.type == "Real" and v.unit:
        typed.set("unit", v.unit)


def system_structure(name: str, fmus: Sequence[Fmu], ssv_source: str,
                     metadata: Dict[str, str]) -> bytes:
    wires, boundary = connections(fmus)
    stop_times = {f.stop_time for f in fmus if f.stop_time}
    if len(stop_times) > 1:
        raise ValueError(f"the FMUs' DefaultExperiment stop times differ: {sorted(stop_times)}")
    root = ET.Element(f"{{{SSD}}}SystemStructureDescription", version=SSP_VERSION, name=name,
                      **metadata)
    system = ET.SubElement(root, f"{{{SSD}}}System", name=name,
                           description="AUVPlant and AUVTracker in closed loop")
    if boundary:
        outer = ET.SubElement(system, f"{{{SSD}}}Connectors")
        for v in boundary:
            _connector(outer, v, "input")
    bindings = ET.SubElement(system, f"{{{SSD}}}ParameterBindings")
    ET.SubElement(bindings, f"{{{SSD}}}ParameterBinding", source=ssv_source)
    elements = ET.SubElement(system, f"{{{SSD}}}Elements")
    for fmu in fmus:
        comp = ET.SubElement(elements, f"{{{SSD}}}Component", name=fmu.component,
                             type="application/x-fmu-sharedlibrary",
                             source=f"resources/{os.path.basename(fmu.filename)}")
        conns = ET.SubElement(comp, f"{{{SSD}}}Connectors")
        for kind in ("input", "output"):
            for v in fmu.having(kind):
                _connector(conns, v, kind)
    wired = ET.SubElement(system, f"{{{SSD}}}Connections")
    for start_element, start, end_element, end in wires:
        attributes = {"startConnector": start, "endElement": end_element, "endConnector": end}
        if start_element:  # a boundary connection has no startElement attribute at all
            attributes = {"startElement": start_element, **attributes}
        ET.SubElement(wired, f"{{{SSD}}}Connection", attributes)
    units: Dict[str, ET.Element] = {}
    for fmu in fmus:
        for u in fmu.units:
            units.setdefault(u.get("name"), u)
    used = {v.unit for f in fmus for v in f.variables if v.type == "Real" and v.unit}
    if used & units.keys():
        ssd_units = ET.SubElement(root, f"{{{SSD}}}Units")
        for unit_name in sorted(used & units.keys()):
            unit = ET.SubElement(ssd_units, f"{{{SSC}}}Unit", name=unit_name)
            base = units[unit_name].find("BaseUnit")
            ET.SubElement(unit, f"{{{SSC}}}BaseUnit",
                          dict(base.attrib) if base is not None else {})
    experiment = ET.SubElement(root, f"{{{SSD}}}DefaultExperiment", startTime="0")
    if stop_times:
        experiment.set("stopTime", stop_times.pop())
    return _xml(root)


def parameter_set(name: str, fmus: Sequence[Fmu], metadata: Dict[str, str]) -> bytes:
    root = ET.Element(f"{{{SSV}}}ParameterSet", version=SSP_VERSION, name=name, **metadata)
    parameters = ET.SubElement(root, f"{{{SSV}}}Parameters")
    for fmu in fmus:
        for v in fmu.having("parameter"):
            if v.type not in ("Real", "Integer") or not v.start:
                continue
            p = ET.SubElement(parameters, f"{{{SSV}}}Parameter", name=f"{fmu.component}.{v.name}")
            if v.description:
                p.set("description", v.description)
            ET.SubElement(p, f"{{{SSV}}}{v.type}", value=v.start)  # as the FMU writes it
    return _xml(root)


def _xml(root: ET.Element) -> bytes:
    ET.indent(root)
    out = io.BytesIO()
    ET.ElementTree(root).write(out, encoding="UTF-8", xml_declaration=True)
    return out.getvalue() + b"\n"


def write_ssp(output: str, name: str, fmus: Sequence[Fmu], metadata: Dict[str, str]) -> None:
    ssv = f"resources/{name}.ssv"
    members = [("SystemStructure.ssd", system_structure(name, fmus, ssv, metadata)),
               (ssv, parameter_set(name, fmus, metadata))]
    for fmu in fmus:
        with open(fmu.filename, "rb") as f:
            members.append((f"resources/{os.path.basename(fmu.filename)}", f.read()))
    partial = output + ".part"
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        for member, data in members:
            z.writestr(zipfile.ZipInfo(member, ZIP_TIME), data,
                       compress_type=zipfile.ZIP_DEFLATED)
    os.replace(partial, output)


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("output", help="the .ssp to write")
    parser.add_argument("--component", action="append", required=True,
                        help="NAME=FMU, in the order the components are listed")
    parser.add_argument("--name", required=True, help="the system's name")
    parser.add_argument("--generation-tool", default="", help="generationTool attribute")
    args = parser.parse_args(argv)
    fmus = []
    for spec in args.component:
        component, sep, filename = spec.partition("=")
        if not sep or not component or not filename:
            parser.error(f"--component: expected NAME=FMU, got {spec!r}")
        fmus.append(read_fmu(component, filename))
    metadata = {"generationTool": args.generation_tool} if args.generation_tool else {}
    write_ssp(args.output, args.name, fmus, metadata)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
