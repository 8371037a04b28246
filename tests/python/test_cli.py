"""The ``auvtrack`` command line, run as a user runs it: in a subprocess.

Exit codes (0 success, 2 usage errors and ValueError, 1 runtime failures), one-line error
messages, and every ``simulate`` / ``reference`` option round-tripped against the
equivalent Python call (the CSV must hold exactly the arrays the API returns: the same
C++ code runs in both, and the CSV writes 17 significant digits).
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest

import auvtrack as at
from auvtrack import result as at_result

from cli_helpers import SCRIPT, assert_user_error, read_csv, run
from helpers import PAPER_CIRCLE

REF_NAMES = [n for n in at_result.REFERENCE_SIGNALS if n != "t"]
ROOT = Path(__file__).resolve().parents[2]


def expected_columns(res):
    """The CSV naming rule (docs/cli.md), built here independently of auvtrack.tables:
    the SimulationResult attributes, then the reference fields with the suffix _R."""
    cols = {name: np.asarray(getattr(res, name)) for name in at_result.SIGNALS}
    for name in REF_NAMES:
        cols[name + "_R"] = np.asarray(getattr(res.reference, name))
    return cols


def assert_same_columns(csv_cols, expected):
    assert list(csv_cols) == list(expected)
    for name, values in expected.items():
        np.testing.assert_array_equal(csv_cols[name], values, err_msg=name)


# ------------------------------------------------------------------ basics


def test_console_script_is_installed_and_reports_the_version():
    assert SCRIPT.exists(), f"console script {SCRIPT} missing"
    for proc in (run("--version", script=True), run("--version")):
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == f"auvtrack {at.__version__}"


@pytest.mark.parametrize("command", [
    [], ["paper"], ["simulate"], ["reference"], ["fmu"],
    ["fmu", "list"], ["fmu", "export"], ["fmu", "check"],
])
def test_every_command_has_help_with_examples(command):
    proc = run(*command, "--help")
    assert proc.returncode == 0, proc.stderr
    assert "usage: auvtrack" in proc.stdout
    assert "examples:" in proc.stdout
    example_lines = [line.strip() for line in proc.stdout.splitlines()
                     if line.strip().startswith("auvtrack ")]
    assert example_lines, proc.stdout
    if command:
        assert any(line.startswith("auvtrack " + " ".join(command)) for line in example_lines)


UNSHIPPED = re.compile(r"\bSPEC\b|SPEC\.md|\bissue [0-9]|DEVELOPERS|\bcommit [0-9a-f]{7}",
                       re.IGNORECASE)


@pytest.mark.parametrize("command", [
    [], ["paper"], ["simulate"], ["reference"], ["fmu"],
    ["fmu", "list"], ["fmu", "export"], ["fmu", "check"],
])
def test_help_cites_only_shipped_documents(command):
    text = run(*command, "--help").stdout
    assert not UNSHIPPED.search(text), UNSHIPPED.search(text).group(0)
    for ref in re.findall(r"docs/[a-z]+\.md", text):
        assert (ROOT / ref).is_file(), ref


def test_simulate_defaults_are_the_paper_scenario():
    """simulate builds an auvtrack.Scenario; its defaults with the paper's initial error
    are Scenario.paper()."""
    from auvtrack.cli import build_parser
    from auvtrack.cli.simulate import scenario_from_args

    args = build_parser().parse_args(["simulate", "--initial-error", "0.5", "1", "1"])
    assert scenario_from_args(args) == at.Scenario.paper()
    args = build_parser().parse_args(["simulate", "--path", "line", "--disturbance", "1", "2",
                                      "3", "--method", "bdf", "--u-R0", "0.05"])
    s = scenario_from_args(args)
    assert s.path == at.StraightLine() and s.t_end == 100.0 and s.initial_error is None
    assert (s.disturbance, s.method, s.u_R0) == ((1.0, 2.0, 3.0), "bdf", 0.05)


def test_simulate_help_lists_every_option_of_the_issue():
    text = run("simulate", "--help").stdout
    for option in ("--path", "--radius", "--rate", "--amplitude", "--phase", "--center",
                   "--start", "--heading", "--speed", "--controller", "--kp", "--kd",
                   "--lookahead", "--F-u-max", "--F-r-max", "--t-end", "--dt",
                   "--initial-error", "--disturbance", "--param", "--params", "--out",
                   "--plot"):
        assert option in text, option


# ------------------------------------------------------------------ errors


@pytest.mark.parametrize("args, fragments", [
    (["frobnicate"], ["invalid choice"]),
    (["simulate", "--no-such-option"], ["unrecognized arguments"]),
    (["simulate", "--dt", "abc"], ["--dt", "invalid float"]),
    (["simulate", "--path", "spiral"], ["--path", "invalid choice"]),
    (["simulate", "--path", "line", "--radius", "5"], ["--radius", "--path line"]),
    (["simulate", "--path", "circle", "--speed", "1"], ["--speed", "--path circle"]),
    (["simulate", "--controller", "paper", "--lookahead", "2"], ["--lookahead"]),
    (["simulate", "--kp", "1", "2", "3"], ["--kp", "2"]),
    (["simulate", "--initial-error", "1", "2"], ["--initial-error", "3 values"]),
    (["simulate", "--initial-velocity", "fast"], ["--initial-velocity"]),
    (["simulate", "--param", "m11"], ["--param", "NAME=VALUE"]),
    (["simulate", "--param", "m11=heavy"], ["--param", "not a number"]),
    (["simulate", "--param", "mass=3"], ["unknown vehicle parameter", "mass"]),
    (["simulate", "--param", "m=200", "--param", "m11=200"], ["either"]),
    (["simulate", "--params", "no-such-file.toml"], ["no such file"]),
    (["fmu"], ["missing"]),
    ([], ["missing COMMAND"]),
])
def test_usage_errors_exit_2_with_one_line(args, fragments):
    assert_user_error(run(*args), 2, *fragments)


@pytest.mark.parametrize("args, fragments", [
    # values the option's type (non-finite, non-positive) or the library (ValueError)
    # rejects, naming the option or the parameter
    (["simulate", "--rate", "0", "--t-end", "1"], ["rate"]),
    (["simulate", "--radius", "-1", "--t-end", "1"], ["radius"]),
    (["simulate", "--dt", "0"], ["dt"]),
    (["simulate", "--t-end", "1", "--dt", "2"], ["dt"]),
    (["simulate", "--kp", "-1", "--t-end", "1"], ["kp"]),
    (["simulate", "--F-u-max", "0", "--t-end", "1"], ["--F-u-max", "> 0"]),
    (["simulate", "--param", "m11=300", "--t-end", "1"], ["m11", "m22"]),
    (["simulate", "--param", "Xu=-1", "--t-end", "1"], ["Xu"]),
    (["simulate", "--rtol", "nan", "--t-end", "1"], ["rtol"]),
    (["simulate", "--initial-error", "0", "0", "0", "--initial-state", "0", "0", "0", "0",
      "0", "0", "--t-end", "1"], ["initial"]),
    (["reference", "--path", "figure-eight", "--formulation", "paper", "--t-end", "1"],
     ["sideslip"]),
    (["reference", "--gamma0", "0.1", "--u-R0", "0.05", "--t-end", "1"], ["gamma0"]),
])
def test_rejected_values_exit_2_with_one_line(args, fragments):
    assert_user_error(run(*args), 2, *fragments)


def test_bad_toml_exits_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle\nm11 = 1\n")
    assert_user_error(run("simulate", "--params", bad), 2, "invalid TOML")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text("[vehicle]\nm11 = \"heavy\"\n")
    assert_user_error(run("simulate", "--params", wrong), 2, "m11", "number")
    table = tmp_path / "table.toml"
    table.write_text("[boat]\nm11 = 200\n")
    assert_user_error(run("simulate", "--params", table), 2, "boat")


def test_infeasible_reference_exits_1():
    # A small figure-eight driven fast: the path decelerates harder than the sway drag can
    # follow and the side-slip angle reaches pi/2 (u_R = 0) after about 0.54 s:
    # InfeasibleReferenceError (a RuntimeError) is a runtime failure, exit 1, one line
    # naming the error and the time.
    p = at.VehicleParams.paper()
    path = at.FigureEight(amplitude=1.0, rate=1.0)
    with pytest.raises(at.InfeasibleReferenceError) as info:
        at.ReferenceGenerator(p, path).sample(10.0, 0.1)
    assert 0.5 < info.value.time < 0.6
    args = ["--path", "figure-eight", "--rate", "1", "--amplitude", "1", "--t-end", "10"]
    assert_user_error(run("reference", *args), 1, "InfeasibleReferenceError", str(info.value))
    # The closed loop meets the same infeasibility at the same time.
    with pytest.raises(at.InfeasibleReferenceError) as info:
        at.simulate(p, path, at.InverseDynamicsController(p, kp=25.0, kd=5.0), t_end=10.0,
                    dt=0.1)
    assert 0.5 < info.value.time < 0.6
    assert_user_error(run("simulate", *args), 1, "InfeasibleReferenceError", str(info.value))


def test_solver_failure_exits_1():
    # Far too strict a tolerance for double precision: CVODE gives up (SolverError).
    proc = run("simulate", "--initial-error", "0.5", "1", "1", "--rtol", "1e-30",
               "--atol", "1e-40", "--t-end", "5")
    assert_user_error(proc, 1, "SolverError")


def test_unwritable_output_exits_1(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = run("simulate", "--t-end", "1", "--out", blocker / "sub" / "x.csv")
    assert_user_error(proc, 1, "cannot write")
    proc = run("paper", "--out", blocker / "sub")
    assert_user_error(proc, 1, "cannot create")


# ------------------------------------------------------------------ simulate round trips

TOML = """\
# custom vehicle: the controller's model ([vehicle]) and the plant's deviations ([plant])
[vehicle]
m11 = 200.0
Yv = 110
Nrr = 90.0

