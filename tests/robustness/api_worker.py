"""Worker of the Python API robustness tests (test_api_*.py): runs one group of
property-based checks (hypothesis, derandomized, bounded) in this process and reports on
stdout, one line per event:

    CASE <json: target, arguments>   before each call (the last one names a crash)
    FAIL <json: target, message>     a call ended badly (wrong exception type, non-finite
                                     result, ...)
    DONE <group>                     the group finished

A call passes with a finite result or with an exception of the documented types.
Run as ``python api_worker.py <group>``; the groups are the names in GROUPS."""

from __future__ import annotations

import copy
import json
import math
import pickle
import sys
import threading

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import auvtrack as at

P = at.VehicleParams()
CIRCLE = at.Circle()
LOOK_AHEAD = at.InverseDynamicsController(P, 25.0, 5.0)
PAPER = at.PaperInverseDynamicsController(P, 25.0, 5.0)
REF0 = at.ReferenceGenerator(P, CIRCLE).at(0.0)

#: Exceptions a call may end with: bad argument / wrong type, or the documented solver and
#: reference failures (RuntimeError subclasses of auvtrack).
CLEAN = (ValueError, TypeError, at.InfeasibleReferenceError, at.SolverError)
PURE = (ValueError, TypeError)

SETTINGS = settings(derandomize=True, max_examples=60, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck), print_blob=False)
SLOW = settings(SETTINGS, max_examples=25)

# Floats as a hostile user gives them: special values, huge, tiny, negative, zero.
SPECIAL = [0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308,
           5e-324, 1e154, 1e19, 1e15, 2.0**33, 0.5]
floats = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True))
junk = st.sampled_from(["a", None, [], [1.0], (1.0, 2.0, 3.0, 4.0, 5.0), {"x": 1}, b"x",
                        object(), np.zeros((2, 2)), 1j])
numbers = st.one_of(floats, junk)
def vectors(n):
    return st.one_of(st.lists(floats, min_size=n, max_size=n).map(tuple),
                     st.lists(floats, min_size=0, max_size=n + 2).map(tuple), junk)


def emit(kind, **payload):
    print(kind, json.dumps(payload, default=repr), flush=True)


def is_finite(value) -> bool:
    """A result is acceptable when every number it holds is finite."""
    if value is None or isinstance(value, (str, bool)):
        return True
    if isinstance(value, (int, float)):
        return math.isfinite(value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.isfinite(value).all())
    if isinstance(value, (tuple, list)):
        return all(is_finite(v) for v in value)
    if isinstance(value, dict):
        return all(is_finite(v) for v in value.values())
    if isinstance(value, at.ReferencePoint):
        return is_finite(value.to_dict())
    if hasattr(value, "__dict__"):
        return all(is_finite(v) for v in vars(value).values())
    return True


def check(target, fn, *args, allowed=CLEAN, **kwargs):
    """Call fn(*args, **kwargs): pass with a finite result or an allowed exception."""
    emit("CASE", target=target, args=[repr(a) for a in args],
         kwargs={k: repr(v) for k, v in kwargs.items()})
    try:
        result = fn(*args, **kwargs)
    except allowed:
        return None
    except BaseException as exc:  # noqa: BLE001 - every other outcome is the failure
        raise AssertionError(f"{target}: {type(exc).__name__}: {exc}") from None
    assert is_finite(result), f"{target} returned a non-finite result {result!r}"
    return result


# ------------------------------------------------------------------ groups

