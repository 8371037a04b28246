"""The adaptive inverse-dynamics controller (controller 5) in AUVClosedLoop and AUVTracker,
its estimates among the outputs (theta_hat_*), and the inertial-frame force inputs X_I,
Y_I of AUVClosedLoop: the same numbers as auvtrack.simulate with the same
AdaptiveInverseDynamicsController and InertialForce, the estimates in the FMU state, the
coupled loop with a mismatched plant, and the checks of the adaptive parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

import auvtrack as at

from fmu_helpers import (
    REL,
    Instance,
    LogRecorder,
    compare_closed_loop,
    cosimulate_on_line,
    outputs,
    python_signal,
    worst_relative,
)

FMI2_ERROR = 3
PAPER = at.VehicleParams.paper()
Adaptive = at.AdaptiveInverseDynamicsController
NAMES = Adaptive(PAPER, kp=1.0, kd=2.0).theta_names
FORCE = (2.0, -1.0)  # [N], the inertial-frame force of the adaptive tests
T_END, DT = 300.0, 0.5
GAINS = dict(kp=1.0, kd=2.0)  # gains a 185 kg vehicle's thrusters can follow


def _scaled(p, f):
    return at.VehicleParams(**{n: getattr(p, n) * f for n in
                               ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")})


def _simulate(controller, t_end=T_END, force=FORCE, plant=PAPER):
    return at.simulate(plant, at.Circle(), controller, t_end=t_end, dt=DT,
                       initial_error=(0.5, 1.0, 1.0), disturbance=at.InertialForce(*force))


def _bound_names():
    return [f"theta_{side}_{n}" for n in NAMES for side in ("min", "max")]


def test_theta_outputs_and_adaptive_parameters_are_declared(fmus):
    """15 estimate outputs, named and in the core's order, with the estimate's unit; a
    gamma scale and a box per estimate, default 0 (the core's default box)."""
    units = {"m11": "kg", "m22": "kg", "Xu": "kg/s", "Xuu": "kg/m", "m33": "kg.m2",
             "k_m11": "kg.m2", "k_Yv": "kg.m2/s", "k_Yvv": "kg.m", "m11_minus_m22": "kg",
             "Nr": "kg.m2/s", "Nrr": "kg.m2", "X_I": "N", "Y_I": "N", "k_X_I": "N.m2",
             "k_Y_I": "N.m2"}
    assert tuple(units) == NAMES
    for name in ("AUVClosedLoop", "AUVTracker"):
        variables = {v.name: v for v in read_model_description(fmus[name]).modelVariables}
        theta = [n for n in outputs(fmus[name]) if n.startswith("theta_hat_")]
        assert theta == [f"theta_hat_{n}" for n in NAMES]
        for n in NAMES:
            v = variables[f"theta_hat_{n}"]
            assert v.unit == units[n], n
            assert "controller 5" in v.description
            for side in ("min", "max"):
                b = variables[f"theta_{side}_{n}"]
                assert (b.causality, b.type, b.start, b.unit) == \
                    ("parameter", "Real", "0", units[n]), b.name
        g = variables["adaptive_gamma_scale"]
        assert (g.causality, g.start) == ("parameter", "1")
    closed = {v.name: v for v in read_model_description(fmus["AUVClosedLoop"]).modelVariables}
    for n in ("X_I", "Y_I"):
        assert (closed[n].causality, closed[n].start, closed[n].unit) == ("input", "0", "N")


def test_adaptive_closed_loop_equals_simulate(fmus):
    """The paper circle, K_P = 1, K_D = 2, a constant inertial force (2, -1) N through the
    inputs X_I, Y_I (unknown to the controller: it estimates it): every output, the
    estimates included, at every sample equals simulate()'s with the same controller and
    InertialForce, to fmu_helpers.REL (1e-6 relative, far above the rtol 1e-8 of both runs
    of the same stepping code; in practice identical)."""
    names = outputs(fmus["AUVClosedLoop"])
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=T_END,
                     start_values=dict(controller=5, X_I=FORCE[0], Y_I=FORCE[1], **GAINS))
    res = _simulate(Adaptive(PAPER, **GAINS))
    compare_closed_loop(f, res, names)
    # Not vacuous: the estimates move (the force ones from 0 toward (2, -1) N) ...
    assert np.ptp(f["theta_hat_X_I"]) > 0.1 and np.ptp(f["theta_hat_m11"]) > 1e-3
    np.testing.assert_array_equal(f["theta_hat_m11"][0], PAPER.m11)
    assert f["theta_hat_X_I"][0] == 0.0
    for n in NAMES:
        assert worst_relative(f[f"theta_hat_{n}"], res.theta_hat[n]) <= REL, n
    # ... the LOS state outputs are 0, and the forces are not the fixed controller's.
    assert all(np.all(f[n] == 0.0) for n in names if n.startswith("controller_"))
    fixed = _simulate(at.InverseDynamicsController(PAPER, **GAINS))
    assert worst_relative(f["F_u"], fixed.F_u) > 1e-2


