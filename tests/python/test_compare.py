"""The comparison study: ``auvtrack.compare``, ``auvtrack compare`` and docs/comparison.md.

The table's numbers are checked against runs set up here independently (controllers,
plant, current and window built from the documented settings, not from the study's
factories), so a wrong mismatch direction, current or window shows.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import auvtrack as at
from auvtrack import comparison, missions
from auvtrack.cli import main

from cli_helpers import run

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "comparison.md"
COMMITTED = ROOT / "docs" / "comparison"
PAPER = at.VehicleParams.paper()
LIMITS = dict(F_u_max=200.0, F_r_max=50.0)  # the documented limits
CONTROLLERS = ["look-ahead", "paper-literal", "LOS", "ILOS", "ALOS", "adaptive"]
PATHS = ["circle", "figure-eight", "lawnmower"]
CONDITIONS = ["nominal", "mismatch", "current", "both"]
METRIC_KEYS = list(at.METRIC_UNITS)


@pytest.fixture(scope="module")
def quick():
    return comparison.study(quick=True)


@pytest.fixture(scope="module")
def cli_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    status = main(["compare", "--out", str(out), "--quick"])
    assert status == 0
    return out


def _between_markers(text):
    begin = text.index(comparison.MARKER_BEGIN)
    end = text.index(comparison.MARKER_END) + len(comparison.MARKER_END)
    return text[begin:end] + "\n"


def test_the_table_has_one_row_per_controller_and_scenario(quick):
    t = quick.table
    assert len(t) == 6 * 3 * 4
    assert list(dict.fromkeys(t["controller"])) == CONTROLLERS
    assert list(dict.fromkeys(t["path"])) == PATHS
    assert list(dict.fromkeys(t["condition"])) == CONDITIONS
    assert (t["scenario"] == t["path"] + ", " + t["condition"]).all()
    assert set(METRIC_KEYS) <= set(t.columns)
    assert (t["status"] == "ok").all(), t.loc[t["status"] != "ok", "message"].tolist()
    assert (t["dt"] == comparison.QUICK_DT).all()
    # the window: the second half of each run
    np.testing.assert_array_equal(t["window_start"], t["t_end"] / 2)
    np.testing.assert_array_equal(t["window_end"], t["t_end"])
    # the same actuator limits for every controller, recorded in each result
    for res in quick.results.values():
        assert (res.F_u_max, res.F_r_max) == (200.0, 50.0)


def test_command_writes_every_file_and_the_library_table(cli_out, quick):
    names = {p.name for p in cli_out.iterdir()}
    tracks = {f"track_{p}_{c}.png" for p in PATHS for c in CONDITIONS}
    bars = {f"bar_{k}.png" for k in comparison.BAR_METRICS}
    assert names == {"comparison.csv", "comparison.md"} | tracks | bars
    for name in tracks | bars:
        data = (cli_out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    csv = pd.read_csv(cli_out / "comparison.csv", keep_default_na=False, na_values=["NaN", ""])
    assert list(csv.columns) == list(quick.table.columns)
    assert list(csv["scenario"]) == list(quick.table["scenario"])
    # written with 17 significant digits: the same doubles
    np.testing.assert_array_equal(csv[METRIC_KEYS].to_numpy(), quick.table[METRIC_KEYS].to_numpy())
    md = (cli_out / "comparison.md").read_text(encoding="utf-8")
    assert md == comparison.report(quick)
    assert comparison.tables_markdown(quick.table) in md
    for name in tracks | bars:
        assert f"]({name})" in md


def test_command_help_has_examples_and_cites_shipped_documents():
    proc = run("compare", "--help")
    assert proc.returncode == 0, proc.stderr
    assert "auvtrack compare --out" in proc.stdout
    assert not re.search(r"\bSPEC\b|\bissue [0-9]", proc.stdout)
    for ref in re.findall(r"docs/[a-z]+\.md", proc.stdout):
        assert (ROOT / ref).is_file(), ref


def _scaled(params, factor):
    return at.VehicleParams(**{k: factor * v for k, v in params.to_dict().items()})


@pytest.mark.parametrize("controller, path, condition", [
    ("adaptive", "circle", "both"),
    ("ILOS", "lawnmower", "current"),
    ("paper-literal", "figure-eight", "mismatch"),
])
def test_table_numbers_are_the_metrics_of_independent_runs(quick, controller, path, condition):
    one_turn, paper_error = 2 * math.pi / 0.01, (0.5, 1.0, 1.0)
    if path == "circle":
        p, t_end, error, U_d = at.Circle(radius=10.0, rate=0.01), one_turn, paper_error, None
    elif path == "figure-eight":
        p, t_end, error, U_d = at.FigureEight(20.0, 0.01), one_turn, paper_error, None
    else:
        waypoints, _ = missions.lawnmower_waypoints()
        # the documented layout: the first leg along +x to (60, 0), then the turn outward
        np.testing.assert_array_equal(waypoints[12], [60.0, 0.0])
        np.testing.assert_allclose(waypoints[13], [60 + 10 / math.sqrt(2), 10 - 10 / math.sqrt(2)])
        p = at.WaypointPath(waypoints, speed=0.5)
        t_end, error, U_d = p.duration, (0.0, 0.0, 0.0), 0.55
    ctrl = {
        "adaptive": lambda: at.AdaptiveInverseDynamicsController(PAPER, kp=0.25, kd=1.0,
                                                                 lookahead=1.0, **LIMITS),
        "ILOS": lambda: at.LOSController(PAPER, p, mode="ilos", U_d=U_d, **LIMITS),
        "paper-literal": lambda: at.PaperInverseDynamicsController(PAPER, kp=0.25, kd=1.0,
                                                                   **LIMITS),
    }[controller]()
    plant = _scaled(PAPER, 1.3) if condition in ("mismatch", "both") else PAPER
    current = at.ConstantCurrent(0.05, math.pi / 2) if condition in ("current", "both") else None
    res = at.simulate(plant, p, ctrl, t_end, 1.0, initial_error=error, current=current)
    expected = at.metrics(res, window=(t_end / 2, t_end))
    t = quick.table
    row = t[(t["controller"] == controller) & (t["scenario"] == f"{path}, {condition}")]
    assert len(row) == 1
    got = row.iloc[0]
    for key in METRIC_KEYS:
        if math.isnan(expected[key]):
            assert math.isnan(got[key]), key
        else:
            assert got[key] == expected[key], key


def _stopping_path():
    """x = t^2: the path starts at rest, so its reference is infeasible (v_P = 0 at t = 0)."""
    return at.CustomPath(lambda t: [[t * t, 2 * t, 2.0, 0.0], [0.0, 0.0, 0.0, 0.0]])


def test_a_failed_run_is_a_row_with_its_status_and_message():
    stop = comparison.Mission("stop", _stopping_path(), 20.0)
    short = comparison.Mission("short", at.Circle(), 40.0, (0.5, 1.0, 1.0))
    controllers = {
        "look-ahead": comparison.default_controllers()["look-ahead"],
        "LOS": comparison.default_controllers()["LOS"],
        "not a controller": lambda params, path: "nothing",
    }
    study = comparison.study(controllers, [stop, short], [comparison.Condition("nominal")],
                             dt=1.0)
    t = study.table.set_index(["controller", "path"])
    assert len(t) == 6
    infeasible = t.loc[("look-ahead", "stop")]
    assert infeasible["status"] == "infeasible"
    assert "InfeasibleReferenceError" in infeasible["message"]
    assert "at t = 0 s" in infeasible["message"]
    # LOS needs a path with a closest point, which a CustomPath has not
    assert t.loc[("LOS", "stop"), "status"] == "error"
    assert "ValueError" in t.loc[("LOS", "stop"), "message"]
    assert t.loc[("not a controller", "short"), "status"] == "error"
    assert "not an auvtrack.Controller" in t.loc[("not a controller", "short"), "message"]
    for key in ("look-ahead", "stop"), ("LOS", "stop"), ("not a controller", "short"):
        assert t.loc[key, METRIC_KEYS].isna().all(), key
    # the other runs went on
    for name in ("look-ahead", "LOS"):
        assert t.loc[(name, "short"), "status"] == "ok"
        assert t.loc[(name, "short"), "path_error_rms"] > 0.0
    md = comparison.tables_markdown(study.table)
    assert "| look-ahead | infeasible |" in md
    # the not-a-controller factory failed on both missions
    assert "Failed runs: 4 (look-ahead on stop, nominal: infeasible;" in md


class Gentle(at.InverseDynamicsController):
    """A user's controller: the look-ahead law with its own (slower) gains."""

    def __init__(self, params, **limits):
        super().__init__(params, kp=0.09, kd=0.6, lookahead=1.0, **limits)


