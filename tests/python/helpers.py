"""Constants and helpers shared by the Python tests (import as `helpers`)."""

import math

import numpy as np

#: SPEC section 4: checked values on the paper circle with the Table 1 parameters.
CHECKED = {
    "v_P": 0.1,
    "omega": -0.01,
    "gamma": 0.0214050877335,
    "u": 0.0999770919856,
    "v": 0.00214034532150,
    "r": -0.01,
    "psi": -0.0214050877335,
    "F_u": 8.00361024629,
    "F_r": -0.499300724946,
}

PAPER_T_END = 2.0 * math.pi / 0.01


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
