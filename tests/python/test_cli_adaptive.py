"""``auvtrack simulate --controller adaptive``: the AdaptiveInverseDynamicsController the
options build (gains, look-ahead distance, Gamma, bounds, limits), the estimates as CSV
columns and in the summary, the paper circle under 30 % parameter mismatch and a
constant inertial force where it beats the look-ahead controller
(docs/theory.md#adaptive-inverse-dynamics), ``--inertial-force``, ``--metrics-window``
and the usage errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import auvtrack as at
from auvtrack.cli import options
from auvtrack.cli.parser import build_parser
from auvtrack.cli.simulate import scenario_from_args
from test_cli_errors import one_line, run  # the in-process command and its one-line error

from cli_helpers import assert_user_error, read_csv
from cli_helpers import run as run_process

PAPER = at.VehicleParams.paper()
Adaptive = at.AdaptiveInverseDynamicsController
NAMES = ("m11", "m22", "Xu", "Xuu", "m33", "k_m11", "k_Yv", "k_Yvv", "m11_minus_m22", "Nr",
         "Nrr", "X_I", "Y_I", "k_X_I", "k_Y_I")
PARAM_NAMES = ("m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr")
#: The plant of the mismatch scenario: every parameter 30 % above the controller's.
TRUTH = at.VehicleParams(**{n: 1.3 * getattr(PAPER, n) for n in PARAM_NAMES})
PLANT = tuple(a for n in PARAM_NAMES for a in ("--plant-param", f"{n}={getattr(TRUTH, n)!r}"))
#: The paper circle with K_P = 1, K_D = 2, from the initial error (0.5, 1, 1), under the
#: mismatch and the inertial force (2, -1) N: the core's comparison, at dt = 1 s.
CIRCLE = ("--kp", "1", "--kd", "2", "--initial-error", "0.5", "1", "1", *PLANT,
          "--inertial-force", "2", "-1", "--t-end", "600", "--dt", "1")
FORCE = at.InertialForce(2.0, -1.0)


def simulate(tmp_path, *argv, name="run.csv"):
    """Run ``auvtrack simulate ARGV --out FILE`` in-process: (stdout, the CSV columns)."""
    out_file = tmp_path / name
    status, out, err = run(["simulate", *argv, "--out", out_file])
    assert status == 0, err
    return out, read_csv(out_file)


def controller_of(*argv, params=PAPER):
    args = build_parser().parse_args(["simulate", *map(str, argv)])
    return options.build_controller(args, params, options.build_path(args))


def api_run(controller, **kwargs):
    """The mismatch scenario through the Python API."""
    return at.simulate(TRUTH, at.Circle(), controller, 600.0, 1.0, initial_error=(0.5, 1.0, 1.0),
                       disturbance=FORCE, **kwargs)


def usage_error(*argv):
    """The one-line error of ``auvtrack simulate ARGV`` (exit status 2, nothing printed)."""
    status, out, err = run(["simulate", "--t-end", "1", *argv])
    assert status == 2 and out == "", (status, out, err)
    return one_line(err)


# ------------------------------------------------------------------ what the options build


def test_options_build_the_adaptive_controller():
    c = controller_of("--controller", "adaptive", "--kp", "1", "--kd", "2", "3",
                      "--lookahead", "1.5", "--F-u-max", "400", "--F-r-max", "50")
    expected = Adaptive(PAPER, kp=1.0, kd=(2.0, 3.0), lookahead=1.5, F_u_max=400.0, F_r_max=50.0)
    assert isinstance(c, Adaptive)
    assert c == expected and repr(c) == repr(expected)
    assert (c.kp, c.kd, c.lookahead) == ((1.0, 1.0), (2.0, 3.0), 1.5)
    # no adaptation options: the library's default Gamma and bounds
    np.testing.assert_array_equal(c.gamma, Adaptive.default_gamma(PAPER))
    np.testing.assert_array_equal(c.bounds, Adaptive.default_bounds(PAPER))
    # without gains: the paper's, as the look-ahead controller's
    d = controller_of("--controller", "adaptive")
    assert d == Adaptive(PAPER, kp=25.0, kd=5.0, lookahead=1.0)
    assert (d.F_u_max, d.F_r_max) == (None, None)
    assert d.theta_names == NAMES == options.theta_names()


def test_adaptation_scale_and_gains_set_gamma():
    c = controller_of("--controller", "adaptive", "--adaptation-scale", "2",
                      "--adaptation-gain", "X_I=1e4", "--adaptation-gain", "Nr=7.5")
    gamma = 2.0 * Adaptive.default_gamma(PAPER)
    gamma[NAMES.index("X_I")] = 1e4
    gamma[NAMES.index("Nr")] = 7.5
    np.testing.assert_array_equal(c.gamma, gamma)
    assert c == Adaptive(PAPER, kp=25.0, kd=5.0, gamma=gamma)
    # an entry alone keeps the others' defaults
    d = controller_of("--controller", "adaptive", "--adaptation-gain", "m11=3")
    np.testing.assert_array_equal(d.gamma[1:], Adaptive.default_gamma(PAPER)[1:])
    assert d.gamma[0] == 3.0


def test_adaptation_bounds_replace_single_boxes():
    c = controller_of("--controller", "adaptive", "--adaptation-bounds", "m11=150,400",
                      "--adaptation-bounds", "X_I=-10,10")
    bounds = Adaptive.default_bounds(PAPER)
    bounds[:, NAMES.index("m11")] = (150.0, 400.0)
    bounds[:, NAMES.index("X_I")] = (-10.0, 10.0)
    np.testing.assert_array_equal(c.bounds, bounds)
    assert c == Adaptive(PAPER, kp=25.0, kd=5.0, bounds=bounds)


def test_a_zero_drag_needs_its_box():
    """A zero nominal drag has no default box: the CLI asks for it, and with it the other
    boxes are the library's defaults (which do not depend on that drag)."""
    line = usage_error("--controller", "adaptive", "--param", "Xuu=0")
    assert line.startswith("auvtrack simulate: error: --controller adaptive: the estimate(s) "
                           "Xuu have a zero nominal value")
    assert "give --adaptation-bounds Xuu=LOW,HIGH" in line
    no_Xuu = at.VehicleParams(**{**{n: getattr(PAPER, n) for n in PARAM_NAMES}, "Xuu": 0.0})
    c = controller_of("--controller", "adaptive", "--adaptation-bounds", "Xuu=0,50",
                      params=no_Xuu)
    bounds = Adaptive.default_bounds(PAPER)
    bounds[:, NAMES.index("Xuu")] = (0.0, 50.0)
    assert c == Adaptive(no_Xuu, kp=25.0, kd=5.0, bounds=bounds)


