import pytest

from driftless.config import RunConfig
from driftless.pipeline import Pipeline


@pytest.fixture(scope="session")
def pipe(tmp_path_factory):
    """The default pipeline with a private artifact cache (certificate, fits computed once)."""
    return Pipeline(RunConfig.load(), cache=tmp_path_factory.mktemp("cache"), progress=False)
