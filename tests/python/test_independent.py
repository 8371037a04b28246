"""auvtrack against an independent numpy/scipy implementation written from the equations.

``benchmarks/numpy_closed_loop.py`` re-implements the vehicle model, paths, reference
generator, errors, controllers and closed loop of docs/theory.md in plain Python (scipy
``solve_ivp``), sharing no code with the C++ library. Here it is first checked on its own
(the checked values of tests/data/checked_values.toml, finite differences, the
controllers' convergence), then
used as the reference for the library's reference generator, controllers and closed loop.

Tolerances. auvtrack integrates with its defaults rtol = 1e-8, atol = 1e-10; the scipy
side runs at rtol = 1e-11, atol = 1e-13, so its own error (measured: below 3e-10 on the
paper scenario against DOP853 at rtol 1e-12) is negligible and the difference is
auvtrack's error. SAFETY = 100 is the allowance for global vs local error and for the
different method (CVODE Adams vs LSODA); the observed errors use at most ~22 % of it
(the paper-literal loop, whose position error drifts without a restoring force).

* Closed loop: |difference| <= rtol * SAFETY * scale, scale = the signal's peak magnitude
  and at least 1 in its unit (atol-dominated small signals). LSODA at rtol 1e-8 is itself
  off by 1.7e-8 m on the 10 m circle and 5.6e-8 m/s on u.
* Reference signals: each reference state z_j is held to about rtol * peak|z_j| + atol
  and a field inherits that through its sensitivity |df/dz_j| (see
  reference_tolerance). Fair to F_rR (df/dgamma ~ 400 N m/rad against |F_rR| = 0.5 N m)
  and to the paper formulation's sqrt conditioning, yet 1e-7-tight on small signals.
* Pure algebra (controller forces at given (state, reference point); reference fields
  at the library's own reference state) has no solver error: 1e-11 relative.
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import auvtrack as at  # noqa: E402

import numpy_closed_loop as ind  # noqa: E402  (the independent implementation)
from helpers import CHECKED, PAPER_CIRCLE, PAPER_CIRCLE_ATTRIBUTES, PAPER_SCENARIO  # noqa: E402

RTOL_SOLVER = 1e-8   # auvtrack's default rtol (docs/theory.md#simulation)
ATOL_SOLVER = 1e-10  # and atol
SAFETY = 100.0
TIGHT = dict(rtol=1e-11, atol=1e-13)  # the scipy reference
ALGEBRA_RTOL = 1e-11

VEHICLE = ("x", "y", "psi", "u", "v", "r")
ERRORS = ("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")
FORCES = ("F_u", "F_r")
REF_FIELDS = tuple(f for f in ind.REFERENCE_FIELDS if f != "t")


def integrated_tol(expected: np.ndarray) -> float:
    return RTOL_SOLVER * SAFETY * max(1.0, float(np.max(np.abs(expected))))


def assert_signal(name, actual, expected, tol=None):
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, name
    tol = integrated_tol(expected) if tol is None else tol
    err = np.abs(actual - expected)
    k = int(np.argmax(err))
    assert err[k] <= tol, (f"{name}: max |auvtrack - independent| = {err[k]:.3e} at index "
                           f"{k} (auvtrack {actual[k]!r}, independent {expected[k]!r}), "
                           f"allowed {tol:.3e}")


def paths():
    return {
        "circle": (at.Circle(radius=10.0, rate=0.01), ind.Circle(radius=10.0, rate=0.01)),
        "figure_eight": (at.FigureEight(amplitude=20.0, rate=0.01), ind.FigureEight()),
        "figure_eight_phase": (at.FigureEight(amplitude=20.0, rate=0.01, phase=0.3),
                               ind.FigureEight(phase=0.3)),
        "circle_ccw": (at.Circle(radius=15.0, rate=-0.02, center=(3.0, -2.0), phase=0.7),
                       ind.Circle(radius=15.0, rate=-0.02, center=(3.0, -2.0), phase=0.7)),
    }


PARAMS_AT = at.VehicleParams.paper()
PARAMS_IND = ind.Params.paper()


# --------------------------------------------------------------------------------------
# The independent implementation on its own
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("formulation", ["sideslip", "paper"])
def test_independent_implementation_reproduces_spec_checked_values(formulation):
    path = ind.Circle()
    z0 = ind.initial_reference_state(PARAMS_IND, path, 0.0, formulation)
    pt = ind.reference_point(0.0, z0, PARAMS_IND, path, formulation)
    for name, field in PAPER_CIRCLE_ATTRIBUTES.items():
        assert pt[field] == pytest.approx(PAPER_CIRCLE[name], rel=PAPER_CIRCLE["rel_tol"],
                                          abs=0.0), name
    # the circle's quasi-steady root is a steady state
    assert abs(pt["gamma_dot"]) < 1e-15


def test_independent_reference_derivatives_match_finite_differences():
    h = 0.01
    ref = ind.generate_reference(PARAMS_IND, ind.FigureEight(), 400.0, h)
    pairs = [("x", "x_dot"), ("y", "y_dot"), ("x_dot", "x_ddot"), ("y_dot", "y_ddot"),
             ("u", "u_dot"), ("v", "v_dot"), ("r", "r_dot"), ("psi", "r"),
             ("gamma", "gamma_dot"), ("beta", "omega"), ("v_P", "v_P_dot"),
             ("omega", "omega_dot")]
    for sig, der in pairs:
        fd = (ref[sig][2:] - ref[sig][:-2]) / (2 * h)
        d = ref[der]
        # pointwise: central-difference truncation h^2/6 |f'''| (f''' estimated from the
        # analytic derivative, factor 2 for the estimate) plus the sampled signal's
        # solver noise, 10 rtol max|f| / h at the tight rtol 1e-11
        f3 = np.abs(d[2:] - 2 * d[1:-1] + d[:-2]) / h ** 2
        tol = 2 * h ** 2 / 6 * f3 + 10 * TIGHT["rtol"] * np.max(np.abs(ref[sig])) / h + 1e-14
        err = np.abs(fd - d[1:-1])
        assert np.all(err <= tol), (sig, der, float(np.max(err / tol)))


def test_independent_closed_loop_converges_as_spec_says():
    res = ind.simulate_paper_scenario(**TIGHT)
    scen = PAPER_SCENARIO
    assert res["t"][-1] == scen["force_time"]
    late = res["t"] >= scen["settle_time"]
    for e in ERRORS:
        assert np.max(np.abs(res[e][late])) < scen["settle_bound"], e
    assert abs(res["F_u"][-1] - res["reference"]["F_u"][-1]) < scen["force_abs_tol"]
    assert abs(res["F_r"][-1] - res["reference"]["F_r"][-1]) < scen["force_abs_tol"]
    # a second, numpy-array coding of the same loop (the benchmark's numpy-style baseline)
    # gives the same trajectory: both at the tight rtol, states of scale <= 11
    for path in (ind.Circle(), ind.FigureEight()):
        a = ind.simulate_paper_scenario(path=path, t_end=40.0, with_outputs=False, **TIGHT)
        b = ind.simulate_paper_scenario(path=path, t_end=40.0, with_outputs=False,
                                        rhs_style="numpy", **TIGHT)
        for n in VEHICLE:
            np.testing.assert_allclose(b[n], a[n], rtol=0,
                                       atol=SAFETY * TIGHT["rtol"] * 11.0, err_msg=n)
    # and the paper-literal law does not converge (docs/theory.md#controllers: 1.46 m at
    # 10 s, 1.67 m at 600 s)
    lit = ind.simulate_paper_scenario("paper", **TIGHT)
    pos = np.hypot(lit["x_e"], lit["y_e"])
    quoted = CHECKED["paper_literal"]
    assert lit["t"][100] == 10.0 and lit["t"][-1] == 600.0
    assert pos[100] == pytest.approx(quoted["position_error_10s"],
                                     abs=quoted["position_error_abs_tol"])
    assert pos[-1] == pytest.approx(quoted["position_error_600s"],
                                    abs=quoted["position_error_abs_tol"])


# --------------------------------------------------------------------------------------
# Reference generator
# --------------------------------------------------------------------------------------
def _point_dict(pt):
    return {f: float(getattr(pt, f)) for f in ind.REFERENCE_FIELDS}


def reference_tolerance(t, z, p_ind, path, formulation="sideslip", rtol=RTOL_SOLVER,
                        atol=ATOL_SOLVER, zscale=(0.0, 0.0)):
    """Per-field tolerance at one reference state z = (gamma or u_R, beta).

    The solver keeps each state component within about rtol scale_j + atol, scale_j =
    max(|z_j|, zscale_j): a global error is relative to the signal's size over the run
    (zscale, its peak), not to its current value (beta, a quadrature of omega, passes
    through 0 carrying the error accumulated on the way). A field f
    inherits that through its sensitivity |df/dz_j| (central difference of the
    independent reference_point). This is what makes the tolerance fair to signals
    that amplify the state error: F_rR (df/dgamma ~ 400 N m/rad against |F_rR| = 0.5
    N m) and the paper formulation, whose v_R = sigma sqrt(v_P^2 - u_R^2) turns an
    error in u_R into one v_P/|v_R| (47 on the circle) times larger in gamma.
    SAFETY covers global vs local error and the different method; algebra rounding
    is added on top.
    """
    z = [float(z[0]), float(z[1])]
    base = ind.reference_point(t, z, p_ind, path, formulation)
    tol = {f: ALGEBRA_RTOL * max(abs(base[f]), 1e-3) + 1e-15 for f in REF_FIELDS}
    for j in (0, 1):
        h = 1e-7 * max(abs(z[j]), 1e-2)
        zp, zm = list(z), list(z)
        zp[j] += h
        zm[j] -= h
        fp = ind.reference_point(t, zp, p_ind, path, formulation)
        fm = ind.reference_point(t, zm, p_ind, path, formulation)
        dz = rtol * max(abs(z[j]), zscale[j]) + atol
        for f in REF_FIELDS:
            tol[f] += SAFETY * abs(fp[f] - fm[f]) / (2 * h) * dz
    return tol


def _reference_state(sampled, k, formulation):
    return (sampled["gamma" if formulation == "sideslip" else "u"][k], sampled["beta"][k])


# The paper formulation on the figure-eight runs at rtol 1e-12: near each curvature sign
# change its u_R passes within s^2 / (2 v_P) ~ 1.6e-9 m/s (6e-9 relative, below the default
# rtol) of the spurious invariant u_R = v_P, and a solver error of that size may put it on
# that branch for good (docs/theory.md#reference-generator), which auvtrack then reports as
# an error. Which runs land there depends on the step sequence: measured over many output
# grids, some do at rtol 1e-10 and 1e-11, none at 1e-12 (tests/python/test_reference.py).
PAPER_F8_TOL = dict(rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name, formulation, solver", [
    ("circle", "sideslip", {}), ("figure_eight", "sideslip", {}),
    ("figure_eight_phase", "sideslip", {}), ("circle_ccw", "sideslip", {}),
    ("circle", "paper", {}), ("figure_eight_phase", "paper", PAPER_F8_TOL),
    ("circle_ccw", "paper", {})])
def test_reference_sample_matches_independent(name, formulation, solver):
    worst = reference_sample_error_ratios(name, formulation, **solver)
    bad = {f: w for f, w in worst.items() if w[0] > 1.0}
    assert not bad, f"{name}/{formulation}: error/tolerance > 1 (ratio, t): {bad}"


def reference_sample_error_ratios(name, formulation, rtol=RTOL_SOLVER, atol=ATOL_SOLVER):
    """{field: (max error/tolerance, at t)} of ReferenceGenerator.sample (at rtol, atol)
    against the independent reference (also used to quote the margins in the docs)."""
    p_at, p_ind = paths()[name]
    t_end, dt = 700.0, 0.1
    gen = at.ReferenceGenerator(PARAMS_AT, p_at, formulation=formulation, rtol=rtol,
                                atol=atol)
    got = gen.sample(t_end, dt)
    # the independent side stays at least 10x tighter than the run under test
    tight = TIGHT if rtol >= 10 * TIGHT["rtol"] else dict(rtol=rtol / 10, atol=atol / 10)
    want = ind.generate_reference(PARAMS_IND, p_ind, t_end, dt, formulation=formulation,
                                  **tight)
    t = want["t"]
    np.testing.assert_allclose(np.asarray(got.t), t, rtol=0, atol=1e-12)
    keep = np.ones(t.shape, bool)
    if formulation == "paper":
        # The paper formulation switches sigma where omega changes sign: v_R, psi_R, r_R
        # jump there (docs/theory.md#reference-generator), so which side of a grid-scale
        # event each solver lands on is not a tolerance question. Compare outside 10 s after
        # each sign change.
        om = want["omega"]
        for k in np.nonzero(np.sign(om[1:]) != np.sign(om[:-1]))[0]:
            keep &= ~((t >= t[k] - 1.0) & (t <= t[k] + 10.0))
    worst = {f: (0.0, None) for f in REF_FIELDS}
    zscale = [float(np.max(np.abs(want["gamma" if formulation == "sideslip" else "u"]))),
              float(np.max(np.abs(want["beta"])))]
    for k in np.nonzero(keep)[0][::2]:  # every other grid point (0.2 s) is plenty
        tol = reference_tolerance(float(t[k]), _reference_state(want, k, formulation),
                                  p_ind=PARAMS_IND, path=p_ind, formulation=formulation,
                                  rtol=rtol, atol=atol, zscale=zscale)
        for f in REF_FIELDS:
            ratio = abs(float(getattr(got, f)[k]) - want[f][k]) / tol[f]
            if ratio > worst[f][0]:
                worst[f] = (ratio, float(t[k]))
    return worst


def test_paper_formulation_rejects_a_start_at_zero_curvature_on_both_sides():
    # phase-0 figure-eight: omega(t0) = 0, s = 0 is the spurious invariant
    # (docs/theory.md#reference-generator)
    with pytest.raises(ValueError, match="sideslip"):
        at.ReferenceGenerator(PARAMS_AT, at.FigureEight(), formulation="paper")
    with pytest.raises(ValueError, match="sideslip"):
        ind.initial_reference_state(PARAMS_IND, ind.FigureEight(), 0.0, "paper")


@pytest.mark.parametrize("formulation", ["sideslip", "paper"])
@pytest.mark.parametrize("name", ["circle", "figure_eight_phase", "circle_ccw"])
def test_reference_at_random_times_in_any_order(name, formulation):
    from scipy.integrate import solve_ivp

    p_at, p_ind = paths()[name]
    gen = at.ReferenceGenerator(PARAMS_AT, p_at, formulation=formulation)
    z0 = ind.initial_reference_state(PARAMS_IND, p_ind, 0.0, formulation)
    sol = solve_ivp(lambda s, z: ind.reference_derivatives(s, z, PARAMS_IND, p_ind,
                                                           formulation),
                    (0.0, 250.0), z0, method="LSODA", dense_output=True, **TIGHT)
    zscale = np.max(np.abs(sol.y), axis=1)
    rng = np.random.default_rng(2)
    # random order, forwards and backwards; before the figure-eight's first sign change
    for t in rng.uniform(0.0, 250.0, 30):
        pt = gen.at(float(t))
        z = sol.sol(t)
        exp = ind.reference_point(float(t), z, PARAMS_IND, p_ind, formulation)
        tol = reference_tolerance(float(t), z, PARAMS_IND, p_ind, formulation,
                                  zscale=zscale)
        assert pt.t == pytest.approx(t, abs=1e-12)
        for f in REF_FIELDS:
            err = abs(getattr(pt, f) - exp[f])
            assert err <= tol[f], (t, f, err, tol[f])


@pytest.mark.parametrize("name", ["circle", "figure_eight", "figure_eight_phase"])
def test_reference_point_algebra_at_the_library_state(name):
    """At auvtrack's own (t, gamma, beta), every derived field (u_R ... F_rR, incl. gamma''
    through r_R') follows by algebra alone: no solver error, 1e-11 relative."""
    p_at, p_ind = paths()[name]
    gen = at.ReferenceGenerator(PARAMS_AT, p_at)
    for t in np.linspace(0.0, 1200.0, 61):
        pt = gen.at(float(t))
        exp = ind.reference_point(float(t), (pt.gamma, pt.beta), PARAMS_IND, p_ind)
        for f in REF_FIELDS:
            scale = max(abs(exp[f]), 1e-3 if f not in ("x", "y") else 1.0)
            assert abs(getattr(pt, f) - exp[f]) <= ALGEBRA_RTOL * scale + 1e-15, (t, f)


