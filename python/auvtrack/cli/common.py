"""What every ``auvtrack`` command shares: its errors, the parser and help classes, and
file output."""

from __future__ import annotations

import argparse
import os
import re
import sys
from typing import Any, Dict, NoReturn

PROG = "auvtrack"

#: What argparse takes for a negative number (a value) rather than an option: ``-2``,
#: ``-0.5``, ``-.5``, ``-1e-3``, ``-inf``, ``-nan`` (argparse itself knows only the first three).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)


class CommandError(Exception):
    """An error reported as one line on stderr with the given exit status."""

    def __init__(self, message: str, status: int = 1):
        super().__init__(message)
        self.status = status


class UsageError(CommandError):
    """Bad command-line usage found after parsing (exit status 2)."""

    def __init__(self, message: str):
        super().__init__(message, 2)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (status 2) instead of usage + error, and negative
    numbers in any notation (``-1e-3``, ``-inf``) taken as values, not as options."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        namespace, extras = super().parse_known_args(args, namespace)
        for action in self._actions:
            # argparse (before 3.13) drops a value "--" given as --opt=-- and stores [],
            # unchecked by type and choices
            if action.nargs is not None or not action.option_strings:
                continue
            value = getattr(namespace, action.dest, None)
            if isinstance(action, argparse._AppendAction) and isinstance(value, list):
                bad = any(isinstance(v, list) for v in value)
            else:
                bad = isinstance(action, argparse._StoreAction) and isinstance(value, list)
            if bad:
                self.error(f"argument {'/'.join(action.option_strings)}: expected one argument")
        return namespace, extras

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


class Formatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the examples' layout; appends the default to options that have one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            action.default not in (None, False, argparse.SUPPRESS)
            and action.option_strings
            and "%(default)" not in text
            and "(default" not in text
        ):
            text += " (default: %(default)s)"
        return text


def add_command(sub: Any, name: str, help: str, description: str) -> argparse.ArgumentParser:
    """A sub-command parser with the shared help layout."""
    return sub.add_parser(name, help=help, description=description, formatter_class=Formatter)


def os_error(exc: OSError) -> str:
    """The reason of an OSError without its errno prefix."""
    return str(exc.strerror or exc)


def make_directory(path: str) -> None:
    """Create the output directory ``path`` (and its parents) if needed; CommandError
    when it cannot be created."""
    if os.path.exists(path) and not os.path.isdir(path):  # makedirs says "File exists"
        raise CommandError(f"cannot create {path}: it exists and is not a directory")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise CommandError(f"cannot create {path}: {os_error(exc)}") from None


def write_csv(target: str, columns: Dict[str, Any]) -> None:
    """Write ``columns`` as CSV to the file ``target`` (its folder created if needed), or
    to stdout for ``"-"``; CommandError when it cannot be written."""
    from ..tables import write_csv as _write

    if target == "-":
        _write(sys.stdout, columns)
        return
    directory = os.path.dirname(os.path.abspath(target))
    try:
        os.makedirs(directory, exist_ok=True)
        _write(target, columns)
    except OSError as exc:
        raise CommandError(f"cannot write {target}: {os_error(exc)}") from None
