"""The GIL and Python callbacks: long C++ work releases the GIL, callbacks re-take it,
their exceptions come back as themselves, shared objects survive concurrent use."""

import gc
import sys
import threading
import time
import weakref

import numpy as np
import pytest

import auvtrack as at

LONG = 1000.0  # s of the paper scenario: a C++ call of some 40 ms


def python_progress_during(call, attempts=20):
    """How many iterations a Python loop in this thread makes while `call` runs in another
    thread. The switch interval is raised to 100 s, so the interpreter never forces a
    thread off the GIL during the test: the loop can only run while the other thread has
    released the GIL itself (and the loop releases it at every iteration by sleep(0), so
    the other thread can take it back). The count is therefore 0 if `call` holds the GIL
    throughout, and positive if it releases it: no timing is asserted. On a loaded machine
    this thread may not be scheduled during one call, so `call` is repeated (up to
    `attempts` times) until the loop has moved; a call holding the GIL stays at 0."""
    counter = [0]
    result = {"during": 0}
    done = threading.Event()

    def worker():
        try:
            for _ in range(attempts):
                before = counter[0]
                call()
                result["during"] = counter[0] - before
                if result["during"]:
                    break
        except BaseException as exc:  # pragma: no cover - reported below
            result["error"] = exc
        done.set()

    old = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    try:
        thread = threading.Thread(target=worker)
        thread.start()
        while not done.is_set():
            counter[0] += 1
            time.sleep(0)
        thread.join()
    finally:
        sys.setswitchinterval(old)
    if "error" in result:
        raise result["error"]
    return result["during"]


def test_simulate_releases_the_gil(paper_scenario):
    assert python_progress_during(lambda: paper_scenario.run(t_end=LONG)) > 0


def test_stepper_advance_releases_the_gil(paper_scenario):
    st = paper_scenario.stepper()
    assert python_progress_during(lambda: st.advance_to(st.time + LONG)) > 0
    assert st.time >= LONG


def test_reference_sample_releases_the_gil(params):
    gen = at.ReferenceGenerator(params, at.FigureEight(phase=0.3))
    assert python_progress_during(lambda: gen.sample(3000.0, 0.1)) > 0


def test_vehicle_simulate_releases_the_gil(params):
    t = np.linspace(0.0, 1000.0, 10001)
    veh = at.Vehicle(params)
    assert python_progress_during(
        lambda: veh.simulate([0, 0, 0, 0, 0, 0], t, 20.0 * np.sin(0.01 * t), 1.0)) > 0


def test_the_measure_detects_a_held_gil():
    """The helper itself: a C call that keeps the GIL (sorting a large list) shows no
    progress of the other thread, so a pass above is meaningful."""
    data = [float(x) for x in np.random.default_rng(0).random(300000)]
    assert python_progress_during(lambda: sorted(data), attempts=3) == 0


# ----------------------------------------------------------------- callback exceptions


class Boom(Exception):
    pass


_CIRCLE_TABLE = at.Circle().evaluate


def exploding_after(t_fail, table=_CIRCLE_TABLE):
    def fn(t):
        if t > t_fail:
            raise Boom(f"fn failed at t = {t}")
        return table(t)
    return fn


def test_custom_path_exception_propagates_from_simulate(params, lookahead):
    with pytest.raises(Boom, match="fn failed"):
        at.simulate(params, at.CustomPath(exploding_after(5.0)), lookahead, 20.0, 0.1)
    # and the library keeps working
    r = at.simulate(params, at.CustomPath(exploding_after(1e9)), lookahead, 5.0, 0.1)
    assert len(r) == 51


def test_custom_path_exception_at_construction(params, lookahead):
    with pytest.raises(Boom):
        at.simulate(params, at.CustomPath(exploding_after(-1.0)), lookahead, 20.0, 0.1)
    with pytest.raises(Boom):
        at.ReferenceGenerator(params, at.CustomPath(exploding_after(-1.0)))


def test_custom_path_exception_from_the_generator(params):
    gen = at.ReferenceGenerator(params, at.CustomPath(exploding_after(30.0)))
    assert gen.at(1.0).v_P == pytest.approx(0.1)
    with pytest.raises(Boom):
        gen.sample(60.0, 0.1)
    assert gen.at(1.0).v_P == pytest.approx(0.1)  # restarts from t0, still usable