# --------------------------------------------------------------------------------------
# Controllers: pure functions of (state, reference point)
# --------------------------------------------------------------------------------------
OTHER_AT = dict(m11=200.0, m22=300.0, m33=70.0, Xu=60.0, Xuu=90.0, Yv=110.0, Yvv=180.0,
                Nr=40.0, Nrr=120.0)


def _controllers():
    """(name, auvtrack controller, independent controller); the controller's own
    parameters differ from the paper's, the gains differ per axis."""
    pa = at.VehicleParams(**OTHER_AT)
    pi = ind.Params(**OTHER_AT)
    return [
        ("lookahead", at.InverseDynamicsController(pa, kp=(20.0, 30.0), kd=(4.0, 6.0),
                                                   lookahead=0.7),
         ind.InverseDynamicsController(pi, kp=(20.0, 30.0), kd=(4.0, 6.0), lookahead=0.7)),
        ("lookahead_scalar", at.InverseDynamicsController(pa, kp=25.0, kd=5.0),
         ind.InverseDynamicsController(pi, kp=25.0, kd=5.0, lookahead=1.0)),
        ("paper", at.PaperInverseDynamicsController(pa, kp=(25.0, 16.0, 9.0),
                                                    kd=(5.0, 4.0, 3.0)),
         ind.PaperInverseDynamicsController(pi, kp=(25.0, 16.0, 9.0), kd=(5.0, 4.0, 3.0))),
    ]


