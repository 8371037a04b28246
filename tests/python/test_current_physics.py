"""The closed loop in an ocean current against the equations of docs/theory.md#ocean-current.

(a) An independent implementation of the relative-motion plant, the current-aware reference
    and the look-ahead controller with a known current, in plain Python + scipy (the
    vehicle model, paths and reference equations of ``benchmarks/numpy_closed_loop.py``,
    which share no code with the library, run on the water-relative path velocity
    ``w = p_R' - V_k``), agrees with ``auvtrack.simulate`` to the solver tolerance.
(b) The paper circle in a constant current of 0.05 m/s: with the exact current known the
    look-ahead point error is the solution of ``e'' + K_D e' + K_P e = 0`` (as without
    current); with none known a bounded steady error remains, and the quasi-static
    formula of the docs, evaluated along the simulated trajectory, is that error.
(c) The straight-line identity of the current-aware reference.
(d) Gauss-Markov currents through the Python API: the same seed gives identical runs,
    the speed bounds hold on the simulated ``V_cx, V_cy``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import auvtrack as at

# the independent implementation and the tolerance rules of the closed-loop comparison
from test_independent import (
    ERRORS,
    FORCES,
    PARAMS_AT,
    PARAMS_IND,
    REF_FIELDS,
    TIGHT,
    VEHICLE,
    assert_signal,
    ind,
)

from helpers import PAPER_SCENARIO, at_time

KP, KD, L = 25.0, 5.0, 1.0
PAPER_ERROR = PAPER_SCENARIO["initial_error"]
CURRENT_SPEED, CURRENT_DIRECTION = 0.05, 0.3


# --------------------------------------------------------------------------------------
# (a) the independent implementation
# --------------------------------------------------------------------------------------
def constant_table(speed, direction):
    vx, vy = speed * math.cos(direction), speed * math.sin(direction)
    return lambda t: ((vx, 0.0, 0.0), (vy, 0.0, 0.0))


def varying_table(t):
    """A smooth time-varying current and its exact first two derivatives."""
    a, b = 0.05, 0.03
    return ((0.04 + 0.01 * math.sin(a * t), 0.01 * a * math.cos(a * t),
             -0.01 * a * a * math.sin(a * t)),
            (0.02 * math.cos(b * t), -0.02 * b * math.sin(b * t),
             -0.02 * b * b * math.cos(b * t)))


def varying_velocity(t):
    (vx, _, _), (vy, _, _) = varying_table(t)
    return (vx, vy)


def no_current(t):
    return ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class WaterPath:
    """The path as the current-aware reference sees it: the derivative table of
    ``w = p_R' - V_k`` in the velocity columns (``ind.path_kinematics`` reads only those),
    the path's own position in the first column."""

    def __init__(self, path, known):
        self.path, self.known = path, known

    def evaluate(self, t):
        (x, x1, x2, x3), (y, y1, y2, y3) = self.path.evaluate(t)
        (kx, kx1, kx2), (ky, ky1, ky2) = self.known(t)
        return ((x, x1 - kx, x2 - kx1, x3 - kx2), (y, y1 - ky, y2 - ky1, y3 - ky2))


def reference(t, z, p, path, known):
    """The current-aware reference point: the reference equations on ``w``; the path
    fields (x_dot ... y_ddot) are the path's over ground, and the point carries V_k, V_k'."""
    pt = ind.reference_point(t, z, p, WaterPath(path, known))
    (_, x1, x2, _), (_, y1, y2, _) = path.evaluate(t)
    (kx, kx1, _), (ky, ky1, _) = known(t)
    pt.update(x_dot=x1, y_dot=y1, x_ddot=x2, y_ddot=y2, V_cx=kx, V_cy=ky, V_cx_dot=kx1,
              V_cy_dot=ky1)
    return pt


def body(psi, vx, vy):
    c, s = math.cos(psi), math.sin(psi)
    return c * vx + s * vy, -s * vx + c * vy


