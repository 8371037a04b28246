"""``auvtrack campaign STUDY.toml --out DIR``: the two example studies run (with a small
``--n``), the stored rows equal ``Campaign(...).run()`` of the same definition built
through the Python API, the printed summary equals pandas' statistics of the table, the
figures and report.md are written, ``--resume`` completes a partial folder, and every
bad study key is a usage error naming the key."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

import auvtrack as at
from auvtrack import dist, missions
from auvtrack.campaign import _report
from auvtrack.cli import main

from cli_helpers import assert_user_error, run

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "campaigns"
PAPER_STUDY = EXAMPLES / "paper_uncertainty.toml"
WAYPOINT_STUDY = EXAMPLES / "waypoint_current.toml"


def paper_campaign(n):
    """examples/campaigns/paper_uncertainty.toml, written with the Python API."""
    base = at.Scenario.paper().replace(t_end=150.0, initial_error=(0.5, 1.0, 1.0))
    vary = {f"plant_params.{k}": dist.Relative(0.3)
            for k in ("m11", "m22", "m33", "Xuu", "Yvv", "Nrr")}
    vary["initial_error"] = dist.Normal((0.5, 1.0, 1.0), (0.2, 0.2, 0.1))
    return at.Campaign(base, vary, n=n, seed=1, window=(50.0, 150.0))


def waypoint_campaign(n):
    """examples/campaigns/waypoint_current.toml, written with the Python API."""
    waypoints, _ = missions.lawnmower_waypoints(legs=2, leg_length=40.0, leg_spacing=20.0,
                                                waypoint_step=5.0)
    path = at.WaypointPath(waypoints, speed=0.5)
    base = at.Scenario.paper().replace(path=path, t_end=path.duration,
                                       initial_error=(0.0, 1.0, 0.0),
                                       current=at.ConstantCurrent(0.1, 0.0))
    vary = {"current.speed": [0.0, 0.05, 0.1], "current.direction": [0.0, math.pi / 2],
            "initial_error.1": dist.Uniform(-1.0, 1.0)}
    return at.Campaign(base, vary, n=n, seed=2, window=(50.0, 220.0))


def _figures(out: Path, headline, inputs=True):
    names = {f"envelope_{s}.png" for s in _report.ENVELOPES}
    names |= {f"hist_{k}.png" for k in headline}
    if inputs:
        names |= {f"scatter_{k}.png" for k in headline}
    return names


def _summary_rows(stdout):
    """metric -> the printed numbers (mean, std, 5 %, 50 %, 95 %)."""
    rows = {}
    for line in stdout.splitlines():
        words = line.split()
        if words and words[0] in at.METRIC_UNITS:
            rows[words[0]] = [float(w) for w in words[-5:]]
    return rows


def test_paper_uncertainty_example(tmp_path):
    out = tmp_path / "study"
    proc = run("campaign", PAPER_STUDY, "--out", out, "--n", "3", "--executor", "serial")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    stored = at.Campaign.load(out)
    assert stored.complete and len(stored.table) == 3
    # the same definition through the Python API: the same rows, bit for bit
    expected = paper_campaign(3).run(executor="serial", progress=False).table
    assert stored.table.equals(expected)
    assert (stored.table["status"] == "ok").all()
    # the summary printed is pandas' of the table, to the 5 digits shown
    rows = _summary_rows(proc.stdout)
    assert list(rows) == list(_report.HEADLINE)
    for key, printed in rows.items():
        values = expected[key].astype(float)
        numbers = [values.mean(), values.std(), *(values.quantile(q) for q in (.05, .5, .95))]
        for shown, value in zip(printed, numbers):
            assert shown == float(f"{value:.5g}"), (key, shown, value)
    assert "runs: 3, ok: 3, failed: 0" in proc.stdout
    names = {p.name for p in out.iterdir()}
    assert _figures(out, _report.HEADLINE) <= names
    report = (out / _report.REPORT_NAME).read_text(encoding="utf-8")
    for name in _figures(out, _report.HEADLINE):
        assert f"]({name})" in report
    assert "`plant_params.m22`: Relative(fraction=0.3)" in report


def test_waypoint_current_example(tmp_path):
    out = tmp_path / "study"
    proc = run("campaign", WAYPOINT_STUDY, "--out", out, "--n", "1", "-q")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""  # -q: no bar, no summary
    stored = at.Campaign.load(out)
    assert len(stored.table) == 6 and stored.complete
    expected = waypoint_campaign(1).run(executor="serial", progress=False).table
    assert stored.table.equals(expected)
    # the current, unknown to the controller, keeps the vehicle off the path: the
    # stronger, the further (0.2 m at 0.1 m/s across the legs)
    t = stored.table
    for direction in (0.0, math.pi / 2):
        rms = t[t["current.direction"] == direction].set_index("current.speed")["path_error_rms"]
        assert rms[0.0] < 1e-3 < rms[0.05] < rms[0.1]
    headline = ["path_error_rms", "path_error_max", "e_p_rms", "F_u_abs_int"]
    assert _figures(out, headline) <= {p.name for p in out.iterdir()}
    assert (out / _report.REPORT_NAME).exists()


def test_the_lawnmower_file_is_the_missions_lawnmower():
    from auvtrack.cli.waypoints import read_waypoints

    waypoints, _ = missions.lawnmower_waypoints(legs=2, leg_length=40.0, leg_spacing=20.0,
                                                waypoint_step=5.0)
    assert np.array_equal(np.array(read_waypoints(str(EXAMPLES / "lawnmower.toml"))), waypoints)


def test_summary_is_pandas_of_the_table():
    table = paper_campaign(5).run(executor="serial", progress=False).table
    table.loc[2, "status"] = "infeasible"  # a failed row is left out of the statistics
    s = _report.summary(table, ["e_p_rms", "F_u_abs_int"])
    ok = table[table["status"] == "ok"]
    for key in ("e_p_rms", "F_u_abs_int"):
        assert s.table.loc[key, "mean"] == ok[key].mean()
        assert s.table.loc[key, "std"] == ok[key].std()
        assert s.table.loc[key, "p95"] == ok[key].quantile(0.95)
    assert s.failed == 1 and s.statuses == {"infeasible": 1, "ok": 4}
    assert _report.format_summary(s).splitlines()[-1] == "runs: 5, ok: 4, failed: 1 (infeasible 1)"


def _study(tmp_path, text, name="study.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


GOOD = """\
n = 2
[base]
t-end = 5.0
[vary]
"plant_params.m22" = { dist = "Relative", fraction = 0.1 }
"""


def _campaign(argv, capsys):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("text, fragments", [
    ("sed = 1\n" + GOOD, ["unknown key 'sed'"]),
    (GOOD.replace("t-end", "t-ende"), ["[base] t-ende", "unknown key"]),
    (GOOD.replace("[base]", "[base]\nplot = 'x.png'"), ["[base] plot", "output option"]),
    (GOOD.replace("[base]", "[base]\nradius = -1"), ["[base]", "--radius", "> 0"]),
    (GOOD.replace("[base]", "[base]\npath = 'line'\nradius = 3"), ["[base]", "--radius"]),
    (GOOD.replace("[base]", "[base]\nrate = 0"), ["[base]", "rate"]),
    (GOOD.replace("[base]", "[base]\nclosed = 1"), ["[base] closed", "true or false"]),
    (GOOD.replace("Relative", "Gamma"), ["[vary] plant_params.m22", "dist must be one of"]),
    (GOOD.replace("fraction", "fracton"), ["[vary] plant_params.m22", "no argument 'fracton'"]),
    (GOOD.replace("fraction = 0.1", "mean = 1.0").replace("Relative", "Normal"),
     ["[vary] plant_params.m22", "Normal needs std"]),
    (GOOD.replace("fraction = 0.1", "fraction = -0.1"), ["plant_params.m22", "fraction"]),
    (GOOD.replace("plant_params.m22", "plant_params.m99"), ["plant_params.m99", "valid fields"]),
    (GOOD.replace('{ dist = "Relative", fraction = 0.1 }', "3"),
     ["[vary] plant_params.m22", "expected a list"]),
    (GOOD.replace('"plant_params.m22" = { dist = "Relative", fraction = 0.1 }', ""),
     ["[vary] must be a table"]),
    (GOOD.replace("n = 2", "n = 0"), ["n: must be an integer >= 1"]),
    (GOOD.replace("n = 2", "n = 2\nseed = -1"), ["seed: must be an integer >= 0"]),
    (GOOD.replace("n = 2", "n = 2\nheadline = ['e_q_rms']"), ["headline", "'e_q_rms'"]),
    (GOOD.replace("n = 2", "n = 2\nmetrics_window = [1]"), ["metrics_window"]),
    (GOOD.replace("n = 2", "n = 2\ntrajectories_dt = 0"), ["trajectories_dt", "> 0"]),
    (GOOD.replace("n = 2", "n = 2\nbase = 1"), ["invalid TOML"]),
    ("n = [", ["invalid TOML"]),
])
def test_bad_study_files_are_usage_errors(tmp_path, capsys, text, fragments):
    study = _study(tmp_path, text)
    status, out, err = _campaign(["campaign", study, "--out", tmp_path / "o", "-q"], capsys)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("auvtrack campaign: error: "), err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert out == ""
    assert not (tmp_path / "o").exists()  # nothing ran


@pytest.mark.parametrize("argv, fragments", [
    (["--workers", "0"], ["--workers", "[1, 2**31)"]),
    (["--n", "nan"], ["--n", "invalid int"]),
    (["--executor", "gpu"], ["--executor", "invalid choice"]),
    (["--scheduler", "tcp://127.0.0.1:1", "--executor", "threads"], ["--scheduler", "dask"]),
])
def test_bad_options_are_usage_errors(tmp_path, capsys, argv, fragments):
    study = _study(tmp_path, GOOD)
    status, _, err = _campaign(["campaign", study, "--out", tmp_path / "o", *argv], capsys)
    assert status == 2, err
    assert len(err.strip().splitlines()) == 1
    for fragment in fragments:
        assert fragment in err


def test_missing_study_file_is_a_usage_error(tmp_path):
    proc = run("campaign", tmp_path / "none.toml", "--out", tmp_path / "o")
    assert_user_error(proc, 2, "no such file")


def test_resume_completes_a_partial_folder(tmp_path, capsys):
    study = _study(tmp_path, GOOD.replace("n = 2", "n = 6\nseed = 3"))
    out = tmp_path / "o"
    argv = ["campaign", study, "--out", out, "-q", "--executor", "serial"]
    assert _campaign(argv, capsys)[0] == 0
    full = at.Campaign.load(out).table
    # again without --resume: refused, the folder untouched
    status, _, err = _campaign(argv, capsys)
    assert status == 2 and "--resume" in err
    # as if killed: a chunk of rows and the report gone
    chunks = sorted((out / "runs").iterdir())
    assert len(chunks) > 1
    os.remove(chunks[1])
    os.remove(out / _report.REPORT_NAME)
    assert at.Campaign.load(out).missing
    assert _campaign(argv + ["--resume"], capsys)[0] == 0
    resumed = at.Campaign.load(out)
    assert resumed.complete and resumed.table.equals(full)
    assert (out / _report.REPORT_NAME).exists()
    # another definition in the same folder: refused
    other = _study(tmp_path, GOOD.replace("n = 2", "n = 6\nseed = 4"), "other.toml")
    status, _, err = _campaign(["campaign", other, "--out", out, "-q", "--resume"], capsys)
    assert status == 2 and "holds another campaign" in err


def test_failures_are_counted_and_listed(tmp_path, capsys):
    # a fast small figure-eight is infeasible: a failed row, the campaign still finishes
    study = _study(tmp_path, """\
