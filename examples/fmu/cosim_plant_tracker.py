"""Co-simulation master in plain fmpy: AUVPlant.fmu + AUVTracker.fmu in closed loop.

The two FMUs exchange values at the communication points t_k = t0 + k h:

    plant --(x, y, psi, u, v, r)--> tracker --(F_u, F_r)--> plant

At each t_k the master reads the plant's state, sets it as the tracker's measured state,
reads the tracker's forces (direct feedthrough: they answer for the new inputs at t_k),
sets them on the plant and steps both FMUs to t_{k+1}. The forces are therefore held
constant over each step (a zero-order hold), so the coupled loop differs from the
monolithic AUVClosedLoop.fmu by O(h); docs/fmu.md records the convergence table.

Usage::

    python examples/fmu/cosim_plant_tracker.py                 # h = 0.01 s, 0-600 s, plot
    python examples/fmu/cosim_plant_tracker.py --h 0.04 --t-end 100 --output tracking.png
    python examples/fmu/cosim_plant_tracker.py --fmu-dir build/fmus   # FMUs of a build tree

The FMUs come from the installed auvtrack package (auvtrack.fmu.path) unless --fmu-dir
points at a folder holding them.
"""

from __future__ import annotations

import argparse
import pathlib
import tempfile
from typing import Dict, Mapping, Optional, Sequence, Union

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

STATE = ("x", "y", "psi", "u", "v", "r")
FORCES = ("F_u", "F_r")
REFERENCE = ("x_R", "y_R", "psi_R", "u_R", "v_R", "r_R")
ERRORS = ("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")
StartValue = Union[float, int, bool, str]


