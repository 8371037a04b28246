"""The argument parser of the ``auvtrack`` command: the top level and one sub-command
per module (paper, simulate, reference, compare, campaign, fmu)."""

from __future__ import annotations

import argparse

from . import campaign, compare, fmu, paper, reference, simulate
from .common import PROG, Parser, UsageError

EPILOG = """\
examples:
  auvtrack paper --out results/paper
  auvtrack simulate --path figure-eight --initial-error 0.5 1 1 --out run.csv --plot run.png
  auvtrack reference --path circle --radius 20 --t-end 60 --dt 1 --out ref.csv
  auvtrack compare --out results/comparison --quick
  auvtrack campaign examples/campaigns/paper_uncertainty.toml --out study --n 10
  auvtrack fmu list

exit status: 0 success; 1 runtime failure (InfeasibleReferenceError, SolverError,
failed FMU check, unwritable file, out of memory); 2 usage error or a value the library
rejects (ValueError); 3 internal error (a bug; AUVTRACK_DEBUG=1 shows the traceback);
130 interrupted. Errors are one line on stderr. Files are written to a temporary name and
renamed into place when complete. Guide: docs/cli.md#errors-and-exit-status.
"""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``auvtrack`` command."""
    from .. import __version__

    parser = Parser(
        prog=PROG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Trajectory tracking of an underactuated planar AUV: "
        "reproduce the paper, simulate, sample references, FMUs.",
        epilog=EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    paper.add_parser(sub)
    simulate.add_parser(sub)
    reference.add_parser(sub)
    compare.add_parser(sub)
    campaign.add_parser(sub)
    p = fmu.add_parser(sub)
    p.set_defaults(func=lambda args: _missing(p, "ACTION (list, export or check)"))
    parser.set_defaults(func=lambda args: _missing(parser, "COMMAND"))
    return parser


def _missing(parser: argparse.ArgumentParser, what: str) -> int:
    raise UsageError(f"missing {what} (see '{parser.prog} --help')")
