"""``auvtrack paper``: the files it writes, checked against the Python API.

The command runs once (module fixture, through the installed console script); the
expected values are computed here from the public API and the checked values
(tests/data/checked_values.toml), independently of auvtrack.report / auvtrack.tables.
"""

from __future__ import annotations

import csv
import re
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

import auvtrack as at
from auvtrack import result as at_result

from cli_helpers import SCRIPT, run_env
from helpers import CHECKED, PAPER_CIRCLE, PAPER_SCENARIO, PAPER_T_END

FIGURES = ["fig03_F_u.png", "fig04_F_r.png", "fig05_u.png", "fig06_v.png", "fig07_r.png",
           "fig08_x_e.png", "fig09_y_e.png", "fig10_psi_e.png", "fig11_errors.png", "track.png"]
REF_NAMES = [n for n in at_result.REFERENCE_SIGNALS if n != "t"]
T_END = PAPER_T_END
PRINTED = CHECKED["paper_printed"]
LIT = CHECKED["paper_literal"]


def as_printed(name):
    """A number of [paper_printed] as the paper prints it (the report quotes it verbatim)."""
    return f"{PRINTED[name]:g}"


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "out"
    proc = subprocess.run([str(SCRIPT), "paper", "--out", str(out)], capture_output=True,
                          text=True, env=run_env(), timeout=1800)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    return out, proc.stdout


@pytest.fixture(scope="module")
def api_runs():
    """The two runs of the paper scenario from the Python API (docs/paper.md#paper-scenario)."""
    scenario = at.Scenario.paper()
    lookahead = scenario.run()
    p = at.VehicleParams.paper()
    paper = at.simulate(p, at.Circle(radius=10.0, rate=0.01),
                        at.PaperInverseDynamicsController(p, kp=25.0, kd=5.0),
                        t_end=T_END, dt=PAPER_SCENARIO["dt"],
                        initial_error=PAPER_SCENARIO["initial_error"])
    return {"lookahead": lookahead, "paper": paper}


def test_scenario_paper_is_the_documented_scenario(api_runs):
    res = api_runs["lookahead"]
    assert res.t[0] == 0.0 and res.t[-1] == pytest.approx(T_END, rel=1e-12)
    np.testing.assert_allclose(res.state[0], PAPER_SCENARIO["initial_state"],
                               rtol=0, atol=PAPER_SCENARIO["initial_state_abs_tol"])


def test_writes_every_file(paper_dir):
    out, _ = paper_dir
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(FIGURES + ["paper.csv", "report.md"])


def _png_size(path: Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name}: not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("name", FIGURES)
def test_figures_are_valid_images_of_sensible_size(paper_dir, name):
    import matplotlib.image

    path = paper_dir[0] / name
    width, height = _png_size(path)
    assert 700 <= width <= 3000 and 450 <= height <= 3000, (width, height)
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (height, width)
    rgb = image[..., :3]
    # Drawn on: a good share of non-white pixels, several colours (two runs + reference).
    assert float(np.mean(np.any(rgb < 0.9, axis=-1))) > 0.02
    colours = {tuple(c) for c in np.round(rgb.reshape(-1, 3)[::97] * 8)}
    assert len(colours) >= 4


def test_csv_has_every_signal_of_both_runs_equal_to_the_api(paper_dir, api_runs):
    with open(paper_dir[0] / "paper.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    data = np.array(rows[1:], dtype=float)
    expected = []
    for prefix in ("lookahead", "paper"):
        expected += [f"{prefix}.{n}" for n in at_result.SIGNALS]
        expected += [f"{prefix}.{n}_R" for n in REF_NAMES]
    assert header == expected
    for prefix, res in api_runs.items():
        assert data.shape[0] == len(res.t)
        for name in at_result.SIGNALS:
            np.testing.assert_array_equal(data[:, header.index(f"{prefix}.{name}")],
                                          getattr(res, name), err_msg=f"{prefix}.{name}")
        for name in REF_NAMES:
            np.testing.assert_array_equal(data[:, header.index(f"{prefix}.{name}_R")],
                                          getattr(res.reference, name),
                                          err_msg=f"{prefix}.{name}_R")


# ------------------------------------------------------------------ report.md


def _tables(text):
    """Markdown tables of the report: {first cell: [cells]} (escaped pipes kept)."""
    rows = {}
    for line in text.splitlines():
        if not line.startswith("| ") or set(line) <= set("|- "):
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        rows[cells[0]] = cells
    return rows


def _number(cell):
    return None if cell == "never" else float(cell)


def _time_below(t, e, threshold):
    above = np.nonzero(np.abs(e) >= threshold)[0]
    if above.size and above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1]) if above.size else float(t[0])


