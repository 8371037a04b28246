"""VehicleParams and Vehicle (docs/theory.md#vehicle-model) through Python."""

import copy
import math
import pickle

import numpy as np
import pytest

import auvtrack as at

TABLE1 = dict(m11=215.0, m22=265.0, m33=80.0, Xu=70.0, Xuu=100.0, Yv=100.0, Yvv=200.0,
              Nr=50.0, Nrr=100.0)


def test_paper_parameters_are_table_1():
    p = at.VehicleParams.paper()
    for name, value in TABLE1.items():
        assert getattr(p, name) == value
    assert p.to_dict() == TABLE1
    assert at.VehicleParams() == p  # the keyword defaults are Table 1


def test_from_rigid_body_gives_table_1():
    p = at.VehicleParams.from_rigid_body(m=185.0, Iz=50.0, X_udot=-30.0, Y_vdot=-80.0,
                                         N_rdot=-30.0, Xu=70.0, Xuu=100.0, Yv=100.0,
                                         Yvv=200.0, Nr=50.0, Nrr=100.0)
    assert p == at.VehicleParams.paper()
    q = at.VehicleParams.from_rigid_body(m=100.0, Iz=10.0, X_udot=-5.0, Y_vdot=-50.0,
                                         N_rdot=-2.0)
    assert (q.m11, q.m22, q.m33) == (105.0, 150.0, 12.0)


def test_keyword_construction_equality_hash_repr_pickle():
    p = at.VehicleParams(**{**TABLE1, "m22": 300.0, "Nrr": 0.0})
    assert p.m22 == 300.0 and p.Nrr == 0.0
    assert p != at.VehicleParams.paper()
    assert hash(p) == hash(at.VehicleParams(**{**TABLE1, "m22": 300.0, "Nrr": 0.0}))
    assert eval(repr(p), {"VehicleParams": at.VehicleParams}) == p
    assert pickle.loads(pickle.dumps(p)) == p
    assert copy.deepcopy(p) == p
    assert (p == "not params") is False


def test_params_are_immutable_and_replace_copies():
    p = at.VehicleParams.paper()
    with pytest.raises(AttributeError):
        p.m11 = 1.0
    q = p.replace(m22=1.1 * p.m22)
    assert q.m22 == pytest.approx(291.5) and p.m22 == 265.0
    with pytest.raises(ValueError, match="m23"):
        p.replace(m23=1.0)
    with pytest.raises(ValueError, match="m33"):
        p.replace(m33=0.0)


def test_keyword_only():
    with pytest.raises(TypeError):
        at.VehicleParams(215.0, 265.0)


