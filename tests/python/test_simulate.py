"""simulate() and SimulationResult (docs/theory.md#simulation): structure, initial conditions, the
paper scenario with both controllers, model mismatch, disturbances, bad input.

Tolerances follow from the solver settings rtol = 1e-8, atol = 1e-10 (defaults) unless a
test says otherwise.
"""

import gc
import math
import os
import re

import numpy as np
import pytest

import auvtrack as at

from helpers import (
    CHECKED,
    PAPER_CIRCLE,
    PAPER_SCENARIO,
    PAPER_T_END,
    at_time,
    look_ahead_point_error_body,
    position_error,
)

C, SCEN, LIT = PAPER_CIRCLE, PAPER_SCENARIO, CHECKED["paper_literal"]
ON_REF = CHECKED["on_reference"]
#: The initial velocity errors of the paper scenario's start at rest: -(u_R, v_R, r_R).
REST_VELOCITY_ERRORS = [-C["u_R"], -C["v_R"], -C["r_R"]]


# ----------------------------------------------------------------- result structure


def test_result_structure(paper_result):
    r = paper_result
    assert isinstance(r, at.SimulationResult)
    n = len(r)
    assert n == SCEN["n_samples"] and r.t[0] == 0.0 and r.t[-1] == PAPER_T_END  # t_end itself last
    for name in at.SIGNALS:
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.shape == (n,) and a.dtype == np.float64, name
    assert isinstance(r.reference, at.ReferenceTrajectory)
    np.testing.assert_array_equal(r.reference.t, r.t)
    for name in at.REFERENCE_SIGNALS:
        assert getattr(r.reference, name).shape == (n,), name
    assert r.state.shape == (n, 6) and r.errors.shape == (n, 6)
    np.testing.assert_array_equal(r.state[:, 2], r.psi)
    assert tuple(r.as_dict()) == at.SIGNALS
    assert set(r.stats) >= {"steps", "rhs_evaluations", "error_test_failures", "restarts"}
    assert isinstance(r.stats["steps"], int) and r.stats["restarts"] == 0
    assert "SimulationResult" in repr(r) and f"{SCEN['n_samples']} points" in repr(r)


def test_result_identities(paper_result, lookahead):
    """Errors are state minus reference (psi_e wrapped, psi continuous); the forces are the
    controller's output at each sample; no disturbance was applied."""
    r, ref = paper_result, paper_result.reference
    np.testing.assert_allclose(r.x_e, r.x - ref.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.v_e, r.v - ref.v, rtol=0, atol=1e-15)
    wrapped = np.angle(np.exp(1j * (r.psi - ref.psi)))
    np.testing.assert_allclose(r.psi_e, wrapped, rtol=0, atol=1e-12)
    # continuous: no 2 pi jumps (the fastest turn, in the first second, is 0.35 rad / dt)
    assert np.max(np.abs(np.diff(r.psi))) < 1.0 and np.max(np.abs(np.diff(ref.psi))) < 0.1
    assert ref.psi[-1] == pytest.approx(-2 * math.pi - C["gamma"], rel=1e-6)  # not wrapped
    for i in (0, 10, 1000, len(r) - 1):
        pt = at.ReferencePoint(**{name: getattr(ref, name)[i] for name in at.REFERENCE_SIGNALS})
        assert lookahead.forces(r.state[i], pt) == pytest.approx((r.F_u[i], r.F_r[i]),
                                                                 rel=1e-12, abs=1e-12)
    assert not np.any(r.X_ext) and not np.any(r.Y_ext) and not np.any(r.N_ext)


def test_grid_with_t_end_not_a_multiple_of_dt(params, circle, lookahead):
    r = at.simulate(params, circle, lookahead, 1.05, 0.1)
    assert len(r) == 12 and r.t[-1] == 1.05
    np.testing.assert_allclose(r.t[:11], np.arange(11) * 0.1, rtol=0, atol=1e-15)