def test_report_paper_numbers_equal_the_api(paper_dir):
    text = (paper_dir[0] / "report.md").read_text()
    rows = _tables(text)
    p = at.VehicleParams.paper()
    ref = at.ReferenceGenerator(p, at.Circle(radius=10.0, rate=0.01)).at(0.0)
    checks = {
        "path speed v_P (eq. 3 on eq. 23)": (as_printed("v_P"), ref.v_P),
        "path turn rate omega (eq. 5)": (as_printed("omega"), ref.omega),
        "steady u_R (quasi-steady root, default start)": (as_printed("u_R"), ref.u),
        "v_R": (as_printed("v_R"), ref.v),
        "r_R": (as_printed("r_R"), ref.r),
        "side-slip gamma = atan(v_R/u_R) (eq. 10)": (as_printed("gamma"), ref.gamma),
        "open-loop surge force F_uR (eq. 20)": (as_printed("F_uR"), ref.F_u),
        "open-loop yaw torque F_rR (eq. 21)": (as_printed("F_rR"), ref.F_r),
        "m11 = m - X_udot (Table 1)": ("215", p.m11),
        "m22 = m - Y_vdot (Table 1)": ("265", p.m22),
        "m33 = Iz - N_rdot (Table 1)": ("80", p.m33),
        "initial error u_e (vehicle at rest)": (as_printed("u_e0"), -ref.u),
        "initial error r_e (vehicle at rest)": (as_printed("r_e0"), -ref.r),
        "time for the full circle (section 6)": ("around 600", T_END),
    }
    for quantity, (printed, value) in checks.items():
        cells = rows[quantity]
        assert cells[2] == printed, quantity
        assert float(cells[3]) == pytest.approx(value, rel=5e-6, abs=1e-15), quantity
        assert cells[4], f"{quantity}: no explanation"
    # the checked values of the paper circle, as printed in the report (6 significant digits)
    for quantity, name in (("open-loop surge force F_uR (eq. 20)", "F_uR"),
                           ("open-loop yaw torque F_rR (eq. 21)", "F_rR")):
        assert float(rows[quantity][3]) == float(f"{PAPER_CIRCLE[name]:.6g}"), quantity
    transient = at.ReferenceGenerator(p, at.Circle(), formulation="paper", u_R0=1e-3).at(200.0)
    cells = rows["u_R after the transient from u_R(0) = 1e-3 (paper formulation)"]
    assert float(cells[3]) == pytest.approx(transient.u, rel=5e-6)
    assert transient.u == pytest.approx(ref.u, rel=1e-8)


def test_report_convergence_figures_equal_the_api(paper_dir, api_runs):
    text = (paper_dir[0] / "report.md").read_text()
    rows = _tables(text)
    header = rows["figure"]
    assert header[2:] == ["look-ahead", "paper-literal"]
    for column, key in ((2, "lookahead"), (3, "paper")):
        res = api_runs[key]
        t = res.t
        e_p = np.hypot(res.x_e, res.y_e)
        want = {
            "time to \\|position error\\| < 1 cm (and staying below)": _time_below(t, e_p, 0.01),
            "time to \\|psi_e\\| < 0.01 rad (and staying below)": _time_below(t, res.psi_e, 0.01),
            "\\|position error\\| at t = 10 s": e_p[100],
            "\\|position error\\| at t = 100 s": e_p[1000],
            "final \\|position error\\|": e_p[-1],
            "final psi_e": res.psi_e[-1],
            "peak \\|F_u\\|": np.max(np.abs(res.F_u)),
            "peak \\|F_r\\|": np.max(np.abs(res.F_r)),
            "final F_u (open loop F_uR: see above)": res.F_u[-1],
            "final F_r (open loop F_rR: see above)": res.F_r[-1],
        }
        for label, value in want.items():
            got = _number(rows[label][column])
            if value is None:
                assert got is None, (key, label)
            else:
                assert got == pytest.approx(value, rel=5e-6, abs=1e-300), (key, label)
    # What docs/theory.md#controllers says the two controllers do, as the report shows it:
    la, pl = (lambda c: _number(rows[c][2]), lambda c: _number(rows[c][3]))
    la_settled = la("time to \\|position error\\| < 1 cm (and staying below)")
    assert la_settled < PAPER_SCENARIO["settle_time"]
    assert la("final \\|position error\\|") < PAPER_SCENARIO["settle_bound"]
    assert pl("time to \\|position error\\| < 1 cm (and staying below)") is None
    assert pl("\\|position error\\| at t = 10 s") == pytest.approx(
        LIT["position_error_10s"], abs=LIT["position_error_abs_tol"])
    assert pl("final \\|position error\\|") > 1.6


def test_report_embeds_every_figure_and_lists_units(paper_dir):
    text = (paper_dir[0] / "report.md").read_text()
    for name in FIGURES:
        assert f"]({name})" in text, name
    for fig in range(3, 12):
        assert f"Fig. {fig}:" in text
    rows = _tables(text)
    assert rows["`F_u`"][1] == "N" and rows["`F_r_R`"][1] == "N m"
    # only shipped documents are cited
    assert not re.search(r"\bSPEC\b|SPEC\.md|\bissue [0-9]|DEVELOPERS", text, re.IGNORECASE)
    assert "docs/paper.md#differences-from-the-paper" in text
    assert rows["`psi_e`"][1] == "rad" and rows["`t`"][1] == "s"


def test_summary_table_on_stdout(paper_dir, api_runs):
    stdout = paper_dir[1]
    assert "look-ahead" in stdout and "paper-literal" in stdout
    line = next(x for x in stdout.splitlines() if x.startswith("peak |F_u| [N]"))
    values = [float(v) for v in line.split()[3:]]
    want = [np.max(np.abs(api_runs[k].F_u)) for k in ("lookahead", "paper")]
    assert values == pytest.approx(want, rel=5e-5)
    line = next(x for x in stdout.splitlines() if x.startswith("time to |e_p| < 1 cm"))
    assert line.split()[-1] == "never"


def test_docs_figures_are_the_commands_figures():
    """docs/paper.md shows the figures `auvtrack paper --out ...` writes (regenerate them
    with the command and copy the PNGs to docs/figures/ when the plots change)."""
    docs = Path(__file__).resolve().parents[2] / "docs"
    committed = sorted(p.name for p in (docs / "figures").glob("*.png"))
    assert committed == sorted(FIGURES)
    text = (docs / "paper.md").read_text()
    for name in FIGURES:
        assert f"(figures/{name})" in text, name
        width, height = _png_size(docs / "figures" / name)
        assert 700 <= width <= 3000 and 450 <= height <= 3000
