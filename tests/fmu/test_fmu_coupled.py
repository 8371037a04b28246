"""AUVTracker.fmu: direct feedthrough, and AUVPlant + AUVTracker coupled by the example
master (examples/fmu/cosim_plant_tracker.py) converging to AUVClosedLoop as h -> 0."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

import auvtrack as at

from fmu_helpers import Instance, load_cosim_example, paper_controller

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "fmu" / "cosim_plant_tracker.py"
STATE = ("x", "y", "psi", "u", "v", "r")
REF = ("x_R", "y_R", "psi_R", "u_R", "v_R", "r_R")
ERR = ("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")


def load_example():
    return load_cosim_example()


def test_tracker_outputs_answer_the_new_inputs_at_the_current_time(fmus_any):
    fmus = fmus_any
    params = at.VehicleParams.paper()
    ctrl = paper_controller()
    gen = at.ReferenceGenerator(params, at.Circle())
    tr = Instance(fmus["AUVTracker"]).initialize()
    rng = np.random.default_rng(3)
    t = 0.0
    for _ in range(4):
        ref = gen.at(t)
        np.testing.assert_allclose(tr.get(REF), [ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r],
                                   rtol=1e-9, atol=1e-12)
        for _ in range(3):  # several measured states at the same time, no step between
            s = np.array([ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r]) + rng.normal(size=6) * 0.3
            tr.set(**dict(zip(STATE, s)))
            np.testing.assert_allclose(tr.get(("F_u", "F_r")), ctrl.forces(s, ref),
                                       rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(tr.get(ERR), at.tracking_errors(s, ref),
                                       rtol=1e-9, atol=1e-12)
        tr.step(t, 2.5)
        t += 2.5
    tr.free()


def test_tracker_on_the_reference_outputs_the_open_loop_forces(fmus_any):
    """Fed the reference state, the tracker outputs the open-loop forces (F_uR, F_rR) of
    the reference (docs/theory.md#controllers: to 1e-9 relative). For that its reference must be the
    one compared against, not another integration of it: ReferenceGenerator.at(t) stops
    CVODE at each t, the tracker steps freely, and their references differ by the solver
    error (1e-9 rad in psi_R), which the gains turn into 2e-6 N m of F_r. sample(100 s)
    stops CVODE only at 100 s, beyond any step the tracker takes to reach 59.5 s, so it
    takes the tracker's steps: the same reference (to rounding, 1e-12), and the forces to
    1e-9."""
    fmus = fmus_any
    ref = at.ReferenceGenerator(at.VehicleParams.paper(), at.FigureEight(phase=0.3)).sample(
        100.0, 0.5)
    tr = Instance(fmus["AUVTracker"]).initialize(dict(path_type=2, path_phase=0.3))
    for k, t in enumerate(np.arange(0.0, 60.0, 0.5)):
        if k:
            tr.step(t - 0.5, 0.5)
        assert ref.t[k] == t
        reference_state = [getattr(ref, n)[k] for n in STATE]
        np.testing.assert_allclose(tr.get(REF), reference_state, rtol=1e-12, atol=1e-15)
        tr.set(**dict(zip(STATE, reference_state)))
        np.testing.assert_allclose(tr.get(ERR), 0.0, atol=1e-12)
        np.testing.assert_allclose(tr.get(("F_u", "F_r")), (ref.F_u[k], ref.F_r[k]), rtol=1e-9,
                                   atol=1e-12)
    tr.free()


def test_model_structure_declares_the_feedthrough(fmus_any):
    fmus = fmus_any
    md = read_model_description(fmus["AUVTracker"])
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    assert inputs == set(STATE)
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert deps["F_u"] == deps["F_r"] == set(STATE)
    assert all(deps[n] == set() for n in REF)
    assert all(deps[e] == {s} for e, s in zip(ERR, STATE))
    # the LOS controller states: at the start time they follow the inputs
    los = [n for n in deps if n.startswith("controller_")]
    assert len(los) == 8 and all(deps[n] == set(STATE) for n in los)
    # AUVClosedLoop: no output depends directly on the disturbance inputs.
    md = read_model_description(fmus["AUVClosedLoop"])
    assert all(u.dependencies == [] for u in md.outputs)
    # AUVPlant: the outputs are the states (no feedthrough from F_u, F_r), except the
    # over-ground u, v: the relative state (x, y, psi, u_r, v_r, r) plus the current's body
    # components, so they depend directly on the current inputs V_cx, V_cy.
    md = read_model_description(fmus["AUVPlant"])
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    for n in ("x", "y", "psi", "r", "u_r", "v_r"):
        assert deps.pop(n) == [n], n
    assert {n: set(d) for n, d in deps.items()} == {
        n: {"psi", "u_r", "v_r", "V_cx", "V_cy"} for n in ("u", "v")}


def test_coupled_plant_tracker_converges_to_closed_loop(fmus, record_property):
    example = load_example()
    mono = simulate_fmu(fmus["AUVClosedLoop"], output_interval=0.04, stop_time=600.0)
    table = []
    for h in (0.04, 0.02, 0.01):
        res = example.cosimulate(fmus["AUVPlant"], fmus["AUVTracker"], h, 600.0)
        every = int(round(0.04 / h))
        np.testing.assert_allclose(res["time"][::every], mono["time"], atol=1e-9)
        diff = np.hypot(res["x"][::every] - mono["x"], res["y"][::every] - mono["y"])
        table.append((h, float(diff.max()), float(mono["time"][diff.argmax()])))
    print("\n   h [s]   max |position - AUVClosedLoop| [m]   at t [s]")
    for h, d, t in table:
        print(f"   {h:5.2f}   {d:.4e}                          {t:.2f}")
    record_property("convergence", table)
    for (h1, d1, _), (h2, d2, _) in zip(table, table[1:]):
        assert d1 / d2 >= 1.8, (f"halving h from {h1} to {h2} reduced the difference only "
                                f"{d1 / d2:.2f}x")
    assert table[-1][1] < 5e-2
    assert all(t < 10.0 for _, _, t in table)  # the peak sits in the first seconds (kN forces)
    # The coupled loop converges itself (the hold error does not accumulate).
    assert np.hypot(res["x_e"][-1], res["y_e"][-1]) < 1e-4


def test_example_master_passes_string_start_values_and_cleans_up(fmus, monkeypatch):
    """Start values of every type reach the FMUs (the String `waypoints`, a Boolean, an
    Integer): the tracker's reference starts at the first waypoint and heads for the second
    as the Python WaypointPath does; every folder the master extracts is gone when it
    returns, and when an FMU rejects its start values."""
    example = load_example()
    extracted = []
    real_extract = example.extract

    def recording_extract(filename, **kwargs):
        folder = real_extract(filename, **kwargs)
        extracted.append(pathlib.Path(folder))
        return folder

    monkeypatch.setattr(example, "extract", recording_extract)
    points = [(2.0, -1.0), (12.0, -1.0), (12.0, 9.0)]
    text = ";".join(f"{x},{y}" for x, y in points)
    tracker = dict(path_type=3, waypoints=text, path_speed=0.25, waypoint_closed=False,
                   waypoint_degree=7, controller=2)
    plant = dict(x0=2.0, y0=0.0, psi0=0.0)
    res = example.cosimulate(fmus["AUVPlant"], fmus["AUVTracker"], 0.5, 5.0,
                             plant_start=plant, tracker_start=tracker)
    path = at.WaypointPath(points, speed=0.25, degree=7)
    ref = at.ReferenceGenerator(at.VehicleParams.paper(), path).at(0.0)
    np.testing.assert_allclose((res["x_R"][0], res["y_R"][0], res["psi_R"][0]),
                               (ref.x, ref.y, ref.psi), rtol=0, atol=1e-12)
    assert (res["x_R"][0], res["y_R"][0]) == pytest.approx(points[0], abs=1e-12)
    assert len(extracted) == 2 and not any(p.exists() for p in extracted), extracted


    # The failing start is run in a fresh interpreter: the master's FMUs log through
    # fmpy's default callbacks, whose native logger proxy holds one logger for the
    # process, and in this process it may be the one of an fmu_helpers.LogRecorder
    # already freed.
    script = f"""
import importlib.util, json, pathlib
from fmpy.fmi1 import FMICallException
found = importlib.util.spec_from_file_location("example", {str(EXAMPLE)!r})
example = importlib.util.module_from_spec(found)
found.loader.exec_module(example)
extracted, real_extract = [], example.extract
example.extract = lambda f, **kw: extracted.append(real_extract(f, **kw)) or extracted[-1]
try:
    example.cosimulate({fmus["AUVPlant"]!r}, {fmus["AUVTracker"]!r}, 0.5, 5.0,
                       tracker_start=dict(path_type=3, waypoints="0,0"))
    status = 0
except FMICallException as e:
    status = e.status
print(json.dumps([status, [pathlib.Path(p).exists() for p in extracted]]))
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True)
    status, exists = json.loads(run.stdout.splitlines()[-1])
    assert status == 3  # fmi2Error at the tracker's fmi2ExitInitializationMode
    assert "waypoints: must have at least 2 points" in run.stdout + run.stderr
    assert exists == [False, False]  # the plant's and the tracker's folders


def test_example_script_leaves_no_folder_in_the_temporary_directory(fmu_folder, tmp_path):
    """The whole script (the master's two FMUs and fmpy's run of AUVClosedLoop) run with
    its own empty temporary directory: nothing is left there when it exits."""
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = dict(os.environ, TMPDIR=str(scratch), MPLCONFIGDIR=str(tmp_path / "mpl"),
               MPLBACKEND="Agg")
    run = subprocess.run([sys.executable, str(EXAMPLE), "--h", "0.5", "--t-end", "2",
                          "--fmu-dir", str(fmu_folder), "--output", str(tmp_path / "f.png")],
                         capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "largest difference to AUVClosedLoop" in run.stdout
    assert (tmp_path / "f.png").is_file()
    assert sorted(p.name for p in scratch.iterdir()) == []
