"""Figures of simulation results (matplotlib).

Every function takes either one ``SimulationResult`` or a mapping ``label -> result``
(several controllers in one figure) and returns a ``matplotlib.figure.Figure``. When no
display is available the non-interactive Agg backend is selected, so the functions work
on servers and in CI; ``save(fig, path)`` writes a PNG and closes the figure.

``paper_figures(results, directory)`` writes the figures of the paper's section 6
(figs. 3-11) and the x-y track; ``auvtrack paper`` calls it.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping
from typing import Any, Dict, List, Optional, Tuple

import matplotlib
import numpy as np

if (
    "MPLBACKEND" not in os.environ
    and sys.platform.startswith("linux")
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
    and "ipykernel" not in sys.modules
):
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.scale import SymmetricalLogTransform  # noqa: E402

from . import _core  # noqa: E402
from ._output import output_file  # noqa: E402
from .result import UNITS  # noqa: E402

__all__ = [
    "force",
    "velocity",
    "error",
    "error_trajectory",
    "track",
    "current_arrows",
    "waypoint_markers",
    "overview",
    "plot",
    "save",
    "paper_figures",
    "PAPER_FIGURES",
    "KINDS",
]

Runs = List[Tuple[str, Any]]

_LABELS = {
    "F_u": "surge force $F_u$",
    "F_r": "yaw torque $F_r$",
    "u": "surge velocity $u$",
    "v": "sway velocity $v$",
    "r": "yaw rate $r$",
    "x_e": "position error $x_e$",
    "y_e": "position error $y_e$",
    "psi_e": r"heading error $\psi_e$",
    "u_e": "surge velocity error $u_e$",
    "v_e": "sway velocity error $v_e$",
    "r_e": "yaw-rate error $r_e$",
}
_SYMBOLS = {
    "F_u": "$F_u$",
    "F_r": "$F_r$",
    "u": "$u$",
    "v": "$v$",
    "r": "$r$",
    "x_e": "$x_e$",
    "y_e": "$y_e$",
    "psi_e": r"$\psi_e$",
    "u_e": "$u_e$",
    "v_e": "$v_e$",
    "r_e": "$r_e$",
}
_REF_SYMBOLS = {
    "F_u": "$F_{uR}$ (open loop)",
    "F_r": "$F_{rR}$ (open loop)",
    "u": "$u_R$",
    "v": "$v_R$",
    "r": "$r_R$",
}
_REFERENCE_STYLE = dict(color="black", linestyle="--", linewidth=1.2)
_CURRENT_COLOR = "tab:cyan"
#: Arrows drawn for a current that varies along the run.
_CURRENT_ARROWS = 12


def _runs(results: Any) -> Runs:
    if isinstance(results, Mapping):
        runs = [(str(k), v) for k, v in results.items()]
    else:
        runs = [("vehicle", results)]
    if not runs:
        raise ValueError("results: at least one simulation result is required")
    return runs


def _window(result: Any, t_max: Optional[float]) -> np.ndarray:
    t = np.asarray(result.t)
    if t_max is None:
        return np.ones(t.shape, dtype=bool)
    if not t_max > 0:
        raise ValueError(f"t_max must be > 0 (got {t_max})")
    return t <= t_max + 1e-9


def _axis_label(name: str) -> str:
    return f"{_SYMBOLS.get(name, name)} [{UNITS.get(name, '')}]"


def _finish(ax, t_max: Optional[float], runs: Runs) -> None:
    ax.set_xlabel("time t [s]")
    ax.grid(True, alpha=0.3)
    if t_max is not None:
        t0 = float(np.asarray(runs[0][1].t)[0])
        ax.set_xlim(t0, t_max)
    ax.legend(loc="best", fontsize="small")


def _new_figure(nrows: int = 1, ncols: int = 1, height: float = 4.0, **kw) -> Tuple[Figure, Any]:
    fig, axes = plt.subplots(nrows, ncols, figsize=(8.0, height), **kw)
    return fig, axes


def _default_zoom(ref: np.ndarray) -> Tuple[float, float]:
    """A y range around a reference signal: its extent plus twice its magnitude, always
    including zero."""
    lo, hi = float(np.min(ref)), float(np.max(ref))
    margin = 2.0 * max(abs(lo), abs(hi), 1e-12)
    return min(lo - margin, 0.0), max(hi + margin, 0.0)


def _signal_with_zoom(
    runs: Runs,
    name: str,
    t_full: Optional[float],
    t_max: Optional[float],
    title: str,
    zoom: Optional[Tuple[float, float]],
) -> Figure:
    """Two panels: the signal at full scale over [t0, t_full] and a zoom on the reference
    level over [t0, t_max]; the reference dashed in both."""
    fig, (full, detail) = _new_figure(2, 1, height=7.0)
    for label, res in runs:
        w = _window(res, t_max)
        t, f = np.asarray(res.t)[w], np.asarray(getattr(res, name))[w]
        k = int(np.argmax(np.abs(f)))
        (line,) = full.plot(
            t,
            f,
            label=f"{label}: {_SYMBOLS[name]} (peak {f[k]:.4g} {UNITS[name]} at t = {t[k]:.2f} s)",
        )
        detail.plot(t, f, color=line.get_color(), label=f"{label}: {_SYMBOLS[name]}")
    res = runs[0][1]
    w = _window(res, t_max)
    t_ref = np.asarray(res.t)[w]
    f_ref = np.asarray(getattr(res.reference, name))[w]
    for ax in (full, detail):
        ax.plot(t_ref, f_ref, label=_REF_SYMBOLS[name], **_REFERENCE_STYLE)
    detail.set_ylim(*(zoom or _default_zoom(f_ref)))
    full.set_ylabel(_axis_label(name))
    detail.set_ylabel(_axis_label(name))
    full.set_title(
        "full scale" + (f", first {t_full:g} s" if t_full is not None else ""), fontsize="medium"
    )
    ref_sym = _REF_SYMBOLS[name].split(" ")[0]
    detail.set_title(
        f"zoom on the reference level ({ref_sym} = {f_ref[-1]:.4g} "
        f"{UNITS[name]} at t = {t_ref[-1]:g} s)",
        fontsize="medium",
    )
    _finish(full, t_full if t_full is not None else t_max, runs)
    _finish(detail, t_max, runs)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def force(
    results: Any,
    name: str = "F_u",
    t_max: Optional[float] = 40.0,
    title: Optional[str] = None,
    zoom: Optional[Tuple[float, float]] = None,
    t_transient: Optional[float] = 5.0,
) -> Figure:
    """Control force ``F_u`` [N] or torque ``F_r`` [N m] against time, with the open-loop
    reference force ``F_uR`` / ``F_rR``. Two panels, so that both the kN peaks of the first
    second and the steady level of a few N are readable: the first ``t_transient``
    seconds at full scale, and the whole window up to ``t_max`` zoomed on the open-loop
    level (``zoom=(lo, hi)``; by default the open-loop range plus twice its magnitude)."""
    if name not in ("F_u", "F_r"):
        raise ValueError(f"name must be 'F_u' or 'F_r' (got {name!r})")
    return _signal_with_zoom(_runs(results), name, t_transient, t_max, title or _LABELS[name], zoom)


def velocity(
    results: Any,
    name: str = "u",
    t_max: Optional[float] = 40.0,
    title: Optional[str] = None,
    zoom: Optional[Tuple[float, float]] = None,
) -> Figure:
    """Body velocity ``u`` or ``v`` [m/s] or yaw rate ``r`` [rad/s] against its reference
    ``u_R``, ``v_R``, ``r_R``: full scale (the start from rest) and zoomed on the reference
    level (``zoom=(lo, hi)``), both up to ``t_max``."""
    if name not in ("u", "v", "r"):
        raise ValueError(f"name must be 'u', 'v' or 'r' (got {name!r})")
    return _signal_with_zoom(
        _runs(results), name, None, t_max, title or f"{_LABELS[name]} and its reference", zoom
    )


def error(
    results: Any,
    name: str = "x_e",
    t_max: Optional[float] = 40.0,
    title: Optional[str] = None,
    log: bool = False,
) -> Figure:
    """A tracking error (``x_e``, ``y_e`` [m], ``psi_e`` [rad], ``u_e``, ``v_e``, ``r_e``)
    against time; ``log=True`` plots its absolute value on a log scale."""
    if name not in _SYMBOLS or name in ("F_u", "F_r", "u", "v", "r"):
        raise ValueError(f"name must be one of x_e, y_e, psi_e, u_e, v_e, r_e (got {name!r})")
    runs = _runs(results)
    fig, ax = _new_figure()
    for label, res in runs:
        w = _window(res, t_max)
        e = np.asarray(getattr(res, name))[w]
        ax.plot(np.asarray(res.t)[w], np.abs(e) if log else e, label=f"{label}: {_SYMBOLS[name]}")
    if log:
        ax.set_yscale("log")
        ax.set_ylabel(f"|{_SYMBOLS[name]}| [{UNITS[name]}]")
    else:
        ax.axhline(0.0, color="black", linewidth=0.8)
        ax.set_ylabel(_axis_label(name))
    ax.set_title(title or _LABELS[name])
    _finish(ax, t_max, runs)
    fig.tight_layout()
    return fig


def error_trajectory(
    results: Any,
    t_max: Optional[float] = None,
    title: Optional[str] = None,
    threshold: float = 0.01,
    floor: float = 1e-12,
) -> Figure:
    """Tracking errors over the whole run on log scales: the position error magnitude
    ``|e_p| = sqrt(x_e^2 + y_e^2)`` [m] (with the ``threshold`` line, 1 cm), ``|psi_e|``
    [rad] and the velocity errors ``|u_e|``, ``|v_e|`` [m/s]. Values below ``floor`` are
    drawn at the floor (an error of exactly 0 has no logarithm)."""
    runs = _runs(results)
    fig, (ax_p, ax_psi, ax_v) = _new_figure(3, 1, height=9.0, sharex=True)
    for i, (label, res) in enumerate(runs):
        w = _window(res, t_max)
        t = np.asarray(res.t)[w]
        color = f"C{i}"

        def shown(values, w=w):
            return np.maximum(np.abs(np.asarray(values)[w]), floor)

        ax_p.plot(t, shown(np.hypot(res.x_e, res.y_e)), color=color, label=f"{label}: $|e_p|$")
        ax_psi.plot(t, shown(res.psi_e), color=color, label=rf"{label}: $|\psi_e|$")
        ax_v.plot(t, shown(res.u_e), color=color, label=f"{label}: $|u_e|$")
        ax_v.plot(t, shown(res.v_e), color=color, linestyle=":", label=f"{label}: $|v_e|$")
    ax_p.axhline(
        threshold, color="gray", linestyle="--", linewidth=1.0, label=f"{threshold * 100:g} cm"
    )
    ax_p.set_ylabel(r"$|e_p| = \sqrt{x_e^2 + y_e^2}$ [m]")
    ax_psi.set_ylabel(r"$|\psi_e|$ [rad]")
    ax_v.set_ylabel("$|u_e|$, $|v_e|$ [m/s]")
    for ax in (ax_p, ax_psi, ax_v):
        ax.set_yscale("log")
        ax.set_ylim(bottom=floor / 2)
    for ax in (ax_p, ax_psi):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    if t_max is None:
        t_max = float(max(np.asarray(res.t)[-1] for _, res in runs))
    _finish(ax_v, t_max, runs)
    fig.suptitle(title or "Tracking errors over the whole run (log scale)")
    fig.tight_layout()
    return fig


def track(
    results: Any,
    title: Optional[str] = None,
    t_max: Optional[float] = None,
    t_zoom: Optional[float] = 20.0,
    path: Any = None,
) -> Figure:
    """The x-y track of the vehicle against the reference path (x [m] to the right, y [m]
    up, equal axes; start points marked, arrows give the direction of travel). A second
    panel magnifies the first ``t_zoom`` seconds (``None``: one panel only). The current
    of the first run, if any, is drawn as :func:`current_arrows` does; the waypoints of
    ``path``, if it is a WaypointPath, as :func:`waypoint_markers` does."""
    runs = _runs(results)
    if t_zoom is None:
        fig, ax = plt.subplots(figsize=(7.5, 7.5))
        panels = [(ax, t_max)]
    else:
        fig, (ax, zoom_ax) = plt.subplots(
            1, 2, figsize=(13.0, 6.8), gridspec_kw=dict(width_ratios=(1.15, 1.0))
        )
        panels = [(ax, t_max), (zoom_ax, t_zoom)]
    ref = runs[0][1]
    for target, limit in panels:
        w = _window(ref, limit)
        xr, yr = np.asarray(ref.reference.x)[w], np.asarray(ref.reference.y)[w]
        target.plot(xr, yr, label="reference path $(x_R, y_R)$", **_REFERENCE_STYLE)
        target.plot(xr[0], yr[0], "ks", markerfacecolor="none", label="reference at t0")
        for i, (label, res) in enumerate(runs):
            w = _window(res, limit)
            x, y = np.asarray(res.x)[w], np.asarray(res.y)[w]
            target.plot(x, y, color=f"C{i}", label=f"{label}: vehicle $(x, y)$")
            target.plot(x[0], y[0], "o", color=f"C{i}", label=f"{label}: start")
            k = max(1, len(x) // 8)
            for j in range(k, len(x) - 1, k):
                target.annotate(
                    "",
                    xy=(x[j + 1], y[j + 1]),
                    xytext=(x[j], y[j]),
                    arrowprops=dict(arrowstyle="->", color=f"C{i}"),
                )
        current_arrows(target, ref, limit)
        waypoint_markers(target, path)
        target.set_aspect("equal", adjustable="datalim")
        target.set_xlabel("x [m]")
        target.set_ylabel("y [m]")
        target.grid(True, alpha=0.3)
        if target is not ax:
            target.set_title(f"the first {limit:g} s", fontsize="medium")
    ax.legend(loc="center", fontsize="small")
    if t_zoom is None:
        ax.set_title(title or "Track in the x-y plane")
    else:
        span = "whole run" if t_max is None else f"first {t_max:g} s"
        ax.set_title(span, fontsize="medium")
        fig.suptitle(title or "Track in the x-y plane")
    fig.tight_layout()
    return fig


def waypoint_markers(ax: Any, path: Any) -> Optional[Any]:
    """Mark the waypoints of ``path`` on ``ax`` if it is a :class:`auvtrack.WaypointPath`
    (the line of markers, labelled "waypoints"); ``None`` for any other path."""
    if not isinstance(path, _core.WaypointPath):
        return None
    w = np.asarray(path.waypoints)
    (line,) = ax.plot(
        w[:, 0],
        w[:, 1],
        linestyle="none",
        marker="D",
        markersize=5,
        markerfacecolor="none",
        color="black",
        label="waypoints",
    )
    return line


def current_arrows(ax: Any, result: Any, t_max: Optional[float] = None) -> Optional[Any]:
    """Draw the current the plant felt (``result.V_cx``, ``result.V_cy`` [m/s]) on the x-y
    axes ``ax``: for a constant current one arrow (0.4 inch long) near the upper left corner
    of the axes (its speed and direction in the legend), for a varying one :data:`_CURRENT_ARROWS`
    arrows at the vehicle's position at evenly spaced times up to ``t_max`` (the speed
    range in the legend; the longest arrow is 8 % of the track's extent). Returns the
    :class:`matplotlib.quiver.Quiver` (gid ``"current"``), or None when the run had no
    current."""
    vx, vy = getattr(result, "V_cx", None), getattr(result, "V_cy", None)
    if vx is None or vy is None:
        return None
    w = _window(result, t_max)
    vx, vy = np.asarray(vx)[w], np.asarray(vy)[w]
    speed = np.hypot(vx, vy)
    if len(speed) == 0 or not np.any(speed > 0.0):
        return None
    style = dict(color=_CURRENT_COLOR, gid="current", label="_current", zorder=4)
    if np.ptp(vx) == 0.0 and np.ptp(vy) == 0.0:
        s, d = float(speed[0]), math.atan2(float(vy[0]), float(vx[0]))
        # a fixed 0.4 inch arrow centred near the corner: inside the axes whatever their
        # aspect ratio and the arrow's direction
        arrows = ax.quiver(
            0.1,
            0.86,
            vx[0] / s,
            vy[0] / s,
            transform=ax.transAxes,
            angles="uv",
            pivot="middle",
            scale_units="inches",
            scale=1.0 / 0.4,
            units="inches",
            width=0.03,
            **style,
        )
        label = f"current {s:.3g} m/s toward {d:.3g} rad"
    else:
        t = np.asarray(result.t)[w]
        x, y = np.asarray(result.x)[w], np.asarray(result.y)[w]
        k = np.unique(np.linspace(0, len(t) - 1, _CURRENT_ARROWS).round().astype(int))
        extent = max(float(np.ptp(x)), float(np.ptp(y)), 1e-9)
        arrows = ax.quiver(
            x[k],
            y[k],
            vx[k],
            vy[k],
            angles="xy",
            scale_units="xy",
            scale=float(np.max(speed)) / (0.08 * extent),
            width=0.006,
            **style,
        )
        label = (
            f"current at the vehicle, {len(k)} times from {t[0]:.4g} to {t[-1]:.4g} s "
            f"({float(np.min(speed)):.3g}-{float(np.max(speed)):.3g} m/s)"
        )
    # the legend entry: an arrow-shaped marker standing for the quiver
    ax.plot(
        [],
        [],
        color=_CURRENT_COLOR,
        marker=r"$\rightarrow$",
        markersize=14,
        linestyle="none",
        label=label,
    )
    return arrows


class _SymlogForceLocator(ticker.Locator):
    """Major ticks of a symmetric-log force axis: 0 and ``±linthresh * 10**k`` (every
    second, third... power when there are too many), refined by ``±linthresh / 2`` (in the
    linear part, where the steady level is) and then by ``±linthresh * {2, 5} * 10**k`` as
    long as at most 12 ticks are in view and neighbours stay a tenth of the axis apart.
    (matplotlib's own symlog locator ticks only ``0, ±linthresh`` when the forces pass the
    threshold by less than a decade, and the view limits themselves when they stay
    within it.)"""

    _MAX_TICKS = 12
    _MIN_GAP = 0.1  # of the axis length, in the symlog transform's units

    def __init__(self, linthresh: float) -> None:
        self._linthresh = linthresh
        self._transform = SymmetricalLogTransform(10.0, linthresh, 1.0)

    def __call__(self) -> np.ndarray:
        return self.tick_values(*self.axis.get_view_interval())

    def _in_view(self, magnitudes: np.ndarray, lo: float, hi: float) -> np.ndarray:
        v = np.unique(np.concatenate([-magnitudes, [0.0], magnitudes]))
        return v[(v >= lo) & (v <= hi)]

    def _legible(self, ticks: np.ndarray, span: float) -> bool:
        if len(ticks) > self._MAX_TICKS:
            return False
        gaps = np.diff(self._transform.transform(ticks))
        return len(gaps) == 0 or float(np.min(gaps)) >= self._MIN_GAP * span

    def tick_values(self, vmin: float, vmax: float) -> np.ndarray:
        lo, hi = min(vmin, vmax), max(vmin, vmax)
        t = self._linthresh
        top = max(abs(lo), abs(hi), t)
        decades = t * 10.0 ** np.arange(int(math.ceil(math.log10(top / t))) + 1)
        span = float(np.ptp(self._transform.transform(np.array([lo, hi]))))
        # powers of ten are at least a decade apart: thinned only to at most 12 ticks
        for stride in range(1, len(decades) + 1):
            chosen = self._in_view(decades[::stride], lo, hi)
            if len(chosen) <= self._MAX_TICKS:
                break
        if stride > 1:
            return chosen
        for magnitudes in (
            np.concatenate([[0.5 * t], decades]),
            np.concatenate([[0.5 * t], decades, 2.0 * decades, 5.0 * decades]),
        ):
            ticks = self._in_view(magnitudes, lo, hi)
            if not self._legible(ticks, span):
                break
            chosen = ticks
        return chosen


class _ForceFormatter(ticker.Formatter):
    """Tick labels of a symmetric-log force axis in plain decimals (``-2000``, ``0.05``)
    while every tick is within 1e-3 to 1e6 in magnitude, otherwise all as
    ``m×10^k``; matplotlib's minus sign either way."""

    _plain = True

    def set_locs(self, locs: Any) -> None:
        ticks = np.abs(np.asarray(locs, dtype=float))
        ticks = ticks[ticks > 0.0]
        self._plain = len(ticks) == 0 or (
            float(np.min(ticks)) >= 1e-3 and float(np.max(ticks)) < 1e6
        )

    def __call__(self, x: float, pos: Any = None) -> str:
        if x == 0.0:
            return "0"
        if self._plain:
            plain = np.format_float_positional(x, precision=6, fractional=False, trim="-")
            return self.fix_minus(plain)
        k = math.floor(math.log10(abs(x)) + 1e-9)
        m = f"{x / 10.0**k:.6g}"
        m = {"1": "", "-1": "-"}.get(m, m + r"\times")
        return rf"$\mathdefault{{{m}10^{{{k}}}}}$"


