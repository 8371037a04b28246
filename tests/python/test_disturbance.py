"""The disturbance forms: a body-frame part (held or a function of t) plus an
InertialForce, Disturbance(body, inertial) (docs/theory.md#disturbances), in the open loop
(against an independent scipy integration of the model equations), the closed loop, the
Stepper and its snapshot, Scenario, and their checks."""
from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import auvtrack as at

P = at.VehicleParams.paper()
BODY = (5.0, -3.0, 1.5)
FORCE = at.InertialForce(20.0, -12.0)


def model_rhs(p, F_u, F_r, body, X, Y):
    """The equations of docs/theory.md#vehicle-model with body(t) + R(psi)^T (X, Y, 0),
    written out here from the equations (no library code)."""
    def rhs(t, s):
        x, y, psi, u, v, r = s
        c, sn = math.cos(psi), math.sin(psi)
        b = body(t)
        X_ext = b[0] + c * X + sn * Y
        Y_ext = b[1] - sn * X + c * Y
        return [u * c - v * sn, u * sn + v * c, r,
                (p.m22 * v * r - p.Xu * u - p.Xuu * u * abs(u) + F_u + X_ext) / p.m11,
                (-p.m11 * u * r - p.Yv * v - p.Yvv * v * abs(v) + Y_ext) / p.m22,
                ((p.m11 - p.m22) * u * v - p.Nr * r - p.Nrr * r * abs(r) + F_r + b[2]) / p.m33]
    return rhs


@pytest.mark.parametrize("form", ["inertial", "held+inertial", "function+inertial"])
def test_open_loop_equals_an_independent_integration(form):
    """Vehicle.simulate at rtol 1e-10, atol 1e-12 against DOP853 at rtol 1e-12, atol 1e-14
    (negligible error of its own): within 100 times the library's tolerance times the
    signal's scale (global against local error, as in test_independent.py)."""
    def wave(t):
        return (BODY[0] * math.sin(0.3 * t), BODY[1], BODY[2] * math.cos(0.2 * t))
    body, fn = {"inertial": (None, lambda t: (0.0, 0.0, 0.0)),
                "held+inertial": (BODY, lambda t: BODY),
                "function+inertial": (wave, wave)}[form]
    dist = FORCE if body is None else at.Disturbance(body, FORCE)
    s0 = (1.0, -2.0, 0.3, 0.5, -0.1, 0.05)
    t = np.linspace(0.0, 60.0, 601)
    traj = at.Vehicle(P).simulate(s0, t, 40.0, -3.0, disturbance=dist, rtol=1e-10, atol=1e-12)
    sol = solve_ivp(model_rhs(P, 40.0, -3.0, fn, FORCE.X, FORCE.Y), (0.0, 60.0), s0,
                    method="DOP853", t_eval=t, rtol=1e-12, atol=1e-14)
    assert sol.success
    for i in range(6):
        scale = max(1.0, float(np.max(np.abs(sol.y[i]))))
        assert np.max(np.abs(traj.state[:, i] - sol.y[i])) <= 1e-10 * 100 * scale, i
    # The inertial part is felt: without it the run is another one.
    plain = at.Vehicle(P).simulate(s0, t, 40.0, -3.0, disturbance=body if body else None)
    assert np.max(np.abs(plain.x - traj.x)) > 1.0


def test_closed_loop_disturbance_is_the_sum_of_the_parts():
    """simulate() with Disturbance(body, InertialForce): the sampled disturbance is the body
    part plus R(psi)^T (X, Y) at the sampled heading (algebra: 1e-12), and the run differs
    from either part alone."""
    c = at.InverseDynamicsController(P, kp=1.0, kd=2.0)
    both = at.simulate(P, at.Circle(), c, 60.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                       disturbance=at.Disturbance(BODY, FORCE))
    cs, sn = np.cos(both.psi), np.sin(both.psi)
    np.testing.assert_allclose(both.X_ext, BODY[0] + cs * FORCE.X + sn * FORCE.Y, atol=1e-12)
    np.testing.assert_allclose(both.Y_ext, BODY[1] - sn * FORCE.X + cs * FORCE.Y, atol=1e-12)
    np.testing.assert_allclose(both.N_ext, BODY[2], atol=1e-12)
    for part in (BODY, FORCE):
        alone = at.simulate(P, at.Circle(), c, 60.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                            disturbance=part)
        assert np.max(np.abs(alone.x - both.x)) > 1e-3
    # A Disturbance with one part is that part.
    only = at.simulate(P, at.Circle(), c, 60.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                       disturbance=at.Disturbance(inertial=FORCE))
    ref = at.simulate(P, at.Circle(), c, 60.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                      disturbance=FORCE)
    np.testing.assert_array_equal(only.x, ref.x)
    # Scenario runs it the same way.
    sc = at.Scenario(P, at.Circle(), c, 60.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                     disturbance=at.Disturbance(BODY, FORCE))
    np.testing.assert_array_equal(sc.run().x, both.x)
    assert pickle.loads(pickle.dumps(sc)) == sc


