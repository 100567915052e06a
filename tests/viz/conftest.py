"""The figures' tests reuse the analytic walking arcs of the experiments' tests."""

from tests.experiments.conftest import awaf, exact, nwa  # noqa: F401  (fixtures)