def test_adaptive_parameters_reach_the_controller(fmus):
    """adaptive_gamma_scale scales the default Gamma; a box given for an estimate replaces
    the default one of that estimate only; lookahead, kp, kd and the limits are the
    controller's."""
    lo, hi = (np.array(b) for b in Adaptive.default_bounds(PAPER))
    lo[NAMES.index("X_I")], hi[NAMES.index("X_I")] = -1.0, 1.5  # the force leaves it
    lo[NAMES.index("m33")], hi[NAMES.index("m33")] = 60.0, 100.0
    c = Adaptive(PAPER, kp=1.2, kd=2.5, lookahead=1.5, gamma=2.5 * Adaptive.default_gamma(PAPER),
                 bounds=np.array([lo, hi]), F_u_max=300.0)
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=T_END,
                     start_values=dict(controller=5, X_I=FORCE[0], Y_I=FORCE[1], kp=1.2,
                                       kd=2.5, lookahead=1.5, adaptive_gamma_scale=2.5,
                                       F_u_max=300.0, theta_min_X_I=-1.0, theta_max_X_I=1.5,
                                       theta_min_m33=60.0, theta_max_m33=100.0))
    res = _simulate(c)
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    assert f["theta_hat_X_I"].max() > 1.4  # held by its own box, not the default +-215 N
    assert f["theta_hat_X_I"].max() <= 1.5
    default = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=T_END,
                           start_values=dict(controller=5, X_I=FORCE[0], Y_I=FORCE[1]))
    assert worst_relative(f["theta_hat_m11"], default["theta_hat_m11"]) > 1e-3


def test_inertial_force_inputs_with_the_look_ahead_controller(fmus):
    """X_I, Y_I feed an InertialForce for every controller (here the default look-ahead one):
    simulate()'s numbers to REL; a change of the inputs mid-run takes effect from that
    communication point, as ClosedLoopStepper.set_disturbance with the new force."""
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=100.0,
                     start_values=dict(X_I=FORCE[0], Y_I=FORCE[1]))
    paper = at.InverseDynamicsController(PAPER, kp=25.0, kd=5.0, lookahead=1.0)
    res = _simulate(paper, t_end=100.0)
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    still = _simulate(paper, t_end=100.0, force=(0.0, 0.0))
    assert worst_relative(f["F_u"], still.F_u) > 1e-3  # the force is felt

    names = ["x", "y", "psi", "F_u", "F_r"]
    a = Instance(fmus["AUVClosedLoop"]).initialize(dict(controller=5, **GAINS), stop_time=60.0)
    first = a.run(0.0, 30.0, DT, names)
    a.set(X_I=0.0, Y_I=3.0)
    second = a.run(30.0, 60.0, DT, names)
    a.free()
    st = at.Stepper(PAPER, at.Circle(), Adaptive(PAPER, **GAINS), initial_error=(0.5, 1.0, 1.0))
    st.set_stop_time(60.0)
    rows = []
    for k in range(121):
        if k == 61:  # the step from 30 s on
            st.set_disturbance(at.InertialForce(0.0, 3.0))
        st.advance_to(k * DT)
        rows.append(list(st.state[:3]) + list(st.forces))
    rows = np.array(rows)
    got = np.vstack([first, second[1:]])
    for j, n in enumerate(names):
        assert worst_relative(got[:, j], rows[:, j]) <= REL, n


