"""``auvtrack campaign``: a Monte Carlo study or parameter sweep described by a TOML file
(docs/campaigns.md#the-auvtrack-campaign-command) -> stored rows, summary table,
figures and ``report.md``.

The study file::

    n = 20                      # Monte Carlo samples (with distributions in [vary])
    seed = 1
    metrics_window = [50, 100]  # optional: the metrics over T_A .. T_B [s]
    trajectories_dt = 1.0       # optional: the figures' time step [s]
    headline = ["e_p_rms"]      # optional: the metrics of the table and the figures

    [base]                      # the base scenario: any `auvtrack simulate` option
    t-end = 100
    initial-error = [0.5, 1, 1]

    [vary]                      # field path -> grid (list) or distribution (table)
    "plant_params.m22" = { dist = "Relative", fraction = 0.3 }
    "controller.kp" = [10, 25]

The ``[base]`` table goes through the ``simulate`` command's own parser and scenario
builder (:func:`auvtrack.cli.simulate.scenario_from_args`), so a key means exactly what
the option of the same name means there.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

from .common import PROG, CommandError, Parser, UsageError, add_command, make_directory, os_error
from .values import FINITE, POSITIVE, BadValue, Integer, file_name, shown

#: The top-level keys of a study file.
STUDY_KEYS = ("base", "vary", "n", "seed", "metrics_window", "trajectories_dt", "headline")
#: ``simulate`` options that are output settings, not part of the scenario.
OUTPUT_OPTIONS = ("out", "plot", "quiet", "metrics", "metrics-json", "metrics-window")
#: Options whose value is a file name: a relative name is relative to the study file.
FILE_OPTIONS = ("waypoints", "params")
#: About this many trajectory points per run when the study does not set trajectories_dt.
TRAJECTORY_POINTS = 200


def _description() -> str:
    from ..campaign import EXECUTORS
    from ..campaign._report import HEADLINE

    return f"""\
