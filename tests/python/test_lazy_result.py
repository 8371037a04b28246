"""The derived signals of a simulate() result (forces, errors, disturbance, current, the
reference) are computed from the stored integrated states the first time one is read. They
must equal, bit for bit, what a Stepper advanced over the same grid gives at each point
(the per-point evaluation of the same models), for every controller type, a Python
controller, a callable disturbance, a current and a custom path; the first read is
computed once when two threads race for it; an error of that pass surfaces as the
exception the callback raised (and a later read tries again); pickles and copies hold
every signal."""

import copy
import math
import pickle
import threading

import numpy as np
import pytest

import auvtrack as at
from user_controllers import PILookAhead, PyLookAhead

PAPER = at.Scenario.paper()
PARAMS = PAPER.plant_params
T_END, DT = 20.0, 0.5
DERIVED = [n for n in at.SIGNALS if n not in ("t", "x", "y", "psi", "u", "v", "r", "u_r", "v_r")]


def circle_fn(t):
    th = 0.01 * t
    s, c = math.sin(th), math.cos(th)
    return [[10 * s, 0.1 * c, -0.001 * s, -1e-5 * c], [10 * c, -0.1 * s, -0.001 * c, 1e-5 * s]]


def gust(t):
    return (0.5 * math.sin(0.3 * t), -0.2, 0.05 * math.cos(0.1 * t))


CASES = {
    "look_ahead": dict(controller=PAPER.controller),
    "paper": dict(controller=at.PaperInverseDynamicsController(PARAMS, kp=25.0, kd=5.0)),
    "los": dict(controller=at.LOSController(PARAMS, at.Circle(), mode="ilos")),
    "adaptive": dict(controller=at.AdaptiveInverseDynamicsController(PARAMS, kp=1.0, kd=2.0)),
    "python": dict(controller=PyLookAhead(PARAMS, kp=25.0, kd=5.0)),
    "python_states": dict(controller=PILookAhead(PARAMS, kp=25.0, kd=5.0, ki=0.5)),
    "callable_disturbance": dict(controller=PAPER.controller, disturbance=gust),
    "inertial_current": dict(controller=PAPER.controller, disturbance=at.InertialForce(3.0, -1.0),
                             current=at.ConstantCurrent(0.1, 0.5), known_current="exact"),
    "custom_path": dict(controller=PAPER.controller, path=at.CustomPath(circle_fn)),
}


def run(case, **extra):
    kw = dict(CASES[case])
    kw.update(extra)
    path = kw.pop("path", at.Circle())
    controller = kw.pop("controller")
    return at.simulate(PARAMS, path, controller, T_END, DT, initial_error=(0.5, 1.0, 1.0), **kw), \
        dict(path=path, controller=controller, **kw)


def eager(res, args):
    """Every signal at every grid point from a Stepper stopped at t_end (the same run)."""
    kw = dict(args)
    st = at.Stepper(PARAMS, kw.pop("path"), kw.pop("controller"), initial_error=(0.5, 1.0, 1.0),
                    stop_time=T_END, **kw)
    out = {n: [] for n in DERIVED}
    out["state"], out["controller_state"] = [], {}
    ref = {n: [] for n in at.REFERENCE_SIGNALS}
    for t in res.t:
        st.advance_to(t)
        out["state"].append(st.state)
        for name, value in st.controller_state.items():
            out["controller_state"].setdefault(name, []).append(value)
        F_u, F_r = st.forces
        e = st.errors
        d = st.disturbance
        pt = st.reference
        vals = dict(F_u=F_u, F_r=F_r, X_ext=d[0], Y_ext=d[1], N_ext=d[2],
                    **dict(zip(("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e"), e)))
        cur = kw.get("current")
        vals["V_cx"], vals["V_cy"] = cur.velocity(t) if cur is not None else (0.0, 0.0)
        for n in DERIVED:
            out[n].append(vals[n])
        for n in at.REFERENCE_SIGNALS:
            ref[n].append(getattr(pt, n))
    return out, ref


@pytest.mark.parametrize("case", sorted(CASES))
def test_derived_signals_equal_the_per_point_evaluation(case):
    res, args = run(case)
    # Not computed yet, unless the run called Python code (then computed at once).
    python = case in ("python", "python_states", "callable_disturbance", "custom_path")
    assert ("_derived" in res.__dict__ and "F_u" not in res.__dict__) is not python
    signals, ref = eager(res, args)
    for n in DERIVED:
        np.testing.assert_array_equal(getattr(res, n), signals[n], err_msg=n)
    for n in at.REFERENCE_SIGNALS:
        np.testing.assert_array_equal(getattr(res.reference, n), ref[n], err_msg=n)
    assert "_derived" not in res.__dict__  # computed once, the run's models released
    # the stored states are those of the stepper too
    np.testing.assert_array_equal(res.state, signals["state"])
    assert list(res.controller_state) == list(signals["controller_state"])
    for name, values in signals["controller_state"].items():
        np.testing.assert_array_equal(res.controller_state[name], values, err_msg=name)


def test_every_attribute_table_and_metrics_unchanged_by_the_order_of_reads():
    first, _ = run("python_states")
    m_first = first.metrics()  # reads the derived signals first
    second, _ = run("python_states")
    df = second.to_dataframe()  # all columns at once
    for n in at.SIGNALS:
        np.testing.assert_array_equal(df[n].to_numpy(), getattr(first, n), err_msg=n)
    assert second.metrics() == pytest.approx(m_first, abs=0, rel=0, nan_ok=True)


