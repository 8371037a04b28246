"""``auvtrack reference``: the reference signals of a path -> CSV."""

from __future__ import annotations

import argparse
from typing import Any

from .. import _core
from . import options
from .common import add_command, write_csv
from .values import file_name

DESCRIPTION = """\
Samples the reference generator (the controller's model of the vehicle: --param /
--params as for 'simulate') on t0, t0 + dt, ..., t_end and writes CSV (stdout unless
--out): t and every reference signal with the suffix _R.

examples:
  auvtrack reference --t-end 10 --dt 1
  auvtrack reference --path figure-eight --phase 0.3 --out ref.csv
  auvtrack reference --u-R0 1e-3 --formulation paper --t-end 30 --dt 0.5
"""


def add_parser(sub: Any) -> None:
    """Register the ``reference`` command."""
    p = add_command(sub, "reference", "sample the reference signals of a path (CSV)", DESCRIPTION)
    options.add_path_options(p)
    options.add_vehicle_options(p, plant=False)
    options.add_reference_options(p)
    g = p.add_argument_group("sampling")
    options.add_time_options(g)
    options.add_tolerance_options(g)
    g.add_argument("--out", type=file_name, metavar="FILE.csv", help="output file (default stdout)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvtrack reference``."""
    from ..tables import reference_columns

    path = options.build_path(args)
    params, _ = options.params_from_args(args)
    generator = _core.ReferenceGenerator(
        params, path, rtol=args.rtol, atol=args.atol, **options.reference_kwargs(args)
    )
    sample = generator.sample(options.t_end(args, path), args.dt)
    write_csv(args.out or "-", reference_columns(sample))
    if args.out:
        print(f"wrote {args.out} ({len(sample.t)} samples)")
    return 0
