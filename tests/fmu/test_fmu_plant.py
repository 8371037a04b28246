"""AUVPlant.fmu (model exchange and co-simulation) against Vehicle.simulate /
Vehicle.derivatives."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

import auvtrack as at

from fmu_helpers import PAPER_SCENARIO, Instance, rerun_bounds, worst_relative

STATE = ("x", "y", "psi", "u", "v", "r")
#: The continuous states: the relative state (docs/theory.md#ocean-current).
RELATIVE = ("x", "y", "psi", "u_r", "v_r", "r")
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
def test_held_reference_forces_equal_vehicle_simulate(fmus_any, fmi_type):
    fmus = fmus_any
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


def test_model_exchange_derivatives_are_the_vehicle_equations(fmus_any):
    fmus = fmus_any
    rng = np.random.default_rng(7)
    params = at.VehicleParams(m11=150.0, m22=300.0, m33=60.0, Xu=10.0, Xuu=20.0, Yv=30.0,
                              Yvv=40.0, Nr=5.0, Nrr=6.0)
    vehicle = at.Vehicle(params)
    me = Instance(fmus["AUVPlant"], "ModelExchange")
    me.initialize(dict(m11=150.0, m22=300.0, m33=60.0, Xu=10.0, Xuu=20.0, Yv=30.0, Yvv=40.0,
                       Nr=5.0, Nrr=6.0))
    me.new_discrete_states()
    me.fmu.enterContinuousTimeMode()
    ders = [f"der({n})" for n in RELATIVE]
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
        np.testing.assert_array_equal(me.get(STATE), s)  # no current: u = u_r, v = v_r
        np.testing.assert_array_equal(me.get(RELATIVE), s)
        np.testing.assert_array_equal(me.states(), s)
    assert list(me.nominals()) == [1.0] * 6
    me.fmu.terminate()
    me.free()


def test_model_exchange_initial_unknowns(fmus_any):
    fmus = fmus_any
    # In initialization mode the states are the parameters x0 ... r0.
    me = Instance(fmus["AUVPlant"], "ModelExchange")
    me.enter_initialization(start_time=0.0)
    me.set(x0=3.0, psi0=-1.0, u0=0.25)
    np.testing.assert_array_equal(me.states(), [3.0, 11.0, -1.0, 0.25, 0.0, 0.0])
    me.fmu.exitInitializationMode()
    np.testing.assert_array_equal(me.get(STATE), [3.0, 11.0, -1.0, 0.25, 0.0, 0.0])
    me.free()
    # In a current the states are relative: u_r(0) = u0 - u_c(0), v_r(0) = v0 - v_c(0),
    # following the current inputs set in initialization mode.
    me = Instance(fmus["AUVPlant"], "ModelExchange")
    me.enter_initialization(start_time=0.0)
    me.set(x0=3.0, psi0=-1.0, u0=0.25)
    me.states()  # the provisional model before the current is set
    me.set(V_cx=0.2, V_cy=-0.1)
    u_c, v_c = body_current(-1.0, (0.2, -0.1))
    expected = [3.0, 11.0, -1.0, 0.25 - u_c, -v_c, 0.0]
    np.testing.assert_allclose(me.states(), expected, rtol=0, atol=1e-15)
    me.fmu.exitInitializationMode()
    np.testing.assert_allclose(me.states(), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(me.get(STATE), [3.0, 11.0, -1.0, 0.25, 0.0, 0.0], rtol=0,
                               atol=1e-15)  # over ground: the parameters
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


# ---------------------------------------------------------------------- ocean current

def body_current(psi, V_c):
    """(u_c, v_c) = R(psi)^T V_c."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([c * V_c[0] + s * V_c[1], -s * V_c[0] + c * V_c[1]])


CURRENT = (0.3, -0.2)  # V_cx, V_cy [m/s]


