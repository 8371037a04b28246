"""The paper's circle in a Gauss-Markov ocean current, known and unknown to the controller.

Run:  python examples/python/current.py [--out DIR]

The vehicle starts at rest 0.5 m, 1 m and 1 rad off the circle x = 10 sin(0.01 t),
y = 10 cos(0.01 t) in a current of about 0.05 m/s (speed and direction first-order
Gauss-Markov processes, a fixed seed, so every run draws the same current). The
look-ahead controller is run twice: once told the exact current (its reference crabs
into the current and the errors converge as without current), once told nothing (the
look-ahead point still follows within about a millimetre, but the vehicle's heading and
origin are off by the crab angle; docs/theory.md#the-steady-error-with-an-unknown-current).
It prints the steady RMS errors (300 s to the end) of both runs and writes the x-y track
of each, with the current drawn along it, and the error trajectories into DIR.
"""
import argparse
import os

import numpy as np

import auvtrack as at
from auvtrack import plot

STEADY = 300.0  # [s] from here on the start transient is over


def rms(values):
    return float(np.sqrt(np.mean(np.square(values))))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", metavar="DIR", default="results/current",
                        help="directory for the figures (default results/current)")
    args = parser.parse_args(argv)

    # mean 0.05 m/s toward 0.3 rad; correlation times 100 s; stationary standard
    # deviations sigma / sqrt(2 mu) = 0.01 m/s (speed) and 0.14 rad (direction)
    current = at.GaussMarkovCurrent(mean_speed=0.05, mean_direction=0.3,
                                    mu_speed=0.01, sigma_speed=0.0014,
                                    mu_direction=0.01, sigma_direction=0.02,
                                    speed_bounds=(0.02, 0.08), sample_interval=1.0, seed=2024)
    scenario = at.Scenario.paper().replace(current=current)  # the paper circle, 628.3 s
    runs = {
        "current known": scenario.replace(known_current="exact").run(),
        "current unknown": scenario.replace(known_current=None).run(),
    }

    print(f"{'controller told':<16} {'RMS |e_p| [m]':>14} {'RMS psi_e [rad]':>16} "
          f"{'RMS |p - p_R| [m]':>18}")
    L = scenario.controller.lookahead
    for name, r in runs.items():
        steady = r.t >= STEADY
        ref = r.reference
        point = np.hypot(r.x + L * np.cos(r.psi) - ref.x - L * np.cos(ref.psi),
                         r.y + L * np.sin(r.psi) - ref.y - L * np.sin(ref.psi))
        print(f"{name:<16} {rms(np.hypot(r.x_e, r.y_e)[steady]):>14.3g} "
              f"{rms(r.psi_e[steady]):>16.3g} {rms(point[steady]):>18.3g}")
    speed = np.hypot(runs["current known"].V_cx, runs["current known"].V_cy)
    print(f"current speed {speed.min():.3f} .. {speed.max():.3f} m/s")

    os.makedirs(args.out, exist_ok=True)
    for name, r in runs.items():
        stem = name.replace(" ", "_")
        plot.save(plot.track(r, title=f"Paper circle in a Gauss-Markov current, {name}"),
                  os.path.join(args.out, f"track_{stem}.png"))
    plot.save(plot.error_trajectory(runs, title="Tracking errors in the current"),
              os.path.join(args.out, "errors.png"))
    print(f"wrote track_current_known.png, track_current_unknown.png and errors.png to "
          f"{args.out}")


if __name__ == "__main__":
    main()
