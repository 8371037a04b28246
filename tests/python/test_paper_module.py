"""auvtrack.paper used from Python: the two runs, the paper's numbers, the convergence
figures, the report and write(), checked against the public API."""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvtrack as at
import auvtrack.paper as paper
from auvtrack import tables

from helpers import PAPER_CIRCLE, PAPER_T_END


def test_scenarios_are_the_paper_scenario_with_both_controllers(paper_scenario, params):
    s = paper.scenarios()
    assert list(s) == ["lookahead", "paper"]
    assert s["lookahead"] == paper_scenario
    literal = s["paper"]
    assert literal == paper_scenario.with_controller(
        at.PaperInverseDynamicsController(params, kp=25.0, kd=5.0))
    assert literal.controller.kp == (25.0, 25.0, 25.0) and literal.controller.kd == (5.0,) * 3
    assert literal.t_end == PAPER_T_END and literal.initial_error == (0.5, 1.0, 1.0)


def test_runs_equal_the_scenarios_run(paper_result, paper_literal_result):
    runs = paper.runs()
    assert list(runs) == ["lookahead", "paper"]
    for got, want in ((runs["lookahead"], paper_result), (runs["paper"], paper_literal_result)):
        for name in at.SIGNALS:
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
    coarse = paper.runs(dt=1.0)["paper"]
    assert coarse.t[1] == 1.0 and coarse.t[-1] == pytest.approx(PAPER_T_END, rel=1e-12)


def _rows(rows):
    return {row.quantity: row for row in rows}


def test_numbers_are_the_library_values():
    rows = _rows(paper.numbers())
    assert rows["open-loop surge force F_uR (eq. 20)"].paper == "8.004"
    # the checked values of the paper circle, to the solver tolerance of the steady root
    for quantity, name in (("open-loop surge force F_uR (eq. 20)", "F_uR"),
                           ("open-loop yaw torque F_rR (eq. 21)", "F_rR"),
                           ("path speed v_P (eq. 3 on eq. 23)", "v_P"),
                           ("v_R", "v_R"), ("r_R", "r_R")):
        assert rows[quantity].value == pytest.approx(PAPER_CIRCLE[name],
                                                     rel=PAPER_CIRCLE["rel_tol"]), quantity
    assert rows["gain K_P"].value == 25.0 and rows["gain K_D"].value == 5.0
    assert rows["initial error psi_e"].value == 1.0
    assert rows["time for the full circle (section 6)"].value == pytest.approx(PAPER_T_END)
    for row in rows.values():
        assert row.explanation and "SPEC" not in row.explanation


def test_numbers_follow_the_given_scenario():
    wide = at.Scenario.paper().replace(path=at.Circle(radius=20.0, rate=0.01),
                                       initial_error=(0.1, 0.2, 0.3))
    rows = _rows(paper.numbers(wide))
    assert rows["path speed v_P (eq. 3 on eq. 23)"].value == pytest.approx(0.2, rel=1e-12)
    assert rows["initial error y_e"].value == 0.2


def test_numbers_with_results_add_the_forces_at_40_s(paper_result):
    rows = _rows(paper.numbers(results={"look-ahead": paper_result}))
    row = rows["F_u at t = 40 s, look-ahead"]
    assert row.value == paper_result.F_u[400]
    assert "not zero" in row.explanation


def test_time_below():
    t = np.arange(5.0)
    assert paper.time_below(t, [1.0, 0.5, 0.001, -0.002, 0.0], 0.01) == 2.0
    assert paper.time_below(t, [0.0, 0.0, 0.0, 0.0, 0.5], 0.01) is None
    assert paper.time_below(t, [0.0, -0.005, 0.0, 0.0, 0.0], 0.01) == 0.0
    assert paper.time_below(t, [0.0, 0.0, float("nan"), 0.0, 0.0], 0.01) == 3.0


def test_format_number():
    assert paper.format_number(None) == "never"
    assert paper.format_number(0.0) == "0"
    assert paper.format_number(1234.5678, 5) == "1234.6"
    assert paper.format_number(-4.6e-9) == "-4.6e-09"


def test_convergence_of_both_runs(paper_result, paper_literal_result):
    la = paper.convergence(paper_result)
    e_p = np.hypot(paper_result.x_e, paper_result.y_e)
    above = np.nonzero(e_p >= 0.01)[0]
    assert la["t_position_1cm"] == paper_result.t[above[-1] + 1] < 100.0
    assert la["F_u_peak"] == np.max(np.abs(paper_result.F_u))
    assert la["e_p_final"] == e_p[-1] < 1e-4
    pl = paper.convergence(paper_literal_result)
    assert pl["t_position_1cm"] is None
    assert set(la) == {key for key, _, _ in paper.CONVERGENCE_ROWS}


def test_summary_table(paper_result, paper_literal_result):
    text = paper.summary_table({"look-ahead": paper_result, "paper-literal": paper_literal_result})
    lines = text.splitlines()
    assert lines[0].split() == ["look-ahead", "paper-literal"]
    row = next(line for line in lines if line.startswith("time to |e_p| < 1 cm [s]"))
    assert row.split()[-1] == "never"


def test_scenario_text_describes_the_scenario():
    text = paper.scenario_text()
    for part in ("radius 10 m", "rate 0.01 rad/s", "K_P = 25", "K_D = 5", "x_e = 0.5 m",
                 "psi_e = 1 rad", f"{PAPER_T_END:.4f} s", "L = 1 m", "dt = 0.1 s"):
        assert part in text, part


def test_write_report_points_to_shipped_documents(tmp_path, paper_result):
    runs = {"look-ahead": paper_result}
    text = paper.write_report(tmp_path / "r.md", runs, {}, paper.numbers(results=runs),
                              "scenario", csv_name="x.csv", csv_columns=["t", "F_u_R"])
    assert (tmp_path / "r.md").read_text() == text
    assert "docs/paper.md#differences-from-the-paper" in text
    assert "SPEC" not in text and "DEVELOPERS" not in text
    assert "| `F_u_R` | N |" in text and "| `t` | s |" in text


def test_write_produces_what_the_command_writes(tmp_path):
    pytest.importorskip("matplotlib")
    from auvtrack import plot

    out = tmp_path / "paper"
    written = paper.write(out)
    assert list(written.figures) == list(plot.PAPER_FIGURES)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        list(plot.PAPER_FIGURES) + [paper.CSV_NAME, paper.REPORT_NAME])
    assert written.csv == str(out / paper.CSV_NAME)
    assert written.report == str(out / paper.REPORT_NAME)
    assert list(written.results) == ["look-ahead", "paper-literal"]
    res = written.results["look-ahead"]
    assert res.t[-1] == pytest.approx(2.0 * math.pi / 0.01, rel=1e-12) and res.t[1] == 0.1
    assert written.summary == paper.summary_table(written.results)
    columns = tables.read_csv(written.csv)
    np.testing.assert_array_equal(columns["paper.F_u"], written.results["paper-literal"].F_u)
