"""Review of ``auvtrack.compare`` / ``comparison.study``: bad arguments are a ValueError
naming the argument before any run (not an AttributeError deep inside, nor a table of
"error" rows for an argument that can never work)."""

from __future__ import annotations

import math

import pytest

import auvtrack as at
from auvtrack import comparison

SHORT = comparison.Mission("short", at.Circle(), 20.0, (0.5, 1.0, 1.0))
NOMINAL = [comparison.Condition("nominal")]
ADAPTIVE = {"adaptive": comparison.default_controllers()["adaptive"]}


def _study(**kwargs):
    args = dict(controllers=ADAPTIVE, scenarios=[SHORT], conditions=NOMINAL, dt=1.0)
    args.update(kwargs)
    return comparison.study(**args)


@pytest.mark.parametrize("controllers", [
    ["adaptive"],  # names, not name -> factory (was dict()'s "sequence element" error)
    ["ab"],  # was read as {"a": "b"}: a row "a" failing with "'str' is not callable"
    {"look-ahead": at.InverseDynamicsController(at.VehicleParams.paper(), kp=1.0, kd=2.0)},
    {1: comparison.default_controllers()["adaptive"]},
    {"": comparison.default_controllers()["adaptive"]},
])
def test_controllers_must_map_names_to_factories(controllers):
    with pytest.raises(ValueError, match="^controllers"):
        _study(controllers=controllers)


@pytest.mark.parametrize("scenarios", [["circle"], SHORT, [SHORT, SHORT]])
def test_scenarios_must_be_distinct_missions(scenarios):
    with pytest.raises(ValueError, match="^scenarios"):
        _study(scenarios=scenarios)


@pytest.mark.parametrize("conditions", [["nominal"], NOMINAL[0], NOMINAL * 2])
def test_conditions_must_be_distinct_conditions(conditions):
    with pytest.raises(ValueError, match="^conditions"):
        _study(conditions=conditions)


def test_params_must_be_vehicle_params():
    with pytest.raises(ValueError, match="^params"):
        _study(params="paper")


@pytest.mark.parametrize("kwargs, name", [
    (dict(name=""), "name"),
    (dict(name="a/b"), "name"),  # the name is part of the figure's file name
    (dict(path="circle"), "path"),
    (dict(t_end=math.nan), "t_end"),
    (dict(t_end=-1.0), "t_end"),
    (dict(initial_error=(0.5, 1.0)), "initial_error"),
    (dict(initial_error=(0.5, math.inf, 1.0)), "initial_error"),
    (dict(U_d=0.0), "U_d"),
])
def test_a_bad_mission_is_refused_when_made(kwargs, name):
    args = dict(name="m", path=at.Circle(), t_end=20.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"^{name}"):
        comparison.Mission(**args)


@pytest.mark.parametrize("kwargs, name", [
    (dict(name=""), "name"),
    (dict(name="x\\y"), "name"),
    (dict(mismatch=-1.0), "mismatch"),
    (dict(mismatch=math.nan), "mismatch"),
    (dict(current=0.05), "current"),
])
def test_a_bad_condition_is_refused_when_made(kwargs, name):
    args = dict(name="c")
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"^{name}"):
        comparison.Condition(**args)


def test_good_arguments_still_run():
    table = _study(scenarios=(SHORT,), conditions=iter([comparison.Condition("x", mismatch=0.1)]))
    assert list(table.table["status"]) == ["ok"]
    assert table.table["scenario"].iloc[0] == "short, x"


def test_out_that_is_a_file_is_named_as_such(tmp_path, capsys):
    from auvtrack.cli import main

    target = tmp_path / "afile"
    target.write_text("not a directory\n")
    assert main(["compare", "--quick", "--out", str(target)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    # was "cannot create .../afile: File exists"
    assert err == [f"auvtrack compare: error: cannot create {target}: it exists and is not a "
                   "directory"], err
    assert target.read_text() == "not a directory\n"
