"""The cross-check files beside each FMU (fmu/make_crosscheck.py): one test per rule of
the layout, fmpy reproducing each reference from its options and inputs, and the
references checked against the Python API where it has the same model."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

import auvtrack as at

from fmu_helpers import REL, paper_controller, python_signal, worst_relative

NAMES = ("AUVClosedLoop", "AUVPlant", "AUVTracker")
WITH_INPUTS = ("AUVPlant", "AUVTracker")
OPT_KEYS = ("StartTime", "StopTime", "StepSize", "RelTol")
STATE = ("x", "y", "psi", "u", "v", "r")


def read_opt(path) -> dict:
    out = {}
    for line in path.read_text().splitlines():
        key, value = (part.strip() for part in line.split(","))
        out[key] = float(value)
    return out


def read_csv(path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True, deletechars="")


@pytest.mark.parametrize("name", NAMES)
def test_ref_opt_beside_the_reference(fmus, fmu_folder, name):
    opt_file = fmu_folder / f"{name}_ref.opt"
    assert opt_file.is_file() and (fmu_folder / f"{name}_ref.csv").is_file()
    opt = read_opt(opt_file)
    assert tuple(opt) == OPT_KEYS
    ex = read_model_description(fmus[name]).defaultExperiment
    assert (opt["StartTime"], opt["StopTime"], opt["RelTol"]) == (
        float(ex.startTime), float(ex.stopTime), float(ex.tolerance))
    # the references are sampled every 1 s, the communication step of the experiment
    assert opt["StepSize"] == 1.0


@pytest.mark.parametrize("name", NAMES)
def test_reference_has_time_and_at_most_ten_outputs(fmus, fmu_folder, name):
    ref = read_csv(fmu_folder / f"{name}_ref.csv")
    assert ref.dtype.names[0] == "time"
    signals = ref.dtype.names[1:]
    assert 1 <= len(signals) <= 10
    md = read_model_description(fmus[name])
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert set(signals) <= outputs
    opt = read_opt(fmu_folder / f"{name}_ref.opt")
    n = int(round((opt["StopTime"] - opt["StartTime"]) / opt["StepSize"]))
    np.testing.assert_allclose(ref["time"], opt["StartTime"] + opt["StepSize"] * np.arange(n + 1),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", WITH_INPUTS)
def test_input_file_exercises_every_input_it_lists(fmus, fmu_folder, name):
    signals = read_csv(fmu_folder / f"{name}_in.csv")
    assert signals.dtype.names[0] == "time"
    md = read_model_description(fmus[name])
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    listed = signals.dtype.names[1:]
    assert listed and set(listed) <= inputs
    ref = read_csv(fmu_folder / f"{name}_ref.csv")
    np.testing.assert_array_equal(signals["time"], ref["time"])  # the whole run
    for n in listed:  # each moves, in both halves of the run
        for half in (signals[n][: len(signals) // 2], signals[n][len(signals) // 2:]):
            assert np.ptp(half) > 1e-3 * max(1.0, np.max(np.abs(half))), n
    if name == "AUVPlant":
        assert {"F_u", "F_r"} <= set(listed)
    else:
        assert set(listed) == set(STATE)


@pytest.mark.parametrize("name", NAMES)
def test_reference_changes_over_the_run(fmu_folder, name):
    """No signal is constant: the importer's comparison band cannot collapse. The second
    half is checked for the models with inputs (AUVClosedLoop converges onto the circle,
    where x_e, y_e settle at the solver error)."""
    ref = read_csv(fmu_folder / f"{name}_ref.csv")
    parts = [ref]
    if name in WITH_INPUTS:
        parts.append(ref[len(ref) // 2:])
    for part in parts:
        for n in ref.dtype.names[1:]:
            assert np.ptp(part[n]) > 1e-3 * max(1.0, np.max(np.abs(part[n]))), n


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_reproduces_the_reference_from_its_options_and_inputs(fmus, fmu_folder, name):
    opt = read_opt(fmu_folder / f"{name}_ref.opt")
    ref = read_csv(fmu_folder / f"{name}_ref.csv")
    signals = read_csv(fmu_folder / f"{name}_in.csv") if name in WITH_INPUTS else None
    f = simulate_fmu(fmus[name], start_time=opt["StartTime"], stop_time=opt["StopTime"],
                     output_interval=opt["StepSize"], relative_tolerance=opt["RelTol"],
                     input=signals, output=list(ref.dtype.names[1:]))
    assert len(ref) == len(f) == 601
    for n in ref.dtype.names:
        assert worst_relative(f[n], ref[n]) <= 1e-12, n


def test_closed_loop_reference_is_the_python_paper_scenario(fmu_folder):
    ref = read_csv(fmu_folder / "AUVClosedLoop_ref.csv")
    sc = at.Scenario.paper()
    res = at.simulate(sc.plant_params, sc.path, sc.controller, t_end=600.0, dt=1.0,
                      initial_error=sc.initial_error)
    np.testing.assert_allclose(ref["time"], res.t, rtol=0, atol=1e-9)
    for n in ref.dtype.names[1:]:
        assert worst_relative(ref[n], python_signal(res, n)) <= REL, n


def test_tracker_reference_is_the_python_controller_on_the_inputs(fmu_folder):
    """A co-simulation importer holds the inputs of t_k over the step to t_k+1 and reads
    the outputs there: row k + 1 is the controller on the measured state of row k and the
    reference at t_k+1 (row 0: both at t_0). The reference is integrated by another CVODE
    run here (ReferenceGenerator.at), which differs by the solver error: 1e-9 rad in psi_R,
    the gains turn it into 2e-6 N m of F_r (docs/theory.md#controllers), below REL."""
    ref = read_csv(fmu_folder / "AUVTracker_ref.csv")
    measured = read_csv(fmu_folder / "AUVTracker_in.csv")
    gen = at.ReferenceGenerator(at.VehicleParams.paper(), at.Circle())
    ctrl = paper_controller()
    held = np.array([[measured[n][max(k - 1, 0)] for n in STATE] for k in range(len(ref))])
    refs = [gen.at(t) for t in ref["time"]]
    forces = np.array([ctrl.forces(s, r) for s, r in zip(held, refs)])
    errors = np.array([at.tracking_errors(s, r) for s, r in zip(held, refs)])
    expected = {"F_u": forces[:, 0], "F_r": forces[:, 1],
                "x_R": [r.x for r in refs], "y_R": [r.y for r in refs],
                "psi_R": [r.psi for r in refs]}
    expected.update({f"{n}_e": errors[:, i] for i, n in enumerate(STATE)})
    for n in ref.dtype.names[1:]:
        assert worst_relative(ref[n], expected[n]) <= REL, n
