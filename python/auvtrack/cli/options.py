"""The option groups the ``auvtrack`` commands share (path, vehicle, controller,
reference, time grid and tolerances) and what they build: the path, the vehicle
parameters, the controller and the reference settings.

Defaults come from the library: the paper scenario (:meth:`auvtrack.Scenario.paper`:
vehicle, gains, look-ahead distance, output step, tolerances) and the path classes'
own defaults.
"""

from __future__ import annotations

import argparse
import functools
import math
from typing import Any, Dict, Optional, Sequence, Tuple

from .. import _core
from ..scenario import Scenario
from .common import UsageError
from .values import (
    FINITE,
    NON_NEGATIVE,
    POSITIVE,
    SEED,
    BadValue,
    assignments,
    file_name,
    shown,
)

#: Vehicle parameter names accepted by --param and the [vehicle]/[plant] TOML tables.
PARAM_NAMES = ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")
#: The rigid-body form of the masses (m11 = m - X_udot, m22 = m - Y_vdot, m33 = Iz - N_rdot).
RIGID_BODY_NAMES = ("m", "Iz", "X_udot", "Y_vdot", "N_rdot")
DRAG_NAMES = ("Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")

#: Path family -> its class and the path options it takes (argparse dest names).
PATHS = {
    "circle": (_core.Circle, ("radius", "rate", "center", "phase")),
    "figure-eight": (_core.FigureEight, ("amplitude", "rate", "center", "phase")),
    "line": (_core.StraightLine, ("start", "heading", "speed")),
    "waypoints": (_core.WaypointPath, ("waypoints", "waypoint_speed", "closed")),
}
_ALL_PATH_OPTIONS = (
    "radius",
    "amplitude",
    "rate",
    "phase",
    "center",
    "start",
    "heading",
    "speed",
    "waypoints",
    "waypoint_speed",
    "closed",
)
#: --waypoint-speed's default [m/s]: the line's default speed.
WAYPOINT_SPEED = _core.StraightLine().speed


@functools.lru_cache(maxsize=1)
def paper() -> Scenario:
    """The paper scenario, the source of the commands' defaults."""
    return Scenario.paper()


def _g(values: Any) -> str:
    """``10``, ``0.01`` or ``0 0``: a default as the help texts show it."""
    if isinstance(values, (tuple, list)):
        return " ".join(f"{v:g}" for v in values)
    return f"{values:g}"


# --------------------------------------------------------------------------- path


def add_path_options(p: argparse.ArgumentParser) -> None:
    """--path and the options of each path family."""
    circle, eight, line = _core.Circle(), _core.FigureEight(), _core.StraightLine()
    g = p.add_argument_group("path (docs/theory.md#paths; theta = rate t + phase)")
    g.add_argument("--path", choices=tuple(PATHS), default="circle", help="path family")
    g.add_argument(
        "--radius",
        type=POSITIVE,
        metavar="M",
        help=f"circle radius [m] (default {_g(circle.radius)})",
    )
    g.add_argument(
        "--amplitude",
        type=POSITIVE,
        metavar="M",
        help=f"figure-eight amplitude [m] (default {_g(eight.amplitude)})",
    )
    g.add_argument(
        "--rate",
        type=FINITE,
        metavar="RAD_S",
        help=f"circle/figure-eight rate [rad/s] (default {_g(circle.rate)}; negative reverses)",
    )
    g.add_argument(
        "--phase",
        type=FINITE,
        metavar="RAD",
        help=f"circle/figure-eight phase [rad] (default {_g(circle.phase)})",
    )
    g.add_argument(
        "--center",
        type=FINITE,
        nargs=2,
        metavar=("X", "Y"),
        help=f"circle/figure-eight center [m] (default {_g(circle.center)})",
    )
    g.add_argument(
        "--start",
        type=FINITE,
        nargs=2,
        metavar=("X", "Y"),
        help=f"line start point [m] (default {_g(line.start)})",
    )
    g.add_argument(
        "--heading",
        type=FINITE,
        metavar="RAD",
        help=f"line heading [rad] (default {_g(line.heading)})",
    )
    g.add_argument(
        "--speed", type=POSITIVE, metavar="M_S", help=f"line speed [m/s] (default {_g(line.speed)})"
    )
    g.add_argument(
        "--waypoints",
        type=file_name,
        metavar="FILE",
        help="waypoints path: a CSV file with x and y columns [m] (header line required) "
        "or a TOML file (.toml) with waypoints = [[x, y], ...]",
    )
    g.add_argument(
        "--waypoint-speed",
        type=POSITIVE,
        metavar="M_S",
        help=f"waypoints path speed [m/s] (default {_g(WAYPOINT_SPEED)})",
    )
    g.add_argument(
        "--closed",
        action="store_true",
        default=None,
        help="waypoints path: a closed loop through the waypoints back to the first",
    )


