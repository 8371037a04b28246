"""modelDescription.xml of the three FMUs: valid for fmpy, the documented variables with
their causality and defaults, units, ModelStructure, DefaultExperiment, GUID; and the
quality rules both FMI versions follow (the tests taking `fmus_any`): Enumerations for the
choices, min/max of the core's checks, InitialUnknowns with their dependencies, psi_e
declared discrete, generation date, copyright and license, the tolerance logged."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import auvtrack as at

from fmu_helpers import PAPER_SCENARIO, Instance

VEHICLE = ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")
SOLVER = ("rtol", "atol", "method")
PATH = ("path_type", "path_radius", "path_rate", "path_amplitude", "path_phase",
        "path_speed", "path_heading", "path_x0", "path_y0", "waypoints", "waypoint_closed",
        "waypoint_degree", "formulation")
LOS_GAINS = ("omega_f", "kp_psi", "kd_psi", "ki_psi", "k_u", "ki_u", "sigma", "gamma_a",
             "k_tau")
#: The adaptive controller's estimates (AdaptiveInverseDynamicsController.theta_names).
THETA = ("m11", "m22", "Xu", "Xuu", "m33", "k_m11", "k_Yv", "k_Yvv", "m11_minus_m22", "Nr",
         "Nrr", "X_I", "Y_I", "k_X_I", "k_Y_I")
ADAPTIVE = ("adaptive_gamma_scale",) + tuple(
    f"theta_{side}_{n}" for n in THETA for side in ("min", "max"))
CONTROLLER = (("controller", "kp", "kd", "lookahead", "F_u_max", "F_r_max",
               "lookahead_distance", "U_d") + LOS_GAINS + ADAPTIVE)
STATE = ("x", "y", "psi", "u", "v", "r")
REF = tuple(s + "_R" for s in STATE)
ERR = tuple(s + "_e" for s in STATE)
#: The line-of-sight controllers' internal states (LOSController.state_names, all modes).
CONTROLLER_STATES = tuple("controller_" + n for n in (
    "tau", "psi_f", "r_f", "r_f_dot", "z_psi", "z_u", "y_int", "beta_hat")) + tuple(
    "theta_hat_" + n for n in THETA)
CURRENT = ("current_model", "current_speed", "current_direction", "current_gm_mu_speed",
           "current_gm_sigma_speed", "current_gm_mu_direction", "current_gm_sigma_direction",
           "current_gm_speed_min", "current_gm_speed_max", "current_gm_sample_interval",
           "current_seed", "current_known")
RELATIVE_STATE = ("x", "y", "psi", "u_r", "v_r", "r")

EXPECTED = {
    "AUVClosedLoop": dict(
        parameter=(VEHICLE + SOLVER + PATH + CONTROLLER
                   + ("x_e0", "y_e0", "psi_e0", "u0", "v0", "r0") + CURRENT),
        input=("X_ext", "Y_ext", "N_ext", "X_I", "Y_I"),
        output=(STATE + ("F_u", "F_r") + REF + ERR + ("u_r", "v_r", "V_cx", "V_cy")
                + CONTROLLER_STATES)),
    "AUVPlant": dict(
        parameter=VEHICLE + SOLVER + ("x0", "y0", "psi0", "u0", "v0", "r0"),
        input=("F_u", "F_r", "X_ext", "Y_ext", "N_ext", "X_I", "Y_I", "V_cx", "V_cy"),
        output=STATE + ("u_r", "v_r")),
    "AUVTracker": dict(
        parameter=VEHICLE + SOLVER + PATH + CONTROLLER,
        input=STATE,
        output=("F_u", "F_r") + REF + ERR + CONTROLLER_STATES),
}

PAPER = at.VehicleParams.paper()
DEFAULTS = dict(
    m11=215, m22=265, m33=80, Xu=70, Xuu=100, Yv=100, Yvv=200, Nr=50, Nrr=100,
    rtol=1e-8, atol=1e-10, path_type=0, path_radius=10, path_rate=0.01, path_amplitude=20,
    path_phase=0, path_speed=0.2, path_heading=0, path_x0=0, path_y0=0, controller=0, kp=25,
    kd=5, lookahead=1, F_u_max=0, F_r_max=0, x_e0=0.5, y_e0=1, psi_e0=1,
    X_ext=0, Y_ext=0, N_ext=0, V_cx=0, V_cy=0,
    current_model=0, current_speed=0, current_direction=0, current_gm_mu_speed=0.01,
    current_gm_sigma_speed=0.005, current_gm_mu_direction=0.01, current_gm_sigma_direction=0.01,
    current_gm_speed_min=0, current_gm_speed_max=0, current_gm_sample_interval=1,
    current_seed=0, waypoint_degree=5, method=0, formulation=0, lookahead_distance=5, U_d=0,
    # the line-of-sight gains: LOSController's defaults (docs/guidance.md)
    omega_f=0.5, kp_psi=1.92, kd_psi=2.4, ki_psi=0.512, k_u=0.4, ki_u=0.04, sigma=0.05,
    gamma_a=0.005, k_tau=0.5,
    # the adaptive controller: the default Gamma, the default boxes (0, 0), no inertial force
    adaptive_gamma_scale=1, X_I=0, Y_I=0,
    **{n: 0 for n in ADAPTIVE[1:]})
PAPER_STATE = PAPER_SCENARIO["initial_state"]


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_validate_fmu_reports_no_problem(fmus, name):
    assert validate_fmu(fmus[name]) == []


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_variables_causality_and_defaults(fmus, name):
    md = read_model_description(fmus[name])
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, []).append(v.name)
    for causality, names in EXPECTED[name].items():
        assert tuple(by_causality.pop(causality)) == names, causality
    # only the state derivatives besides (AUVPlant)
    assert by_causality == ({"local": [f"der({s})" for s in RELATIVE_STATE]}
                            if name == "AUVPlant" else {})
    vars_ = {v.name: v for v in md.modelVariables}
    for n, v in vars_.items():
        # (V_cx, V_cy: the AUVPlant inputs; AUVClosedLoop outputs them)
        if (n in DEFAULTS and v.causality != "output"
                and not (name == "AUVPlant" and n in ("u0", "v0", "r0"))):
            assert float(v.start) == pytest.approx(DEFAULTS[n], rel=1e-15, abs=0), n
        if v.causality == "parameter":
            assert (v.variability, v.initial) == ("fixed", "exact"), n
        if n in ("current_seed", "waypoint_degree"):
            assert v.type == "Integer"
        if n in ("path_type", "controller", "current_model", "method", "formulation"):
            assert v.type == "Enumeration", n
    if name != "AUVPlant":  # the waypoints: a String, a Boolean; a lawnmower by default
        assert (vars_["waypoints"].type, vars_["waypoints"].start) == (
            "String", "0,0;40,0;40,20;0,20;0,40;40,40")
        assert (vars_["waypoint_closed"].type, vars_["waypoint_closed"].start) == (
            "Boolean", "false")
    if name == "AUVClosedLoop":  # the controller does not know the current by default
        assert (vars_["current_known"].type, vars_["current_known"].start) == ("Boolean", "false")
    # value references are unique and the table positions
    assert [v.valueReference for v in md.modelVariables] == list(range(len(md.modelVariables)))
    if name == "AUVClosedLoop":
        assert [float(vars_[n].start) for n in ("u0", "v0", "r0")] == [0.0, 0.0, 0.0]
    # the paper scenario's initial state (docs/paper.md#paper-scenario)
    if name != "AUVClosedLoop":
        names = ("x0", "y0", "psi0", "u0", "v0", "r0") if name == "AUVPlant" else STATE
        for n, expected in zip(names, PAPER_STATE):
            assert float(vars_[n].start) == pytest.approx(
                expected, abs=PAPER_SCENARIO["initial_state_abs_tol"]), n


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_units_interfaces_and_experiment(fmus, name):
    md = read_model_description(fmus[name])
    units = {u.name: u for u in md.unitDefinitions}
    base = {n: {k: getattr(u.baseUnit, k) for k in ("kg", "m", "s", "rad")}
            for n, u in units.items() if u.baseUnit is not None}
    assert base["N"] == dict(kg=1, m=1, s=-2, rad=0)
    assert base["N.m"] == dict(kg=1, m=2, s=-2, rad=0)
    assert base["m/s"] == dict(kg=0, m=1, s=-1, rad=0)
    # The noise intensities have half-integer exponents, which FMI 2.0 cannot state.
    assert {n for n, u in units.items() if u.baseUnit is None} == (
        {"m/s1.5", "rad/s0.5"} if name == "AUVClosedLoop" else set())
    vars_ = {v.name: v for v in md.modelVariables}
    expected_units = dict(m11="kg", m33="kg.m2", Xu="kg/s", Xuu="kg/m", Nr="kg.m2/s",
                          Nrr="kg.m2", psi_R="rad", r_e="rad/s", N_ext="N.m", F_r="N.m",
                          V_cx="m/s", V_cy="m/s", u_r="m/s", v_r="m/s", current_speed="m/s",
                          current_direction="rad", current_gm_mu_speed="1/s",
                          current_gm_sigma_speed="m/s1.5", current_gm_mu_direction="1/s",
                          current_gm_sigma_direction="rad/s0.5", current_gm_speed_min="m/s",
                          current_gm_speed_max="m/s", current_gm_sample_interval="s")
    for n, u in expected_units.items():
        if n in vars_:
            assert vars_[n].unit == u, n
    ex = md.defaultExperiment
    assert (float(ex.startTime), float(ex.stopTime), float(ex.stepSize), float(ex.tolerance)) == (
        0.0, 600.0, 0.1, 1e-8)
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == name
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert (md.modelExchange is not None) == (name == "AUVPlant")
    assert md.numberOfEventIndicators == 0
    if name == "AUVPlant":
        assert md.numberOfContinuousStates == 6
        # The continuous states are the relative state (docs/theory.md#ocean-current).
        assert [d.variable.name for d in md.derivatives] == [f"der({s})" for s in RELATIVE_STATE]
        assert [d.variable.derivative.name for d in md.derivatives] == list(RELATIVE_STATE)
        deps = {d.variable.name: {x.name for x in d.dependencies} for d in md.derivatives}
        # psi through the inertial-frame force R(psi)^T (X_I, Y_I)
        assert deps["der(u_r)"] == {"psi", "u_r", "v_r", "r", "F_u", "X_ext", "X_I", "Y_I"}
        assert deps["der(v_r)"] == {"psi", "u_r", "v_r", "r", "Y_ext", "X_I", "Y_I"}
        assert deps["der(r)"] == {"u_r", "v_r", "r", "F_r", "N_ext"}
        assert deps["der(psi)"] == {"r"}
        assert deps["der(x)"] == {"psi", "u_r", "v_r", "V_cx"}
        out = {o.variable.name: {x.name for x in o.dependencies} for o in md.outputs}
        assert out["u"] == out["v"] == {"psi", "u_r", "v_r", "V_cx", "V_cy"}
        assert out["u_r"] == {"u_r"} and out["x"] == {"x"}


def test_guids_are_distinct_and_deterministic(fmus):
    guids = {n: read_model_description(p).guid for n, p in fmus.items()}
    assert len(set(guids.values())) == 3
    for g in guids.values():
        assert len(g) == 38 and g[0] == "{" and g[-1] == "}"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_archive_layout_and_documentation(fmus, name):
    with zipfile.ZipFile(fmus[name]) as z:
        files = sorted(i.filename for i in z.infolist() if not i.filename.endswith("/"))
        assert files == sorted(["modelDescription.xml", f"binaries/linux64/{name}.so",
                                "documentation/index.html"])
        html = z.read("documentation/index.html").decode()
        xml = z.read("modelDescription.xml").decode()
    assert "Generated at build time" in xml
    md = read_model_description(fmus[name])
    assert md.guid in html
    for v in md.modelVariables:  # the variables table lists every variable
        assert f"<code>{v.name}</code>" in html, v.name
    assert "Runtime dependencies" in html


# ---------------------------------------------------------------- quality rules

#: The choices and their items, valued 0, 1, ... (the core's order).
ENUMERATIONS = {
    "path_type": ("PathType", ["circle", "straight_line", "figure_eight", "waypoints"]),
    "controller": ("Controller", ["look_ahead", "paper", "los", "integral_los",
                                  "adaptive_los", "adaptive"]),
    "formulation": ("Formulation", ["sideslip", "paper"]),
    "method": ("Method", ["adams", "bdf"]),
    "current_model": ("CurrentModel", ["none", "constant", "gauss_markov"]),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_choices_are_enumerations(fmus_any, name):
    md = read_model_description(fmus_any[name])
    vars_ = {v.name: v for v in md.modelVariables}
    found = 0
    for n, (type_name, items) in ENUMERATIONS.items():
        if n not in vars_:
            continue
        found += 1
        v = vars_[n]
        assert v.type == "Enumeration" and v.declaredType.name == type_name, n
        assert [(i.name, int(i.value)) for i in v.declaredType.items] == [
            (item, k) for k, item in enumerate(items)], n
    assert found == {"AUVPlant": 1, "AUVTracker": 4, "AUVClosedLoop": 5}[name]


#: (min, max) the core checks: > 0 is min = the smallest normal double (FMI bounds are
#: inclusive), >= 0 is min = 0.
POSITIVE = 2.2250738585072014e-308
RANGES = dict(
    **{n: (POSITIVE, None) for n in ("m11", "m22", "m33", "rtol", "atol", "path_radius",
                                     "path_amplitude", "path_speed", "kp", "kd", "lookahead",
                                     "lookahead_distance", "adaptive_gamma_scale",
                                     "current_gm_mu_speed", "current_gm_mu_direction",
                                     "current_gm_sample_interval") + LOS_GAINS},
    **{n: (0.0, None) for n in ("Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr", "F_u_max", "F_r_max",
                                "U_d", "current_speed", "current_gm_sigma_speed",
                                "current_gm_sigma_direction", "current_gm_speed_min",
                                "current_gm_speed_max")},
    waypoint_degree=(5, 15), current_seed=(0, 2147483647))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_parameters_with_a_physical_range_declare_min_max(fmus_any, name):
    md = read_model_description(fmus_any[name])
    for v in md.modelVariables:
        if v.causality != "parameter" or v.type in ("Enumeration", "Boolean", "String"):
            continue
        bounds = (None if v.min is None else float(v.min), None if v.max is None else float(v.max))
        assert bounds == RANGES.get(v.name, (None, None)), v.name


@pytest.mark.parametrize("parameter,outside,inside", [
    ("m11", 0.0, 1.0), ("Xu", -1e-9, 0.0), ("atol", 0.0, 1e-12), ("F_u_max", -1.0, 0.0),
    ("kp", 0.0, 1.0), ("path_radius", 0.0, 1.0)])
def test_the_bounds_are_the_checks_of_the_core(fmus_any, parameter, outside, inside):
    """A value outside [min, max] is refused when initialization ends, the bound itself
    (for >= 0) or a value just inside is accepted: the declared range is the FMU's."""
    filename = fmus_any["AUVClosedLoop"]
    v = {x.name: x for x in read_model_description(filename).modelVariables}[parameter]
    assert outside < float(v.min) <= inside
    with pytest.raises(FMICallException):
        simulate_fmu(filename, stop_time=0.5, output_interval=0.5,
                     start_values={parameter: outside}, logger=lambda *a: None)
    f = simulate_fmu(filename, stop_time=0.5, output_interval=0.5,
                     start_values={parameter: inside})
    assert len(f) == 2


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_initial_unknowns_carry_their_dependencies(fmus_any, name):
    md = read_model_description(fmus_any[name])
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    assert all(u.dependencies is not None for u in md.initialUnknowns)  # never "all"
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    solver = {"rtol", "atol", "method"}
    for n, d in deps.items():
        assert not d & solver, n  # nothing is integrated at the start time
    if name == "AUVClosedLoop":  # the disturbance acts on the derivatives only
        assert all(not d & inputs for d in deps.values())
        assert {"m11", "path_radius", "x_e0", "controller"} <= deps["x"]
        assert not deps["x_R"] & {"x_e0", "controller", "kp"}  # the generator's only
    if name == "AUVTracker":  # direct feedthrough of the measured state
        assert deps["F_u"] & inputs == set(STATE)
        assert deps["x_R"] & inputs == set()
        assert {"m22", "path_radius", "formulation"} <= deps["x_R"]
        assert not deps["x_R"] & {"controller", "kp", "lookahead"}
        assert all(deps[e] & inputs == {s} for e, s in zip(ERR, STATE))
    if name == "AUVPlant":
        assert deps["x"] == {"x0"} and deps["psi"] == {"psi0"} and deps["r"] == {"r0"}
        assert deps["u_r"] == {"u0", "psi0", "V_cx", "V_cy"}
        assert deps["u"] == {"u0", "v0", "psi0", "V_cx", "V_cy"}
        assert deps["der(u_r)"] & inputs == {"F_u", "X_ext", "X_I", "Y_I", "V_cx", "V_cy"}
        assert set(VEHICLE) <= deps["der(r)"]