def lookahead_forces(p, state, ref, kp=KP, kd=KD, lookahead=L):
    """The look-ahead controller with the known current of ``ref``
    (docs/theory.md#controllers-with-a-known-current); ``state`` over ground."""
    x, y, psi, u, v, r = state
    c, s = math.cos(psi), math.sin(psi)
    uk, vk = body(psi, ref["V_cx"], ref["V_cy"])
    k1, k2 = body(psi, ref["V_cx_dot"], ref["V_cy_dot"])
    ur, vr = u - uk, v - vk
    cR, sR = math.cos(ref["psi"]), math.sin(ref["psi"])
    rR, rR1 = ref["r"], ref["r_dot"]
    e = (x + lookahead * (c - cR) - ref["x"], y + lookahead * (s - sR) - ref["y"])
    wv = v + lookahead * r
    pd = (c * u - s * wv, s * u + c * wv)
    pRd = (ref["x_dot"] - lookahead * rR * sR, ref["y_dot"] + lookahead * rR * cR)
    pRdd = (ref["x_ddot"] - lookahead * (rR1 * sR + rR * rR * cR),
            ref["y_ddot"] + lookahead * (rR1 * cR - rR * rR * sR))
    a = [pRdd[i] + kd * (pRd[i] - pd[i]) - kp * e[i] for i in (0, 1)]
    a1, a2 = c * a[0] + s * a[1], -s * a[0] + c * a[1]
    ud_cmd = a1 + r * wv
    urd_cmd = ud_cmd - (r * vk + k1)
    v_pred = (-p.m11 * ur * r - p.Yv * vr - p.Yvv * vr * abs(vr)) / p.m22 + (-r * uk + k2)
    rd_cmd = (a2 - v_pred - r * u) / lookahead
    return (p.m11 * urd_cmd - p.m22 * vr * r + p.Xu * ur + p.Xuu * ur * abs(ur),
            p.m33 * rd_cmd - (p.m11 - p.m22) * ur * vr + p.Nr * r + p.Nrr * r * abs(r))


def plant_derivatives(p, rel, F, current):
    """d/dt of the relative state (x, y, psi, u_r, v_r, r): the kinetics of the vehicle
    model on the relative velocities, the drift of the current in the kinematics."""
    d = list(ind.vehicle_derivatives(p, rel, *F))
    d[0] += current[0]
    d[1] += current[1]
    return d


def independent_closed_loop(path, plant_current, known, t_end, dt=0.1, initial_error=None):
    """The closed loop of docs/theory.md#ocean-current integrated by solve_ivp (LSODA at
    TIGHT), state (x, y, psi, u_r, v_r, r, gamma, beta); outputs as auvtrack names them."""
    p = PARAMS_IND
    known = known or no_current
    water = WaterPath(path, known)
    z0 = ind.initial_reference_state(p, water, 0.0)
    ref0 = reference(0.0, z0, p, path, known)
    s0 = ind.initial_vehicle_state(ref0, initial_error, "rest")
    (cx, _, _), (cy, _, _) = plant_current(0.0)
    uc, vc = body(s0[2], cx, cy)
    X0 = [s0[0], s0[1], s0[2], s0[3] - uc, s0[4] - vc, s0[5], *z0]

    def over_ground(t, X):
        (cx, cx1, _), (cy, cy1, _) = plant_current(t)
        uc, vc = body(X[2], cx, cy)
        return [X[0], X[1], X[2], X[3] + uc, X[4] + vc, X[5]], (cx, cy)

    def rhs(t, X):
        X = X.tolist()
        state, vc = over_ground(t, X)
        ref = reference(t, X[6:], p, path, known)
        F = lookahead_forces(p, state, ref)
        return plant_derivatives(p, X[:6], F, vc) + list(ind.reference_derivatives(t, X[6:], p,
                                                                                    water))

    grid = ind.time_grid(0.0, t_end, dt)
    sol = solve_ivp(rhs, (0.0, t_end), X0, method="LSODA", t_eval=grid, **TIGHT)
    assert sol.success, sol.message
    out = {n: [] for n in VEHICLE + ERRORS + FORCES + ("u_r", "v_r", "V_cx", "V_cy")}
    refs = {f: [] for f in REF_FIELDS + ("V_cx", "V_cy", "V_cx_dot", "V_cy_dot")}
    for k, t in enumerate(sol.t):
        X = sol.y[:, k].tolist()
        state, vc = over_ground(t, X)
        ref = reference(t, X[6:], p, path, known)
        uk, vk = body(state[2], ref["V_cx"], ref["V_cy"])
        F = lookahead_forces(p, state, ref)
        row = dict(zip(VEHICLE, state))
        row.update(F_u=F[0], F_r=F[1], u_r=X[3], v_r=X[4], V_cx=vc[0], V_cy=vc[1],
                   x_e=state[0] - ref["x"], y_e=state[1] - ref["y"],
                   psi_e=ind.wrap_angle(state[2] - ref["psi"]),
                   u_e=state[3] - uk - ref["u"], v_e=state[4] - vk - ref["v"],
                   r_e=state[5] - ref["r"])
        for n in out:
            out[n].append(row[n])
        for f in refs:
            refs[f].append(ref[f])
    result = {n: np.array(v) for n, v in out.items()}
    result["t"] = sol.t
    result["reference"] = {f: np.array(v) for f, v in refs.items()}
    return result


