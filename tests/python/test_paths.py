"""Paths (docs/theory.md#paths): formulas, derivative tables, value semantics, CustomPath."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at

from helpers import golden_section_closest_time


def circle_table(t, R=10.0, w=0.01, cx=0.0, cy=0.0, phase=0.0):
    th = w * t + phase
    s, c = math.sin(th), math.cos(th)
    return [[cx + R * s, R * w * c, -R * w * w * s, -R * w ** 3 * c],
            [cy + R * c, -R * w * s, -R * w * w * c, R * w ** 3 * s]]


def paper_circle_fn(t):
    """Module-level (picklable) CustomPath function: the paper circle."""
    return circle_table(t)


def test_circle_is_the_papers_eq_23():
    c = at.Circle()
    assert (c.radius, c.rate, c.center, c.phase) == (10.0, 0.01, (0.0, 0.0), 0.0)
    for t in (0.0, 1.0, 123.4):
        d = c.evaluate(t)
        assert d.shape == (2, 4) and d.dtype == np.float64
        np.testing.assert_allclose(d, circle_table(t), rtol=1e-14, atol=1e-15)
    # the paper: x = 10 sin(0.01 t), y = 10 cos(0.01 t), clockwise
    assert c.evaluate(0.0)[:, 0] == pytest.approx([0.0, 10.0])


def test_circle_parameters():
    c = at.Circle(radius=3.0, rate=-0.2, center=(1.0, -2.0), phase=0.5)
    np.testing.assert_allclose(c.evaluate(2.0), circle_table(2.0, 3.0, -0.2, 1.0, -2.0, 0.5),
                               rtol=1e-14, atol=1e-15)


def test_figure_eight_formula():
    f = at.FigureEight(amplitude=20.0, rate=0.01, center=(1.0, 2.0), phase=0.3)
    t = 37.0
    th = 0.01 * t + 0.3
    d = f.evaluate(t)
    assert d[0, 0] == pytest.approx(1.0 + 20.0 * math.sin(th), rel=1e-14)
    assert d[1, 0] == pytest.approx(2.0 + 20.0 * math.sin(th) * math.cos(th), rel=1e-14)
    assert (f.amplitude, f.rate, f.center, f.phase) == (20.0, 0.01, (1.0, 2.0), 0.3)


def test_straight_line_formula():
    line = at.StraightLine(start=(1.0, 2.0), heading=0.5, speed=0.3)
    d = line.evaluate(10.0)
    np.testing.assert_allclose(
        d, [[1.0 + 3.0 * math.cos(0.5), 0.3 * math.cos(0.5), 0, 0],
            [2.0 + 3.0 * math.sin(0.5), 0.3 * math.sin(0.5), 0, 0]], rtol=1e-14, atol=1e-16)
    assert at.StraightLine().speed == 0.2 and at.StraightLine().start == (0.0, 0.0)


@pytest.mark.parametrize(
    "path",
    [at.Circle(radius=10.0, rate=0.01), at.Circle(radius=4.0, rate=-0.3, phase=1.0),
     at.FigureEight(), at.FigureEight(amplitude=5.0, rate=-0.05, phase=0.3),
     at.StraightLine(heading=2.0, speed=1.5)],
    ids=repr,
)
def test_derivative_table_is_consistent(path):
    """Column k+1 is the time derivative of column k: central differences with h = 1e-3 s
    (truncation h^2/6 |next derivative| plus rounding 1e-16 |x| / h, both < 1e-7 here)."""
    h = 1e-3
    for t in (0.0, 7.0, 100.0):
        d = path.evaluate(t)
        fd = (path.evaluate(t + h) - path.evaluate(t - h)) / (2 * h)
        np.testing.assert_allclose(fd[:, :3], d[:, 1:], rtol=0, atol=1e-7)


def test_negative_rate_reverses_direction(params):
    cw = at.ReferenceGenerator(params, at.Circle(rate=0.01)).at(0.0)
    ccw = at.ReferenceGenerator(params, at.Circle(rate=-0.01)).at(0.0)
    assert cw.omega == pytest.approx(-0.01) and ccw.omega == pytest.approx(0.01)
    assert ccw.v == pytest.approx(-cw.v, rel=1e-9)  # mirrored side-slip
    assert ccw.F_r == pytest.approx(-cw.F_r, rel=1e-9)


@pytest.mark.parametrize(
    "path",
    [at.Circle(radius=3.0, rate=-0.2, center=(1.0, -2.0), phase=0.5),
     at.FigureEight(amplitude=5.0, rate=0.05, center=(0.0, 1.0), phase=0.3),
     at.StraightLine(start=(1.0, 2.0), heading=0.5, speed=0.3)],
    ids=repr,
)
def test_path_value_semantics(path):
    copy = pickle.loads(pickle.dumps(path))
    assert type(copy) is type(path) and copy == path and hash(copy) == hash(path)
    np.testing.assert_array_equal(copy.evaluate(3.0), path.evaluate(3.0))
    assert eval(repr(path), vars(at)) == path
    assert isinstance(path, at.Path)


def test_path_equality_distinguishes():
    assert at.Circle() != at.Circle(phase=0.1)
    assert at.Circle() != at.FigureEight()
    assert (at.Circle() == 3) is False


def test_custom_path_evaluates_fn():
    calls = []

    def fn(t):
        calls.append(t)
        return np.array(circle_table(t))

    p = at.CustomPath(fn)
    assert p.fn is fn
    np.testing.assert_array_equal(p.evaluate(2.5), circle_table(2.5))
    assert calls == [2.5]
    assert "CustomPath" in repr(p)
    # a nested list is accepted as well as an array
    np.testing.assert_array_equal(at.CustomPath(paper_circle_fn).evaluate(1.0), circle_table(1.0))


def test_custom_path_pickles_when_fn_does():
    p = pickle.loads(pickle.dumps(at.CustomPath(paper_circle_fn)))
    assert p.fn is paper_circle_fn
    with pytest.raises((pickle.PicklingError, AttributeError)):  # "Can't pickle local object"
        pickle.dumps(at.CustomPath(lambda t: circle_table(t)))


def test_custom_path_agrees_with_circle(params, lookahead):
    """The paper circle as a Python callable gives the built-in Circle's reference and
    closed loop. The tables agree to rounding (1e-16 relative); through the adaptive
    solver that rounding changes the step sequence (and Newton's iterates, whose
    convergence test stops at a fraction of the local tolerance), so the two closed loops
    differ by their global errors. Each is within ~4 rtol * max(1, |signal|) of a
    rtol = 1e-12 run (measured: 4.1e-8 on v at rtol 1e-8), so they differ by at most
    twice that: allowed 10 rtol * max(1, |signal|). That the difference is solver error,
    not a different problem: it shrinks with the tolerance (same bound at rtol 1e-11)."""
    custom = at.CustomPath(paper_circle_fn)
    a = at.ReferenceGenerator(params, custom).sample(100.0, 0.5)
    b = at.ReferenceGenerator(params, at.Circle()).sample(100.0, 0.5)
    for name in at.REFERENCE_SIGNALS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12,
                                   err_msg=name)
    for rtol in (1e-8, 1e-11):
        tol = dict(rtol=rtol, atol=rtol * 1e-2)
        ra = at.simulate(params, custom, lookahead, 60.0, 0.1, initial_error=(0.5, 1.0, 1.0),
                         **tol)
        rb = at.simulate(params, at.Circle(), lookahead, 60.0, 0.1,
                         initial_error=(0.5, 1.0, 1.0), **tol)
        for name in at.SIGNALS:
            scale = max(1.0, float(np.max(np.abs(getattr(rb, name)))))
            np.testing.assert_allclose(getattr(ra, name), getattr(rb, name), rtol=0,
                                       atol=10 * rtol * scale, err_msg=f"{name}, rtol {rtol}")


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: at.Circle(radius=0.0), "radius"),
        (lambda: at.Circle(radius=-1.0), "radius"),
        (lambda: at.Circle(radius=math.nan), "radius"),
        (lambda: at.Circle(rate=0.0), "rate"),
        (lambda: at.Circle(rate=math.inf), "rate"),
        (lambda: at.Circle(center=(0.0, 0.0, 0.0)), "center"),
        (lambda: at.Circle(center=(math.nan, 0.0)), "center"),
        (lambda: at.Circle(center="origin"), "center"),
        (lambda: at.Circle(phase=math.inf), "phase"),
        (lambda: at.FigureEight(amplitude=0.0), "amplitude"),
        (lambda: at.FigureEight(amplitude=-2.0), "amplitude"),
        (lambda: at.FigureEight(rate=0.0), "rate"),
        (lambda: at.FigureEight(center=(1.0,)), "center"),
        (lambda: at.StraightLine(speed=0.0), "speed"),
        (lambda: at.StraightLine(speed=-0.2), "speed"),
        (lambda: at.StraightLine(heading=math.nan), "heading"),
        (lambda: at.StraightLine(start=(0.0, math.inf)), "start"),
        (lambda: at.CustomPath(42), "CustomPath"),
    ],
)
def test_bad_path_arguments(make, name):
    with pytest.raises(ValueError, match=name):
        make()


def test_negative_rates_are_valid():
    assert at.Circle(rate=-0.01).rate == -0.01
    assert at.FigureEight(rate=-0.01).rate == -0.01


@pytest.mark.parametrize(
    "value, shape",
    [(np.zeros(8), r"\(8,\)"), (np.zeros((4, 2)), r"\(4, 2\)"), ([1.0, 2.0], r"\(2,\)"),
     (np.zeros((2, 4, 1)), r"\(2, 4, 1\)")],
)
def test_custom_path_wrong_shape(value, shape):
    p = at.CustomPath(lambda t: value)
    with pytest.raises(ValueError, match=r"CustomPath.*2x4.*" + shape):
        p.evaluate(0.0)


def test_custom_path_not_numeric():
    with pytest.raises(ValueError, match="CustomPath"):
        at.CustomPath(lambda t: "circle").evaluate(0.0)
    with pytest.raises(ValueError, match="CustomPath"):
        at.CustomPath(lambda t: [[1, 2, 3, 4], [1, 2]]).evaluate(0.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_custom_path_non_finite(params, lookahead, bad):
    def fn(t):
        d = np.array(circle_table(t))
        if t > 5.0:
            d[1, 2] = bad
        return d

    p = at.CustomPath(fn)
    with pytest.raises(ValueError, match=r"CustomPath.*non-finite.*t = 5\.5"):
        p.evaluate(5.5)
    # inside a simulation, too (during the integration, with the GIL released)
    with pytest.raises(ValueError, match="CustomPath.*non-finite"):
        at.simulate(params, p, lookahead, 20.0, 0.1)


# ----------------------------------------------------------------- waypoint paths


def lawnmower(legs=6, leg=40.0, spacing=10.0):
    """A survey of `legs` legs of length `leg` along x, `spacing` apart (waypoints)."""
    pts = []
    for k in range(legs):
        a, b = (0.0, leg) if k % 2 == 0 else (leg, 0.0)
        pts += [(a, spacing * k), (b, spacing * k)]
    return pts


LOOP = [(0, 0), (12, -3), (20, 4), (17, 12), (9, 9), (4, 14), (-3, 8)]

WAYPOINT_PATHS = [
    at.WaypointPath(lawnmower(), 0.2),
    at.WaypointPath(lawnmower(), 0.2, degree=7),
    at.WaypointPath(LOOP, 0.5, closed=True),
    at.WaypointPath(np.array(LOOP, dtype=float), 0.5, closed=True, degree=7),
    at.WaypointPath([(0, 0), (1, 0.5), (30, 2), (31, 6), (10, 20)], 1.5),
]


def independent_spline(points, closed, degree):
    """The same spline by an independent construction: every span's monomial
    coefficients in u = (theta - theta_i) / h_i at once, from the interpolation,
    continuity (orders 1 .. degree-1) and end conditions, one dense solve per axis.
    Returns (knots, coefficients (spans, degree + 1, 2))."""
    P = np.asarray(points, dtype=float)
    if closed:
        P = np.vstack([P, P[:1]])
    h = np.linalg.norm(np.diff(P, axis=0), axis=1)
    n, p, m = len(h), degree, (degree - 1) // 2
    knots = np.concatenate([[0.0], np.cumsum(h)])
    size = n * (p + 1)

    def deriv_row(i, k, u):
        """Coefficients giving d^k/dtheta^k of span i at u (u = 0 or 1)."""
        row = np.zeros(size)
        for j in range(k, p + 1):
            row[i * (p + 1) + j] = math.factorial(j) / math.factorial(j - k) * u ** (j - k)
        return row / h[i] ** k

    A, b = [], []
    for i in range(n):
        A += [deriv_row(i, 0, 0.0), deriv_row(i, 0, 1.0)]
        b += [P[i], P[i + 1]]
    joints = range(n) if closed else range(1, n)
    for i in joints:
        for k in range(1, p):
            A.append(deriv_row(i - 1, k, 1.0) - deriv_row(i, k, 0.0))
            b.append(np.zeros(2))
    if not closed:
        d0 = (P[1] - P[0]) / h[0]
        d1 = (P[-1] - P[-2]) / h[-1]
        for k in range(1, m + 1):
            A += [deriv_row(0, k, 0.0), deriv_row(n - 1, k, 1.0)]
            b += [d0 if k == 1 else np.zeros(2), d1 if k == 1 else np.zeros(2)]
    coef = np.linalg.solve(np.array(A), np.array(b))
    return knots, h, coef.reshape(n, p + 1, 2)


@pytest.mark.parametrize("path", WAYPOINT_PATHS, ids=repr)
def test_waypoint_path_is_the_specified_spline(path):
    """Two implementations give the same curve: points of the independent spline lie on
    the path (distance < 1e-9 m) with the same tangent, and its arc lengths (Gauss-
    Legendre with 60 nodes per span, exact to rounding for these polynomials' speed)
    equal waypoint_arc_lengths to 1e-10 relative."""
    knots, h, coef = independent_spline(path.waypoints, path.closed, path.degree)
    x, w = np.polynomial.legendre.leggauss(60)
    u = 0.5 * (x + 1)
    arcs = [0.0]
    j = np.arange(path.degree + 1)
    for i in range(len(h)):
        dq = (j[1:, None] * coef[i, 1:, :]).T @ (u[None, :] ** (j[:-1, None]))  # (2, nodes)
        arcs.append(arcs[-1] + 0.5 * np.sum(w * np.linalg.norm(dq, axis=0)))
        for uu in (0.13, 0.5, 0.91):
            X = coef[i].T @ uu ** j
            dX = (j[1:, None] * coef[i, 1:, :]).T @ uu ** j[:-1]
            s, ct, xp, yp, ang = path.closest_point(X[0], X[1])
            assert math.hypot(xp - X[0], yp - X[1]) < 1e-9
            assert abs(ct) < 1e-9
            assert math.isclose(ang, math.atan2(dX[1], dX[0]), abs_tol=1e-8)
    expected = arcs[:-1] if path.closed else arcs
    np.testing.assert_allclose(path.waypoint_arc_lengths, expected, rtol=1e-10, atol=1e-12)
    assert path.length == pytest.approx(arcs[-1], rel=1e-10)


@pytest.mark.parametrize("path", WAYPOINT_PATHS, ids=repr)
def test_waypoint_path_passes_through_waypoints_at_constant_speed(path):
    pts = np.unique(np.asarray(path.waypoints), axis=0)
    assert len(path.waypoint_arc_lengths) == len(path.waypoints)
    for wp, s in zip(np.asarray(path.waypoints), path.waypoint_arc_lengths):
        np.testing.assert_allclose(path.evaluate(s / path.speed)[:, 0], wp, rtol=0, atol=1e-9)
    assert len(pts) >= 3
    rng = np.random.default_rng(1)
    for t in rng.uniform(0, path.duration, 50):
        assert np.linalg.norm(path.evaluate(t)[:, 1]) == pytest.approx(path.speed, rel=1e-10)
    assert path.duration == pytest.approx(path.length / path.speed, rel=1e-15)


@pytest.mark.parametrize("path", WAYPOINT_PATHS, ids=repr)
def test_waypoint_path_derivatives(path):
    """Central differences, h = 2.5e-4 T (T the time per minimum radius of curvature).
    The truncation h^2/6 |f^(3)| is largest on the lawnmower, whose derivatives change
    faster than T near the corners: measured 1.6e-6 of the next column's scale at
    h = 1e-3 T, falling as h^2 (halving h quarters it), so ~1e-7 here; rounding (positions
    to 1e-14 m, theta(s) to 1e-13) adds < 1e-10. Times within 2h of a knot, where degree 5
    is only C^4, are skipped. Across the knots the table is continuous: the change over
    2e-6 T is ~2e-6 of each column's scale, a jump would be O(1)."""
    T = 1.0 / (path.max_curvature * path.speed)
    h = 2.5e-4 * T
    grid = np.linspace(0, path.duration, 1501)
    scale = np.max(np.abs([path.evaluate(t) for t in grid]), axis=(0, 1))
    knots = np.asarray(path.waypoint_arc_lengths) / path.speed
    rng = np.random.default_rng(2)
    for t in rng.uniform(3 * h, path.duration - 3 * h, 40):
        if np.min(np.abs(t - np.concatenate([knots, [path.duration]]))) < 2.5 * h:
            continue
        fd = (path.evaluate(t + h) - path.evaluate(t - h)) / (2 * h)
        d = path.evaluate(t)
        for col in range(3):
            assert np.max(np.abs(fd[:, col] - d[:, col + 1])) <= 1e-6 * scale[col + 1], col
    eps = 1e-6 * T
    inner = knots if path.closed else knots[1:-1]
    for tk in inner:
        jump = np.abs(path.evaluate(tk + eps) - path.evaluate(tk - eps))
        assert np.all(jump.max(axis=0) <= 1e-4 * scale), (tk, jump)
    assert scale[3] > 0


def test_closed_waypoint_path_is_periodic():
    path = at.WaypointPath(LOOP, 0.5, closed=True)
    for t in (0.0, 3.3, 0.7 * path.duration):
        for k in (1, -1, 4):
            np.testing.assert_allclose(path.evaluate(t + k * path.duration), path.evaluate(t),
                                       rtol=1e-9, atol=1e-9 * np.abs(path.evaluate(t)).max())
    repeated = at.WaypointPath(LOOP + [LOOP[0]], 0.5, closed=True)
    assert repeated.length == path.length
    assert len(repeated.waypoints) == len(LOOP) + 1


def test_open_waypoint_path_ends_straight_along_the_end_chords():
    path = at.WaypointPath([(0, 0), (3, 4), (10, 4), (12, -2)], 0.3)
    start, end = path.evaluate(0.0), path.evaluate(path.duration)
    np.testing.assert_allclose(start[:, 1], [0.18, 0.24], rtol=0, atol=1e-14)
    np.testing.assert_allclose(end[:, 1], 0.3 * np.array([2, -6]) / math.hypot(2, 6), atol=1e-12)
    np.testing.assert_allclose(start[:, 2], 0, atol=1e-14)
    np.testing.assert_allclose(end[:, 2], 0, atol=1e-12)
    with pytest.raises(ValueError, match=r"\bt\b"):
        path.evaluate(path.duration + 1e-3)
    with pytest.raises(ValueError, match=r"\bt\b"):
        path.evaluate(-1.0)


def test_waypoint_path_curvature():
    path = at.WaypointPath(LOOP, 0.5, closed=True)
    s = np.linspace(0, path.length, 20001)
    k = np.array([path.curvature(x) for x in s])
    assert np.max(np.abs(k)) <= path.max_curvature <= np.max(np.abs(k)) * (1 + 1e-4)
    # a simple counter-clockwise loop turns once: integral of curvature = 2 pi
    assert np.trapezoid(k, s) == pytest.approx(2 * math.pi, rel=1e-6)
    ref = at.ReferenceGenerator(at.VehicleParams.paper(), path).at(40.0)
    assert path.curvature(20.0) == pytest.approx(ref.omega / 0.5, rel=1e-9)


def test_waypoint_path_value_semantics():
    path = at.WaypointPath(np.array(LOOP, dtype=float), 0.5, closed=True, degree=7)
    copy = pickle.loads(pickle.dumps(path))
    assert type(copy) is at.WaypointPath and copy == path and hash(copy) == hash(path)
    np.testing.assert_array_equal(copy.evaluate(3.0), path.evaluate(3.0))
    assert eval(repr(path), vars(at)) == path
    assert repr(path).startswith("auvtrack.WaypointPath(") or repr(path).startswith("WaypointPath(")
    assert path != at.WaypointPath(LOOP, 0.5, closed=True)
    assert path != at.WaypointPath(LOOP, 0.4, closed=True, degree=7)
    assert (path.speed, path.closed, path.degree) == (0.5, True, 7)
    np.testing.assert_array_equal(path.waypoints, LOOP)
    assert isinstance(path, at.Path)


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: at.WaypointPath([(0, 0)], 0.2), "waypoints"),
        (lambda: at.WaypointPath([], 0.2), "waypoints"),
        (lambda: at.WaypointPath([(0, 0, 0), (1, 1, 1)], 0.2), "waypoints"),
        (lambda: at.WaypointPath([0, 1, 2], 0.2), "waypoints"),
        (lambda: at.WaypointPath("abc", 0.2), "waypoints"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], 0.2, closed=True), "waypoints"),
        (lambda: at.WaypointPath([(0, 0), (1, 0), (1, 0), (2, 2)], 0.2), "waypoints"),
        (lambda: at.WaypointPath([(0, 0), (math.nan, 0), (2, 2)], 0.2), "waypoints"),
        (lambda: at.WaypointPath([(0, 0), (math.inf, 0)], 0.2), "waypoints"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], 0.0), "speed"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], -1.0), "speed"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], math.nan), "speed"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], 0.2, degree=4), "degree"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], 0.2, degree=3), "degree"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], 0.2, degree=6), "degree"),
        (lambda: at.WaypointPath([(0, 0), (1, 0)], 0.2).closest_point(math.nan, 0), "x"),
        (lambda: at.CustomPath(paper_circle_fn).closest_point(0, 0), "closest_point"),
    ],
)
def test_bad_waypoint_path_arguments(make, name):
    with pytest.raises(ValueError, match=name):
        make()


