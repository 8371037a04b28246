"""Missions for a real vehicle of the paper's size: a lawnmower survey, and the actuator
limits and gains such a vehicle can fly them with (used by
``examples/python/lawnmower.py`` and :mod:`auvtrack.compare`).

The operating settings (docs/comparison.md#limits-and-gains):

- actuator limits ``F_U_MAX = 200 N`` and ``F_R_MAX = 50 N m``: with the paper's vehicle
  (docs/theory.md#parameters) the surge limit gives a top speed of about 1.1 m/s through
  still water (``Xu u + Xuu u^2 = 200 N``), twice a usual survey speed; the yaw limit
  holds a steady turn of about 0.5 rad/s (``Nr r + Nrr r^2 = 50 N m``);
- inverse-dynamics gains ``KP = 0.25 1/s^2``, ``KD = 1.0 1/s``: critically damped error
  dynamics at 0.5 rad/s, a little faster than the vehicle's own surge time constant
  ``m11 / Xu = 3 s``, a bandwidth its thrusters can follow (the paper's ``K_P = 25``,
  ``K_D = 5`` ask for kilonewtons after any upset);
- survey speed ``SURVEY_SPEED = 0.5 m/s`` (about 1 knot) and ``SURVEY_U_D = 0.55 m/s``
  for the line-of-sight controllers, which have no clock and lose distance in the turns:
  ten per cent more speed lets them finish the survey within the reference's duration.
"""

from __future__ import annotations

import math
from typing import List, Optional, Tuple

import numpy as np

from . import _core

__all__ = [
    "F_U_MAX",
    "F_R_MAX",
    "KP",
    "KD",
    "SURVEY_SPEED",
    "SURVEY_U_D",
    "lawnmower_waypoints",
    "lawnmower",
    "sustained_limits",
]

F_U_MAX = 200.0  # [N] surge force limit
F_R_MAX = 50.0  # [N m] yaw torque limit
KP = 0.25  # [1/s^2] inverse-dynamics position gain
KD = 1.0  # [1/s] inverse-dynamics velocity gain
SURVEY_SPEED = 0.5  # [m/s] the survey's path speed
SURVEY_U_D = 0.55  # [m/s] the line-of-sight controllers' desired speed on the survey


def lawnmower_waypoints(
    legs: int = 6,
    leg_length: float = 60.0,
    leg_spacing: float = 20.0,
    waypoint_step: float = 5.0,
) -> Tuple[np.ndarray, List[int]]:
    """The waypoints (N x 2) [m] of a lawnmower survey and the index of the last waypoint
    of every leg: ``legs`` legs of ``leg_length`` along x, ``leg_spacing`` apart in y
    (the first along +x from the origin), joined by half circles of radius
    ``leg_spacing / 2`` outward of the legs' ends. A waypoint every ``waypoint_step``
    along a leg and three on each half circle keep the spline straight along the legs
    (docs/theory.md#waypoint-paths: sparse waypoints make the legs bow out)."""
    if legs < 1:
        raise ValueError(f"legs: must be >= 1 (got {legs})")
    for name, value in (
        ("leg_length", leg_length),
        ("leg_spacing", leg_spacing),
        ("waypoint_step", waypoint_step),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name}: must be finite and > 0 (got {value})")
    points: List[Tuple[float, float]] = []
    leg_ends: List[int] = []
    radius = leg_spacing / 2
    along = np.linspace(0.0, leg_length, max(1, round(leg_length / waypoint_step)) + 1)
    for k in range(legs):
        y = k * leg_spacing
        points += [(float(x), y) for x in (along if k % 2 == 0 else along[::-1])]
        leg_ends.append(len(points) - 1)
        if k + 1 < legs:  # a half circle to the next leg, outward of the leg's end
            end_x, outward = (leg_length, 1.0) if k % 2 == 0 else (0.0, -1.0)
            for angle in (-math.pi / 4, 0.0, math.pi / 4):
                points.append(
                    (
                        end_x + outward * radius * math.cos(angle),
                        y + radius + radius * math.sin(angle),
                    )
                )
    return np.array(points), leg_ends


def lawnmower(speed: float = SURVEY_SPEED, **layout: float) -> _core.WaypointPath:
    """The lawnmower survey as a :class:`auvtrack.WaypointPath` at ``speed`` [m/s];
    ``layout``: the keyword arguments of :func:`lawnmower_waypoints`."""
    waypoints, _ = lawnmower_waypoints(**layout)
    return _core.WaypointPath(waypoints, speed=speed)


def sustained_limits(
    params: _core.VehicleParams,
    F_u_max: Optional[float] = F_U_MAX,
    F_r_max: Optional[float] = F_R_MAX,
) -> Tuple[float, float]:
    """Top speed [m/s] through still water under ``F_u_max`` [N] and steady yaw rate
    [rad/s] under ``F_r_max`` [N m]: the positive roots of ``Xu u + Xuu u^2 = F_u_max``
    and ``Nr r + Nrr r^2 = F_r_max`` (inf for an unlimited force)."""

    def root(linear: float, quadratic: float, force: Optional[float]) -> float:
        if force is None:
            return math.inf
        if quadratic == 0.0:
            return force / linear
        return (-linear + math.sqrt(linear**2 + 4 * quadratic * force)) / (2 * quadratic)

    return root(params.Xu, params.Xuu, F_u_max), root(params.Nr, params.Nrr, F_r_max)
