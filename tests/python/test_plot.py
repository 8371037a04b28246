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
