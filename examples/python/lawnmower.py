"""A lawnmower survey in a cross current, flown by every controller of auvtrack.

Run:  python examples/python/lawnmower.py [--out lawnmower.png]

The mission: six 60 m survey legs along x, 20 m apart, joined by half-circle turns of
10 m radius, planned as waypoints for a WaypointPath at 0.5 m/s (a usual survey speed
for a vehicle of this size, about 1 knot). The legs carry a waypoint every 5 m and
each turn three more on its half circle, so the spline is straight along the legs
(docs/theory.md#waypoint-paths: sparse waypoints make the legs bow out) and turns at
about 9 m radius. A constant 0.05 m/s current flows across the legs (toward +y), the
same on every run and unknown to every controller. The vehicle starts at rest on the
first waypoint, heading along the first leg.

Controllers (one set of actuator limits for all):

- look-ahead inverse dynamics (InverseDynamicsController, L = 1 m) and the
  paper-literal law (PaperInverseDynamicsController) with K_P = 0.25 1/s^2,
  K_D = 1.0 1/s: critically damped error dynamics at 0.5 rad/s. The paper's
  K_P = 25, K_D = 5 (5 rad/s) ask for thousands of newtons after any upset; 0.5 rad/s
  is a little faster than the vehicle's own surge time constant m11 / Xu = 3 s, a
  bandwidth thrusters of this vehicle can follow;
- LOS, ILOS and ALOS (LOSController) with the default gains
  (docs/guidance.md#default-gains-and-where-they-come-from) and U_d = 0.55 m/s:
  path following has no clock, and with U_d equal to the path speed LOS loses about
  5 m in every turn (it swings wide), so it would still be about 25 m short when the
  time-parameterized reference, which is only defined for the path's duration, ends.
  Ten per cent more speed lets the LOS family finish the mission in that time;
- actuator limits F_u_max = 200 N and F_r_max = 50 N m: the surge limit gives a top
  speed of about 1.1 m/s through still water (Xu u + Xuu u^2 = 200 N), twice the
  survey speed; the yaw limit holds a steady turn of about 0.5 rad/s
  (Nr r + Nrr r^2 = 50 N m). The path asks for at most speed * max_curvature, about
  0.06 rad/s, a tenth of that, and its tightest turn radius (about 9 m) is larger than
  the LOS look-ahead distance of 5 m: turns this vehicle can fly.

It prints the vehicle's limits against the path's demands, a table of metrics per
controller (auvtrack.metrics keys, path_error_rms the RMS distance to the path, plus the
final closest-point position s_final from path.closest_point), and the cross-track
distance to the path at the end of each leg (its mean over the 10 m of leg before the
last 5 m). It writes one figure: the tracks over the path with the waypoints and the
current marked.
"""
import argparse
import math

import numpy as np
import pandas as pd

import auvtrack as at
from auvtrack import missions, plot

LEGS = 6
LEG_LENGTH = 60.0  # [m]
LEG_SPACING = 20.0  # [m]
WAYPOINT_STEP = 5.0  # [m] between the waypoints along a leg
SPEED = missions.SURVEY_SPEED  # [m/s] path speed
U_D = missions.SURVEY_U_D  # [m/s] the LOS family's desired speed (see the docstring)
CURRENT_SPEED, CURRENT_DIRECTION = 0.05, math.pi / 2  # [m/s], [rad]: across the legs
KP, KD = missions.KP, missions.KD  # [1/s^2], [1/s] inverse-dynamics gains
F_U_MAX, F_R_MAX = missions.F_U_MAX, missions.F_R_MAX  # [N], [N m]
DT = 1.0  # [s] output grid
LEG_END_WINDOW = (15.0, 5.0)  # [m] before a leg's end: the cross-track averaged there

#: The metrics keys in the table, with the example's own column first.
COLUMNS = ("s_final", "path_error_rms", "cross_track_rms", "cross_track_max", "e_p_rms",
           "along_track_final", "F_u_abs_int", "F_r_abs_int", "F_u_peak", "F_r_peak",
           "F_u_saturated_fraction", "F_r_saturated_fraction")
UNITS = {"s_final": "m", **at.METRIC_UNITS}


def lawnmower_waypoints():
    """The waypoints (N x 2) [m] and the index of the last waypoint of every leg
    (auvtrack.missions builds them)."""
    return missions.lawnmower_waypoints(LEGS, LEG_LENGTH, LEG_SPACING, WAYPOINT_STEP)