CASES = {
    "constant": (at.ConstantCurrent(CURRENT_SPEED, CURRENT_DIRECTION),
                 constant_table(CURRENT_SPEED, CURRENT_DIRECTION)),
    "custom": (at.CustomCurrent(varying_velocity), varying_table),
}


@pytest.mark.parametrize("known", ["exact", None])
@pytest.mark.parametrize("case", sorted(CASES))
def test_closed_loop_in_a_current_matches_the_independent_implementation(case, known):
    current, table = CASES[case]
    ctrl = at.InverseDynamicsController(PARAMS_AT, kp=KP, kd=KD, lookahead=L)
    t_end = 300.0
    res = at.simulate(PARAMS_AT, at.Circle(), ctrl, t_end=t_end, dt=0.1,
                      initial_error=PAPER_ERROR, current=current, known_current=known)
    want = independent_closed_loop(ind.Circle(), table, table if known else None, t_end,
                                   initial_error=PAPER_ERROR)
    np.testing.assert_allclose(np.asarray(res.t), want["t"], rtol=0, atol=1e-12)
    # the signals auvtrack integrates or derives: RTOL_SOLVER * SAFETY * scale, as in
    # test_independent (CVODE at rtol 1e-8 against LSODA at 1e-11)
    for n in VEHICLE + ERRORS + FORCES + ("u_r", "v_r"):
        assert_signal(f"{case}/{known}/{n}", getattr(res, n), want[n])
    # the current is a function of t alone: no solver error (a CustomCurrent's central
    # differences do not enter V_c itself)
    for n in ("V_cx", "V_cy"):
        np.testing.assert_allclose(getattr(res, n), want[n], rtol=0, atol=1e-15, err_msg=n)
    for f in REF_FIELDS:
        assert_signal(f"{case}/{known}/reference.{f}", getattr(res.reference, f),
                      want["reference"][f])
    # the known current in the reference: exact values; its rate by the library's
    # central differences for a CustomCurrent (truncation h^4 |V'''''| / 30 ~ 1e-17 here)
    for f in ("V_cx", "V_cy", "V_cx_dot", "V_cy_dot"):
        np.testing.assert_allclose(getattr(res.reference, f), want["reference"][f],
                                   rtol=0, atol=1e-12, err_msg=f)


# --------------------------------------------------------------------------------------
# (b) the paper circle in a constant current of 0.05 m/s
# --------------------------------------------------------------------------------------
def point_error(res, lookahead=L):
    """e = p - p_R, p = (x, y) + L (cos psi, sin psi), shape (N, 2)."""
    ref = res.reference
    return np.column_stack([
        res.x + lookahead * np.cos(res.psi) - ref.x - lookahead * np.cos(ref.psi),
        res.y + lookahead * np.sin(res.psi) - ref.y - lookahead * np.sin(ref.psi)])