# ----------------------------------------------------------------- closest points


CLOSEST_CASES = [  # (path, brute-force window (t0, t1), period [s] or None)
    (at.Circle(), (0, 2 * math.pi / 0.01), 2 * math.pi / 0.01),
    (at.Circle(radius=5.0, rate=-0.2, center=(1, 2), phase=0.7), (0, 2 * math.pi / 0.2),
     2 * math.pi / 0.2),
    (at.FigureEight(), (0, 2 * math.pi / 0.01), 2 * math.pi / 0.01),
    (at.FigureEight(amplitude=3.0, rate=-0.1, center=(-1, 4), phase=0.3),
     (0, 2 * math.pi / 0.1), 2 * math.pi / 0.1),
    (at.StraightLine(start=(1, 2), heading=0.4, speed=0.3), (-300, 300), None),
] + [(p, (0, p.duration), p.duration if p.closed else None) for p in WAYPOINT_PATHS[:4]]


def brute_force(path, q, t0, t1, n=6000):
    """Closest time by dense sampling of evaluate() and golden-section refinement."""
    ts = np.linspace(t0, t1, n + 1)
    pos = np.array([path.evaluate(t)[:, 0] for t in ts])
    k = int(np.argmin(np.sum((pos - q) ** 2, axis=1)))
    return golden_section_closest_time(path, q, ts[max(k - 1, 0)], ts[min(k + 1, n)], 120)


