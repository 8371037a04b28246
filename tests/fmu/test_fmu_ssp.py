"""AUVPlantTracker.ssp: its layout, its parameter set (the paper scenario, as the FMU
defaults), fmpy.ssp.simulate_ssp against the project's master of the same rules
(tests/fmu/ssp_master.py) and against auvtrack.simulate after the start transient."""

from __future__ import annotations

import filecmp
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

import auvtrack as at
import auvtrack.fmu
import ssp_master

from fmu_helpers import PAPER_SCENARIO

SSV = "resources/AUVPlantTracker.ssv"
STATE = ("x", "y", "psi", "u", "v", "r")
#: The convergence study: communication steps [s], the run, the window after the start
#: transient (the comparison below shows the transient gone by 100 s at h = 0.04).
STEPS = (0.04, 0.02, 0.01)
T_END = 110.0
WINDOW = (100.0, 110.0)
#: Speed on the paper circle: radius 10 m times rate 0.01 rad/s [m/s].
U_CIRCLE = 0.1


@pytest.fixture(scope="module")
def ssp(fmu_folder) -> str:
    p = fmu_folder / "AUVPlantTracker.ssp"
    assert p.is_file(), f"{p} is missing"
    return str(p)


@pytest.fixture(scope="module")
def fmpy_runs(ssp):
    """fmpy's run of the SSP at each h of STEPS, 0-T_END, without a parameter set."""
    return {h: simulate_ssp(ssp, stop_time=T_END, step_size=h) for h in STEPS}


def test_the_package_holds_the_ssd_the_ssv_and_the_shipped_fmus(ssp, fmus):
    with zipfile.ZipFile(ssp) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/AUVPlant.fmu",
                                        "resources/AUVPlantTracker.ssv",
                                        "resources/AUVTracker.fmu"]
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    assert root.get("version") == "1.0"  # the version fmpy's schema accepts
    ssd = read_ssd(ssp)  # validates against the SSP 1.0 schema
    comps = {c.name: c for c in ssd.system.elements}
    assert {n: c.source for n, c in comps.items()} == {
        "plant": "resources/AUVPlant.fmu", "tracker": "resources/AUVTracker.fmu"}
    binding, = ssd.system.parameterBindings
    assert binding.source == SSV


def test_packed_fmus_are_the_shipped_ones(ssp, fmus, tmp_path):
    with zipfile.ZipFile(ssp) as z:
        z.extractall(tmp_path)
    for name in ("AUVPlant", "AUVTracker"):
        assert filecmp.cmp(tmp_path / "resources" / f"{name}.fmu", fmus[name], shallow=False)


def test_connectors_and_connections_come_from_the_model_descriptions(ssp, fmus):
    ssd = read_ssd(ssp)
    comps = {c.name: c for c in ssd.system.elements}
    for comp, name in (("plant", "AUVPlant"), ("tracker", "AUVTracker")):
        md = read_model_description(fmus[name])
        want = [(v.name, v.causality) for v in md.modelVariables
                if v.causality in ("input", "output")]
        assert sorted((c.name, c.kind) for c in comps[comp].connectors) == sorted(want)
    wires = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    feedback = {("plant", n, "tracker", n) for n in STATE}
    forces = {("tracker", n, "plant", n) for n in ("F_u", "F_r")}
    disturbance = ("X_ext", "Y_ext", "N_ext", "X_I", "Y_I", "V_cx", "V_cy")
    boundary = {(None, n, "plant", n) for n in disturbance}
    assert wires == feedback | forces | boundary
    assert [(c.name, c.kind) for c in ssd.system.connectors] == [
        (n, "input") for n in disturbance]
    # boundary connections have no startElement at all (an empty one crashes fmpy)
    with zipfile.ZipFile(ssp) as z:
        text = z.read("SystemStructure.ssd").decode()
    assert 'startElement=""' not in text and 'endElement=""' not in text


