"""``auvtrack simulate``: any closed-loop scenario -> summary, CSV, plot."""

from __future__ import annotations

import argparse
import json
import math
import os
from typing import Any, Dict, Optional

from ..scenario import Scenario
from . import options
from .common import CommandError, UsageError, add_command, os_error, write_csv
from .values import FINITE, BadValue, file_name, shown


def _description() -> str:
    s = options.paper()
    c = s.controller
    return f"""\
Simulates the closed loop (plant + reference + controller). Defaults: the paper's
circle and vehicle, look-ahead controller with K_P = {c.kp[0]:g}, K_D = {c.kd[0]:g}, \
L = {c.lookahead:g} m, vehicle
exactly on the reference, one period of the path (100 s for a line), dt = {s.dt:g} s.
Vehicle parameters: --params FILE.toml ([vehicle] table: controller and plant;
optional [plant] table: plant only), then --param (both) and --plant-param (plant only)
override; names m11 m22 m33 Xu Xuu Yv Yvv Nr Nrr, or the rigid-body m Iz X_udot Y_vdot
N_rdot. CSV columns are the Python attribute names (t, x, ..., F_u, F_r, x_e, ...);
reference signals carry the suffix _R (x_R, psi_R, u_R, F_u_R, ...); a controller's
internal states follow under their names (LOS: tau, psi_f, r_f, r_f_dot, z_psi, z_u,
then y_int or beta_hat; adaptive: the estimates m11, m22, ..., k_Y_I). --controller
los|ilos|alos follows the path at U_d (path following); the reference still runs and the
errors x_e, ..., e_p are against it, so for path following read the cross-track error
(docs/guidance.md#line-of-sight-guidance). --controller adaptive adapts estimates of the
model and of a constant force to the plant (docs/theory.md#adaptive-inverse-dynamics).

examples:
  auvtrack simulate --initial-error 0.5 1 1
  auvtrack simulate --path figure-eight --amplitude 20 --rate 0.01 --phase 0.3 \\
      --F-u-max 500 --F-r-max 100 --param m22=300 --out fig8.csv --plot fig8.png
  auvtrack simulate --path line --heading 0.5 --speed 0.3 --controller paper \\
      --initial-error 0 1 0 --t-end 60
  auvtrack simulate --params auv.toml --plant-param m22=290 --disturbance 0 2 0
  auvtrack simulate --initial-error 0.5 1 1 --metrics --metrics-json metrics.json
  auvtrack simulate --initial-error 0.5 1 1 --current 0.05 0.3 --known-current exact
  auvtrack simulate --current 0.05 0.3 --current-gm 0.01 0.002 0.01 0.02 \\
      --current-seed 7 --current-speed-bounds 0 0.1 --plot gm.png
  auvtrack simulate --path line --speed 0.3 --controller ilos --initial-error 0 3 0 \\
      --current 0.05 1.5708 --lookahead-distance 5 --los-gain sigma=0.05 --t-end 1500
  auvtrack simulate --controller adaptive --kp 1 --kd 2 --initial-error 0.5 1 1 \\
      --plant-param m22=345 --inertial-force 2 -1 --t-end 600 --dt 1 \\
      --metrics --metrics-window 300 600
"""


def add_parser(sub: Any) -> None:
    """Register the ``simulate`` command."""
    p = add_command(sub, "simulate", "simulate any closed-loop scenario", _description())
    options.add_path_options(p)
    options.add_controller_options(p)
    options.add_vehicle_options(p, plant=True)
    g = p.add_argument_group("run (docs/theory.md#simulation)")
    options.add_time_options(g)
    g.add_argument(
        "--initial-error",
        type=FINITE,
        nargs="+",
        metavar="E",
        help="X_E Y_E PSI_E [m m rad] (velocities from --initial-velocity), "
        "or all six errors X_E Y_E PSI_E U_E V_E R_E; default: on the reference",
    )
    g.add_argument(
        "--initial-velocity",
        nargs="+",
        metavar="V",
        help="with a 3-value --initial-error: rest (default), reference, or U V R",
    )
    g.add_argument(
        "--initial-state",
        type=FINITE,
        nargs=6,
        metavar=("X", "Y", "PSI", "U", "V", "R"),
        help="absolute initial state instead of --initial-error",
    )
    g.add_argument(
        "--disturbance",
        type=FINITE,
        nargs=3,
        metavar=("X", "Y", "N"),
        help="constant body-frame disturbance X_ext [N], Y_ext [N], N_ext [N m]",
    )
    g.add_argument(
        "--inertial-force",
        type=FINITE,
        nargs=2,
        metavar=("X", "Y"),
        help="constant force fixed in the inertial frame, X [N] along x, Y [N] along y "
        "(it turns with the vehicle in body axes; instead of --disturbance)",
    )
    g.add_argument(
        "--method", choices=("adams", "bdf"), default=options.paper().method, help="CVODE method"
    )
    options.add_tolerance_options(g)
    options.add_current_options(p)
    options.add_reference_options(p)
    g = p.add_argument_group("output")
    g.add_argument(
        "--out", type=file_name, metavar="FILE.csv", help="write every signal as CSV ('-': stdout)"
    )
    g.add_argument("--plot", type=file_name, metavar="FILE.png", help="write an overview figure")
    g.add_argument("-q", "--quiet", action="store_true", help="no summary on stdout")
    g.add_argument(
        "--metrics",
        action="store_true",
        help="print the tracking metrics of the whole run, sorted by name, with units "
        "(docs/guidance.md#metrics; also with --quiet)",
    )
    g.add_argument(
        "--metrics-json",
        type=file_name,
        metavar="FILE.json",
        help="write the tracking metrics as a JSON object {name: value} (a settling time "
        "that is never reached: null)",
    )
    g.add_argument(
        "--metrics-window",
        type=FINITE,
        nargs=2,
        metavar=("T_A", "T_B"),
        help="the metrics of --metrics and --metrics-json over T_A .. T_B [s] only "
        "(default the whole run)",
    )
    p.set_defaults(func=run)


