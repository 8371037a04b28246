"""LOSController from Python: the line-of-sight family (docs/guidance.md#line-of-sight-guidance),
controller states in results and steppers, pickling, bad arguments."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at

HEADING, SPEED, V_C, DELTA = 0.4, 0.3, 0.05, 5.0
START = (1.0, -2.0)
MODES = ("los", "ilos", "alos")


@pytest.fixture(scope="module")
def line():
    return at.StraightLine(start=START, heading=HEADING, speed=SPEED)


def cross_track(res):
    """Signed distance of the vehicle to the line, positive to the left (numpy, independent
    of the controller)."""
    dx, dy = res.x - START[0], res.y - START[1]
    return -dx * math.sin(HEADING) + dy * math.cos(HEADING)


def three_m_left():
    return (-3.0 * math.sin(HEADING), 3.0 * math.cos(HEADING), 0.0)


def cross_current():
    return at.ConstantCurrent(V_C, HEADING + math.pi / 2)


def crab_angle_unknown_current(U_d=SPEED, V_c=V_C):
    """The steady crab angle when the surge loop holds the measured surge u = U_d
    (docs/guidance.md#line-of-sight-guidance): V_c s^2 + U_d s - V_c = 0, s = sin(beta_c)."""
    return math.asin((math.sqrt(U_d**2 + 4 * V_c**2) - U_d) / (2 * V_c))


@pytest.mark.parametrize("mode", MODES)
def test_converges_on_a_line_without_current(params, line, mode):
    c = at.LOSController(params, line, mode=mode)
    res = at.simulate(params, line, c, 1500.0, 1.0, initial_error=three_m_left())
    assert abs(cross_track(res)[-1]) < 1e-3
    assert abs(res.u[-1] - SPEED) < 1e-6  # U_d defaults to the path speed


def los_in_the_cross_current(params, line, known_current=None):
    """LOS with the default gains, from rest 3 m left of the line, 1500 s in the cross
    current (told to the controller or not)."""
    return at.simulate(
        params,
        line,
        at.LOSController(params, line),
        1500.0,
        1.0,
        initial_error=three_m_left(),
        current=cross_current(),
        known_current=known_current,
    )


def test_los_offset_in_a_cross_current(params, line):
    res = los_in_the_cross_current(params, line)
    offset = DELTA * math.tan(crab_angle_unknown_current())
    assert offset > 0.8  # not a vanishing effect
    assert cross_track(res)[-1] == pytest.approx(offset, abs=1e-6)
    # sin(beta_c) = V_c / U_r with U_r the speed through the water.
    U_r = math.hypot(res.u_r[-1], res.v_r[-1])
    assert math.asin(V_C / U_r) == pytest.approx(crab_angle_unknown_current(), abs=1e-8)


def test_los_offset_with_the_current_known(params, line):
    res = los_in_the_cross_current(params, line, known_current="exact")
    assert cross_track(res)[-1] == pytest.approx(DELTA * math.tan(math.asin(V_C / SPEED)), abs=1e-6)


@pytest.mark.parametrize("mode", ["ilos", "alos"])
def test_ilos_alos_remove_the_offset(params, line, mode):
    c = at.LOSController(params, line, mode=mode)
    res = at.simulate(
        params, line, c, 1500.0, 1.0, initial_error=three_m_left(), current=cross_current()
    )
    assert abs(cross_track(res)[-1]) < 1e-3
    crab = crab_angle_unknown_current()
    # course - heading = the crab angle
    assert math.atan2(res.v[-1], res.u[-1]) == pytest.approx(crab, abs=1e-6)
    if mode == "alos":
        assert res.controller_state["beta_hat"][-1] == pytest.approx(crab, abs=1e-6)
    else:
        # ILOS: the integral holds atan(sigma y_int / Delta) = beta_c.
        y_int = res.controller_state["y_int"][-1]
        assert math.atan(c.gains["sigma"] * y_int / DELTA) == pytest.approx(crab, abs=1e-5)


def test_controller_state_is_named_and_tau_is_the_closest_point(params, line):
    c = at.LOSController(params, line, mode="ilos")
    res = at.simulate(params, line, c, 200.0, 2.0, initial_error=three_m_left())
    assert tuple(res.controller_state) == c.state_names
    assert c.state_names == ("tau", "psi_f", "r_f", "r_f_dot", "z_psi", "z_u", "y_int")
    for values in res.controller_state.values():
        assert values.shape == res.t.shape
    # On a line the closest point is the projection: along-track distance / speed.
    dx, dy = res.x - START[0], res.y - START[1]
    along = (dx * math.cos(HEADING) + dy * math.sin(HEADING)) / SPEED
    np.testing.assert_allclose(res.controller_state["tau"], along, rtol=0, atol=1e-6)
    # The filter starts at the vehicle's heading.
    assert res.controller_state["psi_f"][0] == res.psi[0]


def test_stateless_controllers_have_no_controller_state(params, circle, lookahead):
    res = at.simulate(params, circle, lookahead, 1.0, 0.5)
    assert res.controller_state == {}
    assert lookahead.state_size == 0 and lookahead.state_names == ()


def test_lawnmower_mission_is_completed(params):
    wp = np.array([(0, 0), (40, 0), (40, 10), (0, 10), (0, 20), (40, 20), (40, 30), (0, 30)], float)
    path = at.WaypointPath(wp, speed=SPEED)  # 7 legs
    T = path.length / SPEED
    for mode in MODES:
        c = at.LOSController(params, path, mode=mode, U_d=0.35)
        res = at.simulate(params, path, c, T, 1.0, current=at.ConstantCurrent(V_C, 1.0))
        # The closest point passes the end of the path, and the vehicle every waypoint
        # (LOS cuts the corners by about a metre with Delta = 5 m).
        assert res.controller_state["tau"][-1] > T, mode
        for x, y in wp:
            assert np.min(np.hypot(res.x - x, res.y - y)) < 2.5, (mode, x, y)


def wrap(angle):
    return math.atan2(math.sin(angle), math.cos(angle))


def documented_state_derivatives(c, path, state, xc):
    """The internal states' derivatives as docs/guidance.md#line-of-sight-guidance writes
    them (no current, no limits, U_d the path speed), computed here at the state's tau."""
    g, delta, w = c.gains, c.lookahead_distance, c.gains["omega_f"]
    d = path.evaluate(xc[0])
    pt, c1, c2 = d[:, 0], d[:, 1], d[:, 2]
    p = np.asarray(state[:2])
    psi, u, v, _ = state[2:]
    p_dot = np.array([math.cos(psi) * u - math.sin(psi) * v, math.sin(psi) * u + math.cos(psi) * v])
    f = (p - pt) @ c1
    tau_dot = (p_dot @ c1 + g["k_tau"] * f) / max(c1 @ c1 - (p - pt) @ c2, 0.1 * (c1 @ c1))
    pi_p = math.atan2(c1[1], c1[0])
    y_e = (p - pt) @ np.array([-math.sin(pi_p), math.cos(pi_p)])
    if c.mode == "los":
        psi_d, last = pi_p - math.atan(y_e / delta), []
    elif c.mode == "ilos":
        shifted = y_e + g["sigma"] * xc[6]
        psi_d = pi_p - math.atan(shifted / delta)
        last = [delta * y_e / (delta**2 + shifted**2)]
    else:
        psi_d = pi_p - xc[6] - math.atan(y_e / delta)
        last = [g["gamma_a"] * delta * y_e / math.hypot(delta, y_e)]
    psi_f, r_f, r_f_dot = xc[1:4]
    filter_jerk = w**3 * wrap(psi_d - psi_f) - 3 * w**2 * r_f - 3 * w * r_f_dot
    U_d = float(np.linalg.norm(c1))
    return [tau_dot, r_f, r_f_dot, filter_jerk, wrap(psi - psi_f), u - U_d, *last]


@pytest.mark.parametrize("mode", MODES)
def test_state_derivatives_are_the_documented_laws_and_depend_on_their_arguments_only(params, mode):
    """On a circle (c'' != 0), with tau off the closest point (f != 0): outside the circle,
    and 1.1 m from its centre, where the guard of tau' acts, with psi_d and psi_f on either
    side of +-pi. The same arguments give the same numbers whatever was called in between
    (no hidden history). Agreement to rounding (1e-13 on values of order 1)."""
    circle = at.Circle(radius=20.0, rate=0.015)
    c = at.LOSController(params, circle, mode=mode, lookahead_distance=4.0)
    ref = at.ReferenceGenerator(params, circle).at(3.0)
    cases = [
        ((1.0, 21.5, 0.3, 0.25, 0.02, -0.01), (2.0, 0.1, 0.02, -0.004, 0.3, -0.2, 0.4)),
        ((0.5, 1.0, 3.1, 0.2, -0.03, 0.05), (-1.5, -3.1, -0.01, 0.003, -0.2, 0.1, -0.3)),
    ]
    guarded = []
    for state, offsets in cases:
        xc = np.array(c.initial_state(state, ref), float)
        xc[0] += offsets[0]
        xc[1:] = offsets[1 : len(xc)]
        d = circle.evaluate(xc[0])
        reach = (np.asarray(state[:2]) - d[:, 0]) @ d[:, 2]
        guarded.append(d[:, 1] @ d[:, 1] - reach < 0.1 * (d[:, 1] @ d[:, 1]))
        got = np.array(c.state_derivatives(state, ref, xc))
        forces = c.forces(state, ref, xc)
        np.testing.assert_allclose(
            got, documented_state_derivatives(c, circle, state, xc), rtol=0, atol=1e-13
        )
        for _ in range(3):  # other calls in between change nothing
            c.state_derivatives(tuple(1.1 * x for x in state), ref, 0.5 * xc)
            c.forces(tuple(0.9 * x for x in state), ref, 0.7 * xc)
        assert np.array_equal(c.state_derivatives(state, ref, xc), got)
        assert c.forces(state, ref, xc) == forces
    assert guarded == [False, True]


def test_anti_windup_holds_the_integrals_while_the_forces_are_saturated(params, line):
    """F_u_max = 20 N gives a top speed of 0.216 m/s (Xu u + Xuu u|u| = 20 N), below
    U_d = 0.3 m/s: F_u sits at its limit for the whole run with u - U_d < 0, so z_u holds
    its initial 0 (integrating, it would reach about -0.08 m/s * 200 s = -17 m). Started
    1.5 rad off the line's heading, F_r sits at -F_r_max while psi - psi_f > 0: z_psi
    holds (integrating, it would gather tens of rad s), and integrates again once F_r is
    inside its limit. Held means unchanged to the solver's rounding of a state whose
    derivative is zero (1e-9 rad s; measured 1e-10)."""
    c = at.LOSController(params, line, mode="los", F_u_max=20.0, F_r_max=2.0)
    x0, y0, _ = three_m_left()
    res = at.simulate(params, line, c, 200.0, 0.5, initial_error=(x0, y0, 1.5))
    z_u, z_psi = res.controller_state["z_u"], res.controller_state["z_psi"]
    assert np.all(res.F_u == 20.0) and np.all(res.u < SPEED)
    assert np.max(np.abs(z_u)) < 1e-9
    saturated = np.flatnonzero(res.F_r != -2.0)
    held = slice(2, saturated[saturated > 2][0])  # from t = 1 s to the first unsaturated
    assert res.t[held][-1] > 30.0  # a long saturated turn
    e_psi = np.angle(np.exp(1j * (res.psi - res.controller_state["psi_f"])))
    assert np.all(e_psi[held] > 0.0)  # the error would drive F_r further into its limit
    assert np.trapezoid(e_psi[held], res.t[held]) > 10.0  # what it would have integrated
    assert np.max(np.abs(z_psi[held] - z_psi[2])) < 1e-9
    assert np.max(np.abs(z_psi - z_psi[2])) > 1e-3  # unsaturated, z_psi integrates


def test_stepper_snapshot_restore_with_controller_states(params, line):
    c = at.LOSController(params, line, mode="alos")
    a = at.Stepper(params, line, c, initial_error=three_m_left(), current=cross_current())
    a.advance_to(50.0)
    snap = pickle.loads(pickle.dumps(a.save()))
    assert snap == a.save()
    assert len(snap.controller) == 7
    a.advance_to(150.0)
    b = at.Stepper(params, line, c, current=cross_current())
    b.restore(snap)
    assert list(b.controller_state.values()) == list(snap.controller)
    b.advance_to(150.0)
    # One restart apart: ~100 local tolerances (rtol 1e-8) of states up to ~150.
    for k, v in a.controller_state.items():
        assert b.controller_state[k] == pytest.approx(v, abs=100 * 1e-8 * 150), k
    np.testing.assert_allclose(b.state, a.state, rtol=0, atol=100 * 1e-8 * 50)
    # A snapshot without the controller's states is refused, naming them.
    with pytest.raises(ValueError, match="snapshot.controller"):
        b.restore(at.StepperSnapshot(snap.t, snap.y, snap.disturbance))


def test_forces_need_the_controller_state(params, line):
    c = at.LOSController(params, line)
    ref = at.ReferenceGenerator(params, line).at(0.0)
    state = (1.0, 1.0, HEADING, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="controller_state"):
        c.forces(state, ref)
    xc = c.initial_state(state, ref)
    assert xc.shape == (6,)
    F_u, F_r = c.forces(state, ref, xc)
    assert math.isfinite(F_u) and math.isfinite(F_r)
    assert c.state_derivatives(state, ref, xc).shape == (6,)
    with pytest.raises(ValueError, match="controller_state"):
        c.forces(state, ref, xc[:3])


def test_repr_pickle_and_properties(params, line):
    c = at.LOSController(params, line, mode="ilos", lookahead_distance=4.0, U_d=0.25, sigma=0.1)
    assert c.mode == "ilos" and c.lookahead_distance == 4.0 and c.U_d == 0.25
    assert c.gains["sigma"] == 0.1
    assert c.path is line
    assert repr(c).startswith("LOSController(") and "mode='ilos'" in repr(c)
    c2 = pickle.loads(pickle.dumps(c))
    assert c2 == c and repr(c2) == repr(c)
    assert at.LOSController(params, line) != c


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"mode": "pid"}, "mode"),
        ({"lookahead_distance": 0.0}, "lookahead_distance"),
        ({"lookahead_distance": math.nan}, "lookahead_distance"),
        ({"U_d": -0.1}, "U_d"),
        ({"omega_f": 0.0}, "omega_f"),
        ({"sigma": -1.0}, "sigma"),
        ({"gamma_a": math.inf}, "gamma_a"),
        ({"k_tau": 0.0}, "k_tau"),
        ({"F_u_max": 0.0}, "F_u_max"),
    ],
)
def test_bad_arguments(params, line, kwargs, name):
    with pytest.raises(ValueError, match=name):
        at.LOSController(params, line, **kwargs)


def test_a_path_without_closest_point_is_refused(params):
    custom = at.CustomPath(lambda t: [[t, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="path"):
        at.LOSController(params, custom)


def test_snapshot_pickled_without_controller_states_still_loads(params, circle, lookahead):
    st = at.Stepper(params, circle, lookahead)
    st.advance_to(1.0)
    snap = st.save()
    state = snap.__getstate__()
    assert len(state) == 6 and len(state[4]) == 0 and state[5] == ()
    old = at.StepperSnapshot.__new__(at.StepperSnapshot)
    old.__setstate__(state[:4])  # the 4-item state of a snapshot from before
    assert old == snap
    unnamed = at.StepperSnapshot.__new__(at.StepperSnapshot)
    unnamed.__setstate__(state[:5])  # the 5-item state: before the names were recorded
    assert unnamed == snap and unnamed.controller_names == ()
