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
