"""Independent numpy + scipy implementation of the auvtrack closed loop.

An independent coding of the equations of ``docs/theory.md`` (vehicle model, paths,
reference generator, controllers, simulation), written without looking at the C++ code, so
that it can serve as an independent reference for the tests (``tests/python/
test_independent.py``) and as the baseline of the speed benchmark
(``benchmarks/bench_closed_loop.py``).

Contents (SI units, angles in rad):

* vehicle model: :class:`Params`, :func:`vehicle_derivatives`;
* paths: :class:`Circle`, :class:`FigureEight`, :class:`StraightLine`, each with
  ``evaluate(t)`` -> ``((x, x', x'', x'''), (y, y', y'', y'''))``; :func:`path_kinematics`
  gives ``(v_P, v_P', v_P'', omega, omega')``;
* reference: formulation ``"sideslip"`` (state ``gamma``) and ``"paper"``
  (state ``u_R`` with the sigma sign switch), ``beta`` a state with ``beta' = omega``;
  :func:`gamma_rates` (gamma' and gamma'' obtained by differentiating the gamma'
  expression analytically), :func:`quasi_steady_gamma`, :func:`reference_point`,
  :func:`reference_derivatives`, :func:`generate_reference`;
* controllers: :class:`InverseDynamicsController` (look-ahead point) and
  :class:`PaperInverseDynamicsController` (paper-literal 3-DOF law, sway row dropped);
* closed loop: state ``[x, y, psi, u, v, r, gamma|u_R, beta]`` integrated by
  ``scipy.integrate.solve_ivp`` (LSODA by default) on the output grid:
  :func:`closed_loop`, :func:`simulate_paper_scenario`.

The closed-loop right-hand side exists in two codings, both timed by
``bench_closed_loop.py``: :func:`make_closed_loop_rhs` on Python floats with the ``math``
module (the fastest way to evaluate a scalar ODE of this size in CPython, about 4 us per
call), and :func:`make_closed_loop_rhs_numpy` with numpy arrays, rotation matrices and
ufuncs (about 40 us per call: numpy's per-call overhead dominates on 2-vectors). Neither
is deliberately slow; the ``math`` one is the faster, stricter baseline.

Run ``python benchmarks/numpy_closed_loop.py`` to print the paper circle's checked values
and the paper scenario's convergence figures (docs/paper.md) as computed by this implementation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = [
    "Params", "Circle", "FigureEight", "StraightLine", "path_kinematics",
    "vehicle_derivatives", "gamma_rates", "quasi_steady_gamma", "initial_reference_state",
    "reference_point", "reference_derivatives", "generate_reference", "wrap_angle",
    "InverseDynamicsController", "PaperInverseDynamicsController", "time_grid",
    "initial_vehicle_state", "make_closed_loop_rhs", "make_closed_loop_rhs_numpy", "closed_loop",
    "simulate_paper_scenario", "InfeasibleReference", "REFERENCE_FIELDS",
    "PAPER_INITIAL_ERROR",
]

TWO_PI = 2.0 * math.pi

#: Fields of a reference point, named as in ``auvtrack`` (``auvtrack.REFERENCE_SIGNALS``).
REFERENCE_FIELDS = (
    "t", "x", "y", "x_dot", "y_dot", "x_ddot", "y_ddot", "psi", "u", "v", "r",
    "u_dot", "v_dot", "r_dot", "gamma", "gamma_dot", "beta", "v_P", "v_P_dot", "omega",
    "omega_dot", "F_u", "F_r",
)

#: Paper scenario initial error (x_e, y_e, psi_e), vehicle at rest (docs/paper.md#paper-scenario).
PAPER_INITIAL_ERROR = (0.5, 1.0, 1.0)


class InfeasibleReference(RuntimeError):
    """The reference cannot be followed (cos(gamma) <= 0, u_R <= 0 or v_P <= 0)."""


# ---------------------------------------------------------------------------------------
# Vehicle (docs/theory.md#vehicle-model)
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Params:
    """Hydrodynamic parameters: masses with added mass, linear and quadratic drags."""

    m11: float
    m22: float
    m33: float
    Xu: float
    Xuu: float
    Yv: float
    Yvv: float
    Nr: float
    Nrr: float

    @classmethod
    def from_rigid_body(cls, m, Iz, X_udot, Y_vdot, N_rdot, Xu, Xuu, Yv, Yvv, Nr, Nrr):
        return cls(m - X_udot, m - Y_vdot, Iz - N_rdot, Xu, Xuu, Yv, Yvv, Nr, Nrr)

    @classmethod
    def paper(cls) -> Params:
        """Table 1 of the paper, corrected (docs/theory.md#vehicle-model): m11 = 215,
        m22 = 265, m33 = 80."""
        return cls.from_rigid_body(m=185.0, Iz=50.0, X_udot=-30.0, Y_vdot=-80.0,
                                   N_rdot=-30.0, Xu=70.0, Xuu=100.0, Yv=100.0,
                                   Yvv=200.0, Nr=50.0, Nrr=100.0)


def vehicle_derivatives(p: Params, state: Sequence[float], F_u: float, F_r: float,
                        disturbance: Sequence[float] = (0.0, 0.0, 0.0)) -> Tuple[float, ...]:
    """Time derivative of ``(x, y, psi, u, v, r)`` (paper eq. 1-2 corrected,
    docs/theory.md#vehicle-model)."""
    _, _, psi, u, v, r = state
    X, Y, N = disturbance
    c, s = math.cos(psi), math.sin(psi)
    return (
        u * c - v * s,
        u * s + v * c,
        r,
        (p.m22 * v * r - p.Xu * u - p.Xuu * u * abs(u) + F_u + X) / p.m11,
        (-p.m11 * u * r - p.Yv * v - p.Yvv * v * abs(v) + Y) / p.m22,
        ((p.m11 - p.m22) * u * v - p.Nr * r - p.Nrr * r * abs(r) + F_r + N) / p.m33,
    )


# ---------------------------------------------------------------------------------------
# Paths (docs/theory.md#paths)
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Circle:
    """``x = cx + R sin(theta)``, ``y = cy + R cos(theta)``, ``theta = rate t + phase``."""

    radius: float = 10.0
    rate: float = 0.01
    center: Tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0

    def evaluate(self, t: float):
        R, a = self.radius, self.rate
        th = a * t + self.phase
        c, s = math.cos(th), math.sin(th)
        return ((self.center[0] + R * s, R * a * c, -R * a * a * s, -R * a ** 3 * c),
                (self.center[1] + R * c, -R * a * s, -R * a * a * c, R * a ** 3 * s))


@dataclass(frozen=True)
class FigureEight:
    """``x = cx + A sin(theta)``, ``y = cy + A sin(theta) cos(theta)``."""

    amplitude: float = 20.0
    rate: float = 0.01
    center: Tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0

    def evaluate(self, t: float):
        A, a = self.amplitude, self.rate
        th = a * t + self.phase
        c, s = math.cos(th), math.sin(th)
        c2, s2 = math.cos(2.0 * th), math.sin(2.0 * th)
        # y = (A/2) sin(2 theta)
        return ((self.center[0] + A * s, A * a * c, -A * a * a * s, -A * a ** 3 * c),
                (self.center[1] + 0.5 * A * s2, A * a * c2, -2.0 * A * a * a * s2,
                 -4.0 * A * a ** 3 * c2))


@dataclass(frozen=True)
class StraightLine:
    start: Tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    speed: float = 0.2

    def evaluate(self, t: float):
        c, s = math.cos(self.heading), math.sin(self.heading)
        V = self.speed
        return ((self.start[0] + V * c * t, V * c, 0.0, 0.0),
                (self.start[1] + V * s * t, V * s, 0.0, 0.0))


def path_kinematics(d) -> Tuple[float, float, float, float, float]:
    """``(v_P, v_P', v_P'', omega, omega')`` from the derivative table (docs/theory.md#paths).

    ``v_P^2 = x'^2 + y'^2``; differentiating ``v_P v_P' = x' x'' + y' y''`` once more
    gives ``v_P''``; ``omega = c / v_P^2`` with ``c = x' y'' - y' x''``, ``c' = x' y''' -
    y' x'''``, hence ``omega' = (c' - 2 omega v_P v_P') / v_P^2``.
    """
    (_, x1, x2, x3), (_, y1, y2, y3) = d
    vP2 = x1 * x1 + y1 * y1
    vP = math.sqrt(vP2)
    if not vP > 0.0:
        raise InfeasibleReference("v_P <= 0")
    vP1 = (x1 * x2 + y1 * y2) / vP
    vPdd = (x2 * x2 + y2 * y2 + x1 * x3 + y1 * y3 - vP1 * vP1) / vP
    om = (x1 * y2 - y1 * x2) / vP2
    om1 = ((x1 * y3 - y1 * x3) - 2.0 * om * vP * vP1) / vP2
    return vP, vP1, vPdd, om, om1


# ---------------------------------------------------------------------------------------
# Reference generator (docs/theory.md#reference-generator)
# ---------------------------------------------------------------------------------------
def gamma_rates(p: Params, kin, g: float) -> Tuple[float, float]:
    """``(gamma', gamma'')`` for side-slip ``g``.

    ``gamma' = N / D`` with
    ``N = m11 v_P cos(g) omega + m22 v_P' sin(g) + Yv v_P sin(g) + Yvv v_P^2 sin(g)|sin(g)|``,
    ``D = (m11 - m22) v_P cos(g)``; ``gamma'' = (N' D - N D') / D^2``, total time
    derivatives with ``g' = gamma'`` and ``d(sin|sin|)/dg = 2 |sin| cos``.
    """
    vP, vP1, vP2, om, om1 = kin
    c, s = math.cos(g), math.sin(g)
    if not c > 0.0:
        raise InfeasibleReference("cos(gamma) <= 0 (u_R reaches zero)")
    dm = p.m11 - p.m22
    sa = abs(s)
    N = p.m11 * vP * c * om + p.m22 * vP1 * s + p.Yv * vP * s + p.Yvv * vP * vP * s * sa
    D = dm * vP * c
    gd = N / D
    Nd = (p.m11 * (vP1 * c * om - vP * s * gd * om + vP * c * om1)
          + p.m22 * (vP2 * s + vP1 * c * gd)
          + p.Yv * (vP1 * s + vP * c * gd)
          + p.Yvv * (2.0 * vP * vP1 * s * sa + vP * vP * 2.0 * sa * c * gd))
    Dd = dm * (vP1 * c - vP * s * gd)
    gdd = (Nd * D - N * Dd) / (D * D)
    return gd, gdd


def _sigma(omega: float) -> float:
    # docs/theory.md#reference-generator: +1 for omega < 0, -1 for omega > 0 (omega == 0
    # taken as +1).
    return 1.0 if omega <= 0.0 else -1.0


def quasi_steady_gamma(p: Params, path, t: float) -> float:
    """Root of ``gamma' = 0`` on (-pi/2, pi/2) at time ``t`` (bracketing, then Newton).

    Divided by ``v_P cos(g)`` the numerator is ``m11 omega + (m22 v_P'/v_P + Yv) tan g
    + Yvv v_P tan g |sin g|``, finite on the open interval; brentq on it.
    """
    vP, vP1, _, om, _ = path_kinematics(path.evaluate(t))

    def f(g):
        tg = math.tan(g)
        return p.m11 * om + (p.m22 * vP1 / vP + p.Yv) * tg + p.Yvv * vP * tg * abs(math.sin(g))

    lo, hi = -0.5 * math.pi + 1e-9, 0.5 * math.pi - 1e-9
    if f(lo) * f(hi) > 0.0:
        raise InfeasibleReference(f"no quasi-steady side-slip at t = {t}")
    g = brentq(f, lo, hi, xtol=1e-16, rtol=4.0 * np.finfo(float).eps, maxiter=500)
    for _ in range(2):  # Newton polish on f
        tg, sg = math.tan(g), math.sin(g)
        sec2 = 1.0 + tg * tg
        df = ((p.m22 * vP1 / vP + p.Yv) * sec2
              + p.Yvv * vP * (sec2 * abs(sg) + tg * math.copysign(1.0, sg) * math.cos(g)))
        g -= f(g) / df
    return g


def initial_reference_state(p: Params, path, t0: float = 0.0, formulation: str = "sideslip",
                            gamma0: Optional[float] = None,
                            u_R0: Optional[float] = None) -> Tuple[float, float]:
    """``(gamma0 or u_R0, beta0)`` as docs/theory.md#reference-generator prescribes."""
    if gamma0 is not None and u_R0 is not None:
        raise ValueError("give at most one of gamma0 and u_R0")
    d = path.evaluate(t0)
    vP, _, _, om, _ = path_kinematics(d)
    beta0 = math.atan2(d[1][1], d[0][1])
    if formulation == "sideslip":
        if gamma0 is None:
            gamma0 = (_sigma(om) * math.acos(u_R0 / vP) if u_R0 is not None
                      else quasi_steady_gamma(p, path, t0))
        return gamma0, beta0
    if formulation == "paper":
        if u_R0 is None:
            g = gamma0 if gamma0 is not None else quasi_steady_gamma(p, path, t0)
            u_R0 = vP * math.cos(g)
        if om == 0.0:
            raise ValueError("paper formulation cannot start with omega(t0) = 0 "
                             "(s = 0 is a spurious invariant); use 'sideslip'")
        return u_R0, beta0
    raise ValueError(f"unknown formulation {formulation!r}")


def _paper_s(vP, u_R):
    return math.sqrt(max(vP * vP - u_R * u_R, 0.0))


def _paper_u_R_dot(p: Params, kin, u_R: float) -> float:
    vP, vP1, _, om, _ = kin
    if not u_R > 0.0:
        raise InfeasibleReference("u_R <= 0")
    s = _paper_s(vP, u_R)
    sig = _sigma(om)
    return ((-p.m22 * vP * vP1 - sig * p.m11 * u_R * om * s + p.m11 * u_R * u_R * vP1 / vP
             - p.Yv * s * s - p.Yvv * s ** 3) / ((p.m11 - p.m22) * u_R))


def reference_derivatives(t: float, z: Sequence[float], p: Params, path,
                          formulation: str = "sideslip") -> Tuple[float, float]:
    """d/dt of the reference state ``(gamma or u_R, beta)``."""
    kin = path_kinematics(path.evaluate(t))
    if formulation == "sideslip":
        vP, vP1, vP2, om, om1 = kin
        g = z[0]
        c, s = math.cos(g), math.sin(g)
        if not c > 0.0:
            raise InfeasibleReference(f"cos(gamma) <= 0 at t = {t}")
        N = p.m11 * vP * c * om + p.m22 * vP1 * s + p.Yv * vP * s + p.Yvv * vP * vP * s * abs(s)
        return N / ((p.m11 - p.m22) * vP * c), om
    return _paper_u_R_dot(p, kin, z[0]), kin[3]


def _reference_values(t, z, p, path, formulation):
    """Reference point as a tuple in REFERENCE_FIELDS order (hot path)."""
    d = path.evaluate(t)
    kin = path_kinematics(d)
    vP, vP1, _, om, om1 = kin
    if formulation == "sideslip":
        g = z[0]
    else:
        u_R = z[0]
        if not u_R > 0.0:
            raise InfeasibleReference(f"u_R <= 0 at t = {t}")
        g = math.atan2(_sigma(om) * _paper_s(vP, u_R), u_R)
    gd, gdd = gamma_rates(p, kin, g)
    cg, sg = math.cos(g), math.sin(g)
    u = vP * cg
    v = vP * sg
    r = om - gd
    u_dot = vP1 * cg - vP * sg * gd
    v_dot = vP1 * sg + vP * cg * gd
    r_dot = om1 - gdd
    F_u = p.m11 * u_dot - p.m22 * v * r + p.Xu * u + p.Xuu * u * abs(u)
    F_r = p.m33 * r_dot - (p.m11 - p.m22) * u * v + p.Nr * r + p.Nrr * r * abs(r)
    beta = z[1]
    (x, x1, x2, _), (y, y1, y2, _) = d
    return (t, x, y, x1, y1, x2, y2, beta - g, u, v, r, u_dot, v_dot, r_dot, g, gd, beta,
            vP, vP1, om, om1, F_u, F_r)


def reference_point(t: float, z: Sequence[float], p: Params, path,
                    formulation: str = "sideslip") -> Dict[str, float]:
    """All reference signals at ``(t, z)``, ``z = (gamma or u_R, beta)``; a dict keyed
    by :data:`REFERENCE_FIELDS` (the names ``auvtrack`` uses)."""
    return dict(zip(REFERENCE_FIELDS, _reference_values(t, z, p, path, formulation)))


def time_grid(t0: float, t_end: float, dt: float) -> np.ndarray:
    """``t0, t0 + dt, ...`` with ``t_end`` itself the last point (docs/theory.md#simulation)."""
    if not (dt > 0.0 and t_end > t0):
        raise ValueError("need dt > 0 and t_end > t0")
    n = int(math.floor((t_end - t0) / dt + 1e-9))
    grid = t0 + dt * np.arange(n + 1)
    if t_end - grid[-1] > 1e-9 * dt:
        grid = np.append(grid, t_end)
    else:
        grid[-1] = t_end
    return grid


def generate_reference(p: Params, path, t_end: float, dt: float,
                       formulation: str = "sideslip", gamma0=None, u_R0=None, t0=0.0,
                       rtol=1e-11, atol=1e-13, method="LSODA") -> Dict[str, np.ndarray]:
    """Integrate the reference ODE alone and sample every field on the output grid.

    Returns a dict of numpy arrays (:data:`REFERENCE_FIELDS`) plus ``"nfev"``.
    """
    grid = time_grid(t0, t_end, dt)
    z0 = initial_reference_state(p, path, t0, formulation, gamma0, u_R0)
    sol = solve_ivp(lambda t, z: reference_derivatives(t, z, p, path, formulation),
                    (t0, grid[-1]), z0, method=method, t_eval=grid, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    rows = [_reference_values(t, sol.y[:, k], p, path, formulation)
            for k, t in enumerate(sol.t)]
    out = {name: np.array(col) for name, col in zip(REFERENCE_FIELDS, zip(*rows))}
    out["nfev"] = sol.nfev
    return out


# ---------------------------------------------------------------------------------------
# Controllers (docs/theory.md#controllers)
# ---------------------------------------------------------------------------------------
def wrap_angle(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return a - TWO_PI * math.ceil((a - math.pi) / TWO_PI)


def _pair(k):
    return (float(k), float(k)) if np.ndim(k) == 0 else tuple(float(v) for v in k)


def _triple(k):
    return (float(k),) * 3 if np.ndim(k) == 0 else tuple(float(v) for v in k)


def _inverse_dynamics(p: Params, u, v, r, ud_cmd, rd_cmd):
    F_u = p.m11 * ud_cmd - p.m22 * v * r + p.Xu * u + p.Xuu * u * abs(u)
    F_r = p.m33 * rd_cmd - (p.m11 - p.m22) * u * v + p.Nr * r + p.Nrr * r * abs(r)
    return F_u, F_r


class InverseDynamicsController:
    """Look-ahead point inverse dynamics (docs/theory.md#controllers), gains on (x, y)."""

    def __init__(self, params: Params, kp=25.0, kd=5.0, lookahead=1.0):
        self.params = params
        self.kp = _pair(kp)
        self.kd = _pair(kd)
        self.L = float(lookahead)

    def forces(self, state, ref) -> Tuple[float, float]:
        """``ref``: a mapping with the reference fields (see :func:`reference_point`)."""
        return self._forces(state, ref["x"], ref["y"], ref["x_dot"], ref["y_dot"],
                            ref["x_ddot"], ref["y_ddot"], ref["psi"], ref["r"], ref["r_dot"])

    def _forces(self, state, xR, yR, xR1, yR1, xR2, yR2, psiR, rR, rR1):
        p, L = self.params, self.L
        x, y, psi, u, v, r = state
        c, s = math.cos(psi), math.sin(psi)
        cR, sR = math.cos(psiR), math.sin(psiR)
        # point and its velocity
        px, py = x + L * c, y + L * s
        w = v + L * r
        pdx, pdy = c * u - s * w, s * u + c * w
        # reference point and derivatives
        pRx, pRy = xR + L * cR, yR + L * sR
        pRdx, pRdy = xR1 - L * rR * sR, yR1 + L * rR * cR
        pRddx = xR2 - L * rR1 * sR - L * rR * rR * cR
        pRddy = yR2 + L * rR1 * cR - L * rR * rR * sR
        ax = pRddx + self.kd[0] * (pRdx - pdx) + self.kp[0] * (pRx - px)
        ay = pRddy + self.kd[1] * (pRdy - pdy) + self.kp[1] * (pRy - py)
        a1 = c * ax + s * ay
        a2 = -s * ax + c * ay
        vdot_model = (-p.m11 * u * r - p.Yv * v - p.Yvv * v * abs(v)) / p.m22
        ud_cmd = a1 + r * w
        rd_cmd = (a2 - vdot_model - r * u) / L
        return _inverse_dynamics(p, u, v, r, ud_cmd, rd_cmd)


class PaperInverseDynamicsController:
    """The paper's 3-DOF law on q = (x, y, psi) as printed; sway row dropped
    (docs/theory.md#controllers)."""

    def __init__(self, params: Params, kp=25.0, kd=5.0):
        self.params = params
        self.kp = _triple(kp)
        self.kd = _triple(kd)

    def forces(self, state, ref) -> Tuple[float, float]:
        return self._forces(state, ref["x"], ref["y"], ref["x_dot"], ref["y_dot"],
                            ref["x_ddot"], ref["y_ddot"], ref["psi"], ref["r"], ref["r_dot"])

    def _forces(self, state, xR, yR, xR1, yR1, xR2, yR2, psiR, rR, rR1):
        p = self.params
        x, y, psi, u, v, r = state
        c, s = math.cos(psi), math.sin(psi)
        xd, yd = u * c - v * s, u * s + v * c                     # q' = J(psi) nu
        qx = xR2 + self.kd[0] * (xR1 - xd) + self.kp[0] * (xR - x)
        qy = yR2 + self.kd[1] * (yR1 - yd) + self.kp[1] * (yR - y)
        qpsi = rR1 + self.kd[2] * (rR - r) + self.kp[2] * wrap_angle(psiR - psi)
        # J'(psi) nu = r (-s u - c v, c u - s v, 0)
        jx, jy = r * (-s * u - c * v), r * (c * u - s * v)
        ud_cmd = c * (qx - jx) + s * (qy - jy)                    # surge row of J^T
        rd_cmd = qpsi                                             # yaw row
        return _inverse_dynamics(p, u, v, r, ud_cmd, rd_cmd)


# ---------------------------------------------------------------------------------------
# Closed loop (docs/theory.md#simulation)
# ---------------------------------------------------------------------------------------
def initial_vehicle_state(ref0: Dict[str, float], initial_error=None, initial_velocity="rest",
                          initial_state=None) -> Tuple[float, ...]:
    """Vehicle state at t0 from one initial-condition form (docs/theory.md#simulation)."""
    if initial_state is not None:
        if initial_error is not None:
            raise ValueError("give either initial_state or initial_error")
        return tuple(float(v) for v in initial_state)
    on_ref_vel = (ref0["u"], ref0["v"], ref0["r"])
    if initial_error is None:
        return (ref0["x"], ref0["y"], ref0["psi"]) + on_ref_vel
    e = [float(v) for v in initial_error]
    pos = (ref0["x"] + e[0], ref0["y"] + e[1], ref0["psi"] + e[2])
    if len(e) == 6:
        return pos + tuple(rv + ev for rv, ev in zip(on_ref_vel, e[3:]))
    if isinstance(initial_velocity, str):
        if initial_velocity == "rest":
            return pos + (0.0, 0.0, 0.0)
        if initial_velocity == "reference":
            return pos + on_ref_vel
        raise ValueError(f"initial_velocity {initial_velocity!r}")
    return pos + tuple(float(v) for v in initial_velocity)


def _disturbance_fn(disturbance):
    if disturbance is None:
        return None
    if callable(disturbance):
        return disturbance
    d = tuple(float(v) for v in disturbance)
    return lambda t: d


def make_closed_loop_rhs(plant: Params, path, controller, formulation="sideslip",
                         disturbance=None) -> Callable:
    """The closed-loop right-hand side ``f(t, X)``, ``X = [x, y, psi, u, v, r, z1, beta]``.

    The reference uses the controller's parameters; the plant uses ``plant``.
    """
    cp = controller.params
    dist = _disturbance_fn(disturbance)
    ctrl_forces = controller._forces
    zero = (0.0, 0.0, 0.0)
    paper = formulation == "paper"
    if formulation not in ("sideslip", "paper"):
        raise ValueError(f"unknown formulation {formulation!r}")

    def rhs(t, X):
        X = X.tolist()
        vs = X[:6]
        ref = _reference_values(t, X[6:], cp, path, formulation)
        # ref fields: 1 x, 2 y, 3 x_dot, 4 y_dot, 5 x_ddot, 6 y_ddot, 7 psi, 10 r, 13 r_dot,
        # 15 gamma_dot, 19 omega
        F_u, F_r = ctrl_forces(vs, ref[1], ref[2], ref[3], ref[4], ref[5], ref[6], ref[7],
                               ref[10], ref[13])
        dv = vehicle_derivatives(plant, vs, F_u, F_r, dist(t) if dist else zero)
        if paper:
            z1 = _paper_u_R_dot(cp, (ref[17], ref[18], 0.0, ref[19], ref[20]), X[6])
        else:
            z1 = ref[15]
        return [*dv, z1, ref[19]]

    return rhs


def make_closed_loop_rhs_numpy(plant: Params, path, controller) -> Callable:
    """The same closed loop written in numpy-array style (second benchmark baseline).

    Sideslip formulation, look-ahead controller (:class:`InverseDynamicsController`),
    no disturbance. Vectors and rotation matrices are numpy arrays and the elementary
    functions numpy ufuncs, the way the equations are usually transcribed with numpy; it
    is a separate coding of the same equations (a cross-check of the ``math`` version) and several
    times slower per call, because numpy's per-call overhead dominates on 2-vectors.
    """
    if not isinstance(controller, InverseDynamicsController):
        raise TypeError("numpy-style RHS implements the look-ahead controller only")
    cp, pp = controller.params, plant
    if not isinstance(path, (Circle, FigureEight)):
        raise TypeError("numpy-style RHS implements Circle and FigureEight")
    kp, kd, L = np.array(controller.kp), np.array(controller.kd), controller.L
    M_p = np.array([pp.m11, pp.m22, pp.m33])
    M_c = np.array([cp.m11, cp.m33])
    e1, e2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])    # a x b = a @ J @ b in the plane
    # Constants of the path table, computed once (not per call).
    a = path.rate
    shifts = np.arange(4) * np.pi / 2               # d^k/dt^k sin(th) = sin(th + k pi/2)
    pw = a ** np.arange(4)                          # 1, a, a^2, a^3
    pw2 = (2 * a) ** np.arange(4)
    center = np.asarray(path.center, dtype=float)

    def path_table(t):
        th = a * t + path.phase
        if isinstance(path, Circle):
            R = path.radius
            xs = R * pw * np.sin(th + shifts)       # d^k/dt^k R sin(th)
            ys = R * pw * np.cos(th + shifts)
        else:
            A = path.amplitude
            xs = A * pw * np.sin(th + shifts)
            ys = 0.5 * A * pw2 * np.sin(2 * th + shifts)
        tab = np.vstack([xs, ys])
        tab[:, 0] += center
        return tab                                  # rows x, y; columns 0..3rd derivative

    def rot(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s], [s, c]])

    def rhs(t, X):
        pos, psi, nu, g, beta = X[:2], X[2], X[3:6], X[6], X[7]
        tab = path_table(t)
        d1, d2, d3 = tab[:, 1], tab[:, 2], tab[:, 3]
        vP = np.linalg.norm(d1)
        vP1 = d1 @ d2 / vP
        vP2 = (d2 @ d2 + d1 @ d3 - vP1 ** 2) / vP
        om = d1 @ J @ d2 / vP ** 2
        om1 = (d1 @ J @ d3 - 2 * om * vP * vP1) / vP ** 2
        # side-slip rate and its time derivative (quotient rule on N / D)
        sg, cg = np.sin(g), np.cos(g)
        N = (cp.m11 * vP * cg * om + cp.m22 * vP1 * sg + cp.Yv * vP * sg
             + cp.Yvv * vP ** 2 * sg * np.abs(sg))
        D = (cp.m11 - cp.m22) * vP * cg
        gd = N / D
        Nd = (cp.m11 * (vP1 * cg * om - vP * sg * gd * om + vP * cg * om1)
              + cp.m22 * (vP2 * sg + vP1 * cg * gd) + cp.Yv * (vP1 * sg + vP * cg * gd)
              + cp.Yvv * (2 * vP * vP1 * sg * np.abs(sg) + 2 * vP ** 2 * np.abs(sg) * cg * gd))
        Dd = (cp.m11 - cp.m22) * (vP1 * cg - vP * sg * gd)
        gdd = (Nd * D - N * Dd) / D ** 2
        psiR, rR, rR1 = beta - g, om - gd, om1 - gdd
        # look-ahead point inverse dynamics
        R, RR = rot(psi), rot(psiR)
        u, v, r = nu
        w = np.array([u, v + L * r])
        p, pd = pos + L * R @ e1, R @ w
        pR = tab[:, 0] + L * RR @ e1
        pRd = d1 + L * rR * RR @ e2
        pRdd = d2 + L * RR @ np.array([-rR ** 2, rR1])
        a1, a2 = R.T @ (pRdd + kd * (pRd - pd) + kp * (pR - p))
        vdot_model = (-cp.m11 * u * r - cp.Yv * v - cp.Yvv * v * np.abs(v)) / cp.m22
        acc_cmd = np.array([a1 + r * w[1], (a2 - vdot_model - r * u) / L])
        drag = np.array([cp.Xu * u + cp.Xuu * u * np.abs(u), cp.Nr * r + cp.Nrr * r * np.abs(r)])
        cor = np.array([-cp.m22 * v * r, -(cp.m11 - cp.m22) * u * v])
        F = M_c * acc_cmd + cor + drag
        # plant
        tau = np.array([pp.m22 * v * r - pp.Xu * u - pp.Xuu * u * np.abs(u) + F[0],
                        -pp.m11 * u * r - pp.Yv * v - pp.Yvv * v * np.abs(v),
                        (pp.m11 - pp.m22) * u * v - pp.Nr * r - pp.Nrr * r * np.abs(r) + F[1]])
        return np.concatenate([R @ nu[:2], [r], tau / M_p, [gd, om]])

    return rhs


