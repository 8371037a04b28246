"""``auvtrack simulate`` in an ocean current: the current options (good and bad values and
their exit status), the CSV columns, and the current drawn in the track plots."""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pytest
from matplotlib.quiver import Quiver

import auvtrack as at
from auvtrack import plot
from auvtrack.cli import main
from auvtrack.cli.parser import build_parser
from auvtrack.cli.simulate import scenario_from_args

from cli_helpers import read_csv
from cli_helpers import run as run_process


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def scenario(*argv):
    return scenario_from_args(build_parser().parse_args(["simulate", *argv]))


GM = ("--current-gm", "0.01", "0.002", "0.02", "0.01")


# --------------------------------------------------------------------------------------
# what the options build
# --------------------------------------------------------------------------------------
def test_no_current_options_build_the_plain_scenario():
    s = scenario()
    assert getattr(s, "current", None) is None and getattr(s, "known_current", None) is None


def test_constant_current_and_what_the_controller_knows():
    s = scenario("--current", "0.05", "0.3")
    assert s.current == at.ConstantCurrent(0.05, 0.3)
    assert s.known_current is None
    s = scenario("--current", "0.05", "-0.3", "--known-current", "exact")
    assert s.current == at.ConstantCurrent(0.05, -0.3) and s.known_current == "exact"
    assert scenario("--current", "0", "0", "--known-current", "none").known_current is None


def test_gauss_markov_current_takes_the_means_from_current():
    s = scenario("--current", "0.05", "0.3", *GM, "--current-seed", "18446744073709551615",
                 "--current-sample-interval", "0.5", "--current-speed-bounds", "0.01", "0.09")
    c = s.current
    assert isinstance(c, at.GaussMarkovCurrent)
    assert (c.mean_speed, c.mean_direction) == (0.05, 0.3)
    assert (c.mu_speed, c.sigma_speed, c.mu_direction, c.sigma_direction) == (
        0.01, 0.002, 0.02, 0.01)
    assert c.seed == 2**64 - 1 and c.sample_interval == 0.5
    assert tuple(c.speed_bounds) == (0.01, 0.09)
    # the library's defaults where not given
    d = scenario("--current", "0.05", "0.3", *GM).current
    assert d.seed == 0 and d.sample_interval == 1.0 and tuple(d.speed_bounds) == (0.0, math.inf)


