"""Shared fixtures of the Python test suite.

The expensive closed-loop runs (the paper scenario with either controller, one full
circle, dt = 0.1 s) are computed once per session; each takes a few tens of ms in C++.
"""

import pytest

import auvtrack as at


@pytest.fixture(scope="session")
def params():
    return at.VehicleParams.paper()


@pytest.fixture(scope="session")
def circle():
    return at.Circle(radius=10.0, rate=0.01)


@pytest.fixture(scope="session")
def lookahead(params):
    return at.InverseDynamicsController(params, kp=25.0, kd=5.0, lookahead=1.0)


@pytest.fixture(scope="session")
def paper_controller(params):
    return at.PaperInverseDynamicsController(params, kp=25.0, kd=5.0)


@pytest.fixture(scope="session")
def paper_scenario():
    return at.Scenario.paper()


@pytest.fixture(scope="session")
def paper_result(paper_scenario):
    """Scenario.paper().run(): look-ahead controller, one full circle."""
    return paper_scenario.run()


@pytest.fixture(scope="session")
def paper_literal_result(paper_scenario, paper_controller):
    """The paper scenario with the paper-literal controller."""
    return paper_scenario.with_controller(paper_controller).run()
