"""Review of the integrator's fail-fast for a path-caused infeasible reference: a feasible
run whose path speed touches zero at one instant still runs to the end."""

import numpy as np
import pytest

import auvtrack as at


def cubic_stop(t):
    """x = 1e-3 (t - 50)^3 m, y = 0: the path speed 3e-3 (t - 50)^2 is zero at t = 50 s
    only and the direction never reverses (the vehicle slows to rest and goes on)."""
    d = t - 50.0
    return [[1e-3 * d**3, 3e-3 * d**2, 6e-3 * d, 6e-3], [0.0, 0.0, 0.0, 0.0]]


@pytest.mark.parametrize("method", ["adams", "bdf"])
def test_speed_zero_at_one_instant_off_the_grid_is_no_barrier(params, method):
    """The output grid (0.3 s) misses t = 50 s, so no evaluation needs the reference there:
    the run reaches 60 s and tracks. It starts on the reference, so the position error is
    the solver's: |x| <= 125 m at rtol 1e-8 is about 1e-6 m per step; 1e-4 m is a hundred
    of those (measured: 1.5e-6 m adams, 3.7e-6 m bdf)."""
    controller = at.InverseDynamicsController(params, kp=1.0, kd=2.0)
    res = at.simulate(params, at.CustomPath(cubic_stop), controller, 60.0, 0.3, method=method)
    assert res.t[-1] == pytest.approx(60.0)
    error = np.hypot(res.x - res.reference.x, res.y - res.reference.y)
    assert np.max(error) <= 1e-4
    # the reference did slow to (almost) rest around 50 s and moves on after it
    assert np.min(res.reference.u) < 1e-3 and res.reference.u[-1] == pytest.approx(0.3)
