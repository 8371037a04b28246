"""Benchmark: auvtrack.simulate against the peers a user would pick instead.

The paper scenario (docs/paper.md#paper-scenario: circle R = 10 m at 0.01 rad/s, paper
vehicle, look-ahead inverse dynamics K_P = 25, K_D = 5, L = 1 m, at rest with errors
(0.5 m, 1 m, 1 rad), 600 s, output every 0.1 s, rtol 1e-8, atol 1e-10) integrated by

* ``scipy``: ``scipy.integrate.solve_ivp(method="LSODA")`` with the scalar ``math``
  right-hand side of ``benchmarks/numpy_closed_loop.py``;
* ``numbalsoda``: LSODA called on a numba ``cfunc`` right-hand side, states returned on
  the grid (``numbalsoda.lsoda``); its derived signals computed in numba too;
* ``casadi``: the closed loop as a CasADi SX graph, ``integrator("cvodes")`` (CVODES,
  with the Jacobian by algorithmic differentiation), and the same with CasADi's C code
  generation (``jit`` through the system compiler), derived signals by a mapped SX
  function.

The numba and CasADi codings share one scalar transcription of the equations of
docs/theory.md (:func:`closed_loop_rhs`, :func:`derived_signals` below), bound once to
``math`` (then compiled by numba) and once to CasADi's symbolic functions; it shares no
code with auvtrack. The initial state comes from ``numpy_closed_loop`` (outside the
timed part, which favours the peers: auvtrack's time includes it).

Two output levels are timed:

* ``states``: the vehicle's trajectory ``x, y, psi, u, v, r`` on the 6001-point grid, as
  numpy arrays (auvtrack: ``simulate(...)`` then reading ``x ... r``; the peers return
  their 8 integrated states, these six and the reference's ``gamma, beta``, as one array,
  at no extra cost to them; auvtrack delivers ``gamma`` and ``beta`` with the reference,
  i.e. at the full level);
* ``full``: the states plus the derived signals: the 22 reference fields, the forces
  ``F_u, F_r`` and the errors ``x_e ... r_e`` (``psi_e`` wrapped), i.e. 30 signals
  (auvtrack: ``simulate(...)`` then reading every signal of the result and of its
  reference; reported also with ``to_dataframe()``).

Before anything is timed, every peer's result is checked against auvtrack's
(:func:`check_agreement`): both integrate with rtol / atol, so each carries a global
error of a small multiple of ``rtol * |signal| + atol``; their difference is held to
``SAFETY * (rtol * max(1, peak|signal|) + atol)`` with ``SAFETY = 100``, the allowance
for global against local error and for the different methods, as in the independent
implementation's tests. A peer that disagrees is reported and not timed.

Timing: one untimed warm-up call each (numba compilation, CasADi code generation), then
``--rounds`` interleaved rounds, each running every variant once (auvtrack, then each
peer), so that load changes hit all variants alike; best and median wall-clock time per
variant and the best process CPU time (on a shared machine the wall clock also counts the
time spent waiting for a core), ratios peer / auvtrack of the same level from the same
run. RHS evaluations: auvtrack's
``stats``, scipy's ``nfev``, numbalsoda's counted by a counting copy of its cfunc (an
untimed run), CasADi's ``nfevals``. A peer whose package is missing is skipped with a
message. ``--markdown`` prints the table rows of docs/performance.md; ``--json`` writes
every figure.

``--scaling`` times auvtrack alone on t_end 60 / 600 / 6000 s x dt 1 / 0.1 / 0.01 and
fits ``CPU time = c + a * steps + b * points`` (per-step and per-point cost; least squares
on the relative error, each cell's deviation from the fit shown).

Usage::

    .venv/bin/python benchmarks/peers.py [--rounds 21] [--scaling] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import statistics
import sys
import time
import types
from math import ceil, cos, sin, sqrt
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import auvtrack as at  # noqa: E402

import numpy_closed_loop as ind  # noqa: E402

T_END, DT, RTOL, ATOL = 600.0, 0.1, 1e-8, 1e-10
SAFETY = 100.0

#: The 8 integrated states, as auvtrack names them (gamma, beta: the reference states).
STATES = ("x", "y", "psi", "u", "v", "r", "gamma", "beta")
#: Derived signals of the "full" level: reference fields (names of auvtrack's
#: ``result.reference``), then the controller forces and the errors of the result.
REFERENCE_FIELDS = tuple(f for f in ind.REFERENCE_FIELDS if f != "t")
DERIVED = tuple("ref_" + f for f in REFERENCE_FIELDS) + (
    "F_u", "F_r", "x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")

# Parameter vector of the scalar model: vehicle, circle, controller.
(M11, M22, M33, XU, XUU, YV, YVV, NR, NRR, RADIUS, RATE, CX, CY, PHASE,
 KPX, KPY, KDX, KDY, LA) = range(19)
NPARAM = 19
TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------------------
# The scalar model (docs/theory.md), written once for numba and CasADi. Only sin, cos,
# sqrt, ceil, abs and arithmetic; no branches (CasADi traces it symbolically).
# ---------------------------------------------------------------------------------------
def path_table(t, p):
    """Circle: (x, x', x'', x''', y, y', y'', y''') at t (docs/theory.md#paths)."""
    R, a = p[RADIUS], p[RATE]
    th = a * t + p[PHASE]
    c, s = cos(th), sin(th)
    return (p[CX] + R * s, R * a * c, -R * a * a * s, -R * a * a * a * c,
            p[CY] + R * c, -R * a * s, -R * a * a * c, R * a * a * a * s)


def reference_core(t, g, p):
    """Path kinematics and the side-slip rates at (t, gamma) (docs/theory.md#reference-generator):
    (x, y, x', y', x'', y'', v_P, v_P', omega, omega', cos g, sin g, gamma', gamma'')."""
    x, x1, x2, x3, y, y1, y2, y3 = path_table(t, p)
    vP2 = x1 * x1 + y1 * y1
    vP = sqrt(vP2)
    vP1 = (x1 * x2 + y1 * y2) / vP
    vPdd = (x2 * x2 + y2 * y2 + x1 * x3 + y1 * y3 - vP1 * vP1) / vP
    om = (x1 * y2 - y1 * x2) / vP2
    om1 = ((x1 * y3 - y1 * x3) - 2.0 * om * vP * vP1) / vP2
    m11, m22, Yv, Yvv = p[M11], p[M22], p[YV], p[YVV]
    c, s = cos(g), sin(g)
    sa = abs(s)
    N = m11 * vP * c * om + m22 * vP1 * s + Yv * vP * s + Yvv * vP * vP * s * sa
    D = (m11 - m22) * vP * c
    gd = N / D
    Nd = (m11 * (vP1 * c * om - vP * s * gd * om + vP * c * om1)
          + m22 * (vPdd * s + vP1 * c * gd)
          + Yv * (vP1 * s + vP * c * gd)
          + Yvv * (2.0 * vP * vP1 * s * sa + 2.0 * vP * vP * sa * c * gd))
    Dd = (m11 - m22) * (vP1 * c - vP * s * gd)
    gdd = (Nd * D - N * Dd) / (D * D)
    return x, y, x1, y1, x2, y2, vP, vP1, om, om1, c, s, gd, gdd


def lookahead_forces(x, y, psi, u, v, r, xR, yR, xR1, yR1, xR2, yR2, psiR, rR, rR1, p):
    """(F_u, F_r) of the look-ahead inverse-dynamics law (docs/theory.md#controllers)."""
    L = p[LA]
    c, s = cos(psi), sin(psi)
    cR, sR = cos(psiR), sin(psiR)
    w = v + L * r
    ax = (xR2 - L * rR1 * sR - L * rR * rR * cR
          + p[KDX] * (xR1 - L * rR * sR - (c * u - s * w))
          + p[KPX] * (xR + L * cR - (x + L * c)))
    ay = (yR2 + L * rR1 * cR - L * rR * rR * sR
          + p[KDY] * (yR1 + L * rR * cR - (s * u + c * w))
          + p[KPY] * (yR + L * sR - (y + L * s)))
    a1 = c * ax + s * ay
    a2 = -s * ax + c * ay
    m11, m22 = p[M11], p[M22]
    vdot_model = (-m11 * u * r - p[YV] * v - p[YVV] * v * abs(v)) / m22
    ud_cmd = a1 + r * w
    rd_cmd = (a2 - vdot_model - r * u) / L
    F_u = m11 * ud_cmd - m22 * v * r + p[XU] * u + p[XUU] * u * abs(u)
    F_r = p[M33] * rd_cmd - (m11 - m22) * u * v + p[NR] * r + p[NRR] * r * abs(r)
    return F_u, F_r


def closed_loop_rhs(t, x, y, psi, u, v, r, g, beta, p):
    """d/dt of (x, y, psi, u, v, r, gamma, beta) (docs/theory.md#simulation)."""
    xR, yR, xR1, yR1, xR2, yR2, _, _, om, om1, _, _, gd, gdd = reference_core(t, g, p)
    F_u, F_r = lookahead_forces(x, y, psi, u, v, r, xR, yR, xR1, yR1, xR2, yR2,
                                beta - g, om - gd, om1 - gdd, p)
    m11, m22, m33 = p[M11], p[M22], p[M33]
    c, s = cos(psi), sin(psi)
    return (u * c - v * s,
            u * s + v * c,
            r,
            (m22 * v * r - p[XU] * u - p[XUU] * u * abs(u) + F_u) / m11,
            (-m11 * u * r - p[YV] * v - p[YVV] * v * abs(v)) / m22,
            ((m11 - m22) * u * v - p[NR] * r - p[NRR] * r * abs(r) + F_r) / m33,
            gd,
            om)


def wrap_angle(a):
    """a wrapped to (-pi, pi]."""
    return a - TWO_PI * ceil((a - math.pi) / TWO_PI)


def derived_signals(t, x, y, psi, u, v, r, g, beta, p):
    """The signals of :data:`DERIVED` at one grid point."""
    xR, yR, xR1, yR1, xR2, yR2, vP, vP1, om, om1, cg, sg, gd, gdd = reference_core(t, g, p)
    uR, vR, rR = vP * cg, vP * sg, om - gd
    uR1 = vP1 * cg - vP * sg * gd
    vR1 = vP1 * sg + vP * cg * gd
    rR1 = om1 - gdd
    m11, m22 = p[M11], p[M22]
    F_uR = m11 * uR1 - m22 * vR * rR + p[XU] * uR + p[XUU] * uR * abs(uR)
    F_rR = p[M33] * rR1 - (m11 - m22) * uR * vR + p[NR] * rR + p[NRR] * rR * abs(rR)
    psiR = beta - g
    F_u, F_r = lookahead_forces(x, y, psi, u, v, r, xR, yR, xR1, yR1, xR2, yR2, psiR, rR,
                                rR1, p)
    return (xR, yR, xR1, yR1, xR2, yR2, psiR, uR, vR, rR, uR1, vR1, rR1, g, gd, beta,
            vP, vP1, om, om1, F_uR, F_rR,
            F_u, F_r, x - xR, y - yR, wrap_angle(psi - psiR), u - uR, v - vR, r - rR)


_MODEL = ("path_table", "reference_core", "lookahead_forces", "closed_loop_rhs",
          "wrap_angle", "derived_signals")


def bind_model(functions: Dict[str, Callable], wrap: Callable = lambda f: f):
    """The model functions with ``sin, cos, sqrt, ceil`` taken from ``functions`` and each
    function passed through ``wrap`` (e.g. ``numba.njit``); calls between them go to the
    bound versions."""
    ns = dict(globals())
    ns.update(functions)
    for name in _MODEL:
        ns[name] = wrap(types.FunctionType(globals()[name].__code__, ns, name))
    return types.SimpleNamespace(**{name: ns[name] for name in _MODEL})


# ---------------------------------------------------------------------------------------
# The scenario
# ---------------------------------------------------------------------------------------
class Problem:
    """The paper scenario as every side needs it: auvtrack's objects, the parameter
    vector of the scalar model, the grid and the initial state."""

    def __init__(self, t_end: float = T_END, dt: float = DT, rtol: float = RTOL,
                 atol: float = ATOL):
        paper = at.Scenario.paper()
        self.params, self.path, self.ctrl = paper.plant_params, paper.path, paper.controller
        self.initial_error = tuple(paper.initial_error)
        self.t_end, self.dt, self.rtol, self.atol = t_end, dt, rtol, atol
        vp, c = self.params, self.ctrl
        kp, kd = tuple(c.kp), tuple(c.kd)
        cx, cy = tuple(self.path.center)
        self.p = np.array([vp.m11, vp.m22, vp.m33, vp.Xu, vp.Xuu, vp.Yv, vp.Yvv, vp.Nr, vp.Nrr,
                           self.path.radius, self.path.rate, cx, cy, self.path.phase,
                           kp[0], kp[1], kd[0], kd[1], c.lookahead], dtype=float)
        self.grid = ind.time_grid(0.0, t_end, dt)
        ip = ind.Params(vp.m11, vp.m22, vp.m33, vp.Xu, vp.Xuu, vp.Yv, vp.Yvv, vp.Nr, vp.Nrr)
        ipath = ind.Circle(self.path.radius, self.path.rate, (cx, cy), self.path.phase)
        z0 = ind.initial_reference_state(ip, ipath)
        ref0 = ind.reference_point(0.0, z0, ip, ipath)
        self.x0 = np.array(list(ind.initial_vehicle_state(ref0, self.initial_error)) + list(z0))

    def simulate(self):
        return at.simulate(self.params, self.path, self.ctrl, t_end=self.t_end, dt=self.dt,
                           initial_error=self.initial_error, rtol=self.rtol, atol=self.atol)


# Every run returns {"states": (8, N) array-like or a dict, ...}: a Result below.
class Result:
    """A run's signals by name: the 8 states and (full level) :data:`DERIVED`."""

    def __init__(self, signals: Dict[str, np.ndarray], rhs: Optional[int] = None):
        self.signals, self.rhs = signals, rhs


def auvtrack_states(res) -> Dict[str, np.ndarray]:
    # The vehicle's states only: reading the reference (gamma, beta) computes the derived
    # signals, which is the full level.
    return {"x": res.x, "y": res.y, "psi": res.psi, "u": res.u, "v": res.v, "r": res.r}


def auvtrack_full(res) -> Dict[str, np.ndarray]:
    out = {name: getattr(res, name) for name in at.SIGNALS}
    ref = res.reference
    out.update({"ref_" + name: getattr(ref, name) for name in at.REFERENCE_SIGNALS})
    out.update(gamma=ref.gamma, beta=ref.beta)
    return out


class Auvtrack:
    name = "auvtrack.simulate"

    def __init__(self, prob: Problem):
        self.prob = prob

    def states(self):
        return auvtrack_states(self.prob.simulate())

    def full(self):
        return auvtrack_full(self.prob.simulate())

    def dataframe(self):
        return self.prob.simulate().to_dataframe()

    def counted(self) -> Result:
        res = self.prob.simulate()
        return Result(auvtrack_full(res), int(res.stats["rhs_evaluations"]))


class Unavailable(Exception):
    """A peer's package is missing."""


def _rows_to_signals(states: np.ndarray, derived: Optional[np.ndarray]) -> Dict[str, np.ndarray]:
    """(8, N) states and (30, N) derived signals by name."""
    out = dict(zip(STATES, states))
    if derived is not None:
        out.update(zip(DERIVED, derived))
    return out


class ScipyLSODA:
    """scipy solve_ivp LSODA on numpy_closed_loop's scalar ``math`` RHS (its own outputs)."""

    name = "scipy LSODA, math RHS"

    def __init__(self, prob: Problem):
        try:
            import scipy  # noqa: F401
        except ImportError as e:  # pragma: no cover - scipy is a test dependency
            raise Unavailable("scipy") from e
        self.prob = prob

    def _run(self, outputs: bool):
        p = self.prob
        return ind.simulate_paper_scenario(t_end=p.t_end, dt=p.dt, rtol=p.rtol, atol=p.atol,
                                           with_outputs=outputs)

    def states(self):
        return self._run(False)

    def full(self):
        return self._run(True)

    def counted(self) -> Result:
        out = self._run(True)
        sig = dict(zip(STATES, (*(out[n] for n in STATES[:6]), *out["z"])))
        sig.update({"ref_" + f: out["reference"][f] for f in REFERENCE_FIELDS})
        sig.update({n: out[n] for n in DERIVED[len(REFERENCE_FIELDS):]})
        return Result(sig, int(out["nfev"]))


def numbalsoda_lsoda():
    """``(numbalsoda.lsoda, numbalsoda.lsoda_sig)``. Loads the package's LSODA driver module
    alone: ``import numbalsoda`` also compiles its solve_ivp wrapper eagerly (tens of
    seconds on a busy machine), which this benchmark does not use."""
    if "numbalsoda" in sys.modules:
        mod = sys.modules["numbalsoda"]
    else:
        import importlib.util

        spec = importlib.util.find_spec("numbalsoda")
        if spec is None or spec.origin is None:
            raise ImportError("numbalsoda")
        driver = pathlib.Path(spec.origin).with_name("driver.py")
        spec = importlib.util.spec_from_file_location("_numbalsoda_driver", driver)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    return mod.lsoda, mod.lsoda_sig


class NumbaLSODA:
    """numbalsoda: LSODA on a numba cfunc; derived signals in an njit loop.

    The model functions are compiled with ``cache=True`` (numba's on-disk cache next to
    this file), the cfuncs on first use.
    """

    name = "numbalsoda (numba cfunc)"

    def __init__(self, prob: Problem):
        try:
            import numba as nb
            lsoda, lsoda_sig = numbalsoda_lsoda()
        except ImportError as e:
            raise Unavailable("numbalsoda / numba") from e
        self.prob = prob
        self._nb, self._lsoda, self._sig = nb, lsoda, lsoda_sig
        self._m = bind_model({"sin": math.sin, "cos": math.cos, "sqrt": math.sqrt,
                              "ceil": math.ceil}, lambda f: nb.njit(cache=True)(f))
        derived = self._m.derived_signals
        nderived = len(DERIVED)

        @nb.njit
        def full(fptr, x0, grid, data, rtol, atol):
            usol, ok = lsoda(fptr, x0, grid, data, rtol, atol)
            n = grid.shape[0]
            out = np.empty((nderived, n))
            for k in range(n):
                d = derived(grid[k], usol[k, 0], usol[k, 1], usol[k, 2], usol[k, 3],
                            usol[k, 4], usol[k, 5], usol[k, 6], usol[k, 7], data)
                for j in range(nderived):
                    out[j, k] = d[j]
            return usol, out, ok

        self._full = full
        self._fptrs: Dict[bool, int] = {}

    def _fptr(self, counting: bool = False) -> int:
        """The address of the RHS cfunc; ``counting``: one that adds 1 to data[NPARAM]
        at each call."""
        if counting not in self._fptrs:
            nb, rhs8 = self._nb, self._m.closed_loop_rhs
            n = NPARAM + 1 if counting else NPARAM

            def rhs(t, X, dX, data):
                P = nb.carray(data, (n,))
                if counting:
                    P[NPARAM] += 1.0
                d = rhs8(t, X[0], X[1], X[2], X[3], X[4], X[5], X[6], X[7], P)
                dX[0], dX[1], dX[2], dX[3] = d[0], d[1], d[2], d[3]
                dX[4], dX[5], dX[6], dX[7] = d[4], d[5], d[6], d[7]

            self._fptrs[counting] = nb.cfunc(self._sig)(rhs).address
        return self._fptrs[counting]

    def states(self):
        p = self.prob
        usol, ok = self._lsoda(self._fptr(), p.x0, p.grid, p.p, p.rtol, p.atol)
        if not ok:
            raise RuntimeError("numbalsoda: LSODA failed")
        return usol

    def full(self):
        p = self.prob
        usol, out, ok = self._full(self._fptr(), p.x0, p.grid, p.p, p.rtol, p.atol)
        if not ok:
            raise RuntimeError("numbalsoda: LSODA failed")
        return usol, out

    def counted(self) -> Result:
        p = self.prob
        data = np.append(p.p, 0.0)
        usol, out, ok = self._full(self._fptr(True), p.x0, p.grid, data, p.rtol, p.atol)
        if not ok:
            raise RuntimeError("numbalsoda: LSODA failed")
        return Result(_rows_to_signals(usol.T, out), int(data[NPARAM]))


class CasadiCVODES:
    """CasADi: SX graph, integrator('cvodes'); derived signals by a mapped SX function."""

    name = "CasADi SX + cvodes"

    def __init__(self, prob: Problem, jit: bool = False):
        try:
            import casadi as ca
        except ImportError as e:
            raise Unavailable("casadi") from e
        self.prob = prob
        if jit:
            self.name = "CasADi SX + cvodes, C code (jit)"
        m = bind_model({"sin": ca.sin, "cos": ca.cos, "sqrt": ca.sqrt, "ceil": ca.ceil})
        t = ca.SX.sym("t")
        X = ca.SX.sym("X", 8)
        pv = [float(v) for v in prob.p]
        ode = ca.vertcat(*m.closed_loop_rhs(t, *[X[i] for i in range(8)], pv))
        opts = {"abstol": prob.atol, "reltol": prob.rtol, "max_num_steps": 100000}
        fopts = {}
        if jit:
            jopts = {"jit": True, "compiler": "shell",
                     "jit_options": {"flags": ["-O2"], "verbose": False}}
            opts.update(jopts)
            fopts.update(jopts)
        self._F = ca.integrator("F", "cvodes", {"t": t, "x": X, "ode": ode}, 0.0,
                                list(prob.grid), opts)
        d = ca.vertcat(*m.derived_signals(t, *[X[i] for i in range(8)], pv))
        self._D = ca.Function("derived", [t, X], [d], fopts).map(len(prob.grid))
        self._grid_row = ca.DM(prob.grid).T
        self._x0 = ca.DM(prob.x0)

    def _integrate(self):
        return self._F(x0=self._x0)["xf"]

    def states(self):
        return self._integrate().full()

    def full(self):
        xf = self._integrate()
        return xf.full(), self._D(self._grid_row, xf).full()

    def counted(self) -> Result:
        xs, ds = self.full()
        return Result(_rows_to_signals(xs, ds), int(self._F.stats()["nfevals"]))


def make_peers(prob: Problem, names: Sequence[str], log=print) -> List[object]:
    makers = {"numbalsoda": NumbaLSODA, "casadi": CasadiCVODES,
              "casadi-jit": lambda p: CasadiCVODES(p, jit=True), "scipy": ScipyLSODA}
    peers = []
    for n in names:
        try:
            peers.append(makers[n](prob))
        except Unavailable as e:
            log(f"skipped {n}: package {e} not installed "
                "(pip install 'auvtrack[bench]' or numbalsoda numba casadi)")
        except Exception as e:  # e.g. no C compiler for CasADi's jit
            log(f"skipped {n}: {type(e).__name__}: {e}")
    return peers


# ---------------------------------------------------------------------------------------
# Agreement
# ---------------------------------------------------------------------------------------
def tolerance(expected: np.ndarray, rtol: float = RTOL, atol: float = ATOL) -> float:
    """SAFETY * (rtol * max(1, peak|signal|) + atol): the bound on the difference of two
    solutions that each meet rtol / atol (see the module docstring)."""
    return SAFETY * (rtol * max(1.0, float(np.max(np.abs(expected)))) + atol)


def check_agreement(peer: Result, ref: Result, rtol: float = RTOL,
                    atol: float = ATOL) -> Dict[str, Tuple[float, float]]:
    """{signal: (max |difference|, tolerance)} over every signal both results have; the
    comparison fails when any difference exceeds its tolerance (see :func:`failures`)."""
    out = {}
    for name, want in ref.signals.items():
        if name not in peer.signals:
            continue
        want = np.asarray(want, dtype=float)
        diff = float(np.max(np.abs(np.asarray(peer.signals[name], dtype=float) - want)))
        out[name] = (diff, tolerance(want, rtol, atol))
    return out


def failures(agreement: Dict[str, Tuple[float, float]]) -> List[str]:
    return [f"{n}: {d:.2e} > {tol:.2e}" for n, (d, tol) in agreement.items()
            if not d <= tol]


# ---------------------------------------------------------------------------------------
# Timing
# ---------------------------------------------------------------------------------------
def summary(times: List[float], cpu: List[float]) -> Dict[str, float]:
    return {"best": min(times), "median": statistics.median(times), "runs": len(times),
            "cpu_best": min(cpu), "cpu_median": statistics.median(cpu)}


def interleaved(variants: Dict[str, Callable], rounds: int,
                limited: Dict[str, int]) -> Dict[str, Dict[str, float]]:
    """Each round calls every variant once in order; ``limited[name]`` caps a slow one's
    rounds (it runs in the first rounds). One untimed warm-up call each first. Wall clock
    (``best``, ``median``) and the process's CPU time (``cpu_best``, ``cpu_median``: on a
    shared machine, without the time the process waited for a core)."""
    for fn in variants.values():
        fn()
    times: Dict[str, List[float]] = {n: [] for n in variants}
    cpu: Dict[str, List[float]] = {n: [] for n in variants}
    for k in range(rounds):
        for name, fn in variants.items():
            if k >= limited.get(name, rounds):
                continue
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            t1, c1 = time.perf_counter(), time.process_time()
            times[name].append(t1 - t0)
            cpu[name].append(c1 - c0)
    return {n: summary(times[n], cpu[n]) for n in variants}


def machine() -> Dict[str, object]:
    import platform

    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh
                       if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for dist in ("numpy", "scipy", "numba", "numbalsoda", "casadi"):
        try:
            versions[dist] = version(dist)
        except PackageNotFoundError:
            versions[dist] = None
    return {"nproc": os.cpu_count(), "cpu": cpu, "python": platform.python_version(),
            "auvtrack": at.__version__, "platform": platform.platform(),
            "loadavg": list(os.getloadavg()), **versions}


def bench_peers(args, log=print) -> Dict[str, object]:
    prob = Problem(args.t_end, args.dt, args.rtol, args.atol)
    me = Auvtrack(prob)
    ref = me.counted()
    peers = make_peers(prob, args.peers, log)
    report: Dict[str, object] = {"auvtrack_rhs": ref.rhs, "peers": {}}
    timed = []
    for peer in peers:
        got = peer.counted()
        agree = check_agreement(got, ref, args.rtol, args.atol)
        bad = failures(agree)
        worst = max(agree, key=lambda n: agree[n][0] / agree[n][1])
        entry = {"rhs": got.rhs, "agreement": agree, "worst": worst,
                 "worst_fraction": agree[worst][0] / agree[worst][1], "failures": bad}
        report["peers"][peer.name] = entry
        log(f"{peer.name}: {len(agree)} signals agree with auvtrack, worst {worst} "
            f"{agree[worst][0]:.1e} ({100 * entry['worst_fraction']:.1f} % of its bound)"
            if not bad else f"{peer.name}: DISAGREES, not timed: " + "; ".join(bad))
        if not bad:
            timed.append(peer)
    variants: Dict[str, Callable] = {}
    limited: Dict[str, int] = {}
    for level in ("states", "full"):
        variants[f"{me.name}|{level}"] = getattr(me, level)
        for peer in timed:
            variants[f"{peer.name}|{level}"] = getattr(peer, level)
            if isinstance(peer, ScipyLSODA):
                limited[f"{peer.name}|{level}"] = args.rounds_scipy
    variants[f"{me.name}|to_dataframe"] = me.dataframe
    report["load_before"] = list(os.getloadavg())
    t = interleaved(variants, args.rounds, limited)
    report["load_after"] = list(os.getloadavg())
    report["times"] = t
    ratios = {}
    for peer in timed:
        for level in ("states", "full"):
            a, b = t[f"{me.name}|{level}"], t[f"{peer.name}|{level}"]
            ratios[f"{peer.name}|{level}"] = {"best": b["best"] / a["best"],
                                              "median": b["median"] / a["median"],
                                              "cpu_best": b["cpu_best"] / a["cpu_best"]}
    report["ratios"] = ratios
    a_s, a_f = t[f"{me.name}|states"], t[f"{me.name}|full"]
    report["auvtrack_full_over_states"] = {"best": a_f["best"] / a_s["best"],
                                           "median": a_f["median"] / a_s["median"]}
    report["rows"] = peer_rows(report, me.name, timed)
    return report


def _n(k: int) -> str:
    """An integer with thin spaces between thousands (as docs/performance.md writes them)."""
    return f"{k:,}".replace(",", " ")


def _ms(s: float) -> str:
    return f"{1e3 * s:.2f} ms" if s < 0.1 else f"{1e3 * s:.0f} ms"


def peer_rows(report, me_name: str, timed) -> List[str]:
    """Markdown rows: variant | level | best | median | CPU best | peer / auvtrack (best,
    median, CPU best) | RHS evaluations."""
    t, rows = report["times"], []
    for level in ("states", "full"):
        a = t[f"{me_name}|{level}"]
        rows.append(f"| {me_name} | {level} | {_ms(a['best'])} | {_ms(a['median'])} "
                    f"| {_ms(a['cpu_best'])} | 1 | {_n(report['auvtrack_rhs'])} |")
        for peer in timed:
            key = f"{peer.name}|{level}"
            b, r = t[key], report["ratios"][key]
            rhs = report["peers"][peer.name]["rhs"]
            rows.append(f"| {peer.name} | {level} | {_ms(b['best'])} | {_ms(b['median'])} "
                        f"| {_ms(b['cpu_best'])} "
                        f"| {r['best']:.2f}x / {r['median']:.2f}x / {r['cpu_best']:.2f}x "
                        f"| {_n(rhs)} |")
    d = t[f"{me_name}|to_dataframe"]
    rows.append(f"| {me_name} + `to_dataframe()` | full | {_ms(d['best'])} "
                f"| {_ms(d['median'])} | {_ms(d['cpu_best'])} | | |")
    return rows


# ---------------------------------------------------------------------------------------
# Scaling (auvtrack alone)
# ---------------------------------------------------------------------------------------
def bench_scaling(args, log=print) -> Dict[str, object]:
    cells = []
    for t_end in (60.0, 600.0, 6000.0):
        for dt in (1.0, 0.1, 0.01):
            prob = Problem(t_end, dt, args.rtol, args.atol)
            me = Auvtrack(prob)
            res = prob.simulate()
            steps, points = int(res.stats["steps"]), len(res.t)
            del res
            reps = max(3, min(args.rounds, int(2e5 / max(points, steps))))
            t = interleaved({"states": me.states, "full": me.full}, reps, {})
            cells.append({"t_end": t_end, "dt": dt, "steps": steps, "points": points,
                          "states": t["states"], "full": t["full"]})
            log(f"  t_end {t_end:6.0f} s dt {dt:5.2f} s: {steps:6d} steps {points:7d} points"
                f"  states {_ms(t['states']['best'])}  full {_ms(t['full']['best'])}")
    # CPU time = c + a * steps + b * points, least squares on the relative error (every
    # cell counts alike, whatever its size); the residuals show how linear the cost is.
    # CPU time: on a shared machine the wall clock adds the waits for a core.
    fits = {}
    A = np.array([[1.0, c["steps"], c["points"]] for c in cells])
    for level in ("states", "full"):
        y = np.array([c[level]["cpu_best"] for c in cells])
        coef, *_ = np.linalg.lstsq(A / y[:, None], np.ones_like(y), rcond=None)
        fits[level] = {"constant_s": coef[0], "per_step_s": coef[1], "per_point_s": coef[2]}
        for c, pred in zip(cells, A @ coef):
            c[level]["fit_residual"] = c[level]["cpu_best"] / pred - 1.0
    rows = [f"| {c['t_end']:.0f} | {c['dt']:g} | {_n(c['steps'])} | {_n(c['points'])} "
            f"| {_ms(c['states']['best'])} | {_ms(c['states']['cpu_best'])} "
            f"| {100 * c['states']['fit_residual']:+.0f} % "
            f"| {_ms(c['full']['best'])} | {_ms(c['full']['cpu_best'])} "
            f"| {100 * c['full']['fit_residual']:+.0f} % |"
            for c in cells]
    return {"cells": cells, "fit": fits, "rows": rows}


# ---------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=21, help="interleaved timed rounds")
    ap.add_argument("--rounds-scipy", type=int, default=5,
                    help="rounds in which the slow scipy peer runs (about 0.15 s a run)")
    ap.add_argument("--peers", nargs="*", default=["numbalsoda", "casadi", "casadi-jit",
                                                   "scipy"],
                    help="peers to time: numbalsoda casadi casadi-jit scipy")
    ap.add_argument("--t-end", type=float, default=T_END)
    ap.add_argument("--dt", type=float, default=DT)
    ap.add_argument("--rtol", type=float, default=RTOL)
    ap.add_argument("--atol", type=float, default=ATOL)
    ap.add_argument("--scaling", action="store_true",
                    help="also time auvtrack on t_end 60/600/6000 s x dt 1/0.1/0.01 s")
    ap.add_argument("--no-peers", action="store_true", help="skip the peer table")
    ap.add_argument("--json", metavar="PATH", help="also write every figure as JSON")
    args = ap.parse_args(argv)

    report: Dict[str, object] = {"machine": machine(),
                                 "scenario": {"t_end": args.t_end, "dt": args.dt,
                                              "rtol": args.rtol, "atol": args.atol}}
    m = report["machine"]
    print(f"machine: {m['nproc']} cpu(s), {m['cpu']}; Python {m['python']}; numpy "
          f"{m['numpy']}, scipy {m['scipy']}, numba {m['numba']}, numbalsoda "
          f"{m['numbalsoda']}, casadi {m['casadi']}; auvtrack {m['auvtrack']}; load "
          f"average {' '.join(f'{v:.2f}' for v in m['loadavg'])}")
    if not args.no_peers:
        print(f"\npaper scenario, t_end {args.t_end} s, dt {args.dt} s, rtol {args.rtol}, "
              f"atol {args.atol}")
        pr = bench_peers(args)
        report["peers"] = pr
        print(f"\n{args.rounds} interleaved rounds; load average before "
              f"{pr['load_before'][0]:.2f}, after {pr['load_after'][0]:.2f}")
        print("\n| variant | outputs | best | median | CPU best "
              "| peer / auvtrack (best / median / CPU best) | RHS evaluations |")
        print("|---|---|---|---|---|---|---|")
        print("\n".join(pr["rows"]))
        r = pr["auvtrack_full_over_states"]
        print(f"\nauvtrack full / states: best {r['best']:.2f}x, median {r['median']:.2f}x")
    if args.scaling:
        print("\nscaling (auvtrack.simulate, paper scenario):")
        sc = bench_scaling(args)
        report["scaling"] = sc
        print("\n| t_end [s] | dt [s] | steps | points | states | CPU | CPU vs fit "
              "| full | CPU | CPU vs fit |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        print("\n".join(sc["rows"]))
        for level, f in sc["fit"].items():
            print(f"fit {level}: CPU time = {1e3 * f['constant_s']:.3f} ms + "
                  f"{1e6 * f['per_step_s']:.3f} us x steps + "
                  f"{1e6 * f['per_point_s']:.3f} us x points")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2, default=float)
        print(f"\nwrote {args.json}")
    return report


if __name__ == "__main__":
    main()