def controllers(params, path):
    limits = dict(F_u_max=F_U_MAX, F_r_max=F_R_MAX)
    ctrls = {
        "look-ahead": at.InverseDynamicsController(params, kp=KP, kd=KD, lookahead=1.0,
                                                   **limits),
        "paper-literal": at.PaperInverseDynamicsController(params, kp=KP, kd=KD, **limits),
    }
    for mode in ("los", "ilos", "alos"):
        ctrls[mode.upper()] = at.LOSController(params, path, mode=mode, U_d=U_D, **limits)
    return ctrls


def follow_closest_point(path, result):
    """The closest path point along the run, each search starting at the previous one
    (so it stays on its leg): arc length s [m] and signed distance [m], left positive."""
    s, along, distance = 0.0, [], []
    for x, y in zip(result.x, result.y):
        s, d, *_ = path.closest_point(x, y, s_guess=s)
        along.append(s)
        distance.append(d)
    return np.array(along), np.array(distance)


def leg_end_cross_track(path, leg_ends, s, distance):
    """Mean signed distance to the path over [end - 15 m, end - 5 m] of every leg."""
    ends = path.waypoint_arc_lengths[leg_ends]
    first, last = LEG_END_WINDOW
    return [float(np.mean(distance[(s > e - first) & (s < e - last)])) for e in ends]


def vehicle_limits(params):
    """Top speed [m/s] under F_U_MAX and steady yaw rate [rad/s] under F_R_MAX (the
    positive roots of the drag and yaw-damping polynomials)."""
    return missions.sustained_limits(params, F_U_MAX, F_R_MAX)


def run(dt=DT):
    """Fly the mission with every controller: a dict with the path, the results, the
    metrics table (DataFrame, one row per controller) and the leg-end cross-track
    (DataFrame, one row per controller, one column per leg)."""
    params = at.VehicleParams.paper()
    waypoints, leg_ends = lawnmower_waypoints()
    path = at.WaypointPath(waypoints, speed=SPEED)
    current = at.ConstantCurrent(CURRENT_SPEED, CURRENT_DIRECTION)
    results, rows, legs = {}, {}, {}
    for name, ctrl in controllers(params, path).items():
        res = at.simulate(params, path, ctrl, path.duration, dt, initial_error=(0.0, 0.0, 0.0),
                          current=current)
        s, distance = follow_closest_point(path, res)
        m = res.metrics()
        m["s_final"] = s[-1]
        results[name] = res
        rows[name] = {key: m[key] for key in COLUMNS}
        legs[name] = leg_end_cross_track(path, leg_ends, s, distance)
    table = pd.DataFrame.from_dict(rows, orient="index")
    leg_table = pd.DataFrame.from_dict(legs, orient="index",
                                       columns=[f"leg {k + 1}" for k in range(LEGS)])
    return dict(params=params, path=path, results=results, table=table, legs=leg_table)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", metavar="PNG", default="lawnmower.png",
                        help="the figure of the tracks (default lawnmower.png)")
    args = parser.parse_args(argv)

    mission = run()
    path, table = mission["path"], mission["table"]
    top_speed, yaw_rate = vehicle_limits(mission["params"])
    print(f"path: {path.length:.1f} m in {path.duration:.0f} s, tightest turn radius "
          f"{1 / path.max_curvature:.1f} m, turn rate up to "
          f"{SPEED * path.max_curvature:.3f} rad/s")
    print(f"vehicle under the limits: top speed {top_speed:.2f} m/s, steady turn rate "
          f"{yaw_rate:.2f} rad/s")
    shown = table.T
    shown.insert(0, "unit", [UNITS[key] for key in shown.index])
    with pd.option_context("display.width", 120, "display.float_format", "{:.4g}".format):
        print(shown.to_string())
        print("cross-track distance to the path at the leg ends [m]:")
        print(mission["legs"].to_string())

    fig = plot.track(mission["results"], path=path, t_zoom=None,
                     title=f"Lawnmower survey in a {CURRENT_SPEED:g} m/s cross current")
    fig.set_size_inches(8.5, 10.0)  # the legend below the tracks, not over them
    fig.axes[0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncols=3,
                       fontsize="small")
    fig.tight_layout()
    print(f"wrote {plot.save(fig, args.out)}")
    return mission


if __name__ == "__main__":
    main()