def test_parameter_set_is_the_paper_scenario_and_the_fmu_defaults(ssp, fmus):
    values = {p.name: (p.type, p.value) for p in read_ssv(ssp, resource=SSV).parameters}
    defaults = {}  # "<component>.<parameter>" -> the FMU's start value
    for comp, name in (("plant", "AUVPlant"), ("tracker", "AUVTracker")):
        md = read_model_description(fmus[name])
        for v in md.modelVariables:
            if v.causality != "parameter":
                continue
            defaults[f"{comp}.{v.name}"] = v.start
            # the .ssv: every Real and Integer parameter of both FMUs, at its start value
            if v.type in ("Real", "Integer"):
                assert values.pop(f"{comp}.{v.name}") == (v.type, v.start), v.name
    assert values == {}
    # the FMU defaults (and so the .ssv) are the paper scenario
    params = {n: float(v) for n, v in defaults.items()
              if n.split(".")[1] not in ("waypoints", "waypoint_closed")}
    scenario = at.Scenario.paper()
    vehicle = scenario.plant_params
    for comp in ("plant", "tracker"):
        for n in ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr"):
            assert params[f"{comp}.{n}"] == getattr(vehicle, n), (comp, n)
        assert (params[f"{comp}.rtol"], params[f"{comp}.atol"]) == (scenario.rtol,
                                                                    scenario.atol)
    np.testing.assert_allclose([params[f"plant.{n}0"] for n in STATE],
                               PAPER_SCENARIO["initial_state"], rtol=0,
                               atol=PAPER_SCENARIO["initial_state_abs_tol"])
    path, ctrl = scenario.path, scenario.controller
    assert (params["tracker.path_type"], params["tracker.controller"]) == (0, 0)  # circle
    assert (params["tracker.path_radius"], params["tracker.path_rate"],
            params["tracker.path_x0"], params["tracker.path_y0"],
            params["tracker.path_phase"]) == (path.radius, path.rate, *path.center, path.phase)
    assert (params["tracker.kp"], params["tracker.kd"], params["tracker.lookahead"]) == (
        ctrl.kp[0], ctrl.kd[0], ctrl.lookahead)
    assert (params["tracker.F_u_max"], params["tracker.F_r_max"]) == (0.0, 0.0)  # unlimited


def test_fmpy_follows_the_rules_of_the_project_master(ssp, fmpy_runs):
    """The same FMI calls in the same order give the same numbers: any difference would be
    a rule the master does not share with fmpy (order, coupling, time stamps, rows)."""
    for h in STEPS[:2]:
        ours = ssp_master.simulate(ssp, T_END, h)
        theirs = fmpy_runs[h]
        assert theirs.dtype.names == ours.dtype.names
        assert len(theirs) == len(ours)  # accumulated time: 0.02 gives one row more
        for n in ours.dtype.names:
            np.testing.assert_array_equal(theirs[n], ours[n], err_msg=n)
    res = fmpy_runs[0.04]
    assert res["time"][0] == 0.0 and res["time"][1] == 0.04  # stamped with the step's start
    # Every connector was 0 on the first step: the plant stepped 0 -> h without force,
    # so at rest it stayed where it started; the tracker measured the state 0.
    assert (res["plant.x"][0], res["plant.y"][0]) == (0.5, 11.0)
    assert res["tracker.x_e"][0] == pytest.approx(-res["tracker.x_R"][0], abs=1e-15)
    # Jacobi coupling: a row's inputs are the outputs of the same row (after the step).
    for n in STATE:
        np.testing.assert_array_equal(res[f"tracker.{n}"], res[f"plant.{n}"])
    np.testing.assert_array_equal(res["plant.F_u"], res["tracker.F_u"])


def test_ssp_run_converges_to_simulate_to_first_order(fmpy_runs, record_property):
    """After the start transient the coupled plant leads the monolithic loop by one
    communication step: the tracker answers a measurement one step old, so it drives the
    plant's state of t_k onto the reference of t_k+1, and the position differs from
    auvtrack.simulate by the circle speed times h (0.1 m/s x h), first order. The rows hold
    the values at the step's end (t + h), so they are compared with simulate at t + h."""
    scenario = at.Scenario.paper()
    table, peaks = [], []
    for h in STEPS:
        res = fmpy_runs[h]
        mono = at.simulate(scenario.plant_params, scenario.path, scenario.controller,
                           t_end=T_END + h, dt=h, initial_error=scenario.initial_error)
        t = res["time"] + h
        diff = np.hypot(res["plant.x"] - np.interp(t, mono.t, mono.x),
                        res["plant.y"] - np.interp(t, mono.t, mono.y))
        window = (res["time"] >= WINDOW[0]) & (res["time"] <= WINDOW[1])
        seen = np.hypot(res["tracker.x_e"], res["tracker.y_e"])[window].max()
        table.append((h, float(diff[window].max()), float(seen)))
        peaks.append(float(diff.max()))
    record_property("ssp_error_after_transient", table)
    print("\n   h [s]   max |position - simulate|, max |(x_e, y_e)| over 100-110 s [m]")
    for h, d, seen in table:
        print(f"   {h:5.2f}   {d:.4e}   {seen:.4e}")
    for h, d, seen in table:  # measured 1.012, 1.000, 1.000 x U h: the transient is gone
        assert d == pytest.approx(U_CIRCLE * h, rel=0.05), (h, d)
        # the tracker's own error (its measurement one step old) is what is left of the
        # transient, well below the lead (measured 0.13 U h at h = 0.04)
        assert seen < 0.2 * U_CIRCLE * h, (h, seen)
    for (_, d1, _), (_, d2, _) in zip(table, table[1:]):
        assert d1 / d2 >= 1.8
    # The start transient (every connector 0 on the first step, forces one step late):
    # its peak falls with h (measured 2.08, 1.36, 0.67 m) and is gone by WINDOW[0].
    assert peaks[0] < 2.5 and all(p2 < 0.8 * p1 for p1, p2 in zip(peaks, peaks[1:])), peaks