def _force_scale(ax: Any, runs: Runs) -> str:
    """Sets the y scale of the overview's forces panel from the forces drawn on it and
    returns the panel's title, which names the scale.

    The linear threshold is a power of ten above twice the peak of the first run's
    reference forces, so the steady level sits in the linear part. When the forces of
    every run stay within it (a run started on the reference, a short or force-limited
    run) the symmetric-log scale would be linear over the whole view: the panel is then
    linear with matplotlib's usual ticks. Otherwise it is symmetric log with round ticks
    (:class:`_SymlogForceLocator`, :class:`_ForceFormatter`)."""
    ref = runs[0][1].reference
    f_ref = np.abs(np.concatenate([np.asarray(ref.F_u), np.asarray(ref.F_r)]))
    linthresh = 10.0 ** math.ceil(math.log10(max(float(np.max(f_ref)) * 2.0, 1e-3)))
    forces = np.abs(
        np.concatenate([np.asarray(getattr(res, n)) for _, res in runs for n in ("F_u", "F_r")])
    )
    forces = forces[np.isfinite(forces)]
    if len(forces) == 0 or float(np.max(forces)) <= linthresh:
        ax.set_yscale("linear")
        return "forces (linear scale)"
    ax.set_yscale("symlog", linthresh=linthresh)
    ax.yaxis.set_major_locator(_SymlogForceLocator(linthresh))
    ax.yaxis.set_major_formatter(_ForceFormatter())
    return f"forces (symmetric log scale, linear within ±{linthresh:g})"


