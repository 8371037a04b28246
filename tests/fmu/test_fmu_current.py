"""AUVClosedLoop.fmu in an ocean current (docs/theory.md#ocean-current): the current_*
parameters against auvtrack.simulate(..., current=, known_current=) with the same settings
(every output, every sample, to 1e-6 * max(1, |value|), as test_fmu_closed_loop.py), bad
current parameters, and FMU states with a Gauss-Markov current."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

import auvtrack as at

from fmu_helpers import (
    Instance,
    LogRecorder,
    compare_closed_loop,
    outputs,
    paper_controller,
    rerun_bounds,
    worst_relative,
)

FMI2_ERROR = 3
T_END, DT = 600.0, 0.1
PAPER = at.VehicleParams.paper()

#: The Gauss-Markov parameters of the cases below, as FMU start values and as Python ones.
GM_FMU = dict(current_model=2, current_speed=0.05, current_direction=0.8,
              current_gm_mu_speed=0.02, current_gm_sigma_speed=0.004,
              current_gm_mu_direction=0.01, current_gm_sigma_direction=0.03,
              current_gm_speed_min=0.01, current_gm_speed_max=0.12,
              current_gm_sample_interval=2.0, current_seed=12345)


def gauss_markov(**changes):
    p = dict(mean_speed=0.05, mean_direction=0.8, mu_speed=0.02, sigma_speed=0.004,
             mu_direction=0.01, sigma_direction=0.03, speed_bounds=(0.01, 0.12),
             sample_interval=2.0, seed=12345)
    p.update(changes)
    return at.GaussMarkovCurrent(**p)


# (id, FMU start values, keyword arguments of auvtrack.simulate: made when the test runs)
CASES = [
    ("constant-unknown",
     dict(current_model=1, current_speed=0.05, current_direction=0.5),
     lambda: dict(current=at.ConstantCurrent(0.05, 0.5))),
    ("constant-known",
     dict(current_model=1, current_speed=0.05, current_direction=0.5, current_known=True),
     lambda: dict(current=at.ConstantCurrent(0.05, 0.5), known_current="exact")),
    ("gauss-markov-unknown", GM_FMU, lambda: dict(current=gauss_markov())),
    ("gauss-markov-known-unbounded",
     dict(GM_FMU, current_gm_speed_min=0.0, current_gm_speed_max=0.0, current_seed=7,
          current_known=True),
     lambda: dict(current=gauss_markov(speed_bounds=(0.0, math.inf), seed=7),
                  known_current="exact")),
]


@pytest.mark.parametrize("start_values,kwargs", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_current_parameters_equal_python(fmus, start_values, kwargs):
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, start_values=start_values)
    res = at.simulate(PAPER, at.Circle(), paper_controller(), t_end=T_END, dt=DT,
                      initial_error=(0.5, 1.0, 1.0), **kwargs())
    names = outputs(fmus["AUVClosedLoop"])
    assert {"u_r", "v_r", "V_cx", "V_cy"} <= set(names)
    compare_closed_loop(f, res, names)
    # Not vacuous: the plant feels the current, and the run differs from still water.
    assert np.max(np.hypot(f["V_cx"], f["V_cy"])) > 0.01
    np.testing.assert_array_less(1e-3, np.max(np.abs(np.asarray(f["u"]) - f["u_r"])))
    still = at.Scenario.paper().run(t_end=T_END, dt=DT)
    assert worst_relative(f["x"], still.x) > 1e-3


def test_known_current_removes_the_steady_error(fmus):
    """The same constant current, unknown and known: with the exact current known the
    errors converge as in still water (below the paper scenario's bound), without it a
    steady error remains (docs/theory.md#ocean-current)."""
    sv = dict(current_model=1, current_speed=0.05, current_direction=0.5)
    last = {}
    for known in (False, True):
        f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=1.0,
                         start_values=dict(sv, current_known=known))
        last[known] = max(abs(f[n][-1]) for n in ("x_e", "y_e"))
    assert last[True] < 1e-6
    assert last[False] > 100 * last[True]


def test_gauss_markov_current_is_the_python_one(fmus):
    """The current the FMU reports (V_cx, V_cy) is GaussMarkovCurrent.velocity of the same
    parameters and seed, to rounding: the process is drawn by the core's own generator."""
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=1.0, stop_time=300.0,
                     start_values=GM_FMU)
    gm = gauss_markov()
    expected = np.array([gm.velocity(t) for t in f["time"]])
    np.testing.assert_allclose(f["V_cx"], expected[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(f["V_cy"], expected[:, 1], rtol=0, atol=1e-15)
    other = simulate_fmu(fmus["AUVClosedLoop"], output_interval=1.0, stop_time=300.0,
                         start_values=dict(GM_FMU, current_seed=12346))
    assert np.max(np.abs(np.asarray(other["V_cx"]) - f["V_cx"])) > 1e-4  # the seed matters
    speed = np.hypot(f["V_cx"], f["V_cy"])
    assert np.all(speed >= 0.01 - 1e-15) and np.all(speed <= 0.12 + 1e-15)


BAD_CURRENT = [
    (dict(current_model=3), "current_model"),
    (dict(current_model=-1), "current_model"),
    (dict(current_model=1, current_speed=-0.1), "current_speed"),
    (dict(current_model=1, current_direction=1e300), "current_direction"),
    (dict(GM_FMU, current_gm_mu_speed=0.0), "current_gm_mu_speed"),
    (dict(GM_FMU, current_gm_mu_direction=-1.0), "current_gm_mu_direction"),
    (dict(GM_FMU, current_gm_sigma_speed=-0.1), "current_gm_sigma_speed"),
    (dict(GM_FMU, current_gm_sigma_direction=-0.1), "current_gm_sigma_direction"),
    (dict(GM_FMU, current_gm_sample_interval=0.0), "current_gm_sample_interval"),
    (dict(GM_FMU, current_gm_speed_min=-0.01), "current_gm_speed_min"),
    (dict(GM_FMU, current_gm_speed_max=0.02),  # excludes the mean: both bounds named
     "current_gm_speed_min, current_gm_speed_max"),
    (dict(GM_FMU, current_speed=-0.05), "current_speed"),
    (dict(GM_FMU, current_seed=-1), "current_seed"),
    (dict(current_model=1, current_speed=math.inf), "current_speed"),
]


@pytest.mark.parametrize("start_values,variable", BAD_CURRENT,
                         ids=[f"{v.split(', ')[-1]}-{i}" for i, (_, v) in enumerate(BAD_CURRENT)])
def test_bad_current_parameters_fail_at_exit_initialization_mode(fmus, start_values, variable):
    log = LogRecorder()
    with pytest.raises(FMICallException) as e:
        simulate_fmu(fmus["AUVClosedLoop"], output_interval=0.1, stop_time=1.0,
                     start_values=start_values, logger=log.log_function())
    assert e.value.status == FMI2_ERROR
    errors = [m for s, c, m in log.messages if s == FMI2_ERROR]
    assert len(errors) == 1, log.messages
    # named as the FMU variable, first (a bound pair may name both bounds)
    assert errors[0].startswith(f"fmi2ExitInitializationMode: {variable}"), errors[0]


def test_unused_current_parameters_are_not_checked(fmus):
    """Without a current (current_model 0) the current_* values are not used; a constant
    current does not use the Gauss-Markov ones."""
    for sv in (dict(current_speed=-1.0, current_gm_mu_speed=0.0),
               dict(current_model=1, current_speed=0.05, current_gm_mu_speed=-1.0)):
        f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=0.5, stop_time=1.0,
                         start_values=sv)
        assert len(f) == 3


@pytest.mark.parametrize("serialize", [False, True], ids=["state", "serialized"])
def test_fmu_state_round_trip_with_a_gauss_markov_current(fmus, serialize):
    """Save at 10 s, run to 30 s, restore (the same instance, or a fresh one from the
    serialized bytes), run again: the current is a function of t and the parameters, so
    it is reproduced exactly, and the states to the solver tolerance of the restart."""
    names = outputs(fmus["AUVClosedLoop"])
    sv = dict(GM_FMU, current_known=True)
    a = Instance(fmus["AUVClosedLoop"], name="a").initialize(sv)
    a.run(0.0, 10.0, 0.5, names)
    at10 = a.get(names)
    state = a.fmu.getFMUstate()
    first = a.run(10.0, 30.0, 0.5, names)
    target = a
    if serialize:
        data = a.fmu.serializeFMUstate(state)
        target = Instance(fmus["AUVClosedLoop"], name="b").initialize()  # defaults: no current
        state = target.fmu.deSerializeFMUstate(data)
    target.fmu.setFMUstate(state)
    np.testing.assert_array_equal(target.get(names), at10)
    second = target.run(10.0, 30.0, 0.5, names)
    a.free()
    if target is not a:
        target.free()
    current = [names.index("V_cx"), names.index("V_cy")]
    np.testing.assert_array_equal(second[:, current], first[:, current])
    bound = rerun_bounds(names, horizon=20.0)
    worst = dict(zip(names, np.max(np.abs(second - first), axis=0)))
    assert np.all(np.abs(second - first) <= bound), worst
    assert np.max(np.abs(first[:, current[0]] - first[0, current[0]])) > 1e-5  # it varies