def test_the_controller_uses_the_reference_params_not_the_plant_params():
    args = build_parser().parse_args(["simulate", "--controller", "adaptive",
                                      "--param", "m11=220", "--plant-param", "m22=300"])
    s = scenario_from_args(args)
    assert s.controller.params.m11 == 220.0
    assert s.controller.params.m22 == PAPER.m22
    assert s.plant_params.m22 == 300.0


# ------------------------------------------------------------------ end to end


@pytest.fixture(scope="module")
def circle(tmp_path_factory):
    """The CLI's mismatch runs (adaptive and look-ahead): stdout, CSV, metrics JSON."""
    tmp_path = tmp_path_factory.mktemp("adaptive")
    runs = {}
    for controller in ("adaptive", "lookahead"):
        json_file = tmp_path / f"{controller}.json"
        out, csv = simulate(tmp_path, "--controller", controller, *CIRCLE, "--metrics",
                            "--metrics-window", "300", "600", "--metrics-json", json_file,
                            name=f"{controller}.csv")
        runs[controller] = (out, csv, json.loads(json_file.read_text()))
    return runs


def test_the_estimates_are_csv_columns_equal_to_the_api_run(circle):
    _, csv, _ = circle["adaptive"]
    header = list(csv)
    assert header[-len(NAMES):] == list(NAMES)
    res = api_run(Adaptive(PAPER, kp=1.0, kd=2.0))
    assert tuple(res.theta_hat) == NAMES
    for name in NAMES:
        np.testing.assert_array_equal(csv[name], res.theta_hat[name])
    np.testing.assert_array_equal(csv["x"], res.x)
    np.testing.assert_array_equal(csv["F_u"], res.F_u)
    # the estimates start at the nominal parameters (no force bias) and move
    np.testing.assert_array_equal([csv[n][0] for n in NAMES], Adaptive.theta_of(PAPER))
    assert csv["X_I"][-1] != 0.0
    # a stateless controller adds no columns
    _, fixed, _ = circle["lookahead"]
    assert list(fixed) == header[: -len(NAMES)]


def test_adaptive_beats_lookahead_under_mismatch_and_an_inertial_force(circle):
    adaptive, fixed = circle["adaptive"][2], circle["lookahead"][2]
    # e_L_rms over 300 .. 600 s: the core's test measured a ratio of about 0.047 at this
    # scenario (dt 0.1 s; the output step does not change the run, only the samples)
    assert fixed["e_L_rms"] > 1e-3
    assert adaptive["e_L_rms"] < fixed["e_L_rms"] / 5.0, (adaptive["e_L_rms"], fixed["e_L_rms"])
    # the windowed metrics are the API's
    res = api_run(Adaptive(PAPER, kp=1.0, kd=2.0))
    expected = res.metrics(window=(300.0, 600.0))
    assert adaptive["e_L_rms"] == expected["e_L_rms"]
    assert adaptive["e_L_max"] == expected["e_L_max"]
    assert res.metrics()["e_L_rms"] != expected["e_L_rms"]  # the window is applied
    out = circle["adaptive"][0]
    printed = {line.split("=")[0].strip(): line for line in out.splitlines() if " = " in line}
    value = float(printed["e_L_rms"].split("=")[1].split()[0])
    assert value == pytest.approx(expected["e_L_rms"], rel=5e-5)  # 5 significant digits


