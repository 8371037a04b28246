"""Ctrl-C (SIGINT) during ``auvtrack`` commands, in subprocesses: the status is always
130 with one line on stderr and no traceback; the output directory holds only complete
files (every PNG whole to its IEND chunk with valid CRCs, the CSV with every row,
``report.md`` only together with the full set) and no temporary file.

The interrupt is sent at fixed delays after the command has started (in the simulations,
the figures) and as soon as a given file starts being written (a figure, paper.csv),
so the interesting moments are hit whatever the machine's speed. A KeyboardInterrupt that
Python swallows (raised in a garbage-collection callback or a ``__del__``) must still end
the command with 130, never 0.
"""

from __future__ import annotations

import csv
import math
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from cli_robustness import INTERRUPTED, check_interrupted_directory, child_env, leftovers

import auvtrack as at
from auvtrack.paper import CSV_NAME, REPORT_NAME
from auvtrack.plot import PAPER_FIGURES

STALE_REPORT = "stale report of an earlier run\n"
PAPER_FILES = sorted([*PAPER_FIGURES, CSV_NAME, REPORT_NAME])


@pytest.fixture(scope="module")
def paper_grid():
    """The paper scenario's output times (the rows paper.csv must hold)."""
    return at.Scenario.paper().run().t


def _start(argv, cwd):
    return subprocess.Popen([sys.executable, "-m", "auvtrack", *map(str, argv)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=child_env())


def _wait_for(proc, condition, timeout=60.0):
    """Poll ``condition()`` every 2 ms until it holds (True) or the process ends (False)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.002)
    raise AssertionError("the condition never came")


def _interrupt(proc, timeout=60.0):
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def _writing(directory: Path, name: str):
    """True once ``name`` is being written in ``directory``: its temporary file (or the
    file itself, for a writer that does not use one) exists."""
    return lambda: any(p.name == name or p.name.startswith(f".{name}.")
                       for p in directory.iterdir())


def _check_csv(path: Path, grid):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    assert len(body) == len(grid), f"{path.name}: {len(body)} of {len(grid)} rows"
    assert all(len(row) == len(header) for row in body), f"{path.name}: a short row"
    t = [float(row[header.index("lookahead.t")]) for row in body]
    assert t[0] == grid[0] and t[-1] == grid[-1]
    assert all(math.isfinite(float(v)) for v in body[-1])


def _check_paper_directory(out: Path, grid):
    return check_interrupted_directory(
        out, PAPER_FILES, CSV_NAME, lambda path: _check_csv(path, grid), REPORT_NAME,
        STALE_REPORT, lambda text: text.endswith("\n") and "## Data" in text)


TRIGGERS = {
    "0.5 s": 0.5, "1 s": 1.0, "2 s": 2.0, "4 s": 4.0,
    "first figure": "fig03_F_u.png", "last figure": "track.png", "csv": CSV_NAME,
}


@pytest.mark.parametrize("trigger", list(TRIGGERS))
def test_sigint_during_paper(tmp_path, paper_grid, trigger):
    out = tmp_path / "paper"
    proc = _start(["paper", "--out", out], tmp_path)
    when = TRIGGERS[trigger]
    # the command (and its SIGINT handler) runs once it has made the output directory
    assert _wait_for(proc, out.is_dir), proc.communicate()
    if isinstance(when, float):
        time.sleep(when)
    else:
        assert _wait_for(proc, _writing(out, when)), f"{when} was never written"
    status, stdout, stderr = _interrupt(proc)
    assert "Traceback" not in stderr, stderr[-3000:]
    names = _check_paper_directory(out, paper_grid)
    if status == 0:
        # a fixed delay can outlast the whole command on a fast machine: it finished
        # before the signal came, and then the set is complete
        assert isinstance(when, float), f"finished before the signal at {when}"
        assert names == PAPER_FILES, names
        return
    assert status == INTERRUPTED, (status, stderr[-3000:])
    assert stderr.strip().splitlines() == ["auvtrack paper: interrupted"], stderr
    if not isinstance(when, float):
        # interrupted while writing a file that comes before the report
        assert REPORT_NAME not in names, names


def test_interrupted_paper_run_leaves_no_stale_report(tmp_path, paper_grid):
    # a directory holding an earlier run's report: the report marks a complete set, so
    # an interrupted run must not leave the old one beside its new, partial files
    out = tmp_path / "paper"
    out.mkdir()
    (out / REPORT_NAME).write_text(STALE_REPORT)
    proc = _start(["paper", "--out", out], tmp_path)
    assert _wait_for(proc, _writing(out, "fig04_F_r.png")), "fig04 was never written"
    status, _, stderr = _interrupt(proc)
    assert status == INTERRUPTED, (status, stderr[-3000:])
    names = _check_paper_directory(out, paper_grid)
    assert "fig03_F_u.png" in names and REPORT_NAME not in names, names


def test_sigint_while_simulate_writes_csv_and_plot(tmp_path):
    # a long CSV (200 001 rows): interrupted while it is written, it is not left behind
    argv = ["simulate", "--t-end", "2000", "--dt", "0.01", "--out", "run.csv",
            "--plot", "run.png"]
    proc = _start(argv, tmp_path)
    assert _wait_for(proc, _writing(tmp_path, "run.csv"))
    status, _, stderr = _interrupt(proc)
    assert status == INTERRUPTED, stderr
    assert stderr.strip().splitlines() == ["auvtrack simulate: interrupted"], stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []


SWALLOWED = """\
import gc, os, signal, sys, time
import auvtrack.cli.reference as command
from auvtrack.cli import main

MODE, OUT = sys.argv[1], sys.argv[2]
original = command.run
fired = []


def interrupt_here():
    # SIGINT to ourselves; its handler runs (and raises) inside this function, which
    # Python called from a place where it cannot propagate the KeyboardInterrupt
    fired.append(1)
    os.kill(os.getpid(), signal.SIGINT)
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        pass


class Doomed:
    def __del__(self):
        interrupt_here()


def gc_callback(phase, info):
    if phase == "start" and not fired:
        interrupt_here()


def run(args):
    if MODE == "gc":
        gc.callbacks.append(gc_callback)
        try:
            gc.collect()
        finally:
            gc.callbacks.remove(gc_callback)
    else:
        obj = Doomed()
        del obj
    assert fired
    print("the command went on", file=sys.stdout, flush=True)
    return original(args)


command.run = run
sys.exit(main(["reference", "--t-end", "1", "--out", OUT]))
"""


@pytest.mark.parametrize("mode", ["gc", "del"])
def test_interrupt_swallowed_in_a_callback_still_exits_130(tmp_path, mode):
    script = tmp_path / "swallow.py"
    script.write_text(textwrap.dedent(SWALLOWED))
    proc = subprocess.run([sys.executable, str(script), mode, str(tmp_path / "ref.csv")],
                          capture_output=True, text=True, timeout=60, env=child_env())
    # Python swallowed the KeyboardInterrupt and the command went on to the end ...
    assert "the command went on" in proc.stdout, proc.stderr
    # ... but the interrupt was recorded: status 130, one line, no "Exception ignored"
    assert proc.returncode == INTERRUPTED, (proc.returncode, proc.stderr)
    assert proc.stderr.strip().splitlines() == ["auvtrack reference: interrupted"], proc.stderr
    # what it wrote is complete (the command finished its file before it stopped)
    assert leftovers(tmp_path) == []
    if (tmp_path / "ref.csv").exists():
        assert len((tmp_path / "ref.csv").read_text().splitlines()) == 12
