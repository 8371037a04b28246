"""AdaptiveInverseDynamicsController and InertialForce from Python
(docs/theory.md#adaptive-inverse-dynamics): the regressor against an independent numpy
re-implementation, the paper-circle goal, estimates in results, bad arguments, the
inertial force's body components, pickling and snapshots."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at

PAPER = at.VehicleParams.paper()
NAMES = (
    "m11",
    "m22",
    "Xu",
    "Xuu",
    "m33",
    "k_m11",
    "k_Yv",
    "k_Yvv",
    "m11_minus_m22",
    "Nr",
    "Nrr",
    "X_I",
    "Y_I",
    "k_X_I",
    "k_Y_I",
)


def scaled(p, f):
    return at.VehicleParams(
        **{
            n: getattr(p, n) * f
            for n in ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")
        }
    )


def theta_numpy(p, force=(0.0, 0.0)):
    k = p.m33 / p.m22
    X, Y = force
    return np.array(
        [p.m11, p.m22, p.Xu, p.Xuu, p.m33, k * p.m11, k * p.Yv, k * p.Yvv, p.m11 - p.m22]
        + [p.Nr, p.Nrr, X, Y, k * X, k * Y]
    )


def rot(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s], [s, c]])


def regressor_numpy(state, ref, L, lam):
    """The regressor (rows F_u, F_r) and s written out from the law's definition, still
    water: Y theta = diag(m11, m33/L) b - 1/2 r (m11 - m33/L) J sigma - (h1, h2)."""
    x, y, psi, u, v, r = state
    R = rot(psi)
    nR = np.array([math.cos(ref.psi), math.sin(ref.psi)])
    tR = np.array([-math.sin(ref.psi), math.cos(ref.psi)])
    e = np.array([x, y]) + L * R[:, 0] - np.array([ref.x, ref.y]) - L * nR
    p_dot = R @ np.array([u, v + L * r])
    pR_dot = np.array([ref.x_dot, ref.y_dot]) + L * ref.r * tR
    pR_ddot = np.array([ref.x_ddot, ref.y_ddot]) + L * ref.r_dot * tR - L * ref.r**2 * nR
    e_dot = p_dot - pR_dot
    s = e_dot + lam * e
    b = R.T @ (pR_ddot - lam * e_dot)
    s1, s2 = R.T @ s
    c, sn = math.cos(psi), math.sin(psi)
    Y = np.zeros((2, 15))
    col = {n: i for i, n in enumerate(NAMES)}
    Y[0, col["m11"]] = b[0] - r * s2 / 2 + r * (v + L * r)
    Y[0, col["m22"]] = -v * r
    Y[0, col["Xu"]] = u
    Y[0, col["Xuu"]] = u * abs(u)
    Y[0, col["m33"]] = r * s2 / (2 * L)
    Y[0, col["X_I"]] = -c
    Y[0, col["Y_I"]] = -sn
    Y[1, col["m33"]] = (b[1] + r * s1 / 2 - r * u) / L
    Y[1, col["m11"]] = -r * s1 / 2
    Y[1, col["m11_minus_m22"]] = -u * v
    Y[1, col["Nr"]] = r
    Y[1, col["Nrr"]] = r * abs(r)
    Y[1, col["k_m11"]] = u * r / L
    Y[1, col["k_Yv"]] = v / L
    Y[1, col["k_Yvv"]] = v * abs(v) / L
    Y[1, col["k_X_I"]] = sn / L
    Y[1, col["k_Y_I"]] = -c / L
    return Y, s


@pytest.fixture(scope="module")
def circle_runs():
    """The paper circle with K_P = 1, K_D = 2, every plant parameter 30 % above the
    controllers', an inertial force (2, -1) N: the fixed and the adaptive controller."""
    truth = scaled(PAPER, 1.3)
    force = at.InertialForce(2.0, -1.0)
    kw = dict(initial_error=(0.5, 1.0, 1.0), disturbance=force)
    fixed = at.InverseDynamicsController(PAPER, kp=1.0, kd=2.0)
    adaptive = at.AdaptiveInverseDynamicsController(PAPER, kp=1.0, kd=2.0)
    return (
        adaptive,
        at.simulate(truth, at.Circle(), fixed, 600.0, 0.1, **kw),
        at.simulate(truth, at.Circle(), adaptive, 600.0, 0.1, **kw),
    )


def test_names_and_theta_match_an_independent_formula():
    c = at.AdaptiveInverseDynamicsController(PAPER, kp=1.0, kd=2.0)
    assert c.theta_names == NAMES
    assert c.state_names == NAMES
    p = scaled(PAPER, 0.8)
    np.testing.assert_allclose(
        at.AdaptiveInverseDynamicsController.theta_of(p, (3.0, -4.0)),
        theta_numpy(p, (3.0, -4.0)),
        rtol=1e-15,
    )
    # The estimates start at the nominal parameters without a force bias.
    ref = at.ReferenceGenerator(PAPER, at.Circle()).at(0.0)
    np.testing.assert_array_equal(c.initial_state((0, 0, 0, 0, 0, 0), ref), theta_numpy(PAPER))


