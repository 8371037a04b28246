"""Tracking metrics (auvtrack.metrics, SimulationResult.metrics; docs/guidance.md#metrics):
every metric against an independent numpy computation on the stored arrays, settling on
constructed signals, window handling, bad arguments, and what the result records of the
controller.

Tolerance: the C++ accumulator sums sequentially and numpy pairwise, and the two may use
different sin/cos implementations (1 ulp); over a few thousand terms the relative
difference stays below n * eps ~ 1e-12, so rtol = 1e-11. path_error is computed here in
closed form (a circle: the radial offset; a line: the perpendicular offset), the C++ side
by the path's closest point: the two differ by the rounding of the coordinates (~1e-14 m
at 10 m), which only matters for values near zero, hence an absolute 1e-13 for the
path_error keys.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import auvtrack as at

from helpers import golden_section_closest_time

RTOL = 1e-11
SIGNALS = ("e_p", "e_L", "along_track", "cross_track", "path_error", "psi_e")
STATISTICS = ("iae", "ise", "itae", "rms", "max", "final", "settling")
PATH_ERROR_KEYS = tuple(k for k in at.METRIC_UNITS if k.startswith("path_error_"))


# --------------------------------------------------------------------------------------
# the independent computation
# --------------------------------------------------------------------------------------
def trapezoid(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def path_error_of(res):
    """The signed distance to the result's path, positive to the left of the travel, in
    closed form; NaN for a path without a closest point (or none)."""
    path, x, y = res.path, np.asarray(res.x), np.asarray(res.y)
    if isinstance(path, at.Circle):
        cx, cy = path.center
        outward = np.hypot(x - cx, y - cy) - path.radius
        # rate > 0 travels clockwise: the left of the travel is outwards.
        return outward if path.rate > 0 else -outward
    if isinstance(path, at.StraightLine):
        (x0, y0), h = path.start, path.heading
        return -(x - x0) * np.sin(h) + (y - y0) * np.cos(h)
    assert path is None or isinstance(path, at.CustomPath)
    return np.full_like(x, math.nan)


def signals_of(res, L):
    ref = res.reference
    dx, dy = res.x - ref.x, res.y - ref.y
    b = np.arctan2(ref.y_dot, ref.x_dot)
    lx = dx + L * (np.cos(res.psi) - np.cos(ref.psi))
    ly = dy + L * (np.sin(res.psi) - np.sin(ref.psi))
    return {
        "e_p": np.hypot(dx, dy),
        "e_L": np.hypot(lx, ly),
        "along_track": dx * np.cos(b) + dy * np.sin(b),
        "cross_track": -dx * np.sin(b) + dy * np.cos(b),
        "path_error": path_error_of(res),
        "psi_e": np.asarray(res.psi_e),
        "F_u": np.asarray(res.F_u),
        "F_r": np.asarray(res.F_r),
    }


def independent(res, window=None, band=0.01, L=1.0, F_u_max=None, F_r_max=None):
    t = np.asarray(res.t)
    sig = signals_of(res, L)
    if window is not None:
        t_a, t_b = window
        inside = (t > t_a) & (t < t_b)
        tt = np.concatenate([[t_a], t[inside], [t_b]])
        sig = {
            k: np.concatenate([[np.interp(t_a, t, v)], v[inside], [np.interp(t_b, t, v)]])
            for k, v in sig.items()
        }
        t = tt
    bands = (
        dict.fromkeys(SIGNALS, band)
        if not isinstance(band, dict)
        else {**dict.fromkeys(SIGNALS, 0.01), **band}
    )
    length = t[-1] - t[0]
    out = {}
    for name in SIGNALS:
        a = np.abs(sig[name])
        if np.all(np.isnan(a)):  # path_error without a closest point: every key NaN
            out.update({f"{name}_{s}": math.nan for s in STATISTICS})
            continue
        ise = trapezoid(a**2, t)
        outside = np.flatnonzero(a > bands[name])
        if len(outside) and outside[-1] == len(a) - 1:
            settling = math.nan
        else:
            settling = t[outside[-1] + 1] if len(outside) else t[0]
        out.update(
            {
                f"{name}_iae": trapezoid(a, t),
                f"{name}_ise": ise,
                f"{name}_itae": trapezoid((t - t[0]) * a, t),
                f"{name}_rms": math.sqrt(ise / length),
                f"{name}_max": a.max(),
                f"{name}_final": a[-1],
                f"{name}_settling": settling,
            }
        )
    for name, limit in (("F_u", F_u_max), ("F_r", F_r_max)):
        f = sig[name]
        sat = (np.abs(f) >= limit).astype(float) if limit is not None else np.zeros_like(f)
        out.update(
            {
                f"{name}_abs_int": trapezoid(np.abs(f), t),
                f"{name}_sq_int": trapezoid(f**2, t),
                f"{name}_tv": float(np.sum(np.abs(np.diff(f)))),
                f"{name}_peak": np.abs(f).max(),
                f"{name}_saturated_fraction": trapezoid(sat, t) / length,
            }
        )
    return out


def assert_metrics_equal(got, expected):
    assert list(got) == list(at.METRIC_UNITS)
    for key, value in expected.items():
        assert isinstance(got[key], float), key
        if math.isnan(value):
            assert math.isnan(got[key]), key
        else:
            atol = 1e-13 if key in PATH_ERROR_KEYS else 0.0
            assert got[key] == pytest.approx(value, rel=RTOL, abs=atol), key


# --------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def limited_result(params, circle):
    ctrl = at.InverseDynamicsController(
        params, kp=25.0, kd=5.0, lookahead=0.7, F_u_max=2000.0, F_r_max=800.0
    )
    return at.simulate(params, circle, ctrl, t_end=150.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))


@pytest.fixture(scope="module")
def current_result(params, circle, lookahead):
    return at.simulate(
        params,
        circle,
        lookahead,
        t_end=150.0,
        dt=0.1,
        initial_error=(0.5, -1.0, 0.3),
        current=at.ConstantCurrent(0.05, 0.3),
        known_current="exact",
    )


def test_every_metric_of_the_paper_scenario_matches_numpy(paper_result):
    assert paper_result.lookahead == 1.0
    assert_metrics_equal(at.metrics(paper_result), independent(paper_result, L=1.0))


def test_limits_lookahead_and_an_off_grid_window_match_numpy(limited_result):
    res = limited_result
    assert (res.lookahead, res.F_u_max, res.F_r_max) == (0.7, 2000.0, 800.0)
    for window in (None, (0.05, 149.95), (3.0, 40.0), (0.0, 150.0)):
        got = res.metrics(window=window)
        assert_metrics_equal(got, independent(res, window, L=0.7, F_u_max=2000.0, F_r_max=800.0))
    m = res.metrics()
    # The limits are hit at the start (the unlimited run peaks at 8380 N, 2005 N m).
    assert m["F_u_peak"] == 2000.0 and m["F_r_peak"] == 800.0
    assert 0.0 < m["F_u_saturated_fraction"] < 0.1
    assert 0.0 < m["F_r_saturated_fraction"] < 0.1


def test_along_and_cross_track_use_the_over_ground_path_direction(current_result):
    res = current_result
    # In a known current the reference's beta is over the water: it differs from the path
    # direction, so a beta-based split would give other numbers.
    direction = np.arctan2(res.reference.y_dot, res.reference.x_dot)
    assert np.max(np.abs(np.angle(np.exp(1j * (res.reference.beta - direction))))) > 1e-3
    assert_metrics_equal(at.metrics(res), independent(res, L=1.0))


def test_a_controller_without_lookahead_uses_1_m_or_the_argument(params, circle, paper_controller):
    res = at.simulate(
        params, circle, paper_controller, t_end=60.0, dt=0.1, initial_error=(0.5, 1.0, 1.0)
    )
    assert res.lookahead is None and res.F_u_max is None
    assert_metrics_equal(res.metrics(), independent(res, L=1.0))
    assert_metrics_equal(res.metrics(lookahead=2.5), independent(res, L=2.5))
    assert res.metrics(lookahead=2.5)["e_L_iae"] != res.metrics()["e_L_iae"]


# --------------------------------------------------------------------------------------
# values that can be wrong
# --------------------------------------------------------------------------------------
def test_paper_scenario_values(paper_result):
    m = paper_result.metrics()
    res = paper_result
    # Converged at the end of the circle; started 1.118 m, 1 rad off, at rest.
    assert m["e_p_final"] < 1e-4 and m["psi_e_final"] < 1e-4 and m["e_L_final"] < 1e-4
    assert m["e_p_max"] == pytest.approx(math.hypot(0.5, 1.0), rel=1e-15)
    assert m["psi_e_max"] == pytest.approx(1.0, rel=1e-15)
    assert m["cross_track_max"] == pytest.approx(1.0, rel=1e-12)  # the start, on a circle
    assert m["F_u_peak"] == np.max(np.abs(res.F_u))
    assert m["F_r_peak"] == np.max(np.abs(res.F_r))
    assert m["F_u_saturated_fraction"] == 0.0  # no limits
    # Settles inside the first quarter of the circle, after e_p < 1 cm for good.
    e_p = np.hypot(res.x_e, res.y_e)
    t_in = m["e_p_settling"]
    assert 0.0 < t_in < 157.0
    assert np.all(e_p[res.t >= t_in] <= 0.01) and e_p[res.t < t_in][-1] > 0.01
    assert m["e_p_rms"] == pytest.approx(math.sqrt(m["e_p_ise"] / res.t[-1]), rel=1e-15)


# --------------------------------------------------------------------------------------
# constructed signals: settling, bands
# --------------------------------------------------------------------------------------
def with_position_error(res, e, path=None):
    """A copy of res whose centre is e(t) to the right of the reference point."""
    signals = {name: np.array(v) for name, v in res.as_dict().items()}
    ref = res.reference
    direction = np.arctan2(ref.y_dot, ref.x_dot)
    signals["x"] = ref.x + e * np.sin(direction)
    signals["y"] = ref.y - e * np.cos(direction)
    return at.SimulationResult(signals, ref, res.stats, path=path)


def test_settling_time_on_constructed_signals(paper_result):
    t = paper_result.t
    e = np.where(t < 100.0, 1.0, 0.005)
    e[(t > 200.0) & (t < 201.0)] = 0.02  # leaves the band again, re-enters at t = 201
    m = at.metrics(with_position_error(paper_result, e))
    expected = t[np.flatnonzero((t > 200.0) & (t < 201.0))[-1] + 1]
    assert m["e_p_settling"] == expected == m["cross_track_settling"]
    assert m["along_track_settling"] == 0.0  # inside from the start
    # A wider band for cross_track only: it settles at the first step below 1 m.
    wide = at.metrics(with_position_error(paper_result, e), band={"cross_track": 0.05})
    assert wide["cross_track_settling"] == t[np.flatnonzero(t >= 100.0)[0]]
    assert wide["e_p_settling"] == expected
    # With the circle: the right of the clockwise travel is inwards, |path_error| = e too.
    on_circle = at.metrics(
        with_position_error(paper_result, e, paper_result.path), band={"path_error": 0.05}
    )
    assert on_circle["path_error_settling"] == wide["cross_track_settling"]
    assert on_circle["path_error_max"] == pytest.approx(1.0, rel=1e-12)
    assert on_circle["e_p_settling"] == expected
    # Never settles: outside at the last point.
    e[-1] = 0.5
    never = at.metrics(with_position_error(paper_result, e))
    assert math.isnan(never["e_p_settling"]) and math.isnan(never["cross_track_settling"])
    # A window after the last excursion: settled from its start.
    late = at.metrics(with_position_error(paper_result, np.full_like(t, 0.005)), window=(300, 400))
    assert late["e_p_settling"] == 300.0
    assert late["e_p_itae"] == pytest.approx(0.005 * 100.0**2 / 2, rel=1e-12)
    assert late["e_p_iae"] == pytest.approx(0.5, rel=1e-12)


def test_a_result_built_without_controller_information(paper_result):
    signals = {name: np.array(v) for name, v in paper_result.as_dict().items()}
    res = at.SimulationResult(signals, paper_result.reference, paper_result.stats)
    assert (res.lookahead, res.F_u_max, res.F_r_max, res.path) == (None, None, None, None)
    got, full = res.metrics(), paper_result.metrics()
    assert list(got) == list(full)
    # L = 1 m either way; without a path, path_error is NaN.
    assert {k: v for k, v in got.items() if k not in PATH_ERROR_KEYS} == {
        k: v for k, v in full.items() if k not in PATH_ERROR_KEYS
    }
    assert all(math.isnan(got[k]) for k in PATH_ERROR_KEYS)
    assert not any(math.isnan(full[k]) for k in PATH_ERROR_KEYS)
    with_path = at.SimulationResult(
        signals, paper_result.reference, paper_result.stats, path=paper_result.path
    )
    assert with_path.metrics() == full
    with pytest.raises(ValueError, match="path"):
        at.SimulationResult(signals, paper_result.reference, paper_result.stats, path="circle")


def test_result_keeps_the_controller_information_through_pickle(limited_result):
    res = pickle.loads(pickle.dumps(limited_result))
    assert (res.lookahead, res.F_u_max, res.F_r_max) == (0.7, 2000.0, 800.0)
    assert repr(res.path) == repr(limited_result.path)
    assert res.metrics() == limited_result.metrics()
    assert repr(res) == repr(limited_result)
    assert repr(res).startswith("<SimulationResult: 1501 points")


# --------------------------------------------------------------------------------------
# window and bad arguments
# --------------------------------------------------------------------------------------
def test_whole_run_window_equals_the_default(paper_result):
    assert paper_result.metrics(window=(0.0, paper_result.t[-1])) == paper_result.metrics()


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"window": (10.0, 10.0)}, "window"),
        ({"window": (20.0, 10.0)}, "window"),
        ({"window": (-1.0, 10.0)}, "window"),
        ({"window": (0.0, 1e4)}, "window"),
        ({"window": (0.0, math.nan)}, "window"),
        ({"window": (1.0, 2.0, 3.0)}, "window"),
        ({"window": "all"}, "window"),
        ({"band": 0.0}, "band"),
        ({"band": -0.01}, "band"),
        ({"band": math.inf}, "band"),
        ({"band": "wide"}, "band"),
        ({"band": True}, "band"),
        ({"band": [0.1, 0.2]}, "band"),
        ({"band": {"speed": 0.1}}, "band"),
        ({"band": {"e_p": -1.0}}, "band"),
        ({"band": {1: 0.1}}, "band"),
        ({"lookahead": 0.0}, "lookahead"),
        ({"lookahead": math.nan}, "lookahead"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(paper_result, kwargs, name):
    with pytest.raises(ValueError, match=name):
        paper_result.metrics(**kwargs)


# --------------------------------------------------------------------------------------
# path_error
# --------------------------------------------------------------------------------------
def test_simulate_records_the_path(paper_result, limited_result, circle):
    assert isinstance(paper_result.path, at.Circle)
    assert limited_result.path is circle


def test_path_error_of_a_straight_line_run_matches_numpy(params, lookahead):
    line = at.StraightLine(start=(2.0, -1.0), heading=0.4, speed=0.3)
    res = at.simulate(params, line, lookahead, t_end=80.0, dt=0.1, initial_error=(0.3, -1.5, 0.5))
    assert res.path is line
    m = res.metrics()
    assert_metrics_equal(m, independent(res, L=1.0))
    # The start: the initial error (x_e, y_e) = (0.3, -1.5) from a point on the line,
    # 1.498 m to its right.
    start = -0.3 * math.sin(0.4) - 1.5 * math.cos(0.4)
    assert m["path_error_max"] >= abs(start) - 1e-12
    assert m["path_error_final"] < 1e-3 and m["path_error_settling"] < 80.0
    window = (5.0, 55.55)
    assert_metrics_equal(res.metrics(window=window), independent(res, window, L=1.0))


def test_path_error_band_by_name(paper_result):
    default = paper_result.metrics()
    wide = paper_result.metrics(band={"path_error": 0.2})
    assert wide["path_error_settling"] < default["path_error_settling"]
    assert wide["e_p_settling"] == default["e_p_settling"]
    assert_metrics_equal(wide, independent(paper_result, band={"path_error": 0.2}, L=1.0))


def test_a_custom_path_has_nan_path_error_and_still_pickles(params, circle, lookahead):
    custom = at.CustomPath(lambda t: circle.evaluate(t))
    kwargs = dict(t_end=40.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))
    res = at.simulate(params, custom, lookahead, **kwargs)
    assert res.path is None  # no closest point: not kept (nor its callable)
    m = res.metrics()
    assert list(m) == list(at.METRIC_UNITS)
    assert all(math.isnan(m[k]) for k in PATH_ERROR_KEYS)
    assert_metrics_equal(m, independent(res, L=1.0))
    # The same run on the Circle itself: the other keys agree, path_error is measured.
    on_circle = at.simulate(params, circle, lookahead, **kwargs).metrics()
    for key, value in m.items():
        if key in PATH_ERROR_KEYS:
            continue
        if math.isnan(value):
            assert math.isnan(on_circle[key]), key
        else:
            assert on_circle[key] == pytest.approx(value, rel=1e-9), key
    assert on_circle["path_error_max"] == pytest.approx(math.hypot(0.5, 11.0) - 10.0, rel=1e-12)
    # The lambda is not in the result: it pickles. Given a CustomPath, the metrics are
    # the same (NaN path_error).
    copy = pickle.loads(pickle.dumps(res))
    assert copy.path is None
    assert all(math.isnan(copy.metrics()[k]) for k in PATH_ERROR_KEYS)
    signals = {name: np.array(v) for name, v in res.as_dict().items()}
    given = at.SimulationResult(signals, res.reference, res.stats, path=custom)
    assert all(math.isnan(given.metrics()[k]) for k in PATH_ERROR_KEYS)
    assert_metrics_equal(given.metrics(), independent(res, L=1.0))


def tracked_distance_by_brute_force(path, x, y, step=0.02, reach=20.0):
    """The signed distance of every point (x[k], y[k]) to an open WaypointPath,
    independently of closest_point: the path sampled every ``step`` [s] of its time; the
    first point's nearest sample over the whole path, every later one's within ``reach``
    [s] of the previous point's time; refined by golden section on evaluate() inside the
    path's duration (an end is the clamped minimum). The sign and value are (q - c) . n,
    n the left normal at the found time: the distance inside, the offset normal to the end
    tangent beyond an end. Returns (path times, distances)."""
    grid = np.linspace(0.0, path.duration, int(path.duration / step) + 1)
    pos = np.array([path.evaluate(t)[:, 0] for t in grid])
    times, dist = [], []
    k_prev = None
    for q in np.column_stack([x, y]):
        lo, hi = (
            (0, len(grid) - 1)
            if k_prev is None
            else (
                max(k_prev - int(reach / step), 0),
                min(k_prev + int(reach / step), len(grid) - 1),
            )
        )
        k = lo + int(np.argmin(np.sum((pos[lo : hi + 1] - q) ** 2, axis=1)))
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        t = golden_section_closest_time(path, q, a, b, 100)
        d = path.evaluate(t)
        normal = np.array([-d[1, 1], d[0, 1]]) / np.hypot(d[0, 1], d[1, 1])
        times.append(t)
        dist.append(float((q - d[:, 0]) @ normal))
        k_prev = int(np.argmin(np.abs(grid - t)))
    return np.array(times), np.array(dist)


def test_path_error_of_a_waypoint_run_past_the_end_matches_a_brute_force_search(params):
    """LOS at 0.6 m/s on a 0.5 m/s three-leg lawnmower in a cross current: the vehicle
    arrives early and ends metres beyond the open path's end, so path_error covers the
    tracked closest point through the turns and the offset normal to the end tangent.
    Tolerance: both searches locate the minimum to ~1e-9 s; the signed distance is second
    order in that error inside the path and first order only through the end tangent's
    normal, which is straight there; the coordinates (~50 m) round to 1e-14 m. Summed over
    the run the statistics agree to 1e-9 relative (1e-12 m absolute)."""
    waypoints, _ = at.missions.lawnmower_waypoints(3, 40.0, 20.0, 5.0)
    path = at.WaypointPath(waypoints, speed=0.5)
    ctrl = at.LOSController(params, path, mode="los", U_d=0.6)
    kwargs = dict(initial_error=(0.0, 2.0, 0.3), current=at.ConstantCurrent(0.05, math.pi / 2))
    res = at.simulate(params, path, ctrl, path.duration, 1.0, **kwargs)
    assert res.path is path
    times, d = tracked_distance_by_brute_force(path, res.x, res.y)
    # The case this test is about: the last points are past the end, metres along its line.
    end = path.evaluate(path.duration)
    beyond = (np.array([res.x[-1], res.y[-1]]) - end[:, 0]) @ end[:, 1] / path.speed
    assert times[-1] == pytest.approx(path.duration, abs=1e-6) and beyond > 5.0
    t = np.asarray(res.t)
    a = np.abs(d)
    ise = trapezoid(a**2, t)
    outside = np.flatnonzero(a > 0.01)
    expected = {
        "path_error_iae": trapezoid(a, t),
        "path_error_ise": ise,
        "path_error_itae": trapezoid(t * a, t),
        "path_error_rms": math.sqrt(ise / t[-1]),
        "path_error_max": a.max(),
        "path_error_final": a[-1],
        "path_error_settling": math.nan if outside[-1] == len(a) - 1 else t[outside[-1] + 1],
    }
    m = res.metrics()
    for key, value in expected.items():
        if math.isnan(value):
            assert math.isnan(m[key]), key
        else:
            assert m[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    assert m["path_error_max"] > 1.0  # the start and the turns, not a vacuous zero
    # Computed while the run integrates: the same numbers, bit for bit.
    live = at._core.simulate_metrics(params, path, ctrl, path.duration, 1.0, **kwargs)
    assert all(live[k] == m[k] or (math.isnan(live[k]) and math.isnan(m[k])) for k in m)


def test_a_window_keeps_the_closest_point_tracked_from_the_start_of_the_run(params, lookahead):
    """A figure-eight run through its crossing, 1 m off: for a while the other branch is
    nearer than the travelled one (by 0.1 m). A window starting there still measures the
    travelled branch (every point before the window tracked), not the global closest point.
    The expected values follow the documented tracking with closest_point (first point
    global, then each guessed from the previous one's s); the same closest points, so the
    statistics agree to the summation order (1e-12 relative)."""
    eight = at.FigureEight(phase=math.pi - 0.1)
    res = at.simulate(params, eight, lookahead, 60.0, 0.1, initial_error=(0.0, 1.0, 0.0))
    s, tracked, nearest = None, [], []
    for x, y in zip(res.x, res.y):
        s, d, *_ = eight.closest_point(x, y) if s is None else eight.closest_point(x, y, s_guess=s)
        tracked.append(abs(d))
        nearest.append(abs(eight.closest_point(x, y)[1]))
    tracked, nearest, t = np.array(tracked), np.array(nearest), np.asarray(res.t)
    k = int(np.argmax(tracked - nearest))
    assert tracked[k] - nearest[k] > 0.05  # the case this test is about
    inside = t >= t[k]
    m = res.metrics(window=(t[k], 60.0))
    assert m["path_error_max"] == pytest.approx(tracked[inside].max(), rel=1e-12)
    assert m["path_error_max"] > nearest[inside].max() + 0.01
    assert m["path_error_iae"] == pytest.approx(trapezoid(tracked[inside], t[inside]), rel=1e-12)
