"""The ocean-current API: one battery over every current type (ConstantCurrent,
GaussMarkovCurrent, TabulatedCurrent, CustomCurrent with and without derivatives, a plain
callable), their bad inputs, and the current / known_current arguments of simulate(),
Stepper, ReferenceGenerator, Vehicle.simulate and Scenario."""

import io
import math
import pickle
import threading

import numpy as np
import pytest

import auvtrack as at

# ------------------------------------------------------------------ the currents under test

# A smooth time-varying current and its exact table (module level: picklable).
AX, WX, AY, WY = 0.06, 0.05, 0.04, 0.03


def smooth_velocity(t):
    return (AX * math.sin(WX * t), AY * math.cos(WY * t))


def smooth_table(t):
    return [
        [AX * math.sin(WX * t), AX * WX * math.cos(WX * t), -AX * WX**2 * math.sin(WX * t)],
        [AY * math.cos(WY * t), -AY * WY * math.sin(WY * t), -AY * WY**2 * math.cos(WY * t)],
    ]


TABLE_T = np.linspace(0.0, 400.0, 81)  # knots every 5 s


def gauss_markov(seed=7):
    return at.GaussMarkovCurrent(0.1, 0.5, 0.1, 0.01, 0.05, 0.05, speed_bounds=(0.0, 0.3),
                                 sample_interval=2.0, seed=seed)


def tabulated():
    vx, vy = np.array([smooth_velocity(t) for t in TABLE_T]).T
    return at.TabulatedCurrent(TABLE_T, vx, vy)


def wrapped_lambda(params, circle, lookahead):
    """A plain lambda passed as a current, as the closed loop wraps it."""
    st = at.Stepper(params, circle, lookahead,
                    current=lambda t: (AX * math.sin(WX * t), AY * math.cos(WY * t)))
    return st.current


FACTORIES = {
    "constant": lambda *_: at.ConstantCurrent(0.1, 0.5),
    "gauss_markov": lambda *_: gauss_markov(),
    "tabulated": lambda *_: tabulated(),
    "custom_velocity": lambda *_: at.CustomCurrent(smooth_velocity),
    "custom_derivatives": lambda *_: at.CustomCurrent(smooth_table, derivatives=True),
    "lambda": wrapped_lambda,
}

# Times away from the knots of the tabulated spline and of the Gauss-Markov samples.
TIMES = (1.3, 13.7, 51.1, 123.9, 301.3)


@pytest.fixture(params=sorted(FACTORIES))
def current(request, params, circle, lookahead):
    return FACTORIES[request.param](params, circle, lookahead)


def test_wrapped_lambda_is_a_custom_current(params, circle, lookahead):
    c = wrapped_lambda(params, circle, lookahead)
    assert isinstance(c, at.CustomCurrent) and isinstance(c, at.Current)
    assert not c.has_derivatives and c.step == 0.01


def test_velocity_and_derivatives_shapes_and_agreement(current):
    for t in TIMES:
        v = current.velocity(t)
        d = current.derivatives(t)
        assert isinstance(v, np.ndarray) and v.shape == (2,) and v.dtype == float
        assert isinstance(d, np.ndarray) and d.shape == (2, 3) and d.dtype == float
        assert np.array_equal(v, d[:, 0])
        assert np.all(np.isfinite(d))


def test_derivatives_match_finite_differences(current):
    # Central differences with h = 1e-3 s: truncation h^2/6 |V'''| < 1e-10 for these
    # currents (|V'''| <= 1e-3 m/s^4), round-off eps |V| / h ~ 1e-14; the Gauss-Markov
    # spline and the tabulated spline are C^2 with a bounded third derivative, and the
    # times are away from their knots.
    h = 1e-3
    for t in TIMES:
        d = current.derivatives(t)
        dp, dm = current.derivatives(t + h), current.derivatives(t - h)
        np.testing.assert_allclose(d[:, 1], (dp[:, 0] - dm[:, 0]) / (2 * h), rtol=0, atol=1e-8)
        np.testing.assert_allclose(d[:, 2], (dp[:, 1] - dm[:, 1]) / (2 * h), rtol=0, atol=1e-8)