def test_t0(params, circle, lookahead):
    r = at.simulate(params, circle, lookahead, 110.0, 0.5, t0=100.0, initial_error=(0.1, 0, 0))
    assert r.t[0] == 100.0 and r.t[-1] == 110.0
    assert r.reference.x[0] == pytest.approx(10 * math.sin(1.0))
    assert r.x_e[0] == pytest.approx(0.1)


# ----------------------------------------------------------------- initial conditions


def test_no_initial_condition_starts_on_the_reference(params, circle, lookahead):
    r = at.simulate(params, circle, lookahead, 1.0, 0.5)
    np.testing.assert_array_equal(r.errors[0], np.zeros(6))


def test_pose_error_at_rest_is_the_spec_state(params, circle, lookahead):
    """docs/paper.md#paper-scenario: at rest with x_e = 0.5, y_e = 1, psi_e = 1 is the state
    (0.5, 11, 0.9785949122665, 0, 0, 0); the velocity errors are minus the reference's."""
    r = at.simulate(params, circle, lookahead, 1.0, 0.5, initial_error=SCEN["initial_error"])
    np.testing.assert_allclose(r.state[0], SCEN["initial_state"],
                               rtol=1e-12, atol=SCEN["initial_state_abs_tol"])
    np.testing.assert_allclose(r.errors[0, 3:], REST_VELOCITY_ERRORS, rtol=C["rel_tol"])


def test_pose_error_with_reference_or_given_velocity(params, circle, lookahead):
    ref = at.simulate(params, circle, lookahead, 1.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                      initial_velocity="reference")
    np.testing.assert_allclose(ref.errors[0], [0.5, 1.0, 1.0, 0.0, 0.0, 0.0], atol=1e-12)
    given = at.simulate(params, circle, lookahead, 1.0, 0.5, initial_error=(0.5, 1.0, 1.0),
                        initial_velocity=(0.2, -0.01, 0.03))
    np.testing.assert_allclose(given.state[0, 3:], [0.2, -0.01, 0.03], rtol=0, atol=0)


def test_six_errors_and_absolute_state(params, circle, lookahead):
    e = [0.5, 1.0, 1.0, 0.01, 0.002, -0.003]
    r = at.simulate(params, circle, lookahead, 1.0, 0.5, initial_error=e)
    np.testing.assert_allclose(r.errors[0], e, rtol=1e-12, atol=1e-15)
    s = SCEN["initial_state"]
    a = at.simulate(params, circle, lookahead, 1.0, 0.5, initial_state=s)
    np.testing.assert_array_equal(a.state[0], s)
    b = at.simulate(params, circle, lookahead, 1.0, 0.5, initial_error=SCEN["initial_error"])
    np.testing.assert_allclose(a.state, b.state, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(initial_error=(0.5, 1.0, 1.0), initial_state=[0.0] * 6), "initial_state"),
        (dict(initial_velocity="reference"), "initial_velocity"),
        (dict(initial_velocity=(0.1, 0.0, 0.0)), "initial_velocity"),
        (dict(initial_state=[0.0] * 6, initial_velocity="reference"), "initial_velocity"),
        (dict(initial_error=[0.0] * 6, initial_velocity="reference"), "initial_velocity"),
        (dict(initial_error=(0.5, 1.0, 1.0), initial_velocity="moving"), "initial_velocity"),
        (dict(initial_error=(0.5, 1.0, 1.0), initial_velocity=(0.1, 0.0)), "initial_velocity"),
        (dict(initial_error=(0.5, 1.0, 1.0), initial_velocity=None), "initial_velocity"),
        (dict(initial_error=(0.5, 1.0)), "initial_error"),
        (dict(initial_error=[0.0] * 4), "initial_error"),
        (dict(initial_error=[[0.5, 1.0, 1.0]]), "initial_error"),
        (dict(initial_error=(0.5, math.nan, 1.0)), "initial_error"),
        (dict(initial_state=[0.0] * 5), "initial_state"),
        (dict(initial_state=[0.0, 0.0, math.inf, 0.0, 0.0, 0.0]), "initial_state"),
    ],
)
def test_bad_initial_condition(params, circle, lookahead, kwargs, name):
    with pytest.raises(ValueError, match=name):
        at.simulate(params, circle, lookahead, 10.0, 0.1, **kwargs)


