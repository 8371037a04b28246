"""ReferenceGenerator (docs/theory.md#reference-generator) through Python.

Tolerances: the checked values of the paper circle (tests/data/checked_values.toml,
[paper_circle]) are given to 12 digits and, on the steady circle, are exact solutions
(the quasi-steady root is the steady state), so they hold to 1e-9 relative at any time.
Integrated signals carry CVODE's error, controlled by rtol = 1e-8, atol = 1e-10
(defaults).
"""

import math
import pickle
import re

import numpy as np
import pytest

import auvtrack as at

from helpers import CHECKED, PAPER_CIRCLE, PAPER_CIRCLE_ATTRIBUTES

C = PAPER_CIRCLE
AGREE = CHECKED["formulations"]
U_R0 = AGREE["u_R0_transient"]  # m/s, the paper's start u_R(0)

FORMULATIONS = ["sideslip", "paper"]


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_checked_values(params, circle, formulation):
    """At t0 the values are algebra (the quasi-steady root): 1e-9 relative."""
    pt = at.ReferenceGenerator(params, circle, formulation=formulation).at(0.0)
    for name, attribute in PAPER_CIRCLE_ATTRIBUTES.items():
        assert getattr(pt, attribute) == pytest.approx(C[name], rel=C["rel_tol"]), name


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_checked_values_hold_on_the_steady_circle(params, circle, formulation):
    """Later they hold to the solver tolerance: the integrated state (gamma, or u_R) stays
    within atol = 1e-10 of the equilibrium (gamma: 5e-9 relative; u_R: 1e-9); the paper
    formulation's gamma = atan2(s, u_R) turns its u_R error into |du| / v_R (x 47)."""
    t = 300.0
    pt = at.ReferenceGenerator(params, circle, formulation=formulation).at(t)
    assert pt.t == t
    assert pt.beta == pytest.approx(-0.01 * t, rel=1e-12)  # continuous, beta' = omega
    assert pt.u == pytest.approx(C["u_R"], rel=C["rel_tol"])
    assert pt.v_P == pytest.approx(C["v_P"], rel=1e-12)
    assert pt.omega == pytest.approx(C["omega"], rel=1e-12)
    rel = 1e-8 if formulation == "sideslip" else 47 * 1e-9 / C["u_R"] * 100
    assert pt.gamma == pytest.approx(C["gamma"], rel=rel)
    assert pt.psi - pt.beta == pytest.approx(C["psi_R0"], rel=rel)
    assert pt.F_u == pytest.approx(C["F_uR"], rel=C["rel_tol"])


def test_checked_values_at_t0_exactly(params, circle):
    pt = at.ReferenceGenerator(params, circle).at(0.0)
    assert pt.psi == pytest.approx(C["psi_R0"], rel=C["rel_tol"])
    assert (pt.x, pt.y) == (0.0, 10.0)
    assert pt.x_dot == pytest.approx(0.1) and pt.y_ddot == pytest.approx(-0.001)
    assert pt.gamma_dot == pytest.approx(0.0, abs=1e-15)


def test_reference_point_object(params, circle):
    pt = at.ReferenceGenerator(params, circle).at(1.0)
    d = pt.to_dict()
    assert tuple(d) == at.REFERENCE_SIGNALS
    assert all(d[name] == getattr(pt, name) for name in at.REFERENCE_SIGNALS)
    assert pickle.loads(pickle.dumps(pt)) == pt
    assert repr(pt).startswith("ReferencePoint(t=1, x=")
    built = at.ReferencePoint(**d)
    assert built == pt
    assert at.ReferencePoint().F_u == 0.0
    with pytest.raises(ValueError, match="F_x"):
        at.ReferencePoint(F_x=1.0)
    with pytest.raises(AttributeError):
        pt.u = 1.0