[plant]
Nr = 55.0
"""


def _paper():
    return at.VehicleParams.paper()


def _case_figure_eight(tmp):
    (tmp / "auv.toml").write_text(TOML)
    args = ["--path", "figure-eight", "--amplitude", "15", "--rate", "0.02", "--phase", "0.3",
            "--center", "1", "-2", "--kp", "20", "30", "--kd", "6", "7", "--lookahead", "1.5",
            "--F-u-max", "300", "--F-r-max", "60", "--t-end", "40", "--dt", "0.2",
            "--initial-error", "0.3", "-0.2", "0.1", "--disturbance", "1", "-2", "0.1",
            "--params", "auv.toml", "--param", "Xu=75", "--plant-param", "m22=280"]
    params = at.VehicleParams(m11=200.0, m22=265.0, m33=80.0, Xu=75.0, Xuu=100.0, Yv=110.0,
                              Yvv=200.0, Nr=50.0, Nrr=90.0)
    plant = at.VehicleParams(m11=200.0, m22=280.0, m33=80.0, Xu=75.0, Xuu=100.0, Yv=110.0,
                             Yvv=200.0, Nr=55.0, Nrr=90.0)
    ctrl = at.InverseDynamicsController(params, kp=(20.0, 30.0), kd=(6.0, 7.0), lookahead=1.5,
                                        F_u_max=300.0, F_r_max=60.0)
    path = at.FigureEight(amplitude=15.0, rate=0.02, center=(1.0, -2.0), phase=0.3)
    res = at.simulate(plant, path, ctrl, t_end=40.0, dt=0.2, initial_error=(0.3, -0.2, 0.1),
                      disturbance=(1.0, -2.0, 0.1))
    # the limits are active, so the round trip shows they were passed on
    assert np.max(np.abs(res.F_u)) == 300.0 and np.max(np.abs(res.F_r)) == 60.0
    return args, res


def _case_line_paper_controller(tmp):
    args = ["--path", "line", "--start", "1", "2", "--heading", "0.5", "--speed", "0.3",
            "--controller", "paper", "--kp", "10", "12", "4", "--kd", "4",
            "--initial-state", "1.2", "2.5", "0.3", "0.1", "0", "0", "--t-end", "30",
            "--dt", "0.5", "--method", "bdf", "--rtol", "1e-9", "--atol", "1e-11"]
    p = _paper()
    ctrl = at.PaperInverseDynamicsController(p, kp=(10.0, 12.0, 4.0), kd=4.0)
    res = at.simulate(p, at.StraightLine(start=(1.0, 2.0), heading=0.5, speed=0.3), ctrl,
                      t_end=30.0, dt=0.5, initial_state=(1.2, 2.5, 0.3, 0.1, 0.0, 0.0),
                      method="bdf", rtol=1e-9, atol=1e-11)
    return args, res


def _case_circle_paper_formulation(tmp):
    # t_end not a multiple of dt: t_end itself is the last row
    args = ["--radius", "12", "--rate", "-0.015", "--phase", "1", "--center", "3", "4",
            "--initial-error", "0.1", "0.2", "0.05", "--initial-velocity", "reference",
            "--formulation", "paper", "--u-R0", "0.05", "--t-end", "25.5", "--dt", "0.3"]
    p = _paper()
    res = at.simulate(p, at.Circle(radius=12.0, rate=-0.015, center=(3.0, 4.0), phase=1.0),
                      at.InverseDynamicsController(p, kp=25.0, kd=5.0), t_end=25.5, dt=0.3,
                      initial_error=(0.1, 0.2, 0.05), initial_velocity="reference",
                      formulation="paper", u_R0=0.05)
    assert res.t[-1] == 25.5
    return args, res


def _case_six_errors(tmp):
    args = ["--initial-error", "0.1", "0", "0", "0.01", "0", "0", "--t-end", "12",
            "--gamma0", "0.01"]
    p = _paper()
    res = at.simulate(p, at.Circle(), at.InverseDynamicsController(p, kp=25.0, kd=5.0),
                      t_end=12.0, dt=0.1, initial_error=(0.1, 0.0, 0.0, 0.01, 0.0, 0.0),
                      gamma0=0.01)
    return args, res


def _case_given_velocity_rigid_body(tmp):
    args = ["--initial-error", "0", "0.5", "0", "--initial-velocity", "0.05", "0", "0",
            "--param", "m=190", "--param", "X_udot=-25", "--t-end", "8", "--dt", "0.25"]
    p = at.VehicleParams.from_rigid_body(m=190.0, Iz=50.0, X_udot=-25.0, Y_vdot=-80.0,
                                         N_rdot=-30.0, Xu=70.0, Xuu=100.0, Yv=100.0,
                                         Yvv=200.0, Nr=50.0, Nrr=100.0)
    assert p.m11 == 215.0 and p.m22 == 270.0
    res = at.simulate(p, at.Circle(), at.InverseDynamicsController(p, kp=25.0, kd=5.0),
                      t_end=8.0, dt=0.25, initial_error=(0.0, 0.5, 0.0),
                      initial_velocity=(0.05, 0.0, 0.0))
    return args, res


def _case_rigid_body_toml_with_plant_override(tmp):
    (tmp / "rigid.toml").write_text("[vehicle]\nm = 200.0\nIz = 55.0\nXuu = 110.0\n\n"
                                    "[plant]\nm22 = 308.0\n")
    args = ["--params", "rigid.toml", "--param", "Nr=60", "--initial-error", "0.5", "1", "1",
            "--t-end", "30"]
    params = at.VehicleParams.from_rigid_body(m=200.0, Iz=55.0, Xuu=110.0, Nr=60.0)
    assert (params.m11, params.m22, params.m33) == (230.0, 280.0, 85.0)
    plant = params.replace(m22=308.0)
    res = at.simulate(plant, at.Circle(), at.InverseDynamicsController(params, kp=25.0, kd=5.0),
                      t_end=30.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))
    return args, res


def _case_defaults(tmp):
    # no options but the rate: one period of the path, dt 0.1, the paper's vehicle and
    # gains, on the reference
    args = ["--rate", "0.5"]
    p = _paper()
    res = at.simulate(p, at.Circle(rate=0.5), at.InverseDynamicsController(p, kp=25.0, kd=5.0),
                      t_end=2.0 * math.pi / 0.5, dt=0.1)
    assert res.t[-1] == 2.0 * math.pi / 0.5
    return args, res


CASES = {
    "figure-eight-limits-custom-vehicle": _case_figure_eight,
    "line-paper-controller-bdf": _case_line_paper_controller,
    "circle-paper-formulation": _case_circle_paper_formulation,
    "six-initial-errors-gamma0": _case_six_errors,
    "given-velocity-rigid-body": _case_given_velocity_rigid_body,
    "rigid-body-toml-plant-override": _case_rigid_body_toml_with_plant_override,
    "defaults": _case_defaults,
}


@pytest.mark.parametrize("case", list(CASES))
def test_simulate_round_trips_every_option(case, tmp_path):
    args, expected = CASES[case](tmp_path)
    proc = run("simulate", *args, "--out", "run.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "wrote run.csv" in proc.stdout
    assert_same_columns(read_csv(tmp_path / "run.csv"), expected_columns(expected))


def test_simulate_csv_to_stdout_and_plot(tmp_path):
    proc = run("simulate", "--initial-error", "0.5", "1", "1", "--t-end", "20", "--out", "-",
               "--plot", tmp_path / "run.png")
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.reader(proc.stdout.splitlines()))
    p = _paper()
    expected = at.simulate(p, at.Circle(), at.InverseDynamicsController(p, kp=25.0, kd=5.0),
                           t_end=20.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))
    cols = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
    assert_same_columns(cols, expected_columns(expected))
    import matplotlib.image

    image = matplotlib.image.imread(tmp_path / "run.png")
    assert image.shape[0] >= 600 and image.shape[1] >= 900
    assert float(np.std(image[..., :3])) > 0.05  # not a blank canvas


def test_simulate_summary_reports_the_run():
    proc = run("simulate", "--initial-error", "0.5", "1", "1", "--t-end", "100")
    assert proc.returncode == 0, proc.stderr
    p = _paper()
    res = at.simulate(p, at.Circle(), at.InverseDynamicsController(p, kp=25.0, kd=5.0),
                      t_end=100.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))
    text = proc.stdout
    assert f"{len(res.t)} samples" in text
    assert f"peak |F_u| = {np.max(np.abs(res.F_u)):.5g} N" in text
    assert f"peak |F_r| = {np.max(np.abs(res.F_r)):.5g} N m" in text
    e_p = np.hypot(res.x_e, res.y_e)
    settled = res.t[np.nonzero(e_p >= 0.01)[0][-1] + 1]
    assert f"|e_p| < 1 cm from t = {settled:.5g} s" in text


def test_simulate_summary_of_an_error_that_never_settles():
    # the paper-literal controller leaves a position error of about 1.5 m
    proc = run("simulate", "--controller", "paper", "--initial-error", "0.5", "1", "1",
               "--t-end", "50")
    assert proc.returncode == 0, proc.stderr
    assert "|e_p| does not settle below 1 cm within the run" in proc.stdout
    assert "never" not in proc.stdout


# ------------------------------------------------------------------ reference


def test_reference_to_stdout_equals_the_generator():
    proc = run("reference", "--t-end", "10", "--dt", "1")
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.reader(proc.stdout.splitlines()))
    assert rows[0] == ["t"] + [n + "_R" for n in REF_NAMES]
    got = np.array(rows[1:], dtype=float)
    sample = at.ReferenceGenerator(at.VehicleParams.paper(), at.Circle()).sample(10.0, 1.0)
    want = np.column_stack([sample.t] + [getattr(sample, n) for n in REF_NAMES])
    np.testing.assert_array_equal(got, want)
    # the checked values of the paper circle, through the command line
    F_u_R = got[0, rows[0].index("F_u_R")]
    assert F_u_R == pytest.approx(PAPER_CIRCLE["F_uR"], rel=PAPER_CIRCLE["rel_tol"])


def test_reference_options_round_trip(tmp_path):
    proc = run("reference", "--path", "figure-eight", "--amplitude", "25", "--rate", "0.015",
               "--phase", "0.3", "--center", "2", "1", "--formulation", "paper",
               "--param", "m22=300", "--t-end", "50", "--dt", "0.5", "--rtol", "1e-11",
               "--atol", "1e-13", "--out", "ref.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "wrote ref.csv" in proc.stdout
    got = read_csv(tmp_path / "ref.csv")
    params = at.VehicleParams.paper().replace(m22=300.0)
    path = at.FigureEight(amplitude=25.0, rate=0.015, center=(2.0, 1.0), phase=0.3)
    sample = at.ReferenceGenerator(params, path, formulation="paper", rtol=1e-11,
                                   atol=1e-13).sample(50.0, 0.5)
    np.testing.assert_array_equal(got["t"], sample.t)
    for n in REF_NAMES:
        np.testing.assert_array_equal(got[n + "_R"], getattr(sample, n), err_msg=n)


def test_reference_u_R0_transient(tmp_path):
    proc = run("reference", "--u-R0", "1e-3", "--formulation", "paper", "--t-end", "30",
               "--dt", "0.5", "--out", tmp_path / "r.csv")
    assert proc.returncode == 0, proc.stderr
    got = read_csv(tmp_path / "r.csv")
    assert got["u_R"][0] == 1e-3
    gen = at.ReferenceGenerator(at.VehicleParams.paper(), at.Circle(), formulation="paper",
                                u_R0=1e-3)
    np.testing.assert_array_equal(got["u_R"], gen.sample(30.0, 0.5).u)
