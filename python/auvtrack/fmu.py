"""The FMUs shipped inside the auvtrack package (docs/theory.md#fmus), FMI 2.0 and FMI 3.0.

Three FMUs, built from the same C++ core as :func:`auvtrack.simulate`, each as FMI 2.0
(``fmus/<Name>.fmu``) and FMI 3.0 (``fmus/fmi3/<Name>.fmu``, the same model and
variables; ``path(name, fmi_version=3)``):

- ``AUVClosedLoop`` (co-simulation): reference generator + controller + vehicle, in an
  optional ocean current (``current_*`` parameters); inputs the body-frame disturbance
  ``X_ext, Y_ext, N_ext``; outputs the state, the forces, the reference, the tracking
  errors, ``u_r, v_r`` and the current ``V_cx, V_cy``.
- ``AUVPlant`` (co-simulation and model exchange): the vehicle alone; inputs ``F_u, F_r``
  (+ disturbance, + current ``V_cx, V_cy``), continuous states ``x, y, psi, u_r, v_r, r``
  (relative to the water; outputs ``u, v`` over ground).
- ``AUVTracker`` (co-simulation): measured state in, ``F_u, F_r``, reference and errors
  out, with direct feedthrough.

::

    import auvtrack.fmu
    auvtrack.fmu.names()                        # ['AUVClosedLoop', 'AUVPlant', 'AUVTracker']
    auvtrack.fmu.path("AUVPlant")               # the installed AUVPlant.fmu (FMI 2.0)
    auvtrack.fmu.path("AUVPlant", fmi_version=3)  # its FMI 3.0 build, fmus/fmi3/AUVPlant.fmu
    auvtrack.fmu.export("AUVPlant", "models/")  # copy it out for another FMI tool

    report = auvtrack.fmu.check("AUVPlant")     # fmpy validation + short simulations
    report.passed                               # True; print(report) shows every check

    from fmpy import simulate_fmu
    res = simulate_fmu(str(auvtrack.fmu.path("AUVClosedLoop")), output_interval=0.1)

See docs/fmu.md for the variables and how to couple AUVPlant and AUVTracker.
"""

from __future__ import annotations

import math
import os
import pathlib
import shutil
from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Tuple, Union

import numpy as np

from ._output import output_file

__all__ = [
    "NAMES",
    "directory",
    "names",
    "path",
    "export",
    "FMI_VERSIONS",
    "SSP_NAME",
    "ssp_path",
    "export_ssp",
    "runtime_dependencies",
    "Check",
    "CheckReport",
    "check",
    "CHECK_MAX_STEPS",
]

#: The FMUs the build produces (fmu/CMakeLists.txt).
NAMES = ("AUVClosedLoop", "AUVPlant", "AUVTracker")

#: The FMI versions each FMU is built for.
FMI_VERSIONS = (2, 3)


def directory() -> pathlib.Path:
    """The folder holding the installed ``.fmu`` files (``auvtrack/fmus``)."""
    return pathlib.Path(__file__).resolve().parent / "fmus"


def names() -> List[str]:
    """Names of the FMUs installed with this package (empty if it was built without them)."""
    d = directory()
    return [n for n in NAMES if (d / f"{n}.fmu").is_file()]


def _fmi_version(fmi_version: Any) -> int:
    if isinstance(fmi_version, bool) or fmi_version not in FMI_VERSIONS:
        raise ValueError(f"fmi_version: must be 2 or 3 (got {fmi_version!r})")
    return int(fmi_version)


def path(name: str, fmi_version: int = 2) -> pathlib.Path:
    """Path of the installed FMU ``name`` (e.g. ``"AUVPlant"``; a ``.fmu`` suffix is accepted).

    ``fmi_version`` 2 (default) gives ``fmus/<name>.fmu``, 3 the FMI 3.0 build
    ``fmus/fmi3/<name>.fmu`` (same model, variables and value references).

    Raises ValueError for an unknown name or version and FileNotFoundError when the package
    was built without FMUs (the build needs fmpy, whose ``c-code`` folder holds the FMI
    headers).
    """
    if not isinstance(name, str):
        raise TypeError(f"name: must be a string, got {type(name).__name__}")
    version = _fmi_version(fmi_version)
    stem = name[:-4] if name.endswith(".fmu") else name
    if stem not in NAMES:
        raise ValueError(f"name: must be one of {', '.join(NAMES)} (got {name!r})")
    folder = directory() if version == 2 else directory() / "fmi3"
    p = folder / f"{stem}.fmu"
    if not p.is_file():
        raise FileNotFoundError(
            f"{p} is missing: this auvtrack was built without FMUs (they need fmpy at build "
            f"time for the FMI {version}.0 headers; reinstall with fmpy available)"
        )
    return p


