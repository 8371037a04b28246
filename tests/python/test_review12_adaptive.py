"""Review of the adaptive inverse-dynamics controller (docs/theory.md#adaptive-inverse-dynamics):
the gains mapping for gains far apart, and a stepper restored from a snapshot whose estimates
lie outside the controller's boxes."""

import math

import numpy as np
import pytest

import auvtrack as at

PAPER = at.VehicleParams.paper()
Adaptive = at.AdaptiveInverseDynamicsController


@pytest.mark.parametrize("kd", [3.0, 1e3, 1e6, 1e8, 1e12, 1e100, 1e200, 1e300])
def test_gains_map_without_cancellation(kd):
    """lambda k = kp and lambda + k = kd (an overdamped pair): lambda = kd/2 - sqrt(kd^2/4 - kp)
    loses every digit to cancellation once kd^2 dwarfs kp (kd = 1e9, kp = 1 gave lambda = 0,
    no position feedback) and overflows past kd = 1e154 (lambda = -inf). Each of the two
    identities is one or two roundings: 4 ulp."""
    kp = 1.0
    c = Adaptive(PAPER, kp=kp, kd=kd)
    for lam, k in zip(c.lambda_, c.k_s):
        assert math.isfinite(lam) and math.isfinite(k) and lam > 0.0 and k > 0.0
        assert lam * k == pytest.approx(kp, rel=4 * 2.2e-16)
        assert lam + k == pytest.approx(kd, rel=4 * 2.2e-16)


def test_gains_whose_rate_underflows_are_refused():
    # lambda = kp / kd = 1e-616 is not a double: the controller would have no position
    # feedback (Lambda = 0)
    with pytest.raises(ValueError, match="kd"):
        Adaptive(PAPER, kp=1e-308, kd=1e308)


def test_restore_refuses_estimates_outside_the_controllers_boxes():
    wide = Adaptive(PAPER, kp=1.0, kd=2.0)
    lo, hi = (np.array(b) for b in Adaptive.default_bounds(PAPER))
    lo[0], hi[0] = 200.0, 230.0  # m11's box, around the nominal 215 kg
    narrow = Adaptive(PAPER, kp=1.0, kd=2.0, bounds=np.array([lo, hi]))
    heavy = PAPER.replace(m11=2.5 * PAPER.m11)
    a = at.Stepper(heavy, at.Circle(), wide, initial_error=(0.5, 1.0, 1.0))
    a.advance_to(100.0)
    snap = a.save()
    assert snap.controller[0] > 230.0  # the wide box let m11's estimate grow
    b = at.Stepper(heavy, at.Circle(), narrow, initial_error=(0.5, 1.0, 1.0))
    with pytest.raises(ValueError, match="snapshot.controller"):
        b.restore(snap)