@pytest.mark.parametrize("serialize", [False, True], ids=["state", "serialized"])
def test_fmu_state_with_estimates_reproduces_the_run(fmus, serialize):
    """Save at 60 s, run to 120 s, restore (serialized: into a fresh instance with the
    default parameters, so the state must carry the 15 estimates), run to 120 s again.

    The first run is simulate()'s (to REL). The restore reinitializes CVODE, so the re-run
    differs by the solver error only: each run keeps its local error below rtol |y| + atol
    per step (rtol 1e-8, atol 1e-10) at about 10 steps per second, and the loop is
    contracting, so over 60 s a component of size |y| moves by at most 600 (1e-8 |y| +
    1e-10): 1e-4 for the states, errors and reference (|y| <= 12 m; asserted 1e-3 as for
    the LOS controllers), 6e-6 relative for the estimates (asserted 1e-4 relative;
    |theta| up to 3 m11 = 645 kg). The forces F = Y theta_hat - R^T K_s s see that through
    the regressor (15 entries of accelerations, velocities and their products, O(1) on the
    circle: 15 * 645 * 6e-6 < 0.1 N) and the damping (K_s <= kd M_p0 with masses <= 265 kg,
    m33 / L = 80 kg: 2 * 265 * 2e-4 (s from states and rates) < 0.2 N), below the 1 N
    asserted (measured: 2e-5 N). Losing an estimate moves them by O(1)."""
    names = outputs(fmus["AUVClosedLoop"])
    start = dict(controller=5, X_I=FORCE[0], Y_I=FORCE[1], **GAINS)
    a = Instance(fmus["AUVClosedLoop"], name="a").initialize(start, stop_time=T_END)
    a.run(0.0, 60.0, DT, names)
    at60 = a.get(names)
    state = a.fmu.getFMUstate()
    first = a.run(60.0, 120.0, DT, names)
    res = _simulate(Adaptive(PAPER, **GAINS))
    for j, n in enumerate(names):
        assert worst_relative(first[:, j], python_signal(res, n)[120:241]) <= REL, n
    if serialize:
        data = a.fmu.serializeFMUstate(state)
        b = Instance(fmus["AUVClosedLoop"], name="b").initialize(
            dict(X_I=FORCE[0], Y_I=FORCE[1]), stop_time=T_END)
        b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(data))
    else:
        b = a
        b.fmu.setFMUstate(state)
    np.testing.assert_array_equal(b.get(names), at60)
    second = b.run(60.0, 120.0, DT, names)
    theta = [j for j, n in enumerate(names) if n.startswith("theta_hat_")]
    forces = [names.index("F_u"), names.index("F_r")]
    others = [j for j in range(len(names)) if j not in forces + theta]
    assert np.max(np.abs(second[:, others] - first[:, others])) <= 1e-3
    for j in theta:
        assert worst_relative(second[:, j], first[:, j]) <= 1e-4, names[j]
    assert np.max(np.abs(second[:, forces] - first[:, forces])) <= 1.0
    assert np.ptp(first[:, names.index("theta_hat_X_I")]) > 1e-2  # the estimates evolve
    for i in {id(a): a, id(b): b}.values():
        i.free()


def test_tracker_fmu_state_holds_the_estimates(fmus):
    """AUVTracker's FMU state carries the estimates and the held measured state: a fresh
    instance restored from it answers and steps as the original (bounds as above, 10 s)."""
    names = outputs(fmus["AUVTracker"])
    line = dict(path_type=1, path_speed=0.3, controller=5, **GAINS)
    measured = dict(x=1.0, y=2.5, psi=0.2, u=0.25, v=0.01, r=-0.01)
    a = Instance(fmus["AUVTracker"], name="a").initialize(dict(line, **measured))
    a.run(0.0, 10.0, DT, names)
    a.set(y=2.0, psi=0.1)
    at10 = a.get(names)
    data = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
    first = a.run(10.0, 20.0, DT, names)
    b = Instance(fmus["AUVTracker"], name="b").initialize()
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(data))
    np.testing.assert_array_equal(b.get(names), at10)
    second = b.run(10.0, 20.0, DT, names)
    theta = [j for j, n in enumerate(names) if n.startswith("theta_hat_")]
    for j in theta:
        assert worst_relative(second[:, j], first[:, j]) <= 1e-4, names[j]
    forces = [names.index("F_u"), names.index("F_r")]
    assert np.max(np.abs(second[:, forces] - first[:, forces])) <= 1.0
    # The estimates move over these 10 s (the held measurement drives some to a bound).
    moved = [names[j] for j in theta if np.ptp(first[:, j]) > 1e-3]
    assert len(moved) >= 3, moved
    for i in (a, b):
        i.free()