def test_at_rest_in_the_water_the_vehicle_drifts_with_the_current(fmus):
    """No forces, started with the water's velocity (u_r = v_r = 0, r = 0): the relative
    state stays at rest, so x, y move with V_c exactly and u, v are the current's body
    components."""
    psi0 = 0.7
    u_c, v_c = body_current(psi0, CURRENT)
    state = (1.0, 2.0, psi0, u_c, v_c, 0.0)
    for fmi_type in ("CoSimulation", "ModelExchange"):
        f = simulate_fmu(fmus["AUVPlant"], fmi_type=fmi_type, relative_tolerance=1e-10,
                         output_interval=0.5, stop_time=50.0,
                         start_values=start_values(state, (0.0, 0.0), V_cx=CURRENT[0],
                                                   V_cy=CURRENT[1]))
        t = np.asarray(f["time"])
        # u_r' = v_r' = r' = 0 and psi' = 0 at rest in the water: exact, not to a tolerance
        np.testing.assert_allclose(f["x"], 1.0 + CURRENT[0] * t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(f["y"], 2.0 + CURRENT[1] * t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(f["u"], u_c, rtol=0, atol=1e-15)
        np.testing.assert_allclose(f["v"], v_c, rtol=0, atol=1e-15)
        assert np.all(f["u_r"] == 0.0) and np.all(f["v_r"] == 0.0) and np.all(f["psi"] == psi0)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_current_inputs_equal_vehicle_simulate_in_a_constant_current(fmus, fmi_type):
    state = (1.0, -2.0, 0.3, 0.5, -0.1, 0.05)  # over ground
    speed, direction = float(np.hypot(*CURRENT)), float(np.arctan2(CURRENT[1], CURRENT[0]))
    f = simulate_fmu(fmus["AUVPlant"], fmi_type=fmi_type, relative_tolerance=1e-10,
                     output_interval=0.1, stop_time=100.0,
                     start_values=start_values(state, (40.0, -3.0), V_cx=CURRENT[0],
                                               V_cy=CURRENT[1]))
    t = np.asarray(f["time"])
    traj = at.Vehicle(PAPER).simulate(state, t, 40.0, -3.0, rtol=1e-10, atol=1e-12,
                                      current=at.ConstantCurrent(speed, direction))
    for i, n in enumerate(STATE):
        assert worst_relative(f[n], traj.state[:, i]) <= 1e-6, n
    # u_r, v_r = (u, v) - R(psi)^T V_c
    rel = np.array([body_current(p, CURRENT) for p in f["psi"]])
    np.testing.assert_allclose(f["u_r"], f["u"] - rel[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f["v_r"], f["v"] - rel[:, 1], rtol=0, atol=1e-12)
    # Not vacuous: still water gives another run.
    still = at.Vehicle(PAPER).simulate(state, t, 40.0, -3.0, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(f["x"] - still.state[:, 0])) > 1.0


def test_model_exchange_agrees_with_co_simulation_in_a_current(fmus):
    """fmpy's CVode on the model-exchange FMU and the FMU's own CVODE, both at rtol 1e-10,
    in a current: every output within 1e-6 * max(1, |value|)."""
    state, forces = on_reference()
    sv = start_values(state, forces, V_cx=-0.1, V_cy=0.05)
    runs = {k: simulate_fmu(fmus["AUVPlant"], fmi_type=k, solver="CVode", relative_tolerance=1e-10,
                            output_interval=0.1, stop_time=200.0, start_values=sv)
            for k in ("ModelExchange", "CoSimulation")}
    for n in STATE + ("u_r", "v_r"):
        assert worst_relative(runs["ModelExchange"][n], runs["CoSimulation"][n]) <= 1e-6, n
    # the current acts: the vehicle leaves the circle
    end = runs["CoSimulation"]
    assert abs(np.hypot(end["x"][-1], end["y"][-1]) - np.hypot(*state[:2])) > 1.0


def test_model_exchange_derivatives_in_a_current(fmus):
    """The derivatives are those of the relative state (x, y, psi, u_r, v_r, r):
    Vehicle.derivatives on the relative velocities, plus V_c in x', y'. The outputs u, v
    are over ground."""
    rng = np.random.default_rng(11)
    vehicle = at.Vehicle(PAPER)
    me = Instance(fmus["AUVPlant"], "ModelExchange").initialize()
    me.fmu.newDiscreteStates()
    me.fmu.enterContinuousTimeMode()
    for _ in range(10):
        s_r = rng.normal(size=6) * [10, 10, 3, 1, 0.3, 0.5]
        F = rng.normal(size=2) * [100, 20]
        V = rng.normal(size=2) * 0.3
        me.set_states(s_r)
        me.set(F_u=F[0], F_r=F[1], V_cx=V[0], V_cy=V[1])
        expected = np.array(vehicle.derivatives(s_r, F[0], F[1]))
        expected[:2] += V
        np.testing.assert_allclose(me.derivatives(), expected, rtol=1e-14, atol=1e-14)
        u_c, v_c = body_current(s_r[2], V)
        np.testing.assert_allclose(me.get(STATE), [s_r[0], s_r[1], s_r[2], s_r[3] + u_c,
                                                   s_r[4] + v_c, s_r[5]], rtol=1e-15, atol=1e-15)
        np.testing.assert_array_equal(me.get(("u_r", "v_r")), s_r[3:5])
    me.free()


def test_current_change_between_steps_keeps_the_relative_velocities(fmus):
    """A current set between co-simulation steps is an input change: the relative state is
    continuous (u_r, v_r unchanged at the switch), u, v jump by the change of (u_c, v_c);
    the run continues as a new one from the relative state in the new current. Setting the
    same value again changes nothing (no solver restart: the numbers are identical)."""
    state = (0.0, 0.0, 0.4, 0.3, 0.0, 0.0)
    cs = Instance(fmus["AUVPlant"]).initialize(start_values(state, (30.0, 1.0)), tolerance=1e-10)
    cs.run(0.0, 5.0, 0.1, STATE)
    before = cs.get(STATE + ("u_r", "v_r"))
    cs.set(V_cx=0.2, V_cy=0.1)
    after = cs.get(STATE + ("u_r", "v_r"))
    u_c, v_c = body_current(before[2], (0.2, 0.1))
    np.testing.assert_array_equal(after[6:], before[6:])
    np.testing.assert_allclose(after[3:5], before[3:5] + [u_c, v_c], rtol=0, atol=1e-15)
    second = cs.run(5.0, 10.0, 0.1, STATE)
    cs.free()
    traj = at.Vehicle(PAPER).simulate(tuple(after[:6]), np.linspace(5.0, 10.0, 51), 30.0, 1.0,
                                      rtol=1e-10, atol=1e-12,
                                      current=at.ConstantCurrent(float(np.hypot(0.2, 0.1)),
                                                                 float(np.arctan2(0.1, 0.2))))
    assert worst_relative(second, traj.state) <= 1e-6
    # setting an unchanged value is no input change
    runs = []
    for repeat in (False, True):
        cs = Instance(fmus["AUVPlant"]).initialize(
            start_values(state, (30.0, 1.0), V_cx=0.2, V_cy=0.1), tolerance=1e-10)
        rows = []
        for k in range(50):
            if repeat:
                cs.set(V_cx=0.2, V_cy=0.1)
            cs.fmu.doStep(currentCommunicationPoint=k * 0.1, communicationStepSize=0.1)
            rows.append(cs.get(STATE))
        runs.append(np.array(rows))
        cs.free()
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("held, signals", [
    ({"V_cx": 0.25, "V_cy": -0.15}, STATE + ("u_r", "v_r")),  # the current
    ({"X_I": 15.0, "Y_I": -8.0}, STATE),  # the inertial force
], ids=["current", "inertial_force"])
def test_fmu_state_holds_the_held_inputs(fmus, held, signals):
    """fmi2GetFMUstate after an input change, serialized and restored in a fresh instance:
    the held inputs come back and the re-run equals the first one to the solver tolerance."""
    state = (0.0, 0.0, 0.4, 0.3, 0.0, 0.0)
    cs = Instance(fmus["AUVPlant"]).initialize(start_values(state, (30.0, 1.0)))
    cs.run(0.0, 2.0, 0.1, STATE)
    cs.set(**held)
    cs.fmu.doStep(currentCommunicationPoint=2.0, communicationStepSize=0.1)
    saved = cs.fmu.serializeFMUstate(cs.fmu.getFMUstate())
    first = cs.run(2.1, 5.1, 0.1, signals)
    other = Instance(fmus["AUVPlant"]).initialize()
    other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(saved))
    np.testing.assert_array_equal(other.get(tuple(held)), list(held.values()))
    again = other.run(2.1, 5.1, 0.1, signals)
    np.testing.assert_array_equal(again[0], first[0])
    # a restore restarts CVODE: equal to the solver tolerance over the 3 s re-run
    assert np.all(np.abs(again - first) <= rerun_bounds(signals, 3.0))
    cs.free()
    other.free()


def test_inertial_force_inputs_equal_vehicle_simulate(fmus):
    """X_I, Y_I (a force fixed in the inertial frame) add to X_ext, Y_ext, N_ext: the same
    run as Vehicle.simulate with Disturbance(body, InertialForce) in both interfaces, to the
    solver tolerance (rtol 1e-10); the inertial part alone changes the run."""
    state = (1.0, -2.0, 0.3, 0.5, -0.1, 0.05)
    body, force = (-5.0, 7.0, 0.5), (20.0, -12.0)
    sv = start_values(state, (40.0, -3.0), X_ext=body[0], Y_ext=body[1], N_ext=body[2],
                      X_I=force[0], Y_I=force[1])
    for fmi_type in ("ModelExchange", "CoSimulation"):
        f = simulate_fmu(fmus["AUVPlant"], fmi_type=fmi_type, relative_tolerance=1e-10,
                         output_interval=0.1, stop_time=100.0, start_values=sv)
        t = np.asarray(f["time"])
        traj = at.Vehicle(PAPER).simulate(
            state, t, 40.0, -3.0, disturbance=at.Disturbance(body, at.InertialForce(*force)),
            rtol=1e-10, atol=1e-12)
        for i, n in enumerate(STATE):
            assert worst_relative(f[n], traj.state[:, i]) <= 1e-6, (fmi_type, n)
        without = at.Vehicle(PAPER).simulate(state, t, 40.0, -3.0, disturbance=body,
                                             rtol=1e-10, atol=1e-12)
        assert worst_relative(f["x"], without.state[:, 0]) > 1e-3


def test_model_exchange_derivatives_with_an_inertial_force(fmus):
    """der(u_r), der(v_r) with X_I, Y_I: the body-frame inputs plus R(psi)^T (X_I, Y_I)."""
    rng = np.random.default_rng(11)
    vehicle = at.Vehicle(PAPER)
    me = Instance(fmus["AUVPlant"], "ModelExchange")
    me.initialize()
    me.fmu.newDiscreteStates()
    me.fmu.enterContinuousTimeMode()
    for _ in range(10):
        s = rng.normal(size=6) * [10, 10, 3, 1, 0.3, 0.5]
        F, d, XY = rng.normal(size=2) * [100, 20], rng.normal(size=3) * 10, rng.normal(size=2) * 10
        me.set_states(s)
        me.set(F_u=F[0], F_r=F[1], X_ext=d[0], Y_ext=d[1], N_ext=d[2], X_I=XY[0], Y_I=XY[1])
        c, sn = np.cos(s[2]), np.sin(s[2])
        total = d + [c * XY[0] + sn * XY[1], -sn * XY[0] + c * XY[1], 0.0]
        expected = vehicle.derivatives(s, F[0], F[1], tuple(total))
        np.testing.assert_allclose(me.derivatives(), expected, rtol=1e-13, atol=1e-13)
    me.fmu.terminate()
    me.free()