def test_a_user_controller_appears_in_the_table():
    short = comparison.Mission("circle", at.Circle(), 100.0, (0.5, 1.0, 1.0))
    controllers = {
        **comparison.default_controllers(),
        "gentle": lambda params, path: Gentle(params, **comparison.LIMITS),
        "gentle-ctx": lambda params, path, context: Gentle(params, **context.limits),
    }
    table = at.compare(controllers, [short], conditions=[comparison.Condition("nominal")],
                       dt=1.0)
    assert list(table["controller"]) == CONTROLLERS + ["gentle", "gentle-ctx"]
    assert (table["status"] == "ok").all(), table["message"].tolist()
    res = at.simulate(PAPER, at.Circle(), Gentle(PAPER, **LIMITS), 100.0, 1.0,
                      initial_error=(0.5, 1.0, 1.0))
    expected = at.metrics(res, window=(50.0, 100.0))
    for name in ("gentle", "gentle-ctx"):
        row = table[table["controller"] == name].iloc[0]
        for key in ("path_error_rms", "e_L_iae", "F_u_abs_int", "F_r_saturated_fraction"):
            assert row[key] == expected[key], (name, key)
    # slower gains than look-ahead's: a larger error after the same time
    look = table[table["controller"] == "look-ahead"].iloc[0]
    assert row["e_L_rms"] > look["e_L_rms"]
    assert "gentle" in comparison.tables_markdown(table)