def test_regressor_and_forces_match_numpy():
    rng = np.random.default_rng(3)
    gen = at.ReferenceGenerator(PAPER, at.FigureEight(20.0, 0.01))
    c = at.AdaptiveInverseDynamicsController(PAPER, kp=(0.7, 1.2), kd=(2.5, 3.0), lookahead=1.4)
    lam = np.array(c.lambda_)
    # lambda = kd/2 - sqrt(kd^2/4 - kp) (both pairs overdamped), k = kd - lambda.
    np.testing.assert_allclose(lam, [1.25 - math.sqrt(1.5625 - 0.7), 1.5 - math.sqrt(2.25 - 1.2)])
    np.testing.assert_allclose(np.array(c.k_s) + lam, [2.5, 3.0])
    for t in (0.0, 40.0, 123.0, 400.0):
        ref = gen.at(t)
        state = np.array([ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r]) + rng.normal(
            scale=[1.0, 1.0, 0.5, 0.2, 0.1, 0.1]
        )
        g = c.regression(state, ref)
        Y, s = regressor_numpy(state, ref, 1.4, lam)
        np.testing.assert_allclose(g["Y"], Y, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(g["s"], s, rtol=1e-12, atol=1e-15)
        # K_s = Kh M_p0 Kh with Kh = diag(sqrt(k)), in body axes.
        Kh = np.diag(np.sqrt(c.k_s))
        M0 = at.AdaptiveInverseDynamicsController.point_mass(PAPER, 1.4, state[2])
        np.testing.assert_allclose(g["damping"], rot(state[2]).T @ Kh @ M0 @ Kh @ s, rtol=1e-12)
        theta_hat = theta_numpy(scaled(PAPER, 1.1), (1.0, 2.0))
        F = c.forces(state, ref, controller_state=theta_hat)
        np.testing.assert_allclose(F, Y @ theta_hat - g["damping"], rtol=1e-11, atol=1e-9)


def test_paper_circle_goal(circle_runs):
    c, fixed, adaptive = circle_runs
    e_fixed = at.metrics(fixed, window=(300.0, 600.0))["e_L_rms"]
    e_adapt = adaptive.metrics(window=(300.0, 600.0))["e_L_rms"]
    assert adaptive.lookahead == 1.0
    assert e_fixed > 1e-3
    assert e_adapt <= e_fixed / 5.0, (e_adapt, e_fixed, e_adapt / e_fixed)
    # The estimates: named rows, inside their bounds (the projection stops an outward
    # motion 1e-4 of the box width inside a bound, far more than the solver's error).
    assert tuple(adaptive.theta_hat) == NAMES
    assert adaptive.theta_names == NAMES
    lo, hi = c.bounds
    for i, name in enumerate(NAMES):
        est = adaptive.theta_hat[name]
        assert est is adaptive.controller_state[name]
        assert est.min() >= lo[i] and est.max() <= hi[i], name
    # A stateless controller has no estimates.
    assert fixed.theta_hat == {} and fixed.theta_names == ()


def test_inertial_force_turns_with_the_heading(circle_runs):
    _, fixed, _ = circle_runs
    X, Y = 2.0, -1.0
    c, s = np.cos(fixed.psi), np.sin(fixed.psi)
    np.testing.assert_allclose(fixed.X_ext, c * X + s * Y, atol=1e-14)
    np.testing.assert_allclose(fixed.Y_ext, -s * X + c * Y, atol=1e-14)
    assert np.all(fixed.N_ext == 0.0)
    assert np.ptp(fixed.psi) > 1.0
    f = at.InertialForce(X, Y)
    expected = [math.cos(0.7) * X + math.sin(0.7) * Y, -math.sin(0.7) * X + math.cos(0.7) * Y, 0]
    np.testing.assert_allclose(f.body(0.7), expected, rtol=1e-15)


def test_inertial_force_value_object():
    f = at.InertialForce(2.0, -1.0)
    assert (f.X, f.Y) == (2.0, -1.0)
    assert f == at.InertialForce(2.0, -1.0) and f != at.InertialForce(2.0, 1.0)
    assert hash(f) == hash(at.InertialForce(2.0, -1.0))
    assert pickle.loads(pickle.dumps(f)) == f
    assert eval(repr(f), vars(at)) == f
    with pytest.raises(ValueError, match="X"):
        at.InertialForce(math.nan, 0.0)
    with pytest.raises(ValueError, match="Y"):
        at.InertialForce(0.0, math.inf)


def test_scenario_and_stepper_accept_an_inertial_force():
    c = at.AdaptiveInverseDynamicsController(PAPER, kp=1.0, kd=2.0)
    f = at.InertialForce(2.0, -1.0)
    sc = at.Scenario(PAPER, at.Circle(), c, t_end=20.0, dt=1.0, disturbance=f)
    assert pickle.loads(pickle.dumps(sc)) == sc
    res = sc.run()
    np.testing.assert_allclose(res.X_ext, np.cos(res.psi) * 2.0 - np.sin(res.psi) * 1.0, atol=1e-14)
    st = sc.stepper()
    st.advance_to(5.0)
    psi = st.state[2]
    np.testing.assert_allclose(st.disturbance, f.body(psi), atol=1e-15)
    st.set_disturbance(at.InertialForce(0.0, 3.0))
    np.testing.assert_allclose(st.disturbance, [3.0 * math.sin(psi), 3.0 * math.cos(psi), 0.0])
    with pytest.raises(ValueError, match="set_disturbance"):
        st.set_disturbance(f, 1.0)


def test_snapshot_restore_continues_identically():
    c = at.AdaptiveInverseDynamicsController(PAPER, kp=1.0, kd=2.0)
    truth = scaled(PAPER, 1.3)
    kw = dict(initial_error=(0.5, 1.0, 1.0), disturbance=at.InertialForce(2.0, -1.0))
    a = at.Stepper(truth, at.Circle(), c, **kw)
    a.advance_to(100.0)
    snap = pickle.loads(pickle.dumps(a.save()))
    assert len(snap.controller) == 15
    a.restore(snap)
    a.advance_to(250.0)
    b = at.Stepper(truth, at.Circle(), c, **kw)
    b.restore(snap)
    b.advance_to(250.0)
    assert a.controller_state == b.controller_state
    np.testing.assert_array_equal(a.state, b.state)
    assert a.controller_state != dict(zip(NAMES, snap.controller))


def test_controller_value_object():
    c = at.AdaptiveInverseDynamicsController(
        PAPER, kp=(1.0, 2.0), kd=3.0, lookahead=0.8, F_u_max=500.0
    )
    assert pickle.loads(pickle.dumps(c)) == c
    assert eval(repr(c), vars(at)) == c
    assert c != at.AdaptiveInverseDynamicsController(PAPER, kp=(1.0, 2.0), kd=3.0, lookahead=0.8)
    np.testing.assert_array_equal(
        c.gamma, at.AdaptiveInverseDynamicsController.default_gamma(PAPER)
    )
    np.testing.assert_array_equal(
        c.bounds, at.AdaptiveInverseDynamicsController.default_bounds(PAPER)
    )
    lo, hi = c.bounds
    th0 = theta_numpy(PAPER)
    assert np.all(lo <= th0) and np.all(th0 <= hi)
    assert hi[NAMES.index("m11_minus_m22")] < 0


def _bounds_with(i, lo, hi):
    b = np.array(at.AdaptiveInverseDynamicsController.default_bounds(PAPER))
    b[0, i], b[1, i] = lo, hi
    return b


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(gamma=np.zeros(15)), "gamma"),
        (dict(gamma=-np.ones(15)), "gamma"),
        (dict(gamma=np.ones(14)), "gamma"),
        (dict(bounds=np.ones((2, 14))), "bounds"),
        (dict(bounds=_bounds_with(0, 300.0, 400.0)), "bounds"),  # misses the nominal m11
        (dict(bounds=_bounds_with(1, -1.0, 400.0)), "bounds"),  # m22 may become negative
        (dict(bounds=_bounds_with(8, -100.0, 5.0)), "bounds"),  # m11 - m22 may reach >= 0
        (dict(bounds=_bounds_with(2, 80.0, 60.0)), "bounds"),  # lower > upper
        (dict(kp=0.0), "kp"),
        (dict(kd=(1.0, 2.0, 3.0)), "kd"),
        (dict(lookahead=-1.0), "lookahead"),
        (dict(F_u_max=0.0), "F_u_max"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(kwargs, name):
    args = dict(params=PAPER, kp=1.0, kd=2.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        at.AdaptiveInverseDynamicsController(**args)


def test_forces_need_the_estimates():
    c = at.AdaptiveInverseDynamicsController(PAPER, kp=1.0, kd=2.0)
    ref = at.ReferenceGenerator(PAPER, at.Circle()).at(0.0)
    with pytest.raises(ValueError, match="controller_state"):
        c.forces((0, 0, 0, 0, 0, 0), ref)
    with pytest.raises(ValueError, match="controller_state"):
        c.forces((0, 0, 0, 0, 0, 0), ref, controller_state=np.ones(3))
