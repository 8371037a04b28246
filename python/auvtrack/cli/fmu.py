"""``auvtrack fmu list | export NAME [-o DIR] [--fmi-version 2|3] | check FILE``: the FMUs
shipped with the package."""

from __future__ import annotations

import argparse
import os
from typing import Any, Dict, Optional, Sequence, Union

from .common import CommandError, Parser, UsageError, add_command, os_error
from .values import POSITIVE, assignments, file_name

DESCRIPTION = """\
examples:
  auvtrack fmu list
  auvtrack fmu export AUVClosedLoop -o fmus
  auvtrack fmu export AUVPlant --fmi-version 3 -o fmus
  auvtrack fmu check fmus/AUVClosedLoop.fmu
"""

CHECK_DESCRIPTION = """\
Prints one PASS/FAIL line per check; exit status 1 if any check fails.

examples:
  auvtrack fmu check fmus/AUVClosedLoop.fmu
  auvtrack fmu check AUVTracker   (a shipped FMU by name)
  auvtrack fmu check AUVClosedLoop --set m22=290 --stop-time 60
  auvtrack fmu check AUVClosedLoop --set path_type=3 --set "waypoints=0,0;40,0;40,20"""


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``fmu`` command and its actions; returns its parser."""
    p = add_command(sub, "fmu", "list, export and check the FMUs (FMI 2.0 and 3.0)", DESCRIPTION)
    fsub = p.add_subparsers(dest="fmu_command", metavar="ACTION", parser_class=Parser)
    q = add_command(
        fsub,
        "list",
        "list the FMUs shipped with auvtrack (name, FMI 2.0 file, FMI 3.0 file)",
        "examples:\n  auvtrack fmu list",
    )
    q.set_defaults(func=run_list)
    q = add_command(
        fsub,
        "export",
        "copy an FMU (or the SSP AUVPlantTracker) into a directory",
        "examples:\n  auvtrack fmu export AUVClosedLoop -o fmus\n  auvtrack fmu export AUVPlant\n"
        "  auvtrack fmu export AUVPlant --fmi-version 3   (writes AUVPlant_fmi3.fmu)\n"
        "  auvtrack fmu export AUVPlantTracker",
    )
    q.add_argument(
        "name",
        type=file_name,
        metavar="NAME",
        help="FMU name (see 'auvtrack fmu list'), or AUVPlantTracker for the SSP",
    )
    q.add_argument(
        "-o", "--output", type=file_name, default=".", metavar="DIR", help="target directory"
    )
    q.add_argument(
        "--fmi-version",
        type=int,
        choices=(2, 3),
        default=2,
        help="FMI version of the exported FMU (default 2; 3 writes NAME_fmi3.fmu; "
        "the SSP AUVPlantTracker holds FMI 2.0 FMUs only)",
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
        help="start value of an FMU variable for the test simulation, e.g. m22=290, a "
        "Boolean true/false or a number, a String the text as given, e.g. "
        "'waypoints=0,0;40,0;40,20' (repeatable)",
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
        locations = []
        for version in fmu.FMI_VERSIONS:  # the FMI 2.0 file, then the FMI 3.0 one
            try:
                locations.append(os.fspath(fmu.path(name, fmi_version=version)))
            except OSError as exc:
                locations.append(f"(FMI {version}.0 not installed: {exc})")
        print(f"{name:16s} " + "  ".join(locations))
    return 0


def run_export(args: argparse.Namespace) -> int:
    """Run ``auvtrack fmu export``."""
    fmu = _fmu_module()
    try:
        if args.name in (fmu.SSP_NAME, fmu.SSP_NAME + ".ssp"):
            if args.fmi_version != 2:
                raise UsageError(
                    f"--fmi-version: {fmu.SSP_NAME} holds FMI 2.0 FMUs only "
                    f"(got {args.fmi_version})"
                )
            written = fmu.export_ssp(args.output)
        else:
            written = fmu.export(args.name, args.output, fmi_version=args.fmi_version)
    except OSError as exc:
        raise CommandError(f"cannot export {args.name} to {args.output}: {os_error(exc)}") from None
    print(f"wrote {os.fspath(written)}")
    return 0


def _variable_types(fmu: Any, name_or_filename: str) -> Dict[str, str]:
    """Variable name -> FMI type (Real, Integer, Boolean, String, ...) of the FMU; empty
    when its model description cannot be read (the check then reports why)."""
    try:
        import fmpy

        filename = os.fspath(fmu._resolve(name_or_filename))
        md = fmpy.read_model_description(filename)
    except Exception:  # no fmpy, no such file, a broken archive: check() reports it
        return {}
    return {v.name: v.type for v in md.modelVariables}


def start_values(
    items: Optional[Sequence[str]], types: Dict[str, str]
) -> Dict[str, Union[float, bool, str]]:
    """The --set items ``NAME=VALUE`` by the type of the variable (``types``): the text
    itself for a String, ``true``/``false``/``1``/``0`` for a Boolean, a whole number for an
    Integer, otherwise (a Real, a name the FMU does not have) a finite number;
    :class:`UsageError` naming --set and the variable otherwise."""
    values: Dict[str, Union[float, bool, str]] = {}
    numbers = []
    for item in items or ():
        name, sep, text = item.partition("=")
        kind = types.get(name.strip()) if sep else None
        if kind == "String":
            values[name.strip()] = text
        elif kind == "Boolean" and text.strip().lower() in ("true", "false"):
            values[name.strip()] = text.strip().lower() == "true"
        else:
            numbers.append(item)
    for name, number in assignments(numbers, "--set").items():
        kind = types.get(name)
        if kind == "Boolean" and number not in (0.0, 1.0):
            raise UsageError(f"--set {name}: a Boolean is true, false, 1 or 0 (got {number:g})")
        if kind in ("Integer", "Enumeration") and not number.is_integer():
            raise UsageError(f"--set {name}: an {kind} must be a whole number (got {number:g})")
        values[name] = number
    return values


def run_check(args: argparse.Namespace) -> int:
    """Run ``auvtrack fmu check``: print :func:`auvtrack.fmu.check`'s report."""
    fmu = _fmu_module()
    values = start_values(args.set, _variable_types(fmu, args.file) if args.set else {})
    try:
        report = fmu.check(args.file, stop_time=args.stop_time, start_values=values)
    except ImportError as exc:
        raise CommandError(f"'auvtrack fmu check' needs fmpy: {exc.__cause__ or exc}") from None
    except OSError as exc:
        raise CommandError(str(exc)) from None
    print(report)
    return 0 if report.passed else 1
