"""``auvtrack paper``: reproduce the paper's section 6 (figures, CSV, report)."""

from __future__ import annotations

import argparse
from typing import Any

from . import options
from .common import CommandError, add_command, make_directory, os_error
from .values import file_name


def _description() -> str:
    from .. import paper

    return f"""\
Runs the paper's section 6 scenario (docs/paper.md#paper-scenario) with both controllers
over one full circle (0 .. {options.paper().t_end:.1f} s) and writes into DIR: the figures
fig03_F_u.png ... fig11_errors.png and track.png, {paper.CSV_NAME} (every signal of both
runs, columns 'lookahead.<name>' and 'paper.<name>') and {paper.REPORT_NAME} (the paper's
numbers against auvtrack's, convergence figures, the figures embedded). Prints a summary
table.

examples:
  auvtrack paper
  auvtrack paper --out /tmp/paper
"""


def add_parser(sub: Any) -> None:
    """Register the ``paper`` command."""
    p = add_command(
        sub, "paper", "reproduce the paper's section 6 (figures, CSV, report)", _description()
    )
    from .. import paper

    p.add_argument(
        "--out",
        type=file_name,
        default=paper.DEFAULT_DIRECTORY,
        metavar="DIR",
        help="output directory",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvtrack paper``."""
    from .. import paper

    out = args.out
    make_directory(out)
    try:
        written = paper.write(out)
    except OSError as exc:
        raise CommandError(f"cannot write into {out}: {os_error(exc)}") from None
    t = written.results[paper.LABELS["lookahead"]].t
    print(f"auvtrack paper: paper scenario, one full circle (0 .. {t[-1]:.1f} s), two controllers")
    print(written.summary)
    print(
        f"wrote {len(written.figures)} figures, {paper.CSV_NAME} and {paper.REPORT_NAME} to {out}"
    )
    return 0