def build_path(args: argparse.Namespace) -> Any:
    """The path object for the --path family and its options."""
    cls, allowed = PATHS[args.path]
    kwargs: Dict[str, Any] = {}
    for name in _ALL_PATH_OPTIONS:
        value = getattr(args, name, None)
        if value is None:
            continue
        if name not in allowed:
            takes = ", ".join("--" + n for n in allowed)
            flag = "--" + name.replace("_", "-")
            raise UsageError(f"{flag} does not apply to --path {args.path} (it takes {takes})")
        kwargs[name] = tuple(value) if isinstance(value, list) else value
    if args.path == "waypoints":
        return _waypoint_path(kwargs)
    return cls(**kwargs)


def _waypoint_path(kwargs: Dict[str, Any]) -> Any:
    """The WaypointPath of --waypoints FILE, --waypoint-speed and --closed."""
    from .waypoints import read_waypoints

    filename = kwargs.get("waypoints")
    if filename is None:
        raise UsageError("--path waypoints needs --waypoints FILE")
    points = read_waypoints(filename)
    try:
        return _core.WaypointPath(
            points,
            kwargs.get("waypoint_speed", WAYPOINT_SPEED),
            closed=bool(kwargs.get("closed", False)),
        )
    except ValueError as exc:
        raise UsageError(f"--waypoints {filename}: {exc}") from None


def default_t_end(path: Any) -> float:
    """One period of a periodic path [s]; a waypoint path's duration (closed: one loop);
    100 s for a line."""
    duration = getattr(path, "duration", None)
    if duration is not None:
        return float(duration)
    rate = getattr(path, "rate", None)
    return 2.0 * math.pi / abs(rate) if rate else 100.0


# --------------------------------------------------------------------------- vehicle


def add_vehicle_options(p: argparse.ArgumentParser, plant: bool) -> None:
    """--params, --param and (``plant``) --plant-param."""
    g = p.add_argument_group("vehicle (docs/theory.md#vehicle-model; default: the paper's Table 1)")
    g.add_argument(
        "--params",
        type=file_name,
        metavar="FILE.toml",
        help="TOML file with a [vehicle] table"
        + (" and an optional [plant] table" if plant else ""),
    )
    g.add_argument(
        "--param",
        action="append",
        metavar="NAME=VALUE",
        help="set one vehicle parameter, e.g. m11=215 (repeatable)",
    )
    if plant:
        g.add_argument(
            "--plant-param",
            action="append",
            metavar="NAME=VALUE",
            help="set one parameter of the plant only (model mismatch; repeatable)",
        )


#: The largest --params file read [bytes] (a vehicle description is a few hundred).
PARAMS_FILE_LIMIT = 1 << 20


def _toml_module() -> Any:
    try:
        import tomllib  # Python 3.11+
    except ModuleNotFoundError:  # pragma: no cover - depends on the Python version
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise UsageError(
                "--params needs Python 3.11+ (tomllib) or the 'tomli' package (pip install tomli)"
            ) from None
    return tomllib


def read_text_file(filename: str, option: str, kind: str, purpose: str) -> str:
    """The UTF-8 text of the file ``filename`` given to ``option``; :class:`UsageError`
    naming the option and the file when it is missing, a directory (not ``kind``),
    unreadable, larger than :data:`PARAMS_FILE_LIMIT` (not ``purpose``) or not UTF-8."""
    where = f"{option} {filename}"
    try:
        with open(filename, "rb") as fh:
            raw = fh.read(PARAMS_FILE_LIMIT + 1)
    except FileNotFoundError:
        raise UsageError(f"{option}: no such file: {filename}") from None
    except IsADirectoryError:
        raise UsageError(f"{where}: is a directory, not {kind}") from None
    except OSError as exc:
        raise UsageError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > PARAMS_FILE_LIMIT:
        raise UsageError(f"{where}: larger than {PARAMS_FILE_LIMIT} bytes, not {purpose}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UsageError(
            f"{where}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})"
        ) from None


def read_toml(text: str, where: str) -> Dict[str, Any]:
    """The TOML document ``text``; :class:`UsageError` naming ``where`` if it is invalid."""
    tomllib = _toml_module()
    try:
        return tomllib.loads(text)
    except (ValueError, RecursionError) as exc:  # TOMLDecodeError; an int beyond 4300 digits
        raise UsageError(f"{where}: invalid TOML: {exc}") from None


