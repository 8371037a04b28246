"""Parameter ranges: every Real parameter of every FMU set, alone, to 0, negative, tiny,
huge, NaN and inf at instantiation. Each case must end in one of two ways:

- fmi2Error at fmi2ExitInitializationMode with one logged message that names the
  parameter (the constraint it violates, or the output it made non-finite with the
  values set away from their defaults), or
- a run of a few steps whose every returned value is finite; a step may still end in
  a clean fmi2Error with a message (CVODE failure, infeasible reference, a non-finite
  output detected), never fmi2Fatal, a crash or a hang.

The cases of one FMU run in a child process; a hang is bounded by its timeout.
"""

from __future__ import annotations

import math
from typing import Optional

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

VALUES = [0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 1e308, math.nan, math.inf, -math.inf]
KINDS = [("AUVClosedLoop", "CoSimulation"), ("AUVPlant", "CoSimulation"),
         ("AUVPlant", "ModelExchange"), ("AUVTracker", "CoSimulation")]
STEPS, H = 4, 0.25


#: AUVClosedLoop in a Gauss-Markov current known to the controller: the current_*
#: parameters are used only then (docs/fmu.md#ocean-currents).
GAUSS_MARKOV = dict(current_model=2, current_speed=0.05, current_direction=0.8,
                    current_gm_mu_speed=0.02, current_gm_sigma_speed=0.004,
                    current_gm_mu_direction=0.01, current_gm_sigma_direction=0.03,
                    current_seed=5, current_known=True)


def parameter_ranges(name: str, kind: str, base: Optional[dict] = None,
                     prefix: str = "") -> None:
    """Every Real parameter whose name starts with `prefix`, alone at each value, the
    others at their defaults updated by `base`."""
    inst = Fmu(name, kind)
    params = [v.name for v in inst.md.modelVariables
              if v.causality == "parameter" and v.type == "Real" and v.name.startswith(prefix)]
    for p in params:
        for value in VALUES:
            label = f"{p} = {value}"
            started(label)
            inst.call(inst.fmu.reset)
            n0 = len(inst.messages)
            status = inst.initialize(dict(base or {}, **{p: value}))
            record = {"case": label, "parameter": p, "init": status,
                      "messages": [m for _, m in inst.messages[n0:]]}
            if status == FMI2_OK:
                got, values = inst.get_all()
                record["finite"] = got == FMI2_OK and all_finite(values)
                record["steps"] = []
                for k in range(STEPS):
                    n0 = len(inst.messages)
                    step, values = inst.advance(k * H, H)
                    if step != FMI2_OK:
                        record["steps"].append(
                            {"status": step, "clean": clean_failure(inst, step, n0),
                             "message": inst.last_message()})
                        break
                    record["steps"].append({"status": step, "finite": all_finite(values)})
            emit(record)


RUNS = [(n, k, {}) for n, k in KINDS] + [
    ("AUVClosedLoop", "CoSimulation", dict(base=GAUSS_MARKOV, prefix="current_"))]


@pytest.mark.parametrize("name,kind,extra", RUNS,
                         ids=[f"{n}-{k}" + ("-current" if e else "") for n, k, e in RUNS])
def test_extreme_parameters_are_rejected_or_give_finite_results(name, kind, extra):
    cases = run_child(__file__, "parameter_ranges", dict(name=name, kind=kind, **extra),
                      timeout=240)
    # the 9 Real current_* parameters, or every Real parameter (at least 10)
    assert len(cases) == 9 * len(VALUES) if extra else len(cases) >= 10 * len(VALUES)
    bad = []
    for r in cases:
        if r["init"] != FMI2_OK:
            msgs = r["messages"]
            ok = (r["init"] == FMI2_ERROR and len(msgs) == 1
                  and msgs[0].startswith("fmi2ExitInitializationMode: ")
                  and r["parameter"] in msgs[0])
        else:
            ok = r["finite"] and all(
                s.get("finite", False) if s["status"] == FMI2_OK else s["clean"]
                for s in r["steps"])
        if not ok:
            bad.append(r)
    assert not bad, bad[:5]
    # non-finite parameters are never accepted, whatever the FMU uses them for
    for r in cases:
        if not math.isfinite(float(r["case"].split(" = ")[1])):
            assert r["init"] == FMI2_ERROR and "must be finite" in r["messages"][0], r


def test_overflowing_gains_are_reported_not_returned():
    """kp = kd = 1e308 overflow the forces: fmi2ExitInitializationMode says which output
    and which parameters (the AUVClosedLoop and AUVTracker controllers)."""
    for name in ("AUVClosedLoop", "AUVTracker"):
        inst = Fmu(name)
        assert inst.initialize(dict(kp=1e308, kd=1e308)) == FMI2_ERROR
        message = inst.last_message()
        # the FMU's output check ("F_u evaluated to -inf") or the core's overflow check of
        # the controller's forces, whichever sees it first; both name the FMU values set
        assert message.startswith(("fmi2ExitInitializationMode: F_",
                                   "fmi2ExitInitializationMode: InverseDynamicsController.forces:"
                                   )), message
        assert "kp = 1e+308" in message and "kd = 1e+308" in message, message
        # nothing non-finite is handed out afterwards either
        status, _ = inst.get_all()
        assert status == FMI2_ERROR
        inst.free()


if __name__ == "__main__":
    child_main(globals())