def point_error_rate(res, lookahead=L):
    """e' = p' - p_R' (p' from the over-ground velocities)."""
    ref = res.reference
    c, s = np.cos(res.psi), np.sin(res.psi)
    w = res.v + lookahead * res.r
    pd = np.column_stack([c * res.u - s * w, s * res.u + c * w])
    pRd = np.column_stack([ref.x_dot - lookahead * ref.r * np.sin(ref.psi),
                           ref.y_dot + lookahead * ref.r * np.cos(ref.psi)])
    return pd - pRd


def second_order_solution(t, e0, de0, kp=KP, kd=KD):
    """The solution of e'' + kd e' + kp e = 0 (underdamped: kd^2 < 4 kp) per component."""
    sigma, omega = kd / 2.0, math.sqrt(kp - kd * kd / 4.0)
    t = np.asarray(t)[:, None]
    decay = np.exp(-sigma * t)
    return decay * (e0 * np.cos(omega * t) + (de0 + sigma * e0) / omega * np.sin(omega * t))


def paper_run(current=None, known=None, **kw):
    ctrl = at.InverseDynamicsController(PARAMS_AT, kp=KP, kd=KD, lookahead=L)
    return at.simulate(PARAMS_AT, at.Circle(), ctrl, t_end=600.0, dt=0.1,
                       initial_error=PAPER_ERROR, current=current, known_current=known, **kw)


@pytest.fixture(scope="module")
def paper_current():
    return at.ConstantCurrent(CURRENT_SPEED, CURRENT_DIRECTION)


def test_exact_known_current_restores_the_error_dynamics(paper_current):
    plain = paper_run()
    exact = paper_run(paper_current, "exact")
    for label, res in (("no current", plain), ("exact current", exact)):
        e, de = point_error(res), point_error_rate(res)
        # at rest and 1.1 m off: the same error ODE from the run's own start
        assert np.hypot(*e[0]) > 1.0 and np.hypot(*de[0]) > 0.05, label
        want = second_order_solution(res.t, e[0], de[0])
        # positions of scale 10 m at rtol 1e-8: RTOL_SOLVER * SAFETY * 10 m
        np.testing.assert_allclose(e, want, rtol=0, atol=1e-5, err_msg=label)
        late = np.asarray(res.t) >= PAPER_SCENARIO["settle_time"]
        for n in ERRORS:
            assert np.max(np.abs(getattr(res, n)[late])) < PAPER_SCENARIO["settle_bound"], (
                label, n)
    # the current was felt: the plant drifts, and the current-aware reference crabs
    assert np.allclose(exact.V_cx, CURRENT_SPEED * math.cos(CURRENT_DIRECTION), rtol=0,
                       atol=1e-15)
    assert np.max(np.abs(exact.reference.psi - plain.reference.psi)) > 0.3
    assert np.max(np.abs(exact.u - exact.u_r)) > 0.9 * CURRENT_SPEED


def _model_error(res, plant, model):
    """(du', dv' + L dr') in body axes: the plant's over-ground accelerations (relative
    model in the current V_c of the result) minus the controller's model (the vehicle
    model at the over-ground velocities), at the simulated state and forces
    (docs/theory.md#the-steady-error-with-an-unknown-current)."""
    c, s = np.cos(res.psi), np.sin(res.psi)
    u, v, r = res.u, res.v, res.r
    uc, vc = c * res.V_cx + s * res.V_cy, -s * res.V_cx + c * res.V_cy
    ur, vr = u - uc, v - vc
    q, m = plant, model
    # plant: relative kinetics plus the rate of (u_c, v_c) in a constant current
    du_p = (q.m22 * vr * r - q.Xu * ur - q.Xuu * ur * np.abs(ur) + res.F_u) / q.m11 + r * vc
    dv_p = (-q.m11 * ur * r - q.Yv * vr - q.Yvv * vr * np.abs(vr)) / q.m22 - r * uc
    dr_p = ((q.m11 - q.m22) * ur * vr - q.Nr * r - q.Nrr * r * np.abs(r) + res.F_r) / q.m33
    du_m = (m.m22 * v * r - m.Xu * u - m.Xuu * u * np.abs(u) + res.F_u) / m.m11
    dv_m = (-m.m11 * u * r - m.Yv * v - m.Yvv * v * np.abs(v)) / m.m22
    dr_m = ((m.m11 - m.m22) * u * v - m.Nr * r - m.Nrr * r * np.abs(r) + res.F_r) / m.m33
    return np.column_stack([du_p - du_m, (dv_p - dv_m) + L * (dr_p - dr_m)])