def _check_settings(settings: Dict[str, Any], where: str) -> Dict[str, float]:
    """Vehicle parameter name -> finite float; UsageError naming ``where`` and the key."""
    out: Dict[str, float] = {}
    allowed = PARAM_NAMES + RIGID_BODY_NAMES
    for key, value in settings.items():
        if key not in allowed:
            raise UsageError(
                f"{where}: unknown vehicle parameter {shown(key)} (allowed: {', '.join(allowed)})"
            )
        try:
            out[key] = FINITE.check(value)
        except BadValue as exc:
            raise UsageError(f"{where} {key}: {exc}") from None
    return out


def read_params_file(filename: str) -> Dict[str, Dict[str, float]]:
    """The ``[vehicle]`` and ``[plant]`` tables of the --params TOML file ``filename``
    (each parameter name -> a finite float; a missing table is empty). Every problem is a
    :class:`UsageError` naming the file (and the table and key): a file that is missing,
    a directory, unreadable, larger than :data:`PARAMS_FILE_LIMIT`, not UTF-8 or not
    TOML; an unknown table or key; a value that is not a finite number (a string, a bool,
    an array, a table, nan, inf, an integer beyond the double range)."""
    where = f"--params {filename}"
    data = read_toml(read_text_file(filename, "--params", "a TOML file", "a vehicle file"), where)
    unknown = sorted(set(data) - {"vehicle", "plant"})
    if unknown:
        raise UsageError(
            f"{where}: unknown table(s) {', '.join(shown(k) for k in unknown)} "
            "(allowed: [vehicle], [plant])"
        )
    tables: Dict[str, Dict[str, float]] = {}
    for table in ("vehicle", "plant"):
        section = data.get(table, {})
        if not isinstance(section, dict):
            raise UsageError(f"{where}: [{table}] must be a table (got {shown(section)})")
        tables[table] = _check_settings(section, f"{where} [{table}]")
    return tables


def _paper_rigid_body() -> Dict[str, float]:
    """The paper's rigid-body masses; ``VehicleParams.from_rigid_body``'s own defaults
    (the paper's Table 1) when the core does not list them separately."""
    if hasattr(_core, "paper_scenario"):
        return {k: float(v) for k, v in dict(_core.paper_scenario().rigid_body).items()}
    return {}


def vehicle_params(settings: Dict[str, float]) -> Any:
    """VehicleParams from the paper's values overridden by ``settings`` (names of either
    form: m11, m22, m33, ... or the rigid-body m, Iz, X_udot, Y_vdot, N_rdot)."""
    base = paper().plant_params
    values = {name: getattr(base, name) for name in PARAM_NAMES}
    rigid = {k: v for k, v in settings.items() if k in RIGID_BODY_NAMES}
    direct = {k: v for k, v in settings.items() if k in PARAM_NAMES}
    if rigid:
        both = sorted(set(direct) & {"m11", "m22", "m33"})
        if both:
            raise UsageError(
                f"give the masses either as m11, m22, m33 or as m, Iz, X_udot, "
                f"Y_vdot, N_rdot, not both (got {', '.join(both)} and "
                f"{', '.join(sorted(rigid))})"
            )
        drags = {k: direct.get(k, values[k]) for k in DRAG_NAMES}
        return _core.VehicleParams.from_rigid_body(**{**_paper_rigid_body(), **rigid}, **drags)
    values.update(direct)
    return _core.VehicleParams(**values)


def params_from_args(args: argparse.Namespace) -> Tuple[Any, Any]:
    """(controller/reference params, plant params) from --params FILE and --param
    (and --plant-param where the command has it)."""
    vehicle: Dict[str, float] = {}
    plant: Dict[str, float] = {}
    if getattr(args, "params", None):
        tables = read_params_file(args.params)
        vehicle.update(tables["vehicle"])
        plant.update(tables["plant"])
    for option, dest, target in (
        ("--param", "param", vehicle),
        ("--plant-param", "plant_param", plant),
    ):
        target.update(_check_settings(assignments(getattr(args, dest, None), option), option))
    params = vehicle_params(vehicle)
    if not plant:
        return params, params
    if any(k in RIGID_BODY_NAMES for k in plant):
        return params, vehicle_params({**vehicle, **plant})
    # m11-form changes apply to the resolved vehicle (whatever form it was given in)
    values = {name: getattr(params, name) for name in PARAM_NAMES}
    values.update(plant)
    return params, vehicle_params(values)


# --------------------------------------------------------------------------- controller

