"""``auvtrack simulate --metrics`` and ``--metrics-json FILE``: the printed table (sorted,
units, the same numbers as the Python API) and the JSON file (exactly the API's values,
NaN as null), and the errors (stdout taken by --out -, an unwritable file)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os

import pytest

import auvtrack as at
from auvtrack.cli import main
from auvtrack.cli.parser import build_parser
from auvtrack.cli.simulate import scenario_from_args

from cli_helpers import assert_user_error
from cli_helpers import run as run_process

ARGS = ("--initial-error", "0.5", "1", "1", "--t-end", "60", "--F-u-max", "2000")


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def api_metrics(*argv):
    """The metrics of the scenario the same options describe, through the Python API."""
    return scenario_from_args(build_parser().parse_args(["simulate", *argv])).run().metrics()


def printed_metrics(stdout):
    """{name: (value text, unit)} of the lines after the 'metrics' heading."""
    lines = stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("metrics"))
    table = {}
    for line in lines[start + 1 :]:
        if not line.startswith("  "):
            break
        name, rest = (part.strip() for part in line.split("=", 1))
        value, _, unit = rest.partition(" ")
        if value == "nan":
            value, unit = "nan", unit.replace("(never)", "").strip()
        table[name] = (value, unit)
    return table


def test_metrics_prints_every_metric_sorted_with_its_unit():
    status, out, err = run(["simulate", *ARGS, "--metrics"])
    assert status == 0, err
    expected = api_metrics(*ARGS)
    table = printed_metrics(out)
    assert list(table) == sorted(expected) == sorted(at.METRIC_UNITS)
    for name, (text, unit) in table.items():
        assert unit == ("" if at.METRIC_UNITS[name] == "1" else at.METRIC_UNITS[name]), name
        value = expected[name]
        if math.isnan(value):
            assert text == "nan", name
        else:
            assert float(text) == float(f"{value:.5g}"), name
    # The summary comes first, unchanged.
    assert out.startswith("circle path, lookahead controller, t = 0 .. 60 s")
    assert float(table["F_u_peak"][0]) == 2000.0  # the limit is hit at the start
    # path_error of the circle: every statistic printed, measured (not NaN), in metres.
    path_error = {name: cell for name, cell in table.items() if name.startswith("path_error_")}
    assert sorted(path_error) == sorted(
        f"path_error_{s}" for s in ("iae", "ise", "itae", "rms", "max", "final", "settling")
    )
    assert all(text != "nan" for text, _ in path_error.values())
    assert path_error["path_error_iae"][1] == "m s" and path_error["path_error_max"][1] == "m"
    assert float(path_error["path_error_max"][0]) == float(f"{expected['path_error_max']:.5g}")


def test_quiet_still_prints_the_requested_metrics():
    status, out, _ = run(["simulate", *ARGS, "-q", "--metrics"])
    assert status == 0
    assert out.splitlines()[0].startswith("metrics")
    assert len(out.splitlines()) == 1 + len(at.METRIC_UNITS)
    status, out, _ = run(["simulate", *ARGS, "-q"])
    assert status == 0 and out == ""


def test_metrics_json_writes_the_api_values(tmp_path):
    target = tmp_path / "new" / "m.json"
    # A disturbance the controller does not know: the position error never settles.
    argv = (*ARGS, "--disturbance", "0", "2", "0")
    status, out, err = run(["simulate", *argv, "--metrics-json", target])
    assert status == 0, err
    assert f"wrote {target}" in out
    assert "metrics (" not in out  # printed only with --metrics
    text = target.read_text(encoding="utf-8")
    written = json.loads(text)
    expected = api_metrics(*argv)
    assert list(written) == sorted(expected)
    assert math.isnan(expected["e_p_settling"]) and written["e_p_settling"] is None
    for name, value in expected.items():
        if math.isnan(value):
            assert written[name] is None, name
        else:
            assert written[name] == value, name  # JSON keeps every digit of a double
    assert "NaN" not in text
    assert isinstance(written["path_error_iae"], float) and written["path_error_iae"] > 0
    assert [p.name for p in target.parent.iterdir()] == ["m.json"]  # no temporary left


def test_metrics_with_csv_on_stdout_is_a_usage_error():
    proc = run_process("simulate", *ARGS, "--out", "-", "--metrics")
    assert_user_error(proc, 2, "--metrics", "--out -", "--metrics-json")
    assert proc.stdout == ""


def test_unwritable_metrics_json_is_a_one_line_error(tmp_path):
    proc = run_process("simulate", *ARGS, "--metrics-json", str(tmp_path))
    assert_user_error(proc, 1, "cannot write", str(tmp_path))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("value", ["", "a\0b"])
def test_metrics_json_needs_a_file_name(value):
    with pytest.raises(SystemExit) as exc, contextlib.redirect_stderr(io.StringIO()):
        build_parser().parse_args(["simulate", "--metrics-json", value])
    assert exc.value.code == 2
