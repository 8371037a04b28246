"""Results of auvtrack simulations: plain objects holding numpy arrays.

* :class:`SimulationResult` -- returned by :func:`auvtrack.simulate` and
  :meth:`auvtrack.Scenario.run`: one array per closed-loop signal (:data:`SIGNALS`) on the
  output grid, the reference on the same grid (:attr:`SimulationResult.reference`) and the
  solver statistics (:attr:`SimulationResult.stats`).
* :class:`ReferenceTrajectory` -- the reference signals (:data:`REFERENCE_SIGNALS`) as
  arrays: :meth:`auvtrack.ReferenceGenerator.sample` and ``SimulationResult.reference``.
* :class:`Trajectory` -- an open-loop run, :meth:`auvtrack.Vehicle.simulate`.
* :func:`metrics` (also :meth:`SimulationResult.metrics`) -- the tracking metrics of a
  run as a flat dict ``{"<signal>_<statistic>": float}``, computed by the C++ metrics
  accumulator on the result's arrays (the same code that accumulates them while a C++
  simulation runs); keys and units :data:`METRIC_UNITS`, definitions in
  docs/guidance.md#metrics.

The signal names and their units come from the compiled core (the C++ tables that fill
the arrays), so they cannot drift from what the simulator produces. Units are SI; angles
in rad; ``psi`` and the reference ``psi`` are continuous (never wrapped), ``psi_e`` is
wrapped to (-pi, pi].
"""

from __future__ import annotations

import functools
from typing import Any, Dict, Mapping, Optional, Tuple, Union

import numpy as np

from . import _core

__all__ = [
    "SIGNALS",
    "REFERENCE_SIGNALS",
    "STATE_SIGNALS",
    "ERROR_SIGNALS",
    "UNITS",
    "SimulationResult",
    "ReferenceTrajectory",
    "Trajectory",
    "METRIC_SIGNALS",
    "METRIC_UNITS",
    "metrics",
]

#: Closed-loop signals of a :class:`SimulationResult`, in order:
#: ``t`` [s]; state ``x, y`` [m], ``psi`` [rad], ``u, v`` [m/s], ``r`` [rad/s];
#: forces ``F_u`` [N], ``F_r`` [N m]; errors ``x_e, y_e, psi_e, u_e, v_e, r_e`` (paper
#: eq. 25: state minus reference); disturbance ``X_ext, Y_ext`` [N], ``N_ext`` [N m];
#: velocities relative to the water ``u_r, v_r`` [m/s] and the current the plant feels
#: ``V_cx, V_cy`` [m/s] (docs/theory.md#ocean-current; x, y, psi, u, v, r are over ground).
SIGNALS: Tuple[str, ...] = tuple(_core.SIGNALS)

#: Fields of a reference point / :class:`ReferenceTrajectory`, in order: ``t``; path
#: ``x, y, x_dot, y_dot, x_ddot, y_ddot``; reference heading and body velocities
#: ``psi, u, v, r`` and their rates ``u_dot, v_dot, r_dot``; side-slip ``gamma,
#: gamma_dot``; path direction ``beta``; path speed and turn rate ``v_P, v_P_dot, omega,
#: omega_dot``; open-loop forces ``F_u`` [N], ``F_r`` [N m] (the paper's F_uR, F_rR); the
#: known current ``V_cx, V_cy`` [m/s] and its rate ``V_cx_dot, V_cy_dot`` [m/s^2] (0 when
#: none is known).
REFERENCE_SIGNALS: Tuple[str, ...] = tuple(_core.REFERENCE_SIGNALS)

#: The attributes a SimulationResult of simulate() computes when first read.
_LAZY_NAMES = frozenset(SIGNALS) | {"reference"}

#: The vehicle state (x, y, psi, u, v, r) and the tracking errors, as named in SIGNALS.
STATE_SIGNALS: Tuple[str, ...] = ("x", "y", "psi", "u", "v", "r")
ERROR_SIGNALS: Tuple[str, ...] = ("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")

#: SI unit of every name in SIGNALS and REFERENCE_SIGNALS (e.g. ``UNITS["F_r"] == "N m"``).
UNITS: Dict[str, str] = {**dict(_core.REFERENCE_UNITS), **dict(_core.SIGNAL_UNITS)}


