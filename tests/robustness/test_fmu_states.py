"""Crafted FMU states and bad values: fmi2DeSerializeFMUstate on truncated bytes,
oversized and wrapping counts, wrong magic or GUID, NaN/inf and out-of-range numbers,
random bytes; fmi2SetReal with non-finite inputs; fmi2SetContinuousStates and
fmi2SetTime with non-finite values (AUVPlant, model exchange).

Each refused call must be an fmi2Error with a logged message naming the call, and leave
the instance exactly as it was: the test compares it, value for value, with a twin
instance that never saw the bad call, also after stepping both on. An accepted state
must give finite values and step on (or fail cleanly). The cases of one FMU run in a
child process (a crash is a failure naming the case).

The serialized layout the crafted cases edit (little-endian): 8 bytes magic, 40 bytes
GUID, a uint64 count, then that many doubles: format version, mode, startTime,
toleranceDefined, tolerance, stopTimeDefined, stopTime, the number of variables, one
value per variable (by value reference; 0 for a String), then for each String variable
(AUVClosedLoop's and AUVTracker's `waypoints`) its length in bytes and the bytes packed
six to a number (first byte lowest), the model flag, and with a model the count of the
model's numbers and the numbers (time first).
"""

from __future__ import annotations

import math
import struct

import pytest
from fmu_robustness import (
    FMI2_ERROR,
    FMI2_OK,
    Fmu,
    all_finite,
    child_main,
    clean_failure,
    emit,
    run_child,
    started,
)

HEAD = 56  # magic, GUID, count
KINDS = [("AUVClosedLoop", "CoSimulation"), ("AUVPlant", "CoSimulation"),
         ("AUVPlant", "ModelExchange"), ("AUVTracker", "CoSimulation")]
START = {"AUVPlant": dict(F_u=30.0, F_r=-1.0)}
H = 0.1


def _pair(name, kind):
    """Two instances at t = 1 s, identical by construction."""
    pair = []
    for _ in range(2):
        inst = Fmu(name, kind)
        assert inst.initialize(START.get(name)) == FMI2_OK, inst.messages
        for k in range(10):
            assert inst.advance(k * H, H)[0] == FMI2_OK, inst.messages
        pair.append(inst)
    return pair


def _same(a, b) -> bool:
    sa, va = a.get_all()
    sb, vb = b.get_all()
    same = sa == sb == FMI2_OK and list(va) == list(vb)
    if a.kind == "ModelExchange":
        same = same and list(a.vector(a.fmu.getContinuousStates, a.nx)[1]) == list(
            b.vector(b.fmu.getContinuousStates, b.nx)[1])
    return same


def _steps_on_identically(a, b, t0=1.0, n=5) -> bool:
    for k in range(n):
        ra, rb = a.advance(t0 + k * H, H), b.advance(t0 + k * H, H)
        if ra[0] != FMI2_OK or rb[0] != FMI2_OK or list(ra[1]) != list(rb[1]):
            return False
    return True


def _pack(numbers, count=None) -> bytes:
    return struct.pack(f"<Q{len(numbers)}d", len(numbers) if count is None else count,
                       *numbers)