#: --controller values of the inverse-dynamics (trajectory-tracking) controllers.
INVERSE_DYNAMICS = ("lookahead", "paper", "adaptive")
#: The --controller value of the AdaptiveInverseDynamicsController.
ADAPTIVE = "adaptive"
#: --controller values of the LOSController (path following), its modes.
LOS_MODES = ("los", "ilos", "alos")
#: The LOS gains --los-gain sets, with their units (docs/guidance.md#line-of-sight-guidance).
LOS_GAIN_UNITS = {
    "omega_f": "rad/s",
    "kp_psi": "1/s^2",
    "kd_psi": "1/s",
    "ki_psi": "1/s^3",
    "k_u": "1/s",
    "ki_u": "1/s^2",
    "sigma": "m/s",
    "gamma_a": "rad/(m s)",
    "k_tau": "1/s",
}
#: The LOS gains that act in one mode only; the others act in every mode.
LOS_GAIN_MODES = {"sigma": "ilos", "gamma_a": "alos"}
#: Options of the inverse-dynamics controllers only, and of the LOS controllers only.
_INVERSE_DYNAMICS_ONLY = (("--kp", "kp"), ("--kd", "kd"), ("--lookahead", "lookahead"))
_LOS_ONLY = (
    ("--lookahead-distance", "lookahead_distance"),
    ("--U-d", "U_d"),
    ("--los-gain", "los_gain"),
)
_ADAPTIVE_ONLY = (
    ("--adaptation-gain", "adaptation_gain"),
    ("--adaptation-scale", "adaptation_scale"),
    ("--adaptation-bounds", "adaptation_bounds"),
)


@functools.lru_cache(maxsize=1)
def theta_names() -> Tuple[str, ...]:
    """The names of the adaptive controller's estimates theta, in order."""
    return tuple(
        _core.AdaptiveInverseDynamicsController(paper().plant_params, 1.0, 1.0).theta_names
    )


@functools.lru_cache(maxsize=1)
def los_defaults() -> Any:
    """An LOSController with the library's defaults (look-ahead distance, gains)."""
    return _core.LOSController(paper().plant_params, _core.StraightLine())


def add_controller_options(p: argparse.ArgumentParser) -> None:
    """--controller, its gains, look-ahead distances and force limits."""
    ctrl = paper().controller
    g = p.add_argument_group("controller (docs/theory.md#controllers)")
    g.add_argument(
        "--controller",
        choices=INVERSE_DYNAMICS + LOS_MODES,
        default="lookahead",
        help="trajectory tracking: InverseDynamicsController (lookahead), "
        "PaperInverseDynamicsController (paper-literal) or AdaptiveInverseDynamicsController "
        "(adaptive); path following: LOSController in mode los, ilos (integral) or alos "
        "(adaptive crab angle)",
    )
    g.add_argument(
        "--kp",
        type=POSITIVE,
        nargs="+",
        metavar="KP",
        help="K_P [1/s^2] of lookahead/paper/adaptive: one value or the diagonal (x y for "
        f"lookahead and adaptive, x y psi for paper) (default {_g(ctrl.kp[0])})",
    )
    g.add_argument(
        "--kd",
        type=POSITIVE,
        nargs="+",
        metavar="KD",
        help="K_D [1/s] of lookahead/paper/adaptive: one value or the diagonal "
        f"(default {_g(ctrl.kd[0])})",
    )
    g.add_argument(
        "--lookahead",
        type=POSITIVE,
        metavar="L",
        help="look-ahead distance L [m] (lookahead and adaptive controllers; "
        f"default {_g(ctrl.lookahead)})",
    )
    g.add_argument(
        "--F-u-max",
        dest="F_u_max",
        type=POSITIVE,
        metavar="N",
        help="surge force limit |F_u| <= N [N] (every controller; default unlimited)",
    )
    g.add_argument(
        "--F-r-max",
        dest="F_r_max",
        type=POSITIVE,
        metavar="NM",
        help="yaw torque limit |F_r| <= NM [N m] (every controller; default unlimited)",
    )
    los = los_defaults()
    g = p.add_argument_group(
        "path following (--controller los|ilos|alos; docs/guidance.md#line-of-sight-guidance)"
    )
    g.add_argument(
        "--lookahead-distance",
        type=POSITIVE,
        metavar="DELTA",
        help=f"LOS look-ahead distance Delta [m] (default {_g(los.lookahead_distance)})",
    )
    g.add_argument(
        "--U-d",
        dest="U_d",
        type=POSITIVE,
        metavar="M_S",
        help="desired surge speed U_d [m/s] (default: the path speed)",
    )
    defaults = ", ".join(
        f"{name} {_g(value)} {LOS_GAIN_UNITS[name]}"
        + (f" ({LOS_GAIN_MODES[name]})" if name in LOS_GAIN_MODES else "")
        for name, value in los.gains.items()
    )
    g.add_argument(
        "--los-gain",
        action="append",
        metavar="NAME=VALUE",
        help=f"set one LOS gain (> 0), e.g. sigma=0.03 (repeatable); defaults: {defaults}",
    )
    _add_adaptive_options(p)


