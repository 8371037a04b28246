"""FMU call sequences: random sequences of fmi2 calls in arbitrary order, with legal and
illegal arguments, through fmpy's low-level API (hypothesis with a fixed seed and a
bounded number of examples, so the time is predictable).

Every call must return fmi2OK/fmi2Warning, or fmi2Discard/fmi2Error with a message
logged by that call; never fmi2Fatal, a crash or a hang. Every value handed out with
fmi2OK (fmi2GetReal, fmi2GetDerivatives, fmi2GetContinuousStates) is finite. The
search of one FMU runs in a child process (a crash names the last sequence started).
"""

from __future__ import annotations

import math

import pytest
from fmu_robustness import (
    FMI2_DISCARD,
    FMI2_ERROR,
    FMI2_OK,
    FMI2_WARNING,
    Fmu,
    all_finite,
    child_main,
    emit,
    run_child,
    started,
)

KINDS = [("AUVClosedLoop", "CoSimulation"), ("AUVPlant", "CoSimulation"),
         ("AUVPlant", "ModelExchange"), ("AUVTracker", "CoSimulation")]
EXAMPLES = 60
VALUES = [0.0, 1.0, -1.0, 0.1, 25.0, 300.0, 1e308, -1e308, 1e-308, math.nan, math.inf]


def _operations(kind):
    from hypothesis import strategies as st
    value = st.sampled_from(VALUES)
    common = [
        st.tuples(st.just("setup"), st.sampled_from([None, 1e-8, -1.0]),
                  st.sampled_from([0.0, 1.0, math.nan]), st.sampled_from([None, 5.0, -1.0])),
        st.tuples(st.just("enter_init")), st.tuples(st.just("exit_init")),
        st.tuples(st.just("terminate")), st.tuples(st.just("reset")),
        st.tuples(st.just("get"), st.lists(st.integers(0, 80), max_size=4)),
        st.tuples(st.just("set"), st.integers(0, 80), value),
        st.tuples(st.just("set_int"), st.integers(0, 80), st.sampled_from([-1, 0, 1, 2, 7])),
        st.tuples(st.just("save")), st.tuples(st.just("restore")),
        st.tuples(st.just("serialize")), st.tuples(st.just("free_state")),
        st.tuples(st.just("logging"), st.booleans()),
    ]
    if kind == "CoSimulation":
        common += [
            st.tuples(st.just("step"), st.sampled_from([0.1, 0.5, 0.0, -0.1, math.nan]),
                      st.booleans()),
            st.tuples(st.just("status")),
        ]
    else:
        common += [
            st.tuples(st.just("time"), value), st.tuples(st.just("states"), value,
                                                          st.integers(0, 5)),
            st.tuples(st.just("derivatives")), st.tuples(st.just("continuous")),
            st.tuples(st.just("event")), st.tuples(st.just("discrete")),
            st.tuples(st.just("ct_mode")), st.tuples(st.just("nominals")),
        ]
    return st.lists(st.one_of(common), min_size=1, max_size=25)


def _apply(inst: Fmu, op, saved: list):
    """Performs one operation; returns (status, values handed out or None)."""
    f, name = inst.fmu, op[0]
    if name == "setup":
        return inst.call(f.setupExperiment, op[1], op[2], op[3])[0], None
    if name == "enter_init":
        return inst.call(f.enterInitializationMode)[0], None
    if name == "exit_init":
        return inst.call(f.exitInitializationMode)[0], None
    if name == "terminate":
        return inst.call(f.terminate)[0], None
    if name == "reset":
        return inst.call(f.reset)[0], None
    if name == "get":
        return inst.call(f.getReal, op[1])
    if name == "set":
        return inst.call(f.setReal, [op[1]], [op[2]])[0], None
    if name == "set_int":
        return inst.call(f.setInteger, [op[1]], [op[2]])[0], None
    if name == "save":
        status, state = inst.call(f.getFMUstate)
        if status == FMI2_OK:
            saved.append(state)
        return status, None
    if name == "restore":
        return (inst.call(f.setFMUstate, saved[-1])[0] if saved else FMI2_OK), None
    if name == "serialize":
        if not saved:
            return FMI2_OK, None
        status, data = inst.call(f.serializeFMUstate, saved[-1])
        if status == FMI2_OK:
            status, state = inst.deserialize(data)
            if status == FMI2_OK:
                saved.append(state)
        return status, None
    if name == "free_state":
        return (inst.call(f.freeFMUstate, saved.pop())[0] if saved else FMI2_OK), None
    if name == "logging":
        return inst.call(f.setDebugLogging, op[1], ["logCalls", "logSolver"])[0], None
    if name == "step":
        ts, t = inst.call(f.getRealStatus, 2)
        current = t if (ts == FMI2_OK and op[2]) else 0.0
        return inst.call(f.doStep, current, op[1])[0], None
    if name == "status":
        return inst.call(f.getRealStatus, 2)
    if name == "time":
        return inst.call(f.setTime, op[1])[0], None
    if name == "states":
        x = [0.5, 11.0, 1.0, 0.0, 0.0, 0.0]
        x[op[2]] = op[1]
        return inst.set_states(x), None
    if name == "derivatives":
        return inst.vector(f.getDerivatives, inst.nx)
    if name == "continuous":
        return inst.vector(f.getContinuousStates, inst.nx)
    if name == "nominals":
        return inst.vector(f.getNominalsOfContinuousStates, inst.nx)
    if name == "event":
        return inst.call(f.enterEventMode)[0], None
    if name == "discrete":
        return inst.call(f.newDiscreteStates)[0], None
    if name == "ct_mode":
        return inst.call(f.enterContinuousTimeMode)[0], None
    raise AssertionError(name)


def call_sequences(name: str, kind: str, examples: int) -> None:
    from hypothesis import HealthCheck, given, settings
    inst = Fmu(name, kind)
    count = [0]

    @settings(derandomize=True, max_examples=examples, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(_operations(kind))
    def sequence(ops):
        count[0] += 1
        started(repr(ops))
        saved: list = []
        assert inst.call(inst.fmu.reset)[0] == FMI2_OK, inst.messages[-3:]
        for op in ops:
            n0 = len(inst.messages)
            status, values = _apply(inst, op, saved)
            assert status in (FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR), (op, status)
            if status in (FMI2_DISCARD, FMI2_ERROR, FMI2_WARNING):
                assert len(inst.messages) > n0, (op, status, "no message logged")
            if status == FMI2_OK and values is not None:
                assert all_finite(values), (op, list(values))
        for state in saved:
            inst.call(inst.fmu.freeFMUstate, state)

    sequence()
    emit({"case": "done", "examples": count[0]})


@pytest.mark.parametrize("name,kind", KINDS, ids=[f"{n}-{k}" for n, k in KINDS])
def test_random_call_sequences(name, kind):
    records = run_child(__file__, "call_sequences",
                        dict(name=name, kind=kind, examples=EXAMPLES), timeout=300)
    assert records == [{"case": "done", "examples": EXAMPLES}]


if __name__ == "__main__":
    child_main(globals())
