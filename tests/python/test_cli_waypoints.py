"""``auvtrack simulate --path waypoints``: the --waypoints file (CSV with a header, TOML),
--waypoint-speed and --closed build the WaypointPath the file describes; a bad file is a
usage error (exit status 2, one line naming the file); the plot marks the waypoints."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

import auvtrack as at
from auvtrack import plot
from auvtrack.cli import options
from auvtrack.cli.parser import build_parser
from test_cli_errors import one_line, run  # the in-process command and its one-line error

SQUARE = [(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0)]


def path_of(*argv) -> at.WaypointPath:
    args = build_parser().parse_args(["simulate", "--path", "waypoints", *map(str, argv)])
    return options.build_path(args)


def write_csv(tmp_path, text, name="wp.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_csv_file_gives_the_waypoint_path(tmp_path):
    f = write_csv(tmp_path, "x,y\n0,0\n20,0\n20,20\n0,20\n")
    p = path_of("--waypoints", f, "--waypoint-speed", 0.4)
    assert isinstance(p, at.WaypointPath)
    np.testing.assert_array_equal(p.waypoints, np.array(SQUARE))
    assert p.speed == 0.4 and not p.closed
    # the default speed is the line's default, and the default horizon the duration
    q = path_of("--waypoints", f)
    assert q.speed == at.StraightLine().speed
    assert options.default_t_end(q) == q.duration


def test_csv_columns_are_found_by_name(tmp_path):
    f = write_csv(tmp_path, "# survey\nname, y , x\na,0,0\nb,0,20\n\nc,20,20\n")
    np.testing.assert_array_equal(path_of("--waypoints", f).waypoints,
                                  np.array([(0, 0), (20, 0), (20, 20)], dtype=float))


def test_toml_file_and_closed_loop(tmp_path):
    f = tmp_path / "wp.toml"
    f.write_text("waypoints = [[0, 0], [20, 0], [20.0, 20], [0, 20]]\n")
    p = path_of("--waypoints", f, "--closed")
    assert p.closed
    np.testing.assert_array_equal(p.waypoints, np.array(SQUARE))
    # a closed loop's position at the duration is its start again
    np.testing.assert_allclose(p.evaluate(p.duration)[:, 0], p.evaluate(0.0)[:, 0], atol=1e-9)


def test_simulate_runs_the_duration_and_plot_marks_the_waypoints(tmp_path, monkeypatch):
    f = write_csv(tmp_path, "x,y\n0,0\n20,0\n20,20\n0,20\n")
    figures = []
    real_overview = plot.overview

    def overview(*a, **kw):
        fig = real_overview(*a, **kw)
        figures.append(fig)
        return fig

    monkeypatch.setattr(plot, "overview", overview)
    png = tmp_path / "wp.png"
    status, out, err = run(["simulate", "--path", "waypoints", "--waypoints", f,
                            "--waypoint-speed", 0.5, "--dt", 1, "--plot", png])
    assert status == 0, err
    duration = path_of("--waypoints", f, "--waypoint-speed", 0.5).duration
    assert out.startswith(f"waypoints path, lookahead controller, t = 0 .. {duration:g} s")
    assert png.stat().st_size > 0
    (fig,) = figures
    markers = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_label() == "waypoints"]
    assert len(markers) == 1
    np.testing.assert_array_equal(np.column_stack(markers[0].get_data()), np.array(SQUARE))


def test_no_waypoint_markers_for_other_paths():
    fig = plot.plt.figure()
    ax = fig.add_subplot()
    assert plot.waypoint_markers(ax, at.Circle()) is None
    assert ax.get_lines() == []
    plot.plt.close(fig)


@pytest.mark.parametrize(
    "name, text, fragment",
    [
        ("wp.csv", None, "--waypoints: no such file"),
        ("wp.csv", "0,0\n20,0\n20,20\n", "expected a header line naming the x and y columns"),
        ("wp.csv", "", "empty"),
        ("wp.csv", "x,y\n0,0\n", "needs at least 2 waypoints (got 1)"),
        ("wp.csv", "x,y\n0,0\n20,nan\n", "line 3 y: must be a finite number (got 'nan')"),
        ("wp.csv", "x,y\n0,0\n20,abc\n", "line 3 y: 'abc' is not a number"),
        ("wp.csv", "x,y\n0,0\n20\n", "line 3: expected 2 columns (got 1)"),
        ("wp.csv", "x,y\n0,0\n20,0\n20,0\n0,20\n", "consecutive points must differ"),
        ("wp.toml", "waypoints = [[0, 0]]\n", "needs at least 2 waypoints (got 1)"),
        ("wp.toml", "waypoints = [[0, 0], [1, nan]]\n", "waypoints[1] y: must be a finite"),
        ("wp.toml", "waypoints = [[0, 0], [1, 2, 3]]\n", "waypoints[1]: expected [x, y]"),
        ("wp.toml", "points = [[0, 0], [1, 2]]\n", "unknown key(s) 'points'"),
        ("wp.toml", "waypoints = [[0, 0], [1, 2]\n", "invalid TOML"),
    ],
)
def test_bad_waypoint_files_are_usage_errors(tmp_path, name, text, fragment):
    f = tmp_path / name
    if text is not None:
        f.write_text(text)
    status, out, err = run(["simulate", "--path", "waypoints", "--waypoints", f])
    assert status == 2, err
    line = one_line(err)
    assert str(f) in line and fragment in line, line


def test_repeated_points_name_the_file_and_the_parameter(tmp_path):
    f = write_csv(tmp_path, "x,y\n0,0\n20,0\n20,0\n0,20\n")
    status, _, err = run(["simulate", "--path", "waypoints", "--waypoints", f])
    assert status == 2
    line = one_line(err)
    assert line.startswith(f"auvtrack simulate: error: --waypoints {f}: "), line


def test_waypoint_options_need_the_waypoints_path(tmp_path):
    status, _, err = run(["simulate", "--path", "waypoints"])
    assert status == 2 and "--path waypoints needs --waypoints FILE" in one_line(err)
    status, _, err = run(["simulate", "--path", "circle", "--closed"])
    assert status == 2 and "--closed does not apply to --path circle" in one_line(err)
    status, _, err = run(["simulate", "--path", "line", "--waypoint-speed", "1"])
    assert status == 2 and "--waypoint-speed does not apply to --path line" in one_line(err)
    status, _, err = run(["simulate", "--path", "waypoints", "--waypoint-speed", "0"])
    assert status == 2 and "--waypoint-speed" in one_line(err)


def test_namespace_without_waypoint_options_still_builds_other_paths():
    args = argparse.Namespace(path="circle", radius=5.0)
    assert options.build_path(args).radius == 5.0
