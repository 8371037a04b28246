"""Hostile review of controllers written in Python: what they return, their state names,
pickling and copying, snapshot checks, Ctrl-C, reference cycles."""

import copy
import gc
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time
import weakref

import numpy as np
import pytest

import auvtrack as at
from user_controllers import (
    BoundedPI,
    PILookAhead,
    PyLookAhead,
    SlotsLookAhead,
    SlotsLookAheadReduce,
    look_ahead_forces,
)

HERE = os.path.dirname(os.path.abspath(__file__))


class Returns(at.Controller):
    def __init__(self, params, value):
        super().__init__(params)
        self.value = value

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return self.value


@pytest.mark.parametrize("value", [("1", "2"), ("1.5", 2.0), np.array(["1", "2"]), (b"1", b"2")])
def test_strings_are_no_forces(params, circle, value):
    """numpy parses strings as numbers: returned strings were taken as forces (1 N, 2 N m)."""
    with pytest.raises(ValueError, match=r"Returns.unlimited_forces: must return 2 finite "
                                         r"numbers .* at t = 0 s"):
        at.simulate(params, circle, Returns(params, value), 1.0, 0.5)


def test_strings_are_no_numbers_in_arguments(params, circle):
    """The same conversion serves every numeric argument: a gain or a disturbance given as
    strings is a ValueError naming it (it was read as the number)."""
    with pytest.raises(ValueError, match="body: must be numeric"):
        at.Disturbance(("1", "2", "3"))
    with pytest.raises(ValueError, match="kp: must be numeric"):
        at.InverseDynamicsController(params, ("25", "25"), 5.0)
    with pytest.raises(ValueError, match="initial_error: must be numeric"):
        at.simulate(params, circle, at.InverseDynamicsController(params, 25.0, 5.0), 1.0, 0.5,
                    initial_error=("0.5", "1", "0"))
    # Scenario converts with float(), which parsed strings too
    ctrl = at.InverseDynamicsController(params, 25.0, 5.0)
    for field, value in (("initial_error", ("0.5", "1", "0")), ("disturbance", ("1", "2", "3")),
                         ("initial_velocity", (0.5, "0", 0.0)), ("initial_state", [b"1"] * 6)):
        with pytest.raises(ValueError, match=f"{field} must be a sequence of numbers"):
            at.Scenario(params, circle, ctrl, t_end=1.0, dt=0.5, **{field: value})


@pytest.mark.parametrize("value, expected", [
    ((np.float64(3.0), np.float32(-2.0)), (3.0, -2.0)),
    ([3, -2], (3.0, -2.0)),
    ((np.array(3.0), np.array(-2.0)), (3.0, -2.0)),
    (np.array([3.0, -2.0], dtype=object), (3.0, -2.0)),
])
def test_numeric_returns_are_forces(params, circle, value, expected):
    pt = at.ReferenceGenerator(params, circle).at(0.0)
    assert Returns(params, value).forces([pt.x, pt.y, pt.psi, pt.u, pt.v, pt.r], pt) == expected


class Named(at.Controller):
    def __init__(self, params, names):
        super().__init__(params, state_names=names)

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return (0.0, 0.0)

    def state_derivatives(self, state, ref_point, controller_state):
        return np.zeros(len(controller_state))


@pytest.mark.parametrize("names", [{"a", "b"}, frozenset({"a", "b"}), {"a": 0, "b": 1},
                                   iter(["a", "b"]), (n for n in "ab")])
def test_state_names_must_be_a_sequence(params, names):
    """A set gives its names in an order that changes between processes (str hashing), so a
    snapshot saved in one process could not be restored in another; an iterator is used up
    by the first reader. Both were accepted."""
    with pytest.raises(ValueError, match="state_names: must be a sequence of str"):
        Named(params, names)


def test_state_names_sequences(params):
    assert Named(params, ["a", "b"]).state_names == ("a", "b")
    assert Named(params, np.array(["a", "b"])).state_names == ("a", "b")


def test_slots_are_refused_by_pickle_and_deepcopy(params, circle):
    """A subclass keeping attributes in __slots__ pickled (and deep-copied) without them: the
    copy raised AttributeError at its first force evaluation. Now the copy is refused,
    naming the slots; a __reduce__ of the subclass's own is used as usual."""
    c = SlotsLookAhead(params, 25.0)
    for attempt in (lambda: pickle.dumps(c), lambda: copy.deepcopy(c)):
        with pytest.raises(TypeError, match=r"SlotsLookAhead cannot be pickled or copied: "
                                            r"its attributes in __slots__ \('kp',\)"):
            attempt()
    r = SlotsLookAheadReduce(params, 25.0)
    back = pickle.loads(pickle.dumps(r))
    assert type(back) is SlotsLookAheadReduce and back.kp == 25.0
    run = dict(t_end=20.0, dt=0.5, initial_error=(0.5, 1.0, 1.0))
    np.testing.assert_array_equal(at.simulate(params, circle, back, **run).x,
                                  at.simulate(params, circle, r, **run).x)