def _cosimulate(fmus, h, t_end, plant_params):
    return cosimulate_on_line(fmus, h, t_end, dict(controller=5, **GAINS), plant_params)


def test_tracker_and_mismatched_plant_coupled_with_adaptive_converge(fmus):
    """AUVPlant with every parameter 30 % above AUVTracker's nominal model: the adaptive
    tracker brings the look-ahead point onto its reference, far closer than the fixed
    look-ahead controller of the same gains does; the coupled loop converges to simulate()'s
    loop with that plant at first order in the communication step h (the forces are held
    over each step: halving h halves the largest position gap)."""
    truth = _scaled(PAPER, 1.3)
    t_end = 400.0
    line = at.StraightLine(start=(0.0, 0.0), heading=0.0, speed=0.3)
    gaps = []
    for h in (0.1, 0.05):
        res = _cosimulate(fmus, h, t_end, truth)
        kw = dict(t_end=t_end, dt=h, initial_state=(0.0, 3.0, 0.0, 0.0, 0.0, 0.0))
        mono = at.simulate(truth, line, Adaptive(PAPER, **GAINS), **kw)
        np.testing.assert_allclose(res["time"], mono.t, atol=1e-9)
        gaps.append(np.max(np.hypot(res["x"] - mono.x, res["y"] - mono.y)))
        if h == 0.1:
            coarse, coarse_mono = res, mono
    assert gaps[0] < 2.0 * 0.1  # O(h): 1.8 h measured
    assert 0.4 < gaps[1] / gaps[0] < 0.6, gaps  # first order
    res = coarse
    assert abs(res["y"][0]) == 3.0
    # The look-ahead point p = (x, y) + L (cos psi, sin psi), L = 1 m, and its reference.
    L = 1.0
    e = np.hypot(res["x"] + L * np.cos(res["psi"]) - res["x_R"] - L * np.cos(res["psi_R"]),
                 res["y"] + L * np.sin(res["psi"]) - res["y_R"] - L * np.sin(res["psi_R"]))
    late = res["time"] >= 300.0
    fixed = at.simulate(truth, line, at.InverseDynamicsController(PAPER, **GAINS), t_end=t_end,
                        dt=0.1, initial_state=(0.0, 3.0, 0.0, 0.0, 0.0, 0.0))
    e_fixed = fixed.metrics(window=(300.0, 400.0))["e_L_rms"]
    e_adaptive = coarse_mono.metrics(window=(300.0, 400.0))["e_L_rms"]
    assert e_fixed > 1e-2
    assert e_adaptive <= e_fixed / 5.0, (e_adaptive, e_fixed)
    # The coupled loop settles to the lag of the held forces, half a step of travel along
    # the line (U h / 2 = 0.015 m), below the fixed controller's error.
    assert np.max(e[late]) < 0.3 * 0.1 < e_fixed


BAD = [
    (dict(adaptive_gamma_scale=0.0), "adaptive_gamma_scale", ["> 0", "got 0"]),
    (dict(adaptive_gamma_scale=-2.0), "adaptive_gamma_scale", ["> 0"]),
    (dict(adaptive_gamma_scale=math.nan), "adaptive_gamma_scale", ["finite"]),
    # the scaled Gamma overflows: the FMU has no parameter "gamma" to name
    (dict(adaptive_gamma_scale=1e307), "adaptive_gamma_scale", ["finite", "Gamma_m11"]),
    (dict(theta_min_m11=300.0, theta_max_m11=600.0), "theta_min_m11",
     ["nominal value 215", "theta_max_m11"]),
    (dict(theta_min_Nr=1.0, theta_max_Nr=10.0), "theta_max_Nr", ["nominal value 50"]),
    (dict(theta_min_m22=-1.0, theta_max_m22=900.0), "theta_min_m22", ["lower bound must be > 0"]),
    (dict(theta_min_m11_minus_m22=-100.0, theta_max_m11_minus_m22=1.0),
     "theta_max_m11_minus_m22", ["upper", "< 0"]),
    (dict(theta_min_X_I=1.0, theta_max_X_I=-1.0), "theta_min_X_I", ["lower < upper"]),
    (dict(theta_min_Y_I=-1.0, theta_max_Y_I=math.inf), "theta_max_Y_I", ["finite"]),
    (dict(Xu=0.0), "theta_min_Xu", ["zero nominal value", "theta_max_Xu"]),
    (dict(lookahead=0.0), "lookahead", ["> 0"]),
]


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVTracker"])
@pytest.mark.parametrize("extra,parameter,words", BAD, ids=[b[1] + str(i) for i, b in
                                                             enumerate(BAD)])
