"""auvtrack._core.simulate_metrics: the metrics of a run computed while it integrates equal,
bit for bit, auvtrack.metrics of the stored run of the same arguments (the same samples
reach the same C++ accumulator in the same order), and it fails the way simulate() does."""

from __future__ import annotations

import math

import pytest

import auvtrack as at
from auvtrack import _core

BASE = at.Scenario.paper().replace(t_end=40.0)


def _bitwise_equal(a, b):
    """Same keys in the same order, every value equal (NaN where the other is NaN)."""
    assert list(a) == list(b) == list(at.METRIC_UNITS)
    differ = [
        k for k in a
        if not (a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])))
    ]
    assert differ == [], {k: (a[k], b[k]) for k in differ}


def _both(scenario, **metric_args):
    live = _core.simulate_metrics(
        scenario.plant_params, scenario.path, scenario.controller, scenario.t_end,
        scenario.dt, **scenario._kwargs(), **metric_args,
    )
    stored = at.metrics(scenario.run(), **metric_args)
    return live, stored


CASES = {
    "paper": BASE,
    "limited": BASE.with_controller(
        at.InverseDynamicsController(BASE.plant_params, kp=25.0, kd=5.0, lookahead=0.7,
                                     F_u_max=300.0, F_r_max=80.0)),
    "paper_controller": BASE.with_controller(
        at.PaperInverseDynamicsController(BASE.plant_params, kp=25.0, kd=5.0)),
    "adaptive": BASE.with_controller(
        at.AdaptiveInverseDynamicsController(BASE.plant_params, kp=1.0, kd=2.0)),
    "los_current": BASE.replace(
        controller=at.LOSController(BASE.plant_params, BASE.path),
        current=at.GaussMarkovCurrent(0.2, 0.1, 0.01, 0.01, 0.01, 0.01), known_current="exact"),
    "custom_path": BASE.replace(path=at.CustomPath(lambda t: at.Circle().evaluate(t))),
    "disturbance_fn": BASE.replace(disturbance=lambda t: (5.0 * math.sin(t), 0.0, 1.0),
                                   formulation="paper"),
    "figure_eight": BASE.replace(path=at.FigureEight(), dt=0.07, method="bdf"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_metrics_only_equals_metrics_of_the_stored_run(name):
    live, stored = _both(CASES[name])
    _bitwise_equal(live, stored)
    assert math.isfinite(live["e_p_rms"]) and live["e_p_rms"] > 0  # a real, nonzero run
    if name == "custom_path":
        assert math.isnan(live["path_error_rms"])
    else:
        assert math.isfinite(live["path_error_rms"])
    if name == "limited":
        assert live["F_u_saturated_fraction"] > 0  # the limits reach the effort metrics


def test_window_band_and_lookahead_are_those_of_metrics():
    args = dict(window=(3.25, 37.5), band={"e_p": 0.05, "psi_e": 0.02}, lookahead=2.5)
    live, stored = _both(BASE, **args)
    _bitwise_equal(live, stored)
    default, _ = _both(BASE)
    assert live["e_L_rms"] != default["e_L_rms"]  # the options change the numbers


def test_failures_raise_as_simulate_does():
    fast_eight = BASE.replace(path=at.FigureEight(amplitude=1.0, rate=1.0), t_end=20.0)
    with pytest.raises(at.InfeasibleReferenceError) as live:
        _both(fast_eight)
    with pytest.raises(at.InfeasibleReferenceError) as stored:
        fast_eight.run()
    assert str(live.value) == str(stored.value)
    with pytest.raises(at.SolverError):
        _both(BASE.replace(rtol=1e-30, atol=1e-40))


def test_bad_metric_arguments_are_value_errors_naming_them():
    with pytest.raises(ValueError, match="window"):
        _both(BASE, window=(10.0, 50.0))  # beyond t_end
    with pytest.raises(ValueError, match="lookahead"):
        _core.simulate_metrics(BASE.plant_params, BASE.path, BASE.controller, 10.0, 0.1,
                               lookahead=-1.0)
    with pytest.raises(ValueError, match="band"):
        _core.simulate_metrics(BASE.plant_params, BASE.path, BASE.controller, 10.0, 0.1,
                               band={"nope": 0.1})
