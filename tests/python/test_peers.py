"""The peer implementations of benchmarks/peers.py agree with auvtrack on the paper scenario.

Each peer (scipy LSODA on the scalar ``math`` right-hand side, numbalsoda on a numba
cfunc, CasADi SX with CVODES) integrates the paper scenario (600 s, dt 0.1 s, rtol 1e-8,
atol 1e-10) and computes the derived signals (22 reference fields, the forces, the six
errors); every signal is compared with auvtrack's. Tolerance: both sides meet rtol /
atol, so their difference is held to SAFETY * (rtol * max(1, peak|signal|) + atol),
SAFETY = 100 for global against local error and the different methods (the same
allowance as test_independent.py); peers.tolerance. The benchmark applies this same
check before it times a peer. A peer whose package is missing is skipped. Not timed.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest

pytest.importorskip("scipy")  # numpy_closed_loop, which the benchmark builds on, needs it
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import peers  # noqa: E402

SIGNALS = peers.STATES + peers.DERIVED


@pytest.fixture(scope="module")
def problem():
    return peers.Problem()


@pytest.fixture(scope="module")
def auvtrack_result(problem):
    return peers.Auvtrack(problem).counted()


def make(name, problem):
    if name == "numbalsoda":
        pytest.importorskip("numba")
        try:
            peers.numbalsoda_lsoda()
        except ImportError:
            pytest.skip("numbalsoda not installed")
        return peers.NumbaLSODA(problem)
    if name == "casadi":
        pytest.importorskip("casadi")
        return peers.CasadiCVODES(problem)
    return peers.ScipyLSODA(problem)


def test_tolerance_is_derived_from_rtol_and_atol():
    # 100 * (1e-8 * max(1, 8400) + 1e-10) for a signal peaking at 8.4 kN; 1 sets the
    # scale floor.
    assert peers.tolerance(np.array([-8400.0, 3.0])) == pytest.approx(100 * (8.4e-5 + 1e-10))
    assert peers.tolerance(np.array([0.2])) == pytest.approx(100 * (1e-8 + 1e-10))


def test_auvtrack_side_has_every_compared_signal(auvtrack_result):
    missing = [n for n in SIGNALS if n not in auvtrack_result.signals]
    assert not missing
    assert auvtrack_result.rhs > 0


@pytest.mark.parametrize("name", ["scipy", "numbalsoda", "casadi"])
def test_peer_agrees_with_auvtrack(name, problem, auvtrack_result):
    got = make(name, problem).counted()
    assert set(SIGNALS) <= set(got.signals), "the peer computes every compared signal"
    for n in SIGNALS:
        assert got.signals[n].shape == (len(problem.grid),), n
    agreement = peers.check_agreement(got, auvtrack_result)
    assert set(agreement) == set(SIGNALS)
    assert not peers.failures(agreement)
    assert got.rhs > 1000  # 600 s at rtol 1e-8 takes thousands of evaluations


def test_check_detects_a_wrong_peer(problem, auvtrack_result):
    # The comparison can fail: a heading off by 10 * the tolerance is reported.
    wrong = {n: np.array(v, dtype=float) for n, v in auvtrack_result.signals.items()}
    tol = peers.tolerance(wrong["psi"])
    wrong["psi"] = wrong["psi"] + 10 * tol
    bad = peers.failures(peers.check_agreement(peers.Result(wrong), auvtrack_result))
    assert [b.split(":")[0] for b in bad] == ["psi"]
