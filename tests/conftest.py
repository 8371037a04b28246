"""Shared by every test directory: Ctrl-C works whatever started the test run, and the
``python_layer`` marker.

A process started in the background by a non-interactive shell inherits SIGINT as
ignored, and Python then installs no KeyboardInterrupt handler; the interrupt tests
(and the command-line runs they start, which inherit the disposition) would see nothing.
Restoring Python's default handler here also gives the children the default action.

``python_layer`` marks the modules whose subject is the Python layer above the compiled
core, not the core's numerics: what they check cannot depend on the SUNDIALS version
beyond what the API and FMU suites already check on it. ``.ci/sundials7`` runs the suites
against a second SUNDIALS with ``-m "not python_layer"``; ``.ci/test`` runs everything.
A module not listed here runs against both (a new test module is covered by default).
"""

import pathlib
import signal

import pytest

if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

#: The modules of tests/python marked ``python_layer``, by what they test. Their runs
#: call the same simulate() whose results the unmarked modules (test_simulate.py,
#: test_stepper.py, test_reference.py, ..., tests/fmu) check on either SUNDIALS.
PYTHON_LAYER_MODULES = {
    # the command line: argument parsing, exit codes, the files and tables it writes
    "test_cli.py", "test_cli_adaptive.py", "test_cli_campaign.py", "test_cli_current.py",
    "test_cli_errors.py", "test_cli_fmu.py", "test_cli_los.py", "test_cli_metrics.py",
    "test_cli_paper.py", "test_cli_waypoints.py",
    # campaign definitions, executors (threads, processes, Dask) and their storage
    "test_campaign.py",
    # the comparison study's tables and its argument checks (both sides run auvtrack)
    "test_compare.py", "test_review12_compare.py",
    # documentation, examples and shipped text; the docstrings and stubs of the module
    "test_docs.py", "test_docs_docstrings.py", "test_docs_stubs.py", "test_examples.py",
    "test_self_contained.py",
    # plotting and table conversion
    "test_plot.py",
    # the benchmark's peer implementations (scipy, numba, CasADi) against auvtrack
    "test_peers.py",
}


def pytest_configure(config):
    folder = pathlib.Path(__file__).resolve().parent / "python"
    stale = sorted(n for n in PYTHON_LAYER_MODULES if not (folder / n).is_file())
    if stale:
        raise pytest.UsageError(f"tests/conftest.py lists missing test modules: {stale}")


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = pathlib.Path(str(item.fspath))
        if path.parent.name == "python" and path.name in PYTHON_LAYER_MODULES:
            item.add_marker(pytest.mark.python_layer)