def _rotate(psi, b):
    c, s = np.cos(psi), np.sin(psi)
    return np.column_stack([c * b[:, 0] - s * b[:, 1], s * b[:, 0] + c * b[:, 1]])


def test_unknown_current_leaves_the_quasi_static_steady_error(paper_current):
    # tight tolerances: the point error is ~1 mm, the solver's (10 m scale) must stay far
    # below the 0.3 % the quasi-static approximation neglects
    res = paper_run(paper_current, None, rtol=1e-11, atol=1e-13)
    t = np.asarray(res.t)
    steady = (t >= 300.0) & (t <= 600.0)
    e = point_error(res)
    e_qs = _rotate(res.psi, _model_error(res, PARAMS_AT, PARAMS_AT)) / KP
    size = np.hypot(e[:, 0], e[:, 1])[steady]
    # bounded and persistent: it neither decays nor grows over the second half
    first, second = steady & (t < 450.0), steady & (t >= 450.0)
    assert np.max(np.hypot(*e[first].T)) == pytest.approx(np.max(np.hypot(*e[second].T)),
                                                          rel=0.1)
    # the leading-order size of the docs: (0.42 .. 0.44 /s) |V_c| / K_P = 0.84 .. 0.88 mm,
    # within the second-order terms in |V_c| / u_R it drops (the quadratic drags: ~10 %)
    assert 0.84e-3 * 0.85 < np.min(size) and np.max(size) < 0.88e-3 * 1.15, (
        np.min(size), np.max(size))
    # The error obeys e'' + K_D e' + K_P e = R(psi) d exactly, so e - e_qs = -(K_D e' +
    # e'') / K_P: the neglected terms. Evaluated on the quasi-static solution itself (its
    # central differences on the 0.1 s grid), they bound the difference to first order;
    # a factor 2 covers the next order. They must be small for the claim to mean
    # anything: below 1 % of |e| (the forcing varies at ~0.01 rad/s, K_D W / K_P ~ 0.2 %).
    dt = 0.1
    de = np.gradient(e_qs, dt, axis=0)
    dde = np.gradient(de, dt, axis=0)
    neglected = np.hypot(*((KD * de + dde) / KP)[steady].T)
    assert np.max(neglected) < 0.01 * np.max(size)
    diff = np.hypot(*(e - e_qs)[steady].T)
    assert np.max(diff) <= 2.0 * np.max(neglected) + 1e-9, (np.max(diff), np.max(neglected))
    # and the position error is dominated by the heading offset (the crab angle), not the
    # point: |(x_e, y_e)| ~ 2 L sin(|psi_e| / 2) to within the point error
    crab = 2.0 * L * np.abs(np.sin(res.psi_e / 2.0))[steady]
    assert np.max(np.abs(np.hypot(res.x_e, res.y_e)[steady] - crab)) <= 1.01 * np.max(size)
    assert np.max(np.abs(res.psi_e[steady])) > 0.2


