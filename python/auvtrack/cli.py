"""The ``auvtrack`` command line.

    auvtrack paper [--out DIR]          reproduce the paper's section 6 (figures, CSV, report)
    auvtrack simulate [options]         any closed-loop scenario -> summary, CSV, plot
    auvtrack reference [options]        the reference signals of a path -> CSV
    auvtrack fmu list | export NAME [-o DIR] | check FILE

Exit status: 0 on success, 2 for usage errors and values the library rejects
(``ValueError``), 1 for runtime failures (``auvtrack.InfeasibleReferenceError``,
``auvtrack.SolverError``, failed FMU checks, files that cannot be written). Errors are one
line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple

__all__ = ["main", "build_parser"]

PROG = "auvtrack"

#: Vehicle parameter names accepted by --param and the [vehicle]/[plant] TOML tables.
PARAM_NAMES = ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")
#: The rigid-body form of the masses (m11 = m - X_udot, m22 = m - Y_vdot, m33 = Iz - N_rdot).
RIGID_BODY_NAMES = ("m", "Iz", "X_udot", "Y_vdot", "N_rdot")
#: The paper's Table 1 rigid-body values, used for rigid-body names not given.
PAPER_RIGID_BODY = {"m": 185.0, "Iz": 50.0, "X_udot": -30.0, "Y_vdot": -80.0, "N_rdot": -30.0}

#: Path family -> the path options it takes (argparse dest names).
PATH_OPTIONS = {
    "circle": ("radius", "rate", "center", "phase"),
    "figure-eight": ("amplitude", "rate", "center", "phase"),
    "line": ("start", "heading", "speed"),
}
_ALL_PATH_OPTIONS = ("radius", "amplitude", "rate", "phase", "center", "start", "heading", "speed")


class CommandError(Exception):
    """An error reported as one line on stderr with the given exit status."""

    def __init__(self, message: str, status: int = 1):
        super().__init__(message)
        self.status = status


class UsageError(CommandError):
    """Bad command-line usage found after parsing (exit status 2)."""

    def __init__(self, message: str):
        super().__init__(message, 2)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (status 2) instead of usage + error."""

    def error(self, message: str) -> "NoReturn":  # type: ignore[name-defined]  # noqa: F821
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the examples' layout; appends the default to options that have one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (action.default not in (None, False, argparse.SUPPRESS) and action.option_strings
                and "%(default)" not in text and "(default" not in text):
            text += " (default: %(default)s)"
        return text


# --------------------------------------------------------------------------- helpers


def _path_kwargs(args: argparse.Namespace) -> Dict[str, Any]:
    allowed = PATH_OPTIONS[args.path]
    kwargs: Dict[str, Any] = {}
    for name in _ALL_PATH_OPTIONS:
        value = getattr(args, name, None)
        if value is None:
            continue
        if name not in allowed:
            takes = ", ".join("--" + n for n in allowed)
            raise UsageError(f"--{name} does not apply to --path {args.path} (it takes {takes})")
        kwargs[name] = tuple(value) if isinstance(value, list) else value
    return kwargs


def build_path(args: argparse.Namespace) -> Any:
    """The path object for the --path family and its options."""
    import auvtrack as at

    cls = {"circle": at.Circle, "figure-eight": at.FigureEight, "line": at.StraightLine}[args.path]
    return cls(**_path_kwargs(args))