def _check_forces(got, want, what):
    got = tuple(float(v) for v in got)
    assert len(got) == 2, what
    for g, w, n in zip(got, want, FORCES):
        assert abs(g - w) <= ALGEBRA_RTOL * max(abs(w), 1.0), (what, n, g, w)


@pytest.mark.parametrize("which", [0, 1, 2])
def test_controller_forces_at_random_states(which):
    name, c_at, c_ind = _controllers()[which]
    gen = at.ReferenceGenerator(at.VehicleParams(**OTHER_AT), at.FigureEight(phase=0.3))
    rng = np.random.default_rng(10 + which)
    for t in np.linspace(0.0, 900.0, 16):
        pt = gen.at(float(t))
        ref = _point_dict(pt)
        for _ in range(12):
            state = np.array([
                pt.x + rng.normal(0.0, 2.0), pt.y + rng.normal(0.0, 2.0),
                # continuous heading far from psi_R: exercises the wrap (paper-literal)
                pt.psi + rng.uniform(-3.1, 3.1) + 2.0 * math.pi * rng.integers(-2, 3),
                rng.uniform(-0.5, 1.5), rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0)])
            _check_forces(c_at.forces(state, pt), c_ind.forces(state.tolist(), ref),
                          (name, t, state))
        # zero error: the open-loop forces (docs/theory.md#controllers)
        on_ref = np.array([pt.x, pt.y, pt.psi, pt.u, pt.v, pt.r])
        for f, w in zip(c_at.forces(on_ref, pt), (pt.F_u, pt.F_r)):
            assert f == pytest.approx(w, rel=1e-9, abs=1e-12), (name, t)


