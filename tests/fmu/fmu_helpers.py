"""Helpers of the FMU tests: an FMU instance addressed by names that records its log,
and comparisons against the Python API."""

from __future__ import annotations

import importlib.util
import pathlib
import sys
from ctypes import POINTER, c_double
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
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
from fmpy.fmi3 import FMU3Model, FMU3Slave

import auvtrack as at

# The checked values (tests/data/checked_values.toml) and their loader live with the Python
# tests' helpers; the FMU tests read the same tables.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python"))
from helpers import CHECKED  # noqa: E402

PAPER_SCENARIO = CHECKED["paper_scenario"]

#: The solver tolerance the tests compare against (rtol 1e-8 gives agreement far below).
REL = 1e-6


#: Every LogRecorder's ctypes callbacks, alive until the process ends.
_KEPT_CALLBACKS: List[Any] = []


class LogRecorder:
    """fmi2CallbackFunctions whose logger appends (status, category, message) to .messages."""

    def __init__(self) -> None:
        self.messages: List[Tuple[int, str, str]] = []

        def log(env, instance, status, category, message):
            self.messages.append((status, (category or b"").decode(), (message or b"").decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # fmpy's native logger proxy keeps one logger for the whole process: a callback
        # freed with its recorder could be called later by another FMU. Keep them all.
        _KEPT_CALLBACKS.append((self.callbacks, self.callbacks.logger, log))
        try:  # fmpy's native proxy formats printf-style messages as a C importer would
            from ctypes import byref

            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(self.callbacks))
        except Exception:
            pass

    def text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    def log_function(self, fmi_version: int = 2):
        """A logger for fmpy.simulate_fmu(logger=...) of an FMU of `fmi_version`."""
        if fmi_version == 3:
            return self.log_message()

        def log(env, instance, status, category, message):
            self.messages.append((status, (category or b"").decode(), (message or b"").decode()))
        return log

    def log_message(self):
        """An FMI 3.0 logMessage callback (no instance name) recording as the FMI 2.0 one."""
        def log(env, status, category, message):
            self.messages.append((status, (category or b"").decode(), (message or b"").decode()))
        _KEPT_CALLBACKS.append(log)
        return log


class Instance:
    """One FMU instance (co-simulation or model exchange), variables by name, of an FMI 2.0
    or FMI 3.0 FMU (from its modelDescription.xml): the methods below hide the version;
    `fmu` is fmpy's FMU2Slave / FMU2Model / FMU3Slave / FMU3Model."""

    def __init__(self, filename: str, kind: str = "CoSimulation", name: str = "instance",
                 logging_on: bool = False) -> None:
        self.md = read_model_description(filename)
        self.version = 3 if self.md.fmiVersion.startswith("3") else 2
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = LogRecorder()
        self._dir = extract(filename)
        cs = kind == "CoSimulation"
        iface = self.md.coSimulation if cs else self.md.modelExchange
        if self.version == 2:
            cls = FMU2Slave if cs else FMU2Model
            self.fmu = cls(guid=self.md.guid, unzipDirectory=self._dir,
                           modelIdentifier=iface.modelIdentifier, instanceName=name)
            self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging_on)
        else:
            cls = FMU3Slave if cs else FMU3Model
            self.fmu = cls(guid=self.md.instantiationToken, unzipDirectory=self._dir,
                           modelIdentifier=iface.modelIdentifier, instanceName=name)
            self.fmu.instantiate(loggingOn=logging_on, logMessage=self.log.log_message())

    def vr(self, names: Sequence[str]) -> List[int]:
        return [self.vars[n].valueReference for n in names]

    def enter_initialization(self, start_time: float = 0.0, tolerance: Optional[float] = None,
                             stop_time: Optional[float] = None) -> None:
        """fmi2SetupExperiment + fmi2EnterInitializationMode, or fmi3EnterInitializationMode."""
        if self.version == 2:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=start_time,
                                     stopTime=stop_time)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=start_time,
                                             stopTime=stop_time)

    def initialize(self, start_values: Optional[Mapping[str, float]] = None,
                   start_time: float = 0.0, tolerance: Optional[float] = None,
                   stop_time: Optional[float] = None) -> Instance:
        self.enter_initialization(start_time, tolerance, stop_time)
        self.set(**(start_values or {}))
        self.fmu.exitInitializationMode()
        return self

    def set(self, **values) -> None:
        for name, value in values.items():
            v = self.vars[name]
            vr = [v.valueReference]
            if v.type in ("Integer", "Int32") or (v.type == "Enumeration" and self.version == 2):
                self.fmu.setInteger(vr, [int(value)]) if self.version == 2 else \
                    self.fmu.setInt32(vr, [int(value)])
            elif v.type == "Enumeration":
                self.fmu.setInt64(vr, [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif v.type == "String":
                self.fmu.setString(vr, [value])
            elif self.version == 2:
                self.fmu.setReal(vr, [float(value)])
            else:
                self.fmu.setFloat64(vr, [float(value)])

    def get(self, names: Sequence[str]) -> np.ndarray:
        vrs = self.vr(names)
        return np.array(self.fmu.getReal(vrs) if self.version == 2 else self.fmu.getFloat64(vrs))

    def step(self, t: float, h: float):
        return self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def run(self, t0: float, t1: float, h: float, names: Sequence[str]) -> np.ndarray:
        """Step from t0 to t1 (a multiple of h later); rows of `names` at t0, t0 + h, ..."""
        n = int(round((t1 - t0) / h))
        rows = [self.get(names)]
        for k in range(n):
            t = t0 + k * h
            self.step(t, t0 + (k + 1) * h - t)
            rows.append(self.get(names))
        return np.array(rows)

    # FMU state (fmpy spells it FMUstate for FMI 2.0, FMUState for FMI 3.0)
    def get_state(self):
        return self.fmu.getFMUstate() if self.version == 2 else self.fmu.getFMUState()

    def set_state(self, state) -> None:
        self.fmu.setFMUstate(state) if self.version == 2 else self.fmu.setFMUState(state)

    def free_state(self, state) -> None:
        self.fmu.freeFMUstate(state) if self.version == 2 else self.fmu.freeFMUState(state)

    def serialize(self, state) -> bytes:
        return (self.fmu.serializeFMUstate(state) if self.version == 2
                else self.fmu.serializeFMUState(state))

    def deserialize(self, data: bytes):
        return (self.fmu.deSerializeFMUstate(data) if self.version == 2
                else self.fmu.deserializeFMUState(data))

    # model exchange: fmpy takes ctypes pointers
    def _vector(self, function, n: int = 6) -> np.ndarray:
        x = np.zeros(n)
        function(x.ctypes.data_as(POINTER(c_double)), n)
        return x

    def states(self) -> np.ndarray:
        return self._vector(self.fmu.getContinuousStates)

    def derivatives(self) -> np.ndarray:
        return self._vector(self.fmu.getDerivatives if self.version == 2
                            else self.fmu.getContinuousStateDerivatives)

    def nominals(self) -> np.ndarray:
        return self._vector(self.fmu.getNominalsOfContinuousStates)

    def set_states(self, x: Sequence[float]) -> None:
        x = np.ascontiguousarray(x, dtype=float)
        self.fmu.setContinuousStates(x.ctypes.data_as(POINTER(c_double)), len(x))

    def new_discrete_states(self) -> None:
        """fmi2NewDiscreteStates / fmi3UpdateDiscreteStates (model exchange, event mode)."""
        self.fmu.newDiscreteStates() if self.version == 2 else self.fmu.updateDiscreteStates()

    def last_successful_time(self, step_result=None) -> float:
        """fmi2GetRealStatus(fmi2LastSuccessfulTime), or fmi3DoStep's lastSuccessfulTime."""
        return self.fmu.getRealStatus(kind=2) if self.version == 2 else step_result[3]

    def free(self) -> None:
        self.fmu.freeInstance()


def outputs(filename: str) -> List[str]:
    return [v.name for v in read_model_description(filename).modelVariables
            if v.causality == "output"]


def python_signal(res, name: str) -> np.ndarray:
    """A SimulationResult column named as the FMU outputs are (x_R -> reference.x;
    controller_tau -> controller_state["tau"], theta_hat_m11 -> theta_hat["m11"], zeros
    where the controller has no such state, as the FMUs output)."""
    for prefix, states in (("controller_", res.controller_state), ("theta_hat_", res.theta_hat)):
        if name.startswith(prefix):
            state = name[len(prefix):]
            if state in states:
                return np.asarray(states[state])
            return np.zeros_like(np.asarray(res.t))
    if name.endswith("_R"):
        return np.asarray(getattr(res.reference, name[:-2]))
    return np.asarray(getattr(res, name))


def worst_relative(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max(1, |b|)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def compare_closed_loop(fmu_result, res, names: Sequence[str],
                        rel: float = REL) -> Dict[str, float]:
    """Every output, every sample, within rel * max(1, |value|); returns the worst per name."""
    np.testing.assert_allclose(fmu_result["time"], res.t, rtol=0, atol=1e-9)
    worst = {n: worst_relative(fmu_result[n], python_signal(res, n)) for n in names}
    bad = {n: w for n, w in worst.items() if not w <= rel}
    assert not bad, f"outputs differing by more than {rel} * max(1, |value|): {bad}"
    return worst


def rerun_bounds(names: Sequence[str], horizon: float, rtol: float = 1e-8,
                 atol: float = 1e-10) -> np.ndarray:
    """Bounds on |re-run - run|, per output in `names`, for two runs of the same problem over
    `horizon` seconds that differ by a solver restart (an FMU state restored: CVODE is
    reinitialized and takes other steps). Each run's global error is at most the sum of
    its local errors: one local tolerance rtol |y| + atol per step, |y| <= 12 (positions on
    the 10 m circle; rtol, atol the FMUs' defaults), about 10 steps per second (measured
    with a Stepper of the same set-ups: 7.8 /s on the circle, 6.4 /s on the figure-eight);
    for 10 s that is tests/cpp/test_steppers.cpp's kRerunTol. States, errors and the
    reference (integrated in the same problem) get that bound. The forces see a state
    difference eps through the default controller (m11 = 215 kg, m33 = 80 kg m^2, kp = 25,
    kd = 5, L = 1 m): the look-ahead point and its velocity move by at most (2 + L) eps,
    F_u = m11 u'_cmd and F_r = m33 r'_cmd with r'_cmd = (...) / L, so
    |dF| <= max(m11, m33 / L) (kp + kd) (2 + L) eps."""
    steps = 10.0 * horizon
    state_bound = steps * (rtol * 12.0 + atol)
    force_gain = max(215.0, 80.0 / 1.0) * (25.0 + 5.0) * (2.0 + 1.0)
    return np.array([force_gain * state_bound if n in ("F_u", "F_r") else state_bound
                     for n in names])


def paper_controller(params=None, **kw):
    params = params or at.VehicleParams.paper()
    return at.InverseDynamicsController(params, kp=kw.get("kp", 25.0), kd=kw.get("kd", 5.0),
                                        lookahead=kw.get("lookahead", 1.0),
                                        F_u_max=kw.get("F_u_max"), F_r_max=kw.get("F_r_max"))


def load_cosim_example():
    """examples/fmu/cosim_plant_tracker.py as a module (its cosimulate() master)."""
    found = importlib.util.spec_from_file_location(
        "cosim_plant_tracker",
        pathlib.Path(__file__).resolve().parents[2] / "examples" / "fmu" / "cosim_plant_tracker.py")
    module = importlib.util.module_from_spec(found)
    found.loader.exec_module(module)
    return module


def cosimulate_on_line(fmus, h: float, t_end: float, tracker_start: Mapping[str, Any],
                       plant_params=None):
    """AUVPlant and AUVTracker coupled by the example master at step h on a line along x
    through the origin at 0.3 m/s, the vehicle at rest 3 m to its left; the tracker's
    start values `tracker_start` (controller, gains) on top of the line's, the plant's
    parameters `plant_params` (a VehicleParams; default the FMU's)."""
    line = dict(path_type=1, path_speed=0.3, path_heading=0.0, path_x0=0.0, path_y0=0.0)
    plant = dict(x0=0.0, y0=3.0, psi0=0.0, u0=0.0, v0=0.0, r0=0.0)
    if plant_params is not None:
        plant.update({n: getattr(plant_params, n) for n in
                      ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")})
    return load_cosim_example().cosimulate(fmus["AUVPlant"], fmus["AUVTracker"], h, t_end,
                                           plant_start=plant,
                                           tracker_start=dict(line, **tracker_start))
