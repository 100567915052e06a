import pytest

from driftless.arcs.box import Box
from driftless.arcs.fit import FitConfig, fit_awaf
from driftless.arcs.mesh import Mesh, sample_mesh
from driftless.arcs.synthetic import AnalyticArcs


@pytest.fixture(scope="session")
def exact():
    return AnalyticArcs()


@pytest.fixture(scope="session")
def mesh_values(exact):
    return sample_mesh(exact, Mesh(Box((2.2, 0.78), 0.05), 20), ("R1", "R2", "R3"), progress=False)


@pytest.fixture(scope="session")
def awaf(mesh_values):
    return fit_awaf(mesh_values, FitConfig())
