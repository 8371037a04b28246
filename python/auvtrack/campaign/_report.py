"""What a person looks at after a campaign (``auvtrack campaign``): the summary of the
headline metrics, the figures and ``report.md`` (docs/campaigns.md#the-auvtrack-campaign-command).

:func:`summary` is computed from the table with pandas (mean, sample standard deviation,
linearly interpolated 5/50/95 % quantiles, over the runs whose status is ``"ok"``);
:func:`write` writes the figures and then ``report.md``, which links them. The report is
removed first (:func:`remove_report`, before the runs) and written last, so a report in
the folder means that every figure beside it is from its run.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from .._output import output_file
from ..result import METRIC_UNITS

__all__ = [
    "HEADLINE",
    "PERCENTILES",
    "REPORT_NAME",
    "ENVELOPES",
    "Summary",
    "summary",
    "format_summary",
    "heading",
    "remove_report",
    "write",
]

#: The default headline metrics: position error, distance to the path, heading error
#: and control effort.
HEADLINE = ("e_p_rms", "e_p_max", "path_error_max", "psi_e_rms", "F_u_abs_int", "F_r_abs_int")
#: The percentiles of the summary and the envelopes [%].
PERCENTILES = (5, 50, 95)
REPORT_NAME = "report.md"
#: The envelope figures: signal -> what it is (derived from the trajectories).
ENVELOPES = {
    "e_p": "position error |p - p_R| [m]",
    "path_error": "cross-track error: signed distance to the path, positive to the left [m]",
}


@dataclass
class Summary:
    """The statistics of the headline metrics over the successful runs (``table``: one
    row per metric; columns ``unit``, ``mean``, ``std``, ``p5``, ``p50``, ``p95``) and
    the run counts (``statuses``: status -> count of every status present)."""

    table: Any
    runs: int
    statuses: Dict[str, int]

    @property
    def failed(self) -> int:
        """The runs whose status is not ``"ok"``."""
        return self.runs - self.statuses.get("ok", 0)


def summary(table: Any, headline: Sequence[str] = HEADLINE) -> Summary:
    """The :class:`Summary` of a campaign table."""
    import pandas as pd

    ok = table[table["status"] == "ok"]
    rows = {}
    for key in headline:
        values = ok[key].astype(float)
        row = {"unit": METRIC_UNITS[key], "mean": values.mean(), "std": values.std()}
        for q in PERCENTILES:
            row[f"p{q}"] = values.quantile(q / 100.0)
        rows[key] = row
    stats = pd.DataFrame.from_dict(rows, orient="index")
    statuses = {str(k): int(v) for k, v in table["status"].value_counts().sort_index().items()}
    return Summary(stats, len(table), statuses)


def _number(value: float) -> str:
    from ..paper import format_number

    return "nan" if value != value else format_number(float(value), 5)


def _status_line(s: Summary) -> str:
    detail = ", ".join(f"{k} {v}" for k, v in s.statuses.items() if k != "ok")
    return f"runs: {s.runs}, ok: {s.statuses.get('ok', 0)}, failed: {s.failed}" + (
        f" ({detail})" if detail else ""
    )


def _columns() -> List[str]:
    return ["mean", "std"] + [f"p{q}" for q in PERCENTILES]


def format_summary(s: Summary) -> str:
    """The summary as an aligned text table (the metrics over the successful runs) and
    the run counts."""
    headings = ["metric", "unit", "mean", "std"] + [f"{q} %" for q in PERCENTILES]
    rows = [headings] + [
        [key, row["unit"], *(_number(row[c]) for c in _columns())]
        for key, row in s.table.iterrows()
    ]
    widths = [max(len(r[k]) for r in rows) for k in range(len(headings))]
    lines = []
    for r in rows:
        cells = [r[0].ljust(widths[0]), r[1].ljust(widths[1])]
        cells += [c.rjust(w) for c, w in zip(r[2:], widths[2:])]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines + [_status_line(s)])


def heading(result: Any) -> str:
    """One line: the campaign's size and what it varies."""
    c = result.campaign
    n = f", n = {c.n}" if c.n is not None else ""
    fields = f"{len(c.vary)} varied field" + ("s" if len(c.vary) != 1 else "")
    return (
        f"auvtrack campaign: {len(result.table)} of {len(c)} runs, {fields}{n}, "
        f"seed {c.seed}; statistics over the successful runs"
    )


def remove_report(directory: str) -> None:
    """Remove ``report.md`` from ``directory`` (if it is there)."""
    path = os.path.join(directory, REPORT_NAME)
    if os.path.lexists(path) and not os.path.isdir(path):
        os.unlink(path)


def _path_error(campaign: Any, ds: Any) -> np.ndarray:
    """The signed distance of every trajectory point to its run's path (NaN where the
    trajectory is NaN or the path has no closest point)."""
    out = np.full(ds["x"].shape, np.nan)
    x, y = ds["x"].values, ds["y"].values
    for j, run in enumerate(ds["run"].values):
        path = campaign.scenario(int(run)).path
        if not hasattr(path, "closest_point"):
            continue
        s_guess = None
        for k in range(x.shape[1]):
            if not (np.isfinite(x[j, k]) and np.isfinite(y[j, k])):
                continue
            try:
                point = path.closest_point(float(x[j, k]), float(y[j, k]), s_guess)
            except (ValueError, RuntimeError):  # a path without a closest point
                break
            s_guess, out[j, k] = point[0], point[1]
    return out