def test_time_varying_currents_agree_with_the_exact_function():
    # The central differences of CustomCurrent (4th order, h = 0.01 s) against the exact
    # table: error ~ h^4 |V^(5)| / 30 < 1e-14 plus round-off ~ 30 eps |V| / (12 h^2) ~ 1e-12.
    fd = at.CustomCurrent(smooth_velocity)
    exact = at.CustomCurrent(smooth_table, derivatives=True)
    for t in TIMES:
        np.testing.assert_allclose(fd.derivatives(t), exact.derivatives(t), rtol=0, atol=1e-10)
    # The tabulated spline of the same function: interpolation error of a cubic spline
    # with knots every 5 s, (5^4 / 384) |V''''| ~ 1e-5 m/s at most away from the ends.
    tab = tabulated()
    for t in (51.1, 123.9, 301.3):
        np.testing.assert_allclose(tab.velocity(t), exact.velocity(t), rtol=0, atol=1e-5)


def test_constant_current_values():
    c = at.ConstantCurrent(0.2, math.pi / 3)
    assert c.speed == 0.2 and c.direction == math.pi / 3
    d = c.derivatives(17.0)
    np.testing.assert_array_equal(d[:, 1:], 0.0)
    assert d[0, 0] == 0.2 * math.cos(math.pi / 3) and d[1, 0] == 0.2 * math.sin(math.pi / 3)


def test_pickle_round_trip_gives_the_same_values(current):
    if isinstance(current, at.CustomCurrent) and current.fn.__name__ == "<lambda>":
        with pytest.raises((pickle.PicklingError, AttributeError, TypeError)):
            pickle.dumps(current)
        return
    copy = pickle.loads(pickle.dumps(current))
    assert type(copy) is type(current)
    for t in TIMES:
        assert np.array_equal(copy.derivatives(t), current.derivatives(t))
    if not isinstance(current, at.CustomCurrent):
        assert copy == current and hash(copy) == hash(current)


def test_repr(current):
    text = repr(current)
    assert text.startswith(type(current).__name__ + "(")


def test_reprs_of_the_built_in_currents():
    assert repr(at.ConstantCurrent(0.1, 0.5)) == "ConstantCurrent(speed=0.10000000000000001, " \
        "direction=0.5)"
    gm = gauss_markov(seed=2**64 - 1)
    assert eval(repr(gm), {"inf": math.inf, **vars(at)}) == gm
    gm = at.GaussMarkovCurrent(0.1, 0.5, 0.1, 0.01, 0.05, 0.05)
    assert gm.speed_bounds == (0.0, math.inf)
    assert eval(repr(gm), {"inf": math.inf, **vars(at)}) == gm
    assert repr(tabulated()).startswith("TabulatedCurrent(81 points")
    assert repr(at.CustomCurrent(smooth_velocity)) == f"CustomCurrent({smooth_velocity!r})"
    assert repr(at.CustomCurrent(smooth_table, derivatives=True)) == (
        f"CustomCurrent({smooth_table!r}, derivatives=True)")
    assert repr(at.CustomCurrent(smooth_velocity, step=0.5)) == (
        f"CustomCurrent({smooth_velocity!r}, step=0.5)")


def test_properties():
    gm = gauss_markov()
    assert (gm.mean_speed, gm.mean_direction, gm.mu_speed, gm.sigma_speed, gm.mu_direction,
            gm.sigma_direction, gm.speed_bounds, gm.sample_interval, gm.seed) == (
        0.1, 0.5, 0.1, 0.01, 0.05, 0.05, (0.0, 0.3), 2.0, 7)
    tab = tabulated()
    assert np.array_equal(tab.t, TABLE_T)
    assert np.array_equal(tab.V_cx, [smooth_velocity(t)[0] for t in TABLE_T])
    assert np.array_equal(tab.V_cy, [smooth_velocity(t)[1] for t in TABLE_T])
    c = at.CustomCurrent(smooth_table, derivatives=True)
    assert c.fn is smooth_table and c.has_derivatives


def test_value_equality():
    assert at.ConstantCurrent(0.1, 0.5) == at.ConstantCurrent(0.1, 0.5)
    assert at.ConstantCurrent(0.1, 0.5) != at.ConstantCurrent(0.1, 0.6)
    assert gauss_markov(3) == gauss_markov(3) and gauss_markov(3) != gauss_markov(4)
    assert tabulated() == tabulated()
    other = at.TabulatedCurrent(TABLE_T, np.zeros(81), np.zeros(81))
    assert tabulated() != other
    assert at.ConstantCurrent(0.0, 0.0) != other


