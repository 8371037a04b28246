"""``auvtrack fmu list | export NAME [-o DIR] | check FILE``: the FMUs shipped with the
package."""

from __future__ import annotations

import argparse
import os
from typing import Any

from .common import CommandError, Parser, add_command, os_error
from .values import POSITIVE, assignments, file_name

DESCRIPTION = """\
examples:
  auvtrack fmu list
  auvtrack fmu export AUVClosedLoop -o fmus
  auvtrack fmu check fmus/AUVClosedLoop.fmu
"""

CHECK_DESCRIPTION = """\
Prints one PASS/FAIL line per check; exit status 1 if any check fails.

examples:
  auvtrack fmu check fmus/AUVClosedLoop.fmu
  auvtrack fmu check AUVTracker   (a shipped FMU by name)
  auvtrack fmu check AUVClosedLoop --set m22=290 --stop-time 60"""


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``fmu`` command and its actions; returns its parser."""
    p = add_command(sub, "fmu", "list, export and check the FMI 2.0 FMUs", DESCRIPTION)
    fsub = p.add_subparsers(dest="fmu_command", metavar="ACTION", parser_class=Parser)
    q = add_command(
        fsub, "list", "list the FMUs shipped with auvtrack", "examples:\n  auvtrack fmu list"
    )
    q.set_defaults(func=run_list)
    q = add_command(
        fsub,
        "export",
        "copy an FMU into a directory",
        "examples:\n  auvtrack fmu export AUVClosedLoop -o fmus\n  auvtrack fmu export AUVPlant",
    )
    q.add_argument(
        "name", type=file_name, metavar="NAME", help="FMU name (see 'auvtrack fmu list')"
    )
    q.add_argument(
        "-o", "--output", type=file_name, default=".", metavar="DIR", help="target directory"
    )
    q.set_defaults(func=run_export)
    q = add_command(
        fsub, "check", "validate an FMU with fmpy and co-simulate it briefly", CHECK_DESCRIPTION
    )
    q.add_argument(
        "file", type=file_name, metavar="FILE", help=".fmu file, or the name of a shipped FMU"
    )
    q.add_argument(
        "--stop-time",
        type=POSITIVE,
        default=10.0,
        metavar="S",
        help="length of the test simulation [s]",
    )
    q.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="start value of an FMU variable for the test simulation, e.g. m22=290 (repeatable)",
    )
    q.set_defaults(func=run_check)
    return p


def _fmu_module() -> Any:
    try:
        from .. import fmu
    except ImportError as exc:
        raise CommandError(f"the FMU support is not available: {exc}") from None
    return fmu


def run_list(args: argparse.Namespace) -> int:
    """Run ``auvtrack fmu list``."""
    fmu = _fmu_module()
    for name in fmu.NAMES:
        try:
            location = os.fspath(fmu.path(name))
        except OSError as exc:
            location = f"(not installed: {exc})"
        print(f"{name:16s} {location}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    """Run ``auvtrack fmu export``."""
    fmu = _fmu_module()
    try:
        written = fmu.export(args.name, args.output)
    except OSError as exc:
        raise CommandError(f"cannot export {args.name} to {args.output}: {os_error(exc)}") from None
    print(f"wrote {os.fspath(written)}")
    return 0


def run_check(args: argparse.Namespace) -> int:
    """Run ``auvtrack fmu check``: print :func:`auvtrack.fmu.check`'s report."""
    fmu = _fmu_module()
    start_values = assignments(args.set, "--set")
    try:
        report = fmu.check(args.file, stop_time=args.stop_time, start_values=start_values)
    except ImportError as exc:
        raise CommandError(f"'auvtrack fmu check' needs fmpy: {exc.__cause__ or exc}") from None
    except OSError as exc:
        raise CommandError(str(exc)) from None
    print(report)
    return 0 if report.passed else 1