def test_bad_adaptive_parameters_fail_at_exit_initialization_mode(fmus, name, extra,
                                                                   parameter, words):
    log = LogRecorder()
    with pytest.raises(FMICallException) as e:
        simulate_fmu(fmus[name], output_interval=0.5, stop_time=1.0, logger=log.log_function(),
                     start_values=dict(controller=5, **extra))
    assert e.value.status == FMI2_ERROR
    errors = [m for s, _, m in log.messages if s == FMI2_ERROR]
    assert len(errors) == 1, log.messages
    assert errors[0].startswith(f"fmi2ExitInitializationMode: {parameter}: "), errors[0]
    for w in words:
        assert w in errors[0], errors[0]


def test_adaptive_parameters_of_another_controller_are_not_checked(fmus):
    bad = dict(adaptive_gamma_scale=-1.0, theta_min_m11=1e4, theta_max_m11=1.0)
    for name in ("AUVClosedLoop", "AUVTracker"):
        f = simulate_fmu(fmus[name], output_interval=0.5, stop_time=1.0, start_values=bad)
        assert len(f) == 3
        assert np.all(f["theta_hat_m11"] == 0.0)  # 0 for the other controllers


def test_an_explicit_box_allows_a_zero_nominal_drag(fmus):
    """Xu = 0 has no default box; giving one makes the controller valid (the core's
    AdaptiveInverseDynamicsController with that box: the same numbers)."""
    p = at.VehicleParams(**{**{n: getattr(PAPER, n) for n in
                               ("m11", "m22", "m33", "Xuu", "Yv", "Yvv", "Nr", "Nrr")},
                            "Xu": 0.0})
    with pytest.raises(ValueError):
        Adaptive.default_bounds(p)
    lo, hi = (np.array(b) for b in Adaptive.default_bounds(PAPER))
    i = NAMES.index("Xu")
    lo[i], hi[i] = -5.0, 50.0
    c = Adaptive(p, **GAINS, bounds=np.array([lo, hi]))
    start = dict(controller=5, Xu=0.0, theta_min_Xu=-5.0, theta_max_Xu=50.0, **GAINS)
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=50.0,
                     start_values=dict(start, X_I=FORCE[0], Y_I=FORCE[1]))
    res = _simulate(c, t_end=50.0, plant=p)
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))


def test_body_and_inertial_forces_add(fmus):
    """X_ext, Y_ext, N_ext together with X_I, Y_I act as their sum, as simulate() with
    Disturbance(body, InertialForce): every output to REL. Without the inertial part the
    run differs (the force is felt)."""
    body = (1.5, -0.5, 0.5)
    start = dict(X_ext=body[0], Y_ext=body[1], N_ext=body[2], X_I=FORCE[0], Y_I=FORCE[1])
    f = simulate_fmu(fmus["AUVClosedLoop"], output_interval=DT, stop_time=100.0,
                     start_values=start)
    paper = at.InverseDynamicsController(PAPER, kp=25.0, kd=5.0, lookahead=1.0)
    res = at.simulate(PAPER, at.Circle(), paper, t_end=100.0, dt=DT,
                      initial_error=(0.5, 1.0, 1.0),
                      disturbance=at.Disturbance(body, at.InertialForce(*FORCE)))
    compare_closed_loop(f, res, outputs(fmus["AUVClosedLoop"]))
    only_body = at.simulate(PAPER, at.Circle(), paper, t_end=100.0, dt=DT,
                            initial_error=(0.5, 1.0, 1.0), disturbance=body)
    assert worst_relative(f["F_u"], only_body.F_u) > 1e-3