def test_first_read_from_two_threads_computes_once():
    # Compiled models only (a run calling Python code is computed at once, below): the
    # two racing first reads get the same arrays, from one pass.
    res, _ = run("look_ahead", disturbance=(1.0, -2.0, 0.5))
    assert "_derived" in res.__dict__
    barrier = threading.Barrier(2)
    got = [None, None]

    def read(i):
        barrier.wait()
        got[i] = res.X_ext if i == 0 else res.reference

    threads = [threading.Thread(target=read, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert got[0] is res.X_ext and got[1] is res.reference
    np.testing.assert_array_equal(res.X_ext, np.full(len(res.t), 1.0))


def test_a_run_calling_python_code_has_its_signals_at_once():
    calls = []

    def counted(t):
        calls.append(t)
        return gust(t)

    res, _ = run("python", disturbance=counted)
    assert "_derived" not in res.__dict__  # computed before simulate() returned
    after_run = len(calls)
    assert calls[-len(res.t):] == list(res.t)  # the pass over the grid came last
    np.testing.assert_array_equal(res.X_ext, [gust(t)[0] for t in res.t])
    assert len(calls) == after_run  # reading calls nothing more


def test_an_error_of_the_derived_pass_surfaces_from_simulate():
    # The pass over the grid follows the integration: a disturbance that fails only there
    # (on its call after the integration's last) makes simulate() raise its error.
    calls = []

    def counting(t):
        calls.append(t)
        return gust(t)

    res, _ = run("look_ahead", disturbance=counting)
    in_integration = len(calls) - len(res.t)
    state = {"n": 0}

    def disturbance(t):
        state["n"] += 1
        if state["n"] > in_integration:
            raise ZeroDivisionError("disturbance failed")
        return gust(t)

    with pytest.raises(ZeroDivisionError, match="disturbance failed"):
        run("look_ahead", disturbance=disturbance)

    def non_finite(t):
        state["n"] += 1
        return (float("nan"), 0.0, 0.0) if state["n"] > in_integration else gust(t)

    state["n"] = 0
    with pytest.raises(ValueError, match="disturbance"):
        run("look_ahead", disturbance=non_finite)


def test_unknown_attributes_still_raise_attribute_error():
    res, _ = run("look_ahead")
    with pytest.raises(AttributeError, match="no_such_signal"):
        _ = res.no_such_signal
    assert not hasattr(res, "no_such_signal") and "_derived" in res.__dict__


@pytest.mark.parametrize("how", ["pickle", "copy", "deepcopy"])
def test_pickles_and_copies_hold_every_signal(how):
    res, _ = run("python_states", disturbance=gust)  # a local callable: not picklable itself
    expected, _ = run("python_states", disturbance=gust)
    clone = {"pickle": lambda r: pickle.loads(pickle.dumps(r)), "copy": copy.copy,
             "deepcopy": copy.deepcopy}[how](res)
    assert "_derived" not in clone.__dict__
    for n in at.SIGNALS:
        np.testing.assert_array_equal(getattr(clone, n), getattr(expected, n), err_msg=n)
    for n in at.REFERENCE_SIGNALS:
        np.testing.assert_array_equal(getattr(clone.reference, n), getattr(expected.reference, n))
    assert clone.controller_state.keys() == expected.controller_state.keys()
    assert clone.metrics() == pytest.approx(expected.metrics(), abs=0, rel=0, nan_ok=True)


@pytest.mark.parametrize("case", ["look_ahead", "python_states", "inertial_current", "los"])
def test_metrics_only_run_equals_the_metrics_of_the_stored_arrays(case):
    res, args = run(case)
    kw = dict(args)
    live = at._core.simulate_metrics(PARAMS, kw.pop("path"), kw.pop("controller"), T_END, DT,
                                     initial_error=(0.5, 1.0, 1.0), **kw)
    assert live == pytest.approx(res.metrics(), abs=0, rel=0, nan_ok=True)


def test_a_signal_assigned_before_the_first_read_is_kept():
    # Assigning a derived signal (or the reference) before any derived signal was read
    # must behave as for a plain attribute: a later first read of another derived
    # signal computes the rest and leaves the assigned values alone.
    res, _ = run("look_ahead")
    mine = np.full(len(res.t), 7.0)
    res.F_u = mine
    res.reference = "replaced"
    _ = res.psi_e  # the first read of a derived signal not assigned
    assert res.F_u is mine
    assert res.reference == "replaced"
    expected, _ = run("look_ahead")
    np.testing.assert_array_equal(res.F_r, expected.F_r)


def test_derived_signals_are_what_the_run_felt_even_if_a_python_callable_changes_later():
    # A callable disturbance reading mutable state (a common pattern: one function, a
    # parameter changed between runs). The plant felt X_ext = 1 N during the run; the
    # result must say so, whenever it is first read.
    amplitude = {"X": 1.0}

    def disturbance(t):
        return (amplitude["X"], 0.0, 0.0)

    res, _ = run("look_ahead", disturbance=disturbance)
    amplitude["X"] = 100.0  # e.g. set up the next run of a sweep
    np.testing.assert_array_equal(res.X_ext, np.ones(len(res.t)))


def test_a_read_result_is_freed_and_its_arrays_outlive_it():
    # Reading a derived signal must not tie the result's memory into a reference cycle
    # the garbage collector cannot see: the compiled object behind the derived arrays is
    # freed with the result, the arrays a caller kept stay valid.
    import gc
    import weakref

    res, _ = run("look_ahead")
    derived = weakref.ref(res._derived)
    kept = res.F_u
    expected = np.array(kept)
    del res
    gc.collect()
    assert derived() is None
    np.testing.assert_array_equal(kept, expected)
