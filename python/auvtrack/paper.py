"""The paper's section 6, reproduced: both runs, every number the paper prints, the
figures, the CSV and the report (what ``auvtrack paper`` writes).

::

    import auvtrack.paper
    results = auvtrack.paper.runs()           # {"lookahead": ..., "paper": ...}
    for row in auvtrack.paper.numbers():      # the paper's printed values against auvtrack's
        print(row.quantity, row.paper, row.value, row.explanation)
    auvtrack.paper.convergence(results["lookahead"])["t_position_1cm"]   # 42.5 [s]
    auvtrack.paper.write("results/paper")     # figures, paper.csv, report.md (needs matplotlib)

The scenario is :meth:`auvtrack.Scenario.paper` (docs/paper.md#paper-scenario), run with the
look-ahead controller it holds and with the paper-literal controller
(:class:`auvtrack.PaperInverseDynamicsController`, the same gains). The differences between
the paper's printed numbers and auvtrack's are explained in
docs/paper.md#differences-from-the-paper.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

from . import _core
from ._output import output_file
from .result import SimulationResult
from .scenario import Scenario
from .tables import prefixed, result_columns, unit, write_csv

__all__ = [
    "LABELS",
    "FIGURE_DT",
    "DEFAULT_DIRECTORY",
    "CSV_NAME",
    "REPORT_NAME",
    "PAPER_U_R0",
    "scenarios",
    "runs",
    "PaperNumber",
    "numbers",
    "convergence",
    "time_below",
    "CONVERGENCE_ROWS",
    "format_number",
    "summary_table",
    "scenario_text",
    "write_report",
    "Written",
    "write",
]

#: Run key -> the label used in the report, the figures and the terminal summary.
LABELS: Dict[str, str] = {"lookahead": "look-ahead", "paper": "paper-literal"}

#: Output step of the runs the figures are drawn from [s]: the paper scenario's
#: dt = 0.1 s shows the first second's force transient as a few straight segments.
FIGURE_DT = 0.01

#: Where :func:`write` (and ``auvtrack paper``) writes by default.
DEFAULT_DIRECTORY = os.path.join("results", "paper")

#: File names :func:`write` gives the CSV and the report.
CSV_NAME = "paper.csv"
REPORT_NAME = "report.md"

#: The start value u_R(0) = 1e-3 m/s [m/s] from which the paper's section 4 integrates its
#: u_R equation (the report shows where that transient settles).
PAPER_U_R0 = 1e-3


def scenarios() -> Dict[str, Scenario]:
    """The two runs of the paper's section 6 as scenarios: ``"lookahead"`` is
    :meth:`Scenario.paper` (look-ahead controller), ``"paper"`` the same scenario with the
    paper-literal :class:`PaperInverseDynamicsController` (eq. 28 as printed) with the same
    gains."""
    scenario = Scenario.paper()
    ctrl = scenario.controller
    # The paper's gains are scalars (K_P I, K_D I): the look-ahead controller holds them
    # per axis, equal.
    literal = _core.PaperInverseDynamicsController(ctrl.params, kp=ctrl.kp[0], kd=ctrl.kd[0])
    return {"lookahead": scenario, "paper": scenario.with_controller(literal)}


def runs(dt: Optional[float] = None) -> Dict[str, SimulationResult]:
    """``{"lookahead": result, "paper": result}``: the runs of :func:`scenarios` over the
    scenario's horizon, output every ``dt`` seconds (default: the scenario's 0.1 s)."""
    return {key: scenario.run(dt=dt) for key, scenario in scenarios().items()}


@dataclass(frozen=True)
class PaperNumber:
    """One number the paper prints, the value auvtrack computes, and why they differ."""

    quantity: str  #: what it is (Markdown)
    unit: str  #: SI unit ("" for dimensionless)
    paper: str  #: as printed in the paper
    value: float  #: computed by auvtrack
    explanation: str  #: agreement, or the reason for the difference


def format_number(value: Optional[float], digits: int = 6) -> str:
    """``value`` with ``digits`` significant digits; ``None`` (a time that is never
    reached, see :func:`time_below`) -> ``"never"``."""
    if value is None:
        return "never"
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def time_below(t: np.ndarray, signal: np.ndarray, threshold: float) -> Optional[float]:
    """The first output time from which ``|signal| < threshold`` holds until the end
    (``None`` if it does not hold at the end)."""
    t = np.asarray(t, dtype=float)
    above = np.nonzero(~(np.abs(np.asarray(signal, dtype=float)) < threshold))[0]
    if above.size == 0:
        return float(t[0])
    last = int(above[-1])
    if last == t.size - 1:
        return None
    return float(t[last + 1])


def _at_time(t: np.ndarray, values: np.ndarray, when: float) -> float:
    k = int(np.argmin(np.abs(np.asarray(t) - when)))
    return float(np.asarray(values)[k])


#: (key, label, unit) of the convergence table, in order.
CONVERGENCE_ROWS = (
    ("t_position_1cm", "time to \\|position error\\| < 1 cm (and staying below)", "s"),
    ("t_heading_1e-2", "time to \\|psi_e\\| < 0.01 rad (and staying below)", "s"),
    ("e_p_10", "\\|position error\\| at t = 10 s", "m"),
    ("e_p_100", "\\|position error\\| at t = 100 s", "m"),
    ("e_p_max_after_100", "max \\|position error\\| over t >= 100 s", "m"),
    ("e_p_final", "final \\|position error\\|", "m"),
    ("x_e_final", "final x_e", "m"),
    ("y_e_final", "final y_e", "m"),
    ("psi_e_final", "final psi_e", "rad"),
    ("F_u_peak", "peak \\|F_u\\|", "N"),
    ("t_F_u_peak", "time of peak \\|F_u\\|", "s"),
    ("F_r_peak", "peak \\|F_r\\|", "N m"),
    ("t_F_r_peak", "time of peak \\|F_r\\|", "s"),
    ("F_u_final", "final F_u (open loop F_uR: see above)", "N"),
    ("F_r_final", "final F_r (open loop F_rR: see above)", "N m"),
)


def convergence(result: Any, threshold: float = 0.01) -> Dict[str, Optional[float]]:
    """Convergence figures of a closed-loop run: times after which the position error
    ``sqrt(x_e^2 + y_e^2)`` stays below ``threshold`` [m] and ``|psi_e|`` below 0.01 rad
    (``None``: not by the end), position errors at 10 s, 100 s and the end, final errors,
    peak forces and their times, final forces. Keys as in :data:`CONVERGENCE_ROWS`."""
    t = np.asarray(result.t, dtype=float)
    e_p = np.hypot(np.asarray(result.x_e), np.asarray(result.y_e))
    F_u, F_r = np.asarray(result.F_u), np.asarray(result.F_r)
    ku, kr = int(np.argmax(np.abs(F_u))), int(np.argmax(np.abs(F_r)))
    late = t >= 100.0
    out: Dict[str, Optional[float]] = {
        "t_position_1cm": time_below(t, e_p, threshold),
        "t_heading_1e-2": time_below(t, np.asarray(result.psi_e), 0.01),
        "e_p_10": _at_time(t, e_p, 10.0) if t[-1] >= 10.0 else None,
        "e_p_100": _at_time(t, e_p, 100.0) if t[-1] >= 100.0 else None,
        "e_p_max_after_100": float(np.max(e_p[late])) if late.any() else None,
        "e_p_final": float(e_p[-1]),
        "x_e_final": float(np.asarray(result.x_e)[-1]),
        "y_e_final": float(np.asarray(result.y_e)[-1]),
        "psi_e_final": float(np.asarray(result.psi_e)[-1]),
        "F_u_peak": float(abs(F_u[ku])),
        "t_F_u_peak": float(t[ku]),
        "F_r_peak": float(abs(F_r[kr])),
        "t_F_r_peak": float(t[kr]),
        "F_u_final": float(F_u[-1]),
        "F_r_final": float(F_r[-1]),
    }
    return out


_DIFFERENCES = "docs/paper.md#differences-from-the-paper"


def numbers(
    scenario: Optional[Scenario] = None, results: Optional[Mapping[str, Any]] = None
) -> List[PaperNumber]:
    """Every number printed in the paper (Table 1 masses, section 4 circle values, the
    gains, section 6 initial errors and horizon) next to the value auvtrack computes for
    ``scenario`` (default :meth:`Scenario.paper`; its controller's vehicle, path, gains and
    initial error; the explanations are written for the paper's scenario). ``results``
    (label -> run, e.g. from :func:`runs`) adds the forces at 40 s."""
    scenario = Scenario.paper() if scenario is None else scenario
    params = scenario.controller.params
    path = scenario.path
    steady = _core.ReferenceGenerator(params, path).at(0.0)
    # The paper integrates its u_R equation from u_R(0) = 1e-3 (section 4); after the
    # transient (time constant ~ m22/Yv) it settles; 200 s is ~75 time constants.
    transient = _core.ReferenceGenerator(params, path, formulation="paper", u_R0=PAPER_U_R0).at(
        200.0
    )
    period = 2.0 * math.pi / abs(path.rate) if hasattr(path, "rate") else float("nan")
    x_e0, y_e0, psi_e0 = (float(v) for v in (scenario.initial_error or (0.0, 0.0, 0.0))[:3])
    kp, kd = scenario.controller.kp[0], scenario.controller.kd[0]
    printed_21 = (
        params.m33 * steady.r_dot
        + (params.m22 - params.m11) * steady.u * steady.v
        + params.Nr * steady.r
        - params.Nrr * steady.r
    )
    rows = [
        PaperNumber("m11 = m - X_udot (Table 1)", "kg", "215", params.m11, "agrees"),
        PaperNumber(
            "m22 = m - Y_vdot (Table 1)",
            "kg",
            "265",
            params.m22,
            "agrees (Table 1 names the sway terms Y_udot, Y_u, Y_u\\|u\\|: they are "
            "Y_vdot, Y_v, Y_v\\|v\\|; " + _DIFFERENCES + ")",
        ),
        PaperNumber("m33 = Iz - N_rdot (Table 1)", "kg m^2", "80", params.m33, "agrees"),
        PaperNumber(
            "path speed v_P (eq. 3 on eq. 23)",
            "m/s",
            "0.3",
            steady.v_P,
            "eq. 23 gives v_P = 10 m x 0.01 rad/s = 0.1 m/s; 0.3 does not follow "
            "from the printed path",
        ),
        PaperNumber("v_P_dot", "m/s^2", "0", steady.v_P_dot, "agrees"),
        PaperNumber(
            "path turn rate omega (eq. 5)",
            "rad/s",
            "-0.02",
            steady.omega,
            "eq. 5 on eq. 23 gives omega = -0.01 rad/s (clockwise circle)",
        ),
        PaperNumber(
            "u_R after the transient from u_R(0) = 1e-3 (paper formulation)",
            "m/s",
            "0.993",
            transient.u,
            "u_R <= v_P = 0.1 m/s (eq. 13), so 0.993 is impossible; auvtrack gives v_P cos(gamma)",
        ),
        PaperNumber(
            "steady u_R (quasi-steady root, default start)",
            "m/s",
            "0.993",
            steady.u,
            "as above; both starts agree (docs/theory.md#reference-generator)",
        ),
        PaperNumber("u_R_dot", "m/s^2", "0", steady.u_dot, "agrees (steady circle)"),
        PaperNumber(
            "v_R",
            "m/s",
            "0.0019",
            steady.v,
            "v_R = v_P sin(gamma) = 0.00214 m/s; the printed 0.0019 does not solve "
            "the sway equation",
        ),
        PaperNumber("v_R_dot", "m/s^2", "0", steady.v_dot, "agrees"),
        PaperNumber(
            "r_R",
            "rad/s",
            "-0.02",
            steady.r,
            "r_R = omega on a steady circle: -0.01 rad/s (follows the omega row)",
        ),
        PaperNumber("r_R_dot", "rad/s^2", "0", steady.r_dot, "agrees"),
        PaperNumber(
            "side-slip gamma = atan(v_R/u_R) (eq. 10)",
            "rad",
            "1.23",
            steady.gamma,
            "even the paper's own u_R, v_R give atan(0.0019/0.993) = 0.0019 rad; "
            "1.23 rad is inconsistent with them",
        ),
        PaperNumber(
            "open-loop surge force F_uR (eq. 20)",
            "N",
            "8.004",
            steady.F_u,
            "agrees to the printed digits",
        ),
        PaperNumber(
            "open-loop yaw torque F_rR (eq. 21)",
            "N m",
            "-0.6",
            steady.F_r,
            f"eq. 21 corrected (+ N_r\\|r\\| r_R\\|r_R\\|, {_DIFFERENCES}); the "
            f"printed eq. 21 would give {printed_21:.4g} N m; -0.6 follows from neither",
        ),
        PaperNumber("initial error x_e", "m", "0.5", x_e0, "agrees"),
        PaperNumber("initial error y_e", "m", "1", y_e0, "agrees"),
        PaperNumber("initial error psi_e", "rad", "1", psi_e0, "agrees"),
        PaperNumber(
            "initial error u_e (vehicle at rest)",
            "m/s",
            "0.1",
            -steady.u,
            "at rest u_e = 0 - u_R: the sign is opposite to the paper's "
            "(docs/paper.md#paper-scenario)",
        ),
        PaperNumber(
            "initial error v_e (vehicle at rest)",
            "m/s",
            "0.0021",
            -steady.v,
            "v_e = -v_R, opposite sign",
        ),
        PaperNumber(
            "initial error r_e (vehicle at rest)",
            "rad/s",
            "-0.01",
            -steady.r,
            "r_e = -r_R = +0.01 rad/s, opposite sign",
        ),
        PaperNumber("gain K_P", "1/s^2", "25", kp, "same gains for both controllers"),
        PaperNumber("gain K_D", "1/s", "5", kd, "same gains for both controllers"),
        PaperNumber(
            "time for the full circle (section 6)",
            "s",
            "around 600",
            period,
            "2 pi / 0.01 = 628.3 s; the runs cover the whole circle",
        ),
    ]
    if results:
        for label, res in results.items():
            t = np.asarray(res.t)
            if t[-1] < 40.0:
                continue
            for name, unit_, ref_value in (("F_u", "N", steady.F_u), ("F_r", "N m", steady.F_r)):
                final = float(np.asarray(getattr(res, name))[-1])
                rows.append(
                    PaperNumber(
                        f"{name} at t = 40 s, {label}",
                        unit_,
                        '"zero value after 40 second"',
                        _at_time(t, getattr(res, name), 40.0),
                        f"not zero: {final:.4g} {unit_} at the end (open loop {name}R = "
                        f"{ref_value:.4g} {unit_}), which only looks like zero on the kN scale of "
                        f"the first second",
                    )
                )
    return rows


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def summary_table(results: Mapping[str, Any], threshold: float = 0.01) -> str:
    """A short plain-text table of the convergence figures of each run (terminal)."""
    metrics = {label: convergence(res, threshold) for label, res in results.items()}
    rows = [
        ("t_position_1cm", f"time to |e_p| < {threshold * 100:g} cm [s]"),
        ("e_p_10", "|e_p| at 10 s [m]"),
        ("e_p_final", "|e_p| at the end [m]"),
        ("psi_e_final", "psi_e at the end [rad]"),
        ("F_u_peak", "peak |F_u| [N]"),
        ("F_r_peak", "peak |F_r| [N m]"),
        ("F_u_final", "F_u at the end [N]"),
        ("F_r_final", "F_r at the end [N m]"),
    ]
    labels = list(results)
    width = max(len(r[1]) for r in rows) + 2
    col = max(14, *(len(label) + 2 for label in labels))
    lines = [" " * width + "".join(f"{label:>{col}}" for label in labels)]
    for key, text in rows:
        cells = "".join(f"{format_number(metrics[label][key], 5):>{col}}" for label in labels)
        lines.append(f"{text:<{width}}{cells}")
    return "\n".join(lines)


def write_report(
    path: os.PathLike[str] | str,
    results: Mapping[str, Any],
    figures: Mapping[str, str],
    numbers: Sequence[PaperNumber],
    scenario_text: str,
    csv_name: Optional[str] = "paper.csv",
    csv_columns: Sequence[str] = (),
    threshold: float = 0.01,
) -> str:
    """Write report.md: the scenario, the paper's numbers against auvtrack's, the
    convergence figures of every run, the figures (relative links) and the CSV columns."""
    from . import __version__

    metrics = {label: convergence(res, threshold) for label, res in results.items()}
    labels = list(results)
    out: List[str] = []
    out.append('# Reproduction of "Design of a Path Following Controller for an Underactuated AUV"')
    out.append("")
    out.append(
        f"Generated by `auvtrack paper` (auvtrack {__version__}). Numbers are "
        f"computed by the library at generation time; {_DIFFERENCES} lists the known "
        "differences from the paper."
    )
    out.append("")
    out.append("## Scenario")
    out.append("")
    out.append(scenario_text)
    out.append("")
    out.append("## Every number the paper prints, against auvtrack")
    out.append("")
    out.append(
        _md_table(
            ("quantity", "unit", "paper", "auvtrack", "difference explained"),
            [(n.quantity, n.unit, n.paper, format_number(n.value), n.explanation) for n in numbers],
        )
    )
    out.append("")
    out.append("## Convergence")
    out.append("")
    out.append(
        "Position error e_p = sqrt(x_e^2 + y_e^2). A time is the first output time "
        "from which the error stays below the threshold until the end of the run "
        '("never": still above at the end).'
    )
    out.append("")
    out.append(
        _md_table(
            ("figure", "unit", *labels),
            [
                (text, unit, *(format_number(metrics[label][key]) for label in labels))
                for key, text, unit in CONVERGENCE_ROWS
            ],
        )
    )
    out.append("")
    out.append("## Figures")
    out.append("")
    for filename, caption in figures.items():
        out.append(f"### {caption}")
        out.append("")
        out.append(f"![{caption}]({filename})")
        out.append("")
    if csv_name:
        out.append("## Data")
        out.append("")
        out.append(
            f"`{csv_name}` holds every signal of every run, one column each, named "
            "`<run>.<signal>`; reference signals carry the suffix `_R` (e.g. "
            "`lookahead.x_R`, `paper.F_u_R`). Units:"
        )
        out.append("")
        seen: Dict[str, str] = {}
        for c in csv_columns:
            base = c.split(".", 1)[-1]
            seen.setdefault(base, unit(base))
        out.append(_md_table(("signal", "unit"), [(f"`{k}`", v or "-") for k, v in seen.items()]))
        out.append("")
    text = "\n".join(out) + "\n"
    with output_file(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return text


def scenario_text(
    scenarios_: Optional[Mapping[str, Scenario]] = None, result: Optional[SimulationResult] = None
) -> str:
    """The "Scenario" section of the report (Markdown): path, vehicle, gains, initial
    error and horizon of :func:`scenarios` (or the given ones), the output grid of
    ``result`` (default: the scenario's own) and the two runs."""
    scenarios_ = scenarios() if scenarios_ is None else scenarios_
    scenario = scenarios_["lookahead"]
    ctrl, path = scenario.controller, scenario.path
    x_e, y_e, psi_e = scenario.initial_error[:3]
    t_first, t_last = scenario.t0, scenario.t_end
    dt = scenario.dt
    if result is not None and len(result.t) > 1:
        t_first, t_last, dt = result.t[0], result.t[-1], result.t[1] - result.t[0]
    return (
        f"Paper circle (eq. 23: radius {path.radius:g} m, rate {path.rate:g} rad/s, "
        f"clockwise), Table 1 vehicle, K_P = {ctrl.kp[0]:g}, K_D = {ctrl.kd[0]:g}; the vehicle "
        f"starts at rest with x_e = {x_e:g} m, y_e = {y_e:g} m, psi_e = {psi_e:g} rad; "
        f"t = {t_first:g} .. {t_last:.4f} s (one full circle), dt = {dt:g} s (the figures are "
        f"drawn from the same runs output every {FIGURE_DT:g} s).\n\n"
        f"Runs: **{LABELS['lookahead']}** = `InverseDynamicsController` (L = "
        f"{ctrl.lookahead:g} m, the library default, `Scenario.paper()`; CSV prefix "
        f"`lookahead.`) and **{LABELS['paper']}** = `PaperInverseDynamicsController`, the law "
        f"of eq. 28 as printed (CSV prefix `paper.`).\n\n`Scenario.paper()` = `{scenario!r}`"
    )


@dataclass(frozen=True)
class Written:
    """What :func:`write` produced: the ``directory``, the ``results`` of both runs keyed
    by :data:`LABELS` values, the ``figures`` (file name -> caption), the ``csv`` and
    ``report`` file paths and the terminal ``summary`` (:func:`summary_table`)."""

    directory: str
    results: Dict[str, SimulationResult]
    figures: Dict[str, str]
    csv: str
    report: str
    summary: str


def write(directory: os.PathLike[str] | str = DEFAULT_DIRECTORY, dpi: int = 120) -> Written:
    """Run :func:`scenarios` and write into ``directory`` (created if needed) what
    ``auvtrack paper`` writes: the figures 3-11 and the x-y track (PNG, ``dpi``; drawn from
    the same runs output every :data:`FIGURE_DT` s), :data:`CSV_NAME` (every signal of both
    runs on the scenario's grid, columns ``lookahead.<name>`` and ``paper.<name>``) and
    :data:`REPORT_NAME` (the paper's numbers against auvtrack's, the convergence figures,
    the figures embedded). Needs matplotlib. Raises OSError when a file cannot be written
    and the simulation errors of :meth:`Scenario.run`.

    Every file is written to a temporary name and renamed into place when complete, and
    :data:`REPORT_NAME` is removed first and written last: a run that fails or is
    interrupted leaves only complete files and no report, so a report in ``directory``
    means that every file beside it is from the run that wrote the report."""
    from . import plot

    directory = os.fspath(directory)
    os.makedirs(directory, exist_ok=True)
    report_path = os.path.join(directory, REPORT_NAME)
    if os.path.lexists(report_path) and not os.path.isdir(report_path):
        os.unlink(report_path)
    runs_ = scenarios()
    results = {key: s.run() for key, s in runs_.items()}
    labelled = {LABELS[key]: res for key, res in results.items()}
    # The figures: the same runs sampled every FIGURE_DT (CVODE's dense output of the same
    # solution, to the solver tolerance), so the transients are drawn smoothly.
    fine = {LABELS[key]: s.run(dt=FIGURE_DT) for key, s in runs_.items()}
    figures = plot.paper_figures(fine, directory, dpi=dpi)
    columns: Dict[str, Any] = {}
    for key, res in results.items():
        columns.update(prefixed(key, result_columns(res)))
    csv_path = os.path.join(directory, CSV_NAME)
    write_csv(csv_path, columns)
    write_report(
        report_path,
        labelled,
        figures,
        numbers(runs_["lookahead"], labelled),
        scenario_text(runs_, results["lookahead"]),
        csv_name=CSV_NAME,
        csv_columns=list(columns),
    )
    return Written(
        directory=directory,
        results=labelled,
        figures=figures,
        csv=csv_path,
        report=report_path,
        summary=summary_table(labelled),
    )
