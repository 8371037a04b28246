"""Campaign definition, execution and results (docs/campaigns.md)."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
import os
import signal
import threading
import time
import zlib
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from ..dist import Distribution, Relative, check_relative_base
from ..dist import from_dict as dist_from_dict
from ..result import METRIC_UNITS, SIGNALS
from ..result import metrics as _stored_metrics
from ..scenario import Scenario
from . import _storage
from ._fields import get_field, replaced_fields, set_field

__all__ = ["Campaign", "CampaignResult", "STATUSES", "EXECUTORS"]

#: The status of a run: it finished, its reference was infeasible, or the solver failed.
STATUSES = ("ok", "infeasible", "solver_error")
EXECUTORS = ("serial", "threads", "processes", "dask")
#: The signals a campaign's trajectories hold (every closed-loop signal but the time).
TRAJECTORY_SIGNALS = tuple(s for s in SIGNALS if s != "t")
FORMAT_VERSION = 1


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as Python floats / tuples (what the constructors take)."""
    if isinstance(value, np.ndarray):
        return tuple(_plain(v) for v in value.tolist()) if value.ndim else value.item()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list):
        return tuple(_plain(v) for v in value)
    return value


def _axis(path: str, values: Any) -> List[Any]:
    if isinstance(values, np.ndarray):
        values = list(values)
    items = [_plain(v) for v in values]
    if not items:
        raise ValueError(f"vary[{path!r}]: a grid axis needs at least one value")
    return items


def _stream(seed: int, sample: int, path: str) -> np.random.Generator:
    """The generator of one field of one sample: a function of (seed, sample, path) only."""
    return np.random.default_rng([seed, sample, zlib.crc32(path.encode())])


