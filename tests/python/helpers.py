"""Constants and helpers shared by the Python tests (import as `helpers`)."""

import math
import pathlib
from types import MappingProxyType

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

#: The data file of the checked values (shared with the C++ and FMU tests).
CHECKED_VALUES_FILE = pathlib.Path(__file__).resolve().parents[1] / "data" / "checked_values.toml"


def checked_values(path=CHECKED_VALUES_FILE):
    """The tables of the checked values file, read-only: {table: {key: number or list}}.
    A missing table or key raises KeyError."""
    with open(path, "rb") as f:
        tables = tomllib.load(f)
    return MappingProxyType({name: MappingProxyType(table) for name, table in tables.items()})


#: CHECKED["paper_circle"]["F_uR"] etc., loaded once per test session.
CHECKED = checked_values()
PAPER_CIRCLE = CHECKED["paper_circle"]
PAPER_SCENARIO = CHECKED["paper_scenario"]
PAPER_T_END = PAPER_SCENARIO["t_end"]

#: ReferencePoint attribute of each [paper_circle] value.
PAPER_CIRCLE_ATTRIBUTES = {"v_P": "v_P", "omega": "omega", "gamma": "gamma", "u_R": "u",
                           "v_R": "v", "r_R": "r", "psi_R0": "psi", "F_uR": "F_u",
                           "F_rR": "F_r"}


def at_time(result, t):
    """Index of the grid point nearest to t."""
    return int(np.argmin(np.abs(np.asarray(result.t) - t)))


def position_error(result):
    return np.hypot(result.x_e, result.y_e)


def look_ahead_point_error_body(result, L):
    """The look-ahead point error p - p_R (p = (x, y) + L (cos psi, sin psi)) in the
    vehicle's body frame, shape (N, 2)."""
    ref = result.reference
    ex = (result.x + L * np.cos(result.psi)) - (ref.x + L * np.cos(ref.psi))
    ey = (result.y + L * np.sin(result.psi)) - (ref.y + L * np.sin(ref.psi))
    c, s = np.cos(result.psi), np.sin(result.psi)
    return np.column_stack([c * ex + s * ey, -s * ex + c * ey])


def golden_section_closest_time(path, q, a, b, iterations):
    """The time in [a, b] where path.evaluate(t)'s position is nearest to q, by golden-
    section search on the squared distance (one minimum assumed in the bracket)."""
    g = (math.sqrt(5) - 1) / 2

    def d2(t):
        return float(np.sum((path.evaluate(t)[:, 0] - q) ** 2))

    for _ in range(iterations):
        t1, t2 = b - g * (b - a), a + g * (b - a)
        if d2(t1) < d2(t2):
            b = t2
        else:
            a = t1
    return 0.5 * (a + b)
