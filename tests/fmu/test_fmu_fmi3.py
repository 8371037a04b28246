"""The FMI 3.0 builds (fmus/fmi3/<Name>.fmu): the same model behind the FMI 3.0 ABI.

What both versions share (life cycle, FMU states, bad parameters, the comparisons with
simulate()) runs for both through the `fmus_any` fixture in the other test files; here
what is FMI 3.0's own: validation, equality with the FMI 2.0 FMU, the exported API, the
functions the FMUs do not provide, instantiation and argument checks."""

from __future__ import annotations

import ctypes
import pathlib
import re
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

import auvtrack as at
import auvtrack.fmu

from fmu_helpers import Instance, LogRecorder, compare_closed_loop, outputs, worst_relative

FMI3_ERROR = 3
NAMES = ["AUVClosedLoop", "AUVPlant", "AUVTracker"]


@pytest.mark.parametrize("name", NAMES)
def test_validate_fmu_reports_no_problem(fmus3, name):
    assert validate_fmu(fmus3[name]) == []
    md = read_model_description(fmus3[name])
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None
    assert (md.modelExchange is not None) == (name == "AUVPlant")


@pytest.mark.parametrize("name", NAMES)
def test_same_variables_and_value_references_as_fmi2(fmus, fmus3, name):
    v2 = {v.name: v for v in read_model_description(fmus[name]).modelVariables}
    v3 = {v.name: v for v in read_model_description(fmus3[name]).modelVariables}
    assert v3.pop("time").causality == "independent"
    assert v2.keys() == v3.keys()
    for n, a in v2.items():
        b = v3[n]
        assert (a.valueReference, a.causality, a.variability, a.start) == (
            b.valueReference, b.causality, b.variability, b.start), n


def _inputs(name):
    """Start values that make every FMU move: the plant pushed, the others defaults."""
    return dict(F_u=120.0, F_r=-4.0, V_cx=0.1) if name == "AUVPlant" else {}


@pytest.mark.parametrize("name", NAMES)
def test_co_simulation_equals_the_fmi2_fmu(fmus, fmus3, name):
    """The same adapter, inputs and grid behind both ABIs: the same numbers, to the bit."""
    kw = dict(output_interval=0.5, stop_time=120.0, start_values=_inputs(name))
    r2 = simulate_fmu(fmus[name], **kw)
    r3 = simulate_fmu(fmus3[name], **kw)
    names = outputs(fmus[name])
    assert len(r3) == len(r2) == 241
    for n in names:
        np.testing.assert_array_equal(r3[n], r2[n], err_msg=n)
    assert not np.array_equal(r3[names[0]][0], r3[names[0]][-1]) or name == "AUVTracker"


def test_closed_loop_co_simulation_equals_simulate(fmus3):
    f = simulate_fmu(fmus3["AUVClosedLoop"], output_interval=0.1, stop_time=100.0)
    res = at.Scenario.paper().run(t_end=100.0, dt=0.1)
    compare_closed_loop(f, res, outputs(fmus3["AUVClosedLoop"]))


def test_plant_model_exchange_equals_fmi2_and_co_simulation(fmus, fmus3):
    """fmpy integrates the model exchange FMU with its own CVode: the same solver on the
    same derivatives gives the FMI 2.0 numbers exactly; against the co-simulation run (the
    core's CVODE, rtol 1e-8) both solvers' errors add up, within 1e-6 relative at the
    importer's relative_tolerance 1e-10."""
    kw = dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
              output_interval=0.5, stop_time=120.0, start_values=_inputs("AUVPlant"))
    me3 = simulate_fmu(fmus3["AUVPlant"], **kw)
    me2 = simulate_fmu(fmus["AUVPlant"], **kw)
    cs3 = simulate_fmu(fmus3["AUVPlant"], output_interval=0.5, stop_time=120.0,
                       start_values=_inputs("AUVPlant"))
    for n in ("x", "y", "psi", "u", "v", "r", "u_r", "v_r"):
        np.testing.assert_array_equal(me3[n], me2[n], err_msg=n)
        assert worst_relative(me3[n], cs3[n]) <= 1e-6, n
    assert abs(me3["x"][-1] - me3["x"][0]) > 1.0  # it moved


def _exported_api(header: str):
    return re.findall(r"^#define (fmi3\w+)\s+fmi3FullName", header, re.M)


@pytest.mark.parametrize("name", NAMES)
def test_every_fmi3_function_is_exported(fmus3, name):
    header = (pathlib.Path(fmpy.__file__).parent / "c-code" / "fmi3Functions.h").read_text()
    functions = _exported_api(header)
    assert len(functions) > 60  # the whole API
    d = extract(fmus3[name])
    lib = ctypes.CDLL(str(pathlib.Path(d) / "binaries" / "x86_64-linux" / f"{name}.so"))
    missing = [f for f in functions if not hasattr(lib, f)]
    assert missing == []
    assert not hasattr(lib, "fmi2DoStep")  # only the FMI 3.0 API


