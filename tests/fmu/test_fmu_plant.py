"""AUVPlant.fmu (model exchange and co-simulation) against Vehicle.simulate /
Vehicle.derivatives."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

import auvtrack as at

from fmu_helpers import PAPER_SCENARIO, Instance, worst_relative

STATE = ("x", "y", "psi", "u", "v", "r")
PAPER = at.VehicleParams.paper()


def on_reference(params=PAPER, path=None, t=0.0):
    """A state on the reference and the open-loop forces there."""
    p = at.ReferenceGenerator(params, path or at.Circle()).at(t)
    return (p.x, p.y, p.psi, p.u, p.v, p.r), (p.F_u, p.F_r)


def start_values(state, forces, **extra):
    sv = {f"{n}0": v for n, v in zip(STATE, state)}
    sv.update(F_u=forces[0], F_r=forces[1], **extra)
    return sv


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_held_reference_forces_equal_vehicle_simulate(fmus, fmi_type):
    state, forces = on_reference()
    f = simulate_fmu(fmus["AUVPlant"], fmi_type=fmi_type, solver="CVode",
                     relative_tolerance=1e-10, output_interval=0.1, stop_time=600.0,
                     start_values=start_values(state, forces))
    t = np.asarray(f["time"])
    assert len(t) == 6001 and t[-1] == pytest.approx(600.0)
    traj = at.Vehicle(PAPER).simulate(state, t, forces[0], forces[1], rtol=1e-10, atol=1e-12)
    for i, n in enumerate(STATE):
        assert worst_relative(f[n], traj.state[:, i]) <= 1e-6, n
    # Held at the reference forces from a reference state, the vehicle runs the circle.
    assert np.hypot(f["x"][-1] - 0.0, f["y"][-1] - 0.0) == pytest.approx(np.hypot(*state[:2]),
                                                                         rel=1e-4)


def test_disturbance_inputs_and_m11_equal_m22(fmus):
    # The plant accepts m11 == m22 (only the reference generator needs m11 < m22).
    params = at.VehicleParams(m11=215.0, m22=215.0, m33=80.0, Xu=70.0, Xuu=100.0, Yv=100.0,
                              Yvv=200.0, Nr=50.0, Nrr=100.0)
    state = (1.0, -2.0, 0.3, 0.5, -0.1, 0.05)
    sv = start_values(state, (40.0, -3.0), m22=215.0, X_ext=-5.0, Y_ext=7.0, N_ext=0.5)
    for fmi_type in ("ModelExchange", "CoSimulation"):
        f = simulate_fmu(fmus["AUVPlant"], fmi_type=fmi_type, relative_tolerance=1e-10,
                         output_interval=0.1, stop_time=100.0, start_values=sv)
        traj = at.Vehicle(params).simulate(state, np.asarray(f["time"]), 40.0, -3.0,
                                           disturbance=(-5.0, 7.0, 0.5), rtol=1e-10, atol=1e-12)
        for i, n in enumerate(STATE):
            assert worst_relative(f[n], traj.state[:, i]) <= 1e-6, (fmi_type, n)


def test_model_exchange_derivatives_are_the_vehicle_equations(fmus):
    rng = np.random.default_rng(7)
    params = at.VehicleParams(m11=150.0, m22=300.0, m33=60.0, Xu=10.0, Xuu=20.0, Yv=30.0,
                              Yvv=40.0, Nr=5.0, Nrr=6.0)
    vehicle = at.Vehicle(params)
    me = Instance(fmus["AUVPlant"], "ModelExchange")
    me.initialize(dict(m11=150.0, m22=300.0, m33=60.0, Xu=10.0, Xuu=20.0, Yv=30.0, Yvv=40.0,
                       Nr=5.0, Nrr=6.0))
    me.fmu.newDiscreteStates()
    me.fmu.enterContinuousTimeMode()
    ders = [f"der({n})" for n in STATE]
    for _ in range(20):
        s = rng.normal(size=6) * [10, 10, 3, 1, 0.3, 0.5]
        F = rng.normal(size=2) * [100, 20]
        d = rng.normal(size=3) * [10, 10, 2]
        me.fmu.setTime(float(rng.uniform(0, 100)))
        me.set_states(s)
        me.set(F_u=F[0], F_r=F[1], X_ext=d[0], Y_ext=d[1], N_ext=d[2])
        expected = vehicle.derivatives(s, F[0], F[1], tuple(d))
        np.testing.assert_allclose(me.derivatives(), expected, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(me.get(ders), expected, rtol=1e-14, atol=1e-14)
        np.testing.assert_array_equal(me.get(STATE), s)
        np.testing.assert_array_equal(me.states(), s)
    assert list(me.nominals()) == [1.0] * 6
    me.fmu.terminate()
    me.free()


def test_model_exchange_initial_unknowns(fmus):
    # In initialization mode the states are the parameters x0 ... r0.
    me = Instance(fmus["AUVPlant"], "ModelExchange")
    me.fmu.setupExperiment(startTime=0.0)
    me.fmu.enterInitializationMode()
    me.set(x0=3.0, psi0=-1.0, u0=0.25)
    np.testing.assert_array_equal(me.states(), [3.0, 11.0, -1.0, 0.25, 0.0, 0.0])
    me.fmu.exitInitializationMode()
    np.testing.assert_array_equal(me.get(STATE), [3.0, 11.0, -1.0, 0.25, 0.0, 0.0])
    me.free()


def test_default_initial_state_is_the_paper_scenario(fmus):
    cs = Instance(fmus["AUVPlant"]).initialize()
    expected = at.Scenario.paper().stepper().state
    np.testing.assert_allclose(cs.get(STATE), expected, rtol=1e-15, atol=0)
    np.testing.assert_allclose(expected, PAPER_SCENARIO["initial_state"],
                               atol=PAPER_SCENARIO["initial_state_abs_tol"])
    cs.free()


def test_inputs_held_over_a_step_and_changed_between_steps(fmus):
    # Co-simulation with a force change at t = 5 s equals Vehicle.simulate with the same
    # piecewise-constant forces (the solver restarts at the change).
    state = (0.0, 0.0, 0.0, 0.2, 0.0, 0.0)
    cs = Instance(fmus["AUVPlant"]).initialize(start_values(state, (50.0, 2.0)), tolerance=1e-10)
    first = cs.run(0.0, 5.0, 0.1, STATE)
    cs.set(F_u=-20.0, F_r=-4.0)
    second = cs.run(5.0, 10.0, 0.1, STATE)
    cs.free()
    vehicle = at.Vehicle(PAPER)
    t1 = np.linspace(0.0, 5.0, 51)
    a = vehicle.simulate(state, t1, 50.0, 2.0, rtol=1e-10, atol=1e-12)
    b = vehicle.simulate(a.state[-1], t1 + 5.0, -20.0, -4.0, rtol=1e-10, atol=1e-12)
    assert worst_relative(first, a.state) <= 1e-6
    assert worst_relative(second, b.state) <= 1e-6
