"""Benchmark: the cost of one co-simulation step of the AUVClosedLoop FMU.

The FMU at its default experiment (the paper scenario: 600 s, communication step 0.1 s,
rtol 1e-8) is stepped to the end, reading the closed-loop outputs (state, forces,
reference pose and velocities, errors: the first ``--outputs`` output variables) after
each step, in two ways:

* ``fmpy``: ``fmpy.fmi2.FMU2Slave`` (``doStep`` then ``getReal``), as an importer written
  with fmpy does it;
* ``ctypes``: the FMU's shared library loaded with ``ctypes.CDLL`` and ``fmi2DoStep`` /
  ``fmi2GetReal`` called directly with the argument types declared once and the value
  reference and result buffers allocated once.

Also timed: an ``fmi2GetReal`` of no variable through ctypes (the bare cost of one
ctypes call into the FMU), so that the C work per step is the ctypes figure less two such
calls. Each way instantiates a fresh FMU per run (not timed); best and median of
``--repeat`` runs per way, interleaved, one warm-up run each. The FMU is auvtrack's
installed one, or the one in the folder ``AUVTRACK_FMU_DIR`` names.

Usage::

    .venv/bin/python benchmarks/fmu_step.py [--repeat 7] [--json out.json]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import pathlib
import shutil
import statistics
import tempfile
import time
from typing import Callable, Dict, List, Tuple

import auvtrack.fmu

NAME = "AUVClosedLoop"


def fmu_file() -> pathlib.Path:
    d = os.environ.get("AUVTRACK_FMU_DIR")
    return pathlib.Path(d) / f"{NAME}.fmu" if d else auvtrack.fmu.path(NAME)


class Setup:
    """The extracted FMU, its model description and the value references read per step."""

    def __init__(self, n_outputs: int):
        from fmpy import extract, read_model_description

        self.filename = str(fmu_file())
        self.md = read_model_description(self.filename)
        self.dir = extract(self.filename, tempfile.mkdtemp(prefix="auvtrack-fmu-step-"))
        outs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.outputs = outs[:n_outputs]
        self.vrs = [v.valueReference for v in self.outputs]
        exp = self.md.defaultExperiment
        self.t_end, self.h = float(exp.stopTime), float(exp.stepSize)
        self.n_steps = int(round(self.t_end / self.h))
        ident = self.md.coSimulation.modelIdentifier
        self.library = str(pathlib.Path(self.dir) / "binaries" / "linux64" / f"{ident}.so")

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


def run_fmpy(s: Setup) -> Callable[[], float]:
    """A run through fmpy's FMU2Slave; returns the (wall-clock, CPU) seconds of the
    stepping loop."""
    from fmpy.fmi2 import FMU2Slave

    def run():
        fmu = FMU2Slave(guid=s.md.guid, unzipDirectory=s.dir,
                        modelIdentifier=s.md.coSimulation.modelIdentifier, instanceName="a")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0, stopTime=s.t_end)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        vrs, h, n = s.vrs, s.h, s.n_steps
        c0, t0 = time.process_time(), time.perf_counter()
        for k in range(n):
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            fmu.getReal(vrs)
        dt = (time.perf_counter() - t0, time.process_time() - c0)
        fmu.terminate()
        fmu.freeInstance()
        return dt

    return run


def run_ctypes(s: Setup, empty: bool = False) -> Callable[[], float]:
    """A run calling fmi2DoStep / fmi2GetReal through ctypes; ``empty``: only an
    fmi2GetReal of no variable per step (the bare call cost)."""
    from fmpy.fmi1 import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    lib = ctypes.CDLL(s.library)
    c_void_p, c_double, c_int, c_size_t = (ctypes.c_void_p, ctypes.c_double, ctypes.c_int,
                                          ctypes.c_size_t)
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    c_void_p, c_int, c_int]
    lib.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
    for f in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate"):
        getattr(lib, f).argtypes = [c_void_p]
    lib.fmi2FreeInstance.argtypes = [c_void_p]
    lib.fmi2FreeInstance.restype = None
    do_step, get_real = lib.fmi2DoStep, lib.fmi2GetReal
    do_step.argtypes = [c_void_p, c_double, c_double, c_int]
    get_real.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]

    def log(env, instance, status, category, message):  # the FMU logs only errors here
        pass

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    n_vr = len(s.vrs)
    vr = (ctypes.c_uint * n_vr)(*s.vrs)
    values = (c_double * n_vr)()
    vr_p, values_p = ctypes.addressof(vr), ctypes.addressof(values)
    resources = pathlib.Path(s.dir, "resources").as_uri().encode()

    def run():
        c = lib.fmi2Instantiate(b"a", 1, s.md.guid.encode(), resources, ctypes.addressof(cb),
                                0, 0)
        if not c:
            raise RuntimeError("fmi2Instantiate failed")
        lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, s.t_end)
        lib.fmi2EnterInitializationMode(c)
        lib.fmi2ExitInitializationMode(c)
        h, n = s.h, s.n_steps
        c0, t0 = time.process_time(), time.perf_counter()
        if empty:
            for _ in range(n):
                get_real(c, vr_p, 0, values_p)
        else:
            for k in range(n):
                if do_step(c, k * h, h, 1) != 0 or get_real(c, vr_p, n_vr, values_p) != 0:
                    raise RuntimeError(f"step {k} failed")
        dt = (time.perf_counter() - t0, time.process_time() - c0)
        lib.fmi2Terminate(c)
        lib.fmi2FreeInstance(c)
        return dt

    run.keep = (cb, vr, values)  # alive while the runner is
    return run


def interleaved(runs: Dict[str, Callable[[], Tuple[float, float]]],
                repeat: int) -> Dict[str, List[Tuple[float, float]]]:
    for fn in runs.values():
        fn()
    times: Dict[str, List[Tuple[float, float]]] = {n: [] for n in runs}
    for _ in range(repeat):
        for name, fn in runs.items():
            times[name].append(fn())
    return times


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--outputs", type=int, default=20,
                    help="output variables read per step (the first N: x ... r_e)")
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)
    s = Setup(args.outputs)
    try:
        runs = {"fmpy doStep + getReal": run_fmpy(s),
                "ctypes fmi2DoStep + fmi2GetReal": run_ctypes(s),
                "ctypes fmi2GetReal of no variable": run_ctypes(s, empty=True)}
        times = interleaved(runs, args.repeat)
    finally:
        s.close()
    load = os.getloadavg()
    print(f"{NAME}: {s.n_steps} steps of {s.h} s, {len(s.vrs)} outputs read per step "
          f"({s.outputs[0].name} ... {s.outputs[-1].name}); {args.repeat} interleaved runs; "
          f"load average {load[0]:.2f}")
    per = {}
    print("\n| way | per step, best | per step, median | per step, CPU best "
          "| whole run, best |")
    print("|---|---|---|---|---|")
    for name, ts in times.items():
        wall = [w for w, _ in ts]
        best, med = min(wall) / s.n_steps, statistics.median(wall) / s.n_steps
        cpu = min(c for _, c in ts) / s.n_steps
        per[name] = {"best_s": best, "median_s": med, "cpu_best_s": cpu,
                     "run_best_s": min(wall)}
        print(f"| {name} | {1e6 * best:.2f} us | {1e6 * med:.2f} us | {1e6 * cpu:.2f} us "
              f"| {1e3 * min(wall):.1f} ms |")
    call = per["ctypes fmi2GetReal of no variable"]["best_s"]
    c_work = per["ctypes fmi2DoStep + fmi2GetReal"]["best_s"] - 2 * call
    ratio = (per["fmpy doStep + getReal"]["best_s"]
             / per["ctypes fmi2DoStep + fmi2GetReal"]["best_s"])
    print(f"\nC work per step (ctypes less two bare calls): {1e6 * c_work:.2f} us; "
          f"fmpy / ctypes: {ratio:.2f}x")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"steps": s.n_steps, "h": s.h, "outputs": [v.name for v in s.outputs],
                       "per_step": per, "c_work_per_step_s": c_work, "loadavg": list(load)},
                      fh, indent=2)
    return per


if __name__ == "__main__":
    main()
