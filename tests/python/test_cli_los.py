"""``auvtrack simulate --controller los|ilos|alos``: the LOSController the options build
(look-ahead distance, U_d, gains, actuator limits, the path of --path), end-to-end runs
on a line and on a waypoint file (convergence from the CSV, the internal states as
columns, the summary, plot and metrics), the steady LOS offset in a cross current that
ILOS removes (docs/guidance.md#line-of-sight-guidance), and the usage errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvtrack as at
from auvtrack.cli import options
from auvtrack.cli.parser import build_parser
from auvtrack.cli.simulate import scenario_from_args
from test_cli_errors import one_line, run  # the in-process command and its one-line error

from cli_helpers import assert_user_error, read_csv
from cli_helpers import run as run_process

MODES = ("los", "ilos", "alos")
#: The controller's states in CSV column order (controller.state_names), per mode.
STATES = ("tau", "psi_f", "r_f", "r_f_dot", "z_psi", "z_u")
MODE_STATES = {"los": STATES, "ilos": STATES + ("y_int",), "alos": STATES + ("beta_hat",)}
#: A 0.3 m/s line along x, the vehicle at rest 3 m to its left (the guidance tests' case).
LINE = ("--path", "line", "--speed", "0.3", "--initial-error", "0", "3", "0", "--dt", "1")
SPEED, V_C, DELTA = 0.3, 0.05, 5.0
ACROSS = ("--current", str(V_C), repr(math.pi / 2))  # 0.05 m/s toward +y, across the line
#: Collinear waypoints along the direction atan(1/2): the spline through them is that line.
COLLINEAR = [(0, 0), (40, 20), (80, 40), (120, 60), (160, 80), (200, 100)]


def simulate(tmp_path, *argv, name="run.csv"):
    """Run ``auvtrack simulate ARGV --out FILE`` in-process: (stdout, the CSV columns)."""
    out_file = tmp_path / name
    status, out, err = run(["simulate", *argv, "--out", out_file])
    assert status == 0, err
    return out, read_csv(out_file)


def api_result(*argv):
    """The run the same options describe, through the Python API."""
    return scenario_from_args(build_parser().parse_args(["simulate", *map(str, argv)])).run()


def controller_of(*argv):
    args = build_parser().parse_args(["simulate", *map(str, argv)])
    return options.build_controller(args, at.VehicleParams.paper(), options.build_path(args))


def crab_angle_unknown_current(U_d=SPEED, V_c=V_C):
    """The steady crab angle beta_c when the surge loop holds the measured surge at U_d
    (docs/guidance.md#line-of-sight-guidance): sin(beta_c) = (sqrt(U_d^2 + 4 V_c^2) - U_d)
    / (2 V_c)."""
    return math.asin((math.sqrt(U_d**2 + 4 * V_c**2) - U_d) / (2 * V_c))


def write_waypoints(tmp_path, points, name="wp.csv"):
    f = tmp_path / name
    f.write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in points))
    return f


# ------------------------------------------------------------------ what the options build


def test_options_build_the_los_controller_on_the_path():
    c = controller_of("--path", "line", "--speed", "0.4", "--controller", "ilos",
                      "--lookahead-distance", "7", "--U-d", "0.35", "--los-gain", "sigma=0.02",
                      "--los-gain", "omega_f=0.8", "--F-u-max", "40", "--F-r-max", "6")
    assert isinstance(c, at.LOSController)
    assert (c.mode, c.lookahead_distance, c.U_d) == ("ilos", 7.0, 0.35)
    assert (c.F_u_max, c.F_r_max) == (40.0, 6.0)
    assert c.path == at.StraightLine(speed=0.4)
    defaults = at.LOSController(at.VehicleParams.paper(), at.StraightLine()).gains
    assert c.gains == {**defaults, "sigma": 0.02, "omega_f": 0.8}
    # the library's defaults otherwise: Delta, U_d = the path speed (None), no limits
    d = controller_of("--path", "line", "--controller", "alos")
    assert (d.mode, d.lookahead_distance, d.U_d, d.gains) == ("alos", 5.0, None, defaults)
    assert (d.F_u_max, d.F_r_max) == (None, None)


def test_the_controller_uses_the_reference_params_not_the_plant_params():
    args = build_parser().parse_args(["simulate", "--path", "line", "--controller", "los",
                                      "--param", "m11=220", "--plant-param", "m22=300"])
    s = scenario_from_args(args)
    assert s.controller.params.m11 == 220.0
    assert s.controller.params.m22 == at.VehicleParams.paper().m22
    assert s.plant_params.m22 == 300.0


# ------------------------------------------------------------------ end to end


@pytest.mark.parametrize("mode", MODES)
def test_each_mode_converges_on_a_line(tmp_path, mode):
    out, csv = simulate(tmp_path, *LINE, "--controller", mode, "--t-end", "1000")
    # On this line the cross-track error is y. From 3 m the slowest mode (ILOS, its slow
    # pole at about -0.0127 1/s with the default gains, docs/guidance.md) is near 1e-5 m
    # at 1000 s; 1e-3 m is the convergence criterion of the guidance tests.
    assert abs(csv["y"][0] - 3.0) < 1e-12
    assert abs(csv["y"][-1]) < 1e-3
    assert abs(csv["u"][-1] - SPEED) < 1e-4  # U_d defaults to the path speed
    assert out.startswith(
        f"line path, LOS controller in mode {mode} (Delta = 5 m, U_d = the path speed), "
        "t = 0 .. 1000 s, 1001 samples\n"
    )
    assert "path following: final cross-track error" in out.splitlines()[1]
    # the internal states follow the other columns, under their names
    header = list(csv)
    assert header[-len(MODE_STATES[mode]):] == list(MODE_STATES[mode])
    assert header[: -len(MODE_STATES[mode])] == list(api_result("--t-end", "1").columns())
    # the CSV holds exactly the API's arrays, states included
    res = api_result(*LINE, "--controller", mode, "--t-end", "1000")
    assert tuple(res.controller_state) == MODE_STATES[mode]
    for name, values in res.controller_state.items():
        np.testing.assert_array_equal(csv[name], values)
    np.testing.assert_array_equal(csv["y"], res.y)


@pytest.mark.parametrize("mode", MODES)
def test_each_mode_converges_on_a_waypoint_file(tmp_path, mode):
    f = write_waypoints(tmp_path, COLLINEAR)
    out, csv = simulate(tmp_path, "--path", "waypoints", "--waypoints", f, "--waypoint-speed",
                        "0.3", "--controller", mode, "--initial-error", "0", "1", "0",
                        "--dt", "1")
    h = math.atan2(1.0, 2.0)
    cross_track = -csv["x"] * math.sin(h) + csv["y"] * math.cos(h)  # positive to the left
    duration = math.hypot(200.0, 100.0) / 0.3  # the default --t-end: the path's duration
    assert csv["t"][-1] == pytest.approx(duration, rel=1e-12)
    assert cross_track[0] == pytest.approx(math.cos(h), abs=1e-12)  # 1 m off in y
    # 745 s on a straight path (the spline through collinear points is their line): every
    # mode below the 1e-3 m criterion, ILOS (the slowest, see the line test) near 1e-4 m.
    assert abs(cross_track[-1]) < 1e-3
    assert list(csv)[-len(MODE_STATES[mode]):] == list(MODE_STATES[mode])
    # the closest point has reached the end of the path
    assert csv["tau"][-1] > duration - 1.0
    assert out.startswith(f"waypoints path, LOS controller in mode {mode} ")


def test_a_waypoint_mission_matches_the_python_api(tmp_path):
    """A path with corners (TOML file): the CLI runs the API's controller on that path."""
    f = tmp_path / "mission.toml"
    f.write_text("waypoints = [[0, 0], [20, 0], [40, 0], [60, 10], [80, 20], [100, 20]]\n")
    params = at.VehicleParams.paper()
    path = at.WaypointPath(np.array([(0, 0), (20, 0), (40, 0), (60, 10), (80, 20), (100, 20)],
                                    dtype=float), 0.3)
    for mode in MODES:
        _, csv = simulate(tmp_path, "--path", "waypoints", "--waypoints", f, "--waypoint-speed",
                          "0.3", "--controller", mode, "--U-d", "0.32", "--dt", "1",
                          name=f"{mode}.csv")
        c = at.LOSController(params, path, mode=mode, U_d=0.32)
        res = at.simulate(params, path, c, path.duration, 1.0)
        np.testing.assert_array_equal(csv["x"], res.x)
        np.testing.assert_array_equal(csv["y"], res.y)
        for name in MODE_STATES[mode]:
            np.testing.assert_array_equal(csv[name], res.controller_state[name])


def test_los_keeps_the_offset_that_ilos_removes_in_a_cross_current(tmp_path):
    beta_c = crab_angle_unknown_current()
    out, los = simulate(tmp_path, *LINE, *ACROSS, "--controller", "los", "--t-end", "1500",
                        name="los.csv")
    offset = DELTA * math.tan(beta_c)  # docs/guidance.md: y_e = Delta tan(beta_c)
    assert offset > 0.8
    # settled: the offset to the solver's tolerance (as the library's guidance tests)
    assert los["y"][-1] == pytest.approx(offset, abs=1e-6)
    assert "path following: final cross-track error 0.82229 m" in out
    _, ilos = simulate(tmp_path, *LINE, *ACROSS, "--controller", "ilos", "--t-end", "1500",
                       name="ilos.csv")
    assert abs(ilos["y"][-1]) < 1e-3
    # ILOS holds atan(sigma y_int / Delta) = beta_c instead (sigma = 0.05 m/s by default)
    assert math.atan(0.05 * ilos["y_int"][-1] / DELTA) == pytest.approx(beta_c, abs=1e-5)
    # a longer look-ahead distance scales the LOS offset; U_d with the current known
    # makes U_r = U_d, beta_c = asin(V_c / U_d)
    _, longer = simulate(tmp_path, *LINE, *ACROSS, "--controller", "los", "--t-end", "1500",
                         "--lookahead-distance", "8", name="los8.csv")
    assert longer["y"][-1] == pytest.approx(8.0 * math.tan(beta_c), abs=1e-6)
    _, known = simulate(tmp_path, *LINE, *ACROSS, "--controller", "los", "--t-end", "1500",
                        "--U-d", "0.4", "--known-current", "exact", name="known.csv")
    assert known["y"][-1] == pytest.approx(DELTA * math.tan(math.asin(V_C / 0.4)), abs=1e-6)


def test_actuator_limits_plot_and_metrics(tmp_path):
    png = tmp_path / "alos.png"
    status, out, err = run(["simulate", *LINE, "--controller", "alos", "--t-end", "200",
                            "--F-u-max", "20", "--F-r-max", "1", "--metrics", "--plot", png,
                            "--out", tmp_path / "alos.csv"])
    assert status == 0, err
    assert png.stat().st_size > 0
    csv = read_csv(tmp_path / "alos.csv")
    # unlimited, the start from rest commands about 36 N and 5 N m (see the cross-current
    # runs); limited, the forces stay at the limits
    assert np.max(np.abs(csv["F_u"])) == 20.0 and np.max(np.abs(csv["F_r"])) == 1.0
    res = api_result(*LINE, "--controller", "alos", "--t-end", "200", "--F-u-max", "20",
                     "--F-r-max", "1")
    expected = res.metrics()
    assert expected["F_u_saturated_fraction"] > 0.0
    # an LOS controller has no look-ahead point: e_L takes L = 1 m
    assert res.lookahead is None
    assert expected["e_L_final"] == at.metrics(res, lookahead=1.0)["e_L_final"]
    assert expected["e_L_final"] != at.metrics(res, lookahead=5.0)["e_L_final"]
    lines = {line.split("=")[0].strip(): line for line in out.splitlines() if " = " in line}
    printed = float(lines["e_L_final"].split("=")[1].split()[0])
    assert printed == pytest.approx(expected["e_L_final"], rel=5e-5)  # 5 significant digits


# ------------------------------------------------------------------ usage errors


@pytest.mark.parametrize("controller, extra, option", [
    ("los", ("--kp", "10"), "--kp"),
    ("ilos", ("--kd", "3", "3"), "--kd"),
    ("alos", ("--lookahead", "2"), "--lookahead"),
    ("lookahead", ("--lookahead-distance", "3"), "--lookahead-distance"),
    ("paper", ("--U-d", "0.3"), "--U-d"),
    ("lookahead", ("--los-gain", "omega_f=1"), "--los-gain"),
])
def test_options_of_the_other_controller_family_are_usage_errors(controller, extra, option):
    status, out, err = run(["simulate", "--path", "line", "--controller", controller, *extra])
    assert status == 2 and out == ""
    line = one_line(err)
    assert line.startswith(f"auvtrack simulate: error: {option} applies to ")
    assert f"not to --controller {controller}" in line


@pytest.mark.parametrize("controller, gain, fragments", [
    ("los", "sigma=0.1", ("--los-gain sigma applies to --controller ilos only",)),
    ("ilos", "gamma_a=0.1", ("--los-gain gamma_a applies to --controller alos only",)),
    ("alos", "omega=1", ("--los-gain: unknown LOS gain 'omega'", "omega_f", "k_tau")),
    ("los", "omega_f=0", ("--los-gain omega_f: must be a finite number > 0",)),
    ("ilos", "sigma=-0.05", ("--los-gain sigma: must be a finite number > 0",)),
    ("los", "kp_psi=nan", ("--los-gain kp_psi: must be a finite number",)),
    ("los", "omega_f", ("--los-gain expects NAME=VALUE",)),
    ("los", "k_u=fast", ("--los-gain k_u: 'fast' is not a number",)),
])
def test_bad_los_gains_name_the_option_and_the_gain(controller, gain, fragments):
    status, _, err = run(["simulate", "--path", "line", "--controller", controller,
                          "--los-gain", gain])
    assert status == 2
    line = one_line(err)
    for fragment in fragments:
        assert fragment in line, line


@pytest.mark.parametrize("option, value", [
    ("--lookahead-distance", "-5"),
    ("--lookahead-distance", "0"),
    ("--U-d", "0"),
    ("--U-d", "-0.3"),
    ("--U-d", "inf"),
])
def test_bad_values_name_the_option(option, value):
    status, _, err = run(["simulate", "--path", "line", "--controller", "los", option, value])
    assert status == 2
    assert f"argument {option}: must be a finite number > 0" in one_line(err)


def test_the_console_script_exits_with_status_2():
    proc = run_process("simulate", "--path", "line", "--controller", "ilos", "--kp", "4",
                       script=True)
    assert_user_error(proc, 2, "--kp applies to the inverse-dynamics controllers")
    proc = run_process("simulate", "--controller", "los", "--U-d", "-1", script=True)
    assert_user_error(proc, 2, "argument --U-d: must be a finite number > 0 (got '-1')")


def test_inverse_dynamics_runs_keep_their_defaults_and_columns():
    """--kp/--kd default to the paper's gains as before; no state columns."""
    c = controller_of("--controller", "paper")
    assert c.kp == (25.0, 25.0, 25.0) and c.kd == (5.0, 5.0, 5.0)
    res = api_result("--t-end", "1")
    assert list(res.columns())[-1] == "V_cy_dot_R"