def group_paths():
    @SETTINGS
    @given(numbers, numbers, vectors(2), numbers)
    def periodic(a, rate, center, phase):
        for cls in (at.Circle, at.FigureEight):
            path = check(cls.__name__, cls, a, rate, center, phase)
            if path is not None:
                check(cls.__name__ + ".evaluate", path.evaluate, 1.0, allowed=PURE)

    @SETTINGS
    @given(vectors(2), numbers, numbers, numbers)
    def line(start, heading, speed, t):
        path = check("StraightLine", at.StraightLine, start, heading, speed)
        if path is not None:
            check("StraightLine.evaluate", path.evaluate, t, allowed=PURE)

    @SETTINGS
    @given(numbers)
    def evaluate(t):
        for path in (CIRCLE, at.FigureEight(), at.StraightLine()):
            check(type(path).__name__ + ".evaluate", path.evaluate, t, allowed=PURE)

    @SETTINGS
    @given(st.one_of(st.lists(floats, min_size=8, max_size=8).map(lambda v: [v[:4], v[4:]]),
                     vectors(8), junk), floats)
    def custom(table, t):
        path = at.CustomPath(lambda _t: table)
        check("CustomPath.evaluate", path.evaluate, t, allowed=PURE)

    return [periodic, line, evaluate, custom]


def group_vehicle():
    names = ["m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr"]

    @SETTINGS
    @given(st.sampled_from(names), numbers)
    def params(name, value):
        check("VehicleParams", at.VehicleParams, allowed=PURE, **{name: value})
        check("VehicleParams.replace", P.replace, allowed=PURE, **{name: value})

    @SETTINGS
    @given(st.sampled_from(["m", "Iz", "X_udot", "Y_vdot", "N_rdot", "Xu", "Nrr"]), numbers)
    def rigid(name, value):
        check("VehicleParams.from_rigid_body", at.VehicleParams.from_rigid_body,
              allowed=PURE, **{name: value})

    vehicle = at.Vehicle(P)

    @SETTINGS
    @given(vectors(6), numbers, numbers, vectors(3))
    def derivatives(state, F_u, F_r, dist):
        check("Vehicle.derivatives", vehicle.derivatives, state, F_u, F_r, dist, allowed=PURE)

    @SETTINGS
    @given(numbers, numbers, numbers, numbers, numbers)
    def inverse(u, v, r, ud, rd):
        check("Vehicle.inverse_dynamics", vehicle.inverse_dynamics, u, v, r, ud, rd,
              allowed=PURE)

    @SLOW
    @given(vectors(6), st.one_of(floats, vectors(3)), floats)
    def open_loop(state, F_u, t_end):
        grid = [0.0, 0.5, 1.0] if not math.isfinite(t_end) else [0.0, 0.5, t_end]
        check("Vehicle.simulate", vehicle.simulate, state, grid, F_u, 0.0)

    return [params, rigid, derivatives, inverse, open_loop]


def group_controllers():
    @SETTINGS
    @given(st.one_of(floats, vectors(2)), st.one_of(floats, vectors(2)), numbers, numbers,
           numbers)
    def look_ahead(kp, kd, lookahead, fu, fr):
        c = check("InverseDynamicsController", at.InverseDynamicsController, P, kp, kd,
                  lookahead, fu if isinstance(fu, float) and fu != 0.5 else None,
                  None if isinstance(fr, float) and fr != 1.0 else fr)
        if c is not None:
            check("InverseDynamicsController.forces", c.forces, (1.0, 11.0, 0.5, 0, 0, 0),
                  REF0, allowed=PURE)

    @SETTINGS
    @given(st.one_of(floats, vectors(3)), st.one_of(floats, vectors(3)))
    def paper(kp, kd):
        c = check("PaperInverseDynamicsController", at.PaperInverseDynamicsController, P, kp,
                  kd)
        if c is not None:
            check("PaperInverseDynamicsController.forces", c.forces,
                  (1.0, 11.0, 0.5, 0, 0, 0), REF0, allowed=PURE)

    fields = list(at.REFERENCE_SIGNALS)

    @SETTINGS
    @given(vectors(6), st.sampled_from(fields), numbers)
    def forces(state, field, value):
        ref = check("ReferencePoint", at.ReferencePoint, allowed=PURE,
                    **{**REF0.to_dict(), field: value})
        for c in (LOOK_AHEAD, PAPER):
            check(type(c).__name__ + ".forces", c.forces, state, ref or REF0, allowed=PURE)
        check("tracking_errors", at.tracking_errors, state, ref or REF0, allowed=PURE)

    @SETTINGS
    @given(numbers)
    def wrap(a):
        check("wrap_angle", at.wrap_angle, a, allowed=PURE)

    return [look_ahead, paper, forces, wrap]


