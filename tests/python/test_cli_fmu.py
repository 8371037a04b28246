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
    # the SSP packs the FMI 2.0 FMUs: asking for FMI 3.0 must not silently write FMI 2.0
    (["fmu", "export", "AUVPlantTracker", "--fmi-version", "3"], ["--fmi-version", "FMI 2.0"]),
])
def test_fmu_usage_errors_exit_2(args, fragments):
    assert_user_error(run(*args), 2, *fragments)


def test_export_into_a_file_is_refused(tmp_path):
    target = tmp_path / "plain-file"
    target.write_text("")
    assert_user_error(run("fmu", "export", "AUVPlant", "-o", target), 2, "directory")


def test_check_sets_a_string_variable():
    """--set of a String variable passes the text: a valid waypoints string runs, a bad
    one reaches the FMU, which refuses it naming the row."""
    proc = run("fmu", "check", "AUVClosedLoop", "--set", "path_type=3", "--set",
               "waypoints=0,0;40,0;40,20", "--set", "waypoint_closed=false", "--stop-time", "2")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 .. 2 s, 21 output rows" in proc.stdout
    proc = run("fmu", "check", "AUVTracker", "--set", "path_type=3", "--set",
               "waypoints=0,0;4,x", "--stop-time", "1")
    assert proc.returncode == 1, proc.stdout
    lines = proc.stdout.strip().splitlines()
    assert lines[1].startswith("FAIL simulate CoSimulation")
    assert 'waypoints: row 1 "4,x" is not "x,y"' in lines[1]


def test_set_values_follow_the_variable_types():
    from auvtrack.cli.fmu import start_values

    types = {"m22": "Real", "waypoints": "String", "waypoint_closed": "Boolean",
             "path_type": "Integer"}
    got = start_values(["m22=290", "waypoints= 0,0;1,1 ", "waypoint_closed=True",
                        "path_type=3"], types)
    assert got == {"waypoints": " 0,0;1,1 ", "waypoint_closed": True, "m22": 290.0,
                   "path_type": 3.0}
    assert type(got["waypoint_closed"]) is bool
    assert start_values(["waypoint_closed=0"], types) == {"waypoint_closed": 0.0}
    # an unknown name is a number, as before (the FMU reports it cannot set it)
    assert start_values(["x_e0=1.5"], types) == {"x_e0": 1.5}


@pytest.mark.parametrize("item, fragment", [
    ("waypoint_closed=2", "--set waypoint_closed: a Boolean is true, false, 1 or 0 (got 2)"),
    ("waypoint_closed=yes", "--set waypoint_closed: 'yes' is not a number"),
    ("path_type=2.5", "--set path_type: an Enumeration must be a whole number (got 2.5)"),
    ("m22=0,0;1,1", "--set m22: '0,0;1,1' is not a number"),
])
def test_set_values_of_the_wrong_type_are_usage_errors(item, fragment):
    assert_user_error(run("fmu", "check", "AUVClosedLoop", "--set", item), 2, fragment)
