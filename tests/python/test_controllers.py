"""The tracking controllers (docs/theory.md#controllers) through Python."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at
from user_controllers import PyLookAhead, look_ahead_forces

from helpers import CHECKED

ON_REF = CHECKED["on_reference"]

CONTROLLERS = {
    "lookahead": lambda p, **kw: at.InverseDynamicsController(p, kp=25.0, kd=5.0, **kw),
    "paper": lambda p, **kw: at.PaperInverseDynamicsController(p, kp=25.0, kd=5.0, **kw),
    # controllers written in Python: the look-ahead law as a subclass and as a function
    "python_lookahead": lambda p, **kw: PyLookAhead(p, kp=25.0, kd=5.0, **kw),
    "custom": lambda p, **kw: at.CustomController(
        p, lambda s, pt: look_ahead_forces(p, s, pt, 25.0, 5.0, 1.0), **kw),
}
#: the controllers built from gains (kp, kd), for the argument checks
MAKE_WITH_GAINS = {
    "lookahead": at.InverseDynamicsController,
    "paper": at.PaperInverseDynamicsController,
    "python_lookahead": PyLookAhead,
}


def on_reference(pt):
    return [pt.x, pt.y, pt.psi, pt.u, pt.v, pt.r]


@pytest.mark.parametrize("kind", CONTROLLERS)
@pytest.mark.parametrize("path", [at.Circle(), at.FigureEight(phase=0.3)], ids=repr)
def test_open_loop_forces_at_zero_error(params, kind, path):
    """At zero error both controllers give (F_uR, F_rR) to 1e-9 relative
    (docs/theory.md#controllers): pure algebra, no solver error."""
    ctrl = CONTROLLERS[kind](params)
    ref = at.ReferenceGenerator(params, path)
    for t in (0.0, 37.0, 150.0):
        pt = ref.at(t)
        F_u, F_r = ctrl.forces(on_reference(pt), pt)
        assert F_u == pytest.approx(pt.F_u, rel=ON_REF["open_loop_force_rel_tol"])
        assert F_r == pytest.approx(pt.F_r, rel=ON_REF["open_loop_force_rel_tol"])


def test_look_ahead_law_by_hand(params, circle):
    """The look-ahead law of docs/theory.md#controllers written out in numpy, off the reference."""
    kp, kd, L = np.array([25.0, 16.0]), np.array([5.0, 4.0]), 0.7
    ctrl = at.InverseDynamicsController(params, kp=kp, kd=kd, lookahead=L)
    pt = at.ReferenceGenerator(params, circle).at(12.0)
    x, y, psi, u, v, r = s = [0.3, 9.5, 0.4, 0.05, 0.01, -0.02]
    R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    cR, sR = math.cos(pt.psi), math.sin(pt.psi)
    p = np.array([x, y]) + L * np.array([math.cos(psi), math.sin(psi)])
    p_dot = R @ [u, v + L * r]
    pR = np.array([pt.x, pt.y]) + L * np.array([cR, sR])
    pR_dot = np.array([pt.x_dot, pt.y_dot]) + L * pt.r * np.array([-sR, cR])
    pR_ddot = (np.array([pt.x_ddot, pt.y_ddot]) + L * pt.r_dot * np.array([-sR, cR])
               - L * pt.r ** 2 * np.array([cR, sR]))
    a = pR_ddot + kd * (pR_dot - p_dot) + kp * (pR - p)
    a1, a2 = R.T @ a
    v_dot_model = (-params.m11 * u * r - params.Yv * v - params.Yvv * v * abs(v)) / params.m22
    u_dot_cmd = a1 + r * (v + L * r)
    r_dot_cmd = (a2 - v_dot_model - r * u) / L
    F_u = params.m11 * u_dot_cmd - params.m22 * v * r + params.Xu * u + params.Xuu * u * abs(u)
    F_r = (params.m33 * r_dot_cmd - (params.m11 - params.m22) * u * v + params.Nr * r
           + params.Nrr * r * abs(r))
    assert ctrl.forces(s, pt) == pytest.approx((F_u, F_r), rel=1e-12)


def test_look_ahead_point_follows_the_commanded_acceleration(params):
    """With the plant equal to the controller's model, the look-ahead point's acceleration
    equals the command a (checked through Vehicle.derivatives, finite-difference free):
    e'' + kd e' + kp e = 0 holds exactly."""
    L = 1.0
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0, lookahead=L)
    veh = at.Vehicle(params)
    pt = at.ReferenceGenerator(params, at.FigureEight(phase=0.3)).at(40.0)
    s = np.array([pt.x + 0.3, pt.y - 0.2, pt.psi + 0.1, 0.1, 0.01, 0.005])
    ds = veh.derivatives(s, *ctrl.forces(s, pt))
    psi, u, v, r = s[2:]
    u_dot, v_dot, r_dot = ds[3:]
    R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    p_ddot = R @ [u_dot - r * (v + L * r), v_dot + L * r_dot + r * u]
    cR, sR = math.cos(pt.psi), math.sin(pt.psi)
    e = (s[:2] + L * np.array([math.cos(psi), math.sin(psi)])
         - (np.array([pt.x, pt.y]) + L * np.array([cR, sR])))
    e_dot = R @ [u, v + L * r] - (np.array([pt.x_dot, pt.y_dot]) + L * pt.r * np.array([-sR, cR]))
    pR_ddot = (np.array([pt.x_ddot, pt.y_ddot]) + L * pt.r_dot * np.array([-sR, cR])
               - L * pt.r ** 2 * np.array([cR, sR]))
    np.testing.assert_allclose(p_ddot - pR_ddot, -5.0 * e_dot - 25.0 * e, rtol=1e-9, atol=1e-12)