Runs the campaign STUDY.toml describes (docs/campaigns.md#the-auvtrack-campaign-command):
a [base] table of 'auvtrack simulate' options (without the leading --, e.g. t-end = 100,
initial-error = [0.5, 1, 1], path = "waypoints"; relative file names are relative to
the study file), a [vary] table mapping field paths ("plant_params.m22",
"initial_error", "current.speed", "controller.kp", ...) to a list (a grid axis) or a
distribution ({{ dist = "Normal", mean = 1.0, std = 0.1 }}; Uniform, Normal,
TruncatedNormal, LogNormal, Choice, Relative), n (Monte Carlo samples), seed, and
optionally metrics_window = [T_A, T_B], trajectories_dt [s] and headline = [metric keys]
(default {", ".join(HEADLINE)}).
Stores the runs in DIR (campaign.json, runs/*.parquet, trajectories/*.zarr), shows a
progress bar (on stderr, when it is a terminal), prints a summary table (mean, std,
5/50/95 % percentiles of the headline metrics over the successful runs, failures) and
writes into DIR the figures (envelope_*.png, hist_*.png, scatter_*.png) and report.md
(removed first, written last).
Executors: {", ".join(EXECUTORS)}.

examples:
  auvtrack campaign examples/campaigns/paper_uncertainty.toml --out study
  auvtrack campaign study.toml --out study --executor processes --workers 2
  auvtrack campaign study.toml --out study --resume
  auvtrack campaign study.toml --out study --scheduler tcp://scheduler:8786
"""


def add_parser(sub: Any) -> None:
    """Register the ``campaign`` command."""
    from ..campaign import EXECUTORS

    p = add_command(
        sub,
        "campaign",
        "run a Monte Carlo study or parameter sweep (stored rows, summary, figures, report)",
        _description(),
    )
    p.add_argument("study", type=file_name, metavar="STUDY.toml", help="the study file")
    p.add_argument("--out", type=file_name, required=True, metavar="DIR", help="output directory")
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default=None,
        help="where the runs go (default threads; dask with --scheduler)",
    )
    p.add_argument(
        "--workers",
        type=COUNT,
        metavar="N",
        help="worker threads or processes (default: the cores)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="a dask.distributed scheduler address (tcp://host:8786): executor dask",
    )
    p.add_argument(
        "--n",
        type=COUNT,
        metavar="N",
        help="Monte Carlo samples instead of the study's n (a quick look at a big study)",
    )
    p.add_argument("--resume", action="store_true", help="complete the campaign stored in DIR")
    p.add_argument(
        "-q", "--quiet", action="store_true", help="no progress bar, no summary on stdout"
    )
    p.set_defaults(func=run)


#: A count of workers or samples: an integer >= 1.
COUNT = Integer(1, 1 << 31, "[1, 2**31)")


# --------------------------------------------------------------------------- study file


@dataclass
class Study:
    """A study file read: the campaign, the trajectory step [s] and the headline metrics."""

    campaign: Any
    trajectories_dt: float
    headline: Tuple[str, ...]


def _simulate_parser(where: str) -> argparse.ArgumentParser:
    """The ``simulate`` command's parser, its errors raised as UsageError naming the
    study file's [base] table."""
    from . import simulate

    class BaseParser(Parser):
        def error(self, message: str) -> Any:
            raise UsageError(f"{where} [base]: {message}")

    top = BaseParser(prog=PROG, add_help=False)
    sub = top.add_subparsers(dest="command", parser_class=BaseParser)
    simulate.add_parser(sub)
    return sub.choices["simulate"]


def _token(value: Any, where: str) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UsageError(f"{where}: expected a number or a string (got {shown(value)})")
    return repr(value) if isinstance(value, float) else str(value)


def _base_argv(
    base: Dict[str, Any], parser: argparse.ArgumentParser, where: str, folder: str
) -> List[str]:
    """The ``simulate`` command line the [base] table stands for."""
    actions = {
        a.option_strings[-1][2:]: a
        for a in parser._actions
        if a.option_strings and a.option_strings[-1].startswith("--")
    }
    argv: List[str] = []
    for key, value in base.items():
        name = key.replace("_", "-")
        at = f"{where} [base] {key}"
        if name in OUTPUT_OPTIONS:
            raise UsageError(
                f"{at}: an output option of simulate, not part of the scenario "
                "(the study's metrics_window sets the metrics window)"
            )
        action = actions.get(name)
        if action is None or name == "help":
            raise UsageError(
                f"{at}: unknown key (the [base] keys are the options of "
                f"'{PROG} simulate' without the leading --)"
            )
        flag = action.option_strings[-1]
        if action.nargs == 0:
            if not isinstance(value, bool):
                raise UsageError(f"{at}: expected true or false (got {shown(value)})")
            argv += [flag] if value else []
        elif isinstance(action, argparse._AppendAction):
            items = value.items() if isinstance(value, dict) else None
            if items is None:
                if not isinstance(value, list):
                    raise UsageError(
                        f"{at}: expected a table {{NAME = VALUE}} or a list "
                        f'of "NAME=VALUE" (got {shown(value)})'
                    )
                texts = [_token(v, at) for v in value]
            else:
                texts = [f"{k}={_token(v, f'{at}.{k}')}" for k, v in items]
            for text in texts:
                argv += [flag, text]
        else:
            values = value if isinstance(value, list) else [value]
            texts = [_token(v, at) for v in values]
            if name in FILE_OPTIONS and texts and not os.path.isabs(texts[0]):
                texts[0] = os.path.join(folder, texts[0])
            argv += [flag, *texts]
    return argv


def _distribution(spec: Dict[str, Any], at: str) -> Any:
    from .. import dist

    spec = dict(spec)
    kind = spec.pop("dist", None)
    names = [n for n in dist.__all__ if n not in ("Distribution", "from_dict")]
    if kind not in names:
        raise UsageError(f"{at}: dist must be one of {', '.join(names)} (got {shown(kind)})")
    import inspect

    cls = getattr(dist, kind)
    allowed = [p for p in inspect.signature(cls).parameters]
    unknown = [k for k in spec if k not in allowed]
    if unknown:
        raise UsageError(
            f"{at}: {kind} has no argument {shown(unknown[0])} (it takes {', '.join(allowed)})"
        )
    missing = [
        k
        for k, p in inspect.signature(cls).parameters.items()
        if p.default is inspect.Parameter.empty and k not in spec
    ]
    if missing:
        raise UsageError(f"{at}: {kind} needs {', '.join(missing)}")
    try:
        return cls(**spec)
    except ValueError as exc:
        raise UsageError(f"{at}: {kind}: {exc}") from None


def _vary(vary: Any, where: str) -> Dict[str, Any]:
    if not isinstance(vary, dict) or not vary:
        raise UsageError(
            f"{where}: [vary] must be a table of at least one field path (got {shown(vary)})"
        )
    out: Dict[str, Any] = {}
    for path, spec in vary.items():
        at = f"{where} [vary] {path}"
        if isinstance(spec, dict):
            out[path] = _distribution(spec, at)
        elif isinstance(spec, list):
            out[path] = spec
        else:
            raise UsageError(
                f"{at}: expected a list (a grid axis) or a table with dist = ... "
                f"(got {shown(spec)})"
            )
    return out


def _integer(data: Dict[str, Any], key: str, where: str, low: int) -> Optional[int]:
    value = data.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise UsageError(f"{where} {key}: must be an integer >= {low} (got {shown(value)})")
    return value


def _number(value: Any, at: str, kind: Any = FINITE) -> float:
    try:
        return kind.check(value)
    except BadValue as exc:
        raise UsageError(f"{at}: {exc}") from None


def read_study(filename: str, n: Optional[int] = None) -> Study:
    """The study file ``filename`` (``n`` overrides its n); every problem a UsageError
    naming the file and the key."""
    from .. import campaign as c
    from ..campaign._report import HEADLINE
    from ..result import METRIC_UNITS
    from . import simulate
    from .options import read_text_file, read_toml

    where = filename
    data = read_toml(read_text_file(filename, "STUDY.toml", "a TOML file", "a study file"), where)
    unknown = [k for k in data if k not in STUDY_KEYS]
    if unknown:
        raise UsageError(
            f"{where}: unknown key {shown(unknown[0])} (allowed: {', '.join(STUDY_KEYS)})"
        )
    base_table = data.get("base", {})
    if not isinstance(base_table, dict):
        raise UsageError(f"{where}: base must be a table [base] (got {shown(base_table)})")
    parser = _simulate_parser(where)
    folder = os.path.dirname(filename)
    args = parser.parse_args(_base_argv(base_table, parser, where, folder))
    try:
        base = simulate.scenario_from_args(args)
    except UsageError as exc:
        raise UsageError(f"{where} [base]: {exc}") from None
    except ValueError as exc:
        raise UsageError(f"{where} [base]: {exc}") from None
    vary = _vary(data.get("vary"), where)
    seed = _integer(data, "seed", where, 0) or 0
    samples = _integer(data, "n", where, 1)
    window = data.get("metrics_window")
    if window is not None:
        if not isinstance(window, list) or len(window) != 2:
            raise UsageError(f"{where} metrics_window: expected [T_A, T_B] (got {shown(window)})")
        window = tuple(_number(v, f"{where} metrics_window") for v in window)
    if n is not None:
        samples = n
    try:
        campaign = c.Campaign(base, vary, n=samples, seed=seed, window=window)
    except ValueError as exc:
        raise UsageError(f"{where}: {exc}") from None
    tdt = data.get("trajectories_dt")
    if tdt is None:
        span = base.t_end - base.t0
        tdt = base.dt * max(1, math.ceil(span / TRAJECTORY_POINTS / base.dt))
    else:
        tdt = _number(tdt, f"{where} trajectories_dt", POSITIVE)
    headline = data.get("headline", list(HEADLINE))
    if not isinstance(headline, list) or not headline:
        raise UsageError(
            f"{where} headline: expected a list of metric keys (got {shown(headline)})"
        )
    for key in headline:
        if key not in METRIC_UNITS:
            raise UsageError(
                f"{where} headline: {shown(key)} is not a metric key (docs/guidance.md#metrics)"
            )
    return Study(campaign, float(tdt), tuple(headline))


# --------------------------------------------------------------------------- command


def _executor(args: argparse.Namespace) -> Tuple[str, Any]:
    if args.scheduler is None:
        return args.executor or "threads", None
    if args.executor not in (None, "dask"):
        raise UsageError(f"--scheduler: the executor is dask (got --executor {args.executor})")
    try:
        from distributed import Client
    except ImportError as exc:
        raise CommandError(
            f"--scheduler needs dask.distributed: pip install 'auvtrack[dask]' ({exc})"
        ) from None
    try:
        return "dask", Client(args.scheduler, timeout=30)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CommandError(f"--scheduler {args.scheduler}: cannot connect: {exc}") from None


def _terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no stream, or a closed one
        return False


def run(args: argparse.Namespace) -> int:
    """Run ``auvtrack campaign``."""
    from ..campaign import _report
    from ..campaign._storage import DEFINITION

    study = read_study(args.study, args.n)
    out = args.out
    if os.path.exists(os.path.join(out, DEFINITION)) and not args.resume:
        raise UsageError(
            f"--out {out} already holds a campaign: --resume completes it, "
            "or choose another directory"
        )
    make_directory(out)
    try:
        _report.remove_report(out)  # before the runs: no report beside a partial set
    except OSError as exc:
        raise CommandError(f"cannot write into {out}: {os_error(exc)}") from None
    executor, client = _executor(args)
    try:
        result = study.campaign.run(
            executor=executor,
            workers=args.workers,
            out=out,
            trajectories_dt=study.trajectories_dt,
            progress=not args.quiet and _terminal(sys.stderr),
            client=client,
            resume=args.resume,
        )
    finally:
        if client is not None:
            client.close()
    summary = _report.summary(result.table, study.headline)
    try:
        written = _report.write(out, result, study.headline, summary)
    except OSError as exc:
        raise CommandError(f"cannot write into {out}: {os_error(exc)}") from None
    if not args.quiet:
        print(_report.heading(result))
        print(_report.format_summary(summary))
        print(f"wrote {len(written) - 1} figures and {_report.REPORT_NAME} to {out}")
    return 0


__all__: Sequence[str] = ("add_parser", "run", "read_study", "Study")
