"""The walk's unpushed course, and the foot placement that steers back to it (issue 28, item 3;
``control.placement``; docs/push_recovery.md).

Foot placement compares two of the controller's predictions of a step's pre-impact state: from the
measured state, and from the walk as it would have gone without the push. That second one is the
course: the state measured just before the push, carried forward step by step on the controller's
model (each step's touchdown predicted, then its impact and the next step's h_c as a walker does
them). So the law needs no orbit of its own and an unpushed walk is never touched.

Both walkers use these two functions: ``after_push`` at a push the law reacts to (the pushed step
lands where the H-LIP law puts it), ``at_touchdown`` at each impact while a course is kept (the
next step's landing is chosen from the measured post-impact state, for ``[recovery]
placement_steps`` steps after the pushed one; the step after those is the library's, its h_c the
transition back).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..control.gait import GaitParams
from ..control.law import StepLaw

Predict = Callable[[StepLaw, np.ndarray, np.ndarray], "tuple | None"]


@dataclass(frozen=True)
class Course:
    """A step of the unpushed course: its law, a state on it (model coordinates), the prediction
    of its pre-impact state (``Predict``'s (q-, qd-, time, impact) or None), and how many more
    steps the placement may steer."""

    step: StepLaw
    q: np.ndarray
    qd: np.ndarray
    predicted: tuple | None
    steps_left: int


def after_push(step: StepLaw, reacted: StepLaw, q, qd_before, qd_after,
               predict: Predict) -> tuple[StepLaw, Course | None]:
    """At a push the law reacted to: the pushed step's landing chosen (``StepLaw.placed``).

    Args:
        step: the step's law before the push; reacted: after it (``StepLaw.react``).
        q, qd_before, qd_after: the measured state around the push.
        predict: the controller's prediction (a walker's ``predict``).
    Returns:
        (the step's law, the course, or None: no placement law, or the model predicts a fall on
        either course).
    """
    if not step.places_feet:
        return reacted, None
    steps = step.law.reaction.config.placement_steps
    course = Course(step, q, qd_before, predict(step, q, qd_before), steps)
    pushed = predict(reacted, q, qd_after)
    if course.predicted is None or pushed is None:
        return reacted, None
    return reacted.placed(q, qd_after, course.predicted, pushed) or reacted, course


def at_touchdown(course: Course | None, step: StepLaw, gait: GaitParams, outputs_gait: GaitParams, q, qd,
                 sign: float, predict: Predict) -> tuple[StepLaw, Course | None]:
    """At an impact while a course is kept: the course carried over its touchdown and the new
    step's landing chosen from the measured post-impact state (q, qd).

    Args:
        course: the course of the step that just ended, or None (then nothing changes).
        step: the new step's law (``HZDLaw.begin_step``); gait, outputs_gait, sign: as there.
        q, qd: the measured post-impact state.
        predict: the controller's prediction.
    Returns:
        (the new step's law, the course of the new step, or None: the placement is over).
    """
    if course is None or course.steps_left <= 0 or course.predicted is None:
        return step, None
    law = step.law
    imp = course.predicted[3]  # the predicted touchdown's impact
    ref = law.begin_step(gait, outputs_gait, imp.q, imp.qd, sign)
    nxt = Course(ref, imp.q, imp.qd, predict(ref, imp.q, imp.qd), course.steps_left - 1)
    mine = predict(step, q, qd)
    if nxt.predicted is None or mine is None:
        return step, None
    return step.placed(q, qd, nxt.predicted, mine) or step, nxt