def test_the_summary_prints_nominal_and_final_estimates(circle):
    out, csv, _ = circle["adaptive"]
    lines = out.splitlines()
    assert lines[0] == "circle path, adaptive controller, t = 0 .. 600 s, 601 samples"
    start = lines.index(
        "estimates theta_hat, nominal -> final (docs/theory.md#adaptive-inverse-dynamics):")
    block = []
    for line in lines[start + 1:]:
        if not line.startswith("  ") or " = " in line:
            break
        assert len(line) <= 88
        block.append(line.strip().rstrip(","))
    items = ", ".join(block).split(", ")
    assert [item.split()[0] for item in items] == list(NAMES)
    for item, name, theta0 in zip(items, NAMES, Adaptive.theta_of(PAPER)):
        _, nominal, arrow, final = item.split()
        assert arrow == "->"
        assert float(nominal) == pytest.approx(theta0, rel=5e-5, abs=1e-300)
        assert float(final) == pytest.approx(csv[name][-1], rel=5e-5)
    # no estimates for a stateless controller
    assert "estimates" not in circle["lookahead"][0]


def test_inertial_force_is_the_apis_inertial_force(tmp_path):
    argv = ("--initial-error", "0.5", "1", "1", "--t-end", "30", "--dt", "1")
    _, csv = simulate(tmp_path, *argv, "--inertial-force", "2", "-1")
    res = at.simulate(PAPER, at.Circle(), at.InverseDynamicsController(PAPER, kp=25.0, kd=5.0),
                      30.0, 1.0, initial_error=(0.5, 1.0, 1.0), disturbance=FORCE)
    for name in ("x", "y", "psi", "F_u", "X_ext", "Y_ext", "N_ext"):
        np.testing.assert_array_equal(csv[name], getattr(res, name))
    # fixed in the inertial frame: the body components turn with the heading
    psi = csv["psi"]
    np.testing.assert_allclose(csv["X_ext"], 2.0 * np.cos(psi) - np.sin(psi), atol=1e-14)
    np.testing.assert_allclose(csv["Y_ext"], -2.0 * np.sin(psi) - np.cos(psi), atol=1e-14)
    assert np.all(csv["N_ext"] == 0.0)
    # not the body-frame force of the same components
    _, body = simulate(tmp_path, *argv, "--disturbance", "2", "-1", "0", name="body.csv")
    assert np.all(body["X_ext"] == 2.0)
    assert np.max(np.abs(body["x"] - csv["x"])) > 1e-3


def test_metrics_window_of_a_short_run(tmp_path):
    json_file = tmp_path / "m.json"
    status, out, err = run(["simulate", "--initial-error", "0.5", "1", "1", "--t-end", "20",
                            "--metrics-json", json_file, "--metrics-window", "5", "12.5",
                            "--quiet"])
    assert status == 0 and out == "", err
    got = json.loads(json_file.read_text())
    args = build_parser().parse_args(["simulate", "--initial-error", "0.5", "1", "1",
                                      "--t-end", "20"])
    res = scenario_from_args(args).run()
    expected = res.metrics(window=(5.0, 12.5))
    assert got["e_p_rms"] == expected["e_p_rms"] != res.metrics()["e_p_rms"]
    assert got["F_u_peak"] == expected["F_u_peak"]


# ------------------------------------------------------------------ usage errors


@pytest.mark.parametrize("controller, extra, option", [
    ("lookahead", ("--adaptation-gain", "m11=1"), "--adaptation-gain"),
    ("paper", ("--adaptation-scale", "2"), "--adaptation-scale"),
    ("los", ("--adaptation-bounds", "m11=100,300"), "--adaptation-bounds"),
    ("alos", ("--adaptation-scale", "0.5"), "--adaptation-scale"),
    ("adaptive", ("--lookahead-distance", "3"), "--lookahead-distance"),
    ("adaptive", ("--U-d", "0.3"), "--U-d"),
    ("adaptive", ("--los-gain", "omega_f=1"), "--los-gain"),
])
def test_options_of_another_controller_are_usage_errors(controller, extra, option):
    line = usage_error("--path", "line", "--controller", controller, *extra)
    assert line.startswith(f"auvtrack simulate: error: {option} applies to ")
    assert f"not to --controller {controller}" in line