def test_open_loop_forces_are_inverse_dynamics_of_the_reference(params):
    """F_uR, F_rR (eq. 20-21) = the model's inverse dynamics at (u_R, v_R, r_R, u_R', r_R')."""
    veh = at.Vehicle(params)
    ref = at.ReferenceGenerator(params, at.FigureEight(phase=0.3))
    for t in (0.0, 50.0, 250.0):
        pt = ref.at(t)
        F_u, F_r = veh.inverse_dynamics(pt.u, pt.v, pt.r, pt.u_dot, pt.r_dot)
        assert pt.F_u == pytest.approx(F_u, rel=1e-12)
        assert pt.F_r == pytest.approx(F_r, rel=1e-12)
        # the kinematic identities of the side-slip parametrization
        assert pt.u == pytest.approx(pt.v_P * math.cos(pt.gamma), rel=1e-12)
        assert pt.v == pytest.approx(pt.v_P * math.sin(pt.gamma), rel=1e-10, abs=1e-15)
        assert pt.psi == pytest.approx(pt.beta - pt.gamma, rel=1e-12)
        assert pt.r == pytest.approx(pt.omega - pt.gamma_dot, rel=1e-12)
        # the sway equation holds along the reference: m22 v_R' = -m11 u_R r_R - Yv v_R - ...
        sway = (-params.m11 * pt.u * pt.r - params.Yv * pt.v - params.Yvv * pt.v * abs(pt.v))
        assert params.m22 * pt.v_dot == pytest.approx(sway, rel=1e-9, abs=1e-15)


def test_at_any_order(params):
    """at(t) in any order: an earlier t restarts from t0; the same query gives the same
    answer to the solver tolerance. gamma is held within ~atol = 1e-10 by the stable
    side-slip dynamics; beta (and psi) accumulate ~rtol |beta| = 3e-8 rad, as the restart
    takes other steps."""
    ref = at.ReferenceGenerator(params, at.FigureEight(phase=0.3))
    late = ref.at(200.0)
    early = ref.at(20.0)
    again = ref.at(200.0)
    assert again.gamma == pytest.approx(late.gamma, rel=0, abs=1e-9)
    assert again.psi == pytest.approx(late.psi, rel=1e-7)
    fresh = at.ReferenceGenerator(params, at.FigureEight(phase=0.3)).at(20.0)
    assert early.gamma == pytest.approx(fresh.gamma, rel=0, abs=1e-9)
    assert early.psi == pytest.approx(fresh.psi, rel=1e-7)


def test_sample_grid_and_fields(params, circle):
    gen = at.ReferenceGenerator(params, circle)
    s = gen.sample(10.05, 0.1)
    assert isinstance(s, at.ReferenceTrajectory)
    assert len(s) == 102 and s.t[0] == 0.0 and s.t[-1] == 10.05  # t_end itself last
    np.testing.assert_allclose(np.diff(s.t[:-1]), 0.1, rtol=1e-9)
    for name in at.REFERENCE_SIGNALS:
        a = getattr(s, name)
        assert isinstance(a, np.ndarray) and a.shape == (102,), name
    assert tuple(s.as_dict()) == at.REFERENCE_SIGNALS
    pt = gen.at(5.0)
    assert s.psi[50] == pytest.approx(pt.psi, rel=1e-8)
    assert s.F_r[50] == pytest.approx(pt.F_r, rel=1e-8)


def test_generator_properties_repr_pickle(params):
    path = at.FigureEight(phase=0.3)
    gen = at.ReferenceGenerator(params, path, formulation="paper", u_R0=0.05, t0=2.0,
                                rtol=1e-9, atol=1e-11, method="bdf")
    assert gen.params == params and gen.path is path and gen.formulation == "paper"
    assert (gen.t0, gen.gamma0, gen.u_R0) == (2.0, None, 0.05)
    assert (gen.rtol, gen.atol, gen.method) == (1e-9, 1e-11, "bdf")
    text = repr(gen)
    assert "formulation='paper'" in text and "u_R0=0.05" in text and "FigureEight" in text
    copy = pickle.loads(pickle.dumps(gen))
    assert copy.at(30.0) == gen.at(30.0)


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_given_start(params, circle, formulation):
    g = at.ReferenceGenerator(params, circle, formulation=formulation, gamma0=0.3).at(0.0)
    assert g.gamma == pytest.approx(0.3, rel=1e-12)
    u = at.ReferenceGenerator(params, circle, formulation=formulation, u_R0=1e-3).at(0.0)
    assert u.u == pytest.approx(1e-3, rel=1e-12)
    assert u.v > 0  # sigma(t0) = +1 on the clockwise circle