def test_disturbance_exception_propagates(params, circle, lookahead):
    def disturbance(t):
        if t > 3.0:
            raise KeyError("no wind data")
        return (0.0, 0.0, 0.0)

    with pytest.raises(KeyError, match="no wind data"):
        at.simulate(params, circle, lookahead, 10.0, 0.1, disturbance=disturbance)
    with pytest.raises(KeyError):
        at.Vehicle(params).simulate([0] * 6, np.linspace(0, 10, 11), 1.0, 0.0,
                                    disturbance=disturbance)


def test_disturbance_returning_garbage(params, circle, lookahead):
    with pytest.raises(ValueError, match="disturbance"):
        at.simulate(params, circle, lookahead, 10.0, 0.1, disturbance=lambda t: None)


def test_stepper_survives_a_callback_exception(paper_scenario):
    fail = {"armed": False}

    def disturbance(t):
        if fail["armed"]:
            raise Boom("once")
        return (1.0, 0.0, 0.0)

    st = paper_scenario.replace(disturbance=disturbance).stepper()
    st.advance_to(10.0)
    snap = st.save()
    fail["armed"] = True
    with pytest.raises(Boom):
        st.advance_to(20.0)
    fail["armed"] = False
    st.restore(snap)
    st.advance_to(20.0)
    ref = paper_scenario.replace(disturbance=(1.0, 0.0, 0.0)).stepper()
    ref.advance_to(20.0)
    np.testing.assert_allclose(st.state, ref.state, rtol=1e-6, atol=1e-8)


def test_exception_in_a_worker_thread(params, lookahead):
    errors = []

    def run():
        try:
            at.simulate(params, at.CustomPath(exploding_after(2.0)), lookahead, 20.0, 0.1)
        except Boom as exc:
            errors.append(exc)

    threads = [threading.Thread(target=run) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=60)
    assert len(errors) == 4


# ----------------------------------------------------------------- concurrency


def test_concurrent_simulations_with_callbacks(paper_scenario):
    """Several threads run simulations with Python callbacks at once: each gets the
    result of its sequential run exactly (the core is stateless, the callbacks re-take the
    GIL)."""
    def scenario(k):
        return paper_scenario.replace(disturbance=lambda t, k=k: (k, 0.5 * k, 0.1 * k),
                                      path=at.CustomPath(at.Circle(radius=8.0 + k).evaluate))

    expected = [scenario(k).run(t_end=200.0) for k in range(4)]
    results = [None] * 4

    def run(k):
        results[k] = scenario(k).run(t_end=200.0)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
    for k in range(4):
        np.testing.assert_array_equal(results[k].state, expected[k].state)


def test_shared_stepper_from_two_threads_does_not_deadlock(paper_scenario):
    """Two threads advance one Stepper whose disturbance is a Python callable: each call
    releases the GIL, then takes the stepper's lock; a callback re-takes the GIL. Both
    finish, and the stepper ends where the furthest request took it."""
    st = paper_scenario.replace(disturbance=lambda t: (1.0, 0.0, 0.0)).stepper()

    def run(offset):
        for t in np.arange(1.0, 200.0, 2.0) + offset:
            try:
                st.advance_to(t)
            except ValueError:  # the other thread got further: t < time
                pass

    threads = [threading.Thread(target=run, args=(k,), daemon=True) for k in (0.0, 1.0)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=60)
    assert not any(th.is_alive() for th in threads), "deadlock"
    assert st.time == 200.0


def test_callables_are_released():
    """The C++ side drops its reference to a Python callable when the last object
    holding it goes (no leak, and the release takes the GIL)."""
    class Fn:
        def __call__(self, t):
            return at.Circle().evaluate(t)

    fn = Fn()
    ref = weakref.ref(fn)
    params = at.VehicleParams.paper()
    ctrl = at.InverseDynamicsController(params, 25.0, 5.0)
    path = at.CustomPath(fn)
    st = at.Stepper(params, path, ctrl, disturbance=lambda t: (0.0, 0.0, 0.0))
    st.advance_to(1.0)
    result = at.simulate(params, path, ctrl, 2.0, 0.1)
    # A result holds the run's models until its derived signals are computed (on first
    # read); then it releases them.
    _ = result.reference
    del fn, path
    gc.collect()
    assert ref() is not None  # the stepper still holds it
    holder = [st]
    del st
    threading.Thread(target=holder.clear).start()  # destroyed from another thread
    for _ in range(100):
        gc.collect()
        if ref() is None:
            break
        time.sleep(0.01)
    assert ref() is None
    assert len(result) == 21