def _arrays(values: Mapping[str, Any], names: Tuple[str, ...], what: str) -> Dict[str, np.ndarray]:
    missing = [n for n in names if n not in values]
    extra = [n for n in values if n not in names]
    if missing or extra:
        raise ValueError(f"{what}: missing signals {missing}, unknown signals {extra}")
    out = {n: np.asarray(values[n], dtype=float) for n in names}
    n0 = out[names[0]].shape
    for name, a in out.items():
        if a.ndim != 1 or a.shape != n0:
            raise ValueError(f"{what}: signal {name!r} has shape {a.shape}, expected {n0}")
    return out


class ReferenceTrajectory:
    """The reference signals on a time grid, one numpy array per field of
    :data:`REFERENCE_SIGNALS` (``t, x, y, x_dot, ..., psi, u, v, r, ..., gamma, ...,
    F_u, F_r``), as attributes. SI units (see :data:`UNITS`)."""

    def __init__(self, **arrays: Any) -> None:
        for name, values in _arrays(arrays, REFERENCE_SIGNALS, "ReferenceTrajectory").items():
            setattr(self, name, values)

    def __len__(self) -> int:
        return len(self.t)

    def as_dict(self) -> Dict[str, np.ndarray]:
        """The arrays as ``{name: array}`` in :data:`REFERENCE_SIGNALS` order."""
        return {name: getattr(self, name) for name in REFERENCE_SIGNALS}

    def __repr__(self) -> str:
        return _grid_repr("ReferenceTrajectory", self.t)


def _calls_python(models: Any) -> bool:
    """Whether a run's models (path, controller, disturbance, currents) include code
    written in Python: a callable, a CustomPath or CustomCurrent, a Disturbance with a
    callable part, or an instance of a Python subclass of a compiled model."""
    for obj in models:
        if obj is None or isinstance(obj, (int, float, str, bytes, np.ndarray)):
            continue
        if isinstance(obj, (tuple, list)):
            if _calls_python(obj):
                return True
            continue
        if isinstance(obj, (_core.CustomPath, _core.CustomCurrent)):
            return True
        if isinstance(obj, _core.Disturbance):
            if _calls_python((obj.body, obj.inertial)):
                return True
            continue
        if type(obj) not in _compiled_types() or callable(obj):
            return True
    return False


@functools.cache
def _compiled_types() -> frozenset:
    """The classes of the compiled module (their instances run no Python code)."""
    return frozenset(v for v in vars(_core).values() if isinstance(v, type))