# ------------------------------------------------------------------ Gauss-Markov samples


def test_gauss_markov_same_seed_same_current_other_seed_differs():
    a, b, c = gauss_markov(11), gauss_markov(11), gauss_markov(12)
    sa, sb, sc = a.samples(500), b.samples(500), c.samples(500)
    assert sa.shape == (500, 2)
    assert np.array_equal(sa, sb) and not np.array_equal(sa, sc)
    # The process starts at its mean.
    assert tuple(sa[0]) == (0.1, 0.5)
    assert np.all((sa[:, 0] >= 0.0) & (sa[:, 0] <= 0.3))
    for t in (0.0, 7.5, 333.3, 999.0):
        assert np.array_equal(a.derivatives(t), b.derivatives(t))
    assert not np.array_equal(a.derivatives(333.3), c.derivatives(333.3))
    # Asking in another order does not change the numbers (samples drawn on demand).
    d = gauss_markov(11)
    late = d.derivatives(999.0)
    assert np.array_equal(late, a.derivatives(999.0))
    assert np.array_equal(d.samples(500), sa)


def test_gauss_markov_seed_range():
    assert gauss_markov(2**64 - 1).seed == 2**64 - 1
    assert gauss_markov(np.uint64(5)) == gauss_markov(5)
    for bad in (-1, 2**64, 1.5, "1", None, True):
        with pytest.raises(ValueError, match=r"^seed:"):
            gauss_markov(bad)


# ------------------------------------------------------------------ bad inputs

GM_ARGS = dict(mean_speed=0.1, mean_direction=0.5, mu_speed=0.1, sigma_speed=0.01,
               mu_direction=0.05, sigma_direction=0.05)


@pytest.mark.parametrize("changes, name", [
    (dict(mean_speed=-0.1), "mean_speed"),
    (dict(mean_speed=math.nan), "mean_speed"),
    (dict(mean_direction=math.inf), "mean_direction"),
    (dict(mu_speed=0.0), "mu_speed"),
    (dict(mu_speed=-1.0), "mu_speed"),
    (dict(sigma_speed=-0.01), "sigma_speed"),
    (dict(sigma_speed=math.inf), "sigma_speed"),
    (dict(mu_direction=0.0), "mu_direction"),
    (dict(sigma_direction=-0.05), "sigma_direction"),
    (dict(sigma_direction=math.nan), "sigma_direction"),
    (dict(sample_interval=0.0), "sample_interval"),
    (dict(sample_interval=-1.0), "sample_interval"),
    (dict(sample_interval=math.inf), "sample_interval"),
    (dict(speed_bounds=(0.2, 0.3)), "speed_bounds"),  # excludes the mean
    (dict(speed_bounds=(0.0, 0.05)), "speed_bounds"),  # excludes the mean
    (dict(speed_bounds=(0.3, 0.2)), "speed_bounds"),
    (dict(speed_bounds=(-0.1, 1.0)), "speed_bounds"),
    (dict(speed_bounds=(math.nan, 1.0)), "speed_bounds"),
    (dict(speed_bounds=(0.0, math.nan)), "speed_bounds"),
    (dict(speed_bounds=(-math.inf, 1.0)), "speed_bounds"),
    (dict(speed_bounds=(0.0, 1.0, 2.0)), "speed_bounds"),
    (dict(speed_bounds="ab"), "speed_bounds"),
    (dict(speed_bounds=None), "speed_bounds"),
])
def test_gauss_markov_bad_inputs(changes, name):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        at.GaussMarkovCurrent(**{**GM_ARGS, **changes})


@pytest.mark.parametrize("args, name", [
    ((-0.1, 0.0), "speed"),
    ((math.nan, 0.0), "speed"),
    ((math.inf, 0.0), "speed"),
    ((0.1, math.inf), "direction"),
    ((0.1, math.nan), "direction"),
])
def test_constant_bad_inputs(args, name):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        at.ConstantCurrent(*args)