def test_controller_actuator_limits_clip_the_independent_forces():
    pa, pi = at.VehicleParams(**OTHER_AT), ind.Params(**OTHER_AT)
    lim = dict(F_u_max=40.0, F_r_max=3.0)
    c_at = at.InverseDynamicsController(pa, kp=25.0, kd=5.0, lookahead=1.0, **lim)
    c_ind = ind.InverseDynamicsController(pi, kp=25.0, kd=5.0, lookahead=1.0)
    gen = at.ReferenceGenerator(pa, at.Circle())
    rng = np.random.default_rng(7)
    clipped = 0
    for t in np.linspace(0.0, 300.0, 7):
        pt = gen.at(float(t))
        for _ in range(20):
            state = np.array([pt.x + rng.normal(0, 0.3), pt.y + rng.normal(0, 0.3),
                              pt.psi + rng.normal(0, 0.3), rng.uniform(0, 0.3),
                              rng.uniform(-0.05, 0.05), rng.uniform(-0.1, 0.1)])
            F_u, F_r = c_ind.forces(state.tolist(), _point_dict(pt))
            want = (min(max(F_u, -40.0), 40.0), min(max(F_r, -3.0), 3.0))
            clipped += (want[0] != F_u) + (want[1] != F_r)
            _check_forces(c_at.forces(state, pt), want, (t, state))
    assert clipped > 20  # the limits were active in many cases, not just in theory


