"""Scenario: the arguments of simulate() as one immutable, picklable value."""

import dataclasses
import math
import pickle

import numpy as np
import pytest

import auvtrack as at

from helpers import PAPER_SCENARIO, PAPER_T_END


def module_level_disturbance(t):
    return (math.sin(0.1 * t), 0.0, 0.0)


def test_paper_scenario_is_the_documented_one(paper_scenario, params):
    s = paper_scenario
    assert s.plant_params == params
    assert s.path == at.Circle(radius=10.0, rate=0.01)
    assert s.controller == at.InverseDynamicsController(params, kp=25.0, kd=5.0, lookahead=1.0)
    assert s.controller.params == params
    assert s.t_end == PAPER_T_END == pytest.approx(628.3185307179587)
    assert s.dt == PAPER_SCENARIO["dt"]
    assert s.initial_error == tuple(PAPER_SCENARIO["initial_error"])
    assert s.initial_velocity == "rest"
    assert s.initial_state is None and s.disturbance is None
    assert (s.rtol, s.atol, s.method, s.formulation) == (1e-8, 1e-10, "adams", "sideslip")


def test_run_equals_simulate(paper_scenario, paper_result, params, circle, lookahead):
    r = at.simulate(params, circle, lookahead, PAPER_T_END, PAPER_SCENARIO["dt"],
                    initial_error=PAPER_SCENARIO["initial_error"])
    for name in at.SIGNALS:
        np.testing.assert_array_equal(getattr(r, name), getattr(paper_result, name))


def test_run_overrides_horizon(paper_scenario):
    r = paper_scenario.run(t_end=10.0, dt=0.5)
    assert len(r) == 21 and r.t[-1] == 10.0
    r = paper_scenario.run(t_end=1.0)
    assert len(r) == 11


def test_scenario_value_semantics(paper_scenario):
    copy = pickle.loads(pickle.dumps(paper_scenario))
    assert copy == paper_scenario and hash(copy) == hash(paper_scenario)
    text = repr(paper_scenario)
    for part in ("Scenario(", "VehicleParams(m11=215", "Circle(radius=10",
                 "InverseDynamicsController(", "initial_error=(0.5, 1.0, 1.0)", "dt=0.1"):
        assert part in text
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper_scenario.dt = 0.2
    np.testing.assert_array_equal(copy.run(t_end=5.0).x, paper_scenario.run(t_end=5.0).x)


def test_replace_and_with_controller(paper_scenario, paper_controller):
    s = paper_scenario.replace(t_end=100.0, initial_error=[0.1, 0.2, 0.3])
    assert s.t_end == 100.0 and s.initial_error == (0.1, 0.2, 0.3)  # normalized to floats
    assert paper_scenario.t_end == PAPER_T_END
    p = paper_scenario.with_controller(paper_controller)
    assert p.controller is paper_controller and p != paper_scenario


def test_picklable_unless_it_holds_a_python_callable(paper_scenario):
    with_lambda = paper_scenario.replace(disturbance=lambda t: (0.0, 0.0, 0.0))
    with pytest.raises((pickle.PicklingError, AttributeError)):  # "Can't pickle local object"
        pickle.dumps(with_lambda)
    with_path_lambda = paper_scenario.replace(path=at.CustomPath(lambda t: np.zeros((2, 4))
                                                                 + [[0, 1, 0, 0], [0] * 4]))
    with pytest.raises((pickle.PicklingError, AttributeError)):
        pickle.dumps(with_path_lambda)
    # a module-level function pickles by reference
    ok = paper_scenario.replace(disturbance=module_level_disturbance)
    assert pickle.loads(pickle.dumps(ok)).disturbance is module_level_disturbance


def test_constant_disturbance_is_normalized(paper_scenario):
    s = paper_scenario.replace(disturbance=np.array([1, 2, 3]))
    assert s.disturbance == (1.0, 2.0, 3.0)
    assert pickle.loads(pickle.dumps(s)) == s


@pytest.mark.parametrize(
    "changes, name",
    [
        (dict(initial_state=(0.0,) * 6), "initial_state"),  # with initial_error: two forms
        (dict(initial_velocity="sideways"), "initial_velocity"),
        (dict(rtol=0.0), "rtol"),
        (dict(method="rk45"), "method"),
        (dict(formulation="exact"), "formulation"),
        (dict(disturbance=(1.0, 2.0)), "disturbance"),
        (dict(gamma0=0.1, u_R0=0.05), "gamma0"),
    ],
)
def test_bad_scenarios_are_refused_at_construction(paper_scenario, changes, name):
    with pytest.raises(ValueError, match=name):
        paper_scenario.replace(**changes)


@pytest.mark.parametrize("changes, name", [(dict(t_end=-1.0), "t_end"), (dict(dt=0.0), "dt"),
                                           (dict(dt=1000.0), "dt")])
def test_bad_horizon_is_refused_when_run(paper_scenario, changes, name):
    s = paper_scenario.replace(**changes)
    with pytest.raises(ValueError, match=name):
        s.run()


def test_stepper_from_scenario(paper_scenario, paper_result):
    """One jump to t = 10 s instead of the 0.1 s grid: CVODE's first step depends on the
    first output time, so the steps differ and so do the results, by the solver error
    (measured 5e-8 after the 8 kN transient); allowed 1e-6."""
    st = paper_scenario.stepper()
    st.advance_to(paper_result.t[100])
    np.testing.assert_allclose(st.state, paper_result.state[100], rtol=1e-6, atol=1e-8)