def _add_adaptive_options(p: argparse.ArgumentParser) -> None:
    """The options of --controller adaptive: Gamma and the bounds of the estimates."""
    names = ", ".join(theta_names())
    g = p.add_argument_group(
        "adaptive inverse dynamics (--controller adaptive; "
        "docs/theory.md#adaptive-inverse-dynamics)"
    )
    g.add_argument(
        "--adaptation-scale",
        type=POSITIVE,
        metavar="FACTOR",
        help="multiply the default adaptation gain Gamma (every entry) by FACTOR (default 1)",
    )
    g.add_argument(
        "--adaptation-gain",
        action="append",
        metavar="NAME=VALUE",
        help="set one diagonal entry Gamma_NAME (> 0) [(unit of the estimate)^2/J], e.g. "
        f"X_I=1e4 (repeatable; replaces the scaled default); names: {names}",
    )
    g.add_argument(
        "--adaptation-bounds",
        action="append",
        metavar="NAME=LOW,HIGH",
        help="set the box [LOW, HIGH] of one estimate, e.g. m11=150,400 (repeatable; it must "
        "contain the nominal value; default: theta0/3 .. 3 theta0, the forces +-m11 x 1 m/s^2)",
    )


def _gain(values: Sequence[float]) -> Any:
    return float(values[0]) if len(values) == 1 else tuple(float(v) for v in values)


def _reject(args: argparse.Namespace, given: Sequence[Tuple[str, str]], applies: str) -> None:
    """UsageError naming the first option of ``given`` that was set: it applies to
    ``applies`` only, not to --controller as given."""
    for option, dest in given:
        if getattr(args, dest, None) is not None:
            raise UsageError(
                f"{option} applies to {applies} only, not to --controller {args.controller}"
            )


def los_gains(args: argparse.Namespace) -> Dict[str, float]:
    """The --los-gain settings as LOSController keyword arguments; UsageError naming
    --los-gain and the gain for an unknown name, a value that is not > 0 or a gain of
    another mode."""
    gains = assignments(getattr(args, "los_gain", None), "--los-gain")
    for name, value in gains.items():
        if name not in LOS_GAIN_UNITS:
            raise UsageError(
                f"--los-gain: unknown LOS gain {shown(name)} (allowed: {', '.join(LOS_GAIN_UNITS)})"
            )
        try:
            POSITIVE.check(value)
        except BadValue as exc:
            raise UsageError(f"--los-gain {name}: {exc}") from None
        mode = LOS_GAIN_MODES.get(name)
        if mode is not None and args.controller != mode:
            raise UsageError(
                f"--los-gain {name} applies to --controller {mode} only, "
                f"not to --controller {args.controller}"
            )
    return gains


def build_controller(args: argparse.Namespace, params: Any, path: Any) -> Any:
    """The controller of --controller with the given gains, limits and ``params`` (the
    controller's own vehicle model); an LOS controller follows ``path``."""
    limits = {"F_u_max": args.F_u_max, "F_r_max": args.F_r_max}
    if args.controller != ADAPTIVE:
        _reject(args, _ADAPTIVE_ONLY, f"--controller {ADAPTIVE}")
    if args.controller in LOS_MODES:
        _reject(
            args,
            _INVERSE_DYNAMICS_ONLY,
            "the inverse-dynamics controllers (" + ", ".join(INVERSE_DYNAMICS) + ")",
        )
        kwargs = los_gains(args)
        if args.lookahead_distance is not None:
            kwargs["lookahead_distance"] = args.lookahead_distance
        return _core.LOSController(
            params, path, mode=args.controller, U_d=args.U_d, **kwargs, **limits
        )
    _reject(args, _LOS_ONLY, "the LOS controllers (--controller los|ilos|alos)")
    ctrl = paper().controller
    kp_values = [ctrl.kp[0]] if args.kp is None else args.kp
    kd_values = [ctrl.kd[0]] if args.kd is None else args.kd
    axes = 3 if args.controller == "paper" else 2
    for option, values in (("--kp", kp_values), ("--kd", kd_values)):
        if len(values) not in (1, axes):
            raise UsageError(
                f"{option} takes 1 value or {axes} (one per axis) for "
                f"--controller {args.controller}, got {len(values)}"
            )
    kp, kd = _gain(kp_values), _gain(kd_values)
    if args.controller == "paper":
        if args.lookahead is not None:
            raise UsageError(
                "--lookahead applies to --controller lookahead and adaptive only, "
                "not to --controller paper"
            )
        return _core.PaperInverseDynamicsController(params, kp=kp, kd=kd, **limits)
    lookahead = ctrl.lookahead if args.lookahead is None else args.lookahead
    if args.controller == ADAPTIVE:
        return _adaptive_controller(args, params, kp, kd, lookahead, limits)
    return _core.InverseDynamicsController(params, kp=kp, kd=kd, lookahead=lookahead, **limits)


