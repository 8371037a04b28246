"""auvtrack.plot and the SimulationResult conveniences (to_csv, to_dataframe, plot)."""

from __future__ import annotations

import io
import subprocess
import sys

import numpy as np
import pytest

import auvtrack as at
from auvtrack import plot, tables
from auvtrack import result as at_result

matplotlib = pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def runs():
    p = at.VehicleParams.paper()
    path = at.Circle()
    common = dict(t_end=60.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))
    return {
        "look-ahead": at.simulate(p, path, at.InverseDynamicsController(p, kp=25.0, kd=5.0),
                                  **common),
        "paper-literal": at.simulate(p, path, at.PaperInverseDynamicsController(p, 25.0, 5.0),
                                     **common),
    }


@pytest.fixture(autouse=True)
def close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def _lines(ax):
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 1]


def test_headless_import_selects_agg():
    env = {k: v for k, v in __import__("os").environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND")}
    out = subprocess.run([sys.executable, "-c",
                          "import auvtrack.plot, matplotlib; print(matplotlib.get_backend())"],
                         capture_output=True, text=True, env=env, check=True).stdout
    assert out.strip().lower() == "agg"


@pytest.mark.parametrize("kind", list(plot.KINDS))
def test_every_kind_draws_both_runs_with_labels(runs, kind):
    fig = plot.plot(runs, kind)
    assert isinstance(fig, matplotlib.figure.Figure)
    axes = [ax for ax in fig.axes if _lines(ax)]
    assert axes
    assert axes[-1].get_xlabel(), kind  # stacked panels share the bottom x label
    for ax in axes:
        assert ax.get_ylabel(), kind
        assert "[" in ax.get_ylabel() + ax.get_xlabel(), kind  # units
        legend = ax.get_legend()
        if legend is not None:
            texts = " ".join(t.get_text() for t in legend.get_texts())
            if kind != "overview":
                assert "look-ahead" in texts and "paper-literal" in texts, kind
    title = fig._suptitle.get_text() if fig._suptitle else axes[0].get_title()
    assert title


def test_force_plot_keeps_peak_and_steady_level_readable(runs):
    fig = plot.force(runs, "F_u", t_max=40.0)
    full, detail = fig.axes
    la = runs["look-ahead"]
    peak = float(np.max(np.abs(la.F_u)))
    steady = float(la.reference.F_u[0])
    assert peak > 1000.0 * steady  # kN against 8 N: one linear axis cannot show both
    lo, hi = full.get_ylim()
    assert lo <= -peak <= hi or lo <= peak <= hi
    lo, hi = detail.get_ylim()
    assert lo < steady < hi and (hi - lo) < 10.0 * steady  # the 8 N level fills the zoom
    assert full.get_xlim()[1] <= 5.0 + 1e-9  # the transient panel shows the first seconds
    assert detail.get_xlim() == (0.0, 40.0)
    # the data plotted is the data simulated
    x, y = _lines(full)[0].get_data()
    np.testing.assert_array_equal(y, la.F_u[la.t <= 40.0 + 1e-9])


def _forces_panel_labels(fig):
    """The overview's forces panel, drawn, and its labelled major ticks in view as
    (value, text, window extent)."""
    fig.canvas.draw()
    ax = fig.axes[2]
    lo, hi = sorted(ax.get_ylim())
    renderer = fig.canvas.get_renderer()
    labels = [(float(t.get_position()[1]), t.get_text(), t.get_window_extent(renderer))
              for t in ax.get_yticklabels()
              if t.get_visible() and t.get_text() and lo <= t.get_position()[1] <= hi]
    return ax, labels


def _forces_case(paper_scenario, runs, case):
    p = paper_scenario.plant_params
    if case == "paper":  # the paper's circle, gains and initial error: kN peaks, 8 N steady
        return runs, "symlog"
    if case == "on the reference":  # constant forces, 8 N and -0.5 N m
        return paper_scenario.replace(initial_error=None, t_end=10.0).run(), "linear"
    limits = {"limited to 20 N": (20.0, 5.0), "limited to 200 N": (200.0, 50.0)}[case]
    ctrl = at.InverseDynamicsController(p, kp=25.0, kd=5.0, F_u_max=limits[0], F_r_max=limits[1])
    res = paper_scenario.replace(controller=ctrl, t_end=60.0).run()
    # 20 N stays within the linear part (+-100), 200 N passes it by less than a decade
    return res, "linear" if limits[0] < 100.0 else "symlog"


@pytest.mark.parametrize("case", ["paper", "on the reference", "limited to 20 N",
                                  "limited to 200 N"])
def test_overview_force_ticks_are_round_distinct_and_apart(paper_scenario, runs, case):
    results, scale = _forces_case(paper_scenario, runs, case)
    ax, labels = _forces_panel_labels(plot.overview(results))
    assert ax.get_yscale() == scale
    title = ax.get_title()
    if scale == "linear":
        assert "linear scale" in title and "log" not in title
    else:
        linthresh = ax.yaxis.get_transform().linthresh
        assert "symmetric log" in title and f"linear within ±{linthresh:g}" in title
    values = [v for v, _, _ in labels]
    texts = [text for _, text, _ in labels]
    assert 3 <= len(labels) <= 12, texts
    assert len(set(texts)) == len(texts), texts
    for i in range(len(labels)):
        for j in range(i + 1, len(labels)):
            assert not labels[i][2].overlaps(labels[j][2]), (texts[i], texts[j])
    for v, text in zip(values, texts):
        # plain numbers that read as the tick's value, round ones (two significant digits)
        assert float(text.replace("\N{MINUS SIGN}", "-")) == pytest.approx(v, rel=1e-12), text
        assert float(f"{v:.2g}") == v, text
    # the transient peak and the steady level are in view, the labels span the forces
    each = results.values() if isinstance(results, dict) else [results]
    forces = np.concatenate([np.concatenate([r.F_u, r.F_r]) for r in each])
    lo, hi = sorted(ax.get_ylim())
    assert lo <= float(np.min(forces)) and float(np.max(forces)) <= hi
    peak = float(np.max(np.abs(forces)))
    assert max(abs(v) for v in values) >= peak / 10.0, texts
    assert 0.0 in values and len([v for v in values if v != 0.0]) >= 2, texts


def test_velocity_plot_shows_reference(runs):
    fig = plot.velocity(runs, "v")
    ref_line = [line for line in _lines(fig.axes[1]) if "v_R" in line.get_label()]
    assert len(ref_line) == 1
    np.testing.assert_array_equal(ref_line[0].get_ydata(),
                                  runs["look-ahead"].reference.v[runs["look-ahead"].t <= 40 + 1e-9])


def test_error_trajectory_is_log_scale_over_the_whole_run(runs):
    fig = plot.error_trajectory(runs)
    for ax in fig.axes:
        assert ax.get_yscale() == "log"
    assert fig.axes[-1].get_xlim()[1] == pytest.approx(60.0)


def test_single_result_and_bad_arguments(runs):
    res = runs["look-ahead"]
    assert isinstance(plot.track(res), matplotlib.figure.Figure)
    with pytest.raises(ValueError, match="kind"):
        plot.plot(res, "spectrum")
    with pytest.raises(ValueError, match="F_u"):
        plot.force(res, "F_x")
    with pytest.raises(ValueError, match="t_max"):
        plot.error(res, "x_e", t_max=-1.0)
    with pytest.raises(ValueError, match="at least one"):
        plot.track({})


def test_save_writes_png_and_closes(runs, tmp_path):
    import matplotlib.pyplot as plt

    fig = plot.overview(runs["look-ahead"])
    n = len(plt.get_fignums())
    out = plot.save(fig, tmp_path / "o.png")
    assert (tmp_path / "o.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out == str(tmp_path / "o.png")
    assert len(plt.get_fignums()) == n - 1


def test_paper_figures_writes_one_file_per_figure(runs, tmp_path):
    written = plot.paper_figures(runs, tmp_path / "figs")
    assert list(written) == list(plot.PAPER_FIGURES)
    for name in written:
        assert (tmp_path / "figs" / name).stat().st_size > 10_000


# ------------------------------------------------------------------ SimulationResult


def test_result_plot_method(runs):
    fig = runs["look-ahead"].plot("track")
    assert isinstance(fig, matplotlib.figure.Figure)
    assert isinstance(runs["look-ahead"].plot(), matplotlib.figure.Figure)
    with pytest.raises(ValueError):
        runs["look-ahead"].plot("nonsense")


def test_to_csv_round_trips_exactly(runs, tmp_path):
    res = runs["paper-literal"]
    res.to_csv(tmp_path / "r.csv")
    back = tables.read_csv(tmp_path / "r.csv")
    ref_names = [n for n in at_result.REFERENCE_SIGNALS if n != "t"]
    assert list(back) == list(at_result.SIGNALS) + [n + "_R" for n in ref_names]
    for name in at_result.SIGNALS:
        np.testing.assert_array_equal(back[name], getattr(res, name))
    for name in ref_names:
        np.testing.assert_array_equal(back[name + "_R"], getattr(res.reference, name))
    buffer = io.StringIO()
    res.to_csv(buffer)
    assert buffer.getvalue() == (tmp_path / "r.csv").read_text()


def test_to_dataframe(runs):
    pd = pytest.importorskip("pandas")
    res = runs["look-ahead"]
    frame = res.to_dataframe()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(res.columns())
    np.testing.assert_array_equal(frame["psi_R"].to_numpy(), res.reference.psi)
    np.testing.assert_array_equal(frame["F_u"].to_numpy(), res.F_u)
    assert len(frame) == len(res.t)


def test_to_dataframe_without_pandas_explains(runs, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    with pytest.raises(ImportError, match="pip install pandas"):
        runs["look-ahead"].to_dataframe()


def test_column_units():
    assert tables.unit("lookahead.F_u_R") == "N"
    assert tables.unit("F_r") == "N m"
    assert tables.unit("paper.psi_e") == "rad"
    assert tables.unit("r_dot_R") == "rad/s^2"
    columns = list(at_result.SIGNALS) + [n + "_R" for n in tables.REFERENCE_COLUMN_SIGNALS]
    assert all(tables.unit(c) for c in columns)
