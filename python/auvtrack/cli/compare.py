"""``auvtrack compare``: every controller on every mission and condition (the comparison
study, docs/comparison.md) -> CSV, Markdown, figures."""

from __future__ import annotations

import argparse
import time
from typing import Any

from .common import CommandError, add_command, make_directory, os_error
from .values import file_name

DEFAULT_DIRECTORY = "comparison"


def _description() -> str:
    from .. import comparison as c

    return f"""\
Runs the comparison study (docs/comparison.md): the look-ahead, paper-literal, LOS,
ILOS, ALOS and adaptive controllers on the paper circle, the figure-eight and a
lawnmower survey, each nominal, with every plant parameter {100 * c.MISMATCH:g} % above the
controllers', with a {c.CURRENT.speed:g} m/s current toward +y unknown to the controllers, and
with both; every controller limited to F_u_max = {c.LIMITS["F_u_max"]:g} N, F_r_max =
{c.LIMITS["F_r_max"]:g} N m. Metrics over the second half of each run. Writes into DIR:
{c.CSV_NAME} (one row per controller x scenario, every metric; a failed run is a row
with its status and message), {c.MARKDOWN_NAME} (per scenario the headline metrics, the best
in bold, and a discussion computed from the numbers), a track figure per scenario and a
bar chart per headline metric (PNG). Prints the discussion.

examples:
  auvtrack compare --out results/comparison
  auvtrack compare --out /tmp/comparison --quick
"""


def add_parser(sub: Any) -> None:
    """Register the ``compare`` command."""
    p = add_command(
        sub,
        "compare",
        "compare every controller on a fixed set of scenarios (CSV, Markdown, figures)",
        _description(),
    )
    from .. import comparison as c

    p.add_argument(
        "--out", type=file_name, default=DEFAULT_DIRECTORY, metavar="DIR", help="output directory"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"output step {c.QUICK_DT:g} s instead of {c.FULL_DT:g} s (same missions and "
        "windows): faster",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvtrack compare``."""
    from .. import comparison

    out = args.out
    make_directory(out)  # before the runs: a bad DIR fails at once
    start = time.perf_counter()
    study = comparison.study(quick=args.quick)
    try:
        written = comparison.write(out, study)
    except OSError as exc:
        raise CommandError(f"cannot write into {out}: {os_error(exc)}") from None
    table = study.table
    failed = int((table["status"] != "ok").sum())
    print(
        f"auvtrack compare: {table['controller'].nunique()} controllers x "
        f"{table['scenario'].nunique()} scenarios ({'quick' if args.quick else 'full'}), "
        f"{failed} failed, {time.perf_counter() - start:.1f} s"
    )
    print(comparison.discussion(table))
    print(f"wrote {len(written)} files to {out}")
    return 0
