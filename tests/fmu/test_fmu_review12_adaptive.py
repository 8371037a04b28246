"""Review of controller 5 (adaptive inverse dynamics) in the FMUs: odd call orders. A reset
and a second initialization run exactly as the first run; two instances stepped in turn
do not share state (each equals a run of its own); an adaptive parameter set after
initialization is fmi2Error and leaves the instance's estimates as they were."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import Instance, outputs

START = dict(controller=5, kp=1.0, kd=2.0)
FORCE = dict(X_I=2.0, Y_I=-1.0)
DT, T = 0.5, 30.0


def _start(name):
    return dict(START, **FORCE) if name == "AUVClosedLoop" else dict(
        START, path_type=1, path_speed=0.3, x=1.0, y=2.5, psi=0.2, u=0.25)


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVTracker"])
def test_reset_then_rerun_equals_the_first_run(fmus, name):
    names = outputs(fmus[name])
    a = Instance(fmus[name], name="a").initialize(_start(name), stop_time=100.0)
    first = a.run(0.0, T, DT, names)
    assert np.ptp(first[:, names.index("theta_hat_X_I")]) > 0.0  # the estimates moved
    a.fmu.reset()
    a.initialize(_start(name), stop_time=100.0)
    np.testing.assert_array_equal(a.run(0.0, T, DT, names), first)
    a.free()


def test_two_instances_stepped_in_turn_are_independent(fmus):
    f = fmus["AUVClosedLoop"]
    names = outputs(f)
    solo = Instance(f, name="solo").initialize(_start("AUVClosedLoop"), stop_time=100.0)
    expected = solo.run(0.0, T, DT, names)
    solo.free()
    a = Instance(f, name="a").initialize(_start("AUVClosedLoop"), stop_time=100.0)
    b = Instance(f, name="b").initialize(dict(_start("AUVClosedLoop"), adaptive_gamma_scale=3.0),
                                         stop_time=100.0)
    rows_a, rows_b = [a.get(names)], [b.get(names)]
    for k in range(int(T / DT)):
        a.fmu.doStep(k * DT, DT)
        b.fmu.doStep(k * DT, DT)
        rows_a.append(a.get(names))
        rows_b.append(b.get(names))
    np.testing.assert_array_equal(np.array(rows_a), expected)
    assert np.max(np.abs(np.array(rows_b) - expected)) > 1.0  # b's faster adaptation differs
    a.free()
    b.free()


@pytest.mark.parametrize("parameter,value", [("adaptive_gamma_scale", 5.0),
                                             ("theta_min_m11", 100.0), ("theta_max_X_I", 1.0)])
def test_adaptive_parameters_are_fixed_after_initialization(fmus, parameter, value):
    f = fmus["AUVClosedLoop"]
    theta = [n for n in outputs(f) if n.startswith("theta_hat_")]
    a = Instance(f, name="a").initialize(_start("AUVClosedLoop"), stop_time=100.0)
    a.run(0.0, 5.0, DT, theta)
    before = a.get(theta)
    with pytest.raises(FMICallException) as e:
        a.set(**{parameter: value})
    assert e.value.status == 3  # fmi2Error
    np.testing.assert_array_equal(a.get(theta), before)
    a.free()