def test_t0(params, circle):
    gen = at.ReferenceGenerator(params, circle, t0=100.0)
    pt = gen.at(100.0)
    assert pt.x == pytest.approx(10 * math.sin(1.0))
    assert pt.beta == pytest.approx(math.atan2(-math.sin(1.0), math.cos(1.0)))
    with pytest.raises(ValueError, match="t"):
        gen.at(99.0)
    assert len(gen.sample(110.0, 1.0)) == 11


def test_u_R0_transient_converges_to_steady_state(params, circle):
    """The paper's u_R(0) = 1e-3 start settles on the steady circle values (the side-slip
    mode decays at about Yv / (m22 - m11) = 2 /s). Tolerances: u_R to 1e-9; F_rR depends
    on gamma through m33 gamma'' (about 220 N m per rad); gamma's error is ~1e-10 rad in
    the sideslip formulation and |du_R| / v_R ~ 5e-9 rad in the paper one: 1e-5 relative."""
    for formulation in FORMULATIONS:
        s = at.ReferenceGenerator(params, circle, formulation=formulation, u_R0=U_R0).sample(
            100.0, 0.1)
        assert s.u[0] == pytest.approx(U_R0)
        assert s.u[-1] == pytest.approx(C["u_R"], rel=C["rel_tol"])
        assert s.F_r[-1] == pytest.approx(C["F_rR"], rel=1e-5)
        assert s.F_u[-1] == pytest.approx(C["F_uR"], rel=C["rel_tol"])


def test_formulations_agree_on_the_circle_transient(params, circle):
    """The two formulations (docs/theory.md#reference-generator) agree to 1e-8 on the circle
    through the u_R(0) = 1e-3 transient. That is a property of the equations (runs at rtol
    1e-13 agree to 1e-13 in u_R, 1e-10 in the angles); each run only approximates them to
    its own global error, so it is tested at tolerances where that error is well below 1e-8.
    At the default rtol = 1e-8 it is not: the paper formulation's u_R equation divides by
    u_R, and from u_R = 1e-3 its u_R carries a global error of ~1.5e-8 m/s (15 rtol * max
    u_R).

    - u_R and u_R' (integrated or algebraic in both): at rtol = 1e-10 each run's error is
      ~1e-10 (measured difference 7e-11), 100 times below 1e-8.
    - the angles, v_R, v_R' and r_R: the paper formulation gets gamma = atan2(s, u_R),
      s = sqrt(v_P^2 - u_R^2), so |d gamma / d u_R| = 1 / |v_R| (about 470 on this circle,
      v_R = 2.1e-3 m/s) amplifies its u_R error, and r_R = omega - gamma' by a further
      ~2 /s (the side-slip mode): at rtol = 1e-10 they differ by up to 7e-8. At
      rtol = 1e-12 the u_R error is ~1e-12, the amplified ones ~5e-10: 20 times below
      1e-8."""
    tol = dict(rtol=1e-10, atol=1e-12)
    a = at.ReferenceGenerator(params, circle, u_R0=U_R0, **tol).sample(300.0, 0.1)
    b = at.ReferenceGenerator(params, circle, formulation="paper", u_R0=U_R0, **tol).sample(
        300.0, 0.1)
    for name in ("u", "u_dot"):
        diff = np.max(np.abs(getattr(a, name) - getattr(b, name)))
        assert diff < AGREE["circle_rel_tol"], name
    tight = dict(rtol=1e-12, atol=1e-14)
    a = at.ReferenceGenerator(params, circle, u_R0=U_R0, **tight).sample(300.0, 0.1)
    b = at.ReferenceGenerator(params, circle, formulation="paper", u_R0=U_R0, **tight).sample(
        300.0, 0.1)
    for name in ("u", "v", "r", "psi", "gamma", "u_dot", "v_dot"):
        diff = np.max(np.abs(getattr(a, name) - getattr(b, name)))
        assert diff < AGREE["circle_rel_tol"], name


