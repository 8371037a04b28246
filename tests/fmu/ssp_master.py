"""A co-simulation master for SSPs that follows fmpy.ssp.simulation.simulate_ssp's rules
(fmpy 0.3.32), written for the tests: it reads SystemStructure.ssd itself and drives the
FMI 2.0 co-simulation components with fmpy's FMU2Slave only, so that the SSP run of fmpy
can be compared with an independent implementation of the same rules:

- components in the order the SSD lists them, each instantiated, then
  ``fmi2SetupExperiment(startTime)`` (no tolerance, no stop time), then the parameter
  set's values ``<component>.<variable>`` (if one is passed), then initialization;
- every connector (system and component, inputs and outputs) starts at 0;
- one step: each component gets all its input connectors' values, steps from t to
  t + h, and its output connectors take its outputs; only after every component has
  stepped are the connections applied (end connector = start connector): Jacobi
  coupling, each connection delays by one communication step;
- a row per step, stamped with the step's start t but holding the connector values after
  the step and the connections (the values at t + h); the time advances by accumulation
  (t += h) while t < stop_time.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Mapping, Optional, Tuple

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


@dataclass
class Component:
    name: str
    source: str
    connectors: List[Tuple[str, str]]  # (name, kind)
    fmu: Optional[FMU2Slave] = None
    folder: Optional[str] = None
    refs: Dict[str, Tuple[int, str]] = field(default_factory=dict)  # name -> (vr, type)


def read_system(ssd: bytes) -> Tuple[List[Tuple[str, str]], List[Component],
                                     List[Tuple[str, str]]]:
    """(system connectors, components, connections as (start path, end path)); a path is
    "component.connector", or "connector" for the system's."""
    system = ET.fromstring(ssd).find("ssd:System", NS)

    def connectors(element):
        return [(c.get("name"), c.get("kind"))
                for c in element.findall("ssd:Connectors/ssd:Connector", NS)]

    components = [Component(c.get("name"), c.get("source"), connectors(c))
                  for c in system.findall("ssd:Elements/ssd:Component", NS)]
    wires = []
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        ends = []
        for side in ("start", "end"):
            element = c.get(f"{side}Element")
            ends.append(f"{element}.{c.get(side + 'Connector')}" if element
                        else c.get(side + "Connector"))
        wires.append(tuple(ends))
    return connectors(system), components, wires


def read_parameters(ssv: bytes) -> Dict[str, Tuple[str, str]]:
    """name -> (type, value literal) of an .ssv file."""
    out = {}
    for p in ET.fromstring(ssv).findall("ssv:Parameters/ssv:Parameter", NS):
        typed = next(iter(p))
        out[p.get("name")] = (typed.tag.split("}")[1], typed.get("value"))
    return out


def _set(c: Component, name: str, value) -> None:
    vr, kind = c.refs[name]
    if kind == "Real":
        c.fmu.setReal([vr], [float(value)])
    elif kind in ("Integer", "Enumeration"):
        c.fmu.setInteger([vr], [int(value)])
    else:
        raise ValueError(f"{c.name}.{name}: type {kind} is not set by this master")


def simulate(ssp: str, stop_time: float, step_size: float, start_time: float = 0.0,
             parameters: Optional[Mapping[str, Tuple[str, str]]] = None,
             inputs: Optional[Mapping[str, Callable[[float], float]]] = None) -> np.ndarray:
    """Rows (a structured array: "time" and every connector's path) of the SSP run."""
    with zipfile.ZipFile(ssp) as z:
        system_connectors, components, wires = read_system(z.read("SystemStructure.ssd"))
    paths = [n for n, _ in system_connectors] + [
        f"{c.name}.{n}" for c in components for n, _ in c.connectors]
    value = dict.fromkeys(paths, 0.0)
    unzipped = tempfile.mkdtemp(prefix="ssp_master_")
    try:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(unzipped)
        for c in components:
            filename = str(Path(unzipped) / c.source)
            md = read_model_description(filename, validate=False)
            c.refs = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
            c.folder = extract(filename)
            c.fmu = FMU2Slave(guid=md.guid, unzipDirectory=c.folder,
                              modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=c.name)
            c.fmu.instantiate()
            c.fmu.setupExperiment(startTime=start_time)
            for name, (_, literal) in (parameters or {}).items():
                if name.startswith(c.name + "."):
                    _set(c, name[len(c.name) + 1:], literal)
            c.fmu.enterInitializationMode()
            c.fmu.exitInitializationMode()
        rows = []
        t = start_time
        while t < stop_time:
            for name, function in (inputs or {}).items():
                value[name] = function(t)
            for c in components:
                for n, kind in c.connectors:
                    if kind == "input":
                        _set(c, n, value[f"{c.name}.{n}"])
                c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step_size)
                outs = [n for n, kind in c.connectors if kind == "output"]
                for n, v in zip(outs, c.fmu.getReal([c.refs[n][0] for n in outs])):
                    value[f"{c.name}.{n}"] = v
            for start, end in wires:
                value[end] = value[start]
            rows.append((t, *(value[p] for p in paths)))
            t += step_size
        return np.array(rows, dtype=[("time", float)] + [(p, float) for p in paths])
    finally:
        for c in components:
            if c.fmu is not None:
                c.fmu.terminate()
                c.fmu.freeInstance()
            if c.folder:
                shutil.rmtree(c.folder, ignore_errors=True)
        shutil.rmtree(unzipped, ignore_errors=True)