def _crafted(data: bytes, inst: Fmu):
    """(label, bytes, must_refuse) cases from a valid serialized state `data`."""
    prefix, numbers = data[:HEAD - 8], list(struct.unpack(f"<{(len(data) - HEAD) // 8}d",
                                                          data[HEAD:]))
    n_vars = int(numbers[7])
    assert n_vars == len(inst.md.modelVariables)
    flag_at = 8 + n_vars  # after the String parameters
    strings = []  # (position of the length, length)
    for v in inst.md.modelVariables:
        if v.type == "String":
            strings.append((flag_at, int(numbers[flag_at])))
            flag_at += 1 + -(-strings[-1][1] // 6)
    calculated = {8 + v.valueReference for v in inst.md.modelVariables
                  if v.causality in ("output", "local")}
    cases = [("valid", data, False)]
    # lengths and counts
    for cut in (0, 1, 8, 47, 48, 55, 56, 57, len(data) - 8, len(data) - 1):
        cases.append((f"truncated to {cut} bytes", data[:cut], True))
    cases.append(("one byte more", data + b"\0", True))
    cases.append(("one number more", data + struct.pack("<d", 0.0), True))
    for count in (2 ** 61, 2 ** 64 - 1, 2 ** 63, len(numbers) + 1, len(numbers) - 1, 0):
        cases.append((f"count {count}, 56 bytes", prefix + struct.pack("<Q", count), True))
        cases.append((f"count {count}, full payload",
                      prefix + _pack(numbers, count), count != len(numbers)))
    cases.append(("count 2^61 with 2^61*8 wrapping to the payload size",
                  prefix + _pack(numbers, 2 ** 61 + len(numbers)), True))
    cases.append(("wrong magic", b"X" + data[1:], True))
    cases.append(("wrong GUID", data[:9] + bytes([data[9] ^ 1]) + data[10:], True))
    cases.append(("empty numbers", prefix + _pack([]), True))
    # every number non-finite in turn (outputs are recomputed: they may be accepted)
    for i in range(len(numbers)):
        for bad in (math.nan, math.inf, -math.inf):
            edited = numbers.copy()
            edited[i] = bad
            cases.append((f"number {i} = {bad}", prefix + _pack(edited), i not in calculated))
    # finite but out of range
    def edit(label, must_refuse=True, **at):
        edited = numbers.copy()
        for i, value in at.items():
            edited[int(i[1:])] = value
        cases.append((label, prefix + _pack(edited), must_refuse))

    edit("format version 2", p0=2.0)
    for mode in (0.0, 3.0, 512.0, 1e300, -16.0, 16.5):
        edit(f"mode {mode}", p1=mode)
    other_kind_mode = 4.0 if inst.kind == "CoSimulation" else 16.0  # EventMode / StepComplete
    edit("a mode of the other interface type", p1=other_kind_mode)
    edit("toleranceDefined 0.5", p3=0.5)
    edit("tolerance defined and negative", p3=1.0, p4=-1e-8)
    edit("stopTime defined before startTime", p5=1.0, p6=-1.0)
    edit("variable count + 1", p7=n_vars + 1.0)
    edit("model flag 2", **{f"p{flag_at}": 2.0})
    edit("no model flag in a stepping state", **{f"p{flag_at}": 0.0})
    edit("model count + 1", **{f"p{flag_at + 1}": numbers[flag_at + 1] + 1})
    edit("model count 2^61", **{f"p{flag_at + 1}": 2.0 ** 61})
    time_at = flag_at + 2
    if inst.kind == "CoSimulation":
        edit("time before startTime", **{f"p{time_at}": -1.0})
        edit("time after stopTime", p5=1.0, p6=0.5)
    for at_length, length in strings:
        first = at_length + 1
        edit("string length + 1", **{f"p{at_length}": length + 1.0})
        edit("string length - 1", **{f"p{at_length}": length - 1.0})
        edit("string length 2^61", **{f"p{at_length}": 2.0 ** 61})
        edit("string length -1", **{f"p{at_length}": -1.0})
        edit("string length 0.5", **{f"p{at_length}": 0.5})
        edit("string bytes 2^48", **{f"p{first}": 2.0 ** 48})
        edit("string bytes -1", **{f"p{first}": -1.0})
        edit("string bytes 0.5", **{f"p{first}": 0.5})
        edit("string with a NUL byte", **{f"p{first}": numbers[first] - numbers[first] % 256})
        edit("string slot among the values not 0", **{f"p{8 + inst.vr('waypoints')}": 1.0})
    for pname, bad in (("m11", -1.0), ("m33", 0.0), ("Xu", -5.0), ("atol", 0.0),
                       ("path_type", 7.0), ("path_type", 0.5), ("controller", 1e10),
                       ("path_rate", 0.0), ("kp", -1.0), ("lookahead", 0.0)):
        if pname in inst.vars:
            if pname == "atol" and inst.kind == "ModelExchange":
                continue  # the solver parameters are not used in model exchange
            edit(f"{pname} = {bad}", **{f"p{8 + inst.vr(pname)}": bad})
    return cases, numbers


def _random_cases(data: bytes, numbers, seed: int = 20240609, n: int = 120):
    import numpy as np
    rng = np.random.RandomState(seed)
    prefix = data[:HEAD - 8]
    specials = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -1.0, 1e-308, 7.0,
                2.0 ** 31, 2.0 ** 53, 0.5]
    cases = []
    for k in range(n):
        raw = rng.bytes(int(rng.randint(0, 2 * len(data))))
        cases.append((f"random bytes {k}", raw, False))
        cases.append((f"random bytes after the header {k}",
                      prefix + struct.pack("<Q", (len(raw) // 8)) + raw[:len(raw) // 8 * 8],
                      False))
        edited = list(numbers)
        for _ in range(int(rng.randint(1, 4))):
            edited[int(rng.randint(0, len(edited)))] = specials[int(rng.randint(len(specials)))]
        cases.append((f"perturbed valid state {k}", prefix + _pack(edited), False))
    return cases


def _probe_accepted(probe: Fmu, state) -> dict:
    """An accepted state set into `probe`: finite values, a step on that is finite or a
    clean failure."""
    n0 = len(probe.messages)
    status = probe.call(probe.fmu.setFMUstate, state)[0]
    if status != FMI2_OK:
        return {"set": status, "clean": clean_failure(probe, status, n0)}
    n0 = len(probe.messages)
    got, values = probe.get_all()
    if got != FMI2_OK:
        return {"set": status, "get": got, "clean": clean_failure(probe, got, n0)}
    if not all_finite(values):
        return {"set": status, "get": got, "finite": False}
    t = 0.0
    if probe.kind == "CoSimulation":
        ts, tv = probe.call(probe.fmu.getRealStatus, 2)  # fmi2LastSuccessfulTime
        t = tv if ts == FMI2_OK else 0.0
    n0 = len(probe.messages)
    step, values = probe.advance(t, H)
    ok = (step == FMI2_OK and all_finite(values)) or clean_failure(probe, step, n0)
    return {"set": status, "get": got, "finite": True, "step": step, "clean": ok}


def crafted_states(name: str, kind: str) -> None:
    inst, twin = _pair(name, kind)
    probe = _pair(name, kind)[0]
    state = inst.fmu.getFMUstate()
    data = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    cases, numbers = _crafted(data, inst)
    cases += _random_cases(data, numbers)
    for label, blob, must_refuse in cases:
        started(label)
        n0 = len(inst.messages)
        status, st = inst.deserialize(blob)
        record = {"case": label, "must_refuse": must_refuse, "status": status,
                  "message": inst.messages[-1][1] if len(inst.messages) > n0 else "",
                  "unchanged": _same(inst, twin)}
        if status == FMI2_OK:
            record["accepted"] = _probe_accepted(probe, st)
            inst.fmu.freeFMUstate(st)
        emit(record)
    emit({"case": "steps on identically", "ok": _steps_on_identically(inst, twin)})


def bad_values(name: str, kind: str) -> None:
    inst, twin = _pair(name, kind)
    inputs = [v.name for v in inst.md.modelVariables if v.causality == "input"]
    for var in inputs:
        for bad in (math.nan, math.inf, -math.inf):
            label = f"fmi2SetReal {var} = {bad}"
            started(label)
            n0 = len(inst.messages)
            status = inst.set(var, bad)
            emit({"case": label, "variable": var, "status": status,
                  "message": inst.messages[-1][1] if len(inst.messages) > n0 else "",
                  "unchanged": _same(inst, twin)})
    if kind == "ModelExchange":
        _, x = inst.vector(inst.fmu.getContinuousStates, inst.nx)
        names = ["x", "y", "psi", "u_r", "v_r", "r"]  # the relative state
        for i in range(inst.nx):
            for bad in (math.nan, math.inf, -math.inf):
                label = f"fmi2SetContinuousStates {names[i]} = {bad}"
                started(label)
                y = x.copy()
                y[i] = bad
                n0 = len(inst.messages)
                status = inst.set_states(y)
                emit({"case": label, "variable": names[i], "status": status,
                      "message": inst.messages[-1][1] if len(inst.messages) > n0 else "",
                      "unchanged": _same(inst, twin)})
        for bad in (math.nan, math.inf):
            label = f"fmi2SetTime {bad}"
            started(label)
            n0 = len(inst.messages)
            status = inst.call(inst.fmu.setTime, bad)[0]
            emit({"case": label, "variable": "time", "status": status,
                  "message": inst.messages[-1][1] if len(inst.messages) > n0 else "",
                  "unchanged": _same(inst, twin)})
    emit({"case": "steps on identically", "ok": _steps_on_identically(inst, twin)})


def _ids(kinds):
    return [f"{n}-{k}" for n, k in kinds]


@pytest.mark.parametrize("name,kind", KINDS, ids=_ids(KINDS))
def test_crafted_serialized_states(name, kind):
    records = run_child(__file__, "crafted_states", dict(name=name, kind=kind))
    *cases, last = records
    assert last == {"case": "steps on identically", "ok": True}
    assert len(cases) > 400
    bad = []
    for r in cases:
        if r["case"] == "valid":
            ok = r["status"] == FMI2_OK and r["accepted"].get("clean")
        elif r["status"] == FMI2_OK:
            # accepted: only where it may be, and then finite and stepping on
            ok = not r["must_refuse"] and r["accepted"].get("clean", False)
        else:
            ok = (r["status"] == FMI2_ERROR and r["unchanged"]
                  and r["message"].startswith("fmi2DeSerializeFMUstate: "))
        if not ok:
            bad.append(r)
    assert not bad, bad[:5]
    refused = [r for r in cases if r["status"] != FMI2_OK]
    assert sum(r["must_refuse"] for r in cases) <= len(refused)
    wrap = next(r for r in cases if r["case"] == "count 2305843009213693952, 56 bytes")
    assert "declares 2305843009213693952 numbers" in wrap["message"], wrap
    assert "GUID" in next(r for r in cases if r["case"] == "wrong GUID")["message"]


@pytest.mark.parametrize("name,kind", KINDS, ids=_ids(KINDS))
def test_non_finite_values_are_refused_and_change_nothing(name, kind):
    records = run_child(__file__, "bad_values", dict(name=name, kind=kind))
    *cases, last = records
    assert last == {"case": "steps on identically", "ok": True}
    assert cases
    for r in cases:
        assert r["status"] == FMI2_ERROR and r["unchanged"], r
        assert r["variable"] in r["message"] and "finite" in r["message"], r


if __name__ == "__main__":
    child_main(globals())