def test_wrapped_psi_e_is_declared_discrete(fmus_any):
    for name in ("AUVClosedLoop", "AUVTracker"):
        vars_ = {v.name: v for v in read_model_description(fmus_any[name]).modelVariables}
        assert vars_["psi_e"].variability == "discrete"
        assert vars_["psi"].variability == vars_["psi_R"].variability == "continuous"
    # the premise: psi_e does jump by 2 pi while psi - psi_R is continuous (a reference
    # turning once, a vehicle lagging across the +-pi seam)
    f = simulate_fmu(fmus_any["AUVClosedLoop"], output_interval=0.5, stop_time=100.0,
                     start_values=dict(psi_e0=3.0))
    assert np.max(np.abs(np.diff(f["psi_e"]))) > math.pi
    # while psi - psi_R changes by less than pi between samples, even in the start
    # transient (the yaw rate the controller commands from a 3 rad error)
    assert np.max(np.abs(np.diff(f["psi"] - f["psi_R"]))) < math.pi


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_generation_date_copyright_and_license(fmus_any, name):
    md = read_model_description(fmus_any[name])
    assert md.copyright == "Copyright (c) 2026, the auvtrack developers"
    assert md.license == "BSD-3-Clause"
    assert len(md.generationDateAndTime) == 20 and md.generationDateAndTime.endswith("Z")
    assert md.generationDateAndTime[4] == "-" and md.generationDateAndTime[10] == "T"


@pytest.mark.parametrize("tolerance,expected", [(None, "the rtol parameter, 1e-08"),
                                                (1e-4, "rtol = 1e-04 (defined by")])
def test_the_tolerance_used_is_logged_at_enter_initialization_mode(fmus_any, tolerance,
                                                                  expected):
    inst = Instance(fmus_any["AUVPlant"], logging_on=True)
    inst.enter_initialization(tolerance=tolerance)
    solver = [m for s, c, m in inst.log.messages if c == "logSolver"]
    inst.free()
    assert len(solver) == 1 and expected in solver[0], solver
    entry = "EnterInitializationMode" if inst.version == 3 else "SetupExperiment"
    assert f"fmi{inst.version}{entry}" in solver[0]
