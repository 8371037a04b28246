"""Fixtures of the FMU tests (pytest + fmpy on the built FMUs, no mocks).

The FMUs are the ones shipped in the installed auvtrack package (auvtrack.fmu.path), or
those in the folder named by the environment variable AUVTRACK_FMU_DIR (e.g.
<build>/fmus of a plain CMake build). Missing FMUs fail the tests: they are a product.
"""

from __future__ import annotations

import os
import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import auvtrack.fmu  # noqa: E402


def fmu_dir() -> pathlib.Path:
    env = os.environ.get("AUVTRACK_FMU_DIR")
    return pathlib.Path(env) if env else auvtrack.fmu.directory()


def _fmu_paths(folder: pathlib.Path) -> dict:
    paths = {n: folder / f"{n}.fmu" for n in auvtrack.fmu.NAMES}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        pytest.fail("FMUs not found: " + ", ".join(missing) + " (install auvtrack with fmpy "
                    "available, or set AUVTRACK_FMU_DIR=<build>/fmus)")
    return {n: str(p) for n, p in paths.items()}


@pytest.fixture(scope="session")
def fmus() -> dict:
    """{name: path} of the FMI 2.0 AUVClosedLoop, AUVPlant, AUVTracker."""
    return _fmu_paths(fmu_dir())


@pytest.fixture(scope="session")
def fmus3() -> dict:
    """{name: path} of their FMI 3.0 builds (fmus/fmi3/<Name>.fmu)."""
    return _fmu_paths(fmu_dir() / "fmi3")


@pytest.fixture(scope="session", params=[2, 3], ids=["fmi2", "fmi3"])
def fmus_any(request) -> dict:
    """The FMUs of each FMI version in turn: tests of behaviour both versions share."""
    return _fmu_paths(fmu_dir() if request.param == 2 else fmu_dir() / "fmi3")


@pytest.fixture(scope="session")
def fmu_folder(fmus) -> pathlib.Path:
    return pathlib.Path(next(iter(fmus.values()))).parent