class Campaign:
    """Many runs of one base :class:`~auvtrack.Scenario` with some fields varied.

    ``vary`` maps dotted scenario field paths (``"plant_params.m22"``,
    ``"initial_error"``, ``"initial_error.1"``, ``"current.speed"``, ``"controller.kp"``,
    ``"controller.params.m11"``, ``"path.radius"``, ``"t_end"``, ...) to a list (a grid
    axis; several lists form the cartesian product, the first axis slowest) or an
    :mod:`auvtrack.dist` distribution. ``n`` is the number of Monte Carlo samples (needed
    when there is a distribution, not allowed without one); with both there are
    ``grid points x n`` runs, run ``i`` being sample ``i % n`` of grid point ``i // n``.
    Sample ``j``'s value of a field is drawn by ``numpy.random.default_rng([seed, j,
    crc32(path)])``: it depends on (seed, j, field) only, so a campaign with ``n=20``
    starts with the runs of the one with ``n=10``, every grid point sees the same samples
    (common random numbers), and adding a field leaves the others' draws unchanged.

    ``window`` and ``band`` are passed to :func:`auvtrack.metrics` for every run.
    Raises ValueError naming the argument or the field path (with the valid fields).
    """

    def __init__(
        self,
        base: Scenario,
        vary: Mapping[str, Any],
        n: Optional[int] = None,
        seed: int = 0,
        *,
        window: Optional[Tuple[float, float]] = None,
        band: Any = 0.01,
    ):
        if not isinstance(base, Scenario):
            raise ValueError(f"base must be an auvtrack.Scenario, got {base!r}")
        if not isinstance(vary, Mapping):
            raise ValueError(f"vary must be a mapping of field paths, got {vary!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        self.base = base
        self.seed = int(seed)
        self.window = None if window is None else tuple(float(w) for w in window)
        self.band = band
        self.grid: Dict[str, List[Any]] = {}
        self.distributions: Dict[str, Distribution] = {}
        self.vary: Dict[str, Any] = {}
        for path, spec in vary.items():
            if not isinstance(path, str) or not path:
                raise ValueError(f"vary: field paths are non-empty strings, got {path!r}")
            base_value = get_field(base, path)  # ValueError naming path and valid fields
            if isinstance(spec, Distribution):
                if isinstance(spec, Relative):
                    check_relative_base(spec, base_value, f"vary[{path!r}]")
                self.distributions[path] = spec
                self.vary[path] = spec
            elif isinstance(spec, (list, tuple, range, np.ndarray)):
                self.grid[path] = _axis(path, spec)
                self.vary[path] = self.grid[path]
            else:
                raise ValueError(
                    f"vary[{path!r}] must be a list (a grid axis) or an auvtrack.dist "
                    f"distribution, got {spec!r}"
                )
        if self.distributions and n is None:
            raise ValueError("n: the number of samples is needed with distributions in vary")
        if n is not None:
            if not self.distributions:
                raise ValueError(f"n: given ({n!r}) but vary holds no distribution")
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise ValueError(f"n must be an integer >= 1, got {n!r}")
        self.n = None if n is None else int(n)
        self._base_values = {p: get_field(base, p) for p in self.vary}
        self._grid_size = math.prod(len(v) for v in self.grid.values())
        self.scenario(0)  # every path and value type checked once, now

    # -- definition ---------------------------------------------------------------------

    def __len__(self) -> int:
        return self._grid_size * (self.n or 1)

    def __repr__(self) -> str:
        return f"<Campaign: {len(self)} runs, vary {list(self.vary)}, n={self.n}, seed={self.seed}>"

    def _index(self, i: int) -> int:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < len(self):
            raise ValueError(f"run must be an integer in [0, {len(self)}), got {i!r}")
        return int(i)

    def values(self, i: int) -> Dict[str, Any]:
        """The varied values of run ``i`` (field path -> value), in ``vary`` order."""
        i = self._index(i)
        per_point = self.n or 1
        point, sample = divmod(i, per_point)
        grid_values: Dict[str, Any] = {}
        for path in reversed(list(self.grid)):  # the last axis fastest, as in the product
            axis = self.grid[path]
            point, k = divmod(point, len(axis))
            grid_values[path] = axis[k]
        out = {}
        for path in self.vary:
            if path in self.grid:
                out[path] = grid_values[path]
            else:
                rng = _stream(self.seed, sample, path)
                out[path] = self.distributions[path].sample(rng, self._base_values[path])
        return out

    def scenario(self, i: int) -> Scenario:
        """The Scenario of run ``i`` (run it alone with ``.run()``)."""
        return self._build(i, self.values(i))

    def _build(self, i: int, values: Mapping[str, Any]) -> Scenario:
        scenario = self.base
        for path, value in values.items():
            try:
                scenario = set_field(scenario, path, value)
            except ValueError as exc:
                raise ValueError(f"run {i}: {path} = {value!r}: {exc}") from None
        return scenario

    def _batch_run(self, values: Mapping[str, Any]) -> Any:
        """The metrics-only run of these values for the C++ batch runner: the scenario's
        fields with the values set, not built into a Scenario (the run checks them)."""
        fields = replaced_fields(self.base, values)
        return _core._batch_run(
            *(fields[k] for k in _POSITIONAL),
            **{k: fields[k] for k in self.base._kwargs()},
            window=self.window,
            band=self.band,
        )

    def columns(self, i: int = 0) -> Dict[str, Any]:
        """Run ``i``'s varied values as table columns: a vector field one column per
        component, ``"<path>[k]"``; a value that is neither a number nor a string its
        repr."""
        return _columns(self.values(i))

    def to_dict(self) -> Dict[str, Any]:
        """The definition as JSON-able data (``campaign.json``; :meth:`from_dict`)."""
        vary = {}
        for path, spec in self.vary.items():
            if isinstance(spec, Distribution):
                vary[path] = {"distribution": _storage.encode(spec.to_dict())}
            else:
                vary[path] = {"grid": _storage.encode(spec)}
        return {
            "format": FORMAT_VERSION,
            "base": _encode_base(self.base),
            "vary": vary,
            "n": self.n,
            "seed": self.seed,
            "window": _storage.encode(self.window),
            "band": _storage.encode(self.band),
            "runs": len(self),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Campaign:
        """The campaign :meth:`to_dict` described (``campaign.json``)."""
        vary: Dict[str, Any] = {}
        for path, spec in data["vary"].items():
            if "distribution" in spec:
                vary[path] = dist_from_dict(_storage.decode(spec["distribution"]))
            else:
                vary[path] = _storage.decode(spec["grid"])
        window = _storage.decode(data.get("window"))
        return cls(
            _decode_base(data["base"]),
            vary,
            n=data.get("n"),
            seed=data.get("seed", 0),
            window=None if window is None else tuple(window),
            band=_storage.decode(data.get("band", 0.01)),
        )

    @classmethod
    def load(cls, out: Any) -> CampaignResult:
        """The campaign stored in folder ``out``, finished or partial: a
        :class:`CampaignResult` of the stored rows (``.missing`` the runs not stored yet,
        ``.campaign`` the Campaign, to ``run(out=out, resume=True)``)."""
        out = Path(out)
        data = _storage.read_definition(out)
        campaign = cls.from_dict(data)
        table = _storage.read_rows(out)
        if table is None:
            table = campaign._empty_table()
        done = list(table["run"])
        trajectories = None
        if data.get("trajectories_dt") is not None and done:
            trajectories = _storage.read_trajectories(out, done)
        return CampaignResult(campaign, table, trajectories)

    # -- execution ----------------------------------------------------------------------

    def run(
        self,
        executor: str = "threads",
        workers: Optional[int] = None,
        out: Any = None,
        chunk_size: Optional[int] = None,
        trajectories_dt: Optional[float] = None,
        progress: bool = True,
        client: Any = None,
        resume: bool = False,
    ) -> CampaignResult:
        """Run every run (or, with ``resume``, those ``out`` does not hold yet).

        ``executor``: ``"serial"``, ``"threads"`` (default; the simulations release the
        GIL), ``"processes"`` or ``"dask"`` (``client`` a ``dask.distributed.Client``;
        without one a LocalCluster of ``workers`` processes is started for the call and
        closed after). ``workers`` defaults to the cores. Runs go to workers in chunks of
        ``chunk_size`` runs. ``out``: a folder for ``campaign.json``, the rows
        (``runs/*.parquet``) and the trajectories (``trajectories/*.zarr``), written as
        chunks complete (needs the ``campaign`` extra). ``trajectories_dt`` [s]: keep every
        signal on the grid ``t0 + k * trajectories_dt`` (an xarray Dataset, dims run x
        time); None keeps none. A run whose reference is infeasible or whose solver fails
        is a row with that status and the message; any other error propagates. Ctrl-C
        stops after the chunks in flight, which are kept. Returns every row (with
        ``resume``, the stored ones and the new ones)."""
        if executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
        if workers is None:
            workers = _cores()
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        if trajectories_dt is not None:
            trajectories_dt = float(trajectories_dt)
            if not (math.isfinite(trajectories_dt) and trajectories_dt > 0):
                raise ValueError(f"trajectories_dt must be > 0, got {trajectories_dt!r}")
            _storage.need("xarray")
        if client is not None and executor != "dask":
            raise ValueError(f"client: only for executor='dask', got executor={executor!r}")
        todo = list(range(len(self)))
        stored = None
        if out is not None:
            out = Path(out)
            _storage.need("pyarrow")
            stored = self._prepare(out, trajectories_dt, resume)
            if stored is not None:
                done = set(int(r) for r in stored["run"])
                todo = [i for i in todo if i not in done]
        elif resume:
            raise ValueError("resume: needs out, the folder of the campaign to complete")
        if chunk_size is None:
            chunk_size = max(1, min(64, math.ceil(len(todo) / (4 * workers)))) if todo else 1
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
        chunks = [todo[k : k + chunk_size] for k in range(0, len(todo), chunk_size)]

        tables: List[Any] = []
        datasets: List[Any] = []

        def collect(runs: List[int], table: Any, traj: Any) -> None:
            ds = None if traj is None else _dataset(runs, *traj)
            if out is not None:
                _storage.write_chunk(out, runs, table, ds)
            else:
                tables.append(table)
                if ds is not None:
                    datasets.append(ds)

        with _Progress(len(todo), progress) as bar:

            def done(runs: List[int], result: Tuple[List[Dict[str, Any]], Any]) -> None:
                collect(runs, *result)
                bar.update(len(runs), int((result[0]["status"] != "ok").sum()))

            _execute(self, chunks, executor, workers, client, trajectories_dt, done)

        if out is not None:
            return Campaign.load(out)
        import pandas as pd

        table = pd.concat(tables, ignore_index=True) if tables else self._empty_table()
        table = table.sort_values("run", kind="stable").reset_index(drop=True)
        trajectories = None
        if datasets:
            xr = _storage.need("xarray")
            trajectories = xr.concat(datasets, dim="run", join="outer").sortby("run")
        return CampaignResult(self, table, trajectories)

    def _prepare(self, out: Path, trajectories_dt: Optional[float], resume: bool) -> Any:
        definition = {**self.to_dict(), "trajectories_dt": trajectories_dt}
        if (out / _storage.DEFINITION).exists():
            if not resume:
                raise ValueError(
                    f"out: {out} already holds a campaign; pass resume=True to complete it "
                    "or choose another folder"
                )
            old = _storage.read_definition(out)
            # (a folder of an earlier version holds the base scenario as one pickle)
            old["base"] = _encode_base(_decode_base(old["base"]))
            if old != definition:
                raise ValueError(
                    f"out: {out} holds another campaign (its {_storage.DEFINITION} differs "
                    "from this one's definition or trajectories_dt)"
                )
            _storage.clean_temporaries(out)
            return _storage.read_rows(out)
        _storage.write_definition(out, definition)
        return None

    def _column_names(self) -> List[str]:
        names: Dict[str, None] = {}
        for path, spec in self.vary.items():
            samples = spec if path in self.grid else [self.values(0)[path]]
            for value in samples:
                names.update(dict.fromkeys(_columns({path: value})))
        return list(names)

    def _names(self) -> List[str]:
        return ["run", *self._column_names(), *METRIC_UNITS, "status", "message"]

    def _empty_table(self) -> Any:
        import pandas as pd

        return pd.DataFrame(columns=self._names())

    def _table(
        self,
        runs: Sequence[int],
        inputs: List[Dict[str, Any]],
        values: np.ndarray,
        status: List[str],
        message: List[str],
    ) -> Any:
        """The rows of a chunk: run ids, each run's varied-value columns, its metrics
        (``values``, runs x METRIC_UNITS), status and message."""
        import pandas as pd

        names = self._names()
        parts = [
            pd.DataFrame({"run": np.asarray(runs, dtype=np.int64)}),
            pd.DataFrame(inputs) if any(inputs) else None,
            pd.DataFrame(values, columns=list(METRIC_UNITS)),
            pd.DataFrame({"status": status, "message": message}),
        ]
        table = pd.concat([p for p in parts if p is not None], axis=1)
        for name in names:
            if name not in table:
                table[name] = math.nan
        return table[names + [c for c in table.columns if c not in names]]


def _encode_base(base: Scenario) -> Any:
    """The base scenario in campaign.json: field by field, so that a reader sees the
    numbers (t_end, dt, initial_error, tolerances) as they are and each model object as
    its repr beside its pickle."""
    if type(base) is not Scenario:
        return _storage.encode(base)
    return {"scenario": {name: _storage.encode(getattr(base, name)) for name in _SCENARIO_FIELDS}}


def _decode_base(data: Any) -> Scenario:
    if isinstance(data, dict) and "scenario" in data:
        return Scenario(**{k: _storage.decode(v) for k, v in data["scenario"].items()})
    return _storage.decode(data)


_SCENARIO_FIELDS = tuple(f.name for f in dataclasses.fields(Scenario))


def _cores() -> int:
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _columns(values: Mapping[str, Any]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for path, value in values.items():
        if isinstance(value, tuple) and all(isinstance(v, (int, float)) for v in value):
            for k, v in enumerate(value):
                out[f"{path}[{k}]"] = float(v)
        elif isinstance(value, bool) or value is None:
            out[path] = str(value)
        elif isinstance(value, (int, float, str)):
            out[path] = value
        else:
            out[path] = repr(value)
    return out


def _status(exc: BaseException) -> Optional[str]:
    if isinstance(exc, _core.InfeasibleReferenceError):
        return "infeasible"
    if isinstance(exc, _core.SolverError):
        return "solver_error"
    return None


def _run_one(
    campaign: Campaign, i: int, trajectories_dt: Optional[float]
) -> Tuple[Dict[str, Any], Any]:
    """One run's row (and its signals on the trajectory grid, or None)."""
    values = campaign.values(i)
    row: Dict[str, Any] = {"run": i, **_columns(values)}
    row.update(dict.fromkeys(METRIC_UNITS, math.nan))
    result = None
    try:
        scenario = campaign._build(i, values)
        if trajectories_dt is None:
            # Metrics only: computed while integrating, no output arrays.
            row.update(metrics(scenario, window=campaign.window, band=campaign.band))
        else:
            result = scenario.run()
            row.update(metrics(result, window=campaign.window, band=campaign.band))
        row.update(status="ok", message="")
    except (_core.InfeasibleReferenceError, _core.SolverError) as exc:
        row.update(status=_status(exc), message=f"{type(exc).__name__}: {exc}")
        result = None
    traj = None
    if trajectories_dt is not None:
        traj = _resample(result, campaign.base, trajectories_dt)
    return row, traj


def metrics(run: Any, window: Any, band: Any) -> Dict[str, float]:
    """The metrics of a run: auvtrack.metrics of a stored SimulationResult, or of a
    Scenario run metrics-only (computed while it integrates, no output arrays; the same
    numbers, bit for bit, as auvtrack.metrics(scenario.run()))."""
    if not isinstance(run, Scenario):
        return _stored_metrics(run, window=window, band=band)
    return _core.simulate_metrics(
        run.plant_params,
        run.path,
        run.controller,
        run.t_end,
        run.dt,
        **run._kwargs(),
        window=window,
        band=band,
    )


def _resample(result: Any, base: Scenario, tdt: float) -> Tuple[np.ndarray, np.ndarray]:
    """The signals on ``t0 + k * tdt`` within the run (NaN for a failed run)."""
    if result is None:
        return np.array([base.t0]), np.full((len(TRAJECTORY_SIGNALS), 1), np.nan)
    t = result.t
    k = np.arange(int(math.floor((t[-1] - t[0]) / tdt * (1 + 1e-12))) + 1)
    grid = t[0] + k * tdt
    data = np.array([np.interp(grid, t, getattr(result, s)) for s in TRAJECTORY_SIGNALS])
    return grid, data


#: The positional arguments of a closed-loop run, the Scenario fields of those names.
_POSITIONAL = ("plant_params", "path", "controller", "t_end", "dt")
_METRIC_KEYS = tuple(METRIC_UNITS)


def _metrics_batch(runs: List[Any], interruptible: bool) -> Tuple[np.ndarray, List[str], List[str]]:
    """The metrics-only runs of a chunk in one C++ call (GIL released for all of them)."""
    return _core._run_batch(runs, 1, interruptible)


def _run_chunk(
    campaign: Campaign, runs: Sequence[int], trajectories_dt: Optional[float]
) -> Tuple[Any, Any]:
    """A chunk of runs: their table rows (a DataFrame), and their trajectories (times,
    arrays) or None.

    Metrics-only, the chunk's runs are sampled and set up first, then run by the C++ batch
    runner in one call that holds no GIL. A run whose set-up or run fails otherwise than
    as a row (a bad value, a bug in a user callback) is run again alone the one-run way,
    so that it raises the error it raises alone (ValueError naming the path and value)."""
    inputs: List[Dict[str, Any]] = []
    values = np.full((len(runs), len(_METRIC_KEYS)), math.nan)
    status = [""] * len(runs)
    message = [""] * len(runs)
    trajs: List[Any] = []
    again: List[int] = []
    if trajectories_dt is None:
        batch, where = [], []
        for j, i in enumerate(runs):
            v = campaign.values(i)
            inputs.append(_columns(v))
            try:
                batch.append(campaign._batch_run(v))
                where.append(j)
            except Exception:
                again.append(j)
        if batch:
            interruptible = threading.current_thread() is threading.main_thread()
            out, st, msg = _metrics_batch(batch, interruptible)
            for k, j in enumerate(where):
                if st[k] in STATUSES:
                    values[j], status[j], message[j] = out[k], st[k], msg[k]
                else:
                    again.append(j)
    else:
        inputs = [{}] * len(runs)
        again = list(range(len(runs)))
    for j in sorted(again):
        row, traj = _run_one(campaign, runs[j], trajectories_dt)
        inputs[j] = {k: row[k] for k in row if k not in _ROW_KEYS}
        values[j] = [row[k] for k in _METRIC_KEYS]
        status[j], message[j] = row["status"], row["message"]
        trajs.append(traj)
    table = campaign._table(runs, inputs, values, status, message)
    return table, (None if trajectories_dt is None else (trajs,))


_ROW_KEYS = frozenset(("run", *_METRIC_KEYS, "status", "message"))


def _dataset(runs: Sequence[int], trajs: List[Tuple[np.ndarray, np.ndarray]]) -> Any:
    xr = _storage.need("xarray")
    longest = max(trajs, key=lambda tr: len(tr[0]))[0]
    data = np.full((len(TRAJECTORY_SIGNALS), len(runs), len(longest)), np.nan)
    for j, (t, values) in enumerate(trajs):
        data[:, j, : len(t)] = values
    return xr.Dataset(
        {s: (("run", "time"), data[k]) for k, s in enumerate(TRAJECTORY_SIGNALS)},
        coords={"run": np.asarray(runs, dtype=np.int64), "time": longest},
    )


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: Chunks submitted per worker at a time: enough to keep every worker busy while the
#: finished ones are stored, few enough that results never pile up unstored.
_WINDOW_PER_WORKER = 2


class _Interrupts:
    """While a campaign runs in the main thread, the first SIGINT (Ctrl-C) only asks it to
    stop: no new chunk starts, the chunks in flight finish and are kept, then
    KeyboardInterrupt is raised. A second SIGINT raises KeyboardInterrupt at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        self._installed = False

    def _handler(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> _Interrupts:
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            self._previous = signal.signal(signal.SIGINT, self._handler)
            self._installed = True
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)

    def check(self) -> None:
        if self.requested:
            raise KeyboardInterrupt


def _drain(
    chunks: List[List[int]],
    window: int,
    submit: Callable[[List[int]], Any],
    interrupts: _Interrupts,
    done: Callable[[List[int], Any], None],
    cancel: Callable[[List[Any]], None],
) -> None:
    """Submit the chunks, at most ``window`` in flight, and hand each finished one to
    ``done`` (stored before the next is submitted, so finished results never pile up in
    memory when storing is slower than running). On a stop request submit no more,
    cancel the ones not started, finish the others, then raise KeyboardInterrupt."""
    queue = iter(chunks)
    futures: Dict[Any, List[int]] = {}

    def top_up() -> None:
        while len(futures) < window:
            runs = next(queue, None)
            if runs is None:
                return
            futures[submit(runs)] = runs

    top_up()
    # concurrent.futures: block until one finishes (waking this thread every 5 ms took the
    # GIL from the workers' Python part of each run); other futures (Dask's): poll.
    blocking = all(isinstance(f, cf.Future) for f in futures)
    try:
        while futures:
            if interrupts.requested:
                pending = list(futures)
                cancel(pending)
                interrupts.requested = False  # a second Ctrl-C now raises at once
                for future in pending:
                    runs = futures.pop(future)
                    if not future.cancelled():
                        done(runs, future.result())
                raise KeyboardInterrupt
            finished = [f for f in futures if f.done()]
            if not finished:
                if blocking:
                    cf.wait(list(futures), timeout=0.1, return_when=cf.FIRST_COMPLETED)
                else:
                    time.sleep(0.005)
            for future in finished:
                # Dropped once handled: a finished chunk's rows do not stay in memory.
                done(futures.pop(future), future.result())
            del finished
            if not interrupts.requested:
                top_up()
    except BaseException:
        cancel(list(futures))
        raise


def _execute(
    campaign: Campaign,
    chunks: List[List[int]],
    executor: str,
    workers: int,
    client: Any,
    trajectories_dt: Optional[float],
    done: Callable[[List[int], Any], None],
) -> None:
    """Run the chunks, calling ``done(runs, result)`` in this thread as each completes."""
    if not chunks:
        return
    with _Interrupts() as interrupts:
        if executor == "serial":
            for runs in chunks:
                done(runs, _run_chunk(campaign, runs, trajectories_dt))
                interrupts.check()
        elif executor == "dask":
            _execute_dask(campaign, chunks, workers, client, trajectories_dt, done, interrupts)
        else:
            if executor == "threads":
                pool: cf.Executor = cf.ThreadPoolExecutor(max_workers=workers)
            else:
                pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
            with pool:
                _drain(
                    chunks,
                    _WINDOW_PER_WORKER * workers,
                    lambda runs: pool.submit(_run_chunk, campaign, runs, trajectories_dt),
                    interrupts,
                    done,
                    lambda fs: [f.cancel() for f in fs],
                )
        interrupts.check()  # a stop asked for while the last chunks were being stored


def _execute_dask(
    campaign: Campaign,
    chunks: List[List[int]],
    workers: int,
    client: Any,
    trajectories_dt: Optional[float],
    done: Callable[[List[int], Any], None],
    interrupts: _Interrupts,
) -> None:
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(
            f"executor='dask' needs dask.distributed: pip install 'auvtrack[dask]' ({exc})"
        ) from None
    own = None
    if client is None:
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        own = (cluster, distributed.Client(cluster))
        client = own[1]
    try:
        scattered = client.scatter(campaign, broadcast=True)
        # A Dask future counts as cancelled only once the scheduler says so; the ones not
        # yet running are dropped with it.
        # the window follows the cluster's size (a client's cluster may be far larger than
        # the local worker count)
        slots = max(workers, sum(client.nthreads().values()))
        _drain(
            chunks,
            _WINDOW_PER_WORKER * slots,
            lambda runs: client.submit(_run_chunk, scattered, runs, trajectories_dt, pure=False),
            interrupts,
            done,
            lambda fs: client.cancel([f for f in fs if not f.done()]),
        )
    finally:
        if own is not None:
            own[1].close()
            own[0].close()


class _Progress:
    """A tqdm bar (runs done, failures, rate, ETA) when tqdm is installed and wanted."""

    def __init__(self, total: int, enabled: bool):
        self.bar = None
        self.failures = 0
        if enabled and total:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, unit="run", desc="campaign")

    def update(self, runs: int, failures: int) -> None:
        if self.bar is not None:
            self.failures += failures
            self.bar.set_postfix(failed=self.failures, refresh=False)
            self.bar.update(runs)

    def __enter__(self) -> _Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.close()


class CampaignResult:
    """The rows of a campaign (:attr:`table`, one per run, sorted by run: ``run``, the
    varied values, every metric key of :data:`auvtrack.METRIC_UNITS`, ``status`` in
    ``"ok"``, ``"infeasible"``, ``"solver_error"``, and ``message``), its
    :attr:`trajectories` (an xarray Dataset, dims run x time, or None) and the
    :attr:`campaign`. :attr:`missing` lists the runs not (yet) in the table."""

    def __init__(self, campaign: Campaign, table: Any, trajectories: Any = None):
        self.campaign = campaign
        self.table = table
        self.trajectories = trajectories
        present = set(int(r) for r in table["run"])
        self.missing = [i for i in range(len(campaign)) if i not in present]

    @property
    def complete(self) -> bool:
        """Whether every run of the campaign is in the table."""
        return not self.missing

    def scenario(self, i: int) -> Scenario:
        """The Scenario of run ``i`` (to re-run it alone)."""
        return self.campaign.scenario(i)

    def failures(self) -> Any:
        """The rows whose status is not ``"ok"``."""
        return self.table[self.table["status"] != "ok"]

    def __repr__(self) -> str:
        ok = int((self.table["status"] == "ok").sum())
        return (
            f"<CampaignResult: {len(self.table)} of {len(self.campaign)} runs, {ok} ok, "
            f"{len(self.table) - ok} failed>"
        )

    def _inputs(self) -> List[str]:
        return [c for c in self.campaign._column_names() if c in self.table]

    def hist(self, metric: str, bins: int = 30) -> Any:
        """A histogram of a metric over the successful runs (a matplotlib Figure)."""
        from ..plot import plt

        unit = _metric_unit(metric)
        fig, ax = plt.subplots(figsize=(6, 4))
        ok = self.table[self.table["status"] == "ok"]
        ax.hist(ok[metric].astype(float).dropna(), bins=bins)
        ax.set_xlabel(f"{metric} [{unit}]")
        ax.set_ylabel("runs")
        ax.set_title(f"{metric}: {len(ok)} runs")
        fig.tight_layout()
        return fig

    def scatter(self, metric: str, against: Optional[Iterable[str]] = None) -> Any:
        """A metric against each varied input column (default all numeric ones), one
        panel each (a matplotlib Figure)."""
        from ..plot import plt

        unit = _metric_unit(metric)
        inputs = (
            list(against)
            if against is not None
            else [c for c in self._inputs() if np.issubdtype(self.table[c].dtype, np.number)]
        )
        unknown = [c for c in inputs if c not in self.table]
        if unknown or not inputs:
            raise ValueError(f"against: no such varied columns {unknown}; valid: {self._inputs()}")
        fig, axes = plt.subplots(1, len(inputs), figsize=(4 * len(inputs), 3.5), squeeze=False)
        ok = self.table[self.table["status"] == "ok"]
        for ax, col in zip(axes[0], inputs):
            ax.plot(ok[col], ok[metric].astype(float), ".")
            ax.set_xlabel(col)
            ax.set_ylabel(f"{metric} [{unit}]")
        fig.tight_layout()
        return fig

    def envelope(self, signal_name: str, percentiles: Sequence[float] = (5, 50, 95)) -> Any:
        """Percentiles of a signal over the runs at each time (needs trajectories; a
        matplotlib Figure)."""
        if self.trajectories is None:
            raise ValueError("envelope: the campaign was run without trajectories_dt")
        if signal_name not in self.trajectories:
            raise ValueError(
                f"signal_name must be one of {list(TRAJECTORY_SIGNALS)}, got {signal_name!r}"
            )
        from ..plot import plt
        from ..result import UNITS

        fig, ax = plt.subplots(figsize=(7, 4))
        values = self.trajectories[signal_name].values
        t = self.trajectories["time"].values
        for q, line in zip(percentiles, np.nanpercentile(values, percentiles, axis=0)):
            ax.plot(t, line, label=f"{q:g} %")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{signal_name} [{UNITS.get(signal_name, '')}]")
        ax.legend()
        fig.tight_layout()
        return fig


def _metric_unit(metric: str) -> str:
    if metric not in METRIC_UNITS:
        raise ValueError(f"metric must be a key of auvtrack.METRIC_UNITS, got {metric!r}")
    return METRIC_UNITS[metric]
