"""A campaign writing to a folder, killed (SIGKILL) or interrupted (SIGINT) in a
subprocess part-way, then resumed: the folder holds only whole chunks and no duplicate
run, Campaign.load reads the partial folder, and the resumed table has exactly the
requested rows with the values of an uninterrupted run.

The signal is sent once a given number of chunks is on disk, so the moment is inside the
campaign whatever the machine's speed; the child runs one run per chunk of a 600 s
scenario (tens of milliseconds each), so some chunks are still to do by then.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas.testing as pdt
import pytest
from cli_robustness import child_env

import auvtrack as at

pytest.importorskip("pyarrow")

RUNS = 40
CHILD = textwrap.dedent(
    """
    import sys
    import auvtrack as at
    from auvtrack import dist

    def campaign():
        base = at.Scenario.paper().replace(t_end=600.0)
        return at.Campaign(base, {"plant_params.m22": dist.Relative(0.2),
                                  "controller.kp": dist.Uniform(15.0, 35.0)},
                           n=RUNS, seed=11)

    if __name__ == "__main__":
        out, executor, resume = sys.argv[1], sys.argv[2], sys.argv[3] == "resume"
        try:
            campaign().run(executor=executor, workers=2, out=out, chunk_size=1,
                           progress=False, resume=resume)
        except KeyboardInterrupt:
            print("INTERRUPTED", flush=True)
            sys.exit(130)
        print("DONE", flush=True)
    """
).replace("RUNS", str(RUNS))


@pytest.fixture(scope="module")
def child(tmp_path_factory):
    path = tmp_path_factory.mktemp("campaign_child") / "campaign_child.py"
    path.write_text(CHILD)
    return path


@pytest.fixture(scope="module")
def uninterrupted(child):
    sys.path.insert(0, str(child.parent))
    try:
        import campaign_child
    finally:
        sys.path.remove(str(child.parent))
    return campaign_child.campaign().run(executor="threads", workers=2, progress=False).table


def start(child: Path, out: Path, executor: str, resume: bool = False) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(child), str(out), executor, "resume" if resume else "new"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=child_env(),
        start_new_session=True,
    )


def wait_for_chunks(proc: subprocess.Popen, out: Path, count: int, timeout: float = 120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the campaign ended before {count} chunks: {proc.communicate()}")
        folder = out / "runs"
        if folder.is_dir() and len(list(folder.glob("runs-*.parquet"))) >= count:
            return
        time.sleep(0.002)
    proc.kill()
    pytest.fail(f"no {count} chunks within {timeout} s")


def stored_runs(out: Path):
    return sorted(int(p.name.split("-")[1]) for p in (out / "runs").glob("runs-*.parquet"))


def check_partial_then_resume(child, out, executor, uninterrupted):
    runs = stored_runs(out)
    assert 0 < len(runs) < RUNS, runs
    partial = at.Campaign.load(out)
    assert list(partial.table["run"]) == runs  # every stored chunk whole, none twice
    assert partial.missing == sorted(set(range(RUNS)) - set(runs))
    expected = uninterrupted[uninterrupted["run"].isin(runs)].reset_index(drop=True)
    pdt.assert_frame_equal(partial.table, expected, check_exact=True)
    proc = start(child, out, executor, resume=True)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0 and stdout.strip() == "DONE", (stdout, stderr)
    final = at.Campaign.load(out)
    assert final.complete and list(final.table["run"]) == list(range(RUNS))
    pdt.assert_frame_equal(final.table, uninterrupted, check_exact=True)
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".tmp-")]


@pytest.mark.parametrize("executor", ["threads", "processes"])
def test_sigkill_then_resume(child, uninterrupted, tmp_path, executor):
    out = tmp_path / "study"
    proc = start(child, out, executor)
    wait_for_chunks(proc, out, 5)
    os.killpg(proc.pid, signal.SIGKILL)  # the process and its pool workers
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    check_partial_then_resume(child, out, executor, uninterrupted)


@pytest.mark.parametrize("executor", ["serial", "threads", "processes"])
def test_ctrl_c_stops_after_the_chunks_in_flight(child, uninterrupted, tmp_path, executor):
    out = tmp_path / "study"
    proc = start(child, out, executor)
    wait_for_chunks(proc, out, 3)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends the foreground group
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130 and stdout.strip() == "INTERRUPTED", (stdout, stderr)
    assert "Traceback" not in stderr, stderr
    # Nothing half-written is left behind by a clean stop.
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".tmp-")]
    check_partial_then_resume(child, out, executor, uninterrupted)