@pytest.mark.parametrize("argv, fragments", [
    # shapes and numbers (argparse: exit 2, naming the option)
    (["--current", "0.05"], ["--current", "expected 2 arguments"]),
    (["--current", "0.05", "nan"], ["--current", "finite"]),
    (["--current", "abc", "0"], ["--current", "invalid float value"]),
    (["--current", "0.05", "0.3", "--current-gm", "1", "2"], ["--current-gm",
                                                              "expected 4 arguments"]),
    (["--current", "0.05", "0.3", *GM, "--current-seed", "-1"], ["--current-seed",
                                                                 "[0, 2**64)"]),
    (["--current", "0.05", "0.3", *GM, "--current-seed", str(2**64)], ["--current-seed"]),
    (["--current", "0.05", "0.3", *GM, "--current-seed", "1.5"], ["--current-seed",
                                                                  "invalid int value"]),
    (["--current", "0.05", "0.3", *GM, "--current-sample-interval", "0"],
     ["--current-sample-interval", "> 0"]),
    (["--current", "0.05", "0.3", *GM, "--current-speed-bounds", "-1", "1"],
     ["--current-speed-bounds", ">= 0"]),
    (["--current", "0.05", "0.3", "--known-current", "estimate"], ["--known-current",
                                                                  "invalid choice"]),
    # constraints the command checks (exit 2, one line)
    (["--current", "-0.05", "0.3"], ["--current SPEED", ">= 0"]),
    (["--current", "0.05", "0.3", "--current-gm", "0", "0.002", "0.02", "0.01"],
     ["--current-gm MU_SPEED", "> 0"]),
    (["--current", "0.05", "0.3", "--current-gm", "0.01", "-1", "0.02", "0.01"],
     ["--current-gm SIGMA_SPEED", ">= 0"]),
    (["--current", "0.05", "0.3", "--current-gm", "0.01", "0", "-0.02", "0.01"],
     ["--current-gm MU_DIRECTION", "> 0"]),
    (["--current", "0.05", "0.3", "--current-gm", "0.01", "0", "0.02", "-1"],
     ["--current-gm SIGMA_DIRECTION", ">= 0"]),
    (["--current", "0.05", "0.3", *GM, "--current-speed-bounds", "0.09", "0.01"],
     ["--current-speed-bounds", "MAX must be >= MIN"]),
    (["--current-gm", "0.01", "0.002", "0.02", "0.01"], ["--current-gm needs --current"]),
    (["--current-seed", "3"], ["--current-seed needs --current"]),
    (["--known-current", "exact"], ["--known-current exact needs --current"]),
    (["--current", "0.05", "0.3", "--current-seed", "3"],
     ["--current-seed applies to a Gauss-Markov current"]),
    (["--current", "0.05", "0.3", "--current-speed-bounds", "0", "1"],
     ["--current-speed-bounds applies to a Gauss-Markov current"]),
    # bounds without the mean, named as the options (not the library's 17-digit numbers)
    (["--current", "0.05", "0.3", *GM, "--current-speed-bounds", "0.06", "0.09"],
     ["--current-speed-bounds: [MIN, MAX] = [0.06, 0.09] m/s must contain",
      "--current SPEED 0.05 m/s"]),
    # a Gauss-Markov current too short for the run: refused before it starts
    (["--current", "0.05", "0.3", *GM, "--current-sample-interval", "1e-7"],
     ["--current-sample-interval 1e-07", "ends at t = 0.9999997 s", "before --t-end 1 s"]),
])
def test_bad_current_options_are_usage_errors(argv, fragments):
    status, out, err = run(["simulate", *argv, "--t-end", "1"])
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("auvtrack simulate: error: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert out == ""


def test_help_lists_the_current_options():
    status, out, _ = run(["simulate", "--help"])
    assert status == 0
    for option in ("--current SPEED DIRECTION", "--current-gm MU_SPEED SIGMA_SPEED "
                   "MU_DIRECTION SIGMA_DIRECTION", "--current-seed N",
                   "--current-sample-interval H", "--current-speed-bounds MIN MAX",
                   "--known-current {none,exact}", "docs/theory.md#ocean-current"):
        assert option in out, option


# --------------------------------------------------------------------------------------
# runs: summary, CSV, plot
# --------------------------------------------------------------------------------------
def test_simulate_in_a_current_writes_the_current_columns(tmp_path):
    csv_file, png = tmp_path / "c.csv", tmp_path / "c.png"
    proc = run_process("simulate", "--current", "0.05", "0.3", "--known-current", "exact",
                       "--initial-error", "0.5", "1", "1", "--t-end", "120", "--out", csv_file,
                       "--plot", png, script=True)
    assert proc.returncode == 0, proc.stderr
    assert "current: constant 0.05 m/s toward 0.3 rad; the controller knows the exact current" \
        in proc.stdout
    cols = read_csv(csv_file)
    for name in ("u_r", "v_r", "V_cx", "V_cy", "V_cx_R", "V_cy_R", "V_cx_dot_R",
                 "V_cy_dot_R"):
        assert name in cols, name
    np.testing.assert_array_equal(cols["V_cx"], 0.05 * math.cos(0.3))
    np.testing.assert_array_equal(cols["V_cy_R"], 0.05 * math.sin(0.3))
    # over ground minus relative is the body component of the current
    uc = cols["V_cx"] * np.cos(cols["psi"]) + cols["V_cy"] * np.sin(cols["psi"])
    np.testing.assert_allclose(cols["u"] - cols["u_r"], uc, rtol=0, atol=1e-12)
    # the same arrays as the Python call
    params = at.VehicleParams.paper()
    res = at.simulate(params, at.Circle(), at.InverseDynamicsController(params, 25.0, 5.0),
                      t_end=120.0, dt=0.1, initial_error=(0.5, 1.0, 1.0),
                      current=at.ConstantCurrent(0.05, 0.3), known_current="exact")
    for name in ("x", "u_r", "v_e", "F_u"):
        np.testing.assert_array_equal(cols[name], getattr(res, name), err_msg=name)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_without_current_the_summary_and_columns_say_so(tmp_path):
    status, out, err = run(["simulate", "--t-end", "5", "--out", tmp_path / "p.csv"])
    assert status == 0, err
    assert not any(line.startswith("current") for line in out.splitlines()), out
    cols = read_csv(tmp_path / "p.csv")
    assert not np.any(cols["V_cx"]) and not np.any(cols["V_cy"])
    np.testing.assert_array_equal(cols["u_r"], cols["u"])


def test_gauss_markov_runs_are_reproducible(tmp_path):
    argv = ["simulate", "--current", "0.05", "0.3", *GM, "--current-seed", "11",
            "--current-speed-bounds", "0.02", "0.08", "--t-end", "200", "-q"]
    a, b, c = (tmp_path / n for n in ("a.csv", "b.csv", "c.csv"))
    for target, extra in ((a, []), (b, []), (c, ["--current-seed", "12"])):
        status, _, err = run([*argv, *extra, "--out", target])
        assert status == 0, err
    ca, cb, cc = read_csv(a), read_csv(b), read_csv(c)
    for name in ca:
        np.testing.assert_array_equal(ca[name], cb[name], err_msg=name)
    assert not np.array_equal(ca["V_cx"], cc["V_cx"])
    speed = np.hypot(ca["V_cx"], ca["V_cy"])
    assert np.ptp(speed) > 0.0 and speed.min() >= 0.02 - 1e-15 and speed.max() <= 0.08 + 1e-15


# --------------------------------------------------------------------------------------
# the current in the plots
# --------------------------------------------------------------------------------------
def _current_quivers(fig):
    return [(ax, c) for ax in fig.axes for c in ax.collections
            if isinstance(c, Quiver) and c.get_gid() == "current"]


def _legend_texts(ax):
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


@pytest.fixture(scope="module")
def runs():
    params = at.VehicleParams.paper()
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0)
    gm = at.GaussMarkovCurrent(0.05, 0.3, 0.01, 0.002, 0.02, 0.01,
                               speed_bounds=(0.02, 0.08), seed=3)

    def sim(current):
        return at.simulate(params, at.Circle(), ctrl, t_end=100.0, dt=0.1,
                           initial_error=(0.5, 1.0, 1.0), current=current)

    return {"none": sim(None), "constant": sim(at.ConstantCurrent(0.05, 0.3)), "gm": sim(gm)}


