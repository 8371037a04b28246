"""Type stubs of the compiled module ``auvtrack._core`` (bindings/*.cpp).

Mirrors the pybind11 definitions: names, parameters, defaults and keyword-only markers
are checked against the compiled module by tests/python/test_docs_stubs.py. SI units:
m, s, rad, kg, N, N m. Import from ``auvtrack``, not from ``auvtrack._core``.
"""

from math import inf
from typing import Any, Callable, ClassVar, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from .result import ReferenceTrajectory, SimulationResult, Trajectory

__version__: str

#: Closed-loop signal names of a SimulationResult, in order.
SIGNALS: Tuple[str, ...]
#: Unit of every name in SIGNALS.
SIGNAL_UNITS: Dict[str, str]
#: Field names of a ReferencePoint / ReferenceTrajectory, in order.
REFERENCE_SIGNALS: Tuple[str, ...]
#: Unit of every name in REFERENCE_SIGNALS.
REFERENCE_UNITS: Dict[str, str]
#: One-line description of every name in SIGNALS.
SIGNAL_DESCRIPTIONS: Dict[str, str]
#: One-line description of every name in REFERENCE_SIGNALS.
REFERENCE_DESCRIPTIONS: Dict[str, str]

_Vector = Union[Sequence[float], npt.NDArray[np.float64]]
_Gains = Union[float, Sequence[float], npt.NDArray[np.float64]]
_Disturbance = Union[None, _Vector, Callable[[float], _Vector], "InertialForce", "Disturbance"]
_Array = npt.NDArray[np.float64]
_CurrentArg = Union[None, "Current", Callable[[float], _Vector]]
_KnownCurrentArg = Union[None, str, "Current", Callable[[float], _Vector]]

# ----------------------------------------------------------------- errors (errors.cpp)

class InfeasibleReferenceError(RuntimeError):
    """The reference cannot be continued: u_R reaches 0, v_P reaches 0, no quasi-steady
    start exists, or the paper formulation sits on its spurious branch u_R = v_P while the
    path turns (starting it with s = 0 is a ValueError)."""

    #: time [s] at which it happened
    time: Optional[float]

class SolverError(RuntimeError):
    """CVODE failed."""

    #: time [s] of the failure
    time: Optional[float]
    #: CVODE return flag
    flag: Optional[int]
    #: its name, e.g. "CV_TOO_MUCH_WORK"
    flag_name: Optional[str]

# ----------------------------------------------------------------- vehicle (vehicle.cpp)