def group_reference():
    @SLOW
    @given(st.sampled_from(["sideslip", "paper", "x", None]), st.one_of(st.none(), floats),
           st.one_of(st.none(), floats), floats, floats)
    def generator(formulation, gamma0, u_R0, t0, t):
        path = at.FigureEight(phase=0.3) if t0 == 0.5 else CIRCLE
        g = check("ReferenceGenerator", at.ReferenceGenerator, P, path, formulation, gamma0,
                  u_R0, t0 if abs(t0) < 1e3 or not math.isfinite(t0) else 0.0)
        if g is not None:
            check("ReferenceGenerator.at", g.at, t)

    gen = at.ReferenceGenerator(P, CIRCLE)

    @SLOW
    @given(floats, floats)
    def sample(t_end, dt):
        if math.isfinite(t_end) and math.isfinite(dt) and dt > 0 and t_end / dt > 2e4:
            dt = t_end / 2e4  # bounded work; the grid limit has its own cases below
        check("ReferenceGenerator.sample", gen.sample, t_end, dt)

    @SETTINGS
    @given(st.sampled_from([(1e7, 1e-6), (1e19, 1.0), (1e300, 1e-300), (5e9, 1e-3),
                            (1.0, 5e-324), (math.inf, 1.0), (10.0, math.nan)]))
    def grid_limit(args):
        for fn in (gen.sample,
                   lambda t_end, dt: at.simulate(P, CIRCLE, LOOK_AHEAD, t_end, dt)):
            check("grid", fn, *args, allowed=PURE)

    @SETTINGS
    @given(st.sampled_from([1e15, 1e300, 2.0**33, -1.0]))
    def precision(t):
        for path in (at.FigureEight(), at.StraightLine(), CIRCLE):
            g = at.ReferenceGenerator(P, path)
            emit("CASE", target="ReferenceGenerator.at precision", args=[repr(path), t])
            try:
                g.at(t)
            except ValueError as exc:
                assert t < 0 or "precision" in str(exc), str(exc)
            else:
                raise AssertionError(f"at({t}) of {path!r} returned")

    return [generator, sample, grid_limit, precision]