def _sign_change_mask(s, after=AGREE["figure_eight_window"]):
    """True outside [t_c, t_c + after] for every curvature sign change t_c."""
    changes = s.t[np.nonzero(np.diff(np.sign(s.omega)))[0]]
    assert len(changes) >= 2
    mask = np.ones(len(s.t), dtype=bool)
    for tc in changes:
        mask &= ~((s.t >= tc) & (s.t <= tc + after))
    return mask


def test_formulations_agree_on_the_figure_eight(params):
    """docs/theory.md#reference-generator: on a figure-eight started away from a sign change
    (phase 0.3) the formulations agree to 1e-6 outside a 10 s window after each curvature
    sign change, and differ inside it (the paper formulation switches sigma when omega
    changes sign, the physical v_R lags by about (m22 - m11)/Yv = 0.5 s).

    Tolerances. Near a sign change the paper formulation's u_R comes within
    s^2 / (2 v_P) ~ 1.8e-9 m/s (6e-9 relative; the minimum of |v_R| = s is 3.2e-5 m/s) of
    its spurious invariant u_R = v_P, and the solver may land on it (then
    InfeasibleReferenceError, see test_paper_formulation_never_silently_on_the_spurious_
    branch). Whether it does depends on the exact step sequence, not only on rtol: at
    rtol 1e-10 it did on 5 of 26 grids (Adams and BDF), at 1e-11 on 3 of 68, and on this
    grid at rtol 1e-11 with atol 1e-13 (not with atol one rounding unit smaller); at
    rtol 1e-12 on none of 300 grids and atols. So the comparison runs at rtol 1e-12.
    u_R then agrees to 1e-6 (measured 2e-12); gamma of the paper formulation is its u_R
    error times 1 / |v_R| (checked to be that amplification), and every angle and
    velocity agrees to 1e-6 (measured 5e-8, r_R)."""
    path = at.FigureEight(phase=0.3)
    tight = dict(rtol=1e-12, atol=1e-14)
    a = at.ReferenceGenerator(params, path, **tight).sample(1300.0, 0.1)
    b = at.ReferenceGenerator(params, path, formulation="paper", **tight).sample(1300.0, 0.1)
    out = _sign_change_mask(a)
    du, dg = np.abs(a.u - b.u)[out], np.abs(a.gamma - b.gamma)[out]
    assert np.all(dg <= 1.1 * du / np.abs(a.v[out]) + 1e-10)
    for name in ("u", "v", "r", "psi", "gamma"):
        diff = np.max(np.abs(getattr(a, name) - getattr(b, name))[out])
        assert diff < AGREE["figure_eight_rel_tol"], name
    # inside the windows the paper formulation's sign switch shows
    assert np.max(np.abs(a.gamma - b.gamma)[~out]) > 1e-4


def _sign_change_windows(s, before=2.0, after=AGREE["figure_eight_window"]):
    """[(t_c - before, t_c + after)] for every curvature sign change t_c of a sample."""
    changes = s.t[np.nonzero(np.diff(np.sign(s.omega)))[0]]
    assert len(changes) >= 2
    return [(tc - before, tc + after) for tc in changes]


def _check_paper_against_sideslip(a, b, what):
    """b (paper formulation) returned: never silently on the spurious branch, and
    re-converged to a (sideslip) outside the windows (u_R to 1e-6; gamma within the
    1 / |v_R| amplification of the u_R difference plus the sideslip run's own error,
    10 local tolerances rtol |gamma| + atol at the defaults)."""
    assert not np.any((b.v == 0.0) & (b.omega != 0.0)), what
    out = _sign_change_mask(a)
    du, dg = np.abs(a.u - b.u)[out], np.abs(a.gamma - b.gamma)[out]
    assert np.max(du) < AGREE["figure_eight_rel_tol"], what
    floor = 10 * (1e-8 * float(np.max(np.abs(a.gamma))) + 1e-10)
    assert np.all(dg <= 1.1 * du / np.abs(a.v[out]) + floor), what


