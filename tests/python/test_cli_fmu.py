"""``auvtrack fmu list | export | check`` against the FMUs installed with the package."""

from __future__ import annotations

import pytest

import auvtrack.fmu

from cli_helpers import assert_user_error, run

NAMES = ["AUVClosedLoop", "AUVPlant", "AUVTracker"]


def test_list_shows_every_installed_fmu():
    proc = run("fmu", "list")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert [line.split()[0] for line in lines] == NAMES
    for line, name in zip(lines, NAMES):
        assert line.split()[1] == str(auvtrack.fmu.path(name))


@pytest.mark.parametrize("name", NAMES)
def test_export_then_check_passes(tmp_path, name):
    proc = run("fmu", "export", name, "-o", "fmus", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    exported = tmp_path / "fmus" / f"{name}.fmu"
    assert proc.stdout.strip() == f"wrote fmus/{name}.fmu"
    assert exported.read_bytes() == auvtrack.fmu.path(name).read_bytes()
    proc = run("fmu", "check", exported)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0].startswith("PASS validate")
    simulated = [line for line in lines if line.startswith("PASS simulate")]
    expected = 2 if name == "AUVPlant" else 1  # AUVPlant: co-simulation and model exchange
    assert len(simulated) == expected, lines
    assert all("all finite" in line and "0 .. 10 s" in line for line in simulated)
    assert lines[-1] == f"{name}.fmu: all checks passed"


def test_check_by_name_uses_the_shipped_fmu():
    proc = run("fmu", "check", "AUVTracker", "--stop-time", "2")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 .. 2 s, 21 output rows" in proc.stdout


def test_check_reports_a_broken_archive(tmp_path):
    bad = tmp_path / "broken.fmu"
    bad.write_bytes(b"not a zip archive")
    proc = run("fmu", "check", bad)
    assert proc.returncode == 1
    assert proc.stdout.splitlines()[0].startswith("FAIL validate")
    assert proc.stdout.strip().endswith("broken.fmu: FAILED")


def test_check_with_start_values(tmp_path):
    proc = run("fmu", "check", "AUVClosedLoop", "--set", "m22=290", "--stop-time", "5")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # A start value violating a constraint (m11 < 0): the FMU refuses to leave
    # initialization (fmi2Error), so the simulation check fails and the status is 1.
    proc = run("fmu", "check", "AUVClosedLoop", "--set", "m11=-1")
    assert proc.returncode == 1, proc.stdout
    lines = proc.stdout.strip().splitlines()
    assert lines[0].startswith("PASS validate")
    assert lines[1].startswith("FAIL simulate CoSimulation")
    assert lines[-1] == "AUVClosedLoop.fmu: FAILED"
    assert_user_error(run("fmu", "check", "AUVPlant", "--set", "m11"), 2, "--set")


@pytest.mark.parametrize("args, fragments", [
    (["fmu", "export", "AUVBoat"], ["name", "AUVClosedLoop"]),
    (["fmu", "check", "no-such.fmu"], ["no such FMU file"]),
    (["fmu", "frobnicate"], ["invalid choice"]),
    (["fmu", "export"], ["NAME"]),
])
def test_fmu_usage_errors_exit_2(args, fragments):
    assert_user_error(run(*args), 2, *fragments)


def test_export_into_a_file_is_refused(tmp_path):
    target = tmp_path / "plain-file"
    target.write_text("")
    assert_user_error(run("fmu", "export", "AUVPlant", "-o", target), 2, "directory")
