"""Property-based robustness of the Python API: every public constructor and call, fed
NaN, infinities, huge, tiny, negative and zero numbers, wrong types and wrong shapes,
half-built objects, garbage pickle states, re-entrant callbacks and threads, ends with a
finite result or a clean exception of the documented type (see docs/python.md, "Errors
and guarantees"), never with a crash, a hang or a non-finite result.

Each group runs in a worker subprocess (api_worker.py, hypothesis derandomized with a
bounded number of examples): a crash fails the group naming the last case it started, a
hang fails it at the timeout."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("hypothesis")

WORKER = Path(__file__).with_name("api_worker.py")
GROUPS = ["paths", "vehicle", "controllers", "reference", "simulate", "objects", "callbacks"]
TIMEOUT = 240  # s per group; each takes a few seconds


def run_group(group):
    env = dict(os.environ, PYTHONFAULTHANDLER="1")
    try:
        proc = subprocess.run([sys.executable, str(WORKER), group], capture_output=True,
                              text=True, timeout=TIMEOUT, env=env)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        cases = [line for line in out.splitlines() if line.startswith("CASE")]
        pytest.fail(f"group {group} hung (> {TIMEOUT} s) in {cases[-1] if cases else '?'}")
    return proc


@pytest.mark.parametrize("group", GROUPS)
def test_api_group(group):
    proc = run_group(group)
    lines = proc.stdout.splitlines()
    cases = [line[5:] for line in lines if line.startswith("CASE ")]
    if proc.returncode != 0 or f"DONE {group}" not in lines:
        pytest.fail(f"group {group} crashed (exit {proc.returncode}) in case "
                    f"{cases[-1] if cases else '?'}\n{proc.stderr[-3000:]}")
    failures = [json.loads(line[5:]) for line in lines if line.startswith("FAIL ")]
    assert not failures, "\n".join(f"{f['target']}: {f['message']}" for f in failures)
    minimum = 5 if group == "callbacks" else 50
    assert len(cases) >= minimum, f"group {group} ran only {len(cases)} cases"
