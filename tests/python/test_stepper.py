"""Stepper: the closed loop advanced piecewise (simulate() is built on it)."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at


def advance_over(stepper, grid):
    rows = []
    for t in grid:
        stepper.advance_to(t)
        rows.append((stepper.time, stepper.state, stepper.forces, stepper.errors,
                     stepper.reference))
    return rows


def test_stepper_over_the_grid_equals_simulate(paper_scenario):
    """simulate() is a Stepper advanced over its grid with the stop time t_end: the same
    computation, so the same numbers, bit for bit, and the same solver statistics. Both
    ways of setting the stop time (set_stop_time(), the stop_time keyword) do it."""
    t_end = 100.0
    r = paper_scenario.run(t_end=t_end, dt=0.5)
    st = paper_scenario.stepper()
    st.set_stop_time(t_end)
    rows = advance_over(st, r.t)
    for i, (t, state, forces, errors, ref) in enumerate(rows):
        assert t == r.t[i]
        np.testing.assert_array_equal(state, r.state[i])
        np.testing.assert_array_equal(errors, r.errors[i])
        assert forces == (r.F_u[i], r.F_r[i])
        assert ref.psi == r.reference.psi[i] and ref.F_r == r.reference.F_r[i]
    assert st.stats == r.stats
    s = paper_scenario
    kw = at.Stepper(s.plant_params, s.path, s.controller, initial_error=s.initial_error,
                    stop_time=t_end)
    np.testing.assert_array_equal([row[1] for row in advance_over(kw, r.t)], r.state)
    with pytest.raises(ValueError, match="stop time"):
        kw.advance_to(t_end + 0.5)  # never integrates past its stop time


def test_stepper_without_stop_time_agrees_with_simulate_to_the_solver_tolerance(
        paper_scenario):
    """Without a stop time CVODE's last steps may pass t_end (it interpolates back), so the
    steps near the end differ from simulate()'s: the runs agree to their global errors, at
    most ~100 local tolerances rtol |y| + atol each (as tests/cpp/test_steppers.cpp's
    kRerunTol), per state component with |y| its largest value. Measured: only the last
    point differs, by up to 4e-10 (u)."""
    r = paper_scenario.run(t_end=100.0, dt=0.5)
    state = np.array([row[1] for row in advance_over(paper_scenario.stepper(), r.t)])
    bound = 100 * (paper_scenario.rtol * np.max(np.abs(r.state), axis=0) + paper_scenario.atol)
    assert np.all(np.abs(state - r.state) <= bound)


def test_stepper_matches_simulate_arguments(params, circle, lookahead):
    kwargs = dict(initial_error=(0.5, 1.0, 1.0), initial_velocity="reference",
                  disturbance=(1.0, 0.5, 0.2), formulation="paper", method="bdf",
                  rtol=1e-9, atol=1e-11)
    r = at.simulate(params, circle, lookahead, 20.0, 1.0, **kwargs)
    st = at.Stepper(params, circle, lookahead, **kwargs)
    assert st.time == 0.0 and st.formulation == "paper"
    np.testing.assert_array_equal(st.state, r.state[0])
    np.testing.assert_array_equal(st.disturbance, [1.0, 0.5, 0.2])
    st.advance_to(20.0)
    np.testing.assert_allclose(st.state, r.state[-1], rtol=1e-7, atol=1e-9)


def test_stepper_properties(params, circle, lookahead):
    st = at.Stepper(params, circle, lookahead, initial_error=(0.5, 1.0, 1.0), t0=5.0)
    assert st.time == 5.0
    assert st.plant_params == params and st.path is circle and st.controller is lookahead
    assert st.state.shape == (6,) and st.errors.shape == (6,)
    np.testing.assert_allclose(st.errors[:3], [0.5, 1.0, 1.0], atol=1e-12)
    assert isinstance(st.reference, at.ReferencePoint) and st.reference.t == 5.0
    assert len(st.forces) == 2 and all(math.isfinite(f) for f in st.forces)
    assert st.stats["steps"] == 0
    st.advance_to(6.0)
    assert st.time == 6.0 and st.stats["steps"] > 0
    assert "Stepper(" in repr(st) and "time=6" in repr(st)


def test_save_restore_reruns_to_solver_tolerance(paper_scenario):
    """restore() reinitializes CVODE at the saved state: the re-run takes other steps, so
    it reproduces the original to the solver's global error (measured 1.5e-8 on u);
    allowed 1e-6 * max(1, scale)."""
    st = paper_scenario.stepper()
    advance_over(st, np.arange(1.0, 51.0))
    snap = st.save()
    assert isinstance(snap, at.StepperSnapshot) and snap.t == 50.0
    grid = np.arange(51.0, 201.0)
    first = np.array([row[1] for row in advance_over(st, grid)])
    restarts = st.stats["restarts"]
    st.restore(snap)
    assert st.time == 50.0 and st.stats["restarts"] == restarts + 1
    second = np.array([row[1] for row in advance_over(st, grid)])
    scale = np.maximum(1.0, np.max(np.abs(first), axis=0))
    assert np.all(np.max(np.abs(first - second), axis=0) < 1e-6 * scale)


def test_snapshot_value_semantics(paper_scenario):
    st = paper_scenario.stepper()
    st.advance_to(10.0)
    snap = st.save()
    copy = pickle.loads(pickle.dumps(snap))
    assert copy == snap and copy.t == 10.0
    assert copy.y.shape == (8,) and copy.disturbance.shape == (3,)
    np.testing.assert_array_equal(copy.y[:6], st.state)
    assert repr(snap).startswith("StepperSnapshot(t=10")
    # a snapshot restores into another stepper of the same scenario
    other = paper_scenario.stepper()
    other.restore(copy)
    other.advance_to(20.0)
    st.advance_to(20.0)
    np.testing.assert_allclose(other.state, st.state, rtol=1e-6, atol=1e-8)
    rebuilt = at.StepperSnapshot(snap.t, snap.y, snap.disturbance)
    assert rebuilt == snap
    with pytest.raises(ValueError, match="y"):
        at.StepperSnapshot(1.0, [0.0] * 6, [0.0] * 3)


def test_set_disturbance_restarts_only_on_change(paper_scenario):
    st = paper_scenario.stepper()
    st.advance_to(10.0)
    st.set_disturbance(0.0, 0.0, 0.0)  # unchanged: no restart
    assert st.stats["restarts"] == 0
    st.set_disturbance(10.0, 5.0, 2.0)
    assert st.stats["restarts"] == 1
    np.testing.assert_array_equal(st.disturbance, [10.0, 5.0, 2.0])
    st.set_disturbance(10.0, 5.0, 2.0)
    assert st.stats["restarts"] == 1
    snap = st.save()
    np.testing.assert_array_equal(snap.disturbance, [10.0, 5.0, 2.0])


def test_set_disturbance_matches_a_piecewise_disturbance(paper_scenario):
    """Switching the disturbance on at t = 50 s equals simulate() with a disturbance
    callable that switches at 50 s (CVODE steps across that kink with error control, the
    stepper restarts there): equal to the solver tolerance, 1e-6 * max(1, scale)."""
    X = (10.0, 5.0, 2.0)
    r = paper_scenario.replace(
        disturbance=lambda t: X if t >= 50.0 else (0.0, 0.0, 0.0)).run(t_end=150.0, dt=1.0)
    st = paper_scenario.stepper()
    advance_over(st, r.t[r.t <= 50.0])
    st.set_disturbance(*X)
    rows = advance_over(st, r.t[r.t > 50.0])
    states = np.array([row[1] for row in rows])
    expected = r.state[r.t > 50.0]
    scale = np.maximum(1.0, np.max(np.abs(expected), axis=0))
    assert np.all(np.max(np.abs(states - expected), axis=0) < 1e-6 * scale)


def test_set_disturbance_callable(paper_scenario):
    st = paper_scenario.stepper()
    st.advance_to(5.0)
    st.set_disturbance(lambda t: (math.sin(t), 0.0, 0.0))
    st.advance_to(6.0)
    assert st.disturbance[0] == pytest.approx(math.sin(6.0))


@pytest.mark.parametrize(
    "args, name",
    [((1.0, None, None), "set_disturbance"), ((1.0, 2.0), "set_disturbance"),
     ((1.0, math.nan, 0.0), "disturbance"), ((lambda t: (0, 0, 0), 1.0, None), "set_disturbance")],
)
def test_bad_set_disturbance(paper_scenario, args, name):
    with pytest.raises(ValueError, match=name):
        paper_scenario.stepper().set_disturbance(*args)


def test_advance_backwards_is_an_error(paper_scenario):
    st = paper_scenario.stepper()
    st.advance_to(10.0)
    with pytest.raises(ValueError, match="t"):
        st.advance_to(5.0)
    with pytest.raises(ValueError, match="t"):
        st.advance_to(math.nan)
    st.advance_to(10.0)  # the same time is fine
    assert st.time == 10.0


@pytest.mark.parametrize("t0, t1", [(5.0, np.nextafter(5.0, 6.0)), (5.0, 5.0 + 2e-15),
                                     (0.0, 1e-300), (0.0, 5e-324), (600.0, 600.0 + 1e-13)])
def test_an_advance_of_a_few_roundings_after_the_start_works(paper_scenario, t0, t1):
    """CVODE cannot start over an interval of a few roundings of t (it refused one or two
    units of 5 s, and failed to converge over 1e-300 s from 0): such an advance is one Runge-Kutta
    step from the start, and the run goes on exactly as one that never made it."""
    s = paper_scenario

    def stepper():
        return at.Stepper(s.plant_params, s.path, s.controller, initial_error=s.initial_error,
                          t0=t0)

    st = stepper()
    start = np.array(st.state)
    st.advance_to(t1)
    assert st.time == t1
    assert st.stats["steps"] == 0
    # the step moves the state by (t1 - t0) |f|, at most a few rounding units
    np.testing.assert_allclose(st.state, start, rtol=0.0, atol=1e-10)
    st.advance_to(t0 + 2.0)
    direct = stepper()
    direct.advance_to(t0 + 2.0)
    np.testing.assert_array_equal(st.state, direct.state)
    assert st.stats["steps"] == direct.stats["steps"]


@pytest.mark.parametrize(
    "kwargs, name",
    [(dict(initial_error=(0.5, 1.0, 1.0), initial_state=[0.0] * 6), "initial_state"),
     (dict(initial_velocity="reference"), "initial_velocity"),
     (dict(formulation="paper", gamma0=0.1, u_R0=0.09), "gamma0"),
     (dict(rtol=-1.0), "rtol"), (dict(disturbance=[0.0]), "disturbance")],
)
def test_bad_stepper_arguments(params, circle, lookahead, kwargs, name):
    with pytest.raises(ValueError, match=name):
        at.Stepper(params, circle, lookahead, **kwargs)