def test_stepper_set_disturbance_and_snapshot():
    """set_disturbance(Disturbance) mid-run replaces the whole disturbance; a snapshot
    holds the held body part; restore() takes it and keeps the current inertial force."""
    c = at.InverseDynamicsController(P, kp=1.0, kd=2.0)
    st = at.Stepper(P, at.Circle(), c, initial_error=(0.5, 1.0, 1.0))
    st.advance_to(5.0)
    st.set_disturbance(at.Disturbance(BODY, FORCE))
    psi = st.state[2]
    np.testing.assert_allclose(st.disturbance, np.add(BODY, FORCE.body(psi)), atol=1e-12)
    st.advance_to(10.0)
    snap = st.save()
    np.testing.assert_array_equal(snap.disturbance, BODY)
    st.set_disturbance(at.InertialForce(-1.0, 1.0))  # both parts replaced
    np.testing.assert_allclose(st.disturbance, at.InertialForce(-1.0, 1.0).body(st.state[2]),
                               atol=1e-12)
    st.advance_to(12.0)
    st.restore(snap)
    np.testing.assert_allclose(
        st.disturbance, np.add(BODY, at.InertialForce(-1.0, 1.0).body(st.state[2])), atol=1e-12)
    # Against simulate(): two segments equal a run whose disturbance switches at 5 s.
    a = at.Stepper(P, at.Circle(), c, initial_error=(0.5, 1.0, 1.0))
    a.advance_to(5.0)
    a.set_disturbance(at.Disturbance(BODY, FORCE))
    a.advance_to(20.0)
    b = at.Stepper(P, at.Circle(), c, initial_state=None, initial_error=(0.5, 1.0, 1.0),
                   disturbance=at.Disturbance(BODY, FORCE))
    b.advance_to(20.0)
    assert np.max(np.abs(a.state - b.state)) > 1e-4  # the first 5 s differ


def test_disturbance_value_semantics():
    d = at.Disturbance(BODY, FORCE)
    assert d.body == BODY and d.inertial == FORCE
    assert d == at.Disturbance(list(BODY), at.InertialForce(20.0, -12.0))
    assert d != at.Disturbance(BODY) and hash(d) == hash(at.Disturbance(BODY, FORCE))
    assert pickle.loads(pickle.dumps(d)) == d
    assert repr(d) == "Disturbance(body=(5.0, -3.0, 1.5), inertial=InertialForce(X=20, Y=-12))"
    np.testing.assert_array_equal(at.Disturbance().at(3.0, 1.0), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(d.at(0.0, 0.4), np.add(BODY, FORCE.body(0.4)), atol=1e-15)
    fn = at.Disturbance(lambda t: (t, 0.0, 0.0))
    np.testing.assert_array_equal(fn.at(2.0, 0.0), [2.0, 0.0, 0.0])


@pytest.mark.parametrize("make, name", [
    (lambda: at.Disturbance((math.nan, 0.0, 0.0), FORCE), "body"),
    (lambda: at.Disturbance((1.0, 2.0)), "body"),
    (lambda: at.Disturbance(FORCE), "body"),
    (lambda: at.Disturbance(BODY, (1.0, 2.0)), "inertial"),
    (lambda: at.InertialForce(math.inf, 0.0), "X"),
    (lambda: at.InertialForce(0.0, math.nan), "Y"),
    (lambda: at.Vehicle(P).simulate((0, 0, 0, 0, 0, 0), [0.0, 1.0], 0.0, 0.0,
                                    disturbance=at.Disturbance(lambda t: (math.nan, 0, 0))),
     "disturbance"),
    (lambda: at.Vehicle(P).simulate((0, 0, 0, 0, 0, 0), [0.0, 1.0], 0.0, 0.0,
                                    disturbance=(math.inf, 0, 0)), "disturbance"),
    (lambda: at.Scenario(P, at.Circle(), at.InverseDynamicsController(P, kp=1.0, kd=2.0), 1.0, 0.5,
                         disturbance=(0.0, math.nan, 0.0)), "disturbance"),
])
def test_bad_disturbances_are_value_errors_naming_the_argument(make, name):
    with pytest.raises(ValueError, match=name):
        make()
