"""The paper's simulation study (section 6) from Python, both controllers side by side.

Run:  python examples/python/paper_scenario.py [--plot track.png]

The vehicle starts at rest 0.5 m, 1 m and 1 rad off the circle x = 10 sin(0.01 t),
y = 10 cos(0.01 t) and is driven by the look-ahead inverse-dynamics controller (which
converges) and by the paper-literal 3-DOF law (whose position error does not).
"""
import argparse

import numpy as np

import auvtrack as at


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", metavar="PNG", help="write the x-y track to this file")
    args = parser.parse_args(argv)

    scenario = at.Scenario.paper()  # circle, K_P = 25, K_D = 5, L = 1 m, 628.3 s, dt 0.1 s
    params = scenario.plant_params
    runs = {
        "look-ahead": scenario.run(),
        "paper-literal": scenario.with_controller(
            at.PaperInverseDynamicsController(params, kp=25.0, kd=5.0)).run(),
    }
    print(f"{'controller':<14} {'|pos err| 10 s':>15} {'|pos err| end':>14} {'peak |F_u|':>11}")
    for name, r in runs.items():
        pos = np.hypot(r.x_e, r.y_e)
        i10 = int(np.searchsorted(r.t, 10.0))
        print(f"{name:<14} {pos[i10]:>13.4g} m {pos[-1]:>12.4g} m {np.max(np.abs(r.F_u)):>9.0f} N")

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 5))
        ref = runs["look-ahead"].reference
        ax.plot(ref.x, ref.y, "k--", label="reference")
        for name, r in runs.items():
            ax.plot(r.x, r.y, label=name)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        ax.legend()
        fig.savefig(args.plot, dpi=100)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
