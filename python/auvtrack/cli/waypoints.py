"""The --waypoints file of ``--path waypoints``: a CSV file with a header line naming the
``x`` and ``y`` columns [m] (other columns are ignored), or a TOML file (name ending in
``.toml``) with ``waypoints = [[x, y], ...]``. Every problem is a :class:`UsageError`
naming the file (and the line or entry): missing, unreadable, no header, a value that is
not a finite number, fewer than two points. What the path itself rejects (two consecutive
equal points, a closed loop of fewer than three distinct points) the library reports."""

from __future__ import annotations

import csv
import io
from typing import Any, List, Tuple

from .common import UsageError
from .options import read_text_file, read_toml
from .values import FINITE, BadValue, shown

Point = Tuple[float, float]


def read_waypoints(filename: str) -> List[Point]:
    """The waypoints (x, y) [m] of the --waypoints file ``filename``, at least two."""
    text = read_text_file(filename, "--waypoints", "a waypoints file", "a waypoints file")
    where = f"--waypoints {filename}"
    if filename.lower().endswith(".toml"):
        points = _from_toml(text, where)
    else:
        points = _from_csv(text, where)
    if len(points) < 2:
        raise UsageError(f"{where}: needs at least 2 waypoints (got {len(points)})")
    return points


def _number(value: Any, where: str) -> float:
    try:
        return FINITE(value.strip()) if isinstance(value, str) else FINITE.check(value)
    except ValueError:
        raise UsageError(f"{where}: {shown(value.strip())} is not a number") from None
    except BadValue as exc:
        raise UsageError(f"{where}: {exc}") from None


def _from_csv(text: str, where: str) -> List[Point]:
    rows = [
        (n, row)
        for n, row in enumerate(csv.reader(io.StringIO(text)), start=1)
        if row and any(cell.strip() for cell in row) and not row[0].lstrip().startswith("#")
    ]
    if not rows:
        raise UsageError(f"{where}: empty (expected a header line with x and y columns)")
    line, header = rows[0]
    names = [cell.strip() for cell in header]
    if "x" not in names or "y" not in names:
        raise UsageError(
            f"{where} line {line}: expected a header line naming the x and y columns "
            f"(got {shown(','.join(names))})"
        )
    ix, iy = names.index("x"), names.index("y")
    points: List[Point] = []
    for line, row in rows[1:]:
        if len(row) <= max(ix, iy):
            raise UsageError(f"{where} line {line}: expected {len(names)} columns (got {len(row)})")
        at = f"{where} line {line}"
        points.append((_number(row[ix], f"{at} x"), _number(row[iy], f"{at} y")))
    return points


def _from_toml(text: str, where: str) -> List[Point]:
    data = read_toml(text, where)
    unknown = sorted(set(data) - {"waypoints"})
    if unknown:
        raise UsageError(
            f"{where}: unknown key(s) {', '.join(shown(k) for k in unknown)} (allowed: waypoints)"
        )
    entries = data.get("waypoints")
    if not isinstance(entries, list):
        raise UsageError(f"{where}: expected waypoints = [[x, y], ...] (got {shown(entries)})")
    points: List[Point] = []
    for k, entry in enumerate(entries):
        at = f"{where} waypoints[{k}]"
        if not isinstance(entry, list) or len(entry) != 2:
            raise UsageError(f"{at}: expected [x, y] (got {shown(entry)})")
        points.append((_number(entry[0], f"{at} x"), _number(entry[1], f"{at} y")))
    return points
