"""Figures of simulation results (matplotlib).

Every function takes either one ``SimulationResult`` or a mapping ``label -> result``
(several controllers in one figure) and returns a ``matplotlib.figure.Figure``. When no
display is available the non-interactive Agg backend is selected, so the functions work
on servers and in CI; ``save(fig, path)`` writes a PNG and closes the figure.

``paper_figures(results, directory)`` writes the figures of the paper's section 6
(figs. 3-11) and the x-y track; ``auvtrack paper`` calls it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

import matplotlib

if (
    "MPLBACKEND" not in os.environ
    and sys.platform.startswith("linux")
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
    and "ipykernel" not in sys.modules
):
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .tables import UNITS  # noqa: E402

__all__ = [
    "force",
    "velocity",
    "error",
    "error_trajectory",
    "track",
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
    "F_u": "$F_u$", "F_r": "$F_r$", "u": "$u$", "v": "$v$", "r": "$r$",
    "x_e": "$x_e$", "y_e": "$y_e$", "psi_e": r"$\psi_e$",
    "u_e": "$u_e$", "v_e": "$v_e$", "r_e": "$r_e$",
}
_REF_SYMBOLS = {
    "F_u": "$F_{uR}$ (open loop)", "F_r": "$F_{rR}$ (open loop)",
    "u": "$u_R$", "v": "$v_R$", "r": "$r_R$",
}
_REFERENCE_STYLE = dict(color="black", linestyle="--", linewidth=1.2)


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


def force(results: Any, name: str = "F_u", t_max: Optional[float] = 40.0,
          title: Optional[str] = None, zoom: Optional[Tuple[float, float]] = None) -> Figure:
    """Control force ``F_u`` [N] or torque ``F_r`` [N m] against time, with the open-loop
    reference force. Two panels: the full scale (the kN peaks of the first second) and a
    zoom on the steady level (``zoom=(lo, hi)``; by default around the open-loop value)."""
    if name not in ("F_u", "F_r"):
        raise ValueError(f"name must be 'F_u' or 'F_r' (got {name!r})")
    runs = _runs(results)
    fig, (full, detail) = _new_figure(2, 1, height=6.5, sharex=True,
                                      gridspec_kw=dict(height_ratios=(1, 1)))
    for label, res in runs:
        w = _window(res, t_max)
        t, f = np.asarray(res.t)[w], np.asarray(getattr(res, name))[w]
        k = int(np.argmax(np.abs(f)))
        for ax in (full, detail):
            ax.plot(t, f, label=f"{label}: {_SYMBOLS[name]}")
        full.annotate(f"peak {f[k]:.4g} {UNITS[name]} at t = {t[k]:.1f} s",
                      xy=(t[k], f[k]), xytext=(0.25, 0.75 if f[k] > 0 else 0.2),
                      textcoords="axes fraction", fontsize="small",
                      arrowprops=dict(arrowstyle="->", linewidth=0.8))
    ref_run = runs[0][1]
    w = _window(ref_run, t_max)
    t_ref = np.asarray(ref_run.t)[w]
    f_ref = np.asarray(getattr(ref_run.reference, name))[w]
    for ax in (full, detail):
        ax.plot(t_ref, f_ref, label=_REF_SYMBOLS[name], **_REFERENCE_STYLE)
    if zoom is None:
        lo, hi = float(np.min(f_ref)), float(np.max(f_ref))
        margin = 2.0 * max(abs(lo), abs(hi), 1e-3)
        zoom = (min(lo - margin, 0.0) if lo >= 0 else lo - margin,
                max(hi + margin, 0.0) if hi <= 0 else hi + margin)
    detail.set_ylim(*zoom)
    full.set_ylabel(_axis_label(name) + " full scale")
    detail.set_ylabel(_axis_label(name) + " zoom")
    steady = float(f_ref[-1])
    detail.set_title(f"zoom on the steady level: open-loop {name}R = {steady:.4g} {UNITS[name]}",
                     fontsize="small")
    full.grid(True, alpha=0.3)
    full.legend(loc="upper right", fontsize="small")
    _finish(detail, t_max, runs)
    fig.suptitle(title or f"{_LABELS[name]}")
    fig.tight_layout()
    return fig


def velocity(results: Any, name: str = "u", t_max: Optional[float] = 40.0,
             title: Optional[str] = None) -> Figure:
    """Body velocity ``u`` or ``v`` [m/s] or yaw rate ``r`` [rad/s] against its reference
    ``u_R``, ``v_R``, ``r_R``."""
    if name not in ("u", "v", "r"):
        raise ValueError(f"name must be 'u', 'v' or 'r' (got {name!r})")
    runs = _runs(results)
    fig, ax = _new_figure()
    for label, res in runs:
        w = _window(res, t_max)
        ax.plot(np.asarray(res.t)[w], np.asarray(getattr(res, name))[w],
                label=f"{label}: {_SYMBOLS[name]}")
    res = runs[0][1]
    w = _window(res, t_max)
    ax.plot(np.asarray(res.t)[w], np.asarray(getattr(res.reference, name))[w],
            label=_REF_SYMBOLS[name], **_REFERENCE_STYLE)
    ax.set_ylabel(_axis_label(name))
    ax.set_title(title or f"{_LABELS[name]} and its reference")
    _finish(ax, t_max, runs)
    fig.tight_layout()
    return fig


def error(results: Any, name: str = "x_e", t_max: Optional[float] = 40.0,
          title: Optional[str] = None, log: bool = False) -> Figure:
    """A tracking error (``x_e``, ``y_e`` [m], ``psi_e`` [rad], ``u_e``, ``v_e``, ``r_e``)
    against time; ``log=True`` plots its absolute value on a log scale."""
    if name not in _SYMBOLS or name in ("F_u", "F_r", "u", "v", "r"):
        raise ValueError(f"name must be one of x_e, y_e, psi_e, u_e, v_e, r_e (got {name!r})")
    runs = _runs(results)
    fig, ax = _new_figure()
    for label, res in runs:
        w = _window(res, t_max)
        e = np.asarray(getattr(res, name))[w]
        ax.plot(np.asarray(res.t)[w], np.abs(e) if log else e,
                label=f"{label}: {_SYMBOLS[name]}")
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


def error_trajectory(results: Any, t_max: Optional[float] = None,
                     title: Optional[str] = None, threshold: float = 0.01) -> Figure:
    """Tracking errors over the whole run: the position error magnitude
    ``sqrt(x_e^2 + y_e^2)`` [m] on a log scale (with the ``threshold`` line, 1 cm), the
    heading error ``psi_e`` [rad] and the velocity errors ``u_e``, ``v_e`` [m/s]."""
    runs = _runs(results)
    fig, (ax_p, ax_psi, ax_v) = _new_figure(3, 1, height=8.5, sharex=True)
    for i, (label, res) in enumerate(runs):
        w = _window(res, t_max)
        t = np.asarray(res.t)[w]
        e_p = np.hypot(np.asarray(res.x_e), np.asarray(res.y_e))[w]
        color = f"C{i}"
        ax_p.plot(t, np.maximum(e_p, 1e-16), color=color, label=f"{label}: $|e_p|$")
        ax_psi.plot(t, np.asarray(res.psi_e)[w], color=color, label=rf"{label}: $\psi_e$")
        ax_v.plot(t, np.asarray(res.u_e)[w], color=color, label=f"{label}: $u_e$")
        ax_v.plot(t, np.asarray(res.v_e)[w], color=color, linestyle=":",
                  label=f"{label}: $v_e$")
    ax_p.axhline(threshold, color="gray", linestyle="--", linewidth=1.0,
                 label=f"{threshold * 100:g} cm")
    ax_p.set_yscale("log")
    ax_p.set_ylabel(r"$|e_p| = \sqrt{x_e^2 + y_e^2}$ [m]")
    ax_psi.set_ylabel(r"$\psi_e$ [rad]")
    ax_v.set_ylabel("$u_e$, $v_e$ [m/s]")
    for ax in (ax_p, ax_psi):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    if t_max is None:
        t_max = float(max(np.asarray(res.t)[-1] for _, res in runs))
    _finish(ax_v, t_max, runs)
    fig.suptitle(title or "Tracking errors over the whole run")
    fig.tight_layout()
    return fig


def track(results: Any, title: Optional[str] = None, t_max: Optional[float] = None) -> Figure:
    """The x-y track of the vehicle against the reference path (x [m] to the right, y [m]
    up, equal axes; start points marked, arrows give the direction of travel)."""
    runs = _runs(results)
    fig, ax = plt.subplots(figsize=(7.0, 7.0))
    ref = runs[0][1]
    w = _window(ref, t_max)
    xr, yr = np.asarray(ref.reference.x)[w], np.asarray(ref.reference.y)[w]
    ax.plot(xr, yr, label="reference path $(x_R, y_R)$", **_REFERENCE_STYLE)
    ax.plot(xr[0], yr[0], "ks", markerfacecolor="none", label="reference at t0")
    for i, (label, res) in enumerate(runs):
        w = _window(res, t_max)
        x, y = np.asarray(res.x)[w], np.asarray(res.y)[w]
        ax.plot(x, y, color=f"C{i}", label=f"{label}: vehicle $(x, y)$")
        ax.plot(x[0], y[0], "o", color=f"C{i}", label=f"{label}: start")
        k = max(1, len(x) // 8)
        for j in range(k, len(x) - 1, k):
            ax.annotate("", xy=(x[j + 1], y[j + 1]), xytext=(x[j], y[j]),
                        arrowprops=dict(arrowstyle="->", color=f"C{i}"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center", fontsize="small")
    ax.set_title(title or "Track in the x-y plane")
    fig.tight_layout()
    return fig


def overview(results: Any, title: Optional[str] = None) -> Figure:
    """Four panels: x-y track, position/heading errors, forces (symmetric-log scale, so
    the transient peaks and the steady level are both visible) and body velocities."""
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
    ax_v.plot(ref.t, ref.reference.u, color="black", linewidth=0.8, label="$u_R$, $v_R$, $r_R$")
    ax_v.plot(ref.t, ref.reference.v, color="black", linewidth=0.8)
    ax_v.plot(ref.t, ref.reference.r, color="black", linewidth=0.8)
    f_ref = np.abs(np.concatenate([np.asarray(ref.reference.F_u), np.asarray(ref.reference.F_r)]))
    linthresh = max(float(np.max(f_ref)) * 2.0, 1e-3)
    ax_f.set_yscale("symlog", linthresh=linthresh)
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.set_title("track")
    ax_e.set_title("tracking errors")
    ax_f.set_title(f"forces (symmetric log, linear below {linthresh:.3g})")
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


def save(fig: Figure, path: "os.PathLike[str] | str", dpi: int = 120) -> str:
    """Write the figure (format from the file name, e.g. PNG) and close it."""
    path = os.fspath(path)
    try:
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path


#: The paper's figures: file name -> (kind, keyword arguments, caption).
PAPER_FIGURES: Dict[str, Tuple[str, Dict[str, Any], str]] = {
    "fig03_F_u.png": ("F_u", {"t_max": 40.0}, "Fig. 3: control force F_u needed for tracking"),
    "fig04_F_r.png": ("F_r", {"t_max": 40.0}, "Fig. 4: control torque F_r needed for tracking"),
    "fig05_u.png": ("u", {"t_max": 40.0}, "Fig. 5: linear velocity tracking in x direction (surge u)"),
    "fig06_v.png": ("v", {"t_max": 40.0}, "Fig. 6: linear velocity tracking in y direction (sway v)"),
    "fig07_r.png": ("r", {"t_max": 40.0}, "Fig. 7: angular velocity tracking (yaw rate r)"),
    "fig08_x_e.png": ("x_e", {"t_max": 40.0}, "Fig. 8: position tracking error in x"),
    "fig09_y_e.png": ("y_e", {"t_max": 40.0}, "Fig. 9: position tracking error in y"),
    "fig10_psi_e.png": ("psi_e", {"t_max": 40.0}, "Fig. 10: orientation tracking error"),
    "fig11_errors.png": ("errors", {}, "Fig. 11: error trajectory over the full circle"),
    "track.png": ("track", {}, "x-y track against the reference circle"),
}


def paper_figures(results: Any, directory: "os.PathLike[str] | str",
                  dpi: int = 120) -> Dict[str, str]:
    """Write the paper's figures 3-11 and the x-y track as PNG files into ``directory``
    (created if needed). Returns file name -> caption, in figure order."""
    os.makedirs(directory, exist_ok=True)
    written: Dict[str, str] = {}
    for filename, (kind, kwargs, caption) in PAPER_FIGURES.items():
        fig = plot(results, kind, title=caption, **kwargs)
        save(fig, os.path.join(directory, filename), dpi=dpi)
        written[filename] = caption
    return written
