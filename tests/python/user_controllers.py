"""Controllers written in Python for the tests (an importable module, so that they pickle).

PyLookAhead re-implements InverseDynamicsController's law (docs/theory.md#controllers,
written out in cpp/include/auvtrack/controller.hpp) in numpy; PILookAhead adds an
integral of the look-ahead-point error as two internal states.
"""

import math

import numpy as np

import auvtrack as at


def _gains(value, name):
    try:
        g = np.asarray(value, dtype=float)
    except ValueError:
        raise ValueError(f"{name}: must be a number or (x, y) numbers, got {value!r}") from None
    if g.shape not in ((), (2,)):
        raise ValueError(f"{name}: must be a number or (x, y) numbers, got {value!r}")
    g = np.broadcast_to(g, (2,)).copy()
    if not (np.all(np.isfinite(g)) and np.all(g > 0)):
        raise ValueError(f"{name}: every gain must be finite and > 0, got {value!r}")
    return g


def look_ahead_forces(params, state, pt, kp, kd, L, extra=(0.0, 0.0)):
    """The look-ahead law: the point p = (x, y) + L (cos psi, sin psi) gets the commanded
    acceleration a = p_R'' + kd (p_R' - p') + kp (p_R - p) + extra (inertial axes)."""
    x, y, psi, u, v, r = state
    c, s = math.cos(psi), math.sin(psi)
    cR, sR = math.cos(pt.psi), math.sin(pt.psi)
    p = np.array([x + L * c, y + L * s])
    p_dot = np.array([u * c - (v + L * r) * s, u * s + (v + L * r) * c])
    pR = np.array([pt.x + L * cR, pt.y + L * sR])
    pR_dot = np.array([pt.x_dot - L * pt.r * sR, pt.y_dot + L * pt.r * cR])
    pR_ddot = np.array([pt.x_ddot - L * pt.r_dot * sR - L * pt.r**2 * cR,
                        pt.y_ddot + L * pt.r_dot * cR - L * pt.r**2 * sR])
    a = pR_ddot + kd * (pR_dot - p_dot) + kp * (pR - p) + np.asarray(extra)
    a1, a2 = c * a[0] + s * a[1], -s * a[0] + c * a[1]
    # the known current (zero without one): relative velocities and the current's body rate
    u_k, v_k = c * pt.V_cx + s * pt.V_cy, -s * pt.V_cx + c * pt.V_cy
    u_k_dot = r * v_k + c * pt.V_cx_dot + s * pt.V_cy_dot
    v_k_dot = -r * u_k - s * pt.V_cx_dot + c * pt.V_cy_dot
    u_r, v_r = u - u_k, v - v_k
    P = params
    v_dot_model = (-P.m11 * u_r * r - P.Yv * v_r - P.Yvv * v_r * abs(v_r)) / P.m22
    u_dot_cmd = a1 + r * (v + L * r) - u_k_dot
    r_dot_cmd = (a2 - v_dot_model - v_k_dot - r * u) / L
    F_u = P.m11 * u_dot_cmd - P.m22 * v_r * r + P.Xu * u_r + P.Xuu * u_r * abs(u_r)
    F_r = (P.m33 * r_dot_cmd - (P.m11 - P.m22) * u_r * v_r + P.Nr * r
           + P.Nrr * r * abs(r))
    return F_u, F_r


def look_ahead_error(state, pt, L):
    """e = p - p_R of the look-ahead point (inertial axes)."""
    x, y, psi = state[:3]
    return np.array([x + L * math.cos(psi) - pt.x - L * math.cos(pt.psi),
                     y + L * math.sin(psi) - pt.y - L * math.sin(pt.psi)])


class PyLookAhead(at.Controller):
    """InverseDynamicsController(params, kp, kd, lookahead, F_u_max, F_r_max) in Python."""

    def __init__(self, params, kp, kd, lookahead=1.0, F_u_max=None, F_r_max=None):
        super().__init__(params, F_u_max=F_u_max, F_r_max=F_r_max)
        self.kp, self.kd = _gains(kp, "kp"), _gains(kd, "kd")
        if not (math.isfinite(lookahead) and lookahead > 0):
            raise ValueError(f"lookahead: must be finite and > 0, got {lookahead!r}")
        self.lookahead = float(lookahead)

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return look_ahead_forces(self.params, state, ref_point, self.kp, self.kd,
                                 self.lookahead)


class PILookAhead(at.Controller):
    """The look-ahead law with an integral term: internal states z = integral of the
    point error e (z_x, z_y), the command a gets -ki z, so that without mismatch
    e'' + kd e' + kp e + ki z = 0, z' = e."""

    def __init__(self, params, kp, kd, ki, lookahead=1.0, z0=(0.0, 0.0), **limits):
        super().__init__(params, state_names=("z_x", "z_y"), **limits)
        self.kp, self.kd, self.ki = float(kp), float(kd), float(ki)
        self.lookahead = lookahead
        self.z0 = tuple(z0)

    def initial_state(self, state, ref_point):
        return np.array(self.z0)

    def state_derivatives(self, state, ref_point, controller_state):
        return look_ahead_error(state, ref_point, self.lookahead)

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return look_ahead_forces(self.params, state, ref_point, self.kp, self.kd,
                                 self.lookahead, extra=-self.ki * np.asarray(controller_state))


def lookahead_law(params, kp=25.0, kd=5.0, L=1.0):
    """A module-level function of (state, ref_point) for CustomController (it pickles)."""
    return _Law(params, kp, kd, L)


class _Law:
    def __init__(self, params, kp, kd, L):
        self.params, self.kp, self.kd, self.L = params, kp, kd, L

    def __call__(self, state, ref_point):
        return look_ahead_forces(self.params, state, ref_point, self.kp, self.kd, self.L)


class BoundedPI(PILookAhead):
    """PILookAhead whose integrals stay within |z| <= z_max: check_state refuses others."""

    def __init__(self, params, kp, kd, ki, z_max, **kw):
        super().__init__(params, kp, kd, ki, **kw)
        self.z_max = float(z_max)

    def check_state(self, controller_state):
        if not np.all(np.abs(controller_state) <= self.z_max):
            raise ValueError(f"z = {list(controller_state)} outside |z| <= {self.z_max}")


class SlotsLookAhead(at.Controller):
    """A Python controller keeping its gain in __slots__ (no instance __dict__)."""

    __slots__ = ("kp",)

    def __init__(self, params, kp):
        super().__init__(params)
        self.kp = kp

    def unlimited_forces(self, state, ref_point, controller_state=None):
        return look_ahead_forces(self.params, state, ref_point, self.kp, 5.0, 1.0)


class SlotsLookAheadReduce(SlotsLookAhead):
    """SlotsLookAhead that pickles through its own __reduce__."""

    __slots__ = ()

    def __reduce__(self):
        return (SlotsLookAheadReduce, (self.params, self.kp))
