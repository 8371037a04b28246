"""Review of the combined disturbance in AUVPlant.fmu: X_I, Y_I changed between
communication steps act as a piecewise-constant inertial-frame force."""

from __future__ import annotations

import numpy as np

import auvtrack as at

from fmu_helpers import Instance, worst_relative

STATE = ("x", "y", "psi", "u", "v", "r")
PAPER = at.VehicleParams.paper()


def test_inertial_force_changed_between_steps_equals_piecewise_vehicle_simulate(fmus):
    """Co-simulation with (X_I, Y_I) = 0 on [0, 3) s, (15, -8) N on [3, 6) s and (-20, 4) N
    on [6, 9] s, body inputs held: equal to Vehicle.simulate run segment by segment with the
    matching Disturbance(body, InertialForce) from the previous segment's end state. Both
    integrate at rtol 1e-10 (the FMU's tolerance set by setupExperiment): 1e-6 of each
    signal's scale is some 100 times their accumulated local errors over 9 s."""
    state = (1.0, -2.0, 0.3, 0.5, -0.1, 0.05)
    body, forces = (-5.0, 7.0, 0.5), (40.0, -3.0)
    segments = [(0.0, 3.0, (0.0, 0.0)), (3.0, 6.0, (15.0, -8.0)), (6.0, 9.0, (-20.0, 4.0))]
    sv = {f"{n}0": v for n, v in zip(STATE, state)}
    sv.update(F_u=forces[0], F_r=forces[1], X_ext=body[0], Y_ext=body[1], N_ext=body[2])
    cs = Instance(fmus["AUVPlant"]).initialize(sv, tolerance=1e-10)
    h = 0.1
    fmu_rows, py_rows = [], []
    s0 = np.array(state)
    for t0, t1, (X, Y) in segments:
        cs.set(X_I=X, Y_I=Y)
        rows = cs.run(t0, t1, h, STATE)
        fmu_rows.append(rows[:-1])
        t = t0 + h * np.arange(rows.shape[0])
        traj = at.Vehicle(PAPER).simulate(
            s0, t, forces[0], forces[1],
            disturbance=at.Disturbance(body, at.InertialForce(X, Y)), rtol=1e-10, atol=1e-12)
        py_rows.append(traj.state[:-1])
        s0 = traj.state[-1]
    a, b = np.vstack(fmu_rows), np.vstack(py_rows)
    for i, n in enumerate(STATE):
        assert worst_relative(a[:, i], b[:, i]) <= 1e-6, n
    # the inertial force acted: the same run without it differs
    t = h * np.arange(a.shape[0])
    without = at.Vehicle(PAPER).simulate(state, t, forces[0], forces[1], disturbance=body,
                                         rtol=1e-10, atol=1e-12)
    assert worst_relative(a[:, 0], without.state[:, 0]) > 1e-3
    cs.free()