def test_discussion_claims_agree_with_the_table(quick):
    t = quick.table
    text = comparison.discussion(t)
    rms = comparison.claims(t, "path_error_rms")
    assert [c.scenario for c in rms] == list(dict.fromkeys(t["scenario"]))
    wins = {}
    for claim in rms:
        rows = t[t["scenario"] == claim.scenario].set_index("controller")["path_error_rms"]
        # the raw minimum is a winner; every winner is within the display's rounding of it
        assert rows.idxmin() in claim.winners
        for w in claim.winners:
            assert rows[w] == claim.value or rows[w] < comparison.FLOOR or \
                f"{rows[w]:.3g}" == f"{claim.value:.3g}"
        # the runner-up is the best of the others, and no better than the winners
        others = rows.drop(list(claim.winners))
        assert claim.runner_up == others.idxmin() or \
            f"{others.min():.3g}" == f"{claim.runner_value:.3g}"
        assert claim.runner_value == rows[claim.runner_up] >= rows.min()
        line = comparison._claim_text(claim)
        assert line in text
        if claim.value >= comparison.FLOOR:
            assert f"({claim.runner_value / claim.value:.3g} times as much)" in line
        for w in claim.winners:
            wins[w] = wins.get(w, 0) + 1
    tally = ", ".join(f"{n} {k}" for n, k in sorted(wins.items(), key=lambda kv: (-kv[1], kv[0])))
    assert f"in {len(rms)} scenarios: {tally}" in text


def test_bold_marks_the_best_value_of_each_column(quick):
    md = comparison.tables_markdown(quick.table)
    section = md[md.index("### lawnmower, current"):].split("\n\n")[1].splitlines()
    header = [h.strip() for h in section[0].strip("|").split(" | ")]
    cells = {line.split(" | ")[0].strip("| "): [c.strip(" |") for c in line.split(" | ")[1:]]
             for line in section[2:]}
    t = quick.table[quick.table["scenario"] == "lawnmower, current"].set_index("controller")
    for j, key in enumerate(comparison.HEADLINE):
        assert header[j + 1] == comparison.HEADLINE[key]
        values = t[key].dropna()
        if values.empty:
            continue
        best = values.idxmin()
        assert cells[best][j].startswith("**"), (key, best, cells[best][j])
        for name, row in cells.items():
            if row[j].startswith("**"):
                assert f"{t.loc[name, key]:.3g}" == f"{values.min():.3g}" or \
                    t.loc[name, key] < comparison.FLOOR, (key, name)


def test_docs_table_is_what_the_full_command_writes():
    """docs/comparison.md shows the full study's tables (the mode the doc states), equal
    to docs/comparison/comparison.md (written by the command) and to a fresh full run."""
    full = comparison.study()
    generated = comparison.tables_markdown(full.table)
    doc = DOC.read_text(encoding="utf-8")
    assert _between_markers(doc) == generated
    committed = (COMMITTED / "comparison.md").read_text(encoding="utf-8")
    assert committed == comparison.report(full)
    assert "Mode: full" in committed and "committed table is the full" in doc
    csv = pd.read_csv(COMMITTED / "comparison.csv")
    assert list(csv["scenario"]) == list(full.table["scenario"])
    # reproducible to far better than the solver tolerance (rtol 1e-8) on one build;
    # distances at the solver's error level (below 1e-6 m) compared absolutely
    np.testing.assert_allclose(csv[METRIC_KEYS].to_numpy(), full.table[METRIC_KEYS].to_numpy(),
                               rtol=1e-6, atol=1e-6)
    for name in comparison._figure_names(full):
        assert (COMMITTED / name).is_file(), name
        assert f"(comparison/{name})" in doc, name
