"""The recovery stride: what to walk when the plan cannot be followed (z outside B_R, or no plan
found from here), chosen by looking a few strides ahead over AWAF."""

from __future__ import annotations

import numpy as np

from ..arc import ActionModel, advance
from ..arcs.box import Box


def into_box(box: Box, z) -> np.ndarray:
    """The point of B_R nearest to z, (2,) or (n, 2) (z itself inside), rad/s."""
    c, R = np.asarray(box.center, float), box.radius
    return np.clip(np.asarray(z, float), c - R, c + R)


def box_distance(box: Box, z) -> float:
    """How far z lies outside B_R (max-norm, rad/s; 0 inside)."""
    return float(np.max(np.abs(np.asarray(z, float) - into_box(box, z))))


def _predict(awaf: ActionModel, z, pose, first, held, horizon):
    """Poses (horizon + 1 of (n, 3)) and ok flags of the sequences first[i], then held[i]."""
    poses = [np.repeat(np.asarray(pose, float)[None, :], len(first), axis=0)]
    zs = np.repeat(into_box(awaf.box, z)[None, :], len(first), axis=0)
    ok = np.ones(len(first), bool)
    for h in range(horizon):
        walked, nxt_pose, nxt_z = first if h == 0 else held, poses[-1].copy(), zs.copy()
        for prim in np.unique(walked):
            rows = np.flatnonzero(walked == prim)
            arc = awaf.batch(int(prim), zs[rows])
            good = np.asarray(arc.ok, bool)
            ok[rows] &= good
            nxt_pose[rows] = advance(poses[-1][rows], arc)
            nxt_z[rows] = np.where(good[:, None], arc.z_next, zs[rows])
        nxt_pose[~ok] = poses[-1][~ok]
        poses.append(nxt_pose)
        zs = into_box(awaf.box, nxt_z)
    return poses, ok


def recovery_primitive(awaf: ActionModel, spaces, z, pose, candidates, horizon: int) -> int:
    """The stride to take when the plan cannot be followed, chosen by looking ``horizon`` strides
    ahead: each candidate p is followed by each candidate q held for the rest of the horizon,
    predicted by AWAF from the point of B_R nearest to z (outside the box there is no fit; the arcs
    change slowly with z). The first of ``candidates`` with a sequence that stays free in the first
    of ``spaces`` where any does; when none does, the one whose best sequence keeps farthest from
    the obstacles (``Environment.segments_clearance`` in the last space, the least over the
    sequence's strides). A one-stride look-ahead walks a pushed robot straight into a corner it
    cannot turn out of.

    Args:
        awaf: the AWAF action model (its box and batch).
        spaces: Environments in order of preference (the planner's, with inflated obstacles, then
            the free space itself); empty: no check.
        z: the measured reduced state (rad/s); pose: the measured (X, Y, Theta).
        candidates: primitive indices in order of preference.
        horizon: strides looked ahead (>= 1).
    Returns:
        A primitive index.
    """
    if not spaces:
        return int(candidates[0])
    cand = np.asarray(candidates, dtype=np.int64)
    first, held = np.repeat(cand, len(cand)), np.tile(cand, len(cand))  # sequence i: first[i], then held[i]
    poses, ok = _predict(awaf, z, pose, first, held, horizon)
    if not ok.any():
        return int(candidates[0])
    seg = [(poses[h][:, :2], poses[h + 1][:, :2]) for h in range(horizon)]
    for space in spaces:
        free = ok.copy()
        for a, b in seg:
            free &= space.segments_free(a, b)
        for p in cand:
            if free[first == p].any():
                return int(p)
    # nothing stays free (a push has left the robot heading into an obstacle): the stride whose
    # best continuation keeps farthest from obstacles and walls in the free space itself
    room = np.min([spaces[-1].segments_clearance(a, b) for a, b in seg], axis=0)
    room[~ok] = -np.inf
    return int(first[int(np.argmax(room))])
