"""Benchmark: auvtrack.simulate against the plain numpy/scipy closed loop.

Same scenario on both sides (the paper's, docs/paper.md#paper-scenario: circle R = 10 m, rate
0.01 rad/s, look-ahead inverse dynamics K_P = 25, K_D = 5, L = 1 m, at rest with errors
(0.5 m, 1 m, 1 rad), 600 s, output every 0.1 s), same rtol/atol (default 1e-8 / 1e-10).
auvtrack runs CVODE (Adams by default) in C++; the baselines are
``benchmarks/numpy_closed_loop.py`` integrated with ``scipy.integrate.solve_ivp(method=
"LSODA")``. All timings are wall-clock (``time.perf_counter``), best and median over
``--repeat`` runs, after one untimed warm-up run each.

Two codings of the same right-hand side are timed:

* "numpy-style" (``make_closed_loop_rhs_numpy``): numpy arrays, rotation matrices and
  ufuncs, constants hoisted out of the function (about 40 us per call).
* "math" (``make_closed_loop_rhs``): the same equations on Python floats with ``math``,
  the fastest plain way to write a small scalar ODE in CPython (about 4 us per call,
  ~9x faster; ~4.8x faster over the whole solve).

The speed target (>= 100x against "a plain numpy + scipy solve_ivp(LSODA)
implementation") is reported against both codings.

Both are timed as "solve" (solve_ivp on the grid only), the math one also as "full" (plus
recomputing forces, reference and errors on the grid, which auvtrack.simulate's timing
includes). Every ratio uses the scipy "solve" time against auvtrack's full call: the
conservative choice.

Also reported: right-hand-side evaluations (auvtrack ``result.stats`` vs ``sol.nfev``),
the largest difference between the two results, and each side's difference to a tight
scipy reference (rtol 1e-11), i.e. how close each is to the exact solution.

A second, cheaper benchmark times the reference generator alone
(``ReferenceGenerator(params, path).sample(600, 0.1)`` vs scipy on the 2-state ODE).

Usage::

    .venv/bin/python benchmarks/bench_closed_loop.py [--repeat 7] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import sys
import time

import numpy as np
import scipy

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import auvtrack as at  # noqa: E402

import numpy_closed_loop as ind  # noqa: E402

VEHICLE = ("x", "y", "psi", "u", "v", "r")
COMPARED = VEHICLE + ("F_u", "F_r", "x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")
REF_COMPARED = ("psi", "u", "v", "r", "u_dot", "v_dot", "r_dot", "gamma", "F_u", "F_r")


def timeit(fn, repeat):
    fn()  # warm-up (imports, caches, first-call costs)
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return {"best": min(times), "median": statistics.median(times), "all": times}, out


def max_diffs(a, b, names, get_a, get_b):
    return {n: float(np.max(np.abs(np.asarray(get_a(a, n)) - np.asarray(get_b(b, n)))))
            for n in names}


def machine():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "auvtrack": getattr(at, "__version__", "?"),
        "platform": platform.platform(),
    }


def bench_closed_loop(args):
    paper = at.Scenario.paper()  # the library's paper scenario: vehicle, circle, controller
    params, path, ctrl = paper.plant_params, paper.path, paper.controller
    tol = dict(rtol=args.rtol, atol=args.atol)

    def run_at(method):
        return lambda: at.simulate(params, path, ctrl, t_end=args.t_end, dt=args.dt,
                                   initial_error=ind.PAPER_INITIAL_ERROR, method=method,
                                   **tol)

    def run_scipy(style, outputs):
        return lambda: ind.simulate_paper_scenario(t_end=args.t_end, dt=args.dt,
                                                   with_outputs=outputs, rhs_style=style,
                                                   **tol)

    t_at, res = timeit(run_at(args.method), args.repeat)
    other = "bdf" if args.method == "adams" else "adams"
    t_at2, res2 = timeit(run_at(other), args.repeat)
    t_solve, _ = timeit(run_scipy("math", False), max(1, args.repeat_scipy))
    t_full, sp = timeit(run_scipy("math", True), max(1, args.repeat_scipy))
    out = {}
    if not args.no_numpy_style:
        t_np, sp_np = timeit(run_scipy("numpy", False), max(1, args.repeat_numpy))
        out.update(scipy_numpy_style_s=t_np, scipy_numpy_style_nfev=int(sp_np["nfev"]),
                   ratio_numpy_style_best=t_np["best"] / t_at["best"],
                   ratio_numpy_style_median=t_np["median"] / t_at["median"],
                   max_diff_numpy_style_vs_math={
                       n: float(np.max(np.abs(sp_np[n] - sp[n]))) for n in VEHICLE})
    tight = ind.simulate_paper_scenario(t_end=args.t_end, dt=args.dt, rtol=1e-11, atol=1e-13)

    get_at = lambda r, n: getattr(r, n)  # noqa: E731
    get_sp = lambda r, n: r[n]  # noqa: E731
    stats, stats2 = dict(res.stats), dict(res2.stats)
    out.update({
        "scenario": (f"paper circle, look-ahead kp=25 kd=5 L=1, t_end={args.t_end}, "
                     f"dt={args.dt}, rtol={args.rtol}, atol={args.atol}, "
                     f"auvtrack method={args.method}, scipy LSODA"),
        "auvtrack_s": t_at,
        f"auvtrack_{other}_s": t_at2,
        "scipy_solve_s": t_solve,
        "scipy_full_s": t_full,
        "ratio_best": t_solve["best"] / t_at["best"],
        "ratio_median": t_solve["median"] / t_at["median"],
        "ratio_full_best": t_full["best"] / t_at["best"],
        f"ratio_{other}_best": t_solve["best"] / t_at2["best"],
        "auvtrack_stats": stats,
        f"auvtrack_{other}_stats": stats2,
        "auvtrack_rhs": stats.get("rhs_evaluations"),
        "scipy_nfev": int(sp["nfev"]),
        "scipy_njev": int(sp["njev"]),
        "auvtrack_us_per_step": 1e6 * t_at["best"] / max(1, stats.get("steps", 1)),
        "scipy_us_per_rhs": 1e6 * t_solve["best"] / max(1, sp["nfev"]),
        "max_diff_auvtrack_vs_scipy": max_diffs(res, sp, COMPARED, get_at, get_sp),
        "max_diff_auvtrack_vs_tight": max_diffs(res, tight, COMPARED, get_at, get_sp),
        f"max_diff_auvtrack_{other}_vs_tight": max_diffs(res2, tight, COMPARED, get_at,
                                                         get_sp),
        "max_diff_scipy_vs_tight": max_diffs(sp, tight, COMPARED, get_sp, get_sp),
        "other_method": other,
    })
    return out


def bench_reference(args):
    params = at.VehicleParams.paper()
    p_ind = ind.Params.paper()
    out = {}
    for name, p_at, p_sp in (("circle", at.Circle(), ind.Circle()),
                             ("figure_eight", at.FigureEight(), ind.FigureEight())):
        def run_at(p_at=p_at):
            return at.ReferenceGenerator(params, p_at).sample(args.t_end, args.dt)

        def run_sp(p_sp=p_sp):
            return ind.generate_reference(p_ind, p_sp, args.t_end, args.dt, rtol=args.rtol,
                                          atol=args.atol)

        t_at, got = timeit(run_at, args.repeat)
        t_sp, want = timeit(run_sp, max(1, args.repeat_scipy))
        out[name] = {
            "auvtrack_s": t_at,
            "scipy_s": t_sp,
            "ratio_best": t_sp["best"] / t_at["best"],
            "scipy_nfev": int(want["nfev"]),
            "max_diff": max_diffs(got, want, REF_COMPARED, lambda r, n: getattr(r, n),
                                  lambda r, n: r[n]),
        }
    return out


def fmt_t(t):
    return f"best {t['best'] * 1e3:9.3f} ms  median {t['median'] * 1e3:9.3f} ms"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="timed runs of auvtrack")
    ap.add_argument("--repeat-scipy", type=int, default=5, help="timed runs of scipy")
    ap.add_argument("--t-end", type=float, default=600.0)
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-10)
    ap.add_argument("--method", default="adams", help="auvtrack method: adams or bdf")
    ap.add_argument("--repeat-numpy", type=int, default=3,
                    help="timed runs of the numpy-style scipy baseline")
    ap.add_argument("--no-numpy-style", action="store_true",
                    help="skip the numpy-array-style baseline (about 1 s per run)")
    ap.add_argument("--no-reference", action="store_true",
                    help="skip the reference-generator benchmark")
    ap.add_argument("--json", metavar="PATH", help="also write all figures as JSON")
    args = ap.parse_args(argv)

    report = {"machine": machine()}
    m = report["machine"]
    print(f"machine: {m['nproc']} cpu(s), {m['cpu']}; Python {m['python']}, numpy "
          f"{m['numpy']}, scipy {m['scipy']}, auvtrack {m['auvtrack']}")

    cl = bench_closed_loop(args)
    report["closed_loop"] = cl
    o = cl["other_method"]
    print(f"\nclosed loop: {cl['scenario']}")
    print(f"  auvtrack.simulate ({args.method:5s})      {fmt_t(cl['auvtrack_s'])}")
    print(f"  auvtrack.simulate ({o:5s})      {fmt_t(cl[f'auvtrack_{o}_s'])}")
    print(f"  scipy LSODA, math RHS (solve)  {fmt_t(cl['scipy_solve_s'])}")
    print(f"  scipy LSODA, math RHS (+outp.) {fmt_t(cl['scipy_full_s'])}")
    if "scipy_numpy_style_s" in cl:
        print(f"  scipy LSODA, numpy-style RHS   {fmt_t(cl['scipy_numpy_style_s'])}  "
              f"(nfev {cl['scipy_numpy_style_nfev']})")
    print(f"  ratio scipy(math, solve)/auvtrack({args.method}): best {cl['ratio_best']:.1f}x, "
          f"median {cl['ratio_median']:.1f}x; with outputs {cl['ratio_full_best']:.1f}x; "
          f"against auvtrack({o}) {cl[f'ratio_{o}_best']:.1f}x")
    if "scipy_numpy_style_s" in cl:
        r = cl["ratio_numpy_style_best"]
        print(f"  ratio scipy(numpy-style)/auvtrack({args.method}): best {r:.1f}x, median "
              f"{cl['ratio_numpy_style_median']:.1f}x")
        d = cl["max_diff_numpy_style_vs_math"]
        print("  numpy-style vs math coding, max |difference| of the states: "
              + ", ".join(f"{k} {v:.1e}" for k, v in d.items()))
    met = "met" if cl["ratio_best"] >= 100 else "NOT met"
    verdicts = [f"math coding {cl['ratio_best']:.1f}x: {met}"]
    if "scipy_numpy_style_s" in cl:
        r = cl["ratio_numpy_style_best"]
        verdicts.insert(0, f"numpy-style coding {r:.1f}x: {'met' if r >= 100 else 'NOT met'}")
    print("  speed target (>= 100x against a plain numpy + scipy LSODA version): "
          + "; ".join(verdicts))
    s1, s2 = cl["auvtrack_stats"], cl[f"auvtrack_{o}_stats"]
    print(f"  RHS evaluations: auvtrack({args.method}) {s1.get('rhs_evaluations')} in "
          f"{s1.get('steps')} steps ({cl['auvtrack_us_per_step']:.2f} us/step), "
          f"auvtrack({o}) {s2.get('rhs_evaluations')} in {s2.get('steps')} steps; scipy "
          f"nfev {cl['scipy_nfev']} (incl. finite-difference Jacobians, njev "
          f"{cl['scipy_njev']}; {cl['scipy_us_per_rhs']:.2f} us per evaluation)")
    print(f"  auvtrack({args.method}) stats: {s1}")
    print(f"  auvtrack({o}) stats: {s2}")
    print(f"  max |difference|  auvtrack-scipy  auvtrack-tight  auvtrack({o})-tight  "
          f"scipy-tight")
    for n in COMPARED:
        print(f"    {n:6s}         {cl['max_diff_auvtrack_vs_scipy'][n]:10.2e}      "
              f"{cl['max_diff_auvtrack_vs_tight'][n]:10.2e}      "
              f"{cl[f'max_diff_auvtrack_{o}_vs_tight'][n]:10.2e}         "
              f"{cl['max_diff_scipy_vs_tight'][n]:10.2e}")
    print("  (tight = scipy LSODA at rtol 1e-11, atol 1e-13)")

    if not args.no_reference:
        rb = bench_reference(args)
        report["reference"] = rb
        for name, r in rb.items():
            print(f"\nreference generator alone ({name}, sample({args.t_end}, {args.dt})):")
            print(f"  auvtrack  {fmt_t(r['auvtrack_s'])}")
            print(f"  scipy     {fmt_t(r['scipy_s'])}  (nfev {r['scipy_nfev']})")
            print(f"  ratio {r['ratio_best']:.1f}x; max |difference| "
                  + ", ".join(f"{k} {v:.1e}" for k, v in r["max_diff"].items()))

    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2, default=float)
        print(f"\nwrote {args.json}")
    return report


if __name__ == "__main__":
    main()
