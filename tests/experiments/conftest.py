import pytest

from driftless.arcs.actions import NWA
from driftless.arcs.fit import FitConfig, build_awaf
from driftless.arcs.synthetic import AnalyticArcs


@pytest.fixture(scope="session")
def exact():
    return AnalyticArcs()


@pytest.fixture(scope="session")
def nwa(exact):
    return NWA.from_waf(exact, exact.fixed_points)


@pytest.fixture(scope="session")
def awaf(exact):
    return build_awaf(exact, exact.fixed_points, FitConfig(), progress=False).awaf
