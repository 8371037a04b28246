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


@pytest.fixture(scope="session")
def fmus() -> dict:
    """{name: path} of AUVClosedLoop, AUVPlant, AUVTracker."""
    d = fmu_dir()
    paths = {n: d / f"{n}.fmu" for n in auvtrack.fmu.NAMES}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        pytest.fail("FMUs not found: " + ", ".join(missing) + " (install auvtrack with fmpy "
                    "available, or set AUVTRACK_FMU_DIR=<build>/fmus)")
    return {n: str(p) for n, p in paths.items()}


@pytest.fixture(scope="session")
def fmu_folder(fmus) -> pathlib.Path:
    return pathlib.Path(next(iter(fmus.values()))).parent