def export(
    name: str, destination: Union[str, os.PathLike] = ".", fmi_version: int = 2
) -> pathlib.Path:
    """Copy the FMU ``name`` (FMI ``fmi_version``, 2 or 3) into the folder ``destination``
    (created if needed).

    Returns the path of the copy, ``destination/<name>.fmu`` (FMI 3.0:
    ``destination/<name>_fmi3.fmu``, so both versions can share a folder). The copy is
    written to a temporary name and renamed into place when complete (never a truncated
    FMU).
    """
    source = path(name, fmi_version)
    return _copy_into(
        source, destination, source.name if fmi_version == 2 else f"{source.stem}_fmi3.fmu"
    )


def _copy_into(
    source: pathlib.Path, destination: Union[str, os.PathLike], target_name: str
) -> pathlib.Path:
    target_dir = pathlib.Path(destination)
    if target_dir.exists() and not target_dir.is_dir():
        raise ValueError(f"destination: must be a directory, {target_dir} is a file")
    target_dir.mkdir(parents=True, exist_ok=True)
    target = target_dir / target_name
    with open(source, "rb") as src, output_file(target, "wb") as dst:
        shutil.copyfileobj(src, dst)
    return target


#: The SSP shipped beside the FMUs: AUVPlant and AUVTracker in closed loop.
SSP_NAME = "AUVPlantTracker"


def ssp_path() -> pathlib.Path:
    """Path of the installed ``AUVPlantTracker.ssp`` (docs/fmu.md, "The SSP of AUVPlant
    and AUVTracker").

    An SSP 1.0 system of the FMI 2.0 ``AUVPlant`` and ``AUVTracker`` FMUs, components
    ``plant`` and ``tracker``, the paper scenario's parameters in
    ``resources/AUVPlantTracker.ssv``. Raises FileNotFoundError when the package was built
    without FMUs.
    """
    p = directory() / f"{SSP_NAME}.ssp"
    if not p.is_file():
        raise FileNotFoundError(
            f"{p} is missing: this auvtrack was built without FMUs (they need fmpy at build "
            "time for the FMI 2.0 headers; reinstall with fmpy available)"
        )
    return p


def export_ssp(destination: Union[str, os.PathLike] = ".") -> pathlib.Path:
    """Copy ``AUVPlantTracker.ssp`` into the folder ``destination``, as :func:`export`."""
    return _copy_into(ssp_path(), destination, ssp_path().name)


def runtime_dependencies() -> List[str]:
    """Shared libraries the FMU binaries need beyond libc and libm, as configure found them.

    Empty for a self-contained build (SUNDIALS, libstdc++ and libgcc linked statically);
    an MPI-enabled SUNDIALS (Debian 13) adds the MPI library. See docs/fmu.md.
    """
    f = directory() / "runtime-dependencies.txt"
    if not f.is_file():
        raise FileNotFoundError(f"{f} is missing: this auvtrack was built without FMUs")
    return [line.strip() for line in f.read_text().splitlines() if line.strip()]


@dataclass(frozen=True)
class Check:
    """One check of :func:`check`: its ``name`` (``"validate"``, ``"simulate
    CoSimulation"``, ``"simulate ModelExchange"``), whether it ``passed`` and what it found
    (``detail``). ``str()`` gives the line ``auvtrack fmu check`` prints."""

    name: str
    passed: bool
    detail: str

    def __str__(self) -> str:
        return f"{'PASS' if self.passed else 'FAIL'} {self.name}: {self.detail}"


@dataclass(frozen=True)
class CheckReport:
    """The result of :func:`check`: the checked ``filename`` and its ``checks`` in order.
    ``str()`` gives what ``auvtrack fmu check`` prints (one line per check, then the
    verdict)."""

    filename: pathlib.Path
    checks: Tuple[Check, ...]

    @property
    def passed(self) -> bool:
        """True when every check passed."""
        return bool(self.checks) and all(c.passed for c in self.checks)

    def __str__(self) -> str:
        verdict = "all checks passed" if self.passed else "FAILED"
        return "\n".join([*(str(c) for c in self.checks), f"{self.filename.name}: {verdict}"])


#: The longest simulation :func:`check` runs, in output steps (about a minute).
CHECK_MAX_STEPS = 1_000_000


def _resolve(name_or_filename: Union[str, os.PathLike[str]]) -> pathlib.Path:
    filename = os.fspath(name_or_filename)
    if os.path.isfile(filename):
        return pathlib.Path(filename)
    if filename in NAMES:
        return path(filename)
    raise ValueError(
        f"no such FMU file: {filename} (nor the name of a shipped FMU: {', '.join(NAMES)})"
    )


