"""The public Python names exist as documented (docs/python.md), with units."""

import pickle

import numpy as np
import pytest

import auvtrack as at

PUBLIC = [
    "VehicleParams", "Vehicle", "Path", "Circle", "FigureEight", "StraightLine", "CustomPath",
    "ReferenceGenerator", "ReferencePoint", "ReferenceTrajectory", "Controller",
    "InverseDynamicsController", "PaperInverseDynamicsController", "simulate",
    "SimulationResult", "Stepper", "StepperSnapshot", "Scenario", "Trajectory",
    "InfeasibleReferenceError", "SolverError", "tracking_errors", "wrap_angle",
    "CustomController",
]


def test_version_matches_the_package():
    import pathlib
    import re
    from importlib.metadata import version

    pyproject = pathlib.Path(__file__).resolve().parents[2] / "pyproject.toml"
    declared = re.search(r'^version = "([^"]+)"', pyproject.read_text(), re.MULTILINE)
    assert declared is not None
    assert at.__version__ == version("auvtrack") == declared.group(1)


@pytest.mark.parametrize("name", PUBLIC)
def test_public_name_exists_and_is_documented(name):
    obj = getattr(at, name)
    assert name in at.__all__
    assert obj.__doc__ and len(obj.__doc__) > 40, name


@pytest.mark.parametrize("name", ["VehicleParams", "Circle", "simulate", "Stepper"])
def test_compiled_names_present_as_auvtrack(name):
    assert getattr(at, name).__module__ == "auvtrack"


@pytest.mark.parametrize(
    "obj, units",
    [
        (at.VehicleParams, ["[kg]", "[kg/s]", "[kg/m]", "[kg m^2]"]),
        (at.Circle, ["[m]", "[rad/s]", "[rad]"]),
        (at.simulate, ["[s]", "[m, m, rad]", "[N]", "[N m]"]),
        (at.InverseDynamicsController, ["[1/s^2]", "[1/s]", "[m]", "[N]"]),
        (at.ReferenceGenerator, ["[rad]", "[m/s]", "[s]"]),
        (at.Stepper.advance_to, ["[s]"]),
        (at.Vehicle.derivatives, ["[N]", "[N m]"]),
    ],
)
def test_docstrings_state_units(obj, units):
    for unit in units:
        assert unit in obj.__doc__, (obj, unit)


def test_reference_point_properties_document_units():
    assert "[m/s]" in at.ReferencePoint.u.__doc__
    assert "[N m]" in at.ReferencePoint.F_r.__doc__
    assert "[rad/s^2]" in at.ReferencePoint.r_dot.__doc__


def test_exceptions_are_runtime_errors_with_time():
    assert issubclass(at.InfeasibleReferenceError, RuntimeError)
    assert issubclass(at.SolverError, RuntimeError)
    assert not issubclass(at.SolverError, at.InfeasibleReferenceError)
    assert at.InfeasibleReferenceError.__module__ == "auvtrack"
    e = at.SolverError("x")
    assert e.time is None and e.flag is None and e.flag_name is None


def test_solver_error_pickles_with_its_attributes(params, circle, lookahead):
    with pytest.raises(at.SolverError) as info:
        at.simulate(params, circle, lookahead, 10.0, 0.1, rtol=1e-30, atol=1e-30)
    copy = pickle.loads(pickle.dumps(info.value))
    assert type(copy) is at.SolverError
    assert (copy.time, copy.flag, copy.flag_name) == (info.value.time, info.value.flag,
                                                      info.value.flag_name)
    assert str(copy) == str(info.value)


def test_signal_tables():
    assert at.SIGNALS == ("t", "x", "y", "psi", "u", "v", "r", "F_u", "F_r",
                          "x_e", "y_e", "psi_e", "u_e", "v_e", "r_e", "X_ext", "Y_ext", "N_ext",
                          "u_r", "v_r", "V_cx", "V_cy")
    assert at.REFERENCE_SIGNALS == (
        "t", "x", "y", "x_dot", "y_dot", "x_ddot", "y_ddot", "psi", "u", "v", "r", "u_dot",
        "v_dot", "r_dot", "gamma", "gamma_dot", "beta", "v_P", "v_P_dot", "omega",
        "omega_dot", "F_u", "F_r", "V_cx", "V_cy", "V_cx_dot", "V_cy_dot")
    for name in at.SIGNALS + at.REFERENCE_SIGNALS:
        assert at.UNITS[name]
    assert at.UNITS["F_r"] == "N m" and at.UNITS["omega_dot"] == "rad/s^2"


def test_package_example_runs(params, circle):
    """The basic usage snippet (reference, controller, simulate, Scenario), line by line."""
    ref = at.ReferenceGenerator(params, circle)
    pt = ref.at(0.0)
    for name in ("u", "v", "r", "psi", "gamma", "F_u", "F_r"):
        assert np.isfinite(getattr(pt, name))
    ctrl = at.InverseDynamicsController(params, kp=25.0, kd=5.0, lookahead=1.0)
    res = at.simulate(params, circle, ctrl, t_end=600.0, dt=0.1, initial_error=(0.5, 1.0, 1.0))
    for a in (res.t, res.x, res.F_u, res.x_e, res.psi_e, res.reference.u):
        assert isinstance(a, np.ndarray) and a.shape == (6001,) and a.dtype == np.float64
    assert res.stats["steps"] > 0 and res.stats["rhs_evaluations"] >= res.stats["steps"]
    assert isinstance(at.Scenario.paper().run(), at.SimulationResult)


def test_import_stays_light():
    # the heavy libraries load when a study, a plot or a campaign needs them, so
    # `import auvtrack` (and every CLI command's start-up) does not pay for them
    import subprocess
    import sys

    code = ("import sys, auvtrack; print(sorted(m for m in ('pandas', 'matplotlib', "
            "'pyarrow', 'xarray', 'zarr', 'dask', 'distributed') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]", out