def _load_toml(filename: str) -> Dict[str, Any]:
    try:
        import tomllib  # Python 3.11+
    except ModuleNotFoundError:  # pragma: no cover - depends on the Python version
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise UsageError("--params needs Python 3.11+ (tomllib) or the 'tomli' package "
                             "(pip install tomli)") from None
    try:
        with open(filename, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise UsageError(f"--params: no such file: {filename}") from None
    except OSError as exc:
        raise UsageError(f"--params: cannot read {filename}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"--params {filename}: invalid TOML: {exc}") from None
    unknown = sorted(set(data) - {"vehicle", "plant"})
    if unknown:
        raise UsageError(f"--params {filename}: unknown table(s) {', '.join(unknown)} "
                         "(allowed: [vehicle], [plant])")
    return data


def _check_settings(settings: Dict[str, Any], where: str) -> Dict[str, float]:
    out: Dict[str, float] = {}
    allowed = PARAM_NAMES + RIGID_BODY_NAMES
    for key, value in settings.items():
        if key not in allowed:
            raise UsageError(f"{where}: unknown vehicle parameter {key!r} "
                             f"(allowed: {', '.join(allowed)})")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise UsageError(f"{where}: {key} must be a number (got {value!r})")
        out[key] = float(value)
    return out


def _parse_assignments(items: Optional[Sequence[str]], option: str) -> Dict[str, float]:
    out: Dict[str, Any] = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"{option} expects NAME=VALUE (got {item!r})")
        try:
            out[name] = float(text)
        except ValueError:
            raise UsageError(f"{option} {name}: {text!r} is not a number") from None
    return _check_settings(out, option)


def vehicle_params(settings: Dict[str, float]) -> Any:
    """VehicleParams from the paper's values overridden by ``settings`` (names of either
    form: m11, m22, m33, ... or the rigid-body m, Iz, X_udot, Y_vdot, N_rdot)."""
    import auvtrack as at

    base = at.VehicleParams.paper()
    values = {name: getattr(base, name) for name in PARAM_NAMES}
    rigid = {k: v for k, v in settings.items() if k in RIGID_BODY_NAMES}
    direct = {k: v for k, v in settings.items() if k in PARAM_NAMES}
    if rigid:
        both = sorted(set(direct) & {"m11", "m22", "m33"})
        if both:
            raise UsageError(f"give the masses either as m11, m22, m33 or as m, Iz, X_udot, "
                             f"Y_vdot, N_rdot, not both (got {', '.join(both)} and "
                             f"{', '.join(sorted(rigid))})")
        drags = {k: direct.get(k, values[k]) for k in ("Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")}
        return at.VehicleParams.from_rigid_body(**{**PAPER_RIGID_BODY, **rigid}, **drags)
    values.update(direct)
    return at.VehicleParams(**values)


def _params_from_args(args: argparse.Namespace) -> Tuple[Any, Any]:
    """(controller/reference params, plant params) from --params FILE and --param."""
    vehicle: Dict[str, float] = {}
    plant: Dict[str, float] = {}
    if getattr(args, "params", None):
        data = _load_toml(args.params)
        for table, target in (("vehicle", vehicle), ("plant", plant)):
            section = data.get(table, {})
            if not isinstance(section, dict):
                raise UsageError(f"--params {args.params}: [{table}] must be a table")
            target.update(_check_settings(section, f"--params {args.params} [{table}]"))
    vehicle.update(_parse_assignments(getattr(args, "param", None), "--param"))
    plant.update(_parse_assignments(getattr(args, "plant_param", None), "--plant-param"))
    params = vehicle_params(vehicle)
    if not plant:
        return params, params
    if any(k in RIGID_BODY_NAMES for k in plant):
        return params, vehicle_params({**vehicle, **plant})
    # m11-form changes apply to the resolved vehicle (whatever form it was given in)
    values = {name: getattr(params, name) for name in PARAM_NAMES}
    values.update(plant)
    return params, vehicle_params(values)


def _gain(values: Sequence[float]) -> Any:
    return float(values[0]) if len(values) == 1 else tuple(float(v) for v in values)


def build_controller(args: argparse.Namespace, params: Any) -> Any:
    import auvtrack as at

    limits = {"F_u_max": args.F_u_max, "F_r_max": args.F_r_max}
    axes = 2 if args.controller == "lookahead" else 3
    for option, values in (("--kp", args.kp), ("--kd", args.kd)):
        if len(values) not in (1, axes):
            raise UsageError(f"{option} takes 1 value or {axes} (one per axis) for "
                             f"--controller {args.controller}, got {len(values)}")
    kp, kd = _gain(args.kp), _gain(args.kd)
    if args.controller == "lookahead":
        lookahead = 1.0 if args.lookahead is None else args.lookahead
        return at.InverseDynamicsController(params, kp=kp, kd=kd, lookahead=lookahead, **limits)
    if args.lookahead is not None:
        raise UsageError("--lookahead applies to --controller lookahead only")
    return at.PaperInverseDynamicsController(params, kp=kp, kd=kd, **limits)


def _default_t_end(path: Any) -> float:
    rate = getattr(path, "rate", None)
    return 2.0 * math.pi / abs(rate) if rate else 100.0


def _simulate_kwargs(args: argparse.Namespace, path: Any) -> Dict[str, Any]:
    kwargs: Dict[str, Any] = {
        "t_end": _default_t_end(path) if args.t_end is None else args.t_end,
        "dt": args.dt,
        "rtol": args.rtol,
        "atol": args.atol,
        "method": args.method,
        **_reference_kwargs(args),
    }
    if args.initial_error is not None:
        if len(args.initial_error) not in (3, 6):
            raise UsageError("--initial-error takes 3 values (X_E Y_E PSI_E) or 6 "
                             f"(... U_E V_E R_E), got {len(args.initial_error)}")
        kwargs["initial_error"] = tuple(args.initial_error)
    if args.initial_state is not None:
        kwargs["initial_state"] = tuple(args.initial_state)
    if args.initial_velocity is not None:
        iv = args.initial_velocity
        if len(iv) == 1 and iv[0] in ("rest", "reference"):
            kwargs["initial_velocity"] = iv[0]
        elif len(iv) == 3:
            try:
                kwargs["initial_velocity"] = tuple(float(v) for v in iv)
            except ValueError:
                raise UsageError(f"--initial-velocity: {' '.join(iv)!r} are not 3 numbers") from None
        else:
            raise UsageError("--initial-velocity takes 'rest', 'reference' or three numbers U V R")
    if args.disturbance is not None:
        kwargs["disturbance"] = tuple(args.disturbance)
    return kwargs


def _write_csv(target: str, columns: Dict[str, Any]) -> None:
    from .tables import write_csv

    if target == "-":
        write_csv(sys.stdout, columns)
        return
    directory = os.path.dirname(os.path.abspath(target))
    try:
        os.makedirs(directory, exist_ok=True)
        write_csv(target, columns)
    except OSError as exc:
        raise CommandError(f"cannot write {target}: {exc.strerror or exc}") from None


def _fmt(value: Optional[float], digits: int = 5) -> str:
    from .report import format_number

    return format_number(value, digits)


# --------------------------------------------------------------------------- commands


def cmd_simulate(args: argparse.Namespace) -> int:
    import auvtrack as at

    from .report import convergence
    from .tables import result_columns

    path = build_path(args)
    params, plant_params = _params_from_args(args)
    controller = build_controller(args, params)
    kwargs = _simulate_kwargs(args, path)
    result = at.simulate(plant_params, path, controller, **kwargs)
    if args.out:
        _write_csv(args.out, result_columns(result))
    if args.plot:
        from . import plot

        label = f"{args.controller} controller"
        try:
            plot.save(plot.overview({label: result},
                                    title=f"{args.path}, {label}"), args.plot)
        except OSError as exc:
            raise CommandError(f"cannot write {args.plot}: {exc.strerror or exc}") from None
    if not args.quiet and args.out != "-":
        m = convergence(result)
        t = result.t
        print(f"{args.path} path, {args.controller} controller, t = {t[0]:g} .. {t[-1]:g} s, "
              f"{len(t)} samples")
        print(f"final errors: x_e = {_fmt(m['x_e_final'])} m, y_e = {_fmt(m['y_e_final'])} m, "
              f"psi_e = {_fmt(m['psi_e_final'])} rad; |e_p| < 1 cm from t = "
              f"{_fmt(m['t_position_1cm'])} s")
        print(f"peak |F_u| = {_fmt(m['F_u_peak'])} N at t = {_fmt(m['t_F_u_peak'])} s, "
              f"peak |F_r| = {_fmt(m['F_r_peak'])} N m at t = {_fmt(m['t_F_r_peak'])} s")
        for name in (args.out, args.plot):
            if name:
                print(f"wrote {name}")
    return 0


def cmd_reference(args: argparse.Namespace) -> int:
    import auvtrack as at

    from .tables import reference_columns

    path = build_path(args)
    params, _ = _params_from_args(args)
    generator = at.ReferenceGenerator(params, path, rtol=args.rtol, atol=args.atol,
                                      **_reference_kwargs(args))
    t_end = _default_t_end(path) if args.t_end is None else args.t_end
    sample = generator.sample(t_end, args.dt)
    _write_csv(args.out or "-", reference_columns(sample))
    if args.out:
        print(f"wrote {args.out} ({len(sample.t)} samples)")
    return 0


PAPER_LABELS = {"lookahead": "look-ahead", "paper": "paper-literal"}


#: Output step of the runs the figures are drawn from [s]: the paper scenario's
#: dt = 0.1 s shows the first second's force transient as a few straight segments.
FIGURE_DT = 0.01


def paper_runs(dt: Optional[float] = None) -> Tuple[Any, Dict[str, Any]]:
    """(scenario, {"lookahead": result, "paper": result}): the paper scenario (SPEC
    section 7) with the look-ahead controller (``Scenario.paper()``) and with the
    paper-literal controller (same plant, path, gains, initial condition and horizon),
    output every ``dt`` seconds (default: the scenario's 0.1 s)."""
    import auvtrack as at

    scenario = at.Scenario.paper()
    params = scenario.controller.params
    paper_controller = at.PaperInverseDynamicsController(params, kp=25.0, kd=5.0)
    runs = {"lookahead": scenario.run(dt=dt),
            "paper": scenario.with_controller(paper_controller).run(dt=dt)}
    return scenario, runs


def cmd_paper(args: argparse.Namespace) -> int:
    from . import plot
    from .report import paper_numbers, summary_table, write_report
    from .tables import prefixed, result_columns

    out = args.out
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        raise CommandError(f"cannot create {out}: {exc.strerror or exc}") from None
    scenario, runs = paper_runs()
    labelled = {PAPER_LABELS[k]: v for k, v in runs.items()}
    # The figures: the same runs sampled every FIGURE_DT (CVODE's dense output of the same
    # solution, to the solver tolerance), so the transients are drawn smoothly.
    _, fine = paper_runs(dt=FIGURE_DT)
    try:
        figures = plot.paper_figures({PAPER_LABELS[k]: v for k, v in fine.items()}, out)
        columns: Dict[str, Any] = {}
        for key, result in runs.items():
            columns.update(prefixed(key, result_columns(result)))
        _write_csv(os.path.join(out, "paper.csv"), columns)
        t = runs["lookahead"].t
        scenario_text = (
            f"Paper circle (eq. 23: radius 10 m, rate 0.01 rad/s, clockwise), Table 1 vehicle, "
            f"K_P = 25, K_D = 5; the vehicle starts at rest with x_e = 0.5 m, y_e = 1 m, "
            f"psi_e = 1 rad; t = {t[0]:g} .. {t[-1]:.4f} s (one full circle), "
            f"dt = {t[1] - t[0]:g} s (the figures are drawn from the same runs output every "
            f"{FIGURE_DT:g} s).\n\n"
            f"Runs: **look-ahead** = `InverseDynamicsController` (L = 1 m, the library "
            f"default, `Scenario.paper()`; CSV prefix `lookahead.`) and **paper-literal** = "
            f"`PaperInverseDynamicsController`, the law of eq. 28 as printed (CSV prefix "
            f"`paper.`).\n\n`Scenario.paper()` = `{scenario!r}`")
        numbers = paper_numbers(results=labelled)
        write_report(os.path.join(out, "report.md"), labelled, figures, numbers,
                     scenario_text, csv_name="paper.csv", csv_columns=list(columns))
    except OSError as exc:
        raise CommandError(f"cannot write into {out}: {exc.strerror or exc}") from None
    print(f"auvtrack paper: paper scenario, one full circle (0 .. {t[-1]:.1f} s), "
          f"two controllers")
    print(summary_table(labelled))
    print(f"wrote {len(figures)} figures, paper.csv and report.md to {out}")
    return 0


def _fmu_module():
    try:
        from . import fmu
    except ImportError as exc:
        raise CommandError(f"the FMU support is not available: {exc}") from None
    return fmu


def cmd_fmu_list(args: argparse.Namespace) -> int:
    fmu = _fmu_module()
    for name in fmu.NAMES:
        try:
            location = os.fspath(fmu.path(name))
        except OSError as exc:
            location = f"(not installed: {exc})"
        print(f"{name:16s} {location}")
    return 0


def cmd_fmu_export(args: argparse.Namespace) -> int:
    fmu = _fmu_module()
    try:
        written = fmu.export(args.name, args.output)
    except OSError as exc:
        raise CommandError(f"cannot export {args.name} to {args.output}: "
                           f"{exc.strerror or exc}") from None
    print(f"wrote {os.fspath(written)}")
    return 0


def check_fmu(filename: str, stop_time: float = 10.0,
              start_values: Optional[Dict[str, float]] = None) -> List[Tuple[str, bool, str]]:
    """Checks of one FMU file: fmpy validation, then a short simulation through every
    interface it declares (co-simulation, model exchange) from ``start_values`` (variable
    name -> value), with finite outputs up to ``stop_time`` [s]. Returns
    ``(check, passed, detail)`` per check."""
    import numpy as np

    try:
        import fmpy
        from fmpy.validation import validate_fmu
    except ImportError as exc:
        raise CommandError(f"'auvtrack fmu check' needs fmpy: {exc}") from None
    checks: List[Tuple[str, bool, str]] = []
    try:
        problems = validate_fmu(filename)
    except Exception as exc:  # fmpy raises many types for broken archives
        problems = [f"{type(exc).__name__}: {exc}"]
    checks.append(("validate", not problems,
                   "fmpy.validation.validate_fmu: no problems" if not problems
                   else "; ".join(str(p) for p in problems)))
    if problems:
        return checks
    md = fmpy.read_model_description(filename)
    interfaces = [kind for kind, present in (("CoSimulation", md.coSimulation),
                                             ("ModelExchange", md.modelExchange)) if present]
    step = 0.1
    if md.defaultExperiment is not None and md.defaultExperiment.stepSize:
        step = float(md.defaultExperiment.stepSize)
    for fmi_type in interfaces:
        name = f"simulate {fmi_type}"
        messages: List[str] = []

        def logger(env: Any, instance: Any, status: int, category: Any, message: Any) -> None:
            text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
            if status >= 1:  # warning, discard, error, fatal: shown with the result
                messages.append(text)

        try:
            result = fmpy.simulate_fmu(filename, fmi_type=fmi_type, start_time=0.0,
                                       stop_time=stop_time, output_interval=step,
                                       start_values=dict(start_values or {}), logger=logger)
        except Exception as exc:  # the FMU reported an error or crashed the importer
            log = f" (FMU log: {'; '.join(messages)})" if messages else ""
            checks.append((name, False, f"0 .. {stop_time:g} s failed: {exc}{log}"))
            continue
        outputs = [n for n in result.dtype.names if n != "time"]
        values = np.array([result[n] for n in outputs], dtype=float)
        t_last = float(result["time"][-1]) if len(result) else float("nan")
        finite = bool(np.all(np.isfinite(values)))
        reached = abs(t_last - stop_time) <= 1e-9 * max(1.0, stop_time)
        detail = (f"0 .. {t_last:g} s, {len(result)} output rows, {len(outputs)} outputs"
                  f"{', all finite' if finite else ', NON-FINITE outputs'}"
                  f"{'' if reached else f', stopped before {stop_time:g} s'}")
        checks.append((name, finite and reached and len(result) > 1, detail))
    return checks


def cmd_fmu_check(args: argparse.Namespace) -> int:
    filename = args.file
    if not os.path.isfile(filename):
        fmu = _fmu_module()
        if filename not in fmu.NAMES:
            raise UsageError(f"no such FMU file: {args.file} (nor the name of a shipped FMU: "
                             f"{', '.join(fmu.NAMES)})")
        try:
            filename = os.fspath(fmu.path(filename))
        except OSError as exc:
            raise CommandError(str(exc)) from None
    start_values: Dict[str, float] = {}
    for item in args.set or ():
        name, sep, text = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            start_values[name.strip()] = float(text)
        except ValueError:
            raise UsageError(f"--set expects NAME=NUMBER (got {item!r})") from None
    checks = check_fmu(filename, stop_time=args.stop_time, start_values=start_values)
    for name, passed, detail in checks:
        print(f"{'PASS' if passed else 'FAIL'} {name}: {detail}")
    ok = all(passed for _, passed, _ in checks)
    print(f"{os.path.basename(filename)}: {'all checks passed' if ok else 'FAILED'}")
    return 0 if ok else 1


# --------------------------------------------------------------------------- parser

_MAIN_EXAMPLES = """\
examples:
  auvtrack paper --out results/paper
  auvtrack simulate --path figure-eight --initial-error 0.5 1 1 --out run.csv --plot run.png
  auvtrack reference --path circle --radius 20 --t-end 60 --dt 1 --out ref.csv
  auvtrack fmu list

exit status: 0 success; 2 usage error or a value the library rejects (ValueError);
1 runtime failure (InfeasibleReferenceError, SolverError, failed FMU check, unwritable
file). Errors are one line on stderr. Guide: docs/cli.md.
"""

_PAPER_EXAMPLES = """\
Runs the paper's section 6 scenario (SPEC.md section 7) with both controllers over one
full circle (0 .. 628.3 s) and writes into DIR: fig03_F_u.png ... fig11_errors.png and
track.png, paper.csv (every signal of both runs, columns 'lookahead.<name>' and
'paper.<name>') and report.md (the paper's numbers against auvtrack's, convergence
figures, the figures embedded). Prints a summary table.

examples:
  auvtrack paper
  auvtrack paper --out /tmp/paper
"""

_SIMULATE_EXAMPLES = """\
Simulates the closed loop (plant + reference + controller). Defaults: the paper's
circle and vehicle, look-ahead controller with K_P = 25, K_D = 5, L = 1 m, vehicle
exactly on the reference, one period of the path (100 s for a line), dt = 0.1 s.
Vehicle parameters: --params FILE.toml ([vehicle] table: controller and plant;
optional [plant] table: plant only), then --param (both) and --plant-param (plant only)
override; names m11 m22 m33 Xu Xuu Yv Yvv Nr Nrr, or the rigid-body m Iz X_udot Y_vdot
N_rdot. CSV columns are the Python attribute names (t, x, ..., F_u, F_r, x_e, ...);
reference signals carry the suffix _R (x_R, psi_R, u_R, F_u_R, ...).

examples:
  auvtrack simulate --initial-error 0.5 1 1
  auvtrack simulate --path figure-eight --amplitude 20 --rate 0.01 --phase 0.3 \\
      --F-u-max 500 --F-r-max 100 --param m22=300 --out fig8.csv --plot fig8.png
  auvtrack simulate --path line --heading 0.5 --speed 0.3 --controller paper \\
      --initial-error 0 1 0 --t-end 60
  auvtrack simulate --params auv.toml --plant-param m22=290 --disturbance 0 2 0
"""

_REFERENCE_EXAMPLES = """\
Samples the reference generator (the controller's model of the vehicle: --param /
--params as for 'simulate') on t0, t0 + dt, ..., t_end and writes CSV (stdout unless
--out): t and every reference signal with the suffix _R.

examples:
  auvtrack reference --t-end 10 --dt 1
  auvtrack reference --path figure-eight --phase 0.3 --out ref.csv
  auvtrack reference --u-R0 1e-3 --formulation paper --t-end 30 --dt 0.5
"""

_FMU_EXAMPLES = """\
examples:
  auvtrack fmu list
  auvtrack fmu export AUVClosedLoop -o fmus
  auvtrack fmu check fmus/AUVClosedLoop.fmu
"""


def _add_path_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("path (SPEC section 3; theta = rate t + phase)")
    g.add_argument("--path", choices=tuple(PATH_OPTIONS), default="circle",
                   help="path family")
    g.add_argument("--radius", type=float, metavar="M", help="circle radius [m] (default 10)")
    g.add_argument("--amplitude", type=float, metavar="M",
                   help="figure-eight amplitude [m] (default 20)")
    g.add_argument("--rate", type=float, metavar="RAD_S",
                   help="circle/figure-eight rate [rad/s] (default 0.01; negative reverses)")
    g.add_argument("--phase", type=float, metavar="RAD",
                   help="circle/figure-eight phase [rad] (default 0)")
    g.add_argument("--center", type=float, nargs=2, metavar=("X", "Y"),
                   help="circle/figure-eight center [m] (default 0 0)")
    g.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"),
                   help="line start point [m] (default 0 0)")
    g.add_argument("--heading", type=float, metavar="RAD", help="line heading [rad] (default 0)")
    g.add_argument("--speed", type=float, metavar="M_S", help="line speed [m/s] (default 0.2)")


