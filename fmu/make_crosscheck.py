"""Write the cross-check files of one built FMU (build step, docs/fmu.md#cross-check-files):

    python make_crosscheck.py AUVPlant.fmu OUTDIR

- ``<Model>_ref.opt``: the experiment (StartTime, StopTime and RelTol of the FMU's
  DefaultExperiment; StepSize, the communication step, 1 s);
- ``<Model>_in.csv`` (AUVPlant, AUVTracker): inputs that move the model all run long,
  one row per communication point;
- ``<Model>_ref.csv``: at most 10 signals, every communication point, computed by fmpy
  co-simulating the FMU with that experiment and those inputs.

The FMUs' DefaultExperiment is 0-600 s at 0.1 s; the references are sampled every 1 s
(601 rows) to keep them small, so the communication step of the experiment is 1 s.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
from typing import Callable, Dict, Sequence

import numpy as np
from fmpy import read_model_description, simulate_fmu

#: The communication step of the cross-check experiment [s].
STEP_SIZE = 1.0

#: The signals of each reference result (at most 10, the cross-check rules' limit).
SIGNALS = {
    "AUVClosedLoop": ("x", "y", "psi", "u", "v", "r", "F_u", "F_r", "x_e", "y_e"),
    "AUVPlant": ("x", "y", "psi", "u", "v", "r", "u_r", "v_r"),
    "AUVTracker": ("F_u", "F_r", "x_R", "y_R", "psi_R", "x_e", "y_e", "psi_e", "u_e", "r_e"),
}


def _wave(mean: float, amplitude: float, period: float, phase: float = 0.0
          ) -> Callable[[np.ndarray], np.ndarray]:
    return lambda t: mean + amplitude * np.sin(2.0 * math.pi * t / period + phase)


#: AUVPlant: surge force and yaw torque around the paper circle's steady values
#: (8.0 N, -0.5 N m: 0.1 m/s, -0.01 rad/s), so the vehicle speeds up, slows down and
#: turns both ways, in a slowly turning current.
PLANT_INPUTS = {
    "F_u": _wave(8.0, 12.0, 150.0),
    "F_r": _wave(-0.5, 1.5, 90.0),
    "V_cx": _wave(0.0, 0.05, 300.0),
    "V_cy": _wave(0.02, 0.03, 200.0, 1.0),
}

#: AUVTracker: the measured state is the tracker's own reference (a run with the default
#: inputs) plus a perturbation (m, m, rad, m/s, m/s, rad/s), so every error and both
#: forces change over the run.
TRACKER_PERTURBATION = {
    "x": _wave(0.0, 0.3, 60.0),
    "y": _wave(0.0, 0.2, 45.0, 0.5),
    "psi": _wave(0.0, 0.05, 30.0),
    "u": _wave(0.0, 0.02, 40.0),
    "v": _wave(0.0, 0.01, 50.0, 1.0),
    "r": _wave(0.0, 0.005, 35.0),
}


def experiment(filename: str) -> Dict[str, float]:
    ex = read_model_description(filename).defaultExperiment
    return {"StartTime": float(ex.startTime), "StopTime": float(ex.stopTime),
            "StepSize": STEP_SIZE, "RelTol": float(ex.tolerance)}


def _run(filename: str, opt: Dict[str, float], output: Sequence[str], signals=None):
    # fmpy prints "Warning: missing input for variable ..." for every input the signals
    # leave at its start value (by design here): keep the build log to real messages.
    chatter = io.StringIO()
    with contextlib.redirect_stdout(chatter):
        result = simulate_fmu(filename, fmi_type="CoSimulation", start_time=opt["StartTime"],
                              stop_time=opt["StopTime"], output_interval=opt["StepSize"],
                              relative_tolerance=opt["RelTol"], input=signals,
                              output=list(output))
    for line in chatter.getvalue().splitlines():
        if not line.startswith("Warning: missing input for variable"):
            print(line)
    return result


def inputs(model: str, filename: str, opt: Dict[str, float]):
    """The structured input array of `model` (None for one without an _in.csv)."""
    n = int(round((opt["StopTime"] - opt["StartTime"]) / opt["StepSize"]))
    t = opt["StartTime"] + opt["StepSize"] * np.arange(n + 1)
    if model == "AUVPlant":
        columns = {name: f(t) for name, f in PLANT_INPUTS.items()}
    elif model == "AUVTracker":
        reference = _run(filename, opt, [f"{n}_R" for n in TRACKER_PERTURBATION])
        np.testing.assert_allclose(reference["time"], t, rtol=0, atol=1e-9)
        columns = {name: reference[f"{name}_R"] + f(t)
                   for name, f in TRACKER_PERTURBATION.items()}
    else:
        return None
    return np.array(list(zip(t, *columns.values())),
                    dtype=[("time", float)] + [(name, float) for name in columns])


def write_csv(path: str, rows: np.ndarray) -> None:
    names = rows.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    lines += [",".join(repr(float(row[n])) for n in names) for row in rows]
    partial = path + ".part"
    with open(partial, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(partial, path)


def main(argv: Sequence[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    filename, outdir = argv
    model = read_model_description(filename).modelName
    opt = experiment(filename)
    signals = inputs(model, filename, opt)
    if signals is not None:
        write_csv(os.path.join(outdir, f"{model}_in.csv"), signals)
    write_csv(os.path.join(outdir, f"{model}_ref.csv"),
              _run(filename, opt, SIGNALS[model], signals))
    with open(os.path.join(outdir, f"{model}_ref.opt"), "w", encoding="utf-8") as f:
        f.writelines(f"{key}, {value!r}\n" for key, value in opt.items())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