def _theta_name(option: str, name: str) -> int:
    """The index of the estimate ``name``; UsageError naming ``option`` if there is none."""
    if name not in theta_names():
        raise UsageError(
            f"{option}: unknown estimate {shown(name)} (allowed: {', '.join(theta_names())})"
        )
    return theta_names().index(name)


def adaptation_gain(args: argparse.Namespace, params: Any) -> Any:
    """Gamma's diagonal of --adaptation-scale and --adaptation-gain (None: neither given,
    the library's default); UsageError naming the option and the entry otherwise."""
    scale, gains = args.adaptation_scale, assignments(args.adaptation_gain, "--adaptation-gain")
    if scale is None and not gains:
        return None
    gamma = [float(v) for v in _core.AdaptiveInverseDynamicsController.default_gamma(params)]
    if scale is not None:
        for i, default in enumerate(gamma):
            gamma[i] = scale * default
            if not (math.isfinite(gamma[i]) and gamma[i] > 0.0):
                raise UsageError(
                    f"--adaptation-scale {scale:g}: Gamma_{theta_names()[i]} = {scale:g} x "
                    f"{default:g} must be a finite number > 0"
                )
    for name, value in gains.items():
        i = _theta_name("--adaptation-gain", name)
        try:
            gamma[i] = POSITIVE.check(value)
        except BadValue as exc:
            raise UsageError(f"--adaptation-gain {name}: {exc}") from None
    return gamma


def _bound_items(items: Optional[Sequence[str]]) -> Dict[str, Tuple[float, float]]:
    """The --adaptation-bounds items NAME=LOW,HIGH as name -> (LOW, HIGH)."""
    option = "--adaptation-bounds"
    out: Dict[str, Tuple[float, float]] = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        parts = text.split(",")
        if not sep or not name or len(parts) != 2:
            raise UsageError(f"{option} expects NAME=LOW,HIGH (got {shown(item)})")
        _theta_name(option, name)
        try:
            low, high = (FINITE(part) for part in parts)
        except ValueError:
            raise UsageError(
                f"{option} {name}: {shown(text.strip())} is not two numbers LOW,HIGH"
            ) from None
        except BadValue as exc:
            raise UsageError(f"{option} {name}: {exc}") from None
        if not low < high:
            raise UsageError(f"{option} {name}: LOW must be < HIGH (got {low:g} and {high:g})")
        out[name] = (low, high)
    return out


def adaptation_bounds(args: argparse.Namespace, params: Any) -> Any:
    """(lower, upper) of --adaptation-bounds over the library's default boxes (None: none
    given and every default exists). An estimate whose nominal value is zero (a zero drag
    coefficient) has no default box: UsageError asking for it."""
    given = _bound_items(args.adaptation_bounds)
    adaptive = _core.AdaptiveInverseDynamicsController
    theta0 = [float(v) for v in adaptive.theta_of(params)]
    forces = ("X_I", "Y_I", "k_X_I", "k_Y_I")  # nominal 0, default box from m11
    missing = [
        name
        for name, value in zip(theta_names(), theta0)
        if value == 0.0 and name not in forces and name not in given
    ]
    if missing:
        raise UsageError(
            f"--controller adaptive: the estimate(s) {', '.join(missing)} have a zero nominal "
            "value and so no default box: give --adaptation-bounds "
            + " ".join(f"{name}=LOW,HIGH" for name in missing)
        )
    if not given:
        return None
    # the default boxes of the other entries (a zero drag's box is given: any stand-in works)
    stand_in = {name: getattr(params, name) or 1.0 for name in PARAM_NAMES}
    defaults = adaptive.default_bounds(_core.VehicleParams(**stand_in))
    lower, upper = ([float(v) for v in row] for row in defaults)
    for name, (low, high) in given.items():
        i = theta_names().index(name)
        lower[i], upper[i] = low, high
    return lower, upper


