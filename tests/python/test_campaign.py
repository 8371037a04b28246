"""auvtrack.Campaign and auvtrack.dist: field paths, sampling, executors, storage, results."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pandas as pd
import pandas.testing as pdt
import pytest

import auvtrack as at
from auvtrack import dist

# 60 s of the paper scenario: long enough for the errors to settle into distinct values.
BASE = at.Scenario.paper().replace(t_end=60.0)


def mc_campaign(n=8, seed=3):
    return at.Campaign(
        BASE,
        {
            "plant_params.m22": dist.Relative(0.2),
            "initial_error": dist.Uniform((0.0, 0.0, -0.5), (1.0, 1.0, 0.5)),
            "controller.kp": [20.0, 30.0],
        },
        n=n,
        seed=seed,
    )


@pytest.fixture(scope="module")
def serial():
    campaign = mc_campaign()
    return campaign, campaign.run(executor="serial", progress=False)


# -- distributions -------------------------------------------------------------------------


def test_distributions_draw_within_their_support():
    rng = np.random.default_rng(0)
    u = [dist.Uniform(2.0, 3.0).sample(rng) for _ in range(200)]
    assert all(2.0 <= v < 3.0 for v in u)
    t = [dist.TruncatedNormal(0.0, 1.0, -0.5, 2.0).sample(rng) for _ in range(200)]
    assert all(-0.5 <= v <= 2.0 for v in t)
    assert all(v > 0 for v in (dist.LogNormal(0.0, 1.0).sample(rng) for _ in range(50)))
    r = [dist.Relative(0.1).sample(rng, 265.0) for _ in range(200)]
    assert all(238.5 <= v <= 291.5 for v in r)
    assert min(r) < 245 and max(r) > 285  # spread over the band, not a constant
    vec = dist.Uniform((0, 0, 0), (1, 2, 3)).sample(rng)
    assert len(vec) == 3 and 0 <= vec[2] < 3
    relvec = dist.Relative((0.0, 0.5)).sample(rng, (25.0, 25.0))
    assert relvec[0] == 25.0 and 12.5 <= relvec[1] <= 37.5
    values = [dist.Choice(["adams", "bdf"], p=[0.0, 1.0]).sample(rng) for _ in range(10)]
    assert values == ["bdf"] * 10
    n = [dist.Normal(10.0, 2.0).sample(rng) for _ in range(2000)]
    assert abs(np.mean(n) - 10.0) < 0.2 and abs(np.std(n) - 2.0) < 0.2  # 0.2 > 4 sigma


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: dist.Uniform(1.0, 1.0), "low"),
        (lambda: dist.Uniform("a", 1.0), "low"),
        (lambda: dist.Uniform((0, 0), (1, 1, 1)), "differ in length"),
        (lambda: dist.Normal(0.0, 0.0), "std"),
        (lambda: dist.Normal(math.nan, 1.0), "mean"),
        (lambda: dist.TruncatedNormal(0.0, 1.0, 2.0, 1.0), "low"),
        (lambda: dist.TruncatedNormal(0.0, 1.0, 10.0, 11.0), "low, high"),
        (lambda: dist.LogNormal(0.0, -1.0), "sigma"),
        (lambda: dist.Choice([]), "values"),
        (lambda: dist.Choice([1, 2], p=[0.5]), "p"),
        (lambda: dist.Choice([1, 2], p=[0.5, 0.6]), "p"),
        (lambda: dist.Relative(-0.1), "fraction"),
    ],
)
def test_bad_distribution_arguments_name_them(make, name):
    with pytest.raises(ValueError, match=name):
        make()


def test_distributions_round_trip_through_dicts():
    for d in (dist.Uniform(0, (1, 2)), dist.TruncatedNormal(1, 2, 0, 3), dist.Choice([1, 2])):
        assert dist.from_dict(json.loads(json.dumps(d.to_dict()))) == d


# -- definition ------------------------------------------------------------------------------


def test_field_paths_rebuild_the_objects():
    c = at.Campaign(BASE, {"plant_params.m22": [300.0], "path.radius": [12.0],
                           "controller.params.m11": [250.0], "initial_error.1": [2.0]})
    s = c.scenario(0)
    assert s.plant_params.m22 == 300.0 and s.plant_params.m11 == BASE.plant_params.m11
    assert s.path.radius == 12.0 and s.path.rate == BASE.path.rate
    assert s.controller.params.m11 == 250.0 and s.controller.kp == BASE.controller.kp
    assert s.initial_error == (0.5, 2.0, 1.0)
    # A grouped argument (the LOS gains) and a current's seed.
    los = BASE.replace(controller=at.LOSController(BASE.plant_params, BASE.path),
                       current=at.GaussMarkovCurrent(0.2, 0.1, 0.01, 0.01, 0.01, 0.01))
    c = at.Campaign(los, {"controller.kp_psi": [2.5], "current.seed": [7]})
    s = c.scenario(0)
    assert s.controller.gains["kp_psi"] == 2.5 and s.controller.gains["kd_psi"] == 2.4
    assert s.current.__getstate__()[-1] == 7


@pytest.mark.parametrize(
    "vary, message",
    [
        ({"plant_params.m99": [1.0]}, "plant_params.m99.*valid fields: m11, m22"),
        ({"nope": [1.0]}, "nope.*valid fields: plant_params, path"),
        ({"current.speed": [0.1]}, "current.speed: current: it is None"),
        ({"t_end": 60.0}, r"vary\['t_end'\] must be a list"),
        ({"t_end": []}, "at least one value"),
        ({"plant_params.m22": [-1.0]}, "run 0: plant_params.m22 = -1.0"),
        # a value of the wrong type for a compiled constructor: a ValueError as well
        ({"plant_params.m22": ["a", "b"]}, "run 0: plant_params.m22 = 'a': m22: must be a number"),
        ({"path.radius": [[1.0, 2.0]]},
         r"run 0: path.radius = \(1.0, 2.0\): radius: must be a number"),
        ({"current": dist.Relative(0.1)}, "Relative needs a numeric base"),
    ],
)
def test_bad_vary_names_the_path(vary, message):
    with pytest.raises(ValueError, match=message):
        at.Campaign(BASE, vary, n=2 if any(isinstance(v, dist.Distribution)
                                          for v in vary.values()) else None)


def test_n_is_needed_with_distributions_only():
    with pytest.raises(ValueError, match="n: the number of samples"):
        at.Campaign(BASE, {"path.radius": dist.Uniform(9, 11)})
    with pytest.raises(ValueError, match="n: given"):
        at.Campaign(BASE, {"path.radius": [9.0, 11.0]}, n=3)
    with pytest.raises(ValueError, match="n must be"):
        at.Campaign(BASE, {"path.radius": dist.Uniform(9, 11)}, n=0)


def test_grid_is_the_cartesian_product_times_n():
    c = at.Campaign(BASE, {"path.radius": [9.0, 11.0], "controller.kd": [4.0, 5.0, 6.0],
                           "plant_params.m11": dist.Relative(0.1)}, n=2)
    assert len(c) == 12
    first = [(c.values(i)["path.radius"], c.values(i)["controller.kd"]) for i in range(0, 12, 2)]
    assert first == [(9.0, 4.0), (9.0, 5.0), (9.0, 6.0), (11.0, 4.0), (11.0, 5.0), (11.0, 6.0)]
    # Every grid point sees the same two samples (common random numbers).
    m11 = [c.values(i)["plant_params.m11"] for i in range(12)]
    assert m11[0::2] == [m11[0]] * 6 and m11[1::2] == [m11[1]] * 6 and m11[0] != m11[1]


def test_samples_depend_on_seed_and_index_only():
    small, large = mc_campaign(n=10), mc_campaign(n=20)
    # Without a grid run i is sample i: n=20 starts with the n=10 runs.
    a = at.Campaign(BASE, {"plant_params.m22": dist.Normal(265.0, 10.0)}, n=10, seed=5)
    b = at.Campaign(BASE, {"plant_params.m22": dist.Normal(265.0, 10.0),
                           "path.radius": dist.Uniform(9.0, 11.0)}, n=20, seed=5)
    assert [a.values(i)["plant_params.m22"] for i in range(10)] == [
        b.values(i)["plant_params.m22"] for i in range(10)]
    assert a.values(3) != at.Campaign(BASE, {"plant_params.m22": dist.Normal(265.0, 10.0)},
                                      n=10, seed=6).values(3)
    # With a grid: sample j of each grid point is the same in both campaigns.
    for j in range(10):
        assert small.values(j) == large.values(j)
        assert small.values(10 + j) == large.values(20 + j)


def test_campaign_pickles_and_round_trips_through_json():
    c = mc_campaign()
    assert pickle.loads(pickle.dumps(c)).values(5) == c.values(5)
    again = at.Campaign.from_dict(json.loads(json.dumps(c.to_dict())))
    assert again.base == c.base and len(again) == len(c)
    assert [again.values(i) for i in range(len(c))] == [c.values(i) for i in range(len(c))]
    # The base scenario is stored field by field: its numbers readable as they are, each
    # model as its repr beside its pickle.
    base = c.to_dict()["base"]["scenario"]
    assert base["t_end"] == 60.0 and base["initial_error"] == [0.5, 1.0, 1.0]
    assert base["controller"]["repr"] == repr(BASE.controller)


def test_resume_a_folder_with_the_base_as_one_pickle(tmp_path):
    pytest.importorskip("pyarrow")
    from auvtrack.campaign import _storage

    c = at.Campaign(BASE, {"controller.kp": [20.0, 30.0, 40.0]})
    out = tmp_path / "study"
    first = c.run(out=out, chunk_size=2, progress=False)
    definition = _storage.read_definition(out)
    definition["base"] = _storage.encode(BASE)  # how an earlier version stored it
    _storage.write_definition(out, definition)
    (out / "runs" / "runs-00000002-1.parquet").unlink()
    resumed = c.run(out=out, resume=True, progress=False)
    pdt.assert_frame_equal(resumed.table, first.table, check_exact=True)


# -- results ---------------------------------------------------------------------------------


def test_table_columns(serial):
    campaign, result = serial
    t = result.table
    assert list(t["run"]) == list(range(16))
    varied = ["plant_params.m22", "initial_error[0]", "initial_error[1]", "initial_error[2]",
              "controller.kp"]
    assert list(t.columns) == ["run", *varied, *at.METRIC_UNITS, "status", "message"]
    assert set(t["status"]) == {"ok"} and set(t["message"]) == {""}
    assert t.loc[3, "initial_error[1]"] == campaign.values(3)["initial_error"][1]
    assert result.trajectories is None and result.complete


def test_a_row_equals_the_metrics_of_the_scenario_run_alone(serial):
    campaign, result = serial
    for i in (0, 7, 13):
        alone = at.metrics(campaign.scenario(i).run())
        row = result.table.loc[i, list(at.METRIC_UNITS)]
        assert list(row) == pytest.approx(list(alone.values()), rel=0, abs=0, nan_ok=True)
        assert result.scenario(i) == campaign.scenario(i)


@pytest.mark.parametrize(
    "executor, workers, chunk_size",
    [("threads", 1, None), ("threads", 2, 3), ("threads", 3, 1), ("processes", 2, 5),
     ("processes", 1, 16)],
)
def test_every_executor_gives_the_same_table(serial, executor, workers, chunk_size):
    campaign, result = serial
    other = campaign.run(executor=executor, workers=workers, chunk_size=chunk_size,
                         progress=False)
    pdt.assert_frame_equal(other.table, result.table, check_exact=True)


def test_dask_local_cluster_gives_the_same_table(serial):
    pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    campaign, result = serial
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        other = campaign.run(executor="dask", client=client, chunk_size=3, progress=False)
    pdt.assert_frame_equal(other.table, result.table, check_exact=True)
    # Without a client the run starts (and closes) its own LocalCluster.
    small = at.Campaign(BASE, {"controller.kp": [20.0, 30.0]})
    own = small.run(executor="dask", workers=2, progress=False)
    pdt.assert_frame_equal(own.table, small.run(executor="serial", progress=False).table,
                           check_exact=True)


def test_failures_are_rows():
    # A small figure-eight driven fast is infeasible after about 0.54 s; tolerances far
    # below double precision make CVODE give up (the base atol of 1e-40 alone does not).
    c = at.Campaign(
        BASE.replace(t_end=20.0, atol=1e-40),
        {"path": [at.Circle(radius=10.0, rate=0.01), at.FigureEight(amplitude=1.0, rate=1.0)],
         "rtol": [1e-8, 1e-30]},
    )
    result = c.run(executor="threads", workers=2, progress=False)
    t = result.table
    # (the solver gives up at t = 0, before the figure-eight becomes infeasible)
    assert list(t["status"]) == ["ok", "solver_error", "infeasible", "solver_error"]
    assert t.loc[2, "message"].startswith("InfeasibleReferenceError: ")
    assert t.loc[1, "message"].startswith("SolverError: ")
    assert t.loc[0, "message"] == "" and math.isfinite(t.loc[0, "e_p_rms"])
    assert t.loc[1:, list(at.METRIC_UNITS)].isna().all().all()
    assert t.loc[0, "path"].startswith("Circle(") and len(result.failures()) == 3


# Metrics-only chunks go to the C++ batch runner in one call; with trajectories each run
# is run and reduced to its metrics alone.
@pytest.mark.parametrize("runner, trajectories_dt", [("_metrics_batch", None),
                                                      ("metrics", 20.0)])
def test_a_bug_propagates(monkeypatch, runner, trajectories_dt):
    c = at.Campaign(BASE, {"controller.kp": [20.0, 30.0]})

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(at.campaign._campaign, runner, broken)
    with pytest.raises(ZeroDivisionError, match="a bug"):
        c.run(executor="threads", workers=2, trajectories_dt=trajectories_dt, progress=False)


def test_a_bad_sampled_value_names_the_run_and_path():
    # A value the vehicle rejects (checked when the run is set up, not when the campaign
    # is defined) aborts the campaign with the message Campaign.scenario(1) raises.
    c = at.Campaign(BASE, {"plant_params.m22": [30.0, -1.0]})
    with pytest.raises(ValueError, match=r"run 1: plant_params.m22 = -1.0"):
        c.run(executor="threads", workers=2, progress=False)
    # The same for a sampled value of the wrong type (a string among the numbers): with the
    # first seed whose run 0 draws the number (the definition sets up run 0 as a check).
    vary = {"plant_params.m22": dist.Choice([30.0, "heavy"])}
    for seed in range(50):
        try:
            c = at.Campaign(BASE, vary, n=8, seed=seed)
            break
        except ValueError as error:
            assert str(error) == (
                "run 0: plant_params.m22 = 'heavy': m22: must be a number, got 'heavy'"
            )
    bad = next(i for i in range(len(c)) if c.values(i)["plant_params.m22"] == "heavy")
    with pytest.raises(ValueError, match=rf"run {bad}: plant_params.m22 = 'heavy': m22: must be"):
        c.scenario(bad)
    with pytest.raises(ValueError, match=r"plant_params.m22 = 'heavy': m22: must be a number"):
        c.run(executor="threads", workers=2, progress=False)


def test_trajectories_on_a_coarser_grid():
    pytest.importorskip("xarray")
    c = at.Campaign(BASE, {"controller.kp": [20.0, 30.0]})
    result = c.run(executor="serial", trajectories_dt=2.0, progress=False)
    ds = result.trajectories
    assert ds.sizes == {"run": 2, "time": 31}
    alone = c.scenario(1).run()
    np.testing.assert_array_equal(ds["time"].values, alone.t[::20])
    np.testing.assert_array_equal(ds["y_e"].sel(run=1).values, alone.y_e[::20])
    fig = result.envelope("y_e")
    assert len(fig.axes[0].lines) == 3


def test_plots_return_figures(serial):
    _, result = serial
    assert len(result.hist("e_p_rms").axes) == 1
    fig = result.scatter("e_p_rms")
    assert [ax.get_xlabel() for ax in fig.axes][:2] == ["plant_params.m22", "initial_error[0]"]
    with pytest.raises(ValueError, match="metric"):
        result.hist("nope")


# -- storage ---------------------------------------------------------------------------------


def test_storage_and_load(serial, tmp_path):
    pytest.importorskip("pyarrow")
    pytest.importorskip("zarr")
    campaign, result = serial
    out = tmp_path / "study"
    stored = campaign.run(executor="threads", workers=2, out=out, chunk_size=5,
                          trajectories_dt=5.0, progress=False)
    pdt.assert_frame_equal(stored.table, result.table, check_exact=True)
    assert sorted(p.name for p in (out / "runs").iterdir()) == [
        "runs-00000000-5.parquet", "runs-00000005-5.parquet", "runs-00000010-5.parquet",
        "runs-00000015-1.parquet"]
    loaded = at.Campaign.load(out)
    pdt.assert_frame_equal(loaded.table, result.table, check_exact=True)
    assert loaded.complete and loaded.campaign.values(9) == campaign.values(9)
    assert loaded.trajectories.sizes == {"run": 16, "time": 13}
    with pytest.raises(ValueError, match="already holds a campaign"):
        campaign.run(out=out, progress=False)
    with pytest.raises(ValueError, match="holds another campaign"):
        mc_campaign(seed=4).run(out=out, resume=True, progress=False)


def test_resume_a_partial_folder(serial, tmp_path):
    pytest.importorskip("pyarrow")
    campaign, result = serial
    out = tmp_path / "study"
    campaign.run(executor="serial", out=out, chunk_size=4, progress=False)
    # A partial campaign: two chunks lost, and a half-written temporary file.
    (out / "runs" / "runs-00000004-4.parquet").unlink()
    (out / "runs" / "runs-00000012-4.parquet").unlink()
    (out / "runs" / ".tmp-1-runs-00000004-4.parquet").write_bytes(b"PAR1 half")
    partial = at.Campaign.load(out)
    assert partial.missing == [4, 5, 6, 7, 12, 13, 14, 15] and not partial.complete
    pdt.assert_frame_equal(partial.table, result.table[~result.table["run"].isin(
        partial.missing)].reset_index(drop=True), check_exact=True)
    resumed = partial.campaign.run(executor="threads", workers=2, out=out, resume=True,
                                   chunk_size=3, progress=False)
    pdt.assert_frame_equal(resumed.table, result.table, check_exact=True)
    assert not any(p.name.startswith(".tmp-") for p in (out / "runs").iterdir())


def test_storage_without_pyarrow_names_the_extra(monkeypatch, tmp_path):
    import builtins

    real = builtins.__import__

    def no_pyarrow(name, *args, **kwargs):
        if name.startswith("pyarrow"):
            raise ImportError("No module named 'pyarrow'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    monkeypatch.setattr("importlib.import_module", lambda name: no_pyarrow(name))
    c = at.Campaign(BASE, {"controller.kp": [20.0]})
    with pytest.raises(ImportError, match=r"auvtrack\[campaign\]"):
        c.run(out=tmp_path / "x", progress=False)


def test_bad_run_arguments():
    c = at.Campaign(BASE, {"controller.kp": [20.0]})
    for kwargs, name in [({"executor": "gpu"}, "executor"), ({"workers": 0}, "workers"),
                         ({"chunk_size": 0}, "chunk_size"), ({"trajectories_dt": -1.0},
                         "trajectories_dt"), ({"resume": True}, "resume"),
                         ({"client": object()}, "client")]:
        with pytest.raises(ValueError, match=name):
            c.run(progress=False, **kwargs)


def test_empty_table_has_the_columns():
    c = at.Campaign(BASE, {"controller.kp": [20.0]})
    assert isinstance(c._empty_table(), pd.DataFrame)
    assert list(c._empty_table().columns)[:2] == ["run", "controller.kp"]