def test_paper_formulation_never_silently_on_the_spurious_branch(params, lookahead):
    """docs/theory.md#reference-generator: u_R = v_P (s = 0) is a spurious invariant of the
    paper formulation. On FigureEight(phase=0.3) its u_R comes within 6e-9 relative of v_P
    near each curvature sign change, below the default rtol 1e-8, so the solver may land on
    it, and would then stay there with v_R = 0 while the path turns. At the default
    tolerances every run either raises InfeasibleReferenceError naming the spurious branch,
    at a time near a sign change (from 2 s before, where the gap is already a few rtol, to
    10 s after), or re-converges with no sample on the branch. The generator samples several
    grids with both methods (the grid changes CVODE's first step, hence every step); the
    closed loop integrates the reference with the vehicle (smaller steps). At rtol 1e-12 it
    re-converges on every grid (rtol 1e-10 is not enough: see
    test_formulations_agree_on_the_figure_eight)."""
    path = at.FigureEight(phase=0.3)
    grids = (0.1, 0.25, 0.5, 1.0, 2.0)
    for method in ("adams", "bdf"):
        for dt in grids:
            what = f"{method}, dt = {dt}"
            a = at.ReferenceGenerator(params, path, method=method).sample(1300.0, dt)
            try:
                b = at.ReferenceGenerator(params, path, formulation="paper",
                                          method=method).sample(1300.0, dt)
            except at.InfeasibleReferenceError as e:
                assert "spurious branch" in str(e) and f"t = {e.time:.10g} s" in str(e), what
                assert any(lo <= e.time <= hi for lo, hi in _sign_change_windows(a)), (
                    what, e.time)
                continue
            _check_paper_against_sideslip(a, b, what)
    for dt in (0.1, 0.5):
        a = at.simulate(params, path, lookahead, 1300.0, dt).reference
        try:
            b = at.simulate(params, path, lookahead, 1300.0, dt, formulation="paper").reference
        except at.InfeasibleReferenceError as e:
            assert "spurious branch" in str(e), dt
            assert any(lo <= e.time <= hi for lo, hi in _sign_change_windows(a)), (dt, e.time)
            continue
        _check_paper_against_sideslip(a, b, f"closed loop, dt = {dt}")

    tight = dict(rtol=1e-12, atol=1e-14)
    for method in ("adams", "bdf"):
        for dt in grids:
            a = at.ReferenceGenerator(params, path, method=method, **tight).sample(1300.0, dt)
            b = at.ReferenceGenerator(params, path, formulation="paper", method=method,
                                      **tight).sample(1300.0, dt)
            _check_paper_against_sideslip(a, b, f"rtol 1e-12, {method}, dt = {dt}")


DERIVATIVES = [("x", "x_dot"), ("y", "y_dot"), ("x_dot", "x_ddot"), ("y_dot", "y_ddot"),
               ("psi", "r"), ("u", "u_dot"), ("v", "v_dot"), ("r", "r_dot"),
               ("gamma", "gamma_dot"), ("beta", "omega"), ("v_P", "v_P_dot"),
               ("omega", "omega_dot")]


@pytest.mark.parametrize(
    "formulation, path, t_end, tol",
    [("sideslip", at.FigureEight(), 700.0, {}),
     # the paper formulation jumps at curvature sign changes (the first is at 284 s), and
     # its gamma carries its u_R error times 1 / |v_R|: tighter tolerances, before 250 s
     ("paper", at.FigureEight(phase=0.3), 250.0, dict(rtol=1e-12, atol=1e-14))],
    ids=["sideslip", "paper"],
)
def test_analytic_derivatives_against_finite_differences(params, formulation, path, t_end,
                                                         tol):
    """Every analytic derivative against central differences of the sampled signal on the
    figure-eight (for "sideslip": through two curvature sign changes). h = 0.01 s: the
    truncation error h^2/6 |f'''| is at most ~1e-5 of the signal's scale (the fastest
    content is the 0.5 s side-slip mode), the solver's noise eps/h ~ 1e-10 / 0.01 = 1e-8;
    allowed: 2e-4 * scale + 1e-8. A wrong derivative is off by O(1) of its scale."""
    h = 0.01
    s = at.ReferenceGenerator(params, path, formulation=formulation, **tol).sample(t_end, h)
    for signal, derivative in DERIVATIVES:
        f = getattr(s, signal)
        fd = (f[2:] - f[:-2]) / (2 * h)
        analytic = getattr(s, derivative)[1:-1]
        scale = float(np.max(np.abs(analytic)))
        err = float(np.max(np.abs(fd - analytic)))
        assert err <= 2e-4 * scale + 1e-8, (signal, derivative, err, scale)