def check(
    name_or_filename: Union[str, os.PathLike[str]],
    stop_time: float = 10.0,
    start_values: Optional[Mapping[str, Union[float, bool, str]]] = None,
) -> CheckReport:
    """Check one FMU: an ``.fmu`` file, or the name of a shipped FMU (``"AUVPlant"``).

    First fmpy's validation of the archive and its modelDescription.xml; if that passes, a
    simulation from 0 to ``stop_time`` [s] through every interface the FMU declares
    (co-simulation, model exchange), from ``start_values`` (variable name -> value, e.g.
    ``{"m22": 290.0}``; a String variable takes a str, ``{"waypoints": "0,0;40,0;40,20"}``),
    at the FMU's default step (0.1 s if it declares none), which
    passes when it reaches ``stop_time`` with more than one output row, all finite.

    Raises ValueError for a file that does not exist (and is no shipped FMU's name) or a
    ``stop_time`` that is not a positive number or needs more than
    :data:`CHECK_MAX_STEPS` steps, FileNotFoundError for a shipped FMU this
    package was built without, and ImportError when fmpy is not installed.
    """
    stop_time = float(stop_time)
    if not (math.isfinite(stop_time) and stop_time > 0.0):
        raise ValueError(f"stop_time: must be a finite number > 0 s (got {stop_time:g})")
    filename = _resolve(name_or_filename)
    try:
        import fmpy
        from fmpy.validation import validate_fmu
    except ImportError as exc:
        raise ImportError(f"auvtrack.fmu.check() needs fmpy (pip install fmpy): {exc}") from exc
    fmu_file = os.fspath(filename)
    checks: List[Check] = []
    try:
        problems = validate_fmu(fmu_file)
    except Exception as exc:  # fmpy raises many types for broken archives
        problems = [f"{type(exc).__name__}: {exc}"]
    checks.append(
        Check(
            "validate",
            not problems,
            "fmpy.validation.validate_fmu: no problems"
            if not problems
            else "; ".join(str(p) for p in problems),
        )
    )
    if problems:
        return CheckReport(filename, tuple(checks))
    md = fmpy.read_model_description(fmu_file)
    interfaces = [
        kind
        for kind, present in (
            ("CoSimulation", md.coSimulation),
            ("ModelExchange", md.modelExchange),
        )
        if present
    ]
    step = 0.1
    if md.defaultExperiment is not None and md.defaultExperiment.stepSize:
        step = float(md.defaultExperiment.stepSize)
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"{filename.name}: its default step size is not a positive number")
    if stop_time / step > CHECK_MAX_STEPS:
        raise ValueError(
            f"stop_time: at most {CHECK_MAX_STEPS:g} steps of {step:g} s "
            f"(stop_time <= {CHECK_MAX_STEPS * step:g} s; got {stop_time:g})"
        )
    for fmi_type in interfaces:
        checks.append(_simulate(fmu_file, fmi_type, stop_time, step, start_values or {}))
    return CheckReport(filename, tuple(checks))


def _simulate(
    fmu_file: str,
    fmi_type: str,
    stop_time: float,
    step: float,
    start_values: Mapping[str, Union[float, bool, str]],
) -> Check:
    """The simulation check of one interface (``fmi_type``) of an FMU fmpy validated."""
    import fmpy

    name = f"simulate {fmi_type}"
    messages: List[str] = []

    def logger(env: Any, instance: Any, status: int, category: Any, message: Any) -> None:
        text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
        if status >= 1:  # warning, discard, error, fatal: shown with the result
            messages.append(text)

    try:
        result = fmpy.simulate_fmu(
            fmu_file,
            fmi_type=fmi_type,
            start_time=0.0,
            stop_time=stop_time,
            output_interval=step,
            start_values=dict(start_values),
            logger=logger,
        )
    except Exception as exc:  # the FMU reported an error or crashed the importer
        log = f" (FMU log: {'; '.join(messages)})" if messages else ""
        return Check(name, False, f"0 .. {stop_time:g} s failed: {exc}{log}")
    outputs = [n for n in result.dtype.names if n != "time"]
    values = np.array([result[n] for n in outputs], dtype=float)
    t_last = float(result["time"][-1]) if len(result) else float("nan")
    finite = bool(np.all(np.isfinite(values)))
    reached = abs(t_last - stop_time) <= 1e-9 * max(1.0, stop_time)
    detail = (
        f"0 .. {t_last:g} s, {len(result)} output rows, {len(outputs)} outputs"
        f"{', all finite' if finite else ', NON-FINITE outputs'}"
        f"{'' if reached else f', stopped before {stop_time:g} s'}"
    )
    return Check(name, finite and reached and len(result) > 1, detail)