[base]
path = "figure-eight"
t-end = 10.0
amplitude = 20.0
[vary]
"path.rate" = [0.01, 1.0]
"path.amplitude" = [1.0]
""")
    out = tmp_path / "o"
    status, stdout, err = _campaign(["campaign", study, "--out", out, "--executor", "serial"],
                                    capsys)
    assert status == 0, err
    assert "runs: 2, ok: 1, failed: 1 (infeasible 1)" in stdout
    report = (out / _report.REPORT_NAME).read_text(encoding="utf-8")
    assert "## Failed runs" in report and "| 1 | infeasible | InfeasibleReferenceError" in report


def test_base_table_means_what_simulate_options_mean(tmp_path):
    from auvtrack.cli.campaign import read_study

    study = _study(tmp_path, """\
[base]
path = "line"
speed = 0.3
heading = 0.5
controller = "paper"
initial-error = [0.0, 1.0, 0.0]
t-end = 60
plant-param = { m22 = 300 }
F-u-max = 500.0
[vary]
"controller.kp" = [1.0, 2.0]
""")
    base = read_study(str(study)).campaign.base
    from auvtrack.cli.parser import build_parser
    from auvtrack.cli.simulate import scenario_from_args

    args = build_parser().parse_args([
        "simulate", "--path", "line", "--speed", "0.3", "--heading", "0.5", "--controller",
        "paper", "--initial-error", "0", "1", "0", "--t-end", "60", "--plant-param",
        "m22=300", "--F-u-max", "500"])
    direct = at.Campaign(scenario_from_args(args), {"controller.kp": [1.0, 2.0]})
    assert at.Campaign(base, {"controller.kp": [1.0, 2.0]}).to_dict() == direct.to_dict()
    assert base.plant_params.m22 == 300.0 and base.path.speed == 0.3


def test_scheduler_address_runs_on_that_cluster(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    study = _study(tmp_path, GOOD)
    out = tmp_path / "o"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        status, _, err = _campaign(["campaign", study, "--out", out, "-q", "--scheduler",
                                    cluster.scheduler_address], capsys)
    assert status == 0, err
    from auvtrack.cli.campaign import read_study

    expected = read_study(str(study)).campaign.run(executor="serial", progress=False).table
    assert at.Campaign.load(out).table.equals(expected)


def test_help_lists_the_command():
    proc = run("--help")
    assert re.search(r"^\s+campaign\s", proc.stdout, re.M), proc.stdout
    proc = run("campaign", "--help")
    assert proc.returncode == 0 and "--resume" in proc.stdout and "--n N" in proc.stdout


def test_envelopes_are_the_percentiles_over_time(tmp_path):
    base = at.Scenario.paper().replace(t_end=6.0, initial_error=(0.5, 1.0, 1.0))
    campaign = at.Campaign(base, {"plant_params.m22": dist.Relative(0.2)}, n=4, seed=2)
    result = campaign.run(executor="serial", out=tmp_path / "o", trajectories_dt=0.5,
                          progress=False)
    figures = _report._envelopes(result)
    assert set(figures) == set(_report.ENVELOPES)
    ds = result.trajectories
    t = ds["time"].values
    assert t[-1] == pytest.approx(6.0)
    e_p = np.hypot(ds["x_e"].values, ds["y_e"].values)
    lines = figures["e_p"].axes[0].get_lines()
    assert len(lines) == 3
    for q, line in zip(_report.PERCENTILES, lines):
        assert np.array_equal(line.get_xdata(), t)
        assert np.array_equal(line.get_ydata(), np.percentile(e_p, q, axis=0))
    # the cross-track error on a circle: the distance to its centre minus the radius
    # (centre at the origin, radius 10 m; the paper circle is travelled clockwise, so
    # outside is to the left, positive)
    radial = np.hypot(ds["x"].values, ds["y"].values) - 10.0
    median = figures["path_error"].axes[0].get_lines()[1].get_ydata()
    assert np.allclose(median, np.percentile(radial, 50, axis=0), atol=1e-9)