def _initial_condition(args: argparse.Namespace) -> Dict[str, Any]:
    kwargs: Dict[str, Any] = {}
    if args.initial_error is not None:
        if len(args.initial_error) not in (3, 6):
            raise UsageError(
                "--initial-error takes 3 values (X_E Y_E PSI_E) or 6 "
                f"(... U_E V_E R_E), got {len(args.initial_error)}"
            )
        kwargs["initial_error"] = tuple(args.initial_error)
    if args.initial_state is not None:
        kwargs["initial_state"] = tuple(args.initial_state)
    if args.initial_velocity is not None:
        iv = args.initial_velocity
        if len(iv) == 1 and iv[0] in ("rest", "reference"):
            kwargs["initial_velocity"] = iv[0]
        elif len(iv) == 3:
            try:
                kwargs["initial_velocity"] = tuple(FINITE(v) for v in iv)
            except ValueError:
                raise UsageError(
                    f"--initial-velocity: {shown(' '.join(iv))} are not 3 numbers"
                ) from None
            except BadValue as exc:
                raise UsageError(f"--initial-velocity: {exc}") from None
        else:
            raise UsageError("--initial-velocity takes 'rest', 'reference' or three numbers U V R")
    return kwargs


def _disturbance(args: argparse.Namespace) -> Any:
    """--disturbance (body frame) or --inertial-force (inertial frame) as simulate takes it."""
    from .. import _core

    if args.inertial_force is None:
        return None if args.disturbance is None else tuple(args.disturbance)
    if args.disturbance is not None:
        raise UsageError(
            "--inertial-force and --disturbance: give one of them (a run has one disturbance)"
        )
    return _core.InertialForce(*args.inertial_force)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The :class:`auvtrack.Scenario` the ``simulate`` options describe."""
    path = options.build_path(args)
    params, plant_params = options.params_from_args(args)
    controller = options.build_controller(args, params, path)
    horizon = options.t_end(args, path)
    current, known_current = options.build_current(args)
    options.check_current_horizon(current, horizon)
    if current is not None:  # the scenario's current fields; none: the plain scenario
        extra: Dict[str, Any] = {"current": current, "known_current": known_current}
    else:
        extra = {}
    return Scenario(
        plant_params=plant_params,
        path=path,
        controller=controller,
        t_end=horizon,
        dt=args.dt,
        disturbance=_disturbance(args),
        rtol=args.rtol,
        atol=args.atol,
        method=args.method,
        **_initial_condition(args),
        **options.reference_kwargs(args),
        **extra,
    )


def _number(value: Optional[float]) -> str:
    from ..paper import format_number

    return format_number(value, 5)


def _settling(t_settled: Optional[float]) -> str:
    if t_settled is None:
        return "|e_p| does not settle below 1 cm within the run"
    return f"|e_p| < 1 cm from t = {_number(t_settled)} s"


def _path_following(path: Any, result: Any) -> str:
    """The summary line of a path-following run: the final distance to the path."""
    cross_track = path.closest_point(float(result.x[-1]), float(result.y[-1]))[1]
    return (
        f"path following: final cross-track error {_number(cross_track)} m (to the closest "
        "path point, positive to the left; the errors below are against the reference)"
    )


def _metric_value(value: float) -> str:
    return "nan (never)" if math.isnan(value) else _number(value)


def print_metrics(metrics: Dict[str, float]) -> None:
    """The metrics one per line, sorted by name: ``name = value unit``."""
    from ..result import METRIC_UNITS

    print("metrics (docs/guidance.md#metrics):")
    width = max(len(name) for name in metrics)
    for name in sorted(metrics):
        unit = METRIC_UNITS[name]
        unit = "" if unit == "1" else f" {unit}"
        print(f"  {name:<{width}} = {_metric_value(metrics[name])}{unit}")


def write_metrics_json(target: str, metrics: Dict[str, float]) -> None:
    """The metrics as one JSON object, keys sorted, NaN as null, written atomically."""
    from .._output import output_file

    values = {k: (None if math.isnan(v) else v) for k, v in sorted(metrics.items())}
    try:
        directory = os.path.dirname(os.path.abspath(target))
        os.makedirs(directory, exist_ok=True)
        with output_file(target, "w", encoding="utf-8") as fh:
            json.dump(values, fh, indent=2, allow_nan=False)
            fh.write("\n")
    except OSError as exc:
        raise CommandError(f"cannot write {target}: {os_error(exc)}") from None


def print_estimates(controller: Any, result: Any) -> None:
    """The adaptive controller's estimates: nominal (its own model) -> final, a few per
    line."""
    nominal = controller.theta_of(controller.params)
    items = [
        f"{name} {_number(float(theta0))} -> {_number(float(result.theta_hat[name][-1]))}"
        for name, theta0 in zip(result.theta_names, nominal)
    ]
    print("estimates theta_hat, nominal -> final (docs/theory.md#adaptive-inverse-dynamics):")
    line = ""
    for item in items:
        if line and len(line) + len(item) + 2 > 88:
            print(f"{line},")
            line = ""
        line = f"{line}, {item}" if line else f"  {item}"
    print(line)


def _metrics(args: argparse.Namespace, result: Any) -> Optional[Dict[str, float]]:
    """The metrics --metrics/--metrics-json ask for (None: neither), over --metrics-window."""
    if not (args.metrics or args.metrics_json):
        return None
    if args.metrics_window is None:
        return result.metrics()
    try:
        return result.metrics(window=tuple(args.metrics_window))
    except ValueError as exc:
        message = str(exc).removeprefix("window: ")
        raise UsageError(f"--metrics-window: {message}") from None


def run(args: argparse.Namespace) -> int:
    """Run ``auvtrack simulate``."""
    from ..paper import convergence
    from ..tables import result_columns

    if args.metrics and args.out == "-":
        raise UsageError(
            "--metrics prints to stdout, which --out - uses for the CSV: use --metrics-json FILE"
        )
    if args.metrics_window is not None and not (args.metrics or args.metrics_json):
        raise UsageError("--metrics-window applies to --metrics and --metrics-json only")
    scenario = scenario_from_args(args)
    current = getattr(scenario, "current", None)
    result = scenario.run()
    metrics = _metrics(args, result)
    if args.out:
        write_csv(args.out, result_columns(result))
    if args.plot:
        from .. import plot

        label = f"{args.controller} controller"
        try:
            fig = plot.overview({label: result}, title=f"{args.path}, {label}", path=scenario.path)
            plot.save(fig, args.plot)
        except OSError as exc:
            raise CommandError(f"cannot write {args.plot}: {os_error(exc)}") from None
    if not args.quiet and args.out != "-":
        m = convergence(result)
        t = result.t
        print(
            f"{args.path} path, {options.describe_controller(args, scenario.controller)}, "
            f"t = {t[0]:g} .. {t[-1]:g} s, {len(t)} samples"
        )
        if current is not None:
            print(options.describe_current(current, scenario.known_current))
        if args.controller in options.LOS_MODES:
            print(_path_following(scenario.path, result))
        print(
            f"final errors: x_e = {_number(m['x_e_final'])} m, "
            f"y_e = {_number(m['y_e_final'])} m, psi_e = {_number(m['psi_e_final'])} rad; "
            f"{_settling(m['t_position_1cm'])}"
        )
        print(
            f"peak |F_u| = {_number(m['F_u_peak'])} N at t = {_number(m['t_F_u_peak'])} s, "
            f"peak |F_r| = {_number(m['F_r_peak'])} N m at t = "
            f"{_number(m['t_F_r_peak'])} s"
        )
        if result.theta_names:
            print_estimates(scenario.controller, result)
    if args.metrics_json:
        write_metrics_json(args.metrics_json, metrics)
    if args.metrics:
        print_metrics(metrics)
    if not args.quiet and args.out != "-":
        for name in (args.out, args.plot, args.metrics_json):
            if name:
                print(f"wrote {name}")
    return 0