def group_simulate():
    @SLOW
    @given(st.one_of(st.none(), vectors(3), vectors(6)),
           st.one_of(st.sampled_from(["rest", "reference", "x", None]), vectors(3)),
           st.one_of(st.none(), vectors(6)), st.one_of(st.none(), vectors(3)),
           st.sampled_from([(5.0, 0.5), (1.0, 1.0), (0.0, 0.1), (5.0, -1.0), (math.nan, 1.0)]))
    def closed_loop(err, vel, state, dist, grid):
        check("simulate", at.simulate, P, CIRCLE, LOOK_AHEAD, *grid, initial_error=err,
              initial_velocity=vel, initial_state=state, disturbance=dist)

    @SLOW
    @given(numbers, numbers, st.one_of(st.none(), numbers, vectors(3)),
           st.sampled_from(["adams", "bdf", "x"]))
    def options(rtol, atol, err, method):
        check("simulate options", at.simulate, P, CIRCLE, LOOK_AHEAD, 2.0, 0.5,
              initial_error=err if not isinstance(err, float) else (err, 0.0, 0.0),
              rtol=rtol if rtol != 0.5 else 1e-8, atol=atol if atol != 0.5 else 1e-10,
              method=method)

    @SLOW
    @given(floats, vectors(3), st.sampled_from(["sideslip", "paper"]))
    def stepper(t, dist, formulation):
        s = at.Stepper(P, CIRCLE, LOOK_AHEAD, formulation=formulation)
        check("Stepper.set_disturbance", lambda: s.set_disturbance(*dist)
              if len(dist) == 3 else s.set_disturbance(dist))
        check("Stepper.advance_to", s.advance_to, t if abs(t) < 50 or not math.isfinite(t)
              else 5.0)
        for name in ("time", "state", "forces", "reference", "errors", "disturbance", "stats"):
            check("Stepper." + name, getattr, s, name)

    @SLOW
    @given(floats, vectors(8), vectors(3), st.sampled_from(["sideslip", "paper", None, "x"]))
    def restore(t, y, dist, formulation):
        snap = check("StepperSnapshot", at.StepperSnapshot, t, y, dist, formulation,
                     allowed=PURE)
        if snap is not None:
            s = at.Stepper(P, CIRCLE, LOOK_AHEAD)
            check("Stepper.restore", s.restore, snap)
            check("Stepper.advance_to", s.advance_to, s.time + 1.0)

    @SLOW
    @given(st.one_of(st.none(), numbers, vectors(3)), numbers, numbers)
    def scenario(err, t_end, dt):
        sc = check("Scenario", at.Scenario, P, CIRCLE, LOOK_AHEAD, t_end, dt,
                   initial_error=err, allowed=PURE)
        if sc is not None:
            check("Scenario.run", sc.run, min(sc.t_end, 5.0) if math.isfinite(sc.t_end)
                  else sc.t_end, max(sc.dt, 0.01) if sc.dt == sc.dt else sc.dt)

    return [closed_loop, options, stepper, restore, scenario]


def instances():
    """One initialised instance of every public class."""
    return [P, at.Vehicle(P), CIRCLE, at.FigureEight(), at.StraightLine(),
            at.CustomPath(at.Circle().evaluate), LOOK_AHEAD, PAPER, REF0,
            at.ReferenceGenerator(P, CIRCLE), at.Stepper(P, CIRCLE, LOOK_AHEAD),
            at.Stepper(P, CIRCLE, LOOK_AHEAD).save()]


def group_objects():
    objs = instances()

    @SETTINGS
    @given(st.sampled_from(objs), st.one_of(st.tuples(), st.tuples(numbers),
                                            st.lists(numbers, min_size=1, max_size=10).map(tuple),
                                            junk))
    def setstate(obj, state):
        cls = type(obj)
        emit("CASE", target=cls.__name__ + ".__setstate__", args=[repr(state)])
        fresh = cls.__new__(cls)
        if not hasattr(fresh, "__setstate__"):
            return  # not picklable (Stepper): nothing to feed
        try:
            fresh.__setstate__(state)
        except PURE:
            pass
        except BaseException as exc:  # noqa: BLE001
            raise AssertionError(f"{cls.__name__}.__setstate__({state!r}): "
                                 f"{type(exc).__name__}: {exc}") from None
        else:
            check(cls.__name__ + " repr after __setstate__", repr, fresh, allowed=PURE)

    @SETTINGS
    @given(st.sampled_from(objs), st.integers(0, 2), st.sampled_from(range(40)))
    def half_built(obj, how, k):
        cls = type(obj)
        own = {n for c in cls.__mro__ if c.__module__.startswith("auvtrack") for n in vars(c)}
        names = sorted(n for n in own if not n.startswith("__") or n in
                       ("__repr__", "__eq__", "__hash__", "__getstate__", "__reduce_ex__"))
        name = names[k % len(names)]
        fresh = cls.__new__(cls)
        emit("CASE", target=f"{cls.__name__}.__new__ then {name}", args=[how])
        try:
            attr = getattr(fresh, name)
            if callable(attr):
                attr(*([fresh] if name == "__eq__" else [2] if name == "__reduce_ex__"
                       else [1.0] * how))
            if how == 2:
                repr(fresh)
        except TypeError:
            return
        except ValueError:
            return
        # A static method or a class attribute needs no instance.
        assert isinstance(cls.__dict__.get(name), (staticmethod, classmethod, tuple, dict)) \
            or not callable(getattr(cls, name, None)) or name in ("paper", "from_rigid_body"), \
            f"{cls.__name__}.__new__(...).{name} did not raise TypeError"

    def round_trips():
        for obj in instances():
            for how in ("copy", "deepcopy", "pickle"):
                emit("CASE", target=f"{type(obj).__name__} {how}")
                try:
                    other = {"copy": copy.copy, "deepcopy": copy.deepcopy,
                             "pickle": lambda o: pickle.loads(pickle.dumps(o))}[how](obj)
                except TypeError:
                    assert isinstance(obj, at.Stepper), f"{type(obj).__name__} {how} refused"
                    continue
                assert repr(other).split(";")[0] == repr(obj).split(";")[0]

    return [setstate, half_built, round_trips]


