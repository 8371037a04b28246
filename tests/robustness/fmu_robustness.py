"""Support of the FMU robustness tests: locating the FMUs, a low-level FMU instance that
records its log and reports every call's status, and running a battery of cases in a
child process (a crash or a hang there is a test failure, not a dead test runner).

The FMUs are the ones of the installed auvtrack package, or those in the folder named by
AUVTRACK_FMU_DIR (e.g. <build>/fmus of a plain CMake build).

A case passes only with a clean fmi2Error/fmi2Discard carrying a logged message, or a
result whose every number is finite; never fmi2Fatal, a crash or a hang.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys
from ctypes import POINTER, byref, c_double, create_string_buffer
from typing import Dict, List, Optional, Sequence

HERE = pathlib.Path(__file__).resolve().parent
NAMES = ("AUVClosedLoop", "AUVPlant", "AUVTracker")

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL = 0, 1, 2, 3, 4


def fmu_path(name: str) -> str:
    env = os.environ.get("AUVTRACK_FMU_DIR")
    if env:
        folder = pathlib.Path(env)
    else:
        import auvtrack.fmu
        folder = auvtrack.fmu.directory()
    path = folder / f"{name}.fmu"
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found (install auvtrack with fmpy available, or "
                                "set AUVTRACK_FMU_DIR=<build>/fmus)")
    return str(path)


def run_child(script: str, task: str, args: dict, timeout: float = 120.0) -> List[dict]:
    """Runs function `task` of test module `script` (its child_main) in a child process;
    returns the JSON records it emitted (each case's result).
    A crash, a hang (timeout) or an exception in the child fails the calling test, naming
    the last case the child started."""
    env = dict(os.environ)
    env["PYTHONFAULTHANDLER"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([str(HERE)] + [p for p in [env.get("PYTHONPATH")] if p])
    proc = subprocess.run([sys.executable, script, task, json.dumps(args)],
                          capture_output=True, text=True, timeout=timeout, env=env)
    lines = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    started = [line["case"] for line in lines if "started" in line]
    assert proc.returncode == 0, (
        f"child {task} {args} ended with {proc.returncode} (negative: killed by that signal); "
        f"last case started: {started[-1] if started else None}\n{proc.stderr[-4000:]}")
    return [line for line in lines if "started" not in line]


def emit(record: dict) -> None:
    print(json.dumps(record), flush=True)


def started(case) -> None:
    """Marks the start of a case (named by run_child's message if the child dies in it)."""
    emit({"case": case, "started": True})


# ------------------------------------------------------------------ in the child process

class Fmu:
    """One FMU instance through fmpy's low-level classes. Every call returns its status
    (fmpy's exceptions caught); `messages` holds the logged (status, message) pairs."""

    _extracted: Dict[str, str] = {}

    def __init__(self, name: str, kind: str = "CoSimulation") -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi1 import calloc, free
        from fmpy.fmi2 import (
            FMU2Model,
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        path = fmu_path(name)
        if path not in Fmu._extracted:
            Fmu._extracted[path] = extract(path)
        self.md = read_model_description(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.kind = kind
        self.messages: List[tuple] = []

        def log(env, instance, status, category, message):
            self.messages.append((status, (message or b"").decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cls, iface = ((FMU2Slave, self.md.coSimulation) if kind == "CoSimulation"
                      else (FMU2Model, self.md.modelExchange))
        self.fmu = cls(guid=self.md.guid, unzipDirectory=Fmu._extracted[path],
                       modelIdentifier=iface.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks)
        self.nx = self.md.numberOfContinuousStates

    def call(self, function, *args):
        """(status, result): fmpy raises for statuses above fmi2Warning."""
        from fmpy.fmi1 import FMICallException
        try:
            return FMI2_OK, function(*args)
        except FMICallException as e:
            return e.status, None

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def initialize(self, values: Optional[dict] = None, stop_time: Optional[float] = None,
                   ) -> int:
        """setupExperiment, enterInitializationMode, the values, exitInitializationMode:
        the first status that is not fmi2OK, else fmi2OK."""
        for status in (self.call(self.fmu.setupExperiment, None, 0.0, stop_time)[0],
                       self.call(self.fmu.enterInitializationMode)[0]):
            if status != FMI2_OK:
                return status
        for name, value in (values or {}).items():
            status = self.set(name, value)
            if status != FMI2_OK:
                return status
        status = self.call(self.fmu.exitInitializationMode)[0]
        if status == FMI2_OK and self.kind == "ModelExchange":
            self.call(self.fmu.newDiscreteStates)
            status = self.call(self.fmu.enterContinuousTimeMode)[0]
        return status

    def set(self, name: str, value: float) -> int:
        v = self.vars[name]
        if v.type in ("Integer", "Enumeration"):
            return self.call(self.fmu.setInteger, [v.valueReference], [int(value)])[0]
        if v.type == "Boolean":
            return self.call(self.fmu.setBoolean, [v.valueReference], [bool(value)])[0]
        return self.call(self.fmu.setReal, [v.valueReference], [float(value)])[0]

    def real_names(self) -> List[str]:
        return [v.name for v in self.md.modelVariables if v.type == "Real"]

    def get_all(self):
        """(status, every Real variable's value) (fmi2GetReal of all of them)."""
        names = self.real_names()
        return self.call(self.fmu.getReal, [self.vr(n) for n in names])

    def vector(self, function, n: int):
        import numpy as np
        x = np.zeros(n)
        status, _ = self.call(function, x.ctypes.data_as(POINTER(c_double)), n)
        return status, x

    def set_states(self, x: Sequence[float]) -> int:
        import numpy as np
        x = np.ascontiguousarray(x, dtype=float)
        return self.call(self.fmu.setContinuousStates, x.ctypes.data_as(POINTER(c_double)),
                         len(x))[0]

    def deserialize(self, data: bytes):
        """(status, state) of fmi2DeSerializeFMUstate on exactly these bytes."""
        from fmpy.fmi2 import fmi2FMUstate
        state = fmi2FMUstate()
        buffer = create_string_buffer(data, size=len(data)) if data else create_string_buffer(1)
        status, _ = self.call(self.fmu.fmi2DeSerializeFMUstate, self.fmu.component, buffer,
                              len(data), byref(state))
        return status, state

    def advance(self, t: float, h: float):
        """CS: fmi2DoStep(t, h); ME: an explicit Euler step of the importer. (status, values)."""
        if self.kind == "CoSimulation":
            status, _ = self.call(self.fmu.doStep, t, h)
        else:
            status, dx = self.vector(self.fmu.getDerivatives, self.nx)
            if status == FMI2_OK:
                _, x = self.vector(self.fmu.getContinuousStates, self.nx)
                status = self.call(self.fmu.setTime, t + h)[0]
                if status == FMI2_OK:
                    status = self.set_states(x + h * dx)
        if status != FMI2_OK:
            return status, None
        return self.get_all()

    def last_message(self) -> str:
        return self.messages[-1][1] if self.messages else ""

    def free(self) -> None:
        self.fmu.freeInstance()


def all_finite(values) -> bool:
    return values is not None and all(math.isfinite(float(x)) for x in values)


def clean_failure(inst: Fmu, status: int, n_messages_before: int) -> bool:
    """An fmi2Error/fmi2Discard with at least one message logged by that call."""
    return status in (FMI2_DISCARD, FMI2_ERROR) and len(inst.messages) > n_messages_before


def child_main(namespace: dict) -> None:
    """`python <test module> <task> <json arguments>`: runs namespace[task](**arguments)."""
    task, arguments = sys.argv[1], json.loads(sys.argv[2])
    namespace[task](**arguments)
