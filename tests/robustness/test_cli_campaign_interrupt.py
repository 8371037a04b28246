"""Ctrl-C (SIGINT) during ``auvtrack campaign``, in subprocesses: status 130, one line on
stderr, no traceback, no ``report.md`` (a stale one from an earlier run removed before
the runs), only whole chunks of rows; then ``--resume`` completes the folder with exactly
the rows of an uninterrupted run.

The interrupt is sent once the first chunk of rows is stored (in the runs) and once the
first figure starts being written (after the runs), so both moments are hit whatever the
machine's speed."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_robustness import INTERRUPTED, leftovers, png_is_complete
from test_cli_interrupt import _interrupt, _start, _wait_for, _writing

import auvtrack as at
from auvtrack.campaign import _report
from auvtrack.cli.campaign import read_study

STUDY = """\
n = 48
seed = 5
trajectories_dt = 1.0
headline = ["e_p_rms", "F_u_abs_int"]
[base]
t-end = 20.0
initial-error = [0.5, 1.0, 1.0]
[vary]
"plant_params.m22" = { dist = "Relative", fraction = 0.2 }
"""


def _rows_stored(out: Path):
    runs = out / "runs"
    return lambda: runs.is_dir() and any(p.name.startswith("runs-") and p.suffix == ".parquet"
                                         for p in runs.iterdir())


@pytest.mark.parametrize("moment", ["runs", "figures"])
def test_sigint_then_resume(tmp_path, moment):
    study = tmp_path / "study.toml"
    study.write_text(STUDY, encoding="utf-8")
    out = tmp_path / "o"
    out.mkdir()
    (out / _report.REPORT_NAME).write_text("stale report of an earlier run\n")
    argv = ["campaign", study, "--out", out, "-q", "--executor", "threads", "--workers", "2"]
    proc = _start(argv, tmp_path)
    trigger = _rows_stored(out) if moment == "runs" else _writing(out, "envelope_e_p.png")
    assert _wait_for(proc, trigger, timeout=300.0), f"{moment}: never reached"
    status, stdout, stderr = _interrupt(proc)
    assert "Traceback" not in stderr, stderr[-3000:]
    assert status == INTERRUPTED, (status, stderr[-3000:])
    assert stderr.strip().splitlines() == ["auvtrack campaign: interrupted"], stderr
    assert stdout == ""
    assert not (out / _report.REPORT_NAME).exists()
    assert leftovers(out) == [] and leftovers(out / "runs") == []
    for png in out.glob("*.png"):
        assert png_is_complete(png), png.name
    partial = at.Campaign.load(out)
    assert len(partial.table) > 0 and not partial.table["run"].duplicated().any()
    # complete it
    proc = _start(argv + ["--resume"], tmp_path)
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr[-3000:]
    done = at.Campaign.load(out)
    assert done.complete and len(done.table) == 48
    expected = read_study(str(study)).campaign.run(executor="serial", progress=False).table
    assert done.table.equals(expected)
    assert (out / _report.REPORT_NAME).exists()
