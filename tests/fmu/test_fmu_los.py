"""The line-of-sight controllers (controller 2, 3, 4) and waypoint paths (path_type 3,
the String parameter `waypoints`) in AUVClosedLoop and AUVTracker: the same numbers as
auvtrack.simulate with the same LOSController, the controller's internal states in the
FMU state, the coupled loop, and the checks of the waypoints string."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

import auvtrack as at

from fmu_helpers import (
    REL,
    Instance,
    LogRecorder,
    compare_closed_loop,
    cosimulate_on_line,
    outputs,
    paper_controller,
    python_signal,
    worst_relative,
)

FMI2_ERROR = 3
PAPER = at.VehicleParams.paper()
MODES = {2: "los", 3: "ilos", 4: "alos"}
LAWNMOWER = "0,0;40,0;40,20;0,20;0,40;40,40"  # the FMUs' default waypoints
T_END, DT = 300.0, 0.5


def _line():
    return dict(path_type=1, path_speed=0.3, path_heading=0.4, path_x0=1.0, path_y0=-2.0), \
        at.StraightLine(start=(1.0, -2.0), heading=0.4, speed=0.3)


def _waypoints():
    text = "0, 0; 30,0 ;30,15;0,15;-5,40"  # blanks around the numbers are allowed
    return dict(path_type=3, waypoints=text, path_speed=0.25, waypoint_degree=7), \
        at.WaypointPath([(0, 0), (30, 0), (30, 15), (0, 15), (-5, 40)], speed=0.25, degree=7)


PATHS = {"line": _line, "waypoints": _waypoints}


def _simulate(path, controller, t_end=T_END, dt=DT):
    return at.simulate(PAPER, path, controller, t_end=t_end, dt=dt, initial_error=(0.5, 1.0, 1.0))


@pytest.mark.parametrize("path_name", sorted(PATHS))
@pytest.mark.parametrize("code", sorted(MODES))
def test_los_closed_loop_equals_simulate(fmus, code, path_name):
    """The same stepping code as simulate(): every output at every sample to the module's
    solver-tolerance bound (fmu_helpers.REL: 1e-6 relative, far above the rtol 1e-8 of both
    runs; in practice they are identical)."""
    start, path = PATHS[path_name]()
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=T_END,
                     start_values=dict(start, controller=code))
    los = at.LOSController(PAPER, path, MODES[code])
    res = _simulate(path, los)
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    # Not vacuous: path following, not the default look-ahead tracking of that path.
    tracking = _simulate(path, paper_controller())
    assert worst_relative(f["F_u"], tracking.F_u) > 1e-2


def test_los_parameters_reach_the_controller(fmus):
    start, path = PATHS["waypoints"]()
    gains = dict(omega_f=0.4, kp_psi=1.5, kd_psi=2.0, ki_psi=0.4, k_u=0.5, ki_u=0.05,
                 sigma=0.1, gamma_a=0.01, k_tau=0.6)
    for code in sorted(MODES):
        f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=200.0,
                         start_values=dict(start, controller=code, lookahead_distance=3.0,
                                           U_d=0.3, F_u_max=60.0, **gains))
        los = at.LOSController(PAPER, path, MODES[code], lookahead_distance=3.0, U_d=0.3,
                               F_u_max=60.0, **gains)
        res = _simulate(path, los, t_end=200.0)
        compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
        default = _simulate(path, at.LOSController(PAPER, path, MODES[code]), t_end=200.0)
        assert worst_relative(f["F_u"], default.F_u) > 1e-2  # the parameters act


def test_lookahead_and_paper_controllers_are_unchanged(fmus):
    """The stateless controllers: identical to simulate(), bit for bit, also on a waypoint
    path (the reference of path_type 3 is the WaypointPath's)."""
    start, path = PATHS["waypoints"]()
    names = outputs(fmus["AUVClosedLoop"])
    for code, ctrl in [(0, paper_controller()),
                       (1, at.PaperInverseDynamicsController(PAPER, kp=25.0, kd=5.0))]:
        for values, p in [(dict(), at.Circle()), (start, path)]:
            f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=100.0,
                             start_values=dict(values, controller=code))
            res = _simulate(p, ctrl, t_end=100.0)
            worst = compare_closed_loop(f, res, names, rel=0.0)
            assert max(worst.values()) == 0.0


