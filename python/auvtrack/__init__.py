"""auvtrack: trajectory tracking for an underactuated planar AUV.

The C++ core (the 3-DOF vehicle model, the reference generator, inverse-dynamics tracking
controllers and a CVODE closed-loop simulator) with numpy in and out. SI units
throughout (m, s, rad, kg, N, N m)::

    import auvtrack as at
    params = at.VehicleParams.paper()                 # Table 1 of the paper
    path = at.Circle(radius=10.0, rate=0.01)          # the paper's eq. 23
    ref = at.ReferenceGenerator(params, path)         # formulation="sideslip" or "paper"
    pt = ref.at(0.0)                                  # pt.u, pt.psi, pt.gamma, pt.F_u, ...
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0, lookahead=1.0)
    res = at.simulate(params, path, ctrl, t_end=600.0, dt=0.1,
                      initial_error=(0.5, 1.0, 1.0))  # vehicle at rest by default
    res.t, res.x, res.F_u, res.x_e, res.reference.u, res.stats
    at.Scenario.paper().run()                         # the paper's section 6

Model and reference: :class:`VehicleParams`, :class:`Vehicle`, paths (:class:`Circle`,
:class:`FigureEight`, :class:`StraightLine`, :class:`WaypointPath`, :class:`CustomPath`;
each built-in path has ``closest_point(x, y, s_guess=None)``),
:class:`ReferenceGenerator` (:class:`ReferencePoint`, :class:`ReferenceTrajectory`).
Ocean currents (docs/theory.md#ocean-current): :class:`ConstantCurrent`,
:class:`GaussMarkovCurrent`, :class:`TabulatedCurrent`, :class:`CustomCurrent` (base
:class:`Current`; a plain callable t -> (V_cx, V_cy) is accepted too), passed as
``current=`` (what the plant feels) and ``known_current=`` (what the reference and the
controller are told: None, a current, or "exact").
Control and simulation: :class:`InverseDynamicsController`,
:class:`PaperInverseDynamicsController`, :class:`LOSController` (line-of-sight path
following, docs/guidance.md#line-of-sight-guidance),
:class:`AdaptiveInverseDynamicsController` (docs/theory.md#adaptive-inverse-dynamics;
estimates in ``result.theta_hat``); controllers written in Python: a subclass of
:class:`Controller` or :class:`CustomController` (a function of (state, ref_point);
:mod:`auvtrack.controllers`, docs/python.md#controllers-written-in-python);
:class:`InertialForce` (a disturbance fixed in the inertial frame), :class:`Disturbance`
(a body-frame part plus an InertialForce, docs/theory.md#disturbances), :func:`simulate`
(:class:`SimulationResult`),
:class:`Stepper` (:class:`StepperSnapshot`), :class:`Scenario`.
Metrics (docs/guidance.md#metrics): :func:`metrics` / :meth:`SimulationResult.metrics`,
a flat dict of tracking-error statistics and control effort (:data:`METRIC_UNITS`).
Comparison study (docs/comparison.md): :func:`compare` (every controller on every
mission and condition, a DataFrame; :mod:`auvtrack.comparison`), missions for a real
vehicle (:mod:`auvtrack.missions`: the lawnmower survey, limits and gains).
Campaigns (docs/campaigns.md): :class:`Campaign` (Monte Carlo samples from
:mod:`auvtrack.dist` and grid sweeps of a scenario's fields, on threads, processes or
Dask; :class:`CampaignResult`).
Errors: bad arguments raise ValueError naming the parameter and the constraint;
:class:`InfeasibleReferenceError` and :class:`SolverError` (RuntimeError subclasses)
carry the time (``.time``; SolverError also ``.flag``, ``.flag_name``).
Long C++ work runs with the GIL released.
"""

from . import _core, comparison, controllers, dist, missions
from ._core import (
    AdaptiveInverseDynamicsController,
    Circle,
    ConstantCurrent,
    Controller,
    Current,
    CustomCurrent,
    CustomPath,
    Disturbance,
    FigureEight,
    GaussMarkovCurrent,
    InertialForce,
    InfeasibleReferenceError,
    InverseDynamicsController,
    LOSController,
    PaperInverseDynamicsController,
    Path,
    ReferenceGenerator,
    ReferencePoint,
    SolverError,
    Stepper,
    StepperSnapshot,
    StraightLine,
    TabulatedCurrent,
    Vehicle,
    VehicleParams,
    WaypointPath,
    simulate,
    tracking_errors,
    wrap_angle,
)
from .campaign import Campaign, CampaignResult
from .comparison import compare
from .controllers import CustomController
from .result import (
    METRIC_SIGNALS,
    METRIC_UNITS,
    REFERENCE_SIGNALS,
    SIGNALS,
    UNITS,
    ReferenceTrajectory,
    SimulationResult,
    Trajectory,
    metrics,
)
from .scenario import Scenario

__version__: str = _core.__version__

__all__ = [
    "__version__",
    "VehicleParams",
    "Vehicle",
    "Path",
    "Circle",
    "FigureEight",
    "StraightLine",
    "WaypointPath",
    "CustomPath",
    "Current",
    "ConstantCurrent",
    "GaussMarkovCurrent",
    "TabulatedCurrent",
    "CustomCurrent",
    "ReferencePoint",
    "ReferenceGenerator",
    "ReferenceTrajectory",
    "Controller",
    "InverseDynamicsController",
    "PaperInverseDynamicsController",
    "LOSController",
    "AdaptiveInverseDynamicsController",
    "CustomController",
    "InertialForce",
    "Disturbance",
    "simulate",
    "SimulationResult",
    "Stepper",
    "StepperSnapshot",
    "Scenario",
    "Trajectory",
    "tracking_errors",
    "wrap_angle",
    "InfeasibleReferenceError",
    "SolverError",
    "SIGNALS",
    "REFERENCE_SIGNALS",
    "UNITS",
    "metrics",
    "METRIC_SIGNALS",
    "METRIC_UNITS",
    "compare",
    "comparison",
    "controllers",
    "missions",
    "Campaign",
    "CampaignResult",
    "dist",
]

# The compiled classes present themselves (repr, help, pickle) as auvtrack.<name>.
for _obj in (
    AdaptiveInverseDynamicsController,
    Circle,
    ConstantCurrent,
    Controller,
    Current,
    CustomCurrent,
    CustomPath,
    Disturbance,
    FigureEight,
    GaussMarkovCurrent,
    InertialForce,
    InverseDynamicsController,
    LOSController,
    PaperInverseDynamicsController,
    Path,
    ReferenceGenerator,
    ReferencePoint,
    Stepper,
    StepperSnapshot,
    StraightLine,
    TabulatedCurrent,
    Vehicle,
    VehicleParams,
    WaypointPath,
    simulate,
    tracking_errors,
    wrap_angle,
):
    _obj.__module__ = __name__
del _obj