@pytest.mark.parametrize("name", ["m11", "m22", "m33"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_mass(name, value):
    with pytest.raises(ValueError, match=name):
        at.VehicleParams(**{name: value})


@pytest.mark.parametrize("name", ["Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr"])
@pytest.mark.parametrize("value", [-1e-9, math.nan, -math.inf])
def test_bad_drag(name, value):
    with pytest.raises(ValueError, match=name):
        at.VehicleParams(**{name: value})


def test_bad_rigid_body():
    with pytest.raises(ValueError, match="Iz"):
        at.VehicleParams.from_rigid_body(Iz=0.0)
    with pytest.raises(ValueError, match="m22"):  # m - Y_vdot <= 0
        at.VehicleParams.from_rigid_body(m=10.0, Y_vdot=20.0)


def test_equal_masses_are_a_valid_plant():
    v = at.Vehicle(at.VehicleParams(m11=200.0, m22=200.0))
    assert np.all(np.isfinite(v.derivatives([0, 0, 0, 1, 0.1, 0.01], 1.0, 0.1)))


def test_derivatives_match_the_model_equations():
    p = at.VehicleParams.paper()
    veh = at.Vehicle(p)
    s = np.array([1.0, -2.0, 0.7, 0.3, -0.05, 0.02])
    F_u, F_r, d = 12.0, -1.5, (0.5, -0.3, 0.2)
    x, y, psi, u, v, r = s
    expected = [
        u * math.cos(psi) - v * math.sin(psi),
        u * math.sin(psi) + v * math.cos(psi),
        r,
        (p.m22 * v * r - p.Xu * u - p.Xuu * u * abs(u) + F_u + d[0]) / p.m11,
        (-p.m11 * u * r - p.Yv * v - p.Yvv * v * abs(v) + d[1]) / p.m22,
        ((p.m11 - p.m22) * u * v - p.Nr * r - p.Nrr * r * abs(r) + F_r + d[2]) / p.m33,
    ]
    got = veh.derivatives(s, F_u, F_r, disturbance=d)
    assert got.shape == (6,)
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-16)
    # default disturbance is zero
    np.testing.assert_allclose(veh.derivatives(s, F_u, F_r),
                               veh.derivatives(s, F_u, F_r, (0, 0, 0)), rtol=0, atol=0)


def test_inverse_dynamics_inverts_derivatives():
    veh = at.Vehicle(at.VehicleParams.paper())
    u, v, r, u_dot, r_dot = 0.4, 0.02, -0.03, 0.01, -0.002
    F_u, F_r = veh.inverse_dynamics(u, v, r, u_dot, r_dot)
    ds = veh.derivatives([0, 0, 0, u, v, r], F_u, F_r)
    assert ds[3] == pytest.approx(u_dot, rel=1e-12)
    assert ds[5] == pytest.approx(r_dot, rel=1e-12)


def test_vehicle_value_semantics():
    veh = at.Vehicle(at.VehicleParams.paper())
    assert veh.params == at.VehicleParams.paper()
    assert pickle.loads(pickle.dumps(veh)) == veh
    assert "Vehicle(VehicleParams(m11=215" in repr(veh)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(state=[0, 0, 0, 0, 0]), "state"),
        (dict(state=[0, 0, math.nan, 0, 0, 0]), "state"),
        (dict(disturbance=(1.0, 2.0)), "disturbance"),
        (dict(disturbance=(1.0, math.inf, 0.0)), "disturbance"),
    ],
)
def test_derivatives_bad_input(kwargs, name):
    veh = at.Vehicle(at.VehicleParams.paper())
    args = dict(state=[0, 0, 0, 0.1, 0, 0], F_u=1.0, F_r=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        veh.derivatives(**args)


def test_open_loop_on_the_reference_stays_on_it(params, circle):
    """Vehicle.simulate from a state on the reference with the open-loop forces F_uR, F_rR
    (piecewise linear on the grid) follows the reference. Tolerance: the steady circle has
    constant F_uR, F_rR, so the inputs are exact; the open loop is only marginally stable
    along the path (a position offset is not corrected), so the drift is the solver's
    global error, a few rtol * 10 m = a few 1e-7 m (measured: 7e-9 m); allow 1e-6 m."""
    ref = at.ReferenceGenerator(params, circle).sample(100.0, 0.5)
    s0 = [ref.x[0], ref.y[0], ref.psi[0], ref.u[0], ref.v[0], ref.r[0]]
    traj = at.Vehicle(params).simulate(s0, ref.t, ref.F_u, ref.F_r)
    assert isinstance(traj, at.Trajectory)
    assert traj.state.shape == (len(ref.t), 6)
    np.testing.assert_array_equal(traj.t, ref.t)
    np.testing.assert_array_equal(traj.state[:, 3], traj.u)
    assert np.max(np.hypot(traj.x - ref.x, traj.y - ref.y)) < 1e-6
    assert np.max(np.abs(traj.psi - ref.psi)) < 1e-7
    np.testing.assert_allclose(traj.u, ref.u, rtol=0, atol=1e-8)
    np.testing.assert_allclose(traj.v, ref.v, rtol=0, atol=1e-8)
    np.testing.assert_allclose(traj.r, ref.r, rtol=0, atol=1e-8)
    assert traj.stats["steps"] > 0


def test_open_loop_on_figure_eight_reference(params):
    """The same on the figure-eight, whose F_uR, F_rR vary: piecewise-linear inputs on a
    dt = 0.01 s grid differ from the smooth forces by dt^2/8 |F''| < 1e-9 N (negligible),
    so again the solver's global error remains (measured: 7e-9 m, 2e-8 rad); allow 1e-6."""
    path = at.FigureEight(phase=0.3)
    ref = at.ReferenceGenerator(params, path).sample(60.0, 0.01)
    s0 = [ref.x[0], ref.y[0], ref.psi[0], ref.u[0], ref.v[0], ref.r[0]]
    traj = at.Vehicle(params).simulate(s0, ref.t, ref.F_u, ref.F_r)
    assert np.max(np.hypot(traj.x - ref.x, traj.y - ref.y)) < 1e-6
    assert np.max(np.abs(traj.psi - ref.psi)) < 1e-6


def test_open_loop_constant_force_reaches_drag_balance(params):
    """F_u held, from rest, no turning: u -> root of Xu u + Xuu u^2 = F_u."""
    F_u = 50.0
    traj = at.Vehicle(params).simulate([0, 0, 0, 0, 0, 0], np.linspace(0, 200, 201), F_u, 0.0)
    u_inf = (-params.Xu + math.sqrt(params.Xu ** 2 + 4 * params.Xuu * F_u)) / (2 * params.Xuu)
    assert traj.u[-1] == pytest.approx(u_inf, rel=1e-7)
    assert np.max(np.abs(traj.v)) == 0.0 and np.max(np.abs(traj.y)) == 0.0


def test_open_loop_disturbance_forms_agree(params):
    t = np.linspace(0, 20, 41)
    veh = at.Vehicle(params)
    a = veh.simulate([0, 0, 0, 0.1, 0, 0], t, 10.0, 0.0, disturbance=(1.0, 2.0, 0.5))
    b = veh.simulate([0, 0, 0, 0.1, 0, 0], t, 10.0, 0.0, disturbance=lambda tt: (1.0, 2.0, 0.5))
    np.testing.assert_allclose(a.state, b.state, rtol=1e-12, atol=1e-14)
    c = veh.simulate([0, 0, 0, 0.1, 0, 0], t, 10.0, 0.0)
    assert np.max(np.abs(a.state - c.state)) > 1e-2


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(t=[0.0, 1.0, 1.0]), "t"),
        (dict(t=[[0.0, 1.0]]), "t"),
        (dict(F_u=[1.0, 2.0]), "F_u"),
        (dict(F_r=[0.0, math.nan, 0.0]), "F_r"),
        (dict(initial_state=[0, 0, 0]), "initial_state"),
        (dict(disturbance=(0.0, 0.0)), "disturbance"),
        (dict(rtol=0.0), "rtol"),
    ],
)
def test_open_loop_bad_input(params, kwargs, name):
    args = dict(initial_state=[0] * 6, t=[0.0, 1.0, 2.0], F_u=1.0, F_r=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        at.Vehicle(params).simulate(**args)