# --------------------------------------------------------------------------------------
# Whole closed-loop trajectories (each side ~0.1-2 s; the whole section a few seconds)
# --------------------------------------------------------------------------------------
def _compare_result(res, want, label):
    np.testing.assert_allclose(np.asarray(res.t), want["t"], rtol=0, atol=1e-12)
    for n in VEHICLE + ERRORS + FORCES:
        assert_signal(f"{label}/{n}", getattr(res, n), want[n])
    for f in REF_FIELDS:
        assert_signal(f"{label}/reference.{f}", getattr(res.reference, f),
                      want["reference"][f])


@pytest.mark.parametrize("controller", ["lookahead", "paper"])
def test_paper_scenario_trajectory_matches_independent(controller):
    if controller == "lookahead":
        ctrl = at.InverseDynamicsController(PARAMS_AT, kp=25.0, kd=5.0, lookahead=1.0)
    else:
        ctrl = at.PaperInverseDynamicsController(PARAMS_AT, kp=25.0, kd=5.0)
    res = at.simulate(PARAMS_AT, at.Circle(radius=10.0, rate=0.01), ctrl, t_end=600.0,
                      dt=0.1, initial_error=PAPER_SCENARIO["initial_error"])
    want = ind.simulate_paper_scenario(controller, **TIGHT)
    # the paper scenario's documented initial state (docs/paper.md#paper-scenario)
    np.testing.assert_allclose([res.x[0], res.y[0], res.psi[0], res.u[0], res.v[0], res.r[0]],
                               PAPER_SCENARIO["initial_state"],
                               atol=PAPER_SCENARIO["initial_state_abs_tol"])
    _compare_result(res, want, controller)