class Slave:
    """One co-simulation FMU instance addressed by variable names."""

    def __init__(self, filename: str, instance_name: str, start_time: float = 0.0,
                 start_values: Optional[Mapping[str, StartValue]] = None,
                 tolerance: Optional[float] = None) -> None:
        md = read_model_description(filename)
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu: Optional[FMU2Slave] = None
        # The extracted FMU (binary included) lives in a temporary folder that close()
        # removes; should close() never run, the folder goes when the object is collected.
        self._folder = tempfile.TemporaryDirectory(prefix=f"{instance_name}_")
        try:
            self.unzipped = extract(filename, unzipdir=self._folder.name)
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipped,
                            modelIdentifier=md.coSimulation.modelIdentifier,
                            instanceName=instance_name)
            fmu.instantiate()
            self.fmu = fmu
            fmu.setupExperiment(tolerance=tolerance, startTime=start_time)
            fmu.enterInitializationMode()
            for name, value in (start_values or {}).items():
                self._set_start(name, value)
            fmu.exitInitializationMode()
        except BaseException:
            self.close(terminate=False)  # not initialized: only free it
            raise

    def _set_start(self, name: str, value: StartValue) -> None:
        v = self.variables[name]
        refs = [v.valueReference]
        if v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(refs, [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(refs, [bool(value)])
        elif v.type == "String":
            self.fmu.setString(refs, [str(value)])
        else:
            self.fmu.setReal(refs, [float(value)])

    def refs(self, names: Sequence[str]) -> list:
        return [self.variables[n].valueReference for n in names]

    def get(self, refs: list) -> np.ndarray:
        return np.array(self.fmu.getReal(refs))

    def set(self, refs: list, values: Sequence[float]) -> None:
        self.fmu.setReal(refs, list(map(float, values)))

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self, terminate: bool = True) -> None:
        """Terminate and free the instance (if instantiated; freeing unloads the binary),
        then remove the extracted folder."""
        try:
            if self.fmu is not None:
                fmu, self.fmu = self.fmu, None
                try:
                    if terminate:
                        fmu.terminate()
                finally:
                    fmu.freeInstance()  # unloads the binary before its folder goes
        finally:
            self._folder.cleanup()


def cosimulate(plant_fmu: str, tracker_fmu: str, h: float, t_end: float,
               start_time: float = 0.0, plant_start: Optional[Mapping[str, StartValue]] = None,
               tracker_start: Optional[Mapping[str, StartValue]] = None
               ) -> Dict[str, np.ndarray]:
    """Couple AUVPlant and AUVTracker with communication step h [s] from start_time to
    t_end [s]. Start values are set by the variable's type (Real, Integer, Boolean or
    String, e.g. the tracker's `waypoints`). Returns arrays "time", the plant state, the
    forces, the tracker's reference and errors at every communication point. The FMUs'
    extracted folders are removed when it returns (or raises)."""
    n = int(round((t_end - start_time) / h))
    if n < 1 or abs(start_time + n * h - t_end) > 1e-9 * max(1.0, abs(t_end)):
        raise ValueError(f"h: (t_end - start_time) must be a multiple of h (got h = {h})")
    plant = Slave(plant_fmu, "plant", start_time, plant_start)
    try:
        tracker = Slave(tracker_fmu, "tracker", start_time, tracker_start)
    except BaseException:
        plant.close()
        raise
    try:
        state_p, state_t = plant.refs(STATE), tracker.refs(STATE)
        forces_t, forces_p = tracker.refs(FORCES), plant.refs(FORCES)
        extra_t = tracker.refs(REFERENCE + ERRORS)
        times = start_time + h * np.arange(n + 1)
        out = {name: np.empty(n + 1) for name in STATE + FORCES + REFERENCE + ERRORS}
        for k, t in enumerate(times):
            s = plant.get(state_p)
            tracker.set(state_t, s)            # measured state at t_k
            f = tracker.get(forces_t)          # forces for it at t_k (direct feedthrough)
            for name, value in zip(STATE, s):
                out[name][k] = value
            for name, value in zip(FORCES, f):
                out[name][k] = value
            for name, value in zip(REFERENCE + ERRORS, tracker.get(extra_t)):
                out[name][k] = value
            if k == n:
                break
            plant.set(forces_p, f)             # held over [t_k, t_k+1]
            step = times[k + 1] - t
            plant.step(t, step)
            tracker.step(t, step)
        out["time"] = times
        return out
    finally:
        plant.close()
        tracker.close()


def _fmu(name: str, fmu_dir: Optional[str]) -> str:
    if fmu_dir:
        return str(pathlib.Path(fmu_dir) / f"{name}.fmu")
    import auvtrack.fmu
    return str(auvtrack.fmu.path(name))


def main(argv: Optional[Sequence[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--h", type=float, default=0.01, help="communication step [s]")
    parser.add_argument("--t-end", type=float, default=600.0, help="stop time [s]")
    parser.add_argument("--fmu-dir", help="folder with the .fmu files (default: installed)")
    parser.add_argument("--output", help="save the figure there instead of showing it")
    args = parser.parse_args(argv)

    plant, tracker = _fmu("AUVPlant", args.fmu_dir), _fmu("AUVTracker", args.fmu_dir)
    res = cosimulate(plant, tracker, args.h, args.t_end)
    # The same loop as one FMU, sampled on the same grid, for comparison.
    mono = simulate_fmu(_fmu("AUVClosedLoop", args.fmu_dir), stop_time=args.t_end,
                        output_interval=args.h)
    diff = np.hypot(res["x"] - mono["x"], res["y"] - mono["y"])
    print(f"h = {args.h} s, 0-{args.t_end} s: final position error "
          f"{np.hypot(res['x_e'][-1], res['y_e'][-1]):.3e} m; largest difference to "
          f"AUVClosedLoop {diff.max():.3e} m at t = {res['time'][diff.argmax()]:.2f} s")

    import matplotlib
    if args.output:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["time"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(res["x_R"], res["y_R"], "k--", label="reference")
    ax[0, 0].plot(res["x"], res["y"], label="AUVPlant + AUVTracker")
    ax[0, 0].set(xlabel="x [m]", ylabel="y [m]", title="Path", aspect="equal")
    ax[0, 0].legend()
    early = t <= min(40.0, t[-1])
    for name in ("x_e", "y_e", "psi_e"):
        ax[0, 1].plot(t[early], res[name][early], label=name)
    ax[0, 1].set(xlabel="t [s]", ylabel="error [m, rad]", title="Tracking errors, 0-40 s")
    ax[0, 1].legend()
    ax[1, 0].plot(t[early], res["F_u"][early], label="F_u [N]")
    ax[1, 0].plot(t[early], res["F_r"][early], label="F_r [N m]")
    ax[1, 0].set_yscale("symlog", linthresh=10.0)  # kN peaks and ~8 N steady, both readable
    ax[1, 0].set(xlabel="t [s]", title="Forces (symlog), 0-40 s")
    ax[1, 0].legend()
    ax[1, 1].semilogy(t, np.maximum(diff, 1e-16))
    ax[1, 1].set(xlabel="t [s]", ylabel="[m]",
                 title=f"|position - AUVClosedLoop|, h = {args.h} s")
    fig.tight_layout()
    if args.output:
        fig.savefig(args.output, dpi=120)
        print(f"figure written to {args.output}")
    else:
        plt.show()


if __name__ == "__main__":
    main()
