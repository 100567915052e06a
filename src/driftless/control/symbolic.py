"""Symbolic (CasADi SX) rigid-body dynamics of the chain, for the hot loop of the reduced map.

A recursive Newton-Euler pass in world coordinates over ``model/chain.py``'s chain; it must equal
Pinocchio's RNEA at random states (tested). Returns joint torques for the pinned chain and the
force the ground applies on the stance toe (the root), plus the swing-toe position. The chain's
numbers may be symbols (``symbolic_params``): the dynamics of any robot of this structure, its
parameters an input of the compiled function.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import casadi as ca
import numpy as np

from ..model.chain import Chain, build_chain
from ..model.params import RobotParams

# The parameters of a robot of this structure as one vector (a plant's, an input of compiled code).
PARAM_FIELDS = tuple(f.name for f in dataclasses.fields(RobotParams))
PARAM_SIZES = tuple(3 if f.name.endswith("_inertia") else 1 for f in dataclasses.fields(RobotParams))
N_PARAMS = sum(PARAM_SIZES)


def param_vector(params: RobotParams) -> np.ndarray:
    """RobotParams as the vector ``symbolic_params`` reads, in ``PARAM_FIELDS`` order."""
    return np.concatenate([np.atleast_1d(np.asarray(getattr(params, n), float)) for n in PARAM_FIELDS])


def symbolic_params(theta) -> SimpleNamespace:
    """RobotParams' fields as slices of the symbol vector ``theta`` (N_PARAMS long), for
    ``build_chain``."""
    out, i = {}, 0
    for name, n in zip(PARAM_FIELDS, PARAM_SIZES):
        out[name] = theta[i] if n == 1 else tuple(theta[i + k] for k in range(n))
        i += n
    return SimpleNamespace(**out)


def symbolic_chain(theta) -> Chain:
    """The left-stance chain of the robot whose parameters are the symbols ``theta``."""
    return build_chain(symbolic_params(theta))


def _vec(v):
    """A 3-vector of numbers (as the DM the numeric chain has always given) or of symbols."""
    return ca.DM(v) if all(isinstance(x, (int, float)) for x in v) else ca.vertcat(*v)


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
    g = _vec([0.0, 0.0, -chain.gravity])
    R = ca.DM.eye(3)
    p = ca.DM.zeros(3)
    w = ca.DM.zeros(3)
    dw = ca.DM.zeros(3)
    a = ca.DM.zeros(3)  # acceleration of the current joint origin
    frames = []
    for i, j in enumerate(chain.joints):
        r = R @ _vec(j.origin)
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
            rc = R @ _vec(b.com)
            ac = a + ca.cross(dw, rc) + ca.cross(w, ca.cross(w, rc))
            f = b.mass * (ac - g)
            Iw = R @ ca.diag(_vec(b.inertia)) @ R.T
            nb = Iw @ dw + ca.cross(w, Iw @ w)
            F = F + f
            N = N + nb + ca.cross(rc, f)
        tau[i] = ca.dot(axis_w, N)
        F_next, N_next, p_next = F, N, p
    link, off = chain.frames["swing_toe"]
    k = [jj.child for jj in chain.joints].index(link)
    Rk, pk = frames[k][0], frames[k][1]
    toe = pk + Rk @ _vec(off)
    return ca.vertcat(*tau), F_next, toe
