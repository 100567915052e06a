"""Symbolic (CasADi SX) rigid-body dynamics of the chain, for the hot loop of the reduced map.

A recursive Newton-Euler pass in world coordinates over ``model/chain.py``'s chain; it must equal
Pinocchio's RNEA at random states (tested). Returns joint torques for the pinned chain and the
force the ground applies on the stance toe (the root), plus the swing-toe position.
"""

from __future__ import annotations

import casadi as ca

from ..model.chain import Chain


def _rot(axis, q):
    c, s = ca.cos(q), ca.sin(q)
    ax = tuple(float(a) for a in axis)
    if ax == (1.0, 0.0, 0.0):
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if ax == (0.0, 1.0, 0.0) or ax == (0.0, -1.0, 0.0):
        s = s * ax[1]
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    if ax == (0.0, 0.0, 1.0):
        return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
    raise ValueError(f"axis {axis} not supported")


def rnea(chain: Chain, q, qd, qdd):
    """Inverse dynamics of the pinned chain: (tau (n), ground force on the toe (3), swing toe (3))."""
    n = len(chain.joints)
    g = ca.DM([0.0, 0.0, -chain.gravity])
    R = ca.DM.eye(3)
    p = ca.DM.zeros(3)
    w = ca.DM.zeros(3)
    dw = ca.DM.zeros(3)
    a = ca.DM.zeros(3)  # acceleration of the current joint origin
    frames = []
    for i, j in enumerate(chain.joints):
        r = R @ ca.DM(j.origin)
        a = a + ca.cross(dw, r) + ca.cross(w, ca.cross(w, r))
        p = p + r
        axis_w = R @ ca.DM(j.axis)
        dw = dw + axis_w * qdd[i] + qd[i] * ca.cross(w, axis_w)
        w = w + axis_w * qd[i]
        R = R @ _rot(j.axis, q[i])
        frames.append((R, p, w, dw, a, axis_w))
    # body wrenches (force, moment about the joint origin) needed for the motion
    F_next = ca.DM.zeros(3)
    N_next = ca.DM.zeros(3)
    p_next = None
    tau = [None] * n
    for i in reversed(range(n)):
        j = chain.joints[i]
        R, p, w, dw, a, axis_w = frames[i]
        F = F_next
        N = N_next + (ca.cross(p_next - p, F_next) if p_next is not None else 0)
        if j.body is not None:
            b = j.body
            rc = R @ ca.DM(b.com)
            ac = a + ca.cross(dw, rc) + ca.cross(w, ca.cross(w, rc))
            f = b.mass * (ac - g)
            Iw = R @ ca.diag(ca.DM(b.inertia)) @ R.T
            nb = Iw @ dw + ca.cross(w, Iw @ w)
            F = F + f
            N = N + nb + ca.cross(rc, f)
        tau[i] = ca.dot(axis_w, N)
        F_next, N_next, p_next = F, N, p
    link, off = chain.frames["swing_toe"]
    k = [jj.child for jj in chain.joints].index(link)
    Rk, pk = frames[k][0], frames[k][1]
    toe = pk + Rk @ ca.DM(off)
    return ca.vertcat(*tau), F_next, toe
