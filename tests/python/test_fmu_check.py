"""auvtrack.fmu.check() used from Python, on the FMUs installed with the package."""

from __future__ import annotations

import pytest

import auvtrack.fmu as fmu

pytest.importorskip("fmpy")


def test_shipped_fmu_by_name_passes():
    report = fmu.check("AUVPlant", stop_time=2.0)
    assert report.filename == fmu.path("AUVPlant")
    assert [c.name for c in report.checks] == ["validate", "simulate CoSimulation",
                                               "simulate ModelExchange"]
    assert report.passed and all(c.passed for c in report.checks)
    for c in report.checks[1:]:
        assert c.detail.startswith("0 .. 2 s, 21 output rows") and "all finite" in c.detail
    lines = str(report).splitlines()
    assert lines[0] == f"PASS validate: {report.checks[0].detail}"
    assert lines[-1] == "AUVPlant.fmu: all checks passed"


def test_file_name_and_start_values(tmp_path):
    target = fmu.export("AUVClosedLoop", tmp_path)
    assert fmu.check(target, stop_time=1.0, start_values={"m22": 290.0}).passed
    # m11 < 0 violates a constraint: the FMU refuses initialization, the simulation fails
    report = fmu.check(str(target), stop_time=1.0, start_values={"m11": -1.0})
    assert not report.passed
    assert report.checks[0].passed and not report.checks[1].passed
    assert str(report.checks[1]).startswith("FAIL simulate CoSimulation: 0 .. 1 s failed")
    assert str(report).endswith("AUVClosedLoop.fmu: FAILED")


def test_broken_archive_fails_validation(tmp_path):
    bad = tmp_path / "broken.fmu"
    bad.write_bytes(b"not a zip archive")
    report = fmu.check(bad)
    assert [c.name for c in report.checks] == ["validate"] and not report.passed


@pytest.mark.parametrize("args, match", [
    (("no-such.fmu",), "no such FMU file"),
    (("AUVPlant", 0.0), "stop_time"),
    (("AUVPlant", float("nan")), "stop_time"),
])
def test_bad_arguments_raise_value_error(args, match):
    with pytest.raises(ValueError, match=match):
        fmu.check(*args)