T4 = [0.0, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("t, vx, vy, name", [
    ([0.0, 1.0, 2.0], [0.0] * 3, [0.0] * 3, "t"),
    ([0.0, 1.0, 1.0, 2.0], [0.0] * 4, [0.0] * 4, "t"),
    ([0.0, 2.0, 1.0, 3.0], [0.0] * 4, [0.0] * 4, "t"),
    ([0.0, 1.0, math.nan, 3.0], [0.0] * 4, [0.0] * 4, "t"),
    ([0.0, 1.0, 2.0, math.inf], [0.0] * 4, [0.0] * 4, "t"),
    (T4, [0.0] * 3, [0.0] * 4, "V_cx"),
    (T4, [0.0] * 4, [0.0] * 5, "V_cy"),
    (T4, [0.0, math.nan, 0.0, 0.0], [0.0] * 4, "V_cx"),
    (T4, [0.0] * 4, [0.0, 0.0, math.inf, 0.0], "V_cy"),
    (None, [0.0] * 4, [0.0] * 4, "t"),
    ("abcd", [0.0] * 4, [0.0] * 4, "t"),
    (np.zeros((2, 4)), [0.0] * 4, [0.0] * 4, "t"),
    (T4, [0j] * 4, [0.0] * 4, "V_cx"),
    (T4, [0.0] * 4, None, "V_cy"),
    (T4, [0.0] * 4, 1.0, "V_cy"),
])
def test_tabulated_bad_inputs(t, vx, vy, name):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        at.TabulatedCurrent(t, vx, vy)


def test_tabulated_outside_its_time_range():
    tab = tabulated()
    tab.velocity(0.0), tab.velocity(400.0)
    for t in (-1e-9, 400.001):
        with pytest.raises(ValueError, match=r"^t:.*outside the table's time range"):
            tab.derivatives(t)


def test_gauss_markov_max_time_is_the_last_accepted_time():
    """max_time = (10**7 - 3) sample_interval: refused (ValueError naming t) just beyond."""
    fine = at.GaussMarkovCurrent(**GM_ARGS, sample_interval=1e-5)
    assert fine.max_time == (10**7 - 3) * 1e-5
    with pytest.raises(ValueError, match=r"^t:.*beyond the last time"):
        fine.velocity(math.nextafter(fine.max_time, math.inf))
    assert gauss_markov().max_time == (10**7 - 3) * 2.0


def test_non_finite_time():
    for c in (at.ConstantCurrent(0.1, 0.0), gauss_markov(), tabulated()):
        with pytest.raises(ValueError, match=r"^t:"):
            c.velocity(math.nan)


def test_custom_current_bad_inputs():
    with pytest.raises(ValueError, match="CustomCurrent fn"):
        at.CustomCurrent(3.0)
    for step in (0.0, -0.01, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"^step:"):
            at.CustomCurrent(smooth_velocity, step=step)
        # Not used with derivatives=True, but kept (step property, pickle): refused too.
        with pytest.raises(ValueError, match=r"^step:"):
            at.CustomCurrent(smooth_velocity, derivatives=True, step=step)
    with pytest.raises(ValueError, match="CustomCurrent fn"):
        at.CustomCurrent(lambda t: (1.0, 2.0, 3.0)).velocity(0.0)
    with pytest.raises(ValueError, match="CustomCurrent fn"):
        at.CustomCurrent(lambda t: "ab").velocity(0.0)
    with pytest.raises(ValueError, match="CustomCurrent fn"):
        at.CustomCurrent(lambda t: (1.0, 2.0), derivatives=True).velocity(0.0)
    with pytest.raises(ValueError, match="CustomCurrent"):
        at.CustomCurrent(lambda t: (math.nan, 0.0)).velocity(0.0)
    with pytest.raises(ValueError, match="CustomCurrent"):
        at.CustomCurrent(lambda t: [[0, 0, math.inf], [0, 0, 0]], derivatives=True).derivatives(1)


class Boom(Exception):
    pass


def exploding(t):
    if t > 5.0:
        raise Boom(f"no current at t = {t}")
    return (0.0, 0.0)


def test_exceptions_of_the_callable_propagate_unchanged(params, circle, lookahead):
    with pytest.raises(Boom):
        at.CustomCurrent(exploding).velocity(10.0)
    with pytest.raises(Boom):
        at.simulate(params, circle, lookahead, 10.0, 0.5, current=exploding)
    with pytest.raises(Boom):
        at.simulate(params, circle, lookahead, 10.0, 0.5, known_current=exploding)
    st = at.Stepper(params, circle, lookahead, current=exploding)
    with pytest.raises(Boom):
        st.advance_to(10.0)


# ------------------------------------------------------------------ closed loop

T_END, DT = 40.0, 0.5
START = dict(initial_error=(0.5, 1.0, 1.0))


def run(params, circle, lookahead, **kwargs):
    return at.simulate(params, circle, lookahead, T_END, DT, **START, **kwargs)


def assert_identical(a, b):
    for name in at.SIGNALS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for name in at.REFERENCE_SIGNALS:
        assert np.array_equal(getattr(a.reference, name), getattr(b.reference, name)), name


def test_no_current_signals(params, circle, lookahead):
    res = run(params, circle, lookahead)
    assert_identical(res, run(params, circle, lookahead, current=None, known_current=None))
    assert np.array_equal(res.u_r, res.u) and np.array_equal(res.v_r, res.v)
    assert not np.any(res.V_cx) and not np.any(res.V_cy)
    for name in ("V_cx", "V_cy", "V_cx_dot", "V_cy_dot"):
        assert not np.any(getattr(res.reference, name))


def test_zero_current_known_exactly_is_bit_for_bit_still_water(params, circle, lookahead):
    still = run(params, circle, lookahead)
    zero = at.ConstantCurrent(0.0, 0.0)
    assert_identical(still, run(params, circle, lookahead, current=zero))
    assert_identical(still, run(params, circle, lookahead, current=zero, known_current="exact"))


def test_result_columns_include_the_current_signals(params, circle, lookahead):
    c = at.ConstantCurrent(0.05, 1.0)
    res = run(params, circle, lookahead, current=c, known_current="exact")
    # The plant's current is reported; the relative velocities differ from the ground ones
    # by the body components of the current.
    np.testing.assert_array_equal(res.V_cx, 0.05 * math.cos(1.0))
    np.testing.assert_array_equal(res.V_cy, 0.05 * math.sin(1.0))
    u_c = np.cos(res.psi) * res.V_cx + np.sin(res.psi) * res.V_cy
    v_c = -np.sin(res.psi) * res.V_cx + np.cos(res.psi) * res.V_cy
    np.testing.assert_allclose(res.u_r, res.u - u_c, rtol=0, atol=1e-14)
    np.testing.assert_allclose(res.v_r, res.v - v_c, rtol=0, atol=1e-14)
    # The known current is carried by the reference.
    np.testing.assert_array_equal(res.reference.V_cx, 0.05 * math.cos(1.0))
    np.testing.assert_array_equal(res.reference.V_cy_dot, 0.0)
    buf = io.StringIO()
    res.to_csv(buf)
    header = buf.getvalue().splitlines()[0].split(",")
    for name in ("u_r", "v_r", "V_cx", "V_cy", "V_cx_R", "V_cy_R", "V_cx_dot_R", "V_cy_dot_R"):
        assert name in header, name
    pd = pytest.importorskip("pandas")
    frame = res.to_dataframe()
    assert isinstance(frame, pd.DataFrame)
    for name in ("u_r", "v_r", "V_cx", "V_cy"):
        np.testing.assert_array_equal(frame[name].to_numpy(), getattr(res, name))


def test_known_current_validation(params, circle, lookahead):
    c = at.ConstantCurrent(0.05, 1.0)
    for bad in ("exakt", "", "none", 3.0, (0.1, 0.2)):
        with pytest.raises(ValueError, match=r"^known_current:"):
            run(params, circle, lookahead, current=c, known_current=bad)
        with pytest.raises(ValueError, match=r"^known_current:"):
            at.Stepper(params, circle, lookahead, current=c, known_current=bad)
    for bad in ("exact", "abc", 3.0, (0.1, 0.2), at.Circle):
        with pytest.raises(ValueError, match=r"^current:"):
            run(params, circle, lookahead, current=bad)
        with pytest.raises(ValueError, match=r"^current:"):
            at.ReferenceGenerator(params, circle, current=bad)
        with pytest.raises(ValueError, match=r"^current:"):
            at.Vehicle(params).simulate(np.zeros(6), [0.0, 1.0], 0.0, 0.0, current=bad)
    # "exact" without a plant current is no current.
    st = at.Stepper(params, circle, lookahead, known_current="exact")
    assert st.current is None and st.known_current is None
    st = at.Stepper(params, circle, lookahead, current=c, known_current="exact")
    assert st.current is c and st.known_current is c
    assert "current=ConstantCurrent(" in repr(st) and "known_current=ConstantCurrent(" in repr(st)


def test_known_current_exact_is_the_plant_current(params, circle, lookahead):
    gm = gauss_markov()
    exact = run(params, circle, lookahead, current=gm, known_current="exact")
    assert_identical(exact, run(params, circle, lookahead, current=gm, known_current=gm))
    np.testing.assert_array_equal(exact.reference.V_cx, exact.V_cx)
    np.testing.assert_array_equal(exact.reference.V_cy, exact.V_cy)


def test_a_callable_current_equals_the_built_in_equivalent(params, circle, lookahead):
    # The same current through the central differences of CustomCurrent (error < 1e-10 in
    # V', V'') and through the exact model: the closed loops agree to the solver
    # tolerance (rtol 1e-8, atol 1e-10) amplified over 40 s, far below 1e-6.
    c = at.ConstantCurrent(0.05, 1.0)
    vc = tuple(c.velocity(0.0))
    for known in (None, "exact"):
        ref = run(params, circle, lookahead, current=c, known_current=known)
        res = run(params, circle, lookahead, current=lambda t: vc, known_current=known)
        for name in ("x", "y", "psi", "u", "v", "r", "u_r", "v_r", "V_cx", "V_cy"):
            np.testing.assert_allclose(getattr(res, name), getattr(ref, name), rtol=0, atol=1e-6)
        np.testing.assert_allclose(res.F_u, ref.F_u, rtol=1e-6, atol=1e-4)
    exact = at.CustomCurrent(smooth_table, derivatives=True)
    ref = run(params, circle, lookahead, current=exact, known_current="exact")
    res = run(params, circle, lookahead, current=smooth_velocity, known_current="exact")
    wrapped = run(params, circle, lookahead, current=at.CustomCurrent(smooth_velocity),
                  known_current="exact")
    assert_identical(res, wrapped)
    for name in ("x", "y", "psi", "u", "v", "r", "x_e", "y_e", "V_cx", "V_cy"):
        np.testing.assert_allclose(getattr(res, name), getattr(ref, name), rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.reference.V_cx_dot, ref.reference.V_cx_dot, rtol=0,
                               atol=1e-9)


def test_gauss_markov_same_seed_same_run(params, circle, lookahead):
    a = run(params, circle, lookahead, current=gauss_markov(5), known_current="exact")
    b = run(params, circle, lookahead, current=gauss_markov(5), known_current="exact")
    c = run(params, circle, lookahead, current=gauss_markov(6), known_current="exact")
    assert_identical(a, b)
    assert not np.array_equal(a.V_cx, c.V_cx) and not np.array_equal(a.x, c.x)


def test_threads_sharing_one_gauss_markov_current(params, circle, lookahead):
    serial = run(params, circle, lookahead, current=gauss_markov(9), known_current="exact")
    shared = gauss_markov(9)  # fresh: the threads fill its sample cache concurrently
    results = [None, None]

    def work(i):
        results[i] = run(params, circle, lookahead, current=shared, known_current="exact")

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for r in results:
        assert_identical(r, serial)


def test_stepper_equals_simulate(params, circle, lookahead):
    gm = gauss_markov()
    res = run(params, circle, lookahead, current=gm, known_current="exact")
    st = at.Stepper(params, circle, lookahead, **START, current=gm, known_current="exact",
                    stop_time=T_END)
    for i, t in enumerate(res.t):
        st.advance_to(t)
        assert np.array_equal(st.state, res.state[i])
    assert st.current is gm and st.known_current is gm


def test_stepper_up_to_the_end_of_a_tabulated_current(params, circle, lookahead):
    """A Stepper's solver steps ahead of advance_to()'s target, so without a stop time it
    asks a tabulated current beyond its last time (ValueError naming t); with
    stop_time=t[-1] it reaches the end, as simulate() does."""
    t = np.linspace(0.0, 20.0, 11)
    tab = at.TabulatedCurrent(t, 0.03 * np.cos(t / 7.0), 0.02 * np.sin(t / 5.0))
    ahead = at.Stepper(params, circle, lookahead, current=tab, known_current="exact")
    with pytest.raises(ValueError, match=r"^t:.*outside the table's time range"):
        ahead.advance_to(20.0)
    bounded = at.Stepper(params, circle, lookahead, current=tab, known_current="exact",
                         stop_time=20.0)
    res = at.simulate(params, circle, lookahead, t_end=20.0, dt=0.5, current=tab,
                      known_current="exact")
    for t_k in res.t:
        bounded.advance_to(t_k)
    assert bounded.time == 20.0 and np.array_equal(bounded.state, res.state[-1])


def test_a_current_callback_must_not_use_its_stepper(params, circle, lookahead):
    box = {}

    def current(t):
        if "stepper" in box:
            box["time"] = box["stepper"].time  # re-entrant: refused, not a deadlock
        return (0.01, 0.0)

    box["stepper"] = at.Stepper(params, circle, lookahead, current=current)
    with pytest.raises(RuntimeError, match=r"callback \(path, disturbance, current\)"):
        box["stepper"].advance_to(1.0)


def test_reference_generator_current(params, circle):
    c = at.ConstantCurrent(0.05, 1.0)
    gen = at.ReferenceGenerator(params, circle, current=c)
    assert gen.current is c
    assert at.ReferenceGenerator(params, circle).current is None
    pt = gen.at(3.0)
    assert (pt.V_cx, pt.V_cy, pt.V_cx_dot, pt.V_cy_dot) == (
        c.velocity(0)[0], c.velocity(0)[1], 0.0, 0.0)
    assert repr(gen).endswith(", current=" + repr(c) + ")")
    copy = pickle.loads(pickle.dumps(gen))
    assert copy.current == c and copy.at(3.0) == pt
    # The reference runs on the path velocity over the water w = p_R' - V_c.
    v_p = math.hypot(pt.x_dot - pt.V_cx, pt.y_dot - pt.V_cy)
    assert pt.v_P == pytest.approx(v_p, rel=1e-12)
    # A zero current gives the still-water reference exactly.
    still = at.ReferenceGenerator(params, circle).sample(50.0, 0.5)
    zero = at.ReferenceGenerator(params, circle, current=at.ConstantCurrent(0, 0)).sample(50, 0.5)
    for name in at.REFERENCE_SIGNALS:
        assert np.array_equal(getattr(still, name), getattr(zero, name)), name


def test_vehicle_simulate_current(params):
    v = at.Vehicle(params)
    t = np.linspace(0.0, 20.0, 41)
    s0 = (0.0, 0.0, 0.3, 0.0, 0.0, 0.0)
    still = v.simulate(s0, t, 0.0, 0.0)
    assert np.array_equal(still.state, v.simulate(s0, t, 0.0, 0.0, current=None).state)
    # Unforced, at rest over ground in a constant current: the drag accelerates the
    # vehicle toward the water's velocity; the position moves with the current.
    c = at.ConstantCurrent(0.1, 1.2)
    drift = v.simulate(s0, t, 0.0, 0.0, current=c)
    assert np.array_equal(drift.state[0], s0)
    moved = drift.state[-1, :2]
    direction = math.atan2(moved[1], moved[0])
    assert np.hypot(*moved) > 0.1 and direction == pytest.approx(1.2, abs=0.3)
    lam = v.simulate(s0, t, 0.0, 0.0, current=lambda tt: tuple(c.velocity(tt)))
    np.testing.assert_allclose(lam.state, drift.state, rtol=0, atol=1e-8)


# ------------------------------------------------------------------ Scenario


def test_scenario_fields(params, circle, lookahead):
    gm = gauss_markov()
    s = at.Scenario(params, circle, lookahead, T_END, DT, **START, current=gm,
                    known_current="exact")
    assert s.current is gm and s.known_current == "exact"
    assert "current=GaussMarkovCurrent(" in repr(s) and "known_current='exact'" in repr(s)
    assert_identical(s.run(), run(params, circle, lookahead, current=gm, known_current="exact"))
    st = s.stepper()
    assert st.current is gm and st.known_current is gm
    copy = pickle.loads(pickle.dumps(s))
    assert copy == s
    assert_identical(copy.run(), s.run())
    other = s.replace(known_current=None)
    assert other.known_current is None and other != s
    assert s.replace(current=at.ConstantCurrent(0.05, 0.0)).current == at.ConstantCurrent(0.05, 0)
    with pytest.raises(ValueError, match=r"^known_current:"):
        s.replace(known_current="exakt")
    with pytest.raises(ValueError, match=r"^current:"):
        s.replace(current="strong")
    assert at.Scenario.paper().current is None and at.Scenario.paper().known_current is None