def arc_length(path, t, n=2000):
    """s(t) by composite Simpson on the speed (exact for the constant-speed paths)."""
    ts = np.linspace(0, t, n + 1)
    v = np.array([np.linalg.norm(path.evaluate(x)[:, 1]) for x in ts])
    w = np.ones(n + 1)
    w[1:-1:2], w[2:-1:2] = 4, 2
    return float(np.sum(w * v) * (t / n) / 3)


@pytest.mark.parametrize("path, window, period", CLOSEST_CASES, ids=lambda c: repr(c)[:40])
def test_closest_point_equals_brute_force(path, window, period):
    """Global closest points at random queries: distance equal to the brute force's to
    1e-9 m, the point to 1e-5 m (its golden-section time, flat minimum), consistent with
    evaluate() at the point's time (s = arc length, tangent angle, signed cross-track)."""
    rng = np.random.default_rng(4)
    span = (-20, 20) if period is None and window[0] < 0 else window
    pos = np.array([path.evaluate(t)[:, 0] for t in np.linspace(*span, 200)])
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    grow = 0.3 * (hi - lo) + 1
    length = arc_length(path, period) if period else None
    for q in rng.uniform(lo - grow, hi + grow, size=(6, 2)):
        s, ct, xp, yp, ang = path.closest_point(*q)
        tb = brute_force(path, q, *window)
        pb = path.evaluate(tb)[:, 0]
        dist = math.hypot(q[0] - xp, q[1] - yp)
        assert dist == pytest.approx(np.linalg.norm(pb - q), abs=1e-9)
        assert np.linalg.norm([xp - pb[0], yp - pb[1]]) < 1e-5
        at_an_end = isinstance(path, at.WaypointPath) and not path.closed and (
            s <= 0 or s >= path.length)
        if not at_an_end:  # at an open end the distance need not be normal to the path
            assert abs(ct) == pytest.approx(dist, rel=1e-12, abs=1e-12)
        assert ct == pytest.approx(-(q[0] - xp) * math.sin(ang) + (q[1] - yp) * math.cos(ang),
                                   abs=1e-12)
        if period:
            assert 0 <= s < length * (1 + 1e-12)