def test_paper_formulation_cannot_start_on_the_spurious_branch(params, circle):
    """u_R = v_P (s = 0) is an invariant solution of the paper's u_R equation: starting
    there is refused with a hint to the sideslip formulation, which handles it."""
    with pytest.raises(ValueError, match="sideslip"):
        at.ReferenceGenerator(params, circle, formulation="paper", u_R0=0.1)
    s = at.ReferenceGenerator(params, circle, u_R0=0.1).sample(60.0, 0.1)
    assert s.gamma[0] == 0.0
    assert s.gamma[-1] == pytest.approx(C["gamma"], rel=1e-8)


def test_paper_formulation_refuses_figure_eight_at_phase_zero(params):
    with pytest.raises(ValueError, match=r"formulation.*s = 0.*sideslip"):
        at.ReferenceGenerator(params, at.FigureEight(), formulation="paper")
    # the default formulation starts there without trouble
    assert at.ReferenceGenerator(params, at.FigureEight()).at(10.0).v_P > 0


def decelerating(t, a=1.0, v0=1.0):
    """Straight line whose speed decays as v0 exp(-a t): too fast for the sway dynamics."""
    e = math.exp(-a * t)
    return [[v0 / a * (1 - e), v0 * e, -a * v0 * e, a * a * v0 * e], [0.0, 0.0, 0.0, 0.0]]


@pytest.mark.parametrize("formulation, start", [("sideslip", dict(gamma0=0.1)),
                                                ("paper", dict(u_R0=0.99))])
def test_infeasible_reference_names_the_time(params, formulation, start):
    """A path decelerating faster than Yv/m22 drives gamma to pi/2 (u_R to zero)."""
    gen = at.ReferenceGenerator(params, at.CustomPath(decelerating), formulation=formulation,
                                **start)
    with pytest.raises(at.InfeasibleReferenceError, match=r"t = 0\.\d+ s.*u_R") as info:
        gen.sample(20.0, 0.1)
    assert 0.5 < info.value.time < 1.5
    stated = float(re.search(r"t = ([0-9.e+-]+) s", str(info.value)).group(1))
    assert stated == pytest.approx(info.value.time, rel=1e-9)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(formulation="exact"), "formulation"),
        (dict(gamma0=0.1, u_R0=0.05), "gamma0"),
        (dict(gamma0=math.pi / 2), "gamma0"),
        (dict(gamma0=math.nan), "gamma0"),
        (dict(u_R0=0.0), "u_R0"),
        (dict(u_R0=0.2), "u_R0"),  # > v_P
        (dict(u_R0=math.inf), "u_R0"),
        (dict(t0=math.nan), "t0"),
        (dict(rtol=0.0), "rtol"),
        (dict(atol=-1.0), "atol"),
        (dict(method="rk4"), "method"),
        (dict(path=None), "path"),
    ],
)
def test_bad_generator_arguments(params, circle, kwargs, name):
    args = dict(params=params, path=circle)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        at.ReferenceGenerator(**args)


@pytest.mark.parametrize("m11, m22", [(265.0, 265.0), (300.0, 265.0)])
def test_generator_needs_m11_below_m22(m11, m22, circle):
    with pytest.raises(ValueError, match=r"m11.*m22"):
        at.ReferenceGenerator(at.VehicleParams(m11=m11, m22=m22), circle)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda g: g.at(math.nan), "t"),
        (lambda g: g.at(-1.0), "t"),
        (lambda g: g.sample(10.0, 0.0), "dt"),
        (lambda g: g.sample(10.0, -0.1), "dt"),
        (lambda g: g.sample(10.0, 20.0), "dt"),  # dt > t_end
        (lambda g: g.sample(0.0, 0.1), "t_end"),
        (lambda g: g.sample(-5.0, 0.1), "t_end"),
        (lambda g: g.sample(math.inf, 0.1), "t_end"),
        (lambda g: g.sample(10.0, math.nan), "dt"),
    ],
)
def test_bad_query_arguments(params, circle, call, name):
    with pytest.raises(ValueError, match=name):
        call(at.ReferenceGenerator(params, circle))
