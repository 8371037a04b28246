"""AUVClosedLoop.fmu against the Python API: the same stepping code, so the same numbers
(every output, every sample, to 1e-6 * max(1, |value|); in practice they are identical)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

import auvtrack as at

from fmu_helpers import (
    PAPER_SCENARIO,
    Instance,
    compare_closed_loop,
    outputs,
    paper_controller,
    python_signal,
    worst_relative,
)

T_END, DT = 600.0, 0.1
PAPER = at.VehicleParams.paper()


def test_default_equals_paper_scenario(fmus_any):
    fmus = fmus_any
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT)  # DefaultExperiment 0-600 s
    res = at.Scenario.paper().run(t_end=T_END, dt=DT)
    assert len(f) == len(res.t) == 6001
    worst = compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    # state, forces, reference, errors, u_r, v_r, V_cx, V_cy; the 8 LOS controller
    # states and the 15 adaptive estimates (0 for this controller)
    assert len(worst) == 24 + 8 + 15
    # The FMU really runs the paper scenario (docs/paper.md#paper-scenario): kN peaks (at
    # t = 0), then convergence.
    s = PAPER_SCENARIO
    assert abs(f["F_u"][0]) == pytest.approx(s["peak_F_u"], abs=s["peak_F_u_abs_tol"])
    assert abs(f["F_r"][0]) == pytest.approx(s["peak_F_r"], abs=s["peak_F_r_abs_tol"])
    assert max(abs(f[n][-1]) for n in ("x_e", "y_e", "psi_e")) < s["settle_bound"]


def _params(**kw):
    p = dict(m11=PAPER.m11, m22=PAPER.m22, m33=PAPER.m33, Xu=PAPER.Xu, Xuu=PAPER.Xuu,
             Yv=PAPER.Yv, Yvv=PAPER.Yvv, Nr=PAPER.Nr, Nrr=PAPER.Nrr)
    p.update(kw)
    return at.VehicleParams(**p)


# (id, FMU start values, keyword arguments of auvtrack.simulate)
CASES = [
    ("figure-eight",
     dict(path_type=2, path_amplitude=15.0, path_rate=0.02, path_phase=0.3, path_x0=1.0,
          path_y0=-2.0),
     dict(path=at.FigureEight(amplitude=15.0, rate=0.02, center=(1.0, -2.0), phase=0.3))),
    ("paper-literal",
     dict(controller=1, kp=16.0, kd=8.0),
     dict(controller=at.PaperInverseDynamicsController(PAPER, kp=16.0, kd=8.0))),
    ("limits",
     dict(F_u_max=500.0, F_r_max=50.0),
     dict(controller=paper_controller(F_u_max=500.0, F_r_max=50.0))),
    ("disturbance",
     dict(X_ext=5.0, Y_ext=-3.0, N_ext=1.5),
     dict(disturbance=(5.0, -3.0, 1.5))),
    ("line-velocity-lookahead",
     dict(path_type=1, path_speed=0.3, path_heading=0.7, path_x0=2.0, path_y0=3.0,
          x_e0=-1.0, y_e0=0.5, psi_e0=-0.5, u0=0.2, v0=0.01, r0=-0.02, lookahead=2.0),
     dict(path=at.StraightLine(start=(2.0, 3.0), heading=0.7, speed=0.3),
          controller=paper_controller(lookahead=2.0), initial_error=(-1.0, 0.5, -0.5),
          initial_velocity=(0.2, 0.01, -0.02))),
    ("vehicle-and-reverse-circle",
     dict(m11=200.0, m22=320.0, m33=90.0, Xu=60.0, Yvv=150.0, Nrr=80.0, path_rate=-0.015,
          path_radius=12.0, path_x0=3.0),
     dict(plant_params=_params(m11=200.0, m22=320.0, m33=90.0, Xu=60.0, Yvv=150.0, Nrr=80.0),
          controller=paper_controller(_params(m11=200.0, m22=320.0, m33=90.0, Xu=60.0,
                                              Yvv=150.0, Nrr=80.0)),
          path=at.Circle(radius=12.0, rate=-0.015, center=(3.0, 0.0)))),
]


@pytest.mark.parametrize("start_values,kwargs", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_non_default_parameters_equal_python(fmus_any, start_values, kwargs):
    fmus = fmus_any
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, start_values=start_values)
    args = dict(plant_params=PAPER, path=at.Circle(), controller=paper_controller(),
                initial_error=(0.5, 1.0, 1.0))
    args.update(kwargs)
    plant = args.pop("plant_params")
    res = at.simulate(plant, args.pop("path"), args.pop("controller"), t_end=T_END, dt=DT, **args)
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    # Not vacuous: the case really differs from the default run.
    default = at.Scenario.paper().run(t_end=T_END, dt=DT)
    assert worst_relative(f["x"], default.x) > 1e-3 or worst_relative(f["F_u"], default.F_u) > 1e-3


def test_limits_are_applied(fmus):
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT,
                     start_values=dict(F_u_max=500.0, F_r_max=50.0))
    assert np.max(np.abs(f["F_u"])) == pytest.approx(500.0, rel=1e-12)
    assert np.max(np.abs(f["F_r"])) == pytest.approx(50.0, rel=1e-12)


def test_start_time_and_tolerance_from_the_master(fmus):
    # fmi2SetupExperiment(startTime, tolerance) -> t0 and rtol of the core.
    f = simulate_fmu(fmus["AUVClosedLoop"], start_time=5.0, stop_time=305.0,
                     output_interval=DT, relative_tolerance=1e-6)
    res = at.simulate(PAPER, at.Circle(), paper_controller(), t_end=305.0, dt=DT, t0=5.0,
                      initial_error=(0.5, 1.0, 1.0), rtol=1e-6)
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    tight = at.simulate(PAPER, at.Circle(), paper_controller(), t_end=305.0, dt=DT, t0=5.0,
                        initial_error=(0.5, 1.0, 1.0), rtol=1e-8)
    assert worst_relative(f["F_u"], tight.F_u) > 1e-9  # the tolerance did change the run


def test_rtol_parameter_when_master_defines_no_tolerance(fmus_any):
    """The rtol the core uses, told apart by the numbers: the same computation as
    simulate() with that rtol (to rounding, 1e-12), while rtol 1e-5 and 1e-8 differ by far
    more. simulate() stops at t_end, so the master defines the same stopTime."""
    fmus = fmus_any
    names = outputs(fmus["AUVClosedLoop"])
    res = {rtol: at.simulate(PAPER, at.Circle(), paper_controller(), t_end=50.0, dt=0.5,
                             initial_error=(0.5, 1.0, 1.0), rtol=rtol) for rtol in (1e-5, 1e-8)}
    assert worst_relative(res[1e-5].x, res[1e-8].x) > 1e-6
    for tolerance, rtol_parameter, expected in [(None, 1e-5, 1e-5), (1e-5, 1e-8, 1e-5),
                                                (None, 1e-8, 1e-8)]:
        inst = Instance(fmus["AUVClosedLoop"]).initialize({"rtol": rtol_parameter},
                                                           tolerance=tolerance, stop_time=50.0)
        rows = inst.run(0.0, 50.0, 0.5, names)
        inst.free()
        for j, n in enumerate(names):
            assert worst_relative(rows[:, j], python_signal(res[expected], n)) <= 1e-12, n


def test_disturbance_step_between_steps_equals_stepper(fmus):
    # A disturbance input that changes at t = 100 s: the FMU holds it over each step and
    # restarts the solver there, like Stepper.set_disturbance.
    names = outputs(fmus["AUVClosedLoop"])
    inst = Instance(fmus["AUVClosedLoop"]).initialize()
    before = inst.run(0.0, 100.0, 0.5, names)
    inst.set(X_ext=20.0, Y_ext=0.0, N_ext=-3.0)
    after = inst.run(100.0, 200.0, 0.5, names)
    inst.free()

    st = at.Scenario.paper().stepper()
    grid = np.arange(0, 401) * 0.5
    py = []
    for t in grid:
        st.advance_to(t)
        if t == 100.0:
            st.set_disturbance(20.0, 0.0, -3.0)
        py.append(np.concatenate([st.state, st.forces, st.errors]))
    py = np.array(py)
    fmu_rows = np.vstack([before, after[1:]])
    cols = [names.index(n) for n in ("x", "y", "psi", "u", "v", "r", "F_u", "F_r",
                                     "x_e", "y_e", "psi_e", "u_e", "v_e", "r_e")]
    assert worst_relative(fmu_rows[:, cols], py) <= 1e-6
    # and the step response is visible (the disturbance acts)
    no_step = at.Scenario.paper().run(t_end=200.0, dt=0.5)
    assert abs(fmu_rows[-1, names.index("x")] - no_step.x[-1]) > 1e-3


def test_psi_is_continuous_and_psi_e_wrapped(fmus_any):
    fmus = fmus_any
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=1.0)
    assert f["psi"][-1] < -5.0 and f["psi_R"][-1] < -5.0  # one clockwise turn, not wrapped
    assert np.all(np.abs(np.diff(f["psi"])) < 3.0)  # a wrap would jump by 2 pi
    assert np.all(np.abs(f["psi_e"]) <= math.pi)
