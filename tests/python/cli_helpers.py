"""Helpers of the command-line tests: run ``auvtrack`` in a subprocess, check errors."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

SCRIPT = Path(sys.executable).with_name("auvtrack")


def run_env():
    env = dict(os.environ)
    # Exercise the headless path of auvtrack.plot: no display, no backend chosen.
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env.pop("MPLBACKEND", None)
    return env


def run(*args, cwd=None, script=False, timeout=900):
    """Run the command line: ``python -m auvtrack`` or the installed console script."""
    cmd = [str(SCRIPT)] if script else [sys.executable, "-m", "auvtrack"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True,
                          cwd=cwd, env=run_env(), timeout=timeout)


def assert_user_error(proc, status, *fragments):
    """Exit status as given; exactly one line on stderr, no traceback, naming the problem."""
    assert proc.returncode == status, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert lines[0].startswith("auvtrack")
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    assert len(set(header)) == len(header), "duplicate column names"
    return {name: body[:, i] for i, name in enumerate(header)}