def _envelopes(result: Any) -> Dict[str, Any]:
    """signal name -> Figure of its 5/50/95 % envelope over time."""
    from . import CampaignResult

    ds = result.trajectories
    ok = set(int(r) for r in result.table.loc[result.table["status"] == "ok", "run"])
    if ds is None or not ok:
        return {}
    import xarray as xr

    derived = xr.Dataset(
        {
            "e_p": (("run", "time"), np.hypot(ds["x_e"].values, ds["y_e"].values)),
            "path_error": (("run", "time"), _path_error(result.campaign, ds)),
        },
        coords={"run": ds["run"].values, "time": ds["time"].values},
    )
    view = CampaignResult(result.campaign, result.table, derived)
    figures = {}
    for name, label in ENVELOPES.items():
        if not np.isfinite(derived[name].values).any():
            continue
        with warnings.catch_warnings():  # a time no run reaches: an all-NaN column
            warnings.simplefilter("ignore", RuntimeWarning)
            fig = view.envelope(name, PERCENTILES)
        ax = fig.axes[0]
        ax.set_ylabel(label.rsplit(" [", 1)[0].split(":")[0] + " [m]")
        ax.set_title(f"{name}: {', '.join(f'{q} %' for q in PERCENTILES)} of {len(ok)} runs")
        fig.tight_layout()
        figures[name] = fig
    return figures


def _numeric_inputs(result: Any) -> List[str]:
    table = result.table
    return [c for c in result._inputs() if np.issubdtype(table[c].dtype, np.number)]


def write(
    directory: str, result: Any, headline: Sequence[str] = HEADLINE, stats: Optional[Summary] = None
) -> List[str]:
    """Write the figures of a campaign result into ``directory`` (``envelope_<signal>.png``,
    ``hist_<metric>.png`` and ``scatter_<metric>.png`` of each headline metric), then
    :data:`REPORT_NAME`; returns the paths written (the report last). Every file goes to
    a temporary name and is renamed into place when complete."""
    from .. import plot

    if stats is None:
        stats = summary(result.table, headline)
    remove_report(directory)
    figures: Dict[str, List[str]] = {"envelope": [], "hist": [], "scatter": []}
    written: List[str] = []

    def save(kind: str, name: str, fig: Any) -> None:
        path = plot.save(fig, os.path.join(directory, f"{kind}_{name}.png"), dpi=80)
        figures[kind].append(os.path.basename(path))
        written.append(path)

    for name, fig in _envelopes(result).items():
        save("envelope", name, fig)
    ok = (result.table["status"] == "ok").any()
    inputs = _numeric_inputs(result)
    for key in headline:
        if ok:
            save("hist", key, result.hist(key))
        if ok and inputs:
            save("scatter", key, result.scatter(key, against=inputs))
    report_path = os.path.join(directory, REPORT_NAME)
    with output_file(report_path, "w", encoding="utf-8") as fh:
        fh.write(report(result, stats, figures))
    written.append(report_path)
    return written


def _markdown_table(s: Summary) -> List[str]:
    head = ["metric", "unit", "mean", "std"] + [f"{q} %" for q in PERCENTILES]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for key, row in s.table.iterrows():
        cells = [f"`{key}`", row["unit"], *(_number(row[c]) for c in _columns())]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _describe(spec: Any) -> str:
    from ..dist import Distribution

    if isinstance(spec, Distribution):
        return repr(spec)
    return "grid " + ", ".join(repr(v) for v in spec)


def report(result: Any, stats: Summary, figures: Dict[str, List[str]]) -> str:
    """The Markdown report: the definition, the summary, the failures, the figures."""
    c = result.campaign
    lines = [
        "# Campaign report",
        "",
        f"{len(result.table)} of {len(c)} runs of the base scenario, seed {c.seed}"
        + (f", n = {c.n} Monte Carlo samples" if c.n is not None else "")
        + (f", metrics over {c.window[0]:g} .. {c.window[1]:g} s" if c.window else "")
        + ". Varied (docs/campaigns.md#field-paths):",
        "",
    ]
    lines += [f"- `{path}`: {_describe(spec)}" for path, spec in c.vary.items()]
    lines += [
        "",
        "## Headline metrics",
        "",
        "Over the successful runs; std is the sample standard deviation, the percentiles "
        "are linearly interpolated. Metric definitions: docs/guidance.md#metrics.",
        "",
        *_markdown_table(stats),
        "",
        _status_line(stats) + ".",
        "",
    ]
    failures = result.table[result.table["status"] != "ok"]
    if len(failures):
        lines += ["## Failed runs", "", "| run | status | message |", "| --- | --- | --- |"]
        for _, row in failures.head(20).iterrows():
            message = str(row["message"]).replace("|", "\\|")
            lines.append(f"| {int(row['run'])} | {row['status']} | {message} |")
        if len(failures) > 20:
            lines.append(f"| ... | | {len(failures) - 20} more in the table |")
        lines.append("")
    sections = (
        (
            "envelope",
            "Envelopes over time",
            "The 5, 50 and 95 % percentiles over the runs at each time.",
        ),
        ("hist", "Histograms", "Each headline metric over the successful runs."),
        (
            "scatter",
            "Sensitivity",
            "Each headline metric against each varied input, one point per successful run.",
        ),
    )
    for kind, title, text in sections:
        if not figures[kind]:
            continue
        lines += [f"## {title}", "", text, ""]
        lines += [f"![{name}]({name})" for name in figures[kind]]
        lines.append("")
    lines += [
        "The rows are in `runs/*.parquet` (`auvtrack.Campaign.load` reads them), the "
        "definition in `campaign.json`, the trajectories in `trajectories/`.",
        "",
    ]
    return "\n".join(lines)