@pytest.mark.parametrize("extra, fragments", [
    (("--adaptation-gain", "theta=1"),
     ("--adaptation-gain: unknown estimate 'theta'", "m11", "k_Y_I")),
    (("--adaptation-gain", "m11=0"), ("--adaptation-gain m11: must be a finite number > 0",)),
    (("--adaptation-gain", "X_I=-2"), ("--adaptation-gain X_I: must be a finite number > 0",)),
    (("--adaptation-gain", "m11=nan"), ("--adaptation-gain m11: must be a finite number",)),
    (("--adaptation-gain", "m11=fast"), ("--adaptation-gain m11: 'fast' is not a number",)),
    (("--adaptation-gain", "m11"), ("--adaptation-gain expects NAME=VALUE",)),
    (("--adaptation-scale", "1e308"),
     ("--adaptation-scale 1e+308: Gamma_m11 = 1e+308 x 6450 must be a finite number > 0",)),
    (("--adaptation-bounds", "m11=100"), ("--adaptation-bounds expects NAME=LOW,HIGH",)),
    (("--adaptation-bounds", "m11=1,2,3"), ("--adaptation-bounds expects NAME=LOW,HIGH",)),
    (("--adaptation-bounds", "mass=1,2"), ("--adaptation-bounds: unknown estimate 'mass'",)),
    (("--adaptation-bounds", "m11=100,x"),
     ("--adaptation-bounds m11: '100,x' is not two numbers LOW,HIGH",)),
    (("--adaptation-bounds", "m11=100,inf"), ("--adaptation-bounds m11: must be a finite",)),
    (("--adaptation-bounds", "m11=300,100"),
     ("--adaptation-bounds m11: LOW must be < HIGH (got 300 and 100)",)),
    (("--adaptation-bounds", "m11=300,400"),
     ("--adaptation-bounds: entry 0 (m11) [300, 400] must contain the nominal value 215",)),
    (("--adaptation-bounds", "m33=-1,100"), ("--adaptation-bounds: entry 4 (m33)",)),
    (("--adaptation-bounds", "m11_minus_m22=-100,1"),
     ("--adaptation-bounds: entry 8 (m11_minus_m22)", "m11 < m22")),
    (("--kp", "1", "2", "3"),
     ("--kp takes 1 value or 2 (one per axis) for --controller adaptive",)),
])
def test_bad_adaptive_values_name_the_option(extra, fragments):
    line = usage_error("--controller", "adaptive", *extra)
    for fragment in fragments:
        assert fragment in line, line


@pytest.mark.parametrize("argv, fragment", [
    (("--controller", "adaptive", "--adaptation-scale", "0"),
     "argument --adaptation-scale: must be a finite number > 0"),
    (("--controller", "adaptive", "--adaptation-scale", "-1"),
     "argument --adaptation-scale: must be a finite number > 0"),
    (("--inertial-force", "1", "nan"), "argument --inertial-force: must be a finite number"),
    (("--inertial-force", "2", "-1", "--disturbance", "0", "0", "0"),
     "--inertial-force and --disturbance: give one of them"),
    (("--metrics-window", "0", "1"), "--metrics-window applies to --metrics and --metrics-json"),
    (("--metrics", "--metrics-window", "1", "0.5"), "--metrics-window: (t_a, t_b) must be"),
    (("--metrics", "--metrics-window", "0", "5"), "--metrics-window: (t_a, t_b) = (0, 5) must lie"),
    (("--controller", "paper", "--lookahead", "2"),
     "--lookahead applies to --controller lookahead and adaptive only, not to --controller paper"),
    (("--path", "line", "--controller", "los", "--kp", "2"),
     "--kp applies to the inverse-dynamics controllers (lookahead, paper, adaptive) only"),
])
def test_other_usage_errors(argv, fragment):
    assert fragment in usage_error(*argv)


def test_the_console_script_exits_with_status_2():
    proc = run_process("simulate", "--controller", "lookahead", "--adaptation-scale", "2",
                       script=True)
    assert_user_error(proc, 2, "--adaptation-scale applies to --controller adaptive only")


def test_help_lists_the_adaptive_options():
    status, out, _ = run(["simulate", "--help"])
    assert status == 0
    text = " ".join(out.split())
    assert "adaptive inverse dynamics (--controller adaptive; " \
           "docs/theory.md#adaptive-inverse-dynamics)" in text
    for option in ("--adaptation-scale FACTOR", "--adaptation-gain NAME=VALUE",
                   "--adaptation-bounds NAME=LOW,HIGH", "--inertial-force X Y",
                   "--metrics-window T_A T_B"):
        assert option in text, option
