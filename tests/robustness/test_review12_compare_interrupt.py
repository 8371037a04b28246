"""Ctrl-C (SIGINT) during ``auvtrack compare``, in subprocesses: status 130, one line on
stderr, only complete files and no temporary file; ``comparison.md`` (which links every
figure) only together with the full set of its run, never a stale one beside new files.

The interrupt is sent 1 s after the start (in the runs) and as soon as a given file starts
being written (the first and the last figure, the CSV), so the moments are hit whatever the
machine's speed."""

from __future__ import annotations

import csv
import time
from pathlib import Path

import pytest
from cli_robustness import INTERRUPTED, check_interrupted_directory
from test_cli_interrupt import _interrupt, _start, _wait_for, _writing

from auvtrack import comparison

STALE = "stale comparison of an earlier run\n"
ROWS = (len(comparison.default_controllers()) * len(comparison.default_missions())
        * len(comparison.default_conditions()))
FILES = sorted([comparison.CSV_NAME, comparison.MARKDOWN_NAME]
               + [f"track_{m.name}_{c.name}.png" for m in comparison.default_missions()
                  for c in comparison.default_conditions()]
               + [f"bar_{key}.png" for key in comparison.BAR_METRICS])
TRIGGERS = [1.0, "track_circle_nominal.png", "bar_F_r_abs_int.png", comparison.CSV_NAME]


def _check_csv(path: Path):
    with open(path, newline="") as fh:
        assert len(list(csv.reader(fh))) == 1 + ROWS


def _check_directory(out: Path):
    return check_interrupted_directory(
        out, FILES, comparison.CSV_NAME, _check_csv, comparison.MARKDOWN_NAME, STALE,
        lambda text: comparison.MARKER_END in text)


@pytest.mark.parametrize("trigger", TRIGGERS)
def test_sigint_while_compare_writes(tmp_path, trigger):
    out = tmp_path / "comparison"
    if not isinstance(trigger, float):
        out.mkdir()
        (out / comparison.MARKDOWN_NAME).write_text(STALE)
    proc = _start(["compare", "--quick", "--out", out], tmp_path)
    if isinstance(trigger, float):
        # the command (and its SIGINT handler) runs once it has made the output directory;
        # a signal during Python's start-up would be the interpreter's, not the command's
        assert _wait_for(proc, out.is_dir)
        time.sleep(trigger)
    else:
        assert _wait_for(proc, _writing(out, trigger), timeout=300.0), f"{trigger} never written"
    status, _, stderr = _interrupt(proc)
    assert "Traceback" not in stderr, stderr[-3000:]
    if status == 0:  # a fixed delay may outlast the command: then the set is complete
        assert isinstance(trigger, float), f"finished before the signal at {trigger}"
        assert _check_directory(out) == FILES
        return
    assert status == INTERRUPTED, (status, stderr[-3000:])
    assert stderr.strip().splitlines() == ["auvtrack compare: interrupted"], stderr
    # only complete files; the report only with the full set
    names = _check_directory(out)
    if not isinstance(trigger, float):
        # interrupted while writing a file that comes before the Markdown report
        assert comparison.MARKDOWN_NAME not in names, names
