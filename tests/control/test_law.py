"""The law's pick among re-targeted paths (``control.law._pick``, the reaction's and the impact
steadying's choice): the first tracked path with the preferred stall margin, else the first
tracked with the least one, else the first untracked with the preferred one, then with the least,
else the standing one with the most theta', else the first that lands (it falls only after the next impact, where the walker steadies the
step again), else the one whose fall comes last; lazily, so paths after the one taken are never
built or predicted."""

import itertools

import pytest

from driftless.control.law import Forecast, _pick


class Falls(float):
    """A path predicted to fall within this step after this many seconds."""


class Lands(float):
    """A path predicted to land and fall in the next step, this many seconds from now."""


def _forecasts(values):
    """Paths named by index, a forecast function reading ``values`` (the least theta' of a path
    that stands, or (least theta', largest |y|) of one, or a ``Falls`` or ``Lands``) and the list
    of those asked."""
    asked = []

    def forecast(law, q, qd):
        asked.append(law)
        v = values[law]
        if isinstance(v, (Falls, Lands)):
            return Forecast(None, isinstance(v, Lands), float(v))
        least, error = v if isinstance(v, tuple) else (v, 0.0)
        return Forecast(least, True, float("inf"), error)
    return forecast, asked


def test_the_first_path_with_the_margin_is_taken_and_nothing_after_it_is_predicted():
    forecast, asked = _forecasts([Falls(0.3), 0.1, 0.3, 0.5])
    built = []

    def laws():
        for i in itertools.count():
            built.append(i)
            yield i
    assert _pick(laws(), None, None, forecast, 0.2) == 2
    assert asked == [0, 1, 2] and built == [0, 1, 2]


@pytest.mark.parametrize("values, least, taken", [
    ([Falls(0.3), 0.1, 0.15, Falls(0.3)], 0.2, 2),  # none has the margin: the standing one with the most theta'
    ([Falls(0.3), 0.15, 0.1], 0.2, 1),
    ([0.05, 0.3], 0.2, 1),  # the first is not preferred when another has the margin
    ([Lands(1.5), 0.05], 0.2, 1),  # a path that stands beats one that only lands
    ([Falls(0.3), Lands(1.2), Lands(1.9)], 0.2, 1),  # none stands: the first that lands
    ([Falls(0.9), Lands(0.7)], 0.2, 1),  # ... even against a fall within the step that comes later
    ([Falls(0.1), Falls(0.5), Falls(0.2)], 0.2, 1),  # none lands: the fall that comes last
    ([Falls(0.3), Falls(0.3)], 0.2, 0),  # the first of equals
    ([0.0, Falls(0.3)], 0.0, 0),  # a margin equal to the least one counts
    ([-0.1, Falls(0.3)], 0.0, 0),  # a walk that rolls back but lands on its feet still stands
])
def test_without_the_margin_the_most_theta_dot_then_the_first_that_lands_then_the_latest_fall(values, least, taken):
    forecast, asked = _forecasts(values)
    assert _pick(range(len(values)), None, None, forecast, least) == taken
    margin = not isinstance(values[taken], (Falls, Lands)) and values[taken] >= least
    assert asked == list(range(taken + 1 if margin else len(values)))  # all asked unless one had the margin


@pytest.mark.parametrize("values, taken, asked", [
    ([Falls(0.3), 0.25, 0.32, 0.5], 2, 3),  # the first with the preferred margin, nothing after it asked
    ([0.25, 0.22, 0.1], 0, 3),  # none has it: the first with the least margin, after asking them all
    ([0.1, 0.22, 0.28], 1, 3),  # ... not the one with the most theta'
    ([0.1, 0.15, Lands(1.0)], 1, 3),  # none has even the least margin: the most theta', as before
    ([0.3, 0.25], 0, 1),  # a margin equal to the preferred one counts
])
def test_a_preferred_margin_is_sought_past_the_least_one(values, taken, asked):
    """With ``prefer`` (0.3) above ``least`` (0.2) the pick goes on past the first path with the
    least margin until one has the preferred margin, and falls back on that first path, not on
    the one with the most theta'."""
    forecast, seen = _forecasts(values)
    assert _pick(range(len(values)), None, None, forecast, 0.2, 0.3) == taken
    assert seen == list(range(asked))


@pytest.mark.parametrize("prefer", [None, 0.2, 0.1])
def test_a_preferred_margin_at_or_below_the_least_one_is_the_least_one(prefer):
    """``prefer`` None, equal to ``least`` or below it: the pick is the one with ``least`` alone."""
    forecast, seen = _forecasts([0.1, 0.25, 0.5])
    assert _pick(range(3), None, None, forecast, 0.2, prefer) == 1 and seen == [0, 1]


@pytest.mark.parametrize("values, taken, asked", [
    ([(0.4, 0.12), (0.25, 0.03), (0.35, 0.05), 0.5], 2, 3),  # the first tracked with the preferred margin
    ([(0.4, 0.12), (0.25, 0.03), (0.22, 0.01)], 1, 3),  # tracked with the least margin beats untracked with more
    ([(0.4, 0.12), (0.25, 0.10), 0.1], 0, 3),  # none tracked: the preferred margin first, as without tracking
    ([(0.25, 0.10), (0.4, 0.12), 0.1], 1, 3),
    ([(0.1, 0.01), (0.15, 0.2)], 1, 2),  # none keeps the least margin: the most theta', tracked or not
    ([(0.35, 0.08), 0.5], 0, 1),  # an error equal to the bound is tracked
])
def test_a_tracked_path_comes_before_one_whose_outputs_leave_it(values, taken, asked):
    """With ``max_error`` (0.08 rad) a path whose predicted |y| exceeds it (the model does not
    hold it: the plant's walk is not the one predicted) comes after every tracked path with the
    least margin (0.2), and the search stops only at a tracked one with the preferred (0.3)."""
    forecast, seen = _forecasts(values)
    assert _pick(range(len(values)), None, None, forecast, 0.2, 0.3, 0.08) == taken
    assert seen == list(range(asked))


def test_without_a_tracking_bound_the_error_is_not_looked_at():
    forecast, seen = _forecasts([(0.1, 0.0), (0.4, 5.0), 0.5])
    assert _pick(range(3), None, None, forecast, 0.2, 0.3) == 1 and seen == [0, 1]
