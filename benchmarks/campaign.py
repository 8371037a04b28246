"""Benchmark: the cost of one campaign run, and the campaign executors.

Part 1, one run of the paper scenario (docs/paper.md#paper-scenario; ``--t-end`` s,
output every ``--dt`` s), timed three ways, best and median over ``--repeat`` calls after
one untimed warm-up each (wall clock, ``time.perf_counter``):

* "integration alone": a ``Stepper`` with its stop time at t_end advanced to t_end in one
  call: CVODE's steps and right-hand sides only, no output point;
* "metrics-only": ``_core.simulate_metrics``, what a campaign row costs with trajectories
  off: the same integration stopped at every output point, each sample fed to the C++
  metrics accumulator, no output arrays;
* "full run + metrics": ``auvtrack.metrics(scenario.run())``, the stored 6001-point
  SimulationResult and its metrics (the path taken with trajectories on).

Part 2, a Monte Carlo campaign of ``--runs`` runs (m22 within +-20 %, initial errors
uniform in (0..1 m, 0..1 m, -0.5..0.5 rad), ``--campaign-t-end`` s each, trajectories off)
on each executor: serial, threads with 1 and ``--workers`` workers, processes and Dask (a
``LocalCluster`` of ``--workers`` single-threaded worker processes, started before the
timing and passed as ``client``; its start-up is reported separately). Every executor's
table is checked to equal the serial one exactly. The executors are timed in
``--rounds`` interleaved rounds (every executor once per round, so a change in the
machine's load hits them alike) and each one's best round is reported: wall time, runs
per second, runs per second per core (per worker; one worker per core), speed-up against
one thread, and the per-run overhead: wall time x workers / runs minus the mean in-core
cost of a run (the metrics-only call of the same scenarios, timed in a loop). The load
average is printed before and after and recorded with every round.

The machine these run on may be shared: the figures are only as steady as its load.

Usage::

    .venv/bin/python benchmarks/campaign.py [--repeat 7] [--runs 2000] [--workers 2]
        [--rounds 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import pandas.testing as pdt

import auvtrack as at
from auvtrack import _core, dist


def timeit(fn, repeat):
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"best": min(times), "median": statistics.median(times)}


def loadavg():
    try:
        return os.getloadavg()
    except OSError:
        return None


def bench_one_run(args):
    s = at.Scenario.paper().replace(t_end=args.t_end, dt=args.dt)
    kw = s._kwargs()

    def integration():
        st = _core.Stepper(s.plant_params, s.path, s.controller, **kw)
        st.set_stop_time(s.t_end)
        st.advance_to(s.t_end)

    def metrics_only():
        _core.simulate_metrics(s.plant_params, s.path, s.controller, s.t_end, s.dt, **kw)

    def full():
        at.metrics(s.run())

    out = {
        "integration_alone_s": timeit(integration, args.repeat),
        "metrics_only_s": timeit(metrics_only, args.repeat),
        "full_run_and_metrics_s": timeit(full, args.repeat),
    }
    base = out["integration_alone_s"]
    for key in ("metrics_only_s", "full_run_and_metrics_s"):
        out[key.replace("_s", "_over_integration")] = {
            k: out[key][k] / base[k] for k in ("best", "median")}
    out["scenario"] = f"paper circle, t_end={args.t_end} s, dt={args.dt} s"
    return out


def study(args):
    base = at.Scenario.paper().replace(t_end=args.campaign_t_end)
    return at.Campaign(
        base,
        {"plant_params.m22": dist.Relative(0.2),
         "initial_error": dist.Uniform((0.0, 0.0, -0.5), (1.0, 1.0, 0.5))},
        n=args.runs,
        seed=1,
    )


def core_cost(campaign, k):
    """Mean seconds of the metrics-only call alone over the first k runs' scenarios."""
    scenarios = [campaign.scenario(i) for i in range(k)]
    t0 = time.perf_counter()
    for s in scenarios:
        _core.simulate_metrics(s.plant_params, s.path, s.controller, s.t_end, s.dt,
                               **s._kwargs())
    return (time.perf_counter() - t0) / k