# ----------------------------------------------------------------- bad arguments


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(t_end=0.0), "t_end"), (dict(t_end=-1.0), "t_end"), (dict(t_end=math.nan), "t_end"),
        (dict(t_end=math.inf), "t_end"),
        (dict(dt=0.0), "dt"), (dict(dt=-0.1), "dt"), (dict(dt=math.nan), "dt"),
        (dict(dt=20.0), "dt"),  # dt > t_end
        (dict(rtol=0.0), "rtol"), (dict(rtol=math.nan), "rtol"), (dict(atol=-1e-10), "atol"),
        (dict(method="euler"), "method"), (dict(formulation="exact"), "formulation"),
        (dict(gamma0=0.02, u_R0=0.09), "gamma0"), (dict(u_R0=0.5), "u_R0"),
        (dict(t0=math.nan), "t0"),
        (dict(disturbance=(1.0, 2.0)), "disturbance"),
        (dict(disturbance=(1.0, math.nan, 0.0)), "disturbance"),
        (dict(disturbance="wind"), "disturbance"),
        (dict(path=None), "path"), (dict(controller=None), "controller"),
    ],
)
def test_bad_simulate_arguments(params, circle, lookahead, kwargs, name):
    args = dict(plant_params=params, path=circle, controller=lookahead, t_end=10.0, dt=0.1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        at.simulate(**args)


def test_paper_formulation_refused_at_a_curvature_zero(params, lookahead):
    with pytest.raises(ValueError, match="sideslip"):
        at.simulate(params, at.FigureEight(), lookahead, 10.0, 0.1, formulation="paper")


def test_disturbance_callable_bad_result(params, circle, lookahead):
    with pytest.raises(ValueError, match=r"disturbance.*3 numbers.*\(2,\)"):
        at.simulate(params, circle, lookahead, 10.0, 0.1, disturbance=lambda t: (1.0, 2.0))
    with pytest.raises(ValueError, match=r"disturbance.*t = 3.*finite"):
        at.simulate(params, circle, lookahead, 10.0, 0.1,
                    disturbance=lambda t: (0.0, 0.0, math.nan if t > 3.0 else 0.0))


def test_equal_masses_are_a_valid_plant(params, circle, lookahead):
    plant = params.replace(m11=265.0)
    r = at.simulate(plant, circle, lookahead, 50.0, 0.1, initial_error=(0.5, 1.0, 1.0))
    assert np.all(np.isfinite(r.x)) and position_error(r)[-1] < 0.1


def stopping(t):
    """A straight path that slows down, stops at t = 0.2 / 0.013 = 15.38 s and reverses."""
    return [[0.2 * t - 0.0065 * t * t, 0.2 - 0.013 * t, -0.013, 0.0], [0.0, 0.0, 0.0, 0.0]]


def test_infeasible_reference_in_simulate(params, lookahead):
    """v_P reaching zero inside the horizon: InfeasibleReferenceError naming the time of the
    stop. The path is feasible before the stop, and a path that stops is a recoverable
    failure for CVODE: it retries with smaller steps and reports the last time it reached,
    at or just before the stop. It gives up on a step only after 10 failures in a row, each
    cutting the step by 4, so that time is within 4^-10 h ~ 1e-6 h of the stop (h <= 1 s
    here; measured: one rounding unit before it). Not after it beyond the rounding of
    v_P = 0.2 - 0.013 t near its zero (1e-12 s)."""
    t_stop = 0.2 / 0.013
    for method in ("adams", "bdf"):
        with pytest.raises(at.InfeasibleReferenceError, match=r"t = 15\.\d+ s.*v_P") as info:
            at.simulate(params, at.CustomPath(stopping), lookahead, 30.0, 0.1, method=method)
        assert t_stop - 1e-6 <= info.value.time <= t_stop + 1e-12, method


def test_infeasible_reference_mid_run_fails_fast(params):
    """A CustomPath whose speed passes through zero at t = 50 s is reported at 50 s after a
    bounded number of path evaluations: once CVODE has closed in on the stop to 1e-12 of
    it, the failure is final (before, it kept stepping at rounding-sized steps just below
    the stop up to max_steps, some 580 000 evaluations). The bound is the evaluations of
    the feasible run up to 49.9 s (about 530) plus the closing-in, a few tens of halving
    steps of 5 evaluations each: 4 times the feasible run."""
    calls = []

    def slowing(t):
        calls.append(t)
        return [[0.5 * (t - t * t / 100.0), 0.5 * (1.0 - t / 50.0), -0.01, 0.0],
                [0.0, 0.0, 0.0, 0.0]]

    controller = at.InverseDynamicsController(params, kp=1.0, kd=2.0)
    # The feasible run's evaluations include its outputs (the derived signals, computed
    # when first read), as the bound was measured.
    _ = at.simulate(params, at.CustomPath(slowing), controller, 49.9, 0.1).reference
    feasible = len(calls)
    calls.clear()
    with pytest.raises(at.InfeasibleReferenceError, match=r"t = 50 s.*v_P") as info:
        at.simulate(params, at.CustomPath(slowing), controller, 100.0, 0.1)
    assert 50.0 - 1e-9 <= info.value.time <= 50.0
    assert len(calls) <= 4 * feasible, (len(calls), feasible)


def test_infeasible_reference_at_the_start(params, lookahead):
    """No quasi-steady side-slip angle at t0 (the path decelerates faster than the sway
    drag allows): the error names t = 0."""
    def decelerating(t):
        e = math.exp(-2.0 * t)
        return [[(1 - e) / 2, e, -2 * e, 4 * e], [0.0, 0.0, 0.0, 0.0]]

    with pytest.raises(at.InfeasibleReferenceError, match=r"t = 0 s") as info:
        at.simulate(params, at.CustomPath(decelerating), lookahead, 20.0, 0.1)
    assert info.value.time == 0.0


#: CVODE's integration failure flags by name (cvode.h; the same in SUNDIALS 6.4 and 7).
CVODE_FAILURES = {
    "CV_TOO_MUCH_WORK": -1, "CV_TOO_MUCH_ACC": -2, "CV_ERR_FAILURE": -3,
    "CV_CONV_FAILURE": -4, "CV_LINIT_FAIL": -5, "CV_LSETUP_FAIL": -6, "CV_LSOLVE_FAIL": -7,
    "CV_RHSFUNC_FAIL": -8, "CV_FIRST_RHSFUNC_ERR": -9, "CV_REPTD_RHSFUNC_ERR": -10,
    "CV_UNREC_RHSFUNC_ERR": -11, "CV_RTFUNC_FAIL": -12, "CV_NLS_INIT_FAIL": -13,
    "CV_NLS_SETUP_FAIL": -14, "CV_CONSTR_FAIL": -15, "CV_NLS_FAIL": -16}


def test_solver_error_names_the_flag_and_time(params, circle, lookahead):
    """A tolerance below rounding fails at once with CV_TOO_MUCH_ACC. A disturbance of
    1e300 N makes the problem impossible to integrate; which flag CVODE ends with depends
    on its nonlinear solver (CV_TOO_MUCH_WORK with fixed-point iteration, CV_CONV_FAILURE
    with Newton), so any failure flag, but named consistently with its number, and with the
    time in the message."""
    with pytest.raises(at.SolverError, match=r"CV_TOO_MUCH_ACC.*t = 0") as info:
        at.simulate(params, circle, lookahead, 10.0, 0.1, rtol=1e-30, atol=1e-30)
    assert info.value.flag_name == "CV_TOO_MUCH_ACC" and info.value.flag < 0
    assert info.value.time == 0.0
    with pytest.raises(at.SolverError) as info:
        at.simulate(params, circle, lookahead, 10.0, 0.1, disturbance=(1e300, 0.0, 0.0))
    e = info.value
    assert CVODE_FAILURES.get(e.flag_name) == e.flag, (e.flag_name, e.flag)
    assert 0.0 <= e.time < 10.0
    assert f"{e.flag_name} (flag {e.flag}) at t = " in str(e)
    t_text = re.search(r"at t = (\S+) s", str(e)).group(1)
    assert float(t_text) == pytest.approx(e.time, rel=1e-9, abs=1e-12)  # 10 digits


# ----------------------------------------------------------------- on the reference


@pytest.mark.parametrize("kind, bound", [("lookahead", ON_REF["position_error_look_ahead"]),
                                         ("paper", ON_REF["position_error_paper_literal"])])
def test_starting_on_the_reference_stays_on_it(params, circle, lookahead, paper_controller,
                                               kind, bound):
    """Position error below 1e-6 m (look-ahead) and 1e-5 m (paper-literal, which
    has no position restoring force) over 600 s; the forces stay the open-loop ones up to
    the gains times that error (25 1/s^2 * 215 kg * 1e-8 m ~ 5e-5 N, 1e-5 relative)."""
    ctrl = lookahead if kind == "lookahead" else paper_controller
    r = at.simulate(params, circle, ctrl, ON_REF["horizon"], 0.1)
    assert np.max(position_error(r)) < bound
    np.testing.assert_allclose(r.F_u, r.reference.F_u, rtol=1e-4)
    np.testing.assert_allclose(r.F_r, r.reference.F_r, rtol=1e-3)


# ----------------------------------------------------------------- the paper scenario


def _assert_converged(r):
    """Every error below settle_bound from settle_time on; the forces settled at the
    reference's open-loop forces at force_time ([paper_scenario] of the checked values)."""
    late = r.t >= SCEN["settle_time"]
    for name in ("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e"):
        assert np.max(np.abs(getattr(r, name)[late])) < SCEN["settle_bound"], name
    i = at_time(r, SCEN["force_time"])
    assert r.t[i] == pytest.approx(SCEN["force_time"])
    assert abs(r.F_u[i] - r.reference.F_u[i]) < SCEN["force_abs_tol"]
    assert abs(r.F_r[i] - r.reference.F_r[i]) < SCEN["force_abs_tol"]
    return i


def test_paper_scenario_converges(paper_result):
    """docs/theory.md#controllers: every error below 1e-4 by t = 100 s; the forces settle at
    F_uR, F_rR (within 1e-4 at t = 600 s)."""
    r = paper_result
    i = _assert_converged(r)
    assert r.reference.F_u[i] == pytest.approx(C["F_uR"], rel=1e-8)


def test_paper_scenario_transient(paper_result):
    """The first second holds force peaks of about 8.4 kN and 2.0 kN m
    (docs/paper.md#paper-scenario); the initial errors are those of a vehicle at rest."""
    r = paper_result
    first = r.t <= SCEN["peak_window"]
    assert np.max(np.abs(r.F_u[first])) == pytest.approx(SCEN["peak_F_u"],
                                                         abs=SCEN["peak_F_u_abs_tol"])
    assert np.max(np.abs(r.F_r[first])) == pytest.approx(SCEN["peak_F_r"],
                                                         abs=SCEN["peak_F_r_abs_tol"])
    np.testing.assert_allclose(r.errors[0], list(SCEN["initial_error"]) + REST_VELOCITY_ERRORS,
                               rtol=C["rel_tol"])


def test_figure_eight_converges(paper_scenario):
    r = paper_scenario.replace(path=at.FigureEight()).run()
    _assert_converged(r)


def test_paper_literal_controller_does_not_converge(paper_literal_result):
    """docs/theory.md#controllers: the law as printed leaves a position error of 1.46 m at
    10 s that grows slowly to 1.67 m at 600 s, while psi_e goes to 0 (no restoring force
    across the path: sway is unactuated). Tolerance: the 3 quoted digits (+-0.005 m); the
    solver error is 1e-7 m."""
    r = paper_literal_result
    e = position_error(r)
    tol = LIT["position_error_abs_tol"]
    assert e[at_time(r, 10.0)] == pytest.approx(LIT["position_error_10s"], abs=tol)
    assert e[at_time(r, 600.0)] == pytest.approx(LIT["position_error_600s"], abs=tol)
    after = r.t >= 100.0
    assert np.all(np.diff(e[after]) > 0)  # slowly growing
    assert e[-1] < 1.7
    assert np.max(np.abs(r.psi_e[after])) < 1e-6
    # the error rotates with the path: it is no constant offset in x or y
    assert np.ptp(r.x_e[after]) > 2.0 and np.ptp(r.y_e[after]) > 2.0


# ----------------------------------------------------------------- robustness studies


def _steady_offset(delta_body, omega, kp=25.0, kd=5.0):
    """Steady look-ahead point error b (body frame) for a constant body-frame acceleration
    error delta, with the frame rotating at omega: e = R(psi) b,
    e'' + kd e' + kp e = R(psi) delta  =>  ((kp - omega^2) I + kd omega J) b = delta."""
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    return np.linalg.solve((kp - omega ** 2) * np.eye(2) + kd * omega * J, delta_body)


def test_constant_disturbance_gives_the_predicted_offset(paper_scenario, params, paper_result):
    """With body-frame (X, Y, N) the look-ahead point obeys e'' + kd e' + kp e =
    R(psi) (X/m11, Y/m22 + L N/m33) exactly; on the circle the steady error in the body
    frame solves the rotating-frame equation of _steady_offset. Tolerance: the undisturbed
    run's residual point error at t >= 500 s is the solver's (about 1e-8 m; bounded here by
    rtol times the 10 m radius, 1e-7 m), below 1e-4 of the 2.5e-3 m offset; 1e-4 relative
    still tells the rotation term (2e-3 relative) apart."""
    X, Y, N = 10.0, 5.0, 2.0
    r = paper_scenario.replace(disturbance=(X, Y, N)).run()
    np.testing.assert_array_equal(r.Y_ext, np.full(len(r), Y))
    late = r.t >= 500.0
    b = look_ahead_point_error_body(r, 1.0)[late]
    expected = _steady_offset(np.array([X / params.m11, Y / params.m22 + N / params.m33]),
                              omega=-0.01)
    np.testing.assert_allclose(b, np.broadcast_to(expected, b.shape), rtol=1e-4)
    assert np.max(np.abs(look_ahead_point_error_body(paper_result, 1.0)[late])) < 1e-7
    # the same disturbance as a callable gives the same run
    c = paper_scenario.replace(disturbance=lambda t: (X, Y, N)).run(t_end=100.0)
    d = paper_scenario.replace(disturbance=(X, Y, N)).run(t_end=100.0)
    for name in at.SIGNALS:
        np.testing.assert_allclose(getattr(c, name), getattr(d, name), rtol=1e-12, atol=1e-12)


def test_model_mismatch_stays_bounded_and_is_reported(paper_scenario, params, paper_result):
    """Plant m22 + 10 %: the controller's inverse dynamics are off by (m22p - m22) v r in
    surge and (m22 - m22p) u v in yaw (the sway balance, hence v, is m22-free in steady
    state), a steady acceleration error delta = ((m22p - m22) v_R r_R / m11,
    L (m22 - m22p) u_R v_R / m33) that leaves a steady offset (b = (-1.0e-7, -2.8e-6) m in
    the body frame) where the nominal run converges to 1e-9 m. The transient differs
    visibly, the loop stays bounded (checked at the default tolerances).

    The offset is checked against the prediction at rtol = 1e-11: b is the difference of
    ~10 m positions, resolved to about the solver's local tolerance rtol * 11 m + atol, which
    at the default rtol = 1e-8 is 1.1e-7 m, the size of b's surge component (measured
    noise there: 1.1e-8 m, 10 %). At rtol = 1e-11 that resolution is 1.1e-10 m, 1e-3 of the
    surge component (measured deviation from the prediction: 1.4e-12 m): 1e-3 relative
    + atol 1.1e-10 m, which tells a wrong delta apart and also the rotation term of
    _steady_offset (it moves the surge component by 6 %, below the default-rtol noise)."""
    plant = params.replace(m22=1.1 * params.m22)
    r = paper_scenario.replace(plant_params=plant).run()
    e, e0 = position_error(r), position_error(paper_result)
    assert np.all(np.isfinite(e)) and np.max(e) <= e[0] + 1e-12  # bounded by the start
    assert np.max(np.abs(e - e0)[r.t <= 40.0]) > 1e-2  # the mismatch shows in the transient
    late = r.t >= 500.0
    assert np.min(np.hypot(r.x_e, r.y_e)[late]) > 1e-6  # reported, not hidden

    rtol, atol = 1e-11, 1e-13
    r = paper_scenario.replace(plant_params=plant, rtol=rtol, atol=atol).run()
    ref = r.reference
    u, v, w = ref.u[-1], ref.v[-1], ref.r[-1]
    delta = np.array([(plant.m22 - params.m22) * v * w / params.m11,
                      (params.m22 - plant.m22) * u * v / params.m33])
    expected = _steady_offset(delta, omega=w)
    b = look_ahead_point_error_body(r, 1.0)[late]
    np.testing.assert_allclose(b, np.broadcast_to(expected, b.shape), rtol=1e-3,
                               atol=rtol * 11.0 + atol)


# ----------------------------------------------------------------- solver settings


def test_bdf_agrees_with_adams(paper_scenario, paper_result):
    """Two methods at the same tolerance: global errors of a few rtol * scale each;
    allow 1e-6 * max(1, scale) (the transient forces are 8 kN)."""
    r = paper_scenario.replace(method="bdf").run(t_end=100.0)
    n = len(r)
    for name in at.SIGNALS:
        a, b = getattr(r, name), getattr(paper_result, name)[:n]
        scale = max(1.0, float(np.max(np.abs(b))))
        assert np.max(np.abs(a - b)) < 1e-6 * scale, name


def test_formulations_agree_in_closed_loop_on_the_circle(paper_scenario, paper_result):
    """The closed loop with the paper formulation of the reference (circle: no curvature
    sign change) matches the sideslip one to solver tolerance (their gamma differ by
    |du_R| / v_R, ~1e-8 rad, which moves the reference heading by as much)."""
    r = paper_scenario.replace(formulation="paper").run()
    for name in ("x", "y", "psi", "u", "v", "r", "x_e", "y_e", "psi_e"):
        a, b = getattr(r, name), getattr(paper_result, name)
        scale = max(1.0, float(np.max(np.abs(b))))
        assert np.max(np.abs(a - b)) < 1e-6 * scale, name


def _interrupt_a_simulate(params, ctrl, t_end, dt):
    """(seconds the interrupted simulate() took, seconds the whole run takes): a
    KeyboardInterrupt is sent 0.02 s into simulate(params, Circle(), ctrl, t_end, dt),
    which must raise it; the whole run's time is extrapolated from a tenth of it,
    measured in the same conditions."""
    import _thread
    import threading
    import time

    t0 = time.perf_counter()
    at.simulate(params, at.Circle(), ctrl, t_end=t_end / 10, dt=dt)
    full = 10 * (time.perf_counter() - t0)
    timer = threading.Timer(0.02, _thread.interrupt_main)
    t0 = time.perf_counter()
    # No garbage collection during the call: a collection's callbacks (weakref, __del__)
    # would swallow the KeyboardInterrupt ("Exception ignored in ...") before the C++
    # loop's check sees it, which is Python's behaviour, not the loop's.
    gc.disable()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            at.simulate(params, at.Circle(), ctrl, t_end=t_end, dt=dt)
    finally:
        gc.enable()
        timer.cancel()
        timer.join()  # no late interrupt can leak into the next test
    return time.perf_counter() - t0, full


def test_ctrl_c_interrupts_a_long_simulate(params):
    """A KeyboardInterrupt arriving while the C++ loop runs (GIL released) ends the run
    within one signal-check interval (2000 output points) instead of after the whole
    horizon. Without the check the interrupt would only be raised once simulate()
    returned, so the interrupted call is compared with the time the whole run takes."""
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0)
    # 50001 points; 2000 points = 4e4 s, 4 % of the run
    elapsed, full = _interrupt_a_simulate(params, ctrl, t_end=1e6, dt=20.0)
    assert elapsed < 0.3 * full
    # the module is still usable afterwards
    assert len(at.simulate(params, at.Circle(), ctrl, t_end=1.0, dt=0.5)) == 3