@pytest.mark.parametrize("serialize", [False, True], ids=["state", "serialized"])
@pytest.mark.parametrize("code", sorted(MODES))
def test_fmu_state_with_controller_states_reproduces_the_run(fmus, code, serialize):
    """Save at 60 s, run to 120 s, restore (when serialized: into a fresh instance with the
    default parameters, so the state must carry the waypoints string and the controller's
    internal states), run to 120 s again.

    The first run is simulate()'s (the same stepping code: to fmu_helpers.REL). The restore
    reinitializes CVODE, so the re-run differs from it by the solver error only: each run
    keeps its local error below rtol |y| + atol per step (rtol 1e-8, atol 1e-10, |y| <= 150:
    the internal state tau reaches 120 s, positions 40 m), at about 10 steps per second
    (fmu_helpers.rerun_bounds), so over 60 s the states, errors, reference and controller
    states agree to 600 (1e-8 150 + 1e-10) < 1e-3. The forces see such a difference
    through the autopilot (F_r = m33 r'_cmd, F_u = m11 u'_cmd: m33 (kp_psi + kd_psi +
    ki_psi + 3 omega_f^2 + omega_f^3) < 5e2 N m, m11 (k_u + ki_u) < 1e2 N per unit), so to
    below 1 N. Losing a controller state instead moves them by O(1)."""
    start, path = PATHS["waypoints"]()
    names = outputs(fmus["AUVClosedLoop"])
    a = Instance(fmus["AUVClosedLoop"], name="a").initialize(dict(start, controller=code),
                                                              stop_time=T_END)
    a.run(0.0, 60.0, 0.5, names)
    at60 = a.get(names)
    state = a.fmu.getFMUstate()
    first = a.run(60.0, 120.0, 0.5, names)
    res = _simulate(path, at.LOSController(PAPER, path, MODES[code]))  # stops at T_END too
    for j, n in enumerate(names):
        assert worst_relative(first[:, j], python_signal(res, n)[120:241]) <= REL, n
    if serialize:
        data = a.fmu.serializeFMUstate(state)
        b = Instance(fmus["AUVClosedLoop"], name="b").initialize(stop_time=T_END)
        b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(data))
    else:
        b = a
        b.fmu.setFMUstate(state)
    np.testing.assert_array_equal(b.get(names), at60)
    second = b.run(60.0, 120.0, 0.5, names)
    forces = [names.index("F_u"), names.index("F_r")]
    others = [j for j in range(len(names)) if j not in forces]
    assert np.max(np.abs(second[:, others] - first[:, others])) <= 1e-3
    assert np.max(np.abs(second[:, forces] - first[:, forces])) <= 1.0
    assert not np.array_equal(first[0], first[-1])
    assert np.ptp(first[:, names.index("controller_tau")]) > 50.0  # the states evolve
    for i in {id(a): a, id(b): b}.values():
        i.free()


@pytest.mark.parametrize("code", sorted(MODES))
def test_tracker_fmu_state_holds_controller_states_and_measurement(fmus, code):
    """AUVTracker's FMU state carries the internal states and the held measured state: a
    fresh instance restored from it (default parameters and inputs) answers and steps as
    the original, to the solver error of the restart (bounds as for AUVClosedLoop, over
    10 s)."""
    names = outputs(fmus["AUVTracker"])
    line = dict(path_type=1, path_speed=0.3, controller=code)
    measured = dict(x=1.0, y=2.5, psi=0.2, u=0.25, v=0.01, r=-0.01)
    a = Instance(fmus["AUVTracker"], name="a").initialize(dict(line, **measured))
    a.run(0.0, 10.0, 0.5, names)
    a.set(y=2.0, psi=0.1)  # a new measurement, held from now on
    at10 = a.get(names)
    data = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
    first = a.run(10.0, 20.0, 0.5, names)
    b = Instance(fmus["AUVTracker"], name="b").initialize()
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(data))
    np.testing.assert_array_equal(b.get(names), at10)
    second = b.run(10.0, 20.0, 0.5, names)
    forces = [names.index("F_u"), names.index("F_r")]
    others = [j for j in range(len(names)) if j not in forces]
    assert np.max(np.abs(second[:, others] - first[:, others])) <= 1e-3
    assert np.max(np.abs(second[:, forces] - first[:, forces])) <= 1.0
    assert np.ptp(first[:, names.index("controller_psi_f")]) > 1e-3  # the states move
    for i in (a, b):
        i.free()


def _cosimulate(fmus, code, h, t_end):
    return cosimulate_on_line(fmus, h, t_end, dict(controller=code))


@pytest.mark.parametrize("code", sorted(MODES))
def test_tracker_and_plant_coupled_with_los_converge(fmus, code):
    """AUVTracker's internal states are driven by the measured state it is given (held over
    each step): coupled with AUVPlant, each LOS law brings the vehicle onto the line (the
    cross-track error, here y, below 1e-3 m as in the monolithic loop), and the coupled
    loop stays within O(h) of AUVClosedLoop."""
    res = _cosimulate(fmus, code, 0.1, 800.0)
    assert abs(res["y"][0]) == 3.0
    assert np.max(np.abs(res["y"][-100:])) < 1e-3
    mono = simulate_fmu(fmus["AUVClosedLoop"], output_interval=0.1, stop_time=800.0,
                        start_values=dict(path_type=1, path_speed=0.3, controller=code,
                                          x_e0=0.0, y_e0=3.0, psi_e0=0.0))
    np.testing.assert_allclose(res["time"], mono["time"], atol=1e-9)
    gap = np.hypot(res["x"] - mono["x"], res["y"] - mono["y"])
    assert gap.max() < 0.1  # h = 0.1 s of zero-order hold


