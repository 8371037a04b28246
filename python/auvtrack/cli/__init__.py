"""The ``auvtrack`` command line.

    auvtrack paper [--out DIR]          reproduce the paper's section 6 (figures, CSV, report)
    auvtrack simulate [options]         any closed-loop scenario -> summary, CSV, plot
    auvtrack reference [options]        the reference signals of a path -> CSV
    auvtrack compare [--out DIR]        every controller on every scenario -> CSV, table, figures
    auvtrack campaign STUDY.toml --out DIR   a Monte Carlo study / sweep -> rows, summary, figures
    auvtrack fmu list | export NAME [-o DIR] | check FILE

Exit status (docs/cli.md#errors-and-exit-status): 0 success; 1 runtime failure
(``auvtrack.InfeasibleReferenceError``, ``auvtrack.SolverError``, a failed FMU check, a
file that cannot be written, out of memory); 2 usage error (a bad option or value, a
value the library rejects with ``ValueError``); 3 internal error (a bug); 130
interrupted (Ctrl-C). Every error is one line on stderr, never a traceback
(``AUVTRACK_DEBUG=1`` adds the traceback). Every output file is written to a temporary
name and renamed into place when complete (:mod:`auvtrack._output`), and an interrupt
ends the command with 130 (:mod:`auvtrack.cli.interrupts`).

The commands are thin: they parse the options (:mod:`auvtrack.cli.options`), build the
library objects (``simulate`` an :class:`auvtrack.Scenario`), call the library
(:mod:`auvtrack.paper`, :func:`auvtrack.fmu.check`) and print or write the result.
"""

from __future__ import annotations

import os
import sys
import traceback
import warnings
from typing import Any, Optional, Sequence, Tuple

from .common import PROG, CommandError
from .interrupts import InterruptGuard
from .parser import build_parser

__all__ = [
    "main",
    "build_parser",
    "EXIT_OK",
    "EXIT_FAILURE",
    "EXIT_USAGE",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
]

EXIT_OK = 0
#: A runtime failure: infeasible reference, solver error, failed FMU check, unwritable file.
EXIT_FAILURE = 1
#: A usage error: bad option or value (argparse's own status), or a ValueError.
EXIT_USAGE = 2
#: An unexpected exception: a bug in auvtrack.
EXIT_INTERNAL = 3
#: Interrupted (128 + SIGINT, what a shell reports for a command killed by Ctrl-C).
EXIT_INTERRUPTED = 130

#: Set to 1 to print the traceback of an error as well.
DEBUG_VARIABLE = "AUVTRACK_DEBUG"


def one_line(text: str) -> str:
    """``text`` on one line (a message with line breaks is joined with " | ")."""
    lines = [line.strip() for line in str(text).splitlines()]
    return " | ".join(line for line in lines if line)


def _os_error(exc: OSError) -> str:
    reason = exc.strerror or str(exc) or type(exc).__name__
    return f"{exc.filename}: {reason}" if exc.filename else reason


def _classify(exc: BaseException) -> Tuple[int, Optional[str]]:
    """Exit status and one-line message (None: nothing to print) of an exception that
    ended a command."""
    if isinstance(exc, SystemExit):  # argparse (--help, usage errors) or a library exit
        code = exc.code
        if code is None or isinstance(code, int):
            return int(code or 0), None
        return EXIT_USAGE, str(code)
    if isinstance(exc, CommandError):
        return exc.status, str(exc)
    if isinstance(exc, BrokenPipeError):  # stdout closed early (e.g. '| head')
        return EXIT_FAILURE, None
    if isinstance(exc, MemoryError):
        detail = str(exc)
        return EXIT_FAILURE, "out of memory" + (f" ({detail})" if detail else "")
    if isinstance(exc, OSError):
        return EXIT_FAILURE, _os_error(exc)
    if isinstance(exc, ValueError):
        return EXIT_USAGE, str(exc) or type(exc).__name__
    if isinstance(exc, (RuntimeError, ImportError)):
        return EXIT_FAILURE, f"{type(exc).__name__}: {exc}"
    return EXIT_INTERNAL, (
        f"internal error: {type(exc).__name__}: {exc} (a bug in auvtrack; "
        f"{DEBUG_VARIABLE}=1 shows the traceback)"
    )


def _silence_stdout() -> None:
    """After a broken pipe: send the rest of stdout to /dev/null, so that Python's final
    flush does not report the same error again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``auvtrack`` command with ``argv`` (default ``sys.argv[1:]``); returns the
    exit status (0, 1, 2, 3 or 130; docs/cli.md#errors-and-exit-status). Errors are
    printed as one line on stderr."""
    prog = PROG
    debug = os.environ.get(DEBUG_VARIABLE, "") not in ("", "0")
    with InterruptGuard() as guard:
        error: Optional[BaseException] = None
        status = EXIT_OK
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _warning_printer(lambda: prog)
                parser = build_parser()
                args = parser.parse_args(argv)
                names = (getattr(args, "command", None), getattr(args, "fmu_command", None))
                prog = " ".join([PROG] + [c for c in names if c])
                status = int(args.func(args) or 0)
                sys.stdout.flush()
                guard.check()  # an interrupt Python swallowed in a callback
        except BaseException as exc:  # every way a command can end is reported below
            guard.settle()
            error = exc
        guard.settle()
        if error is not None and debug and not isinstance(error, SystemExit):
            traceback.print_exception(type(error), error, error.__traceback__)
        if isinstance(error, BrokenPipeError):
            _silence_stdout()
        if guard.interrupted or isinstance(error, KeyboardInterrupt):
            # whatever else went wrong after it, the command was interrupted
            status = EXIT_INTERRUPTED
            _report(f"{prog}: interrupted")
        elif error is not None:
            status, message = _classify(error)
            if message:
                _report(f"{prog}: error: {message}")
        return status


def _report(line: str) -> None:
    try:
        print(one_line(line), file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed
        pass


def _warning_printer(prog: Any) -> Any:
    """``warnings.showwarning`` printing one line: ``auvtrack CMD: warning: message``."""

    def show(message: Any, category: Any, filename: str, lineno: int, *rest: Any) -> None:
        _report(f"{prog()}: warning: {category.__name__}: {message}")

    return show


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