def overview(results: Any, title: Optional[str] = None, path: Any = None) -> Figure:
    """Four panels: x-y track (with the current of the first run, :func:`current_arrows`,
    and the waypoints of ``path`` if it is a WaypointPath, :func:`waypoint_markers`),
    position/heading errors, forces (symmetric-log scale, so the transient peaks and the
    steady level are both visible; linear when every force lies within the linear part)
    and body velocities."""
    runs = _runs(results)
    fig, axes = plt.subplots(2, 2, figsize=(12.0, 9.0))
    ax_xy, ax_e, ax_f, ax_v = axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]
    ref = runs[0][1]
    ax_xy.plot(ref.reference.x, ref.reference.y, label="reference", **_REFERENCE_STYLE)
    for i, (label, res) in enumerate(runs):
        c = f"C{i}"
        pre = "" if len(runs) == 1 else f"{label}: "
        ax_xy.plot(res.x, res.y, color=c, label=f"{label}")
        ax_xy.plot(res.x[0], res.y[0], "o", color=c)
        ax_e.plot(res.t, res.x_e, color=c, label=f"{pre}$x_e$ [m]")
        ax_e.plot(res.t, res.y_e, color=c, linestyle="--", label=f"{pre}$y_e$ [m]")
        ax_e.plot(res.t, res.psi_e, color=c, linestyle=":", label=rf"{pre}$\psi_e$ [rad]")
        ax_f.plot(res.t, res.F_u, color=c, label=f"{pre}$F_u$ [N]")
        ax_f.plot(res.t, res.F_r, color=c, linestyle="--", label=f"{pre}$F_r$ [N m]")
        ax_v.plot(res.t, res.u, color=c, label=f"{pre}$u$ [m/s]")
        ax_v.plot(res.t, res.v, color=c, linestyle="--", label=f"{pre}$v$ [m/s]")
        ax_v.plot(res.t, res.r, color=c, linestyle=":", label=f"{pre}$r$ [rad/s]")
    current_arrows(ax_xy, ref)
    waypoint_markers(ax_xy, path)
    ax_v.plot(ref.t, ref.reference.u, color="black", linewidth=0.8, label="$u_R$, $v_R$, $r_R$")
    ax_v.plot(ref.t, ref.reference.v, color="black", linewidth=0.8)
    ax_v.plot(ref.t, ref.reference.r, color="black", linewidth=0.8)
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.set_title("track")
    ax_e.set_ylabel(r"$x_e$, $y_e$ [m]; $\psi_e$ [rad]")
    ax_f.set_ylabel("$F_u$ [N]; $F_r$ [N m]")
    ax_v.set_ylabel("$u$, $v$ [m/s]; $r$ [rad/s]")
    ax_e.set_title("tracking errors")
    ax_f.set_title(_force_scale(ax_f, runs))
    ax_v.set_title("body velocities and reference")
    for ax in (ax_e, ax_f, ax_v):
        ax.set_xlabel("time t [s]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="x-small")
    fig.suptitle(title or "auvtrack simulation")
    fig.tight_layout()
    return fig


#: kind -> (function, fixed keyword arguments) for :func:`plot` and ``SimulationResult.plot``.
KINDS: Dict[str, Tuple[Any, Dict[str, Any]]] = {
    "overview": (overview, {}),
    "track": (track, {}),
    "errors": (error_trajectory, {}),
    "F_u": (force, {"name": "F_u"}),
    "F_r": (force, {"name": "F_r"}),
    "u": (velocity, {"name": "u"}),
    "v": (velocity, {"name": "v"}),
    "r": (velocity, {"name": "r"}),
    "x_e": (error, {"name": "x_e"}),
    "y_e": (error, {"name": "y_e"}),
    "psi_e": (error, {"name": "psi_e"}),
    "u_e": (error, {"name": "u_e"}),
    "v_e": (error, {"name": "v_e"}),
    "r_e": (error, {"name": "r_e"}),
}


def plot(results: Any, kind: str = "overview", **kwargs: Any) -> Figure:
    """One figure of the given kind: ``"overview"``, ``"track"``, ``"errors"`` (whole
    run), ``"F_u"``, ``"F_r"``, ``"u"``, ``"v"``, ``"r"``, ``"x_e"``, ``"y_e"``,
    ``"psi_e"``, ``"u_e"``, ``"v_e"``, ``"r_e"``. Keyword arguments go to the figure
    function (e.g. ``t_max``, ``title``)."""
    try:
        fn, fixed = KINDS[kind]
    except KeyError:
        raise ValueError(f"kind must be one of {', '.join(KINDS)} (got {kind!r})") from None
    return fn(results, **fixed, **kwargs)


def save(fig: Figure, path: os.PathLike[str] | str, dpi: int = 120) -> str:
    """Write the figure (format from the file name, e.g. PNG; a name without extension
    gets matplotlib's default format and its extension, as ``Figure.savefig`` does) and
    close it; returns the path written. The file is written to a temporary name and
    renamed into place when complete: an error or an interrupt leaves the old file (or
    none), never a truncated one."""
    path = os.fspath(path)
    fmt = os.path.splitext(path)[1][1:].lower()
    if not fmt:
        fmt = matplotlib.rcParams["savefig.format"]
        path = f"{path.rstrip('.')}.{fmt}"
    try:
        with output_file(path, "wb") as fh:
            fig.savefig(fh, dpi=dpi, format=fmt)
    finally:
        plt.close(fig)
    return path


#: The paper's figures: file name -> (kind, keyword arguments, caption).
PAPER_FIGURES: Dict[str, Tuple[str, Dict[str, Any], str]] = {
    "fig03_F_u.png": ("F_u", {"t_max": 40.0}, "Fig. 3: control force F_u needed for tracking"),
    "fig04_F_r.png": ("F_r", {"t_max": 40.0}, "Fig. 4: control torque F_r needed for tracking"),
    "fig05_u.png": (
        "u",
        {"t_max": 40.0},
        "Fig. 5: linear velocity tracking in x direction (surge u)",
    ),
    "fig06_v.png": (
        "v",
        {"t_max": 40.0},
        "Fig. 6: linear velocity tracking in y direction (sway v)",
    ),
    "fig07_r.png": ("r", {"t_max": 40.0}, "Fig. 7: angular velocity tracking (yaw rate r)"),
    "fig08_x_e.png": ("x_e", {"t_max": 40.0}, "Fig. 8: position tracking error in x"),
    "fig09_y_e.png": ("y_e", {"t_max": 40.0}, "Fig. 9: position tracking error in y"),
    "fig10_psi_e.png": ("psi_e", {"t_max": 40.0}, "Fig. 10: orientation tracking error"),
    "fig11_errors.png": ("errors", {}, "Fig. 11: error trajectory over the full circle"),
    "track.png": ("track", {}, "x-y track against the reference circle"),
}


def paper_figures(
    results: Any, directory: os.PathLike[str] | str, dpi: int = 120
) -> Dict[str, str]:
    """Write the paper's figures 3-11 and the x-y track as PNG files into ``directory``
    (created if needed). Returns file name -> caption, in figure order."""
    os.makedirs(directory, exist_ok=True)
    written: Dict[str, str] = {}
    for filename, (kind, kwargs, caption) in PAPER_FIGURES.items():
        fig = plot(results, kind, title=caption, **kwargs)
        save(fig, os.path.join(directory, filename), dpi=dpi)
        written[filename] = caption
    return written