def _adaptive_controller(
    args: argparse.Namespace, params: Any, kp: Any, kd: Any, lookahead: float, limits: Any
) -> Any:
    """The AdaptiveInverseDynamicsController of the options; a bound the library refuses
    (one that misses the nominal value, a mass that may turn negative) is a UsageError
    naming --adaptation-bounds."""
    gamma = adaptation_gain(args, params)
    bounds = adaptation_bounds(args, params)
    try:
        return _core.AdaptiveInverseDynamicsController(
            params, kp=kp, kd=kd, lookahead=lookahead, gamma=gamma, bounds=bounds, **limits
        )
    except ValueError as exc:
        message = str(exc)
        for prefix, option in (
            ("bounds: ", "--adaptation-bounds"),
            ("gamma: ", "--adaptation-gain"),
        ):
            if message.startswith(prefix):
                raise UsageError(f"{option}: {message[len(prefix) :]}") from None
        raise


def describe_controller(args: argparse.Namespace, controller: Any) -> str:
    """The summary's name of the controller: ``lookahead controller``, or for path
    following ``LOS controller in mode ilos (Delta = 5 m, U_d = the path speed)``."""
    if args.controller not in LOS_MODES:
        return f"{args.controller} controller"
    U_d = "the path speed" if controller.U_d is None else f"{controller.U_d:g} m/s"
    return (
        f"LOS controller in mode {controller.mode} "
        f"(Delta = {controller.lookahead_distance:g} m, U_d = {U_d})"
    )


# --------------------------------------------------------------------------- reference


def add_reference_options(p: argparse.ArgumentParser) -> None:
    """--formulation, --gamma0 and --u-R0."""
    g = p.add_argument_group("reference (docs/theory.md#reference-generator)")
    g.add_argument(
        "--formulation",
        choices=("sideslip", "paper"),
        default=paper().formulation,
        help="reference formulation",
    )
    g.add_argument(
        "--gamma0",
        type=FINITE,
        metavar="RAD",
        help="initial side-slip angle (default: quasi-steady root)",
    )
    g.add_argument(
        "--u-R0",
        dest="u_R0",
        type=POSITIVE,
        metavar="M_S",
        help="initial reference surge velocity (e.g. the paper's 1e-3)",
    )


def reference_kwargs(args: argparse.Namespace) -> Dict[str, Any]:
    """formulation, gamma0 and u_R0 as given (the generator's defaults otherwise)."""
    kwargs: Dict[str, Any] = {"formulation": args.formulation}
    if args.gamma0 is not None:
        kwargs["gamma0"] = args.gamma0
    if args.u_R0 is not None:
        kwargs["u_R0"] = args.u_R0
    return kwargs


# --------------------------------------------------------------------------- time, solver


def add_time_options(g: Any) -> None:
    """--t-end and --dt."""
    g.add_argument(
        "--t-end",
        type=POSITIVE,
        metavar="S",
        help="end time [s] (default one period of the path; a waypoints path's duration, "
        "closed: one loop; 100 s for a line)",
    )
    g.add_argument(
        "--dt", type=POSITIVE, default=paper().dt, metavar="S", help="output interval [s]"
    )


def add_tolerance_options(g: Any) -> None:
    """--rtol and --atol."""
    g.add_argument("--rtol", type=POSITIVE, default=paper().rtol, help="relative tolerance")
    g.add_argument("--atol", type=POSITIVE, default=paper().atol, help="absolute tolerance")


def t_end(args: argparse.Namespace, path: Any) -> float:
    """--t-end, or one period of the path."""
    return default_t_end(path) if args.t_end is None else args.t_end


# --------------------------------------------------------------------------- current

#: The values of --current-gm, each with its constraint.
_GM_FIELDS = (
    ("MU_SPEED", "mu_speed", POSITIVE),
    ("SIGMA_SPEED", "sigma_speed", NON_NEGATIVE),
    ("MU_DIRECTION", "mu_direction", POSITIVE),
    ("SIGMA_DIRECTION", "sigma_direction", NON_NEGATIVE),
)
#: Options that only a Gauss-Markov current (--current-gm) takes.
_GM_ONLY = (
    ("--current-seed", "current_seed"),
    ("--current-sample-interval", "current_sample_interval"),
    ("--current-speed-bounds", "current_speed_bounds"),
)