@pytest.mark.parametrize("case", ["figure_eight", "paper_formulation", "mismatch_disturbed",
                                  "callable_disturbance"])
def test_other_closed_loops_match_independent(case):
    ctrl_at = at.InverseDynamicsController(PARAMS_AT, kp=25.0, kd=5.0, lookahead=1.0)
    ctrl_ind = ind.InverseDynamicsController(PARAMS_IND, kp=25.0, kd=5.0, lookahead=1.0)
    kw_at, kw_ind = {}, {}
    plant_at, plant_ind = PARAMS_AT, PARAMS_IND
    path_at, path_ind = at.Circle(), ind.Circle()
    t_end = 600.0
    if case == "figure_eight":
        path_at, path_ind = at.FigureEight(), ind.FigureEight()
    elif case == "paper_formulation":
        kw_at = kw_ind = dict(formulation="paper")
    elif case == "mismatch_disturbed":
        # the plant differs from the controller's model (m22 + 10 %), constant disturbance
        # the controller does not know: the plant's parameters drive only the plant
        d = dict(m11=215.0, m22=291.5, m33=80.0, Xu=70.0, Xuu=100.0, Yv=100.0, Yvv=200.0,
                 Nr=50.0, Nrr=100.0)
        plant_at, plant_ind = at.VehicleParams(**d), ind.Params(**d)
        kw_at = kw_ind = dict(disturbance=(3.0, -2.0, 0.5))
    elif case == "callable_disturbance":
        t_end = 200.0

        def dist(t):
            return (2.0 * math.sin(0.3 * t), 1.5 * math.cos(0.2 * t), 0.2 * math.sin(0.1 * t))

        kw_at = kw_ind = dict(disturbance=dist)
    res = at.simulate(plant_at, path_at, ctrl_at, t_end=t_end, dt=0.1,
                      initial_error=PAPER_SCENARIO["initial_error"], **kw_at)
    want = ind.closed_loop(plant_ind, path_ind, ctrl_ind, t_end, 0.1,
                           initial_error=PAPER_SCENARIO["initial_error"], **kw_ind, **TIGHT)
    _compare_result(res, want, case)