def test_closest_point_sign_and_branch():
    # clockwise circle: outside is to the left
    s, ct, xp, yp, ang = at.Circle().closest_point(0.0, 12.0)
    assert (s, xp, yp) == pytest.approx((0.0, 0.0, 10.0), abs=1e-12)
    assert ct == pytest.approx(2.0) and ang == pytest.approx(0.0, abs=1e-15)
    assert at.Circle(rate=-0.01).closest_point(0.0, 12.0)[1] == pytest.approx(-2.0)
    # line heading +y: +x is to the right
    assert at.StraightLine(heading=math.pi / 2).closest_point(1.0, 5.0)[:2] == pytest.approx(
        (5.0, -1.0))
    # figure eight: near the centre, the guess keeps its branch (theta = 0 or pi)
    f = at.FigureEight()
    half = arc_length(f, math.pi / 0.01)
    a = f.closest_point(0.1, 0.3, s_guess=0.5)
    b = f.closest_point(0.1, 0.3, s_guess=half + 0.5)
    assert a[1] == pytest.approx(0.2 / math.sqrt(2), abs=0.02)
    assert b[1] == pytest.approx(-0.4 / math.sqrt(2), abs=0.02)
    assert b[0] == pytest.approx(half, abs=1.0)
    # periodic paths with a guess: not wrapped, the branch of the guess
    c = at.Circle()
    L = 2 * math.pi * 10
    s1 = c.closest_point(10.0, 0.0, s_guess=L + 15.0)[0]
    assert s1 == pytest.approx(L + L / 4, rel=1e-12)
    assert c.closest_point(10.0, 0.0, s_guess=-40.0)[0] == pytest.approx(-L + L / 4, rel=1e-12)
    # lawnmower: between legs 1 (+x) and 2 (-x), a guess on either leg keeps that leg;
    # the point is left of both; the global result is the nearer of the two
    lm = at.WaypointPath(lawnmower(), 0.2)
    arcs = lm.waypoint_arc_lengths
    on1 = lm.closest_point(20.0, 3.0, s_guess=0.5 * (arcs[0] + arcs[1]))
    on2 = lm.closest_point(20.0, 3.0, s_guess=0.5 * (arcs[2] + arcs[3]))
    assert arcs[0] < on1[0] < arcs[1] and arcs[2] < on2[0] < arcs[3]
    assert on1[1] > 0 and on2[1] > 0
    assert abs(lm.closest_point(20.0, 3.0)[1]) == pytest.approx(min(on1[1], on2[1]), abs=1e-12)