def add_current_options(p: argparse.ArgumentParser) -> None:
    """--current, --current-gm and its settings, --known-current."""
    g = p.add_argument_group(
        "ocean current (docs/theory.md#ocean-current; the plant feels it; default none)"
    )
    g.add_argument(
        "--current",
        type=FINITE,
        nargs=2,
        metavar=("SPEED", "DIRECTION"),
        help="constant current of SPEED [m/s, >= 0] flowing toward DIRECTION [rad, from the "
        "x axis]; with --current-gm the means of the Gauss-Markov process",
    )
    g.add_argument(
        "--current-gm",
        type=FINITE,
        nargs=4,
        metavar=("MU_SPEED", "SIGMA_SPEED", "MU_DIRECTION", "SIGMA_DIRECTION"),
        help="Gauss-Markov current around the --current means: MU [1/s, > 0] and SIGMA "
        "[>= 0; m/s^1.5 for the speed, rad/s^0.5 for the direction] of each process",
    )
    g.add_argument(
        "--current-seed",
        type=SEED,
        metavar="N",
        help="seed of the Gauss-Markov current, an integer in [0, 2**64) (default 0)",
    )
    g.add_argument(
        "--current-sample-interval",
        type=POSITIVE,
        metavar="H",
        help="sample interval of the Gauss-Markov current [s] (default 1)",
    )
    g.add_argument(
        "--current-speed-bounds",
        type=NON_NEGATIVE,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="bounds of the Gauss-Markov current's speed [m/s] (default 0 and unbounded)",
    )
    g.add_argument(
        "--known-current",
        choices=("none", "exact"),
        default="none",
        help="what the reference generator and the controller know of the current: "
        "nothing, or the plant's exact current",
    )


def build_current(args: argparse.Namespace) -> Tuple[Any, Any]:
    """(current, known_current) for Scenario/simulate from the current options: (None,
    None) without --current; known_current None or "exact"."""
    import auvtrack

    given = getattr(args, "current", None)
    gm = getattr(args, "current_gm", None)
    if given is None:
        for option, dest in (("--current-gm", "current_gm"),) + _GM_ONLY:
            if getattr(args, dest, None) is not None:
                raise UsageError(f"{option} needs --current SPEED DIRECTION (the mean current)")
        if args.known_current != "none":
            raise UsageError(f"--known-current {args.known_current} needs --current")
        return None, None
    speed, direction = given
    try:
        NON_NEGATIVE.check(speed)
    except BadValue as exc:
        raise UsageError(f"--current SPEED: {exc}") from None
    known = "exact" if args.known_current == "exact" else None
    if gm is None:
        for option, dest in _GM_ONLY:
            if getattr(args, dest, None) is not None:
                raise UsageError(f"{option} applies to a Gauss-Markov current (--current-gm) only")
        return auvtrack.ConstantCurrent(speed, direction), known
    kwargs: Dict[str, Any] = {}
    for (meta, name, kind), value in zip(_GM_FIELDS, gm):
        try:
            kwargs[name] = kind.check(value)
        except BadValue as exc:
            raise UsageError(f"--current-gm {meta}: {exc}") from None
    if args.current_speed_bounds is not None:
        low, high = args.current_speed_bounds
        if high < low:
            raise UsageError(
                f"--current-speed-bounds: MAX must be >= MIN (got {low:g} and {high:g})"
            )
        if not low <= speed <= high:
            raise UsageError(
                f"--current-speed-bounds: [MIN, MAX] = [{low:g}, {high:g}] m/s must contain "
                f"the mean speed, the --current SPEED {speed:g} m/s"
            )
        kwargs["speed_bounds"] = (low, high)
    if args.current_sample_interval is not None:
        kwargs["sample_interval"] = args.current_sample_interval
    if args.current_seed is not None:
        kwargs["seed"] = args.current_seed
    current = auvtrack.GaussMarkovCurrent(mean_speed=speed, mean_direction=direction, **kwargs)
    return current, known


def check_current_horizon(current: Any, t_end: float) -> None:
    """A Gauss-Markov current has at most 10**7 samples: refuse up front (naming
    --current-sample-interval) a run it does not cover, instead of failing part-way."""
    max_time = getattr(current, "max_time", None)
    if max_time is not None and t_end > max_time:
        raise UsageError(
            f"--current-sample-interval {current.sample_interval:g}: the Gauss-Markov current "
            f"has at most 10**7 samples, so it ends at t = {max_time:.7g} s, before --t-end "
            f"{t_end:g} s (use H >= {t_end / (1e7 - 3):.3g} s)"
        )


def describe_current(current: Any, known: Any) -> str:
    """One summary line: the current and what the controller knows of it."""
    told = "the exact current" if known == "exact" else "nothing"
    if hasattr(current, "mu_speed"):
        kind = (
            f"Gauss-Markov around {current.mean_speed:g} m/s toward "
            f"{current.mean_direction:g} rad (seed {current.seed})"
        )
    else:
        kind = f"constant {current.speed:g} m/s toward {current.direction:g} rad"
    return f"current: {kind}; the controller knows {told}"
