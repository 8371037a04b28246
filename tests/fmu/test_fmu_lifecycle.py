"""FMI life cycle of the three FMUs, FMI 2.0 and FMI 3.0 (the tests taking `fmus_any` run
for both): several instances, Reset, FMU state get/set and serialization, bad parameters
(Error at ExitInitializationMode with a logged message, the process survives), illegal
call sequences and unsupported functions."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

import auvtrack as at

from fmu_helpers import Instance, LogRecorder, outputs, python_signal, rerun_bounds, worst_relative

FMI2_ERROR = 3  # also fmi3Error


def _version(filename: str) -> int:
    return 3 if read_model_description(filename).fmiVersion.startswith("3") else 2


def test_two_instances_in_one_process_are_independent(fmus_any):
    fmus = fmus_any
    names = outputs(fmus["AUVClosedLoop"])
    # Both stop at 100 s as simulate(t_end=100) does (CVODE never steps past its stop
    # time), so each instance must reproduce its Python run to rounding, not merely to the
    # solver tolerance: any coupling between the instances would show.
    a = Instance(fmus["AUVClosedLoop"], name="a").initialize(stop_time=100.0)
    b = Instance(fmus["AUVClosedLoop"], name="b").initialize(dict(path_type=2, controller=1),
                                                             stop_time=100.0)
    rows_a, rows_b = [a.get(names)], [b.get(names)]
    for k in range(200):  # interleaved steps
        a.step(k * 0.5, 0.5)
        b.step(k * 0.5, 0.5)
        rows_a.append(a.get(names))
        rows_b.append(b.get(names))
    a.free()
    b.free()
    params = at.VehicleParams.paper()
    ref_a = at.Scenario.paper().run(t_end=100.0, dt=0.5)
    ref_b = at.simulate(params, at.FigureEight(),
                        at.PaperInverseDynamicsController(params, kp=25.0, kd=5.0),
                        t_end=100.0, dt=0.5, initial_error=(0.5, 1.0, 1.0))
    for rows, ref in ((rows_a, ref_a), (rows_b, ref_b)):
        rows = np.array(rows)
        for j, n in enumerate(names):
            assert worst_relative(rows[:, j], python_signal(ref, n)) <= 1e-12, n
    # a plant and a tracker instance alive at the same time as well
    p = Instance(fmus["AUVPlant"]).initialize()
    t = Instance(fmus["AUVTracker"]).initialize()
    p.free()
    t.free()


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVPlant", "AUVTracker"])
def test_reset_and_rerun_is_identical(fmus_any, name):
    fmus = fmus_any
    names = outputs(fmus[name])
    inst = Instance(fmus[name])
    start = dict(F_u=30.0, F_r=-1.0) if name == "AUVPlant" else {}
    first = inst.initialize(start).run(0.0, 50.0, 0.1, names)
    inst.fmu.terminate()
    inst.fmu.reset()
    second = inst.initialize(start).run(0.0, 50.0, 0.1, names)
    np.testing.assert_array_equal(first, second)
    # reset also restores the start values of parameters set before
    inst.fmu.reset()
    third = inst.initialize().run(0.0, 1.0, 0.1, names)
    if name == "AUVPlant":
        assert not np.array_equal(third[-1], first[10])  # other forces held
    inst.free()


def _state_cycle(inst, names, kind, serialize):
    """Run to 10 s, save, run to 20 s, restore, run to 20 s again."""
    h = 0.1
    inst.run(0.0, 10.0, h, names)
    at10 = inst.get(names)
    state = inst.get_state()
    first = inst.run(10.0, 20.0, h, names)
    if serialize:
        data = inst.serialize(state)
        inst.free_state(state)
        assert isinstance(data, bytes) and len(data) > 100
        state = inst.deserialize(data)
    inst.set_state(state)
    np.testing.assert_array_equal(inst.get(names), at10)
    second = inst.run(10.0, 20.0, h, names)
    inst.free_state(state)
    return first, second


@pytest.mark.parametrize("serialize", [False, True], ids=["state", "serialized"])
@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVPlant", "AUVTracker"])
def test_get_state_run_set_state_rerun(fmus_any, name, serialize):
    fmus = fmus_any
    names = outputs(fmus[name])
    inst = Instance(fmus[name]).initialize(dict(F_u=30.0, F_r=-1.0) if name == "AUVPlant" else {})
    first, second = _state_cycle(inst, names, "CoSimulation", serialize)
    inst.free()
    # equal to the solver tolerance (the restore reinitializes CVODE): see rerun_bounds
    bound = rerun_bounds(names, horizon=10.0)
    worst = dict(zip(names, np.max(np.abs(second - first), axis=0)))
    assert np.all(np.abs(second - first) <= bound), worst
    assert not np.array_equal(first[0], first[-1])


def test_state_restores_parameters_and_inputs_into_another_instance(fmus_any):
    fmus = fmus_any
    names = outputs(fmus["AUVClosedLoop"])
    a = Instance(fmus["AUVClosedLoop"], name="a").initialize(dict(path_type=2, X_ext=3.0))
    a.run(0.0, 10.0, 0.5, names)
    data = a.serialize(a.get_state())
    expected = a.run(10.0, 30.0, 0.5, names)
    b = Instance(fmus["AUVClosedLoop"], name="b").initialize()  # defaults: circle, no X_ext
    b.set_state(b.deserialize(data))
    got = b.run(10.0, 30.0, 0.5, names)
    # the same run up to the solver restart of the restore (see rerun_bounds)
    bound = rerun_bounds(names, horizon=20.0)
    worst = dict(zip(names, np.max(np.abs(got - expected), axis=0)))
    assert np.all(np.abs(got - expected) <= bound), worst
    # a state of another FMU is refused
    p = Instance(fmus["AUVPlant"]).initialize()
    with pytest.raises(FMICallException):
        p.deserialize(data)
    assert "another FMU" in p.log.text()
    for i in (a, b, p):
        i.free()


def test_model_exchange_state(fmus_any):
    me = Instance(fmus_any["AUVPlant"], "ModelExchange").initialize()
    me.new_discrete_states()
    me.fmu.enterContinuousTimeMode()
    me.fmu.setTime(3.0)
    me.set_states([1, 2, 3, 4, 5, 6])
    me.set(F_u=7.0)
    state = me.get_state()
    me.fmu.setTime(4.0)
    me.set_states([0] * 6)
    me.set(F_u=0.0)
    me.set_state(me.deserialize(me.serialize(state)))
    np.testing.assert_array_equal(me.states(), [1, 2, 3, 4, 5, 6])
    assert me.get(["F_u"])[0] == 7.0
    np.testing.assert_allclose(
        me.derivatives(),
        at.Vehicle(at.VehicleParams.paper()).derivatives([1, 2, 3, 4, 5, 6], 7.0, 0.0),
        rtol=1e-14)
    me.free()


BAD = [
    ("AUVClosedLoop", dict(m22=215.0), ["m11", "m22"]),
    ("AUVTracker", dict(m22=215.0), ["m11", "m22"]),
    ("AUVClosedLoop", dict(m33=-80.0), ["m33"]),
    ("AUVTracker", dict(m11=-1.0), ["m11"]),
    ("AUVPlant", dict(m22=-265.0), ["m22"]),
    ("AUVClosedLoop", dict(path_rate=0.0), ["path_rate"]),
    ("AUVTracker", dict(path_type=2, path_rate=0.0), ["path_rate"]),
    ("AUVClosedLoop", dict(path_type=7), ["path_type", "7"]),
    ("AUVTracker", dict(path_type=7), ["path_type"]),
    ("AUVClosedLoop", dict(controller=7), ["controller", "7"]),
    ("AUVTracker", dict(controller=6), ["controller", "6"]),
    ("AUVClosedLoop", dict(controller=2, lookahead_distance=0.0), ["lookahead_distance"]),
    ("AUVTracker", dict(controller=3, sigma=-1.0), ["sigma"]),
    ("AUVClosedLoop", dict(controller=4, U_d=-0.1), ["U_d", "0 for the path speed"]),
    ("AUVClosedLoop", dict(path_type=3, waypoint_degree=6), ["waypoint_degree", "odd"]),
    ("AUVTracker", dict(path_type=3, waypoint_degree=17), ["waypoint_degree"]),
    ("AUVClosedLoop", dict(path_type=3, path_speed=0.0), ["path_speed"]),
    ("AUVClosedLoop", dict(F_u_max=-5.0), ["F_u_max"]),
    ("AUVClosedLoop", dict(path_radius=float("nan")), ["path_radius"]),
    ("AUVPlant", dict(Xu=-1.0), ["Xu"]),
    ("AUVPlant", dict(atol=0.0), ["atol"]),
]


@pytest.mark.parametrize("name,start_values,words", BAD,
                         ids=[f"{n}-{'-'.join(sv)}" for n, sv, _ in BAD])
def test_bad_parameters_fail_at_exit_initialization_mode(fmus_any, name, start_values, words):
    fmus = fmus_any
    v = _version(fmus[name])
    log = LogRecorder()
    with pytest.raises(FMICallException) as e:
        simulate_fmu(fmus[name], output_interval=0.1, stop_time=1.0, start_values=start_values,
                     logger=log.log_function(v))
    assert e.value.status == FMI2_ERROR
    assert f"fmi{v}ExitInitializationMode" in str(e.value)
    errors = [m for s, c, m in log.messages if s == FMI2_ERROR]
    assert len(errors) == 1 and errors[0].startswith(f"fmi{v}ExitInitializationMode: "), \
        log.messages
    for w in words:
        assert w in errors[0], errors[0]
    # the process survives and a good run works
    f = simulate_fmu(fmus[name], output_interval=0.5, stop_time=1.0)
    assert len(f) == 3


def test_error_state_reset_and_fixed_parameters(fmus_any):
    inst = Instance(fmus_any["AUVClosedLoop"])
    inst.enter_initialization(start_time=0.0)
    inst.set(m22=200.0)  # accepted while being set; checked when initialization ends
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    assert "m11" in inst.log.text()
    with pytest.raises(FMICallException):  # state Error: no stepping
        inst.step(0.0, 0.1)
    assert "not allowed in state Error" in inst.log.text()
    inst.fmu.reset()  # back to Instantiated with the start values
    inst.initialize()
    assert inst.get(["m22"])[0] == 265.0
    with pytest.raises(FMICallException):  # a fixed parameter after initialization
        inst.set(m22=300.0)
    assert "fixed parameter" in inst.log.text()
    inst.free()


def test_illegal_calls_and_unsupported_functions_are_errors_with_a_reason(fmus):
    inst = Instance(fmus["AUVClosedLoop"])
    with pytest.raises(FMICallException):  # before initialization
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    assert "fmi2DoStep is not allowed in state Instantiated" in inst.log.text()
    inst.fmu.reset()
    inst.initialize()
    for call, reason in [
        (lambda: inst.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.1),
         "differs from the FMU time"),
        (lambda: inst.set(x=1.0), "not settable"),
        (lambda: inst.set(X_ext=float("nan")), "must be finite"),
        (lambda: inst.fmu.getReal([9999]), "unknown value reference"),
        (lambda: inst.fmu.getInteger([0]), "is a Real variable"),
        (lambda: inst.fmu.getBoolean([0]), "is a Real variable"),
        (lambda: inst.fmu.getString([0]), "is a Real variable"),
        (lambda: inst.fmu.setString([inst.vr(["waypoints"])[0]], ["0,0;1,1"]),
         "fixed parameter"),
        (lambda: inst.fmu.getDirectionalDerivative([0], [1], [1.0]), "not supported"),
        (lambda: inst.fmu.getRealOutputDerivatives([0], [1]), "not supported"),
        (lambda: inst.fmu.cancelStep(), "not supported"),
    ]:
        inst.fmu.reset()
        inst.initialize()
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == FMI2_ERROR
        assert reason in inst.log.messages[-1][2], (reason, inst.log.messages[-1])
    inst.free()
    # An FMU without Boolean (String) variables says so: AUVPlant (AUVTracker has the
    # Boolean waypoint_closed and the String waypoints).
    for call, type_ in [(lambda fmu: fmu.getBoolean([0]), "Boolean"),
                        (lambda fmu: fmu.getString([0]), "String"),
                        (lambda fmu: fmu.setString([0], ["x"]), "String")]:
        inst = Instance(fmus["AUVPlant"]).initialize()
        with pytest.raises(FMICallException) as e:
            call(inst.fmu)
        assert e.value.status == FMI2_ERROR
        assert f"no {type_} variables" in inst.log.messages[-1][2], inst.log.messages[-1]
        inst.free()


def test_instantiate_checks_guid_and_interface(fmus):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Model, FMU2Slave
    md = read_model_description(fmus["AUVClosedLoop"])
    d = extract(fmus["AUVClosedLoop"])
    log = LogRecorder()
    wrong = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=d,
                      modelIdentifier="AUVClosedLoop", instanceName="x")
    with pytest.raises(Exception, match="Failed to instantiate"):
        wrong.instantiate(callbacks=log.callbacks)
    assert "does not match this FMU's GUID" in log.text()
    me = FMU2Model(guid=md.guid, unzipDirectory=d, modelIdentifier="AUVClosedLoop",
                   instanceName="y")
    with pytest.raises(Exception, match="Failed to instantiate"):
        me.instantiate(callbacks=log.callbacks)
    assert "does not provide model exchange" in log.text()


def test_debug_logging_categories(fmus_any):
    fmus = fmus_any
    md = read_model_description(fmus["AUVPlant"])
    assert {c.name for c in md.logCategories} >= {"logCalls", "logSolver", "logStatusError"}
    inst = Instance(fmus["AUVPlant"])
    inst.fmu.setDebugLogging(True, ["logCalls"])
    inst.initialize().run(0.0, 0.2, 0.1, ["x"])
    calls = [m for s, c, m in inst.log.messages if c == "logCalls"]
    assert any(m.startswith(f"fmi{inst.version}DoStep") for m in calls)
    assert not [m for s, c, m in inst.log.messages if c == "logSolver"]
    inst.fmu.setDebugLogging(False, [])
    n = len(inst.log.messages)
    inst.run(0.2, 0.4, 0.1, ["x"])
    assert len(inst.log.messages) == n
    inst.free()


def test_outputs_in_initialization_mode_follow_the_parameters(fmus_any):
    inst = Instance(fmus_any["AUVClosedLoop"])
    inst.enter_initialization(start_time=0.0)
    np.testing.assert_allclose(inst.get(["x", "y", "x_e", "y_e"]), [0.5, 11.0, 0.5, 1.0],
                               atol=1e-12)
    inst.set(x_e0=-2.0, path_radius=20.0)  # the initial unknowns follow
    np.testing.assert_allclose(inst.get(["x", "y", "x_e", "y_R"]), [-2.0, 21.0, -2.0, 20.0],
                               atol=1e-12)
    inst.fmu.exitInitializationMode()
    np.testing.assert_allclose(inst.get(["x", "y"]), [-2.0, 21.0], atol=1e-12)
    inst.free()


def test_do_step_beyond_the_stop_time_is_an_error(fmus_any):
    inst = Instance(fmus_any["AUVTracker"]).initialize(stop_time=1.0)
    inst.run(0.0, 1.0, 0.5, ["F_u"])
    with pytest.raises(FMICallException):
        inst.step(1.0, 0.5)
    assert "beyond stopTime" in inst.log.text()
    inst.free()


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVPlant", "AUVTracker"])
def test_accumulated_master_grid_may_end_a_rounding_error_past_stop_time(fmus_any, name):
    """A master stepping by accumulation (199 * 0.1 + 0.1 = 20.000000000000004) reaches
    stopTime = 20 a rounding error late: the last step ends at stopTime, no error."""
    inst = Instance(fmus_any[name])
    inst.initialize(dict(F_u=8.0, F_r=-0.5) if name == "AUVPlant" else {}, stop_time=20.0)
    t = 0.0
    for _ in range(200):
        result = inst.step(t, 0.1)
        t += 0.1
    assert t > 20.0  # the premise: the accumulated grid overshoots
    assert inst.last_successful_time(result) == 20.0
    with pytest.raises(FMICallException):  # a real step past stopTime is still refused
        inst.step(20.0, 0.1)
    inst.free()


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVPlant", "AUVTracker"])
def test_a_first_step_of_a_few_roundings_is_fine(fmus_any, name):
    """A master's first step of a rounding unit or two after the start time (which CVODE
    refuses to start over: CV_TOO_CLOSE) succeeds, and the following step lands where one
    step over the whole interval does, bit for bit."""
    names = outputs(fmus_any[name])
    start = dict(F_u=8.0, F_r=-0.5) if name == "AUVPlant" else {}
    one = Instance(fmus_any[name]).initialize(start, start_time=5.0)
    one.step(5.0, 1.0)
    expected = one.get(names)
    one.free()
    two = Instance(fmus_any[name]).initialize(start, start_time=5.0)
    tiny = np.nextafter(5.0, 6.0) - 5.0
    two.step(5.0, tiny)
    two.step(5.0 + tiny, 6.0 - (5.0 + tiny))
    np.testing.assert_array_equal(two.get(names), expected)
    two.free()


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVPlant", "AUVTracker"])
def test_a_start_time_too_coarse_to_integrate_on_is_an_error(fmus_any, name):
    """At 1e15 s neighbouring doubles are 0.125 s apart: every FMU refuses the start time
    at ExitInitializationMode, naming it and the limit (AUVPlant used to integrate there,
    60-150 % wrong over a step of a second)."""
    inst = Instance(fmus_any[name])
    inst.enter_initialization(1e15, None, None)
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    assert "t0: lost double precision" in inst.log.text()
    inst.free()