class SimulationResult:
    """A closed-loop simulation on its output grid.

    Attributes (numpy arrays of equal length, SI units, see :data:`UNITS`; from
    :func:`simulate` they are views into the run's blocks, ``np.array(res.x)`` copies: the
    time, state, relative velocities and controller states are stored while it
    integrates, the other signals and ``reference`` are computed from them, once, when
    one of them is first read; until then the result holds the run's path, controller,
    disturbance and currents. A run that called Python code (a Python controller, a
    callable disturbance or current, a CustomPath) has them computed before
    :func:`simulate` returns, so an error that code raises there is raised by
    :func:`simulate`):

    * ``t`` [s]; state ``x, y`` [m], ``psi`` [rad, continuous], ``u, v`` [m/s], ``r``
      [rad/s]; controller output ``F_u`` [N], ``F_r`` [N m];
    * errors ``x_e, y_e`` [m], ``psi_e`` [rad, wrapped to (-pi, pi]], ``u_e, v_e``
      [m/s], ``r_e`` [rad/s] (state minus reference, paper eq. 25);
    * disturbance ``X_ext, Y_ext`` [N], ``N_ext`` [N m] acting on the plant;
    * ``reference``: a :class:`ReferenceTrajectory` on the same grid (``reference.u`` is
      u_R, ``reference.F_u`` is F_uR, ...);
    * ``controller_state``: the controller's internal states on the same grid,
      ``{name: array}`` in the order of ``controller.state_names`` (e.g. ``tau``,
      ``psi_f``, ... of an :class:`auvtrack.LOSController`; empty for a stateless
      controller);
    * ``theta_hat``: the parameter estimates of an
      :class:`auvtrack.AdaptiveInverseDynamicsController` on the same grid, ``{name:
      array}`` in the order of its ``theta_names`` (the rows of ``controller_state`` that
      are estimates; empty for other controllers);
    * ``stats``: solver counters (``steps``, ``rhs_evaluations``, ``error_test_failures``,
      ``nonlinear_iterations``, ``nonlinear_failures``, ``jacobian_evaluations``,
      ``linear_solver_setups``, ``restarts``, ``last_step`` [s]).

    The names are :data:`SIGNALS`; ``state`` and ``errors`` stack them as (N, 6) arrays.

    What :meth:`metrics` needs of the run, set by :func:`simulate`: the controller's
    ``lookahead`` (its look-ahead distance L [m]; None for a controller without one) and
    its actuator limits ``F_u_max`` [N], ``F_r_max`` [N m] (None: unlimited), and the
    ``path`` of the run when it has a closest point (its closest point gives
    ``path_error``; a :class:`auvtrack.CustomPath` has none, so :func:`simulate` does not
    keep it, nor its callable). They default to None.
    """

    lookahead: Optional[float] = None
    F_u_max: Optional[float] = None
    F_r_max: Optional[float] = None
    path: Optional[Any] = None
    #: The names of the controller states that are parameter estimates (theta_hat).
    theta_names: Tuple[str, ...] = ()

    def __init__(
        self,
        signals: Mapping[str, Any],
        reference: Any,
        stats: Mapping[str, Any],
        controller_state: Mapping[str, Any] = None,
        *,
        lookahead: Optional[float] = None,
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
        path: Optional[Any] = None,
        theta_names: Optional[Tuple[str, ...]] = None,
    ):
        for name, values in _arrays(signals, SIGNALS, "SimulationResult").items():
            setattr(self, name, values)
        if not isinstance(reference, ReferenceTrajectory):
            reference = ReferenceTrajectory(**reference)
        if len(reference) != len(self.t):
            raise ValueError("SimulationResult: the reference is not on the result's grid")
        self.reference = reference
        self.stats = dict(stats)
        # Set only when given: results built without them (and older pickles) read the
        # class defaults.
        for name, value in (("lookahead", lookahead), ("F_u_max", F_u_max), ("F_r_max", F_r_max)):
            if value is not None:
                setattr(self, name, float(value))
        if path is not None:
            if not isinstance(path, _core.Path):
                raise ValueError(f"SimulationResult: path must be a Path, got {path!r}")
            self.path = path
        self.controller_state: Dict[str, np.ndarray] = {}
        for name, values in (controller_state or {}).items():
            a = np.asarray(values, dtype=float)
            if a.shape != self.t.shape:
                raise ValueError(
                    f"SimulationResult: controller state {name!r} has shape {a.shape}, "
                    f"expected {self.t.shape}"
                )
            self.controller_state[name] = a
        if theta_names:
            missing = [n for n in theta_names if n not in self.controller_state]
            if missing:
                raise ValueError(
                    f"SimulationResult: theta_names {missing} are not controller states"
                )
            self.theta_names = tuple(str(n) for n in theta_names)

    @classmethod
    def _from_run(
        cls,
        signals: Mapping[str, np.ndarray],
        derived: Any,
        stats: Mapping[str, Any],
        controller_state: Mapping[str, np.ndarray],
        **meta: Any,
    ) -> SimulationResult:
        """The result of :func:`auvtrack.simulate`: the stored signals (the time, the state,
        the relative velocities: float arrays on the grid), the controller states, and
        ``derived``, the compiled object that computes every other signal and the reference
        once, the first time one of them is read (``derived.signals()``). The other
        arguments as for the constructor."""
        self = cls.__new__(cls)
        self.__dict__.update(signals)
        self._derived = derived
        self.stats = dict(stats)
        self.controller_state = dict(controller_state)
        for name in ("lookahead", "F_u_max", "F_r_max"):
            if meta.get(name) is not None:
                setattr(self, name, float(meta[name]))
        if meta.get("path") is not None:
            self.path = meta["path"]
        if meta.get("theta_names"):
            self.theta_names = tuple(str(n) for n in meta["theta_names"])
        if _calls_python(meta.get("models", ())):
            # Python code may answer differently later (state it reads can change after
            # the run): the signals are computed now, from the code the run called.
            self._computed(derived)
        return self

    def __getattr__(self, name: str) -> Any:
        # Only called for a missing attribute: a derived signal not computed yet.
        if name in _LAZY_NAMES:
            derived = self.__dict__.get("_derived")
            if derived is not None:
                self._computed(derived)
                return self.__dict__[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def _computed(self, derived: Any) -> None:
        # derived.signals() computes once (thread-safe) and returns the same arrays to every
        # caller, so concurrent first reads set the same values. A signal the caller
        # assigned before the first read is theirs: it is not replaced.
        for name, values in derived.signals().items():
            self.__dict__.setdefault(name, values)
        self.__dict__.pop("_derived", None)

    def __getstate__(self) -> Dict[str, Any]:
        derived = self.__dict__.get("_derived")
        if derived is not None:
            self._computed(derived)
        return dict(self.__dict__)

    def __setstate__(self, state: Mapping[str, Any]) -> None:
        self.__dict__.update(state)

    @property
    def theta_hat(self) -> Dict[str, np.ndarray]:
        """The parameter estimates ``{name: array}`` (``theta_names`` order; empty unless
        the controller is an :class:`auvtrack.AdaptiveInverseDynamicsController`)."""
        return {name: self.controller_state[name] for name in self.theta_names}

    def __len__(self) -> int:
        return len(self.t)

    @property
    def state(self) -> np.ndarray:
        """(N, 6) array of (x, y, psi, u, v, r)."""
        return np.column_stack([getattr(self, n) for n in STATE_SIGNALS])

    @property
    def errors(self) -> np.ndarray:
        """(N, 6) array of (x_e, y_e, psi_e, u_e, v_e, r_e)."""
        return np.column_stack([getattr(self, n) for n in ERROR_SIGNALS])

    def as_dict(self) -> Dict[str, np.ndarray]:
        """The closed-loop signals as ``{name: array}`` in :data:`SIGNALS` order."""
        return {name: getattr(self, name) for name in SIGNALS}

    def columns(self) -> Dict[str, np.ndarray]:
        """Every signal as ``{column name: array}``: the closed-loop signals under their
        attribute names (:data:`SIGNALS`), then the reference fields with the suffix
        ``_R`` (``x_R, ..., psi_R, u_R, ..., F_u_R, F_r_R``; ``t`` not repeated), then
        the controller's internal states under their names (:attr:`controller_state`:
        ``tau, psi_f, ...`` of an LOSController; none for a stateless controller). The
        naming of :meth:`to_csv`, :meth:`to_dataframe` and the ``auvtrack`` CLI."""
        from .tables import result_columns

        return result_columns(self)

    def to_csv(self, path: Any) -> None:
        """Write :meth:`columns` as CSV (a header row, then one row per output time, 17
        significant digits: reading back gives the same doubles). ``path``: a file name
        or an open text file."""
        from .tables import write_csv

        write_csv(path, self.columns())

    def to_dataframe(self) -> Any:
        """:meth:`columns` as a ``pandas.DataFrame`` (one column per signal, ``t`` a
        column). pandas is optional: ImportError with an explanation if it is missing."""
        from .tables import to_dataframe

        return to_dataframe(self.columns())

    def metrics(
        self,
        window: Optional[Tuple[float, float]] = None,
        band: Union[float, Mapping[str, float]] = 0.01,
        lookahead: Optional[float] = None,
    ) -> Dict[str, float]:
        """The tracking metrics of this run as a flat dict: :func:`auvtrack.metrics`
        (keys ``<signal>_<statistic>``, units :data:`auvtrack.METRIC_UNITS`,
        docs/guidance.md#metrics)."""
        return metrics(self, window=window, band=band, lookahead=lookahead)

    def plot(self, kind: str = "overview", **kwargs: Any) -> Any:
        """A matplotlib Figure of this run (``auvtrack.plot.plot``): ``kind`` one of
        ``"overview"`` (default), ``"track"``, ``"errors"``, ``"F_u"``, ``"F_r"``, ``"u"``,
        ``"v"``, ``"r"``, ``"x_e"``, ``"y_e"``, ``"psi_e"``, ``"u_e"``, ``"v_e"``,
        ``"r_e"``; keyword arguments go to the figure function (``t_max``, ``title``)."""
        from . import plot

        return plot.plot(self, kind, **kwargs)

    def __repr__(self) -> str:
        return _grid_repr("SimulationResult", self.t, self.stats)


class Trajectory:
    """An open-loop run (:meth:`auvtrack.Vehicle.simulate`).

    Attributes: ``t`` [s] (N,), ``state`` (N, 6) = (x, y, psi, u, v, r), the columns
    ``x, y`` [m], ``psi`` [rad], ``u, v`` [m/s], ``r`` [rad/s] as (N,) arrays, and
    ``stats`` (``steps``, ``rhs_evaluations``).
    """

    def __init__(self, t: Any, state: Any, stats: Mapping[str, Any]):
        self.t = np.asarray(t, dtype=float)
        self.state = np.asarray(state, dtype=float)
        if self.state.shape != (len(self.t), 6):
            raise ValueError(
                f"Trajectory: state has shape {self.state.shape}, expected ({len(self.t)}, 6)"
            )
        for i, name in enumerate(STATE_SIGNALS):
            setattr(self, name, self.state[:, i])
        self.stats = dict(stats)

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return _grid_repr("Trajectory", self.t, self.stats)


def _grid_repr(cls: str, t: np.ndarray, stats: Mapping[str, Any] = None) -> str:
    span = f"t={t[0]:g}..{t[-1]:g} s" if len(t) else "empty"
    extra = ""
    if stats:
        extra = f", steps={stats.get('steps')}, rhs_evaluations={stats.get('rhs_evaluations')}"
    return f"<{cls}: {len(t)} points, {span}{extra}>"


#: The error signals of the metrics, in key order: ``e_p, e_L, along_track, cross_track,
#: path_error, psi_e``.
METRIC_SIGNALS: Tuple[str, ...] = tuple(_core.METRIC_SIGNALS)

#: SI unit of every metric key, in key order (e.g. ``METRIC_UNITS["e_p_iae"] == "m s"``,
#: ``"psi_e_rms": "rad"``, ``"F_r_sq_int": "N^2 m^2 s"``, ``"F_u_saturated_fraction": "1"``).
METRIC_UNITS: Dict[str, str] = dict(_core.METRIC_UNITS)

#: The look-ahead distance L [m] of e_L for a controller without one.
DEFAULT_LOOKAHEAD = 1.0


def metrics(
    result: Any,
    window: Optional[Tuple[float, float]] = None,
    band: Union[float, Mapping[str, float]] = 0.01,
    lookahead: Optional[float] = None,
) -> Dict[str, float]:
    """The tracking metrics of a :class:`~auvtrack.SimulationResult` as a flat dict.

    ``window``: ``None`` (the whole run) or ``(t_a, t_b)`` [s] with ``t_a < t_b`` inside
    the run; a window end between two output points takes the signals' linear
    interpolation there. ``band``: the settling band, one number [m for distances, rad for
    ``psi_e``] for every signal or a dict ``{signal: band}`` for some of them (the others
    keep 0.01). ``lookahead``: L [m] of ``e_L``; default the controller's (the result's
    ``lookahead``), else 1 m (a controller without a look-ahead point, such as
    :class:`auvtrack.PaperInverseDynamicsController` or :class:`auvtrack.LOSController`).
    The saturation level of the effort metrics is the controller's limits (the result's
    ``F_u_max``, ``F_r_max``). ``path_error`` is the signed distance to the result's
    ``path`` by its closest point, tracked from each output point to the next; its keys are
    NaN when the result has no path or the path has no closest point (a
    :class:`auvtrack.CustomPath`).

    Keys ``<signal>_<statistic>`` in :data:`METRIC_UNITS` order; ``*_settling`` is the
    time [s] from which on the value stays inside the band, NaN when it never does.
    Raises ValueError naming ``window``, ``band`` or ``lookahead``.
    """
    if lookahead is None:
        lookahead = getattr(result, "lookahead", None)
        if lookahead is None:
            lookahead = DEFAULT_LOOKAHEAD
    return _core.result_metrics(
        result,
        window=window,
        band=band,
        lookahead=lookahead,
        F_u_max=getattr(result, "F_u_max", None),
        F_r_max=getattr(result, "F_r_max", None),
        path=getattr(result, "path", None),
    )