def test_closest_point_tracks_a_moving_point_on_its_branch():
    """A query moving along a closed loop at an offset, each call guessed from the last
    result: s advances continuously past the end of the loop (no wrap), as a guidance
    law needs; cross-track equals the offset (left positive)."""
    path = at.WaypointPath(LOOP, 0.5, closed=True)
    offset = 0.3 / path.max_curvature
    s = 0.0
    for t in np.linspace(0, 1.5 * path.duration, 400):
        d = path.evaluate(t)
        n = np.array([-d[1, 1], d[0, 1]]) / path.speed
        q = d[:, 0] + offset * n
        s_new, ct, *_ = path.closest_point(*q, s_guess=s)
        assert s_new == pytest.approx(path.speed * t, abs=1e-8)
        assert ct == pytest.approx(offset, abs=1e-9)
        s = s_new


def test_waypoint_path_closed_loop_tracks_a_lawnmower(params, lookahead):
    """The look-ahead controller tracks a 6-leg lawnmower at 0.2 m/s from a 1 m offset:
    the reference generator accepts the spline (C^3 at constant speed) and, once the
    exponential transient has decayed (gains kp = 25, kd = 5: e^-2.5 per second for the
    slowest mode, ~100 s of start-up from rest included), the centre error through every
    turn is the solver's (rtol 1e-8 on positions of ~50 m: ~1e-6 m; measured 7e-8 m).
    A path that is not C^3, or a wrong derivative table, gives errors of cm or more."""
    path = at.WaypointPath(lawnmower(), 0.2)
    res = at.simulate(params, path, lookahead, path.duration, 0.5,
                      initial_error=(0.0, 1.0, 0.0))
    assert res.t[-1] == pytest.approx(path.duration)
    e = np.hypot(res.x_e, res.y_e)
    late = res.t > 150.0
    assert e[0] == pytest.approx(1.0)
    assert np.max(e[late]) < 1e-5, np.max(e[late])
