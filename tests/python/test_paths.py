"""Paths (docs/theory.md#paths): formulas, derivative tables, value semantics, CustomPath."""

import math
import pickle

import numpy as np
import pytest

import auvtrack as at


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
