"""examples/python runs and prints what it claims (examples/fmu is exercised by
tests/fmu/test_fmu_coupled.py)."""
import subprocess
import sys
from pathlib import Path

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
