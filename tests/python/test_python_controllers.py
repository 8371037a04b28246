"""Controllers written in Python (docs/python.md#controllers-written-in-python): subclasses
of auvtrack.Controller and CustomController, wherever a controller is accepted."""

import gc
import math
import pickle
import threading

import numpy as np
import pytest
import scipy.linalg

import auvtrack as at
from user_controllers import PILookAhead, PyLookAhead, look_ahead_forces, lookahead_law

RUN = dict(t_end=120.0, dt=0.5, initial_error=(0.5, 1.0, 1.0))
SIGNALS = ["x", "y", "psi", "u", "v", "r", "F_u", "F_r"]


def assert_same_run(a, b):
    """Two integrations (rtol 1e-8, atol 1e-10) of the same closed loop whose right-hand
    sides differ at most by rounding: CVODE's local error control keeps each within about
    rtol of the exact solution per step and the loop is stable, so they agree to well
    within 1e-6 of each signal's scale (in practice they take the same steps and agree to
    rounding)."""
    for name in SIGNALS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(np.max(np.abs(y)), 1.0)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-6 * scale, err_msg=name)


def test_python_look_ahead_law_equals_the_built_in_one(params, circle):
    """(a) The look-ahead law re-implemented in Python gives the C++ controller's run."""
    cpp = at.simulate(params, circle, at.InverseDynamicsController(params, 25.0, 5.0), **RUN)
    py = at.simulate(params, circle, PyLookAhead(params, 25.0, 5.0), **RUN)
    assert_same_run(py, cpp)
    assert py.controller_state == {}
    # with actuator limits: forces() clips for a Python controller as for a built-in one
    limits = dict(F_u_max=200.0, F_r_max=50.0)
    cpp = at.simulate(params, circle, at.InverseDynamicsController(params, 1.0, 2.0, **limits),
                      **RUN)
    py = at.simulate(params, circle, PyLookAhead(params, 1.0, 2.0, **limits), **RUN)
    assert np.max(np.abs(py.F_u)) == pytest.approx(200.0)  # the limit is active
    assert_same_run(py, cpp)


def test_custom_controller_equals_the_built_in_one(params, circle):
    """(c) CustomController with a lambda of the look-ahead law."""
    ctrl = at.CustomController(params, lambda s, pt: look_ahead_forces(params, s, pt, 25.0, 5.0,
                                                                       1.0), F_r_max=500.0)
    assert ctrl.state_names == () and ctrl.F_r_max == 500.0 and ctrl.F_u_max is None
    cpp = at.simulate(params, circle,
                      at.InverseDynamicsController(params, 25.0, 5.0, F_r_max=500.0), **RUN)
    assert_same_run(at.simulate(params, circle, ctrl, **RUN), cpp)
    assert repr(ctrl).startswith("CustomController(VehicleParams(")
    with pytest.raises(ValueError, match="fn"):
        at.CustomController(params, 3.0)


def point_error(res, L):
    """e and e' of the look-ahead point (inertial axes) along a result, shape (N, 2)."""
    ref = res.reference
    c, s, cR, sR = np.cos(res.psi), np.sin(res.psi), np.cos(ref.psi), np.sin(ref.psi)
    e = np.column_stack([res.x + L * c - ref.x - L * cR, res.y + L * s - ref.y - L * sR])
    p_dot = np.column_stack([res.u * c - (res.v + L * res.r) * s,
                             res.u * s + (res.v + L * res.r) * c])
    pR_dot = np.column_stack([ref.x_dot - L * ref.r * sR, ref.y_dot + L * ref.r * cR])
    return e, p_dot - pR_dot