def bench_executors(args):
    campaign = study(args)
    n, w = len(campaign), args.workers
    core = core_cost(campaign, min(n, 200))
    reference = None
    rows = {}

    def record(name, workers, fn):
        nonlocal reference
        load = loadavg()
        t0 = time.perf_counter()
        table = fn().table
        wall = time.perf_counter() - t0
        if reference is None:
            reference = table
        pdt.assert_frame_equal(table, reference, check_exact=True)
        print(f"  {name:<14} {wall:8.2f} s  {n / wall:8.1f} runs/s  load {load}", flush=True)
        rounds = rows[name]["rounds"] + 1 if name in rows else 1
        if name in rows and rows[name]["wall_s"] <= wall:
            rows[name]["rounds"] = rounds
            return
        rows[name] = {
            "workers": workers,
            "wall_s": wall,
            "runs_per_s": n / wall,
            "runs_per_s_per_core": n / wall / workers,
            "overhead_per_run_ms": 1e3 * (wall * workers / n - core),
            "load_before": load,
            "rounds": rounds,
        }

    executors = [
        ("serial", 1, {"executor": "serial"}),
        ("threads-1", 1, {"executor": "threads", "workers": 1}),
        (f"threads-{w}", w, {"executor": "threads", "workers": w}),
        (f"processes-{w}", w, {"executor": "processes", "workers": w}),
    ]
    dask_startup = None
    client = cluster = None
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        pass
    else:
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        client.wait_for_workers(w)
        dask_startup = time.perf_counter() - t0
        executors.append((f"dask-{w}", w, {"executor": "dask", "client": client}))
    try:
        for k in range(args.rounds):
            print(f" round {k + 1} of {args.rounds}", flush=True)
            for name, workers, kw in executors:
                record(name, workers, lambda kw=kw: campaign.run(progress=False, **kw))
    finally:
        if client is not None:
            client.close()
            cluster.close()
    one = rows["threads-1"]["wall_s"]
    for r in rows.values():
        r["speedup_vs_threads_1"] = one / r["wall_s"]
    out = {
        "campaign": (f"{n} runs of the paper circle, t_end={args.campaign_t_end} s, "
                     f"dt=0.1 s, m22 +-20 %, random initial errors, trajectories off"),
        "core_cost_per_run_ms": 1e3 * core,
        "executors": rows,
        "dask_cluster_startup_s": dask_startup,
    }
    if f"dask-{w}" in rows:
        out["dask_over_threads_wall"] = rows[f"dask-{w}"]["wall_s"] / rows[f"threads-{w}"]["wall_s"]
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--t-end", type=float, default=600.0)
    p.add_argument("--dt", type=float, default=0.1)
    p.add_argument("--runs", type=int, default=2000)
    p.add_argument("--campaign-t-end", type=float, default=60.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--rounds", type=int, default=3, help="interleaved rounds of executors")
    p.add_argument("--json", help="write the figures to this file")
    args = p.parse_args()

    print(f"machine: {os.cpu_count()} cores, load {loadavg()}, python "
          f"{platform.python_version()}", flush=True)
    one = bench_one_run(args)
    print(f"one run ({one['scenario']}), best / median [ms]:")
    for key in ("integration_alone_s", "metrics_only_s", "full_run_and_metrics_s"):
        t = one[key]
        print(f"  {key[:-2]:<24} {1e3 * t['best']:8.2f} {1e3 * t['median']:8.2f}")
    for key in ("metrics_only_over_integration", "full_run_and_metrics_over_integration"):
        print(f"  {key:<40} {one[key]['best']:.2f}x (best) {one[key]['median']:.2f}x (median)")
    print(f"executors ({args.runs} runs, {args.workers} workers):", flush=True)
    ex = bench_executors(args)
    print(f"  core cost per run: {ex['core_cost_per_run_ms']:.3f} ms")
    print(f"  {'executor':<14} {'wall s':>8} {'runs/s':>8} {'runs/s/core':>11} {'speedup':>8} "
          f"{'overhead ms/run':>16}")
    for name, r in ex["executors"].items():
        print(f"  {name:<14} {r['wall_s']:8.2f} {r['runs_per_s']:8.1f} "
              f"{r['runs_per_s_per_core']:11.1f} {r['speedup_vs_threads_1']:8.2f} "
              f"{r['overhead_per_run_ms']:16.3f}")
    if ex["dask_cluster_startup_s"] is not None:
        print("  dask LocalCluster start-up (excluded above): "
              f"{ex['dask_cluster_startup_s']:.2f} s;"
              f" dask / threads wall: {ex['dask_over_threads_wall']:.2f}")
    print(f"load after: {loadavg()}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"one_run": one, "executors": ex, "cores": os.cpu_count()}, fh, indent=2)


if __name__ == "__main__":
    main()