# --------------------------------------------------------------------------------------
# (c) the straight-line identity
# --------------------------------------------------------------------------------------
def test_straight_line_identity_of_the_current_aware_reference():
    speed, heading = 0.2, 0.4
    current = at.ConstantCurrent(0.05, heading + math.pi / 2 + 0.3)
    gen = at.ReferenceGenerator(PARAMS_AT, at.StraightLine(speed=speed, heading=heading),
                                current=current)
    Vc = current.velocity(0.0)
    wx, wy = speed * math.cos(heading) - Vc[0], speed * math.sin(heading) - Vc[1]
    nw = math.hypot(wx, wy)
    p = PARAMS_AT
    for t in (0.0, 17.0, 250.0):
        pt = gen.at(t)
        assert abs(pt.gamma) < 1e-14 and abs(pt.v) < 1e-15 and abs(pt.r) < 1e-15, t
        assert pt.psi == pytest.approx(math.atan2(wy, wx), abs=1e-14)
        assert pt.u == pytest.approx(nw, rel=1e-14)
        assert pt.v_P == pytest.approx(nw, rel=1e-14)
        assert abs(pt.F_r) < 1e-12
        assert pt.F_u == pytest.approx(p.Xu * nw + p.Xuu * nw * nw, rel=1e-13)
        assert (pt.V_cx, pt.V_cy) == (Vc[0], Vc[1])
        assert (pt.V_cx_dot, pt.V_cy_dot) == (0.0, 0.0)
        # the path itself is over ground
        assert pt.x_dot == pytest.approx(speed * math.cos(heading), rel=1e-15)
    # the crab angle: into the current
    assert math.atan2(wy, wx) - heading < -0.2


def test_straight_line_with_the_exact_current_converges():
    current = at.ConstantCurrent(0.05, math.pi / 2)
    ctrl = at.InverseDynamicsController(PARAMS_AT, kp=KP, kd=KD, lookahead=L)
    res = at.simulate(PARAMS_AT, at.StraightLine(speed=0.2), ctrl, t_end=150.0, dt=0.1,
                      initial_error=(0.0, 1.0, 0.5), current=current, known_current="exact")
    late = np.asarray(res.t) >= 100.0
    for n in ERRORS:
        assert np.max(np.abs(getattr(res, n)[late])) < 1e-6, n
    k = at_time(res, 150.0)
    assert res.psi[k] == pytest.approx(math.atan2(-0.05, 0.2), abs=1e-6)
    # over ground the vehicle moves along the line, through the water it crabs
    assert res.v[k] == pytest.approx(0.2 * math.sin(math.atan2(0.05, 0.2)), abs=1e-6)
    assert abs(res.v_r[k]) < 1e-6


# --------------------------------------------------------------------------------------
# (d) Gauss-Markov currents through simulate
# --------------------------------------------------------------------------------------
def gauss_markov(seed, bounds=(0.03, 0.07)):
    # stationary std of the speed sigma / sqrt(2 mu) = 0.05 m/s: the bounds are hit often
    return at.GaussMarkovCurrent(0.05, 0.3, mu_speed=0.02, sigma_speed=0.01,
                                 mu_direction=0.01, sigma_direction=0.02,
                                 speed_bounds=bounds, sample_interval=1.0, seed=seed)


def test_gauss_markov_same_seed_same_run_and_bounds_hold():
    ctrl = at.InverseDynamicsController(PARAMS_AT, kp=KP, kd=KD, lookahead=L)

    def run(current, known=None):
        return at.simulate(PARAMS_AT, at.Circle(), ctrl, t_end=400.0, dt=0.1,
                           initial_error=PAPER_ERROR, current=current, known_current=known)

    a, b, other = run(gauss_markov(7)), run(gauss_markov(7)), run(gauss_markov(8))
    for n in at.SIGNALS:
        assert np.array_equal(getattr(a, n), getattr(b, n)), n
    assert not np.array_equal(a.V_cx, other.V_cx)
    # the bounds were active (clipped samples) and hold on the spline between samples
    samples = gauss_markov(7).samples(401)
    assert np.sum(samples[:, 0] == 0.03) > 5 and np.sum(samples[:, 0] == 0.07) > 5
    speed = np.hypot(a.V_cx, a.V_cy)
    eps = 4 * np.finfo(float).eps * 0.07  # the spline's weighted sum and hypot round
    assert np.min(speed) >= 0.03 - eps and np.max(speed) <= 0.07 + eps
    assert np.ptp(speed) > 0.03  # it varied over most of the band
    # the exact current known: the look-ahead point error again follows the error ODE
    exact = run(gauss_markov(7), "exact")
    e = point_error(exact)
    want = second_order_solution(exact.t, e[0], point_error_rate(exact)[0])
    np.testing.assert_allclose(e, want, rtol=0, atol=1e-5)