class VehicleParams:
    """Mass and drag coefficients of the 3-DOF model. Defaults: the paper's Table 1."""

    def __init__(
        self,
        *,
        m11: float = 215.0,
        m22: float = 265.0,
        m33: float = 80.0,
        Xu: float = 70.0,
        Xuu: float = 100.0,
        Yv: float = 100.0,
        Yvv: float = 200.0,
        Nr: float = 50.0,
        Nrr: float = 100.0,
    ) -> None: ...
    @staticmethod
    def paper() -> VehicleParams: ...
    @staticmethod
    def from_rigid_body(
        *,
        m: float = 185.0,
        Iz: float = 50.0,
        X_udot: float = -30.0,
        Y_vdot: float = -80.0,
        N_rdot: float = -30.0,
        Xu: float = 70.0,
        Xuu: float = 100.0,
        Yv: float = 100.0,
        Yvv: float = 200.0,
        Nr: float = 50.0,
        Nrr: float = 100.0,
    ) -> VehicleParams: ...
    def replace(self, **kwargs: float) -> VehicleParams: ...
    def to_dict(self) -> Dict[str, float]: ...
    @property
    def m11(self) -> float:
        """surge mass m11 = m - X_udot [kg]"""
    @property
    def m22(self) -> float:
        """sway mass m22 = m - Y_vdot [kg]"""
    @property
    def m33(self) -> float:
        """yaw inertia m33 = Iz - N_rdot [kg m^2]"""
    @property
    def Xu(self) -> float:
        """linear surge drag [kg/s]"""
    @property
    def Xuu(self) -> float:
        """quadratic surge drag [kg/m]"""
    @property
    def Yv(self) -> float:
        """linear sway drag [kg/s]"""
    @property
    def Yvv(self) -> float:
        """quadratic sway drag [kg/m]"""
    @property
    def Nr(self) -> float:
        """linear yaw drag [kg m^2/s]"""
    @property
    def Nrr(self) -> float:
        """quadratic yaw drag [kg m^2]"""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class Vehicle:
    """The planar 3-DOF underactuated AUV (immutable)."""

    def __init__(self, params: VehicleParams) -> None: ...
    @property
    def params(self) -> VehicleParams: ...
    def derivatives(
        self,
        state: _Vector,
        F_u: float,
        F_r: float,
        disturbance: _Vector = (0.0, 0.0, 0.0),
    ) -> _Array:
        """ds/dt (6,) at state (x, y, psi, u, v, r) with inputs F_u [N], F_r [N m]."""
    def inverse_dynamics(
        self, u: float, v: float, r: float, u_dot: float, r_dot: float
    ) -> Tuple[float, float]:
        """(F_u [N], F_r [N m]) giving (u', r') at (u, v, r)."""
    def simulate(
        self,
        initial_state: _Vector,
        t: _Vector,
        F_u: Union[float, _Vector],
        F_r: Union[float, _Vector],
        disturbance: _Disturbance = None,
        *,
        rtol: float = 1e-08,
        atol: float = 1e-10,
        current: _CurrentArg = None,
    ) -> Trajectory:
        """Open loop on the grid t; inputs piecewise linear on it."""
    def __eq__(self, other: object) -> bool: ...

# ----------------------------------------------------------------- paths (path.cpp)

class Path:
    """A smooth planar path (x_R(t), y_R(t))."""

    def evaluate(self, t: float) -> _Array:
        """The 2x4 table [[x, x', x'', x'''], [y, y', y'', y''']] at t [s]."""
    def closest_point(
        self, x: float, y: float, s_guess: Optional[float] = None
    ) -> Tuple[float, float, float, float, float]:
        """(s, cross_track, x_p, y_p, tangent_angle) of the closest path point to (x, y).

        s [m] along the travel from the point at t = 0; cross_track [m] positive to the
        left; tangent_angle [rad]. With s_guess [m]: the local minimum nearest to it.
        """

