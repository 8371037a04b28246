"""auvtrack.fmu: the FMUs shipped inside the installed Python package."""

from __future__ import annotations

import filecmp

import pytest
from fmpy import read_model_description

import auvtrack
import auvtrack.fmu


def test_installed_package_ships_the_three_fmus():
    assert auvtrack.fmu.names() == ["AUVClosedLoop", "AUVPlant", "AUVTracker"]
    for name in auvtrack.fmu.names():
        p = auvtrack.fmu.path(name)
        assert p.is_file() and p.name == f"{name}.fmu"
        assert p.parent == auvtrack.fmu.directory()
        assert p.parent.parent == __import__("pathlib").Path(auvtrack.__file__).parent
        md = read_model_description(str(p))
        assert md.modelName == name and md.version == auvtrack.__version__
    assert auvtrack.fmu.path("AUVPlant.fmu") == auvtrack.fmu.path("AUVPlant")


def test_export_copies_the_fmu(tmp_path):
    target = auvtrack.fmu.export("AUVTracker", tmp_path / "models" / "fmi")
    assert target == tmp_path / "models" / "fmi" / "AUVTracker.fmu"
    assert filecmp.cmp(target, auvtrack.fmu.path("AUVTracker"), shallow=False)
    with pytest.raises(ValueError, match="destination"):
        auvtrack.fmu.export("AUVTracker", target)  # a file, not a folder


def test_unknown_names_are_errors():
    with pytest.raises(ValueError, match="AUVClosedLoop, AUVPlant, AUVTracker"):
        auvtrack.fmu.path("AUVController")
    with pytest.raises(TypeError):
        auvtrack.fmu.path(3)


def test_runtime_dependencies_are_the_configure_list():
    deps = auvtrack.fmu.runtime_dependencies()
    text = (auvtrack.fmu.directory() / "runtime-dependencies.txt").read_text()
    assert deps == [line.strip() for line in text.splitlines() if line.strip()]
    assert all(d.startswith("lib") for d in deps)