def test_python_check_state_refuses_a_restored_snapshot(params, circle):
    """A Python controller's check_state is called by restore() (as the adaptive
    controller's bounds are): a snapshot whose integrals exceed this instance's bound is
    a ValueError and the stepper stays where it was; within the bound it restores."""
    first = at.Stepper(params, circle, BoundedPI(params, 1.0, 2.0, 0.2, z_max=100.0),
                       initial_error=(0.5, 1.0, 1.0))
    first.advance_to(20.0)
    snap = first.save()
    z = np.abs(snap.controller)
    assert np.max(z) > 1e-3
    tight = at.Stepper(params, circle, BoundedPI(params, 1.0, 2.0, 0.2, z_max=0.5 * np.max(z)),
                       initial_error=(0.5, 1.0, 1.0))
    tight.advance_to(5.0)
    before = tight.state
    with pytest.raises(ValueError, match="outside"):
        tight.restore(snap)
    assert tight.time == 5.0
    np.testing.assert_array_equal(tight.state, before)
    loose = at.Stepper(params, circle, BoundedPI(params, 1.0, 2.0, 0.2, z_max=2 * np.max(z)))
    loose.restore(snap)
    assert loose.time == 20.0
    np.testing.assert_array_equal(list(loose.controller_state.values()), snap.controller)


def test_ctrl_c_during_a_python_controller(tmp_path):
    """SIGINT while simulate() runs a Python controller that sleeps in its law: the process
    ends with KeyboardInterrupt within seconds (no hang)."""
    script = tmp_path / "slow.py"
    script.write_text(textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {HERE!r})
        import auvtrack as at
        from user_controllers import look_ahead_forces
        P = at.VehicleParams.paper()
        class Slow(at.Controller):
            def unlimited_forces(self, s, pt, xc=None):
                time.sleep(0.005)
                return look_ahead_forces(P, s, pt, 25.0, 5.0, 1.0)
        print("running", flush=True)
        at.simulate(P, at.Circle(), Slow(P), t_end=1e5, dt=1.0)
        print("finished", flush=True)
    """))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "running"
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert "finished" not in out
    assert err.rstrip().endswith("KeyboardInterrupt"), err[-2000:]
    assert proc.returncode != 0


def test_two_steppers_share_one_stateful_python_controller(params, circle):
    """One PILookAhead in two Steppers, stepped in turn: each integrates its own states (a
    controller holds no state), equal to a Stepper of its own."""
    c = PILookAhead(params, 1.0, 2.0, 0.2)
    a = at.Stepper(params, circle, c, initial_error=(0.5, 1.0, 1.0))
    b = at.Stepper(params, circle, c, initial_error=(-0.5, 0.0, 0.3))
    for t in np.arange(1.0, 21.0):
        a.advance_to(t)
        b.advance_to(t)
    alone = at.Stepper(params, circle, PILookAhead(params, 1.0, 2.0, 0.2),
                       initial_error=(0.5, 1.0, 1.0))
    for t in np.arange(1.0, 21.0):
        alone.advance_to(t)
    assert a.controller_state == alone.controller_state
    assert a.controller_state != b.controller_state


def test_a_stepper_keeps_its_python_controller_alive(params, circle):
    st = at.Stepper(params, circle, PyLookAhead(params, 25.0, 5.0), initial_error=(0.5, 1.0, 1.0))
    gc.collect()
    st.advance_to(10.0)
    assert type(st.controller) is PyLookAhead and st.controller.kp[0] == 25.0


class HoldsItsStepper(at.Controller):
    def __init__(self, params):
        super().__init__(params)
        self.stepper = None

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return look_ahead_forces(self.params, state, ref_point, 25.0, 5.0, 1.0)


# A Python controller holding a Stepper that holds it is a reference cycle; the Stepper
# shows its controller to the garbage collector, which collects the pair.
def test_cycle_through_a_stepper_is_collected(params, circle):
    c = HoldsItsStepper(params)
    c.stepper = at.Stepper(params, circle, c)
    c.stepper.advance_to(1.0)
    ref = weakref.ref(c)
    del c
    gc.collect()
    assert ref() is None