def test_ctrl_c_interrupts_a_run_of_few_slow_points(params):
    """Ctrl-C is also honoured between the point-count checks: 501 output points 1000 s
    apart never reach the 2000-point interval, so only the time-based check (at least
    every 0.1 s, the clock read every 64 points) can end the run early."""
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0)
    elapsed, full = _interrupt_a_simulate(params, ctrl, t_end=5e5, dt=1000.0)
    assert elapsed < 0.5 * full


def test_ctrl_c_interrupts_a_long_reference_sample(params):
    """The same for ReferenceGenerator.sample() (2e5 points over 1e6 s of the figure-eight;
    2000 points are 1 % of the run), measured against a tenth of the run."""
    import _thread
    import threading
    import time

    t_end, dt = 1e6, 5.0
    t0 = time.perf_counter()
    at.ReferenceGenerator(params, at.FigureEight()).sample(t_end / 10, dt)
    full = 10 * (time.perf_counter() - t0)
    gen = at.ReferenceGenerator(params, at.FigureEight())
    timer = threading.Timer(0.02, _thread.interrupt_main)
    t0 = time.perf_counter()
    gc.disable()  # as above: no collection may swallow the interrupt
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            gen.sample(t_end, dt)
    finally:
        gc.enable()
        timer.cancel()
        timer.join()
    assert time.perf_counter() - t0 < 0.3 * full
    assert gen.at(1.0).t == 1.0  # the generator is still usable


def test_a_result_larger_than_the_memory_is_refused_up_front(params):
    """The output block is checked against the machine's physical memory (and the grid
    against its point limit) before anything is allocated: a ValueError naming t_end and
    dt, never a late MemoryError or an out-of-memory kill."""
    memory = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    rows = len(at.SIGNALS) + len(at.REFERENCE_SIGNALS)  # the rows of the result block
    points = min(1e8 - 10, 1.2 * memory / (8 * rows))
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0)
    with pytest.raises(ValueError, match="t_end, dt") as info:
        at.simulate(params, at.Circle(), ctrl, t_end=points * 0.1, dt=0.1)
    if 1.2 * memory / (8 * rows) < 1e8 - 10:
        assert "GiB" in str(info.value) and "memory" in str(info.value)


def test_complex_arrays_are_refused(params):
    with pytest.raises(ValueError, match="state: must be real"):
        at.Vehicle(params).derivatives(np.zeros(6) + 1j, 1.0, 1.0)
