"""examples/python runs and prints what it claims (examples/fmu is exercised by
tests/fmu/test_fmu_coupled.py)."""
import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import CHECKED, PAPER_SCENARIO

ROOT = Path(__file__).resolve().parents[2]


def test_python_paper_scenario_example(tmp_path):
    png = tmp_path / "track.png"
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/python/paper_scenario.py"), "--plot", str(png)],
        capture_output=True, text=True, check=True, timeout=300).stdout
    rows = {line.split()[0]: line.split() for line in out.splitlines()[1:3]}
    # look-ahead converges (docs/theory.md#controllers: below 1e-4 by 100 s), paper-literal
    # stays ~1.67 m off
    assert float(rows["look-ahead"][3]) < PAPER_SCENARIO["settle_bound"]
    lit = CHECKED["paper_literal"]
    for column, key in ((1, "position_error_10s"), (3, "position_error_t_end")):
        assert float(rows["paper-literal"][column]) == pytest.approx(
            lit[key], abs=lit["position_error_abs_tol"]), key
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_python_current_example(tmp_path):
    out_dir = tmp_path / "figures"
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/python/current.py"), "--out", str(out_dir)],
        capture_output=True, text=True, check=True, timeout=300).stdout
    lines = out.splitlines()
    rows = {" ".join(line.split()[:2]): [float(v) for v in line.split()[2:]]
            for line in lines[1:3]}
    speed = lines[3].split()
    v_min, v_max = float(speed[2]), float(speed[4])
    assert 0.02 <= v_min < v_max <= 0.08
    known, unknown = rows["current known"], rows["current unknown"]
    # known: every error converges as without current (below 1e-4 after 100 s)
    assert max(known) < PAPER_SCENARIO["settle_bound"]
    # unknown: the look-ahead point stays within the quasi-static size of
    # docs/theory.md#the-steady-error-with-an-unknown-current, (0.42 .. 0.44 /s) |V_c| / K_P
    # (within its ~15 % second-order terms) for the speeds the current took
    assert 0.85 * 0.42 * v_min / 25.0 < unknown[2] < 1.15 * 0.44 * v_max / 25.0
    # while the vehicle crabs: heading and origin are off by the crab angle (tenths)
    assert unknown[1] > 0.05 and unknown[0] > 0.05
    for name in ("track_current_known.png", "track_current_unknown.png", "errors.png"):
        png = out_dir / name
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def load_example(name):
    found = importlib.util.spec_from_file_location(
        name, ROOT / "examples" / "python" / f"{name}.py")
    module = importlib.util.module_from_spec(found)
    found.loader.exec_module(module)
    return module


def test_python_lawnmower_example(tmp_path, capsys):
    lawnmower = load_example("lawnmower")
    png = tmp_path / "lawnmower.png"
    mission = lawnmower.main(["--out", str(png)])
    printed = capsys.readouterr().out
    path, table, legs, results = (mission[k] for k in ("path", "table", "legs", "results"))
    names = ["look-ahead", "paper-literal", "LOS", "ILOS", "ALOS"]
    assert list(table.index) == names and list(legs.index) == names
    assert all(name in printed for name in names) and f"wrote {png}" in printed
    # turns the vehicle can fly: the turn rate the path asks is a fraction of the steady
    # turn rate the yaw-torque limit sustains
    yaw_rate = lawnmower.vehicle_limits(mission["params"])[1]
    assert path.max_curvature * lawnmower.SPEED < 0.2 * yaw_rate

    # Every controller completes the mission: at the end the closest point is at the end
    # of the path (the paper-literal law, whose position error does not converge, within
    # a metre; the others on it), and the LOS family's closest-point state passed it.
    for name in names:
        assert path.length - 1.0 < table.loc[name, "s_final"] <= path.length + 1e-9, name
        if name != "paper-literal":
            assert table.loc[name, "s_final"] > path.length - 0.01, name
    for name in ("LOS", "ILOS", "ALOS"):
        assert results[name].controller_state["tau"][-1] > path.duration, name
        # 10 % faster than the path less what the turns cost: ahead of the reference and
        # past the path's end, so the reference-point metrics mix the geometry of legs
        assert table.loc[name, "along_track_final"] > 10.0, name
        assert table.loc[name, "cross_track_rms"] > 1.5 * table.loc[name, "path_error_rms"], name
    # The look-ahead controller is on schedule (its along-track error is millimetres), so
    # the reference point is the closest point and its cross-track is the path distance.
    assert abs(table.loc["look-ahead", "along_track_final"]) < 0.01
    assert table.loc["look-ahead", "cross_track_rms"] == pytest.approx(
        table.loc["look-ahead", "path_error_rms"], abs=0.01)
    # path_error_rms is the RMS (trapezoid rule) of the distance the example follows with
    # closest_point from point to point; the LOS family's runs end beyond the path's end.
    # Both are the same closest point of the same samples, to rounding (1e-12 m).
    for name in names:
        res = results[name]
        _, distance = lawnmower.follow_closest_point(path, res)
        t = np.asarray(res.t)
        ise = float(np.sum(0.5 * (distance[1:] ** 2 + distance[:-1] ** 2) * np.diff(t)))
        assert table.loc[name, "path_error_rms"] == pytest.approx(
            math.sqrt(ise / t[-1]), rel=1e-9, abs=1e-12), name

    # The gains ask for forces the thrusters can give: below the limits everywhere.
    assert (table["F_u_peak"] < lawnmower.F_U_MAX).all()
    assert (table["F_r_peak"] < lawnmower.F_R_MAX).all()
    assert (table[["F_u_saturated_fraction", "F_r_saturated_fraction"]] == 0.0).all().all()

    # At each leg end LOS holds the steady offset of docs/guidance.md (current unknown:
    # U_r = (U_d + sqrt(U_d^2 + 4 V_c^2)) / 2), downstream: to the left on the legs along
    # +x (legs 1, 3, 5), to the right on the way back. The margin covers what is left of
    # the turn's transient after 10 s (Delta / U_d) time constants and the spline's
    # residual curvature along the legs (measured: within 0.007 m).
    U_d, V_c = lawnmower.U_D, lawnmower.CURRENT_SPEED
    U_r = (U_d + math.sqrt(U_d**2 + 4 * V_c**2)) / 2
    Delta = lawnmower.controllers(mission["params"], path)["LOS"].lookahead_distance
    offset = Delta * math.tan(math.asin(V_c / U_r))
    assert offset == pytest.approx(0.45, abs=0.005)  # the value docs/guidance.md shows
    signs = [(-1) ** k for k in range(lawnmower.LEGS)]
    for leg, sign in zip(legs.columns, signs):
        los = legs.loc["LOS", leg]
        assert los == pytest.approx(sign * offset, abs=0.02), leg
        # the look-ahead controller, told nothing of the current either, is pushed
        # downstream, by its steady error: the same on every leg (mirrored)
        assert np.sign(legs.loc["look-ahead", leg]) == sign, leg
        assert abs(legs.loc["look-ahead", leg]) == pytest.approx(
            abs(legs.loc["look-ahead", "leg 1"]), abs=0.005), leg
        # ILOS and ALOS integrate the offset away; after each turn their integrators,
        # wound up by the turn's cross-track, overshoot and settle back within the leg.
        for name in ("ILOS", "ALOS"):
            assert abs(legs.loc[name, leg]) < 0.5 * abs(los), (name, leg)

    # the paper-literal law, whose position error does not converge, drifts metres off
    assert legs.loc["paper-literal"].abs().max() > 1.0

    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
