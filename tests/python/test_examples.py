"""examples/python runs and prints what it claims (examples/fmu is exercised by
tests/fmu/test_fmu_coupled.py)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_python_paper_scenario_example(tmp_path):
    png = tmp_path / "track.png"
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/python/paper_scenario.py"), "--plot", str(png)],
        capture_output=True, text=True, check=True, timeout=300).stdout
    rows = {line.split()[0]: line.split() for line in out.splitlines()[1:3]}
    # look-ahead converges (SPEC 6: below 1e-4 by 100 s), paper-literal stays ~1.67 m off
    assert float(rows["look-ahead"][3]) < 1e-4
    assert float(rows["paper-literal"][3]) == pytest.approx(1.68, abs=0.02)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