def test_gains_scalar_or_per_axis(params):
    a = at.InverseDynamicsController(params, kp=25.0, kd=5.0)
    b = at.InverseDynamicsController(params, kp=[25.0, 25.0], kd=(5.0, 5.0))
    assert a == b and a.kp == (25.0, 25.0) and a.kd == (5.0, 5.0) and a.lookahead == 1.0
    c = at.PaperInverseDynamicsController(params, kp=np.array([25.0, 20.0, 4.0]), kd=5.0)
    assert c.kp == (25.0, 20.0, 4.0) and c.kd == (5.0, 5.0, 5.0)
    assert at.InverseDynamicsController(params, kp=(1, 2), kd=3) != a


def test_controller_attributes_repr_pickle(params):
    for ctrl in (at.InverseDynamicsController(params, kp=(25.0, 16.0), kd=5.0, lookahead=0.5,
                                              F_u_max=1000.0),
                 at.PaperInverseDynamicsController(params, kp=25.0, kd=(5.0, 4.0, 3.0),
                                                   F_r_max=50.0)):
        assert ctrl.params == params
        copy = pickle.loads(pickle.dumps(ctrl))
        assert type(copy) is type(ctrl) and copy == ctrl and hash(copy) == hash(ctrl)
        assert repr(copy) == repr(ctrl)
        assert isinstance(ctrl, at.Controller)
        with pytest.raises(AttributeError):
            ctrl.kp = 1.0
    look = at.InverseDynamicsController(params, 25.0, 5.0, lookahead=0.5, F_u_max=1000.0)
    assert (look.F_u_max, look.F_r_max, look.lookahead) == (1000.0, None, 0.5)
    assert "kp=(25, 25)" in repr(look) and "F_u_max=1000" in repr(look)
    assert "F_r_max=None" in repr(look)


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_actuator_limits_clip(params, circle, kind):
    pt = at.ReferenceGenerator(params, circle).at(0.0)
    s = [pt.x + 0.5, pt.y + 1.0, pt.psi + 1.0, 0.0, 0.0, 0.0]  # the paper's start
    free = CONTROLLERS[kind](params)
    F_u, F_r = free.forces(s, pt)
    assert abs(F_u) > 100.0 and abs(F_r) > 10.0
    limited = CONTROLLERS[kind](params, F_u_max=100.0, F_r_max=10.0)
    assert limited.unlimited_forces(s, pt) == (F_u, F_r)
    assert limited.forces(s, pt) == (math.copysign(100.0, F_u), math.copysign(10.0, F_r))


def test_tracking_errors_and_wrap(params, circle):
    pt = at.ReferenceGenerator(params, circle).at(0.0)
    s = [pt.x + 0.5, pt.y + 1.0, pt.psi + 1.0 + 4 * math.pi, 0.0, 0.0, 0.0]
    e = at.tracking_errors(s, pt)
    np.testing.assert_allclose(e, [0.5, 1.0, 1.0, -pt.u, -pt.v, -pt.r], rtol=1e-12)
    assert at.wrap_angle(math.pi) == pytest.approx(math.pi)
    assert at.wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert at.wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


@pytest.mark.parametrize("kind", MAKE_WITH_GAINS)
@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(kp=0.0), "kp"), (dict(kp=-25.0), "kp"), (dict(kp=math.nan), "kp"),
        (dict(kd=0.0), "kd"), (dict(kd=math.inf), "kd"),
        (dict(kp=[25.0]), "kp"), (dict(kd=[5.0] * 4), "kd"),
        (dict(kp="fast"), "kp"),
        (dict(F_u_max=0.0), "F_u_max"), (dict(F_u_max=-1.0), "F_u_max"),
        (dict(F_r_max=0.0), "F_r_max"), (dict(F_r_max=math.nan), "F_r_max"),
    ],
)
def test_bad_controller_arguments(params, kind, kwargs, name):
    args = dict(kp=25.0, kd=5.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        MAKE_WITH_GAINS[kind](params, **args)


def test_gain_count_per_controller(params):
    with pytest.raises(ValueError, match=r"kp.*\(x, y\)"):
        at.InverseDynamicsController(params, kp=[25.0, 25.0, 25.0], kd=5.0)
    with pytest.raises(ValueError, match=r"kp.*\(x, y, psi\)"):
        at.PaperInverseDynamicsController(params, kp=[25.0, 25.0], kd=5.0)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_lookahead(params, value):
    with pytest.raises(ValueError, match="lookahead"):
        at.InverseDynamicsController(params, kp=25.0, kd=5.0, lookahead=value)


@pytest.mark.parametrize("kind", CONTROLLERS)
@pytest.mark.parametrize("m11, m22", [(265.0, 265.0), (300.0, 265.0)])
def test_controller_needs_m11_below_m22(kind, m11, m22):
    with pytest.raises(ValueError, match=r"m11.*m22"):
        CONTROLLERS[kind](at.VehicleParams(m11=m11, m22=m22))


def test_forces_bad_state(params, circle, lookahead):
    pt = at.ReferenceGenerator(params, circle).at(0.0)
    with pytest.raises(ValueError, match="state"):
        lookahead.forces([0.0] * 5, pt)
    with pytest.raises(ValueError, match="state"):
        lookahead.forces([0.0, 0.0, math.nan, 0.0, 0.0, 0.0], pt)