def group_callbacks():
    def reentrant_stepper():
        box = {}

        def disturbance(t):
            _ = box["s"].time  # re-enters the stepper that calls it
            return (0.0, 0.0, 0.0)

        box["s"] = at.Stepper(P, CIRCLE, LOOK_AHEAD, disturbance=disturbance)
        emit("CASE", target="Stepper disturbance reading stepper.time")
        try:
            box["s"].advance_to(1.0)
        except RuntimeError as exc:
            assert "re-entrant" in str(exc), str(exc)
        else:
            raise AssertionError("re-entrant Stepper call returned")

    def reentrant_generator():
        box = {}

        def fn(t):
            if "g" in box:
                box["g"].at(0.5)
            return CIRCLE.evaluate(t)

        box["g"] = at.ReferenceGenerator(P, at.CustomPath(fn))
        for call in (lambda: box["g"].at(2.0), lambda: box["g"].sample(2.0, 0.5)):
            emit("CASE", target="CustomPath fn calling its ReferenceGenerator")
            try:
                call()
            except RuntimeError as exc:
                assert "re-entrant" in str(exc), str(exc)
            else:
                raise AssertionError("re-entrant ReferenceGenerator call returned")

    def other_object_in_callback():
        other = at.ReferenceGenerator(P, CIRCLE)
        s = at.Stepper(P, CIRCLE, LOOK_AHEAD,
                       disturbance=lambda t: (other.at(t).F_u * 0.0, 0.0, 0.0))
        emit("CASE", target="callback using another object")
        s.advance_to(2.0)
        assert math.isfinite(s.state[0])

    def threads():
        gen = at.ReferenceGenerator(P, at.FigureEight(phase=0.3))
        times = [0.5 * k for k in range(40)]
        expected = [at.ReferenceGenerator(P, at.FigureEight(phase=0.3)).at(t).psi for t in times]
        results, errors = {}, []

        def worker(k):
            try:
                for t in (times if k % 2 else times[::-1]):
                    results[(k, t)] = gen.at(t).psi
            except BaseException as exc:  # noqa: BLE001
                errors.append(exc)

        emit("CASE", target="threads sharing a ReferenceGenerator")
        ts = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
        for t in ts:
            t.start()
        for t in ts:
            t.join(60)
        assert not errors, errors
        for (k, t), psi in results.items():
            assert abs(psi - expected[times.index(t)]) <= 1e-6, (k, t)

    return [reentrant_stepper, reentrant_generator, other_object_in_callback, threads]


GROUPS = {"paths": group_paths, "vehicle": group_vehicle, "controllers": group_controllers,
          "reference": group_reference, "simulate": group_simulate,
          "objects": group_objects, "callbacks": group_callbacks}


def main(group: str) -> int:
    for test in GROUPS[group]():
        try:
            test()
        except BaseException as exc:  # noqa: BLE001 - reported, then the next check
            emit("FAIL", target=test.__name__, message=f"{type(exc).__name__}: {exc}"[:4000])
    print("DONE", group, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