def _slave(filename, name="x", token=None, **kw):
    md = read_model_description(filename)
    d = extract(filename)
    log = LogRecorder()
    fmu = FMU3Slave(guid=token or md.instantiationToken, unzipDirectory=d,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    return fmu, log, kw


def test_instantiate_checks_token_interface_and_event_mode(fmus3):
    fmu, log, _ = _slave(fmus3["AUVClosedLoop"], token="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(logMessage=log.log_message())
    assert "does not match this FMU's" in log.text()
    fmu, log, _ = _slave(fmus3["AUVClosedLoop"])
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(logMessage=log.log_message(), eventModeUsed=True)
    assert "no event mode in co-simulation" in log.text()
    md = read_model_description(fmus3["AUVClosedLoop"])
    me = FMU3Model(guid=md.instantiationToken, unzipDirectory=extract(fmus3["AUVClosedLoop"]),
                   modelIdentifier="AUVClosedLoop", instanceName="y")
    log = LogRecorder()
    with pytest.raises(Exception, match="Failed to instantiate"):
        me.instantiate(logMessage=log.log_message())
    assert "does not provide model exchange" in log.text()


def test_bad_inputs_and_unsupported_functions_are_fmi3_errors_with_a_reason(fmus3):
    inst = Instance(fmus3["AUVClosedLoop"])
    assert inst.version == 3
    with pytest.raises(FMICallException):  # before initialization
        inst.step(0.0, 0.1)
    assert "fmi3DoStep is not allowed in state Instantiated" in inst.log.text()
    path_type = inst.vr(["path_type"])
    for call, reason in [
        (lambda: inst.step(1.0, 0.1), "differs from the FMU time"),
        (lambda: inst.set(x=1.0), "not settable"),
        (lambda: inst.set(X_ext=float("nan")), "must be finite"),
        (lambda: inst.fmu.getFloat64([9999]), "unknown value reference"),
        (lambda: inst.fmu.getInt32(path_type), "is an Enumeration variable"),
        (lambda: inst.fmu.getInt64([0]), "is a Real variable"),
        (lambda: inst.fmu.getFloat32([0]), "no Float32 variables"),
        (lambda: inst.fmu.getUInt8([0]), "no UInt8 variables"),
        (lambda: inst.fmu.setInt64(path_type, [1]), "fixed parameter"),
        (lambda: inst.fmu.getDirectionalDerivative([0], [1], [1.0]), "not supported"),
        (lambda: inst.fmu.enterConfigurationMode(), "not supported"),
        (lambda: inst.fmu.enterStepMode(), "not supported"),
        (lambda: inst.fmu.enterEventMode(), "model exchange function"),
    ]:
        inst.fmu.reset()
        inst.initialize()
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == FMI3_ERROR
        assert reason in inst.log.messages[-1][2], (reason, inst.log.messages[-1])
    inst.free()


def test_enumerations_are_int64_in_fmi3(fmus3):
    inst = Instance(fmus3["AUVClosedLoop"])
    inst.enter_initialization(stop_time=20.0)  # simulate() stops CVODE at t_end too
    vr = inst.vr(["path_type", "controller"])
    assert list(inst.fmu.getInt64(vr)) == [0, 0]
    inst.fmu.setInt64(vr, [2, 1])  # figure-eight, paper-literal
    assert list(inst.fmu.getInt64(vr)) == [2, 1]
    inst.fmu.exitInitializationMode()
    rows = inst.run(0.0, 20.0, 0.5, ["x", "y"])
    inst.free()
    params = at.VehicleParams.paper()
    ref = at.simulate(params, at.FigureEight(), at.PaperInverseDynamicsController(
        params, kp=25.0, kd=5.0), t_end=20.0, dt=0.5, initial_error=(0.5, 1.0, 1.0))
    assert worst_relative(rows[:, 0], ref.x) <= 1e-12


def test_shipped_fmi3_fmus_are_the_path_of_version_3():
    for name in NAMES:
        p = auvtrack.fmu.path(name, fmi_version=3)
        assert p.parent.name == "fmi3" and p.name == f"{name}.fmu"
        assert read_model_description(str(p)).fmiVersion == "3.0"
    with pytest.raises(ValueError, match="fmi_version"):
        auvtrack.fmu.path("AUVPlant", fmi_version=4)


def test_export_of_version_3(tmp_path):
    written = auvtrack.fmu.export("AUVTracker", tmp_path, fmi_version=3)
    assert written == tmp_path / "AUVTracker_fmi3.fmu"
    assert read_model_description(str(written)).fmiVersion == "3.0"
    assert auvtrack.fmu.export("AUVTracker", tmp_path) == tmp_path / "AUVTracker.fmu"


@pytest.mark.parametrize("name", NAMES)
def test_documentation_names_the_fmi3_functions(fmus3, name):
    with zipfile.ZipFile(fmus3[name]) as z:
        html = z.read("documentation/index.html").decode()
    what, variables = html.split("<h2>Variables</h2>")
    assert "FMI 3.0" in what and "fmi3DoStep" in what
    assert "fmi2" not in what  # (the variables table: rtol's description names both)


@pytest.mark.parametrize("value", [2**32 + 2, -(2**32) + 2, 2**53 + 1])
def test_an_int64_beyond_the_int32_range_of_an_enumeration_is_refused_when_set(fmus3, value):
    # The Enumerations hold Int32 values internally: a wider fmi3Int64 must be refused at
    # fmi3SetInt64 naming the variable and the value, not wrapped/saturated to another
    # number (it used to be accepted and reported as -2147483648 at initialization).
    inst = Instance(fmus3["AUVClosedLoop"])
    inst.enter_initialization()
    vr = inst.vr(["controller"])
    with pytest.raises(FMICallException) as e:
        inst.fmu.setInt64(vr, [value])
    assert e.value.status == FMI3_ERROR
    message = inst.log.messages[-1][2]
    assert "controller" in message and str(value) in message, message
    inst.free()
