"""Tabular views of simulation results: column names, units, CSV and pandas.

One naming rule everywhere (``SimulationResult.to_csv``, ``auvtrack simulate --out``,
``auvtrack reference``, ``auvtrack paper``'s ``paper.csv``):

* closed-loop signals keep their Python attribute names: ``t, x, y, psi, u, v, r, F_u,
  F_r``, the errors ``x_e, y_e, psi_e, u_e, v_e, r_e``, the disturbance ``X_ext, Y_ext,
  N_ext``, the relative velocities ``u_r, v_r`` and the current ``V_cx, V_cy``;
* a controller's internal states (``result.controller_state``) keep their names, after
  the reference columns: ``tau, psi_f, r_f, r_f_dot, z_psi, z_u`` and ``y_int`` (ILOS) or
  ``beta_hat`` (ALOS) of an ``LOSController``; a stateless controller adds none;
* reference signals (``result.reference.<name>`` or a ``ReferenceGenerator`` sample) get
  an ``_R`` suffix: ``x_R, y_R, psi_R, u_R, v_R, r_R, F_u_R, F_r_R, gamma_R, v_P_R, ...``
  (the reference time is the same ``t`` and is not repeated);
* several runs in one table are told apart by a prefix: ``lookahead.x``, ``paper.F_u``.

``psi`` and ``psi_R`` are continuous (never wrapped); ``psi_e`` is wrapped to (-pi, pi].
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping
from typing import Any, Dict, Iterable, Optional, TextIO, Tuple, Union

import numpy as np

from . import result as _result
from ._output import output_file

__all__ = [
    "REFERENCE_COLUMN_SIGNALS",
    "REFERENCE_SUFFIX",
    "unit",
    "result_columns",
    "reference_columns",
    "prefixed",
    "write_csv",
    "read_csv",
    "to_dataframe",
]

#: The reference signals that get a column of their own (with the suffix ``_R``), in
#: column order: :data:`auvtrack.REFERENCE_SIGNALS` without the time ``t``, which the
#: reference shares with the closed-loop signals (:data:`auvtrack.SIGNALS`).
REFERENCE_COLUMN_SIGNALS: Tuple[str, ...] = tuple(n for n in _result.REFERENCE_SIGNALS if n != "t")

#: Suffix marking a reference signal in a table.
REFERENCE_SUFFIX = "_R"


def unit(column: str) -> str:
    """SI unit of a column name such as ``"lookahead.F_u_R"`` (``""`` if unknown), from
    :data:`auvtrack.UNITS` (the compiled core's table)."""
    name = column.rsplit(".", 1)[-1]
    if name.endswith(REFERENCE_SUFFIX) and name[: -len(REFERENCE_SUFFIX)] in _result.UNITS:
        name = name[: -len(REFERENCE_SUFFIX)]
    return _result.UNITS.get(name, "")


def _field(obj: Any, name: str) -> Any:
    if isinstance(obj, Mapping):
        return obj[name]
    return getattr(obj, name)


def reference_columns(reference: Any, include_time: bool = True) -> Dict[str, np.ndarray]:
    """Columns of a sampled reference (``ReferenceGenerator.sample`` or
    ``SimulationResult.reference``): ``t`` (if ``include_time``) and every field with the
    ``_R`` suffix, as 1-D float arrays."""
    cols: Dict[str, np.ndarray] = {}
    if include_time:
        cols["t"] = np.asarray(_field(reference, "t"), dtype=float)
    for name in REFERENCE_COLUMN_SIGNALS:
        cols[name + REFERENCE_SUFFIX] = np.asarray(_field(reference, name), dtype=float)
    return cols


def result_columns(result: Any) -> Dict[str, np.ndarray]:
    """Every signal of a ``SimulationResult`` as named 1-D arrays: the closed-loop signals
    (:data:`auvtrack.SIGNALS`), then the reference with the ``_R`` suffix, then the
    controller's internal states under their names (``result.controller_state``; none for
    a stateless controller). ValueError if a state is named like another column."""
    cols: Dict[str, np.ndarray] = {
        name: np.asarray(_field(result, name), dtype=float) for name in _result.SIGNALS
    }
    cols.update(reference_columns(_field(result, "reference"), include_time=False))
    states = getattr(result, "controller_state", None) or {}
    for name, values in states.items():
        if name in cols:
            raise ValueError(f"controller state {name!r} has the name of a signal column")
        cols[name] = np.asarray(values, dtype=float)
    n = cols["t"].shape[0]
    for name, values in cols.items():
        if values.shape != (n,):
            raise ValueError(f"column {name!r} has shape {values.shape}, expected ({n},)")
    return cols


def prefixed(prefix: str, columns: Mapping[str, np.ndarray]) -> Dict[str, np.ndarray]:
    """The same columns named ``prefix.name``."""
    return {f"{prefix}.{name}": values for name, values in columns.items()}


PathOrFile = Union[str, "os.PathLike[str]", TextIO]


def write_csv(target: PathOrFile, columns: Mapping[str, Iterable[float]]) -> None:
    """Write named columns of equal length as CSV with a header row. Numbers are written
    with 17 significant digits, so reading them back gives the same doubles. A file is
    written to a temporary name and renamed into place when complete: an error or an
    interrupt leaves the old file (or none), never a truncated one."""
    names = list(columns)
    if not names:
        raise ValueError("columns: at least one column is required")
    data = [np.asarray(columns[n], dtype=float) for n in names]
    n = data[0].shape[0]
    for name, values in zip(names, data):
        if values.ndim != 1 or values.shape[0] != n:
            raise ValueError(f"column {name!r}: expected {n} values, got shape {values.shape}")
    table = np.column_stack(data) if n else np.empty((0, len(names)))

    def _write(fh: TextIO) -> None:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(names)
        for row in table:
            writer.writerow([repr(float(v)) for v in row])

    if hasattr(target, "write"):
        _write(target)  # type: ignore[arg-type]
    else:
        with output_file(target, "w", newline="", encoding="utf-8") as fh:  # type: ignore[arg-type]
            _write(fh)


def read_csv(source: PathOrFile) -> Dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_csv` back into named float arrays."""
    if hasattr(source, "read"):
        text = source.read()  # type: ignore[union-attr]
    else:
        with open(source, encoding="utf-8") as fh:  # type: ignore[arg-type]
            text = fh.read()
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise ValueError("CSV is empty: no header row")
    names = rows[0]
    values = np.array([[float(v) for v in row] for row in rows[1:]], dtype=float)
    values = values.reshape(len(rows) - 1, len(names))
    return {name: values[:, i] for i, name in enumerate(names)}


def to_dataframe(columns: Mapping[str, Iterable[float]], index: Optional[str] = None):
    """A ``pandas.DataFrame`` of the columns (pandas is optional: a clear ImportError if it
    is not installed)."""
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "to_dataframe() needs pandas, which is not installed; install it with "
            "'pip install pandas' (or use to_csv() / auvtrack.tables.result_columns())"
        ) from exc
    frame = pd.DataFrame({name: np.asarray(v, dtype=float) for name, v in columns.items()})
    if index is not None:
        frame = frame.set_index(index)
    return frame