def test_track_plot_draws_one_arrow_for_a_constant_current(runs):
    fig = plot.track(runs["constant"])
    quivers = _current_quivers(fig)
    assert len(quivers) == 2  # the whole run and the zoom panel
    ax, q = quivers[0]
    assert q.N == 1
    np.testing.assert_allclose([q.U[0], q.V[0]], [math.cos(0.3), math.sin(0.3)], rtol=1e-12)
    assert "current 0.05 m/s toward 0.3 rad" in _legend_texts(ax)


def test_track_plot_draws_arrows_along_the_run_for_a_varying_current(runs):
    res = runs["gm"]
    fig = plot.track(res, t_zoom=None)
    ((ax, q),) = _current_quivers(fig)
    assert q.N == 12
    # the arrows sit on the vehicle's track and show the current there and then
    k = np.linspace(0, len(res.t) - 1, 12).round().astype(int)
    np.testing.assert_allclose(q.get_offsets(), np.column_stack([res.x[k], res.y[k]]))
    np.testing.assert_allclose(q.U, res.V_cx[k], rtol=1e-12)
    np.testing.assert_allclose(q.V, res.V_cy[k], rtol=1e-12)
    speed = np.hypot(res.V_cx, res.V_cy)
    label = [t for t in _legend_texts(ax) if t.startswith("current at the vehicle")]
    assert label and f"{speed.min():.3g}-{speed.max():.3g} m/s" in label[0]


def test_overview_plot_draws_the_current_and_nothing_without_one(runs, tmp_path):
    fig = plot.overview({"a": runs["constant"]})
    assert len(_current_quivers(fig)) == 1
    plot.save(fig, tmp_path / "o.png")
    for fig in (plot.overview(runs["none"]), plot.track(runs["none"])):
        assert _current_quivers(fig) == []
        assert not any(t.startswith("current") for ax in fig.axes for t in _legend_texts(ax))


def test_cli_plot_of_a_varying_current(tmp_path, monkeypatch):
    saved = []
    original = plot.save

    def keep(fig, path, **kw):
        saved.append(_current_quivers(fig))
        return original(fig, path, **kw)

    monkeypatch.setattr(plot, "save", keep)
    status, _, err = run(["simulate", "--current", "0.05", "0.3", *GM, "--t-end", "50",
                          "--plot", tmp_path / "gm.png", "-q"])
    assert status == 0, err
    ((ax, q),) = saved[0]
    assert q.N == 12
    assert (tmp_path / "gm.png").stat().st_size > 10_000