def _add_reference_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("reference (SPEC section 4)")
    g.add_argument("--formulation", choices=("sideslip", "paper"), default="sideslip",
                   help="reference formulation")
    g.add_argument("--gamma0", type=float, metavar="RAD",
                   help="initial side-slip angle (default: quasi-steady root)")
    g.add_argument("--u-R0", dest="u_R0", type=float, metavar="M_S",
                   help="initial reference surge velocity (e.g. the paper's 1e-3)")


def _reference_kwargs(args: argparse.Namespace) -> Dict[str, Any]:
    kwargs: Dict[str, Any] = {"formulation": args.formulation}
    if args.gamma0 is not None:
        kwargs["gamma0"] = args.gamma0
    if args.u_R0 is not None:
        kwargs["u_R0"] = args.u_R0
    return kwargs


def _add_vehicle_options(p: argparse.ArgumentParser, plant: bool) -> None:
    g = p.add_argument_group("vehicle (SPEC section 2; default: the paper's Table 1)")
    g.add_argument("--params", metavar="FILE.toml",
                   help="TOML file with a [vehicle] table" + (" and an optional [plant] table"
                                                              if plant else ""))
    g.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="set one vehicle parameter, e.g. m11=215 (repeatable)")
    if plant:
        g.add_argument("--plant-param", action="append", metavar="NAME=VALUE",
                       help="set one parameter of the plant only (model mismatch; repeatable)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``auvtrack`` command."""
    from . import __version__

    parser = _Parser(prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
                     description="Trajectory tracking of an underactuated planar AUV: "
                                 "reproduce the paper, simulate, sample references, FMUs.",
                     epilog=_MAIN_EXAMPLES)
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("paper", help="reproduce the paper's section 6 (figures, CSV, report)",
                       description=_PAPER_EXAMPLES, formatter_class=_Formatter)
    p.add_argument("--out", default=os.path.join("results", "paper"), metavar="DIR",
                   help="output directory")
    p.set_defaults(func=cmd_paper)

    p = sub.add_parser("simulate", help="simulate any closed-loop scenario",
                       description=_SIMULATE_EXAMPLES, formatter_class=_Formatter)
    _add_path_options(p)
    g = p.add_argument_group("controller (SPEC section 6)")
    g.add_argument("--controller", choices=("lookahead", "paper"), default="lookahead",
                   help="InverseDynamicsController (look-ahead) or "
                        "PaperInverseDynamicsController (paper-literal)")
    g.add_argument("--kp", type=float, nargs="+", default=[25.0], metavar="KP",
                   help="K_P [1/s^2]: one value or the diagonal (x y for lookahead, "
                        "x y psi for paper) (default 25)")
    g.add_argument("--kd", type=float, nargs="+", default=[5.0], metavar="KD",
                   help="K_D [1/s]: one value or the diagonal (default 5)")
    g.add_argument("--lookahead", type=float, metavar="L",
                   help="look-ahead distance L [m] (lookahead controller; default 1)")
    g.add_argument("--F-u-max", dest="F_u_max", type=float, metavar="N",
                   help="surge force limit |F_u| <= N [N] (default unlimited)")
    g.add_argument("--F-r-max", dest="F_r_max", type=float, metavar="NM",
                   help="yaw torque limit |F_r| <= NM [N m] (default unlimited)")
    _add_vehicle_options(p, plant=True)
    g = p.add_argument_group("run (SPEC section 7)")
    g.add_argument("--t-end", type=float, metavar="S",
                   help="end time [s] (default one period of the path; 100 s for a line)")
    g.add_argument("--dt", type=float, default=0.1, metavar="S", help="output interval [s]")
    g.add_argument("--initial-error", type=float, nargs="+", metavar="E",
                   help="X_E Y_E PSI_E [m m rad] (velocities from --initial-velocity), "
                        "or all six errors X_E Y_E PSI_E U_E V_E R_E; default: on the reference")
    g.add_argument("--initial-velocity", nargs="+", metavar="V",
                   help="with a 3-value --initial-error: rest (default), reference, or U V R")
    g.add_argument("--initial-state", type=float, nargs=6,
                   metavar=("X", "Y", "PSI", "U", "V", "R"),
                   help="absolute initial state instead of --initial-error")
    g.add_argument("--disturbance", type=float, nargs=3, metavar=("X", "Y", "N"),
                   help="constant body-frame disturbance X_ext [N], Y_ext [N], N_ext [N m]")
    g.add_argument("--method", choices=("adams", "bdf"), default="adams", help="CVODE method")
    g.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance")
    g.add_argument("--atol", type=float, default=1e-10, help="absolute tolerance")
    _add_reference_options(p)
    g = p.add_argument_group("output")
    g.add_argument("--out", metavar="FILE.csv", help="write every signal as CSV ('-': stdout)")
    g.add_argument("--plot", metavar="FILE.png", help="write an overview figure")
    g.add_argument("-q", "--quiet", action="store_true", help="no summary on stdout")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("reference", help="sample the reference signals of a path (CSV)",
                       description=_REFERENCE_EXAMPLES, formatter_class=_Formatter)
    _add_path_options(p)
    _add_vehicle_options(p, plant=False)
    _add_reference_options(p)
    g = p.add_argument_group("sampling")
    g.add_argument("--t-end", type=float, metavar="S",
                   help="end time [s] (default one period of the path; 100 s for a line)")
    g.add_argument("--dt", type=float, default=0.1, metavar="S", help="output interval [s]")
    g.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance")
    g.add_argument("--atol", type=float, default=1e-10, help="absolute tolerance")
    g.add_argument("--out", metavar="FILE.csv", help="output file (default stdout)")
    p.set_defaults(func=cmd_reference)

    p = sub.add_parser("fmu", help="list, export and check the FMI 2.0 FMUs",
                       description=_FMU_EXAMPLES, formatter_class=_Formatter)
    fsub = p.add_subparsers(dest="fmu_command", metavar="ACTION", parser_class=_Parser)
    q = fsub.add_parser("list", help="list the FMUs shipped with auvtrack",
                        description="examples:\n  auvtrack fmu list", formatter_class=_Formatter)
    q.set_defaults(func=cmd_fmu_list)
    q = fsub.add_parser("export", help="copy an FMU into a directory",
                        description="examples:\n  auvtrack fmu export AUVClosedLoop -o fmus\n"
                                    "  auvtrack fmu export AUVPlant",
                        formatter_class=_Formatter)
    q.add_argument("name", metavar="NAME", help="FMU name (see 'auvtrack fmu list')")
    q.add_argument("-o", "--output", default=".", metavar="DIR", help="target directory")
    q.set_defaults(func=cmd_fmu_export)
    q = fsub.add_parser("check", help="validate an FMU with fmpy and co-simulate it briefly",
                        description="Prints one PASS/FAIL line per check; exit status 1 if "
                                    "any check fails.\n\nexamples:\n"
                                    "  auvtrack fmu check fmus/AUVClosedLoop.fmu\n"
                                    "  auvtrack fmu check AUVTracker   (a shipped FMU by name)\n"
                                    "  auvtrack fmu check AUVClosedLoop --set m22=290 --stop-time 60",
                        formatter_class=_Formatter)
    q.add_argument("file", metavar="FILE", help=".fmu file, or the name of a shipped FMU")
    q.add_argument("--stop-time", type=float, default=10.0, metavar="S",
                   help="length of the test simulation [s]")
    q.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="start value of an FMU variable for the test simulation, e.g. "
                        "m22=290 (repeatable)")
    q.set_defaults(func=cmd_fmu_check)
    p.set_defaults(func=lambda args: _missing(p, "ACTION (list, export or check)"))
    parser.set_defaults(func=lambda args: _missing(parser, "COMMAND"))
    return parser


def _missing(parser: argparse.ArgumentParser, what: str) -> int:
    raise UsageError(f"missing {what} (see '{parser.prog} --help')")


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``auvtrack`` command with ``argv`` (default ``sys.argv[1:]``); returns the
    exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    prog = " ".join([PROG] + [c for c in (getattr(args, "command", None),
                                          getattr(args, "fmu_command", None)) if c])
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
