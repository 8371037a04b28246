"""A simulation scenario: everything :func:`auvtrack.simulate` needs, as one value."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Optional, Sequence, Tuple, Union

from . import _core
from .result import SimulationResult

__all__ = ["Scenario"]

Vector = Tuple[float, ...]


def _floats(value: Any, name: str) -> Optional[Vector]:
    """A sequence as a tuple of floats (None stays None); ValueError naming the argument
    when it is not a sequence of numbers."""
    if value is None:
        return None
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a sequence of numbers, got {value!r}")
    try:
        return tuple(_float(v, name) for v in value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name} must be a sequence of numbers, got {value!r} ({exc})") from None


def _float(value: Any, name: str) -> float:
    """A number as a float; ValueError naming the argument otherwise."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r} ({exc})") from None


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Plant, path, controller, initial condition, horizon and solver settings of one
    closed-loop simulation (the arguments of :func:`auvtrack.simulate`).

    Attributes:
        plant_params: :class:`VehicleParams` of the simulated vehicle (the controller
            carries its own, which build the reference: model-mismatch studies).
        path: a :class:`Path` (Circle, FigureEight, StraightLine, CustomPath).
        controller: any :class:`Controller` (:class:`InverseDynamicsController`,
            :class:`PaperInverseDynamicsController`, :class:`LOSController`,
            :class:`AdaptiveInverseDynamicsController`).
        t_end: horizon [s] (the last output time); dt: output step [s].
        initial_error: (x_e, y_e, psi_e) [m, m, rad] or all six errors, or None.
        initial_velocity: "rest", "reference" or (u, v, r) [m/s, m/s, rad/s]; only
            with a 3-value initial_error.
        initial_state: absolute (x, y, psi, u, v, r), or None. At most one of
            initial_error and initial_state; neither starts on the reference.
        disturbance: None, (X_ext [N], Y_ext [N], N_ext [N m]), a callable of t, an
            :class:`InertialForce` (a constant force in the inertial frame), or a
            :class:`Disturbance` (a body-frame part plus an InertialForce, their sum;
            docs/theory.md#disturbances).
        rtol, atol: CVODE tolerances; method: "adams" or "bdf";
        formulation: "sideslip" or "paper" (reference generator);
        t0: start time [s]; gamma0 [rad] / u_R0 [m/s]: start of the reference.
        current: the ocean current the plant feels (docs/theory.md#ocean-current): None,
            a :class:`Current` or a callable t -> (V_cx, V_cy) [m/s].
        known_current: the current the reference generator and the controller are told:
            None, "exact" (the plant's current), or a current / callable (an estimate).

    Immutable (use :meth:`replace`), comparable, repr-able, and picklable unless it holds
    a Python callable (a CustomPath, CustomCurrent, current or disturbance function that
    pickle cannot handle, such as a lambda). The arguments are checked when the scenario is
    created (ValueError naming the parameter); t_end and dt when it runs.
    """

    plant_params: _core.VehicleParams
    path: _core.Path
    controller: _core.Controller
    t_end: float
    dt: float
    initial_error: Optional[Vector] = None
    initial_velocity: Union[str, Vector] = "rest"
    initial_state: Optional[Vector] = None
    disturbance: Union[
        None, Vector, _core.InertialForce, _core.Disturbance, Callable[[float], Sequence[float]]
    ] = None
    rtol: float = 1e-8
    atol: float = 1e-10
    method: str = "adams"
    formulation: str = "sideslip"
    t0: float = 0.0
    gamma0: Optional[float] = None
    u_R0: Optional[float] = None
    current: Union[None, _core.Current, Callable[[float], Sequence[float]]] = None
    known_current: Union[None, str, _core.Current, Callable[[float], Sequence[float]]] = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "t_end", _float(self.t_end, "t_end"))
        set_(self, "dt", _float(self.dt, "dt"))
        set_(self, "initial_error", _floats(self.initial_error, "initial_error"))
        set_(self, "initial_state", _floats(self.initial_state, "initial_state"))
        if not isinstance(self.initial_velocity, str):
            set_(self, "initial_velocity", _floats(self.initial_velocity, "initial_velocity"))
        if (
            self.disturbance is not None
            and not callable(self.disturbance)
            and not isinstance(self.disturbance, (_core.InertialForce, _core.Disturbance))
        ):
            set_(self, "disturbance", _floats(self.disturbance, "disturbance"))
        for name, expected in (
            ("plant_params", _core.VehicleParams),
            ("path", _core.Path),
            ("controller", _core.Controller),
        ):
            if not isinstance(getattr(self, name), expected):
                raise ValueError(
                    f"{name} must be a {expected.__name__}, got {getattr(self, name)!r}"
                )
        # Every argument but the horizon is checked by building the closed loop once.
        self.stepper()

    @classmethod
    def paper(cls) -> Scenario:
        """The paper scenario (docs/paper.md#paper-scenario), built from the numbers the C++
        core defines once (:func:`auvtrack._core.paper_scenario`): Table 1 vehicle, the
        circle of radius 10 m at 0.01 rad/s, the look-ahead controller with K_P = 25,
        K_D = 5, L = 1 m, the vehicle at rest with x_e = 0.5 m, y_e = 1 m, psi_e = 1 rad;
        one full circle t_end = 2 pi / 0.01 = 628.3185 s, dt = 0.1 s, rtol = 1e-8,
        atol = 1e-10."""
        paper = _core.paper_scenario()
        params = paper.params
        return cls(
            plant_params=params,
            path=_core.Circle(radius=paper.radius, rate=paper.rate),
            controller=_core.InverseDynamicsController(
                params, kp=paper.kp, kd=paper.kd, lookahead=paper.lookahead
            ),
            t_end=paper.t_end,
            dt=paper.dt,
            initial_error=paper.initial_error,
            initial_velocity="rest",
            rtol=paper.rtol,
            atol=paper.atol,
        )

    def _kwargs(self) -> dict:
        return dict(
            initial_error=self.initial_error,
            initial_velocity=self.initial_velocity,
            initial_state=self.initial_state,
            disturbance=self.disturbance,
            rtol=self.rtol,
            atol=self.atol,
            method=self.method,
            formulation=self.formulation,
            t0=self.t0,
            gamma0=self.gamma0,
            u_R0=self.u_R0,
            current=self.current,
            known_current=self.known_current,
        )

    def run(self, t_end: Optional[float] = None, dt: Optional[float] = None) -> SimulationResult:
        """Simulate (GIL released) up to t_end [s] (default: the scenario's) with output
        step dt [s] (default: the scenario's)."""
        return _core.simulate(
            self.plant_params,
            self.path,
            self.controller,
            self.t_end if t_end is None else t_end,
            self.dt if dt is None else dt,
            **self._kwargs(),
        )

    def stepper(self) -> _core.Stepper:
        """A :class:`Stepper` at t0 with the scenario's settings (advance it yourself)."""
        return _core.Stepper(self.plant_params, self.path, self.controller, **self._kwargs())

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed, e.g. ``s.replace(t_end=100.0)``."""
        return dataclasses.replace(self, **changes)

    def with_controller(self, controller: _core.Controller) -> Scenario:
        """The same scenario with another controller (it brings its own VehicleParams)."""
        return self.replace(controller=controller)
