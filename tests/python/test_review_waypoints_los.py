"""Regression tests from a hostile review of waypoint paths, closest points, LOSController
and the steppers on waypoint paths (docs/guidance.md#waypoint-paths)."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at

PARAMS = at.VehicleParams()


# ----------------------------------------------------------------- cusps


@pytest.mark.parametrize(
    "waypoints",
    [
        [(0, 0), (1, 0), (0, 0), (1, 0)],  # doubles back twice along one line
        [(0, 0), (2, 0), (1, 0), (3, 0)],
        [(0, 0), (1, 0), (0, 0), (1, 0), (0, 0)],
    ],
)
def test_a_spline_that_doubles_back_on_a_line_is_a_cusp(waypoints):
    """Collinear waypoints that reverse make the spline stop and turn back (its parameter
    speed passes through zero between the curvature samples): the path has no tangent
    there, so it is the documented cusp error, not a path with max_curvature 0."""
    with pytest.raises(ValueError, match="waypoints: .*cusp"):
        at.WaypointPath(waypoints, 1.0)


def test_a_sharp_but_regular_turn_is_still_accepted():
    """The refined cusp check does not reject a tight turn: its curvature is finite and
    max_curvature is at least the sampled curvature at every point."""
    p = at.WaypointPath([(0, 0), (10, 0), (10, 0.5), (0, 0.5)], 0.5)
    s = np.linspace(0, p.length, 4001)
    k = np.array([abs(p.curvature(x)) for x in s])
    assert np.all(np.isfinite(k))
    assert p.max_curvature >= k.max()
    # samples 5 mm apart on turns about 1 m long miss the peak by O((5e-3)^2) relative
    assert p.max_curvature <= k.max() * (1 + 1e-3)


# ----------------------------------------------------------------- open paths end


OPEN = at.WaypointPath([(0, 0), (20, 0), (20, 10)], 0.3)


@pytest.mark.parametrize(
    "controller",
    [at.LOSController(PARAMS, OPEN), at.InverseDynamicsController(PARAMS, kp=1.0, kd=2.0)],
    ids=["los", "inverse-dynamics"],
)
def test_a_stepper_without_stop_time_reaches_the_end_of_an_open_waypoint_path(controller):
    """CVODE steps ahead of advance_to()'s target; without a stop time it evaluated the
    path past its last waypoint and advance_to(duration) failed. The stepper never
    integrates past the end of an open WaypointPath, and equals simulate() there."""
    st = at.Stepper(PARAMS, OPEN, controller)
    st.advance_to(OPEN.duration)
    assert st.time == OPEN.duration
    res = at.simulate(PARAMS, OPEN, controller, OPEN.duration, OPEN.duration / 50)
    # both stop CVODE at the path's end; stepping to the same end from the same start with
    # the same tolerances (rtol 1e-8) the two runs differ by the interpolation of the
    # intermediate outputs only, well below 1e-5 m over 100 m of travel
    np.testing.assert_allclose(st.state[:2], [res.x[-1], res.y[-1]], rtol=0, atol=1e-5)
    with pytest.raises(ValueError, match=r"^t: .*duration of the open WaypointPath"):
        st.advance_to(OPEN.duration + 1.0)
    assert st.time == OPEN.duration  # unchanged by the refused call


def test_simulate_past_the_end_of_an_open_waypoint_path_names_t_end():
    with pytest.raises(ValueError, match=r"^t_end: .*duration of the open WaypointPath"):
        at.simulate(PARAMS, OPEN, at.LOSController(PARAMS, OPEN), OPEN.duration + 10, 1.0)


def test_a_closed_waypoint_path_has_no_end():
    closed = at.WaypointPath([(0, 0), (20, 0), (20, 10)], 0.3, closed=True)
    st = at.Stepper(PARAMS, closed, at.LOSController(PARAMS, closed))
    st.advance_to(1.5 * closed.duration)
    assert st.time == 1.5 * closed.duration


# ----------------------------------------------------------------- closest point, far guess


@pytest.mark.parametrize(
    "path, q",
    [
        (at.Circle(), (1.0, 2.0)),
        (at.FigureEight(), (1.0, 2.0)),
    ],
    ids=["circle", "figure-eight"],
)
def test_closest_point_with_a_huge_guess_is_stationary_or_refused(path, q):
    try:
        s, ct, xp, yp, a = path.closest_point(*q, 1e300)
    except ValueError as e:
        assert str(e).startswith("s_guess")
        # a guess still resolved (2^32 path angles along) is answered
        s, ct, xp, yp, a = path.closest_point(*q, 1e9)
        assert abs((q[0] - xp) * math.cos(a) + (q[1] - yp) * math.sin(a)) < 1e-6
        return
    # a local minimum of the distance: (q - p) . tangent = 0 to rounding of the 10 m scale
    assert abs((q[0] - xp) * math.cos(a) + (q[1] - yp) * math.sin(a)) < 1e-9


# ----------------------------------------------------------------- snapshots across controllers


def test_restoring_an_ilos_snapshot_into_an_alos_stepper_is_refused():
    line = at.StraightLine(speed=0.3)
    ilos = at.Stepper(PARAMS, line, at.LOSController(PARAMS, line, mode="ilos"),
                      initial_error=(0, 3, 0))
    ilos.advance_to(10.0)
    alos = at.Stepper(PARAMS, line, at.LOSController(PARAMS, line, mode="alos"),
                      initial_error=(0, 3, 0))
    snap = ilos.save()
    assert snap.controller_names == ("tau", "psi_f", "r_f", "r_f_dot", "z_psi", "z_u", "y_int")
    with pytest.raises(ValueError, match=r"^snapshot: .*y_int.*beta_hat"):
        alos.restore(snap)
    # the names survive pickling, and a snapshot without names (unknown) is not checked
    with pytest.raises(ValueError, match=r"^snapshot: "):
        alos.restore(pickle.loads(pickle.dumps(snap)))
    alos.restore(at.StepperSnapshot(snap.t, snap.y, snap.disturbance, controller=snap.controller))
    # the same controller restores, from the pickled 6-item state too
    other = at.Stepper(PARAMS, line, at.LOSController(PARAMS, line, mode="ilos"),
                       initial_error=(0, 3, 0))
    other.restore(pickle.loads(pickle.dumps(snap)))
    ilos.restore(snap)
    other.advance_to(20.0)
    ilos.advance_to(20.0)
    assert other.save() == ilos.save()  # the same restart: bit for bit
    with pytest.raises(ValueError, match="controller_names"):
        at.StepperSnapshot(snap.t, snap.y, snap.disturbance, controller=snap.controller,
                           controller_names=("tau",))


# ----------------------------------------------------------------- adaptive: point mass


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: at.AdaptiveInverseDynamicsController.point_mass(PARAMS, 0.0, 0.1), "lookahead"),
        (lambda: at.AdaptiveInverseDynamicsController.point_mass(PARAMS, -1.0, 0.1), "lookahead"),
        (lambda: at.AdaptiveInverseDynamicsController.point_mass(PARAMS, 1.0, math.nan), "psi"),
        (lambda: at.AdaptiveInverseDynamicsController.point_mass_rate(PARAMS, 0.0, 0.1, 0.1),
         "lookahead"),
        (lambda: at.AdaptiveInverseDynamicsController.point_mass_rate(PARAMS, 1.0, math.inf, 0.1),
         "psi"),
        (lambda: at.AdaptiveInverseDynamicsController.point_mass_rate(PARAMS, 1.0, 0.1, math.inf),
         "r"),
    ],
)
def test_point_mass_refuses_bad_arguments(call, name):
    """They returned inf / NaN matrices silently."""
    with pytest.raises(ValueError, match=f"^{name}: "):
        call()


def test_point_mass_values():
    L, psi, r = 2.0, 0.3, 0.05
    R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    M = R @ np.diag([PARAMS.m11, PARAMS.m33 / L]) @ R.T
    np.testing.assert_allclose(
        at.AdaptiveInverseDynamicsController.point_mass(PARAMS, L, psi), M, rtol=1e-14, atol=1e-12)
    J = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_allclose(
        at.AdaptiveInverseDynamicsController.point_mass_rate(PARAMS, L, psi, r),
        r * (PARAMS.m11 - PARAMS.m33 / L) * R @ J @ R.T, rtol=1e-14, atol=1e-12)