def test_tracker_internal_states_start_from_the_inputs_set_at_the_start_time(fmus):
    """Inputs set after initialization, before the first step, restart the LOS states from
    them: the same forces as a tracker initialized with those inputs."""
    line = dict(path_type=1, path_speed=0.3, controller=3)
    s = dict(x=0.0, y=3.0, psi=0.0, u=0.0, v=0.0, r=0.0)
    late = Instance(fmus["AUVTracker"], name="late").initialize(line)
    late.get(["F_u"])  # the states of the default inputs (the paper's initial state)
    late.set(**s)
    early = Instance(fmus["AUVTracker"], name="early").initialize(dict(line, **s))
    rows = [i.run(0.0, 5.0, 0.5, ["F_u", "F_r", "x_R"]) for i in (late, early)]
    np.testing.assert_array_equal(rows[0], rows[1])
    for i in (late, early):
        i.free()


# --------------------------------------------------------------- the waypoints string

BAD_WAYPOINTS = [
    ("", {}, ['row 0 ""', "x1,y1;x2,y2"]),
    ("0,0;1", {}, ['row 1 "1"']),
    ("0,0;1,1;", {}, ['row 2 ""']),
    ("0,0;a,1", {}, ['row 1 "a,1"']),
    ("0,0;1,1,2", {}, ['row 1 "1,1,2"']),
    ("0,0;nan,1", {}, ['row 1 "nan,1"']),
    ("0,0;1,inf", {}, ['row 1 "1,inf"']),
    ("0,0;1e400,1", {}, ['row 1 "1e400,1"']),
    ("0,0", {}, ["at least 2"]),
    ("0,0;1,0", {"waypoint_closed": True}, ["at least 3"]),
    ("0,0;3,4;3,4", {}, ["consecutive", "rows 1 and 2"]),
]


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVTracker"])
@pytest.mark.parametrize("text,extra,words", BAD_WAYPOINTS,
                         ids=[repr(b[0]) + ("-closed" if b[1] else "") for b in BAD_WAYPOINTS])
def test_bad_waypoints_fail_at_exit_initialization_mode(fmus, name, text, extra, words):
    log = LogRecorder()
    with pytest.raises(FMICallException) as e:
        simulate_fmu(fmus[name], output_interval=0.5, stop_time=1.0, logger=log.log_function(),
                     start_values=dict(path_type=3, waypoints=text, **extra))
    assert e.value.status == FMI2_ERROR
    errors = [m for s, _, m in log.messages if s == FMI2_ERROR]
    assert len(errors) == 1, log.messages
    assert errors[0].startswith("fmi2ExitInitializationMode: waypoints: "), errors[0]
    for w in words:
        assert w in errors[0], errors[0]


def test_waypoints_of_another_path_type_are_not_checked(fmus):
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=0.5, stop_time=1.0,
                     start_values=dict(waypoints="not a path"))
    assert len(f) == 3


def test_string_get_set_and_bad_calls(fmus):
    inst = Instance(fmus["AUVTracker"])
    vr = inst.vr(["waypoints"])[0]
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    assert inst.fmu.getString([vr]) == [LAWNMOWER.encode()]
    inst.fmu.setString([vr], ["0,0;10,0"])
    assert inst.fmu.getString([vr]) == [b"0,0;10,0"]
    for call, reason in [
        (lambda: inst.fmu.setString([vr], [None]), "waypoints is NULL"),
        (lambda: inst.fmu.setString([9999], ["x"]), "unknown value reference"),
        (lambda: inst.fmu.setString([0], ["x"]), "(m11) is a Real variable"),
        (lambda: inst.fmu.getString([0]), "(m11) is a Real variable"),
        (lambda: inst.fmu.fmi2GetString(inst.fmu.component, None, 1, None), "NULL argument"),
        (lambda: inst.fmu.fmi2SetString(inst.fmu.component, None, 1, None), "NULL argument"),
    ]:
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == FMI2_ERROR
        assert reason in inst.log.messages[-1][2], (reason, inst.log.messages[-1])
        inst.fmu.reset()  # out of state Error, start values back
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        assert inst.fmu.getString([vr]) == [LAWNMOWER.encode()]
    # a value with characters XML escapes, and a long one, through the FMU state
    text = ";".join(f"{k},{(k % 2) * 5}" for k in range(200)) + ' <&">'
    inst.fmu.setString([vr], [text])
    state = inst.fmu.serializeFMUstate(inst.fmu.getFMUstate())
    inst.fmu.reset()
    inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(state))
    assert inst.fmu.getString([vr]) == [text.encode()]
    inst.free()