def _parameter_set(ssp, **changes):
    ps = read_ssv(ssp, resource=SSV)
    found = {p.name: p for p in ps.parameters}
    for name, value in changes.items():
        found[name.replace("__", ".")].value = repr(float(value))
    return ps


def test_read_ssv_parameters_are_applied_when_passed(ssp, fmpy_runs):
    h = 0.04
    # the shipped set passed: the same numbers as without it (the FMU defaults are it)
    same = simulate_ssp(ssp, stop_time=4.0, step_size=h,
                        parameter_set=read_ssv(ssp, resource=SSV))
    default = fmpy_runs[h][: len(same)]
    for n in same.dtype.names:
        np.testing.assert_array_equal(same[n], default[n], err_msg=n)
    # changed values: the plant starts elsewhere and the tracker uses other gains
    changes = dict(plant__x0=1.5, tracker__kp=4.0, tracker__kd=4.0)
    res = simulate_ssp(ssp, stop_time=4.0, step_size=h,
                       parameter_set=_parameter_set(ssp, **changes))
    assert res["plant.x"][0] == 1.5  # at rest, no force on the first step
    ours = ssp_master.simulate(ssp, 4.0, h, parameters={
        k.replace("__", "."): ("Real", repr(v)) for k, v in changes.items()})
    for n in ours.dtype.names:
        np.testing.assert_array_equal(res[n], ours[n], err_msg=n)
    assert np.max(np.abs(res["tracker.F_u"] - default["tracker.F_u"])) > 100.0


def test_fmpy_ignores_the_bound_parameter_set_unless_passed(ssp, tmp_path):
    """The SSD binds the .ssv, but fmpy 0.3.32 parses bindings without applying them:
    an SSP whose .ssv moves the start is run from the FMU defaults."""
    moved = tmp_path / "moved.ssp"
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(moved, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == SSV:
                text = data.decode()
                assert '<ssv:Parameter name="plant.x0"' in text
                start = text.index('<ssv:Parameter name="plant.x0"')
                end = text.index("</ssv:Parameter>", start)
                data = (text[:start] + text[start:end].replace('value="0.5"', 'value="1.5"')
                        + text[end:]).encode()
            dst.writestr(item, data)
    bound = read_ssd(str(moved)).system.parameterBindings[0].parameterValues[0]
    assert {p.name: p.value for p in bound.parameters}["plant.x0"] == "1.5"
    res = simulate_ssp(str(moved), stop_time=0.08, step_size=0.04)
    assert res["plant.x"][0] == 0.5
    res = simulate_ssp(str(moved), stop_time=0.08, step_size=0.04, parameter_set=bound)
    assert res["plant.x"][0] == 1.5


def test_package_api_and_cli_export_the_ssp(tmp_path):
    p = auvtrack.fmu.ssp_path()
    assert p == auvtrack.fmu.directory() / "AUVPlantTracker.ssp" and p.is_file()
    copy = auvtrack.fmu.export_ssp(tmp_path / "api")
    assert copy == tmp_path / "api" / "AUVPlantTracker.ssp"
    assert filecmp.cmp(copy, p, shallow=False)
    script = Path(sys.executable).with_name("auvtrack")
    run = subprocess.run([str(script), "fmu", "export", "AUVPlantTracker", "-o",
                          str(tmp_path / "cli")], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == f"wrote {tmp_path / 'cli' / 'AUVPlantTracker.ssp'}"
    assert filecmp.cmp(tmp_path / "cli" / "AUVPlantTracker.ssp", p, shallow=False)
