"""The ``auvtrack`` command line.

    auvtrack paper [--out DIR]          reproduce the paper's section 6 (figures, CSV, report)
    auvtrack simulate [options]         any closed-loop scenario -> summary, CSV, plot
    auvtrack reference [options]        the reference signals of a path -> CSV
    auvtrack fmu list | export NAME [-o DIR] | check FILE

Exit status: 0 on success, 2 for usage errors and values the library rejects
(``ValueError``), 1 for runtime failures (``auvtrack.InfeasibleReferenceError``,
``auvtrack.SolverError``, failed FMU checks, files that cannot be written). Errors are one
line on stderr, never a traceback.

The commands are thin: they parse the options (:mod:`auvtrack.cli.options`), build the
library objects (``simulate`` an :class:`auvtrack.Scenario`), call the library
(:mod:`auvtrack.paper`, :func:`auvtrack.fmu.check`) and print or write the result.
"""

from __future__ import annotations

import sys
from typing import Optional, Sequence

from .common import PROG, CommandError
from .parser import build_parser

__all__ = ["main", "build_parser"]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``auvtrack`` command with ``argv`` (default ``sys.argv[1:]``); returns the
    exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    prog = " ".join(
        [PROG]
        + [c for c in (getattr(args, "command", None), getattr(args, "fmu_command", None)) if c]
    )
    try:
        return int(args.func(args) or 0)
    except CommandError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return exc.status
    except ValueError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print(f"{prog}: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
