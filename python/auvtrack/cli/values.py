"""The one validation path of every value the ``auvtrack`` commands read: numbers (option
values, ``NAME=VALUE`` assignments, ``--params`` TOML entries) and file names.

A number must be finite (``nan``, ``inf``, ``1e400`` and integers beyond the double range
are rejected) and satisfy the constraint of what it means (:data:`POSITIVE` for lengths,
times, tolerances, gains and limits). The argparse types :data:`FINITE` and
:data:`POSITIVE` make a bad option value a usage error (exit status 2) naming the option;
:meth:`Number.check` checks a value read from a TOML file and :func:`assignments` the
``NAME=VALUE`` items, each error naming where the value came from. What the library
checks beyond that (``m11 < m22``, ``u_R0 <= v_P``, a non-zero rate) it reports itself,
naming the parameter.
"""

from __future__ import annotations

import argparse
import math
from typing import Any, Callable, Dict, Optional, Sequence

from .common import UsageError


class BadValue(argparse.ArgumentTypeError):
    """A value that is not what its option means (argparse reports it as a usage error)."""


def shown(value: Any, limit: int = 40) -> str:
    """``value`` as an error message quotes it: ``repr``, shortened to ``limit``
    characters (a 400-digit number, a long string), always on one line."""
    text = repr(value) if isinstance(value, str) else str(value)
    if len(text) > limit:
        text = f"{text[: limit - 12]}...({len(text)} chars)"
    return text


class Number:
    """An argparse ``type``: a float that is finite and satisfies ``test`` (described by
    ``constraint``, e.g. ``"> 0"``). Text that is no number at all gives argparse's usual
    "invalid float value"; a number out of range gives :class:`BadValue`."""

    __name__ = "float"  # argparse: "invalid float value: 'abc'"

    def __init__(self, constraint: str = "", test: Callable[[float], bool] = lambda v: True):
        self.constraint = constraint
        self.test = test

    @property
    def description(self) -> str:
        """``a finite number`` or ``a finite number > 0``."""
        return "a finite number" + (f" {self.constraint}" if self.constraint else "")

    def check(self, value: Any) -> float:
        """``value`` (an int, a float) as a float if it is finite and meets the
        constraint; :class:`BadValue` otherwise (also for bools, strings and other types)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise BadValue(f"must be {self.description} (got {shown(value)})")
        try:
            number = float(value)
        except OverflowError:  # an int beyond the double range
            number = math.inf
        if not (math.isfinite(number) and self.test(number)):
            raise BadValue(f"must be {self.description} (got {shown(value)})")
        return number

    def __call__(self, text: str) -> float:
        number = float(text)  # ValueError: argparse's "invalid float value"
        if not (math.isfinite(number) and self.test(number)):
            raise BadValue(f"must be {self.description} (got {shown(text)})")
        return number

    def __repr__(self) -> str:
        return f"Number({self.description!r})"


#: Any finite number (angles, positions, initial errors, disturbances, parameters).
FINITE = Number()
#: A finite number > 0 (lengths, speeds, times, steps, tolerances, gains, force limits).
POSITIVE = Number("> 0", lambda v: v > 0.0)
#: A finite number >= 0 (a current's speed, a standard deviation, a lower bound).
NON_NEGATIVE = Number(">= 0", lambda v: v >= 0.0)


class Integer:
    """An argparse ``type``: a decimal integer in ``[low, high)`` (a seed). Text that is no
    integer gives argparse's usual "invalid int value"; one out of range gives
    :class:`BadValue`."""

    __name__ = "int"

    def __init__(self, low: int, high: int, shown_range: str):
        self.low, self.high, self.shown_range = low, high, shown_range

    def __call__(self, text: str) -> int:
        stripped = text.strip()
        if not stripped.lstrip("+-").isdigit() or len(stripped) > 100:
            raise ValueError(text)  # argparse: "invalid int value"
        number = int(stripped, 10)
        if not self.low <= number < self.high:
            raise BadValue(f"must be an integer in {self.shown_range} (got {shown(text)})")
        return number

    def __repr__(self) -> str:
        return f"Integer({self.shown_range!r})"


#: A random seed: an integer in [0, 2**64).
SEED = Integer(0, 1 << 64, "[0, 2**64)")


def assignments(items: Optional[Sequence[str]], option: str) -> Dict[str, float]:
    """``NAME=VALUE`` items (``--param``, ``--plant-param``, ``--set``) as a dict of finite
    numbers; :class:`UsageError` naming ``option`` and the name otherwise."""
    out: Dict[str, float] = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"{option} expects NAME=VALUE (got {shown(item)})")
        try:
            out[name] = FINITE(text)
        except ValueError:
            raise UsageError(f"{option} {name}: {shown(text.strip())} is not a number") from None
        except BadValue as exc:
            raise UsageError(f"{option} {name}: {exc}") from None
    return out


def file_name(text: str) -> str:
    """An argparse ``type`` for file and directory names: not empty, no NUL character."""
    if not text:
        raise BadValue("must not be empty")
    if "\0" in text:
        raise BadValue(f"must not contain a NUL character (got {shown(text)})")
    return text
