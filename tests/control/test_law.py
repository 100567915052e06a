"""The law's pick among re-targeted paths (``control.law._pick``, the reaction's and the impact
steadying's choice): the first with the stall margin, else the standing one with the most theta',
else the first; lazily, so paths after the one taken are never built or predicted."""

import itertools

import pytest

from driftless.control.law import _pick


def _margins(values):
    """Paths named by index, a margin function reading ``values`` and the list of those asked."""
    asked = []

    def margin(law, q, qd):
        asked.append(law)
        return values[law]
    return margin, asked


def test_the_first_path_with_the_margin_is_taken_and_nothing_after_it_is_predicted():
    margin, asked = _margins([None, 0.1, 0.3, 0.5])
    built = []

    def laws():
        for i in itertools.count():
            built.append(i)
            yield i
    assert _pick(laws(), None, None, margin, 0.2) == 2
    assert asked == [0, 1, 2] and built == [0, 1, 2]


@pytest.mark.parametrize("values, least, taken", [
    ([None, 0.1, 0.15, None], 0.2, 2),  # none has the margin: the standing one with the most theta'
    ([None, 0.15, 0.1], 0.2, 1),
    ([0.05, 0.3], 0.2, 1),  # the first is not preferred when another has the margin
    ([None, None, None], 0.2, 0),  # none stands: the first
    ([0.0, None], 0.0, 0),  # a margin equal to the least one counts
    ([-0.1, None], 0.0, 0),  # a walk that rolls back but lands on its feet still stands
])
def test_without_the_margin_the_most_theta_dot_and_without_a_standing_path_the_first(values, least, taken):
    margin, _ = _margins(values)
    assert _pick(range(len(values)), None, None, margin, least) == taken
