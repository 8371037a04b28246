"""The FMI 2.0 FMUs shipped inside the auvtrack package (SPEC section 8).

Three FMUs, built from the same C++ core as :func:`auvtrack.simulate`:

- ``AUVClosedLoop`` (co-simulation): reference generator + controller + vehicle; inputs
  the body-frame disturbance ``X_ext, Y_ext, N_ext``; outputs the state, the forces, the
  reference and the tracking errors.
- ``AUVPlant`` (co-simulation and model exchange): the vehicle alone; inputs ``F_u, F_r``
  (+ disturbance), continuous states ``x, y, psi, u, v, r``.
- ``AUVTracker`` (co-simulation): measured state in, ``F_u, F_r``, reference and errors
  out, with direct feedthrough.

::

    import auvtrack.fmu
    auvtrack.fmu.names()                        # ['AUVClosedLoop', 'AUVPlant', 'AUVTracker']
    auvtrack.fmu.path("AUVPlant")               # the installed AUVPlant.fmu
    auvtrack.fmu.export("AUVPlant", "models/")  # copy it out for another FMI tool

    from fmpy import simulate_fmu
    res = simulate_fmu(str(auvtrack.fmu.path("AUVClosedLoop")), output_interval=0.1)

See docs/fmu.md for the variables and how to couple AUVPlant and AUVTracker.
"""

from __future__ import annotations

import os
import pathlib
import shutil
from typing import List, Union

__all__ = ["NAMES", "directory", "names", "path", "export", "runtime_dependencies"]

#: The FMUs the build produces (fmu/CMakeLists.txt).
NAMES = ("AUVClosedLoop", "AUVPlant", "AUVTracker")


def directory() -> pathlib.Path:
    """The folder holding the installed ``.fmu`` files (``auvtrack/fmus``)."""
    return pathlib.Path(__file__).resolve().parent / "fmus"


def names() -> List[str]:
    """Names of the FMUs installed with this package (empty if it was built without them)."""
    d = directory()
    return [n for n in NAMES if (d / f"{n}.fmu").is_file()]


def path(name: str) -> pathlib.Path:
    """Path of the installed FMU ``name`` (e.g. ``"AUVPlant"``; a ``.fmu`` suffix is accepted).

    Raises ValueError for an unknown name and FileNotFoundError when the package was built
    without FMUs (the build needs fmpy, whose ``c-code`` folder holds the FMI headers).
    """
    if not isinstance(name, str):
        raise TypeError(f"name: must be a string, got {type(name).__name__}")
    stem = name[:-4] if name.endswith(".fmu") else name
    if stem not in NAMES:
        raise ValueError(f"name: must be one of {', '.join(NAMES)} (got {name!r})")
    p = directory() / f"{stem}.fmu"
    if not p.is_file():
        raise FileNotFoundError(
            f"{p} is missing: this auvtrack was built without FMUs (they need fmpy at build "
            "time for the FMI 2.0 headers; reinstall with fmpy available)"
        )
    return p


def export(name: str, destination: Union[str, os.PathLike] = ".") -> pathlib.Path:
    """Copy the FMU ``name`` into the folder ``destination`` (created if needed).

    Returns the path of the copy, ``destination/<name>.fmu``.
    """
    source = path(name)
    target_dir = pathlib.Path(destination)
    if target_dir.exists() and not target_dir.is_dir():
        raise ValueError(f"destination: must be a directory, {target_dir} is a file")
    target_dir.mkdir(parents=True, exist_ok=True)
    target = target_dir / source.name
    shutil.copyfile(source, target)
    return target


def runtime_dependencies() -> List[str]:
    """Shared libraries the FMU binaries need beyond libc and libm, as configure found them.

    Empty for a self-contained build (SUNDIALS, libstdc++ and libgcc linked statically);
    an MPI-enabled SUNDIALS (Debian 13) adds the MPI library. See docs/fmu.md.
    """
    f = directory() / "runtime-dependencies.txt"
    if not f.is_file():
        raise FileNotFoundError(f"{f} is missing: this auvtrack was built without FMUs")
    return [line.strip() for line in f.read_text().splitlines() if line.strip()]