def test_stateful_python_controller_integrates_its_state(params, circle):
    """(b) Without mismatch the PI look-ahead law makes each axis of the point error the
    linear system (z, e, e')' = A (z, e, e'), z' = e, e'' = -kd e' - kp e - ki z: the
    internal states and the error equal expm(A t) of the initial values, to the solver
    tolerance (rtol 1e-8 on states of order 1: 1e-6 absolute)."""
    kp, kd, ki, z0 = 1.0, 2.0, 0.2, (0.3, -0.1)
    ctrl = PILookAhead(params, kp, kd, ki, z0=z0)
    res = at.simulate(params, circle, ctrl, t_end=60.0, dt=0.5, initial_error=(0.5, 1.0, 1.0))
    assert list(res.controller_state) == ["z_x", "z_y"]
    e, e_dot = point_error(res, 1.0)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-ki, -kp, -kd]])
    for axis, name in enumerate(("z_x", "z_y")):
        X0 = np.array([z0[axis], e[0, axis], e_dot[0, axis]])
        X = np.array([scipy.linalg.expm(A * t) @ X0 for t in res.t])
        np.testing.assert_allclose(res.controller_state[name], X[:, 0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(e[:, axis], X[:, 1], rtol=0, atol=1e-6)
    assert abs(res.controller_state["z_x"][10]) > 0.05  # the state moves (not a trivial check)

    # forces() and the state interface from Python
    pt = at.ReferenceGenerator(params, circle).at(3.0)
    state = [pt.x, pt.y, pt.psi, pt.u, pt.v, pt.r]
    assert ctrl.state_size == 2 and ctrl.state_names == ("z_x", "z_y")
    np.testing.assert_array_equal(ctrl.initial_state(state, pt), z0)
    with pytest.raises(ValueError, match="controller_state"):
        ctrl.forces(state, pt)
    F = ctrl.forces(state, pt, [1.0, 0.0])
    assert F != ctrl.forces(state, pt, [0.0, 0.0])


def test_stateful_python_controller_snapshot_round_trip(params, circle):
    """(b) save() / restore() of a Stepper with a Python controller's states: the re-run
    reproduces the first to the solver tolerance."""
    st = at.Stepper(params, circle, PILookAhead(params, 1.0, 2.0, 0.2, z0=(0.3, -0.1)),
                    initial_error=(0.5, 1.0, 1.0))
    st.advance_to(10.0)
    snap = st.save()
    assert snap.controller_names == ("z_x", "z_y")
    st.advance_to(20.0)
    first = dict(st.controller_state)
    st.restore(pickle.loads(pickle.dumps(snap)))
    assert st.time == 10.0
    st.advance_to(20.0)
    assert list(st.controller_state) == ["z_x", "z_y"]
    for name, value in first.items():
        assert st.controller_state[name] == pytest.approx(value, rel=0, abs=1e-6)
    # a snapshot of another controller's states is refused
    other = at.Stepper(params, circle, PyLookAhead(params, 1.0, 2.0))
    with pytest.raises(ValueError):
        other.restore(snap)


class Returns(at.Controller):
    """Returns `value` from t_bad on (the look-ahead law before)."""

    def __init__(self, params, value, t_bad=2.0):
        super().__init__(params)
        self.value, self.t_bad = value, t_bad

    def unlimited_forces(self, state, ref_point, controller_state=None):
        if ref_point.t < self.t_bad:
            return look_ahead_forces(self.params, state, ref_point, 25.0, 5.0, 1.0)
        if isinstance(self.value, BaseException):
            raise self.value
        return self.value


@pytest.mark.parametrize("value, match", [
    ((math.nan, 1.0), r"got \[nan, 1.0\] at t = 2"),
    ((1.0, 2.0, 3.0), r"got shape \(3,\) at t = 2"),
    ("forces", r"got 'forces' at t = 2"),
    (None, r"got None at t = 2"),
    ((1.0, math.inf), r"got \[1.0, inf\] at t = 2"),
])
def test_bad_returns_are_value_errors_with_the_time(params, circle, value, match):
    """(d) What a Python method returns is checked: ValueError naming the method and the time."""
    with pytest.raises(ValueError, match=r"^Returns\.unlimited_forces: must return 2 finite "
                       r"numbers \(F_u \[N\], F_r \[N m\]\), " + match):
        at.simulate(params, circle, Returns(params, value), t_end=5.0, dt=0.5)
    pt = at.ReferenceGenerator(params, circle).at(3.0)
    with pytest.raises(ValueError, match=r"Returns\.unlimited_forces.* at t = 3 s"):
        Returns(params, value).forces([pt.x, pt.y, pt.psi, 0.0, 0.0, 0.0], pt)


class Stateful(at.Controller):
    def __init__(self, params, init=(0.0,), deriv=(0.0,)):
        super().__init__(params, state_names=["w"])
        self.init, self.deriv = init, deriv

    def initial_state(self, state, ref_point):
        return self.init

    def state_derivatives(self, state, ref_point, controller_state):
        return self.deriv

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return (ref_point.F_u, ref_point.F_r)


def test_bad_state_returns(params, circle):
    with pytest.raises(ValueError, match=r"Stateful\.initial_state: must return 1 finite .*"
                                         r"shape \(2,\) at t = 0 s"):
        at.simulate(params, circle, Stateful(params, init=(0.0, 1.0)), t_end=1.0, dt=0.5)
    with pytest.raises(ValueError, match=r"Stateful\.state_derivatives: .*\[nan\] at t = 0"):
        at.simulate(params, circle, Stateful(params, deriv=[math.nan]), t_end=1.0, dt=0.5)
    # the stateful interface with the right returns runs: w' = 0.25, w(0) = 1
    res = at.simulate(params, circle, Stateful(params, init=[1.0], deriv=[0.25]), t_end=4.0,
                      dt=1.0)
    np.testing.assert_allclose(res.controller_state["w"], 1.0 + 0.25 * res.t, rtol=1e-9)


def test_exceptions_propagate_unchanged(params, circle):
    """(d) An exception raised in a Python method comes out of simulate() and the steppers
    as itself."""
    error = KeyError("the controller's own error")
    with pytest.raises(KeyError) as info:
        at.simulate(params, circle, Returns(params, error), t_end=5.0, dt=0.5)
    assert info.value is error
    st = at.Stepper(params, circle, Returns(params, ZeroDivisionError("z"), t_bad=1.0))
    with pytest.raises(ZeroDivisionError):
        st.advance_to(3.0)


def test_missing_overrides_and_bad_construction(params, circle):
    pt = at.ReferenceGenerator(params, circle).at(0.0)
    state = [pt.x, pt.y, pt.psi, pt.u, pt.v, pt.r]
    with pytest.raises(TypeError, match="Controller is abstract"):
        at.Controller(params)

    class NoLaw(at.Controller):
        pass

    with pytest.raises(NotImplementedError, match=r"NoLaw\.unlimited_forces is not defined"):
        NoLaw(params).forces(state, pt)
    with pytest.raises(NotImplementedError, match="NoLaw.unlimited_forces"):
        at.simulate(params, circle, NoLaw(params), t_end=1.0, dt=0.5)

    class NoDerivatives(at.Controller):
        def unlimited_forces(self, state, ref_point, controller_state=None):
            return (0.0, 0.0)

    ctrl = NoDerivatives(params, state_names=("a", "b"))
    np.testing.assert_array_equal(ctrl.initial_state(state, pt), [0.0, 0.0])  # default zeros
    with pytest.raises(NotImplementedError, match=r"NoDerivatives\.state_derivatives"):
        at.simulate(params, circle, ctrl, t_end=1.0, dt=0.5)
    for kwargs, name in [(dict(F_u_max=0.0), "F_u_max"), (dict(F_r_max=-1.0), "F_r_max"),
                         (dict(state_names="tau"), "state_names"),
                         (dict(state_names=("a", "a")), "state_names"),
                         (dict(state_names=("a", "")), "state_names"),
                         (dict(state_names=("a", 3)), "state_names")]:
        with pytest.raises(ValueError, match=name):
            NoDerivatives(params, **kwargs)
    with pytest.raises(ValueError, match="m11, m22"):
        NoDerivatives(at.VehicleParams(m11=300.0, m22=265.0))
    with pytest.raises(AttributeError):
        ctrl.state_names = ("c",)


def test_inline_temporary_stays_alive(params, circle):
    """(e) A controller created inline and handed to C++ keeps its Python overrides while
    C++ holds it; it is released with the Stepper."""
    st = at.Stepper(params, circle, PyLookAhead(params, 25.0, 5.0), initial_error=(0.5, 1.0, 1.0))
    gc.collect()
    st.advance_to(50.0)
    ref = at.simulate(params, circle, at.InverseDynamicsController(params, 25.0, 5.0),
                      t_end=50.0, dt=50.0, initial_error=(0.5, 1.0, 1.0))
    np.testing.assert_allclose(st.state, [ref.x[-1], ref.y[-1], ref.psi[-1], ref.u[-1],
                                          ref.v[-1], ref.r[-1]], rtol=0, atol=1e-6)
    assert isinstance(st.controller, PyLookAhead) and st.controller.lookahead == 1.0
    res = at.Scenario(params, circle, PyLookAhead(params, 25.0, 5.0), t_end=10.0, dt=1.0).run()
    assert res.t[-1] == 10.0
    import weakref
    held = PyLookAhead(params, 25.0, 5.0)
    alive = weakref.ref(held)
    st = at.Stepper(params, circle, held)
    del held
    gc.collect()
    assert alive() is not None
    del st
    gc.collect()
    assert alive() is None


def test_compare_rows_equal_metrics_of_the_same_run(params):
    """(f) A Python controller in the comparison table: its row is auvtrack.metrics of the
    same run."""
    mission = at.comparison.default_missions()[0]
    condition = at.comparison.default_conditions()[0]

    def mine(params, path, context):
        return PyLookAhead(params, at.missions.KP, at.missions.KD, **context.limits)

    study = at.comparison.study({"mine": mine, "custom": lambda p, path: at.CustomController(
        p, lookahead_law(p, at.missions.KP, at.missions.KD), **at.comparison.LIMITS)},
        scenarios=[mission], conditions=[condition], quick=True)
    table = study.table
    assert list(table["controller"]) == ["mine", "custom"] and set(table["status"]) == {"ok"}
    result = study.results[("mine", table["scenario"][0])]
    expected = at.metrics(result, window=(mission.t_end / 2, mission.t_end))
    for key, value in expected.items():
        assert table[key][0] == pytest.approx(value, rel=1e-12, nan_ok=True), key
    again = at.simulate(at.comparison.plant_params(params, condition.mismatch), mission.path,
                        mine(params, mission.path,
                             at.comparison.Context(mission, mission.U_d, **at.comparison.LIMITS)),
                        mission.t_end, table["dt"][0], initial_error=mission.initial_error,
                        current=condition.current)
    assert at.metrics(again, window=(mission.t_end / 2, mission.t_end)) == pytest.approx(
        expected, nan_ok=True)
    # the function form gives the same numbers
    for key in ("path_error_rms", "e_L_max", "F_u_sq_int"):
        assert table[key][1] == pytest.approx(table[key][0], rel=1e-6)


def test_pickle_round_trip(params, circle):
    """(g) A Python subclass pickles: its class, params, limits, state names and attributes."""
    for ctrl in (PILookAhead(params, 1.0, 2.0, 0.2, z0=(0.3, -0.1), F_u_max=200.0),
                 PyLookAhead(params, (25.0, 16.0), 5.0, lookahead=0.5, F_r_max=50.0),
                 at.CustomController(params, lookahead_law(params), F_u_max=100.0)):
        copy = pickle.loads(pickle.dumps(ctrl))
        assert type(copy) is type(ctrl) and copy is not ctrl
        assert (copy.params, copy.F_u_max, copy.F_r_max, copy.state_names) == (
            ctrl.params, ctrl.F_u_max, ctrl.F_r_max, ctrl.state_names)
        pt = at.ReferenceGenerator(params, circle).at(5.0)
        state = [pt.x + 0.2, pt.y, pt.psi, pt.u, pt.v, pt.r]
        xc = [0.1, 0.2] if ctrl.state_size else None
        assert copy.forces(state, pt, xc) == ctrl.forces(state, pt, xc)
    lambda_ctrl = at.CustomController(params, lambda s, pt: (0.0, 0.0))
    with pytest.raises((pickle.PicklingError, AttributeError)):
        pickle.dumps(lambda_ctrl)


def test_two_threads_with_python_controllers(params, circle):
    """(h) Two threads simulating with Python controllers (one shared, one each) finish
    with the single-threaded results: no deadlock, no interference."""
    shared = PyLookAhead(params, 25.0, 5.0)
    expected = at.simulate(params, circle, shared, **RUN)
    results, errors = {}, []

    def work(key, ctrl):
        try:
            results[key] = at.simulate(params, circle, ctrl, **RUN)
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k, c)) for k, c in
               [("a", shared), ("b", shared), ("c", PILookAhead(params, 1.0, 2.0, 0.0))]]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120.0)
    assert not any(t.is_alive() for t in threads) and not errors
    for key in ("a", "b"):
        assert_same_run(results[key], expected)
