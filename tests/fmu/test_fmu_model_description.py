"""modelDescription.xml of the three FMUs: valid for fmpy, the documented variables with
their causality and defaults, units, ModelStructure, DefaultExperiment, GUID."""

from __future__ import annotations

import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import auvtrack as at

from fmu_helpers import PAPER_SCENARIO

VEHICLE = ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")
SOLVER = ("rtol", "atol")
PATH = ("path_type", "path_radius", "path_rate", "path_amplitude", "path_phase",
        "path_speed", "path_heading", "path_x0", "path_y0", "waypoints", "waypoint_closed",
        "waypoint_degree")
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
    current_seed=0, waypoint_degree=5, lookahead_distance=5, U_d=0,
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
        if n in ("path_type", "controller", "current_model", "current_seed", "waypoint_degree"):
            assert v.type == "Integer"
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