class Circle(Path):
    """x = cx + R sin(rate t + phase), y = cy + R cos(rate t + phase); clockwise for rate > 0."""

    def __init__(
        self,
        radius: float = 10.0,
        rate: float = 0.01,
        center: _Vector = (0.0, 0.0),
        phase: float = 0.0,
    ) -> None: ...
    @property
    def radius(self) -> float: ...
    @property
    def rate(self) -> float: ...
    @property
    def center(self) -> Tuple[float, float]: ...
    @property
    def phase(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class FigureEight(Path):
    """x = cx + A sin(theta), y = cy + A sin(theta) cos(theta), theta = rate t + phase."""

    def __init__(
        self,
        amplitude: float = 20.0,
        rate: float = 0.01,
        center: _Vector = (0.0, 0.0),
        phase: float = 0.0,
    ) -> None: ...
    @property
    def amplitude(self) -> float: ...
    @property
    def rate(self) -> float: ...
    @property
    def center(self) -> Tuple[float, float]: ...
    @property
    def phase(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class StraightLine(Path):
    """(x, y) = start + speed t (cos heading, sin heading)."""

    def __init__(
        self, start: _Vector = (0.0, 0.0), heading: float = 0.0, speed: float = 0.2
    ) -> None: ...
    @property
    def start(self) -> Tuple[float, float]: ...
    @property
    def heading(self) -> float: ...
    @property
    def speed(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class WaypointPath(Path):
    """Interpolating spline through waypoints (chord-length knots), at constant speed."""

    def __init__(
        self, waypoints: Any, speed: float, closed: bool = False, degree: int = 5
    ) -> None: ...
    @property
    def waypoints(self) -> _Array: ...
    @property
    def speed(self) -> float: ...
    @property
    def closed(self) -> bool: ...
    @property
    def degree(self) -> int: ...
    @property
    def length(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def max_curvature(self) -> float: ...
    @property
    def waypoint_arc_lengths(self) -> _Array: ...
    def curvature(self, s: float) -> float:
        """Signed curvature [1/m] at arc length s [m] (positive turning left)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class CustomPath(Path):
    """A path given by fn(t) -> 2x4 array [[x, x', x'', x'''], [y, y', y'', y''']]."""

    def __init__(self, fn: Callable[[float], Any]) -> None: ...
    @property
    def fn(self) -> Callable[[float], Any]: ...

# ----------------------------------------------------------------- currents (current.cpp)

class Current:
    """A spatially uniform ocean current V_c(t) = (V_cx, V_cy) [m/s], inertial frame."""

    def velocity(self, t: float) -> _Array:
        """(V_cx, V_cy) [m/s] at t [s], shape (2,)."""
    def derivatives(self, t: float) -> _Array:
        """The (2, 3) table [[V_cx, V_cx', V_cx''], [V_cy, V_cy', V_cy'']] at t [s]."""

class ConstantCurrent(Current):
    """V_c = speed (cos(direction), sin(direction)), constant."""

    def __init__(self, speed: float, direction: float) -> None: ...
    @property
    def speed(self) -> float: ...
    @property
    def direction(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class GaussMarkovCurrent(Current):
    """Speed and direction as first-order Gauss-Markov processes, B-spline joined."""

    def __init__(
        self,
        mean_speed: float,
        mean_direction: float,
        mu_speed: float,
        sigma_speed: float,
        mu_direction: float,
        sigma_direction: float,
        speed_bounds: Tuple[float, float] = (0.0, inf),
        sample_interval: float = 1.0,
        seed: int = 0,
    ) -> None: ...
    @property
    def mean_speed(self) -> float: ...
    @property
    def mean_direction(self) -> float: ...
    @property
    def mu_speed(self) -> float: ...
    @property
    def sigma_speed(self) -> float: ...
    @property
    def mu_direction(self) -> float: ...
    @property
    def sigma_direction(self) -> float: ...
    @property
    def speed_bounds(self) -> Tuple[float, float]: ...
    @property
    def sample_interval(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def max_time(self) -> float:
        """The last time [s] velocity() and derivatives() accept: (10**7 - 3) sample_interval."""
    def samples(self, n: int) -> _Array:
        """The first n samples (speed [m/s], direction [rad]), shape (n, 2)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class TabulatedCurrent(Current):
    """A natural cubic spline per component through (t, V_cx, V_cy)."""

    def __init__(self, t: _Vector, V_cx: _Vector, V_cy: _Vector) -> None: ...
    @property
    def t(self) -> _Array: ...
    @property
    def V_cx(self) -> _Array: ...
    @property
    def V_cy(self) -> _Array: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class CustomCurrent(Current):
    """A current given by fn(t) -> (V_cx, V_cy), or the 2x3 table with derivatives=True."""

    def __init__(
        self, fn: Callable[[float], Any], derivatives: bool = False, step: float = 0.01
    ) -> None: ...
    @property
    def fn(self) -> Callable[[float], Any]: ...
    @property
    def has_derivatives(self) -> bool: ...
    @property
    def step(self) -> float: ...

# ----------------------------------------------------------------- reference (reference.cpp)

class ReferencePoint:
    """All reference signals at one time (SI units; angles continuous)."""

    def __init__(self, **kwargs: float) -> None: ...
    def to_dict(self) -> Dict[str, float]: ...
    @property
    def t(self) -> float:
        """time [s]"""
    @property
    def x(self) -> float:
        """path position x_R [m]"""
    @property
    def y(self) -> float:
        """path position y_R [m]"""
    @property
    def x_dot(self) -> float:
        """x_R' [m/s]"""
    @property
    def y_dot(self) -> float:
        """y_R' [m/s]"""
    @property
    def x_ddot(self) -> float:
        """x_R'' [m/s^2]"""
    @property
    def y_ddot(self) -> float:
        """y_R'' [m/s^2]"""
    @property
    def psi(self) -> float:
        """reference heading psi_R = beta - gamma [rad]"""
    @property
    def u(self) -> float:
        """u_R [m/s]"""
    @property
    def v(self) -> float:
        """v_R [m/s]"""
    @property
    def r(self) -> float:
        """r_R [rad/s]"""
    @property
    def u_dot(self) -> float:
        """u_R' [m/s^2]"""
    @property
    def v_dot(self) -> float:
        """v_R' [m/s^2]"""
    @property
    def r_dot(self) -> float:
        """r_R' [rad/s^2]"""
    @property
    def gamma(self) -> float:
        """side-slip angle [rad]"""
    @property
    def gamma_dot(self) -> float:
        """gamma' [rad/s]"""
    @property
    def beta(self) -> float:
        """path direction [rad]"""
    @property
    def v_P(self) -> float:
        """path speed [m/s]"""
    @property
    def v_P_dot(self) -> float:
        """v_P' [m/s^2]"""
    @property
    def omega(self) -> float:
        """path turn rate [rad/s]"""
    @property
    def omega_dot(self) -> float:
        """omega' [rad/s^2]"""
    @property
    def F_u(self) -> float:
        """open-loop surge force F_uR [N]"""
    @property
    def F_r(self) -> float:
        """open-loop yaw torque F_rR [N m]"""
    @property
    def V_cx(self) -> float:
        """known current, inertial x component (0 when none is known) [m/s]"""
    @property
    def V_cy(self) -> float:
        """known current, inertial y component (0 when none is known) [m/s]"""
    @property
    def V_cx_dot(self) -> float:
        """rate of the known current V_cx' [m/s^2]"""
    @property
    def V_cy_dot(self) -> float:
        """rate of the known current V_cy' [m/s^2]"""
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

class ReferenceGenerator:
    """Feasible heading, body velocities, accelerations and open-loop forces for a path."""

    def __init__(
        self,
        params: VehicleParams,
        path: Path,
        formulation: str = "sideslip",
        gamma0: Optional[float] = None,
        u_R0: Optional[float] = None,
        t0: float = 0.0,
        *,
        rtol: float = 1e-08,
        atol: float = 1e-10,
        method: str = "adams",
        current: _CurrentArg = None,
    ) -> None: ...
    def at(self, t: float) -> ReferencePoint: ...
    def sample(self, t_end: float, dt: float) -> ReferenceTrajectory: ...
    @property
    def params(self) -> VehicleParams: ...
    @property
    def path(self) -> Path: ...
    @property
    def current(self) -> Optional[Current]: ...
    @property
    def formulation(self) -> str: ...
    @property
    def t0(self) -> float: ...
    @property
    def gamma0(self) -> Optional[float]: ...
    @property
    def u_R0(self) -> Optional[float]: ...
    @property
    def rtol(self) -> float: ...
    @property
    def atol(self) -> float: ...
    @property
    def method(self) -> str: ...

# ----------------------------------------------------------------- controllers (controller.cpp)

class Controller:
    """Base of the tracking controllers: (state, ReferencePoint) -> (F_u [N], F_r [N m]).

    Abstract; a controller written in Python subclasses it, calls
    ``super().__init__(params, F_u_max, F_r_max, state_names)`` and defines
    ``unlimited_forces`` (and ``state_derivatives``, optionally ``initial_state`` and
    ``check_state``, when ``state_names`` is not empty)."""

    def __init__(
        self,
        params: VehicleParams,
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
        state_names: Sequence[str] = (),
    ) -> None: ...
    def forces(
        self,
        state: _Vector,
        ref_point: ReferencePoint,
        controller_state: Optional[_Vector] = None,
    ) -> Tuple[float, float]: ...
    def unlimited_forces(
        self,
        state: _Vector,
        ref_point: ReferencePoint,
        controller_state: Optional[_Vector] = None,
    ) -> Tuple[float, float]: ...
    @property
    def state_size(self) -> int: ...
    @property
    def state_names(self) -> Tuple[str, ...]: ...
    def initial_state(self, state: _Vector, ref_point: ReferencePoint) -> _Array: ...
    def state_derivatives(
        self, state: _Vector, ref_point: ReferencePoint, controller_state: _Vector
    ) -> _Array: ...
    @property
    def params(self) -> VehicleParams: ...
    @property
    def F_u_max(self) -> Optional[float]: ...
    @property
    def F_r_max(self) -> Optional[float]: ...

class InverseDynamicsController(Controller):
    """Exact inverse dynamics of the look-ahead point (the default controller)."""

    def __init__(
        self,
        params: VehicleParams,
        kp: _Gains,
        kd: _Gains,
        lookahead: float = 1.0,
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
    ) -> None: ...
    @property
    def kp(self) -> Tuple[float, float]: ...
    @property
    def kd(self) -> Tuple[float, float]: ...
    @property
    def lookahead(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class PaperInverseDynamicsController(Controller):
    """The paper's 3-DOF inverse-dynamics law as printed (sway row dropped)."""

    def __init__(
        self,
        params: VehicleParams,
        kp: _Gains,
        kd: _Gains,
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
    ) -> None: ...
    @property
    def kp(self) -> Tuple[float, float, float]: ...
    @property
    def kd(self) -> Tuple[float, float, float]: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class LOSController(Controller):
    """Line-of-sight path following (LOS, ILOS, ALOS) with heading and surge control."""

    def __init__(
        self,
        params: VehicleParams,
        path: Path,
        mode: str = "los",
        lookahead_distance: float = 5.0,
        U_d: Optional[float] = None,
        *,
        omega_f: float = 0.5,
        kp_psi: float = 1.92,
        kd_psi: float = 2.4,
        ki_psi: float = 0.512,
        k_u: float = 0.4,
        ki_u: float = 0.04,
        sigma: float = 0.05,
        gamma_a: float = 0.005,
        k_tau: float = 0.5,
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
    ) -> None: ...
    @property
    def path(self) -> Path: ...
    @property
    def mode(self) -> str: ...
    @property
    def lookahead_distance(self) -> float: ...
    @property
    def U_d(self) -> Optional[float]: ...
    @property
    def gains(self) -> Dict[str, float]: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

# ----------------------------------------------------------------- adaptive (adaptive.cpp)

class AdaptiveInverseDynamicsController(Controller):
    """Adaptive inverse dynamics on the look-ahead point (Slotine-Li, projection)."""

    def __init__(
        self,
        params: VehicleParams,
        kp: _Gains,
        kd: _Gains,
        lookahead: float = 1.0,
        gamma: Optional[_Vector] = None,
        bounds: Optional[Union[Sequence[_Vector], _Array]] = None,
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
    ) -> None: ...
    @staticmethod
    def theta_of(params: VehicleParams, inertial_force: _Vector = (0.0, 0.0)) -> _Array:
        """theta of a model and a constant inertial force (X_I, Y_I) [N], shape (15,)."""
    @staticmethod
    def default_gamma(params: VehicleParams) -> _Array:
        """The default diagonal of Gamma, shape (15,)."""
    @staticmethod
    def default_bounds(params: VehicleParams) -> _Array:
        """The default (lower, upper) bounds, shape (2, 15)."""
    @staticmethod
    def point_mass(params: VehicleParams, lookahead: float, psi: float) -> _Array:
        """M_p = R diag(m11, m33/L) R^T, shape (2, 2)."""
    @staticmethod
    def point_mass_rate(params: VehicleParams, lookahead: float, psi: float, r: float) -> _Array:
        """M_p' at yaw rate r, shape (2, 2)."""
    def regression(self, state: _Vector, ref_point: ReferencePoint) -> Dict[str, _Array]:
        """Y (2, 15), s, sigma, e_L, e_L_dot and damping at (state, ref_point)."""
    @property
    def kp(self) -> Tuple[float, float]: ...
    @property
    def kd(self) -> Tuple[float, float]: ...
    @property
    def lookahead(self) -> float: ...
    @property
    def gamma(self) -> _Array: ...
    @property
    def bounds(self) -> _Array: ...
    @property
    def theta_names(self) -> Tuple[str, ...]: ...
    @property
    def lambda_(self) -> Tuple[float, float]: ...
    @property
    def k_s(self) -> Tuple[float, float]: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

def wrap_angle(angle: float) -> float:
    """The angle [rad] wrapped to (-pi, pi]."""

def tracking_errors(state: _Vector, ref_point: ReferencePoint) -> _Array:
    """(x_e, y_e, psi_e, u_e, v_e, r_e), psi_e wrapped; shape (6,)."""

# ----------------------------------------------------------------- metrics (metrics.cpp)

#: The error signals of the metrics, in key order.
METRIC_SIGNALS: Tuple[str, ...]
#: SI unit of every metric key, in key order.
METRIC_UNITS: Dict[str, str]

def result_metrics(
    result: SimulationResult,
    window: Optional[Tuple[float, float]] = None,
    band: Union[float, Dict[str, float]] = 0.01,
    lookahead: float = 1.0,
    F_u_max: Optional[float] = None,
    F_r_max: Optional[float] = None,
    path: Optional[Path] = None,
) -> Dict[str, float]:
    """The tracking metrics of a SimulationResult (auvtrack.metrics takes lookahead, the
    limits and the path from the result; without a path, or with a path that has no
    closest_point, the path_error values are NaN)."""

# ----------------------------------------------------------------- simulation (simulator.cpp)

def simulate(
    plant_params: VehicleParams,
    path: Path,
    controller: Controller,
    t_end: float,
    dt: float,
    initial_error: Optional[_Vector] = None,
    initial_velocity: Union[str, _Vector] = "rest",
    initial_state: Optional[_Vector] = None,
    disturbance: _Disturbance = None,
    rtol: float = 1e-08,
    atol: float = 1e-10,
    method: str = "adams",
    formulation: str = "sideslip",
    *,
    t0: float = 0.0,
    gamma0: Optional[float] = None,
    u_R0: Optional[float] = None,
    current: _CurrentArg = None,
    known_current: _KnownCurrentArg = None,
) -> SimulationResult:
    """Closed-loop simulation on the grid t0, t0 + dt, ..., t_end (GIL released)."""

def simulate_metrics(
    plant_params: VehicleParams,
    path: Path,
    controller: Controller,
    t_end: float,
    dt: float,
    initial_error: Optional[_Vector] = None,
    initial_velocity: Union[str, _Vector] = "rest",
    initial_state: Optional[_Vector] = None,
    disturbance: _Disturbance = None,
    rtol: float = 1e-08,
    atol: float = 1e-10,
    method: str = "adams",
    formulation: str = "sideslip",
    *,
    t0: float = 0.0,
    gamma0: Optional[float] = None,
    u_R0: Optional[float] = None,
    current: _CurrentArg = None,
    known_current: _KnownCurrentArg = None,
    window: Optional[Tuple[float, float]] = None,
    band: Union[float, Dict[str, float]] = 0.01,
    lookahead: Optional[float] = None,
) -> Dict[str, float]:
    """The metrics of simulate() of the same arguments, computed while it integrates (no
    output arrays); equal, bit for bit, to auvtrack.metrics of the stored run."""

class InertialForce:
    """A constant force (X, Y) [N] fixed in the inertial frame, as a disturbance."""

    def __init__(self, X: float, Y: float) -> None: ...
    @property
    def X(self) -> float: ...
    @property
    def Y(self) -> float: ...
    def body(self, psi: float) -> _Array:
        """(X_ext, Y_ext, N_ext) at heading psi, shape (3,)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class Disturbance:
    """A body-frame part plus an InertialForce; the plant feels their sum."""

    def __init__(
        self,
        body: Union[None, _Vector, Callable[[float], _Vector]] = None,
        inertial: Optional[InertialForce] = None,
    ) -> None: ...
    @property
    def body(self) -> Union[None, Tuple[float, float, float], Callable[[float], _Vector]]: ...
    @property
    def inertial(self) -> Optional[InertialForce]: ...
    def at(self, t: float, psi: float) -> _Array:
        """(X_ext, Y_ext, N_ext) at time t and heading psi, shape (3,)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class StepperSnapshot:
    """A saved Stepper state (picklable)."""

    def __init__(
        self,
        t: float,
        y: _Vector,
        disturbance: _Vector,
        formulation: Optional[str] = None,
        controller: Optional[_Vector] = None,
        controller_names: Optional[Sequence[str]] = None,
    ) -> None: ...
    @property
    def controller(self) -> _Array: ...
    @property
    def controller_names(self) -> Tuple[str, ...]: ...
    @property
    def t(self) -> float: ...
    @property
    def y(self) -> _Array: ...
    @property
    def disturbance(self) -> _Array: ...
    @property
    def formulation(self) -> Optional[str]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

class Stepper:
    """The closed loop of simulate() advanced piecewise."""

    def __init__(
        self,
        plant_params: VehicleParams,
        path: Path,
        controller: Controller,
        initial_error: Optional[_Vector] = None,
        initial_velocity: Union[str, _Vector] = "rest",
        initial_state: Optional[_Vector] = None,
        disturbance: _Disturbance = None,
        rtol: float = 1e-08,
        atol: float = 1e-10,
        method: str = "adams",
        formulation: str = "sideslip",
        *,
        t0: float = 0.0,
        gamma0: Optional[float] = None,
        u_R0: Optional[float] = None,
        stop_time: Optional[float] = None,
        current: _CurrentArg = None,
        known_current: _KnownCurrentArg = None,
    ) -> None: ...
    def set_stop_time(self, t: float) -> None: ...
    def advance_to(self, t: float) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def state(self) -> _Array: ...
    @property
    def forces(self) -> Tuple[float, float]: ...
    @property
    def reference(self) -> ReferencePoint: ...
    @property
    def errors(self) -> _Array: ...
    @property
    def disturbance(self) -> _Array: ...
    @property
    def controller_state(self) -> Dict[str, float]: ...
    @property
    def stats(self) -> Dict[str, Union[int, float]]: ...
    def set_disturbance(
        self,
        X: Union[float, _Vector, Callable[[float], _Vector], InertialForce, Disturbance],
        Y: Optional[float] = None,
        N: Optional[float] = None,
    ) -> None: ...
    def save(self) -> StepperSnapshot: ...
    def restore(self, snapshot: StepperSnapshot) -> None: ...
    @property
    def plant_params(self) -> VehicleParams: ...
    @property
    def path(self) -> Path: ...
    @property
    def controller(self) -> Controller: ...
    @property
    def current(self) -> Optional[Current]: ...
    @property
    def known_current(self) -> Optional[Current]: ...
    @property
    def formulation(self) -> str: ...

class PaperScenario:
    """Every number of the paper scenario (docs/paper.md#paper-scenario); read-only."""

    @property
    def params(self) -> VehicleParams: ...
    @property
    def rigid_body(self) -> Dict[str, float]: ...
    @property
    def radius(self) -> float: ...
    @property
    def rate(self) -> float: ...
    @property
    def kp(self) -> Tuple[float, float]: ...
    @property
    def kd(self) -> Tuple[float, float]: ...
    @property
    def lookahead(self) -> float: ...
    @property
    def initial_error(self) -> Tuple[float, float, float]: ...
    @property
    def t_end(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def rtol(self) -> float: ...
    @property
    def atol(self) -> float: ...

def paper_scenario() -> PaperScenario: ...