def closed_loop(plant: Params, path, controller, t_end: float, dt: float,
                initial_error=None, initial_velocity="rest", initial_state=None,
                disturbance=None, rtol=1e-8, atol=1e-10, method="LSODA",
                formulation="sideslip", gamma0=None, u_R0=None, t0=0.0,
                with_outputs=True, rhs_style="math") -> Dict[str, object]:
    """Simulate the closed loop on the output grid with ``scipy.integrate.solve_ivp``.

    Returns a dict: ``t, x, y, psi, u, v, r`` (arrays), ``F_u, F_r`` and the errors
    ``x_e ... r_e`` (psi_e wrapped) recomputed on the grid, ``reference`` (dict of arrays,
    :data:`REFERENCE_FIELDS`), ``z`` (the reference state rows), ``nfev``, ``njev``,
    ``nlu``, ``sol`` (the ``OdeResult``). With ``with_outputs=False`` only the states and
    counters are filled (the benchmark's timed part). ``rhs_style="numpy"`` integrates
    :func:`make_closed_loop_rhs_numpy` instead (sideslip, look-ahead, no disturbance).
    """
    cp = controller.params
    grid = time_grid(t0, t_end, dt)
    z0 = initial_reference_state(cp, path, t0, formulation, gamma0, u_R0)
    ref0 = reference_point(t0, z0, cp, path, formulation)
    X0 = (list(initial_vehicle_state(ref0, initial_error, initial_velocity, initial_state))
          + list(z0))
    if rhs_style == "numpy":
        if formulation != "sideslip" or disturbance is not None:
            raise ValueError("rhs_style='numpy' supports the sideslip formulation, no disturbance")
        rhs = make_closed_loop_rhs_numpy(plant, path, controller)
    elif rhs_style == "math":
        rhs = make_closed_loop_rhs(plant, path, controller, formulation, disturbance)
    else:
        raise ValueError(f"rhs_style {rhs_style!r}")
    sol = solve_ivp(rhs, (t0, grid[-1]), X0, method=method, t_eval=grid, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    names = ("x", "y", "psi", "u", "v", "r")
    out: Dict[str, object] = {"t": sol.t}
    out.update({n: sol.y[i] for i, n in enumerate(names)})
    out["z"] = sol.y[6:]
    out.update(nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu, sol=sol)
    if not with_outputs:
        return out
    rows, forces = [], []
    for k, t in enumerate(sol.t):
        ref = _reference_values(t, sol.y[6:, k], cp, path, formulation)
        rows.append(ref)
        forces.append(controller._forces(sol.y[:6, k].tolist(), ref[1], ref[2], ref[3],
                                         ref[4], ref[5], ref[6], ref[7], ref[10], ref[13]))
    refs = {name: np.array(col) for name, col in zip(REFERENCE_FIELDS, zip(*rows))}
    out["reference"] = refs
    F = np.array(forces)
    out["F_u"], out["F_r"] = F[:, 0], F[:, 1]
    for n in names:
        out[n + "_e"] = out[n] - refs[n]
    out["psi_e"] = np.array([wrap_angle(a) for a in out["psi_e"]])
    return out


def simulate_paper_scenario(controller: str = "lookahead", t_end: float = 600.0,
                            dt: float = 0.1, rtol: float = 1e-8, atol: float = 1e-10,
                            method: str = "LSODA", formulation: str = "sideslip",
                            path=None, with_outputs: bool = True,
                            rhs_style: str = "math") -> Dict[str, object]:
    """The paper's section 6 scenario (docs/paper.md#paper-scenario): circle R = 10, rate
    0.01, paper vehicle, K_P = 25, K_D = 5, L = 1 m, at rest with errors (0.5 m, 1 m, 1 rad).

    ``controller``: ``"lookahead"`` (InverseDynamicsController) or ``"paper"``
    (PaperInverseDynamicsController). ``path`` defaults to ``Circle()``.
    """
    p = Params.paper()
    if controller == "lookahead":
        ctrl = InverseDynamicsController(p, kp=25.0, kd=5.0, lookahead=1.0)
    elif controller == "paper":
        ctrl = PaperInverseDynamicsController(p, kp=25.0, kd=5.0)
    else:
        raise ValueError(f"controller {controller!r}")
    return closed_loop(p, path if path is not None else Circle(), ctrl, t_end, dt,
                       initial_error=PAPER_INITIAL_ERROR, rtol=rtol, atol=atol,
                       method=method, formulation=formulation, with_outputs=with_outputs,
                       rhs_style=rhs_style)


# ---------------------------------------------------------------------------------------
def _main():  # pragma: no cover - a self-check printout
    p = Params.paper()
    path = Circle()
    for form in ("sideslip", "paper"):
        z0 = initial_reference_state(p, path, 0.0, form)
        pt = reference_point(0.0, z0, p, path, form)
        print(f"[{form}] v_P={pt['v_P']:.12g} omega={pt['omega']:.12g} "
              f"gamma={pt['gamma']:.13g} u_R={pt['u']:.13g} v_R={pt['v']:.13g} "
              f"r_R={pt['r']:.13g} psi_R={pt['psi']:.13g} F_uR={pt['F_u']:.13g} "
              f"F_rR={pt['F_r']:.13g}")
    for name in ("lookahead", "paper"):
        res = simulate_paper_scenario(name)
        t = res["t"]
        pos = np.hypot(res["x_e"], res["y_e"])
        late = t >= 100.0
        emax = max(np.max(np.abs(res[k][late])) for k in
                   ("x_e", "y_e", "psi_e", "u_e", "v_e", "r_e"))
        print(f"[{name}] nfev={res['nfev']} max|error| for t>=100: {emax:.3e}; "
              f"|pos err| at 10 s {pos[100]:.4f}, at 600 s {pos[-1]:.4f}; "
              f"F_u(600)={res['F_u'][-1]:.8g} F_r(600)={res['F_r'][-1]:.8g}; "
              f"max|F_u|={np.max(np.abs(res['F_u'])):.1f} "
              f"max|F_r|={np.max(np.abs(res['F_r'])):.1f}")


if __name__ == "__main__":
    _main()
