"""Distributions for Monte Carlo campaigns (:class:`auvtrack.Campaign`).

Each distribution draws one value of a scenario field: a number, or a vector when its
arguments are vectors (``Uniform((0, 0, 0), (1, 1, 0.5))`` draws an ``initial_error``).
Values are drawn with a ``numpy.random.Generator`` the campaign seeds from the campaign
seed, the sample index and the field path only (docs/campaigns.md#reproducibility), so a
run's values never depend on the executor, the chunking or the order of the runs.

* :class:`Uniform` ``(low, high)``: uniform on [low, high).
* :class:`Normal` ``(mean, std)``.
* :class:`TruncatedNormal` ``(mean, std, low, high)``: the normal restricted to
  [low, high] (drawn by rejection).
* :class:`LogNormal` ``(mean, sigma)``: ``exp(N(mean, sigma))``, mean and standard
  deviation of the logarithm (numpy's convention; the median is ``exp(mean)``).
* :class:`Choice` ``(values, p=None)``: one of ``values`` (numbers, vectors, strings or
  any picklable object), with probabilities ``p`` (default equal).
* :class:`Relative` ``(fraction)``: uniform within +-fraction of the base scenario's value
  (``Relative(0.1)`` of m22 = 265 kg draws from [238.5, 291.5) kg); ``fraction`` a
  number or one per component of a vector field.

Bad arguments raise ValueError naming the argument.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Optional, Sequence

import numpy as np

__all__ = [
    "Distribution",
    "Uniform",
    "Normal",
    "TruncatedNormal",
    "LogNormal",
    "Choice",
    "Relative",
    "from_dict",
]


def _param(value: Any, name: str, positive: bool = False, nonnegative: bool = False) -> Any:
    """A finite number or a 1-D vector of finite numbers (as float / tuple of floats)."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a number or a vector of numbers, got {value!r}")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a number or a vector of numbers, got {value!r} ({exc})"
        ) from None
    if a.ndim > 1 or a.size == 0:
        raise ValueError(f"{name} must be a number or a non-empty 1-D vector, got {value!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and not np.all(a > 0):
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonnegative and not np.all(a >= 0):
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return float(a) if a.ndim == 0 else tuple(float(v) for v in a)


def _shape(cls: str, **values: Any) -> tuple:
    """The common shape of the arguments (a number broadcasts to a vector)."""
    shapes = {k: np.shape(v) for k, v in values.items()}
    lengths = {s for s in shapes.values() if s}
    if len(lengths) > 1:
        raise ValueError(f"{cls}: the vector arguments differ in length: {shapes}")
    return lengths.pop() if lengths else ()


def _out(a: np.ndarray) -> Any:
    """A draw as a float or a tuple of floats."""
    return float(a) if np.ndim(a) == 0 else tuple(float(v) for v in a)


class Distribution:
    """Base class: ``sample(rng, base)`` draws one value (``base`` is the base scenario's
    value of the field, used by :class:`Relative`); ``to_dict()`` / :func:`from_dict`
    round-trip the definition through JSON-able data."""

    _fields: Sequence[str] = ()

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng``; ``base`` is the base scenario's value of the field."""
        raise NotImplementedError

    def to_dict(self) -> Dict[str, Any]:
        """``{"type": <class name>, <argument>: <value>, ...}`` (:func:`from_dict`)."""
        return {"type": type(self).__name__, **{f: getattr(self, f) for f in self._fields}}

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.to_dict() == other.to_dict()  # type: ignore[union-attr]

    def __hash__(self) -> int:
        return hash(repr(self))

    def __repr__(self) -> str:
        args = ", ".join(f"{f}={getattr(self, f)!r}" for f in self._fields)
        return f"{type(self).__name__}({args})"


class Uniform(Distribution):
    """Uniform on [low, high) (numbers or vectors of one length); low < high."""

    _fields = ("low", "high")

    def __init__(self, low: Any, high: Any):
        self.low = _param(low, "low")
        self.high = _param(high, "high")
        self.shape = _shape("Uniform", low=self.low, high=self.high)
        if not np.all(np.asarray(self.low) < np.asarray(self.high)):
            raise ValueError(f"low must be < high, got low={low!r}, high={high!r}")

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng`` (``base``: the base scenario's value, unused here)."""
        return _out(rng.uniform(self.low, self.high, size=self.shape))


class Normal(Distribution):
    """Normal with mean ``mean`` and standard deviation ``std`` > 0."""

    _fields = ("mean", "std")

    def __init__(self, mean: Any, std: Any):
        self.mean = _param(mean, "mean")
        self.std = _param(std, "std", positive=True)
        self.shape = _shape("Normal", mean=self.mean, std=self.std)

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng`` (``base``: the base scenario's value, unused here)."""
        return _out(rng.normal(self.mean, self.std, size=self.shape))


#: The smallest probability of [low, high] under the untruncated normal: below it the
#: rejection sampler would be slow, and such a truncation is almost surely a mistake.
MIN_TRUNCATED_MASS = 1e-3


def _normal_cdf(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.vectorize(math.erf)(x / math.sqrt(2.0)))


class TruncatedNormal(Distribution):
    """The normal (mean, std > 0) restricted to [low, high], low < high, drawn by
    rejection; [low, high] must carry at least :data:`MIN_TRUNCATED_MASS` of the normal's
    probability (per component)."""

    _fields = ("mean", "std", "low", "high")

    def __init__(self, mean: Any, std: Any, low: Any, high: Any):
        self.mean = _param(mean, "mean")
        self.std = _param(std, "std", positive=True)
        self.low = _param(low, "low")
        self.high = _param(high, "high")
        self.shape = _shape(
            "TruncatedNormal", mean=self.mean, std=self.std, low=self.low, high=self.high
        )
        lo, hi = np.broadcast_to(self.low, self.shape), np.broadcast_to(self.high, self.shape)
        if not np.all(lo < hi):
            raise ValueError(f"low must be < high, got low={low!r}, high={high!r}")
        m, s = np.asarray(self.mean), np.asarray(self.std)
        mass = _normal_cdf((hi - m) / s) - _normal_cdf((lo - m) / s)
        if not np.all(mass >= MIN_TRUNCATED_MASS):
            raise ValueError(
                f"low, high: [{low!r}, {high!r}] holds a probability of {mass!r} of the normal "
                f"({mean!r}, {std!r}); at least {MIN_TRUNCATED_MASS} is needed"
            )

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng`` (``base`` unused)."""
        lo = np.broadcast_to(self.low, self.shape)
        hi = np.broadcast_to(self.high, self.shape)
        out = np.empty(self.shape)
        todo = np.ones(self.shape, dtype=bool)
        while np.any(todo):
            draw = rng.normal(self.mean, self.std, size=self.shape)
            ok = todo & (draw >= lo) & (draw <= hi)
            out[ok] = draw[ok]
            todo &= ~ok
        return _out(out)


class LogNormal(Distribution):
    """``exp(N(mean, sigma))``: ``mean`` and ``sigma`` > 0 of the logarithm (numpy's
    ``Generator.lognormal`` convention; the median is ``exp(mean)``)."""

    _fields = ("mean", "sigma")

    def __init__(self, mean: Any, sigma: Any):
        self.mean = _param(mean, "mean")
        self.sigma = _param(sigma, "sigma", positive=True)
        self.shape = _shape("LogNormal", mean=self.mean, sigma=self.sigma)

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng`` (``base``: the base scenario's value, unused here)."""
        return _out(rng.lognormal(self.mean, self.sigma, size=self.shape))


class Choice(Distribution):
    """One of ``values`` (a non-empty sequence), with probabilities ``p`` (one per value,
    >= 0, summing to 1; default equal)."""

    _fields = ("values", "p")

    def __init__(self, values: Sequence[Any], p: Optional[Sequence[float]] = None):
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
            raise ValueError(f"values must be a sequence, got {values!r}")
        self.values = list(values)
        if not self.values:
            raise ValueError("values must not be empty")
        if p is None:
            self.p = None
        else:
            probs = _param(p, "p", nonnegative=True)
            probs = (probs,) if isinstance(probs, float) else probs
            if len(probs) != len(self.values):
                raise ValueError(f"p must have one entry per value ({len(self.values)}), got {p!r}")
            if not math.isclose(sum(probs), 1.0, rel_tol=0.0, abs_tol=1e-9):
                raise ValueError(f"p must sum to 1, got {p!r} (sum {sum(probs)!r})")
            self.p = probs

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng`` (``base``: the base scenario's value, unused here)."""
        return self.values[int(rng.choice(len(self.values), p=self.p))]


class Relative(Distribution):
    """Uniform within +-``fraction`` of the base value: ``base * (1 + U(-f, f))``,
    ``fraction`` >= 0 a number or one per component of a vector field."""

    _fields = ("fraction",)

    def __init__(self, fraction: Any):
        self.fraction = _param(fraction, "fraction", nonnegative=True)

    def sample(self, rng: np.random.Generator, base: Any = None) -> Any:
        """One draw with ``rng`` around ``base``, the base scenario's value."""
        b = check_relative_base(self, base, "base")
        return _out(b * (1.0 + rng.uniform(-1.0, 1.0, size=b.shape) * np.asarray(self.fraction)))


def check_relative_base(dist: Relative, base: Any, name: str) -> np.ndarray:
    """The base value as a float array; ValueError naming ``name`` when it is not a number
    or vector of numbers matching the fraction."""
    problem = f"{name}: Relative needs a numeric base value, the base scenario has {base!r}"
    if base is None or isinstance(base, (str, bytes)):
        raise ValueError(problem)
    try:
        b = np.asarray(base, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(problem) from None
    if b.ndim > 1 or (np.ndim(dist.fraction) and np.shape(dist.fraction) != b.shape):
        raise ValueError(
            f"{name}: fraction {dist.fraction!r} does not match the base value {base!r}"
        )
    return b


_TYPES = {c.__name__: c for c in (Uniform, Normal, TruncatedNormal, LogNormal, Choice, Relative)}


def from_dict(data: Dict[str, Any]) -> Distribution:
    """The distribution :meth:`Distribution.to_dict` described."""
    data = dict(data)
    kind = data.pop("type", None)
    if kind not in _TYPES:
        raise ValueError(f"type must be one of {sorted(_TYPES)}, got {kind!r}")
    return _TYPES[kind](**data)
