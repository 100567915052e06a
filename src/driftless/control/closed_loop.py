"""The full-order closed loop (1) under u*_p, compiled: x = (q, qd) -> (xd, ground force, u, y,
swing toe), with one DOP853 step of it (``dop853.py``).

The same CasADi RNEA as the zero dynamics gives M(q) (its Jacobian in qdd) and h(q, qd); the
IO-linearising law of ``hzd.py`` is then formed symbolically and the whole right-hand side compiled
to C. ``hzd.IOLinearizingController`` with Pinocchio is the reference it is tested against.
"""

from __future__ import annotations

import casadi as ca

from ..model.chain import THETA_GRAD
from ..model.robot import B_MATRIX, BipedModel
from .codegen import compile_functions
from .gait import path_terms
from .symbolic import rnea
from .zero_dynamics import _unpack_path, n_path_params
from .dop853 import step_function

_COMPILED: dict = {}


def closed_loop_function(model: BipedModel, M: int) -> ca.Function:
    x = ca.SX.sym("x", 18)
    P = ca.SX.sym("P", n_path_params(M))
    hc_on, kp, kd = ca.SX.sym("hc_on"), ca.SX.sym("kp"), ca.SX.sym("kd")
    q, qd = x[:9], x[9:]
    alpha, th_p, th_m, th_c, y0, dy0, hs = _unpack_path(P, M)
    th = ca.dot(ca.DM(THETA_GRAD), q)
    thd = ca.dot(ca.DM(THETA_GRAD), qd)
    h, h1, h2 = path_terms(th, alpha, th_p, th_m, th_c, y0, dy0, hs, hc_on)
    acc = ca.SX.sym("acc", 9)
    tau, F, toe = rnea(model.chain, q, qd, acc)
    Mm = ca.jacobian(tau, acc)
    hv = ca.substitute(tau, acc, ca.DM.zeros(9))
    JF = ca.jacobian(F, acc)
    F0 = ca.substitute(F, acc, ca.DM.zeros(9))
    H = ca.horzcat(ca.DM.zeros(7, 2), ca.DM.eye(7)) - h1 @ ca.DM(THETA_GRAD).T
    y = q[2:] - h
    yd = H @ qd
    X = ca.solve(Mm, ca.horzcat(ca.DM(B_MATRIX), hv))
    A = H @ X[:, :7]
    u = ca.solve(A, H @ X[:, 7] + h2 * thd**2 - kp * y - kd * yd)
    qdd = X[:, :7] @ u - X[:, 7]
    grf = JF @ qdd + F0
    return ca.Function("closed_loop", [x, P, hc_on, kp, kd], [ca.vertcat(qd, qdd), grf, u, y, toe])


def compiled_closed_loop(model: BipedModel, M: int) -> dict[str, ca.Function]:
    """The compiled closed loop and its DOP853 step (``dop853.step_function``), in one library.

    Args:
        model: the robot.
        M: the Bezier degree.
    Returns:
        dict with "closed_loop" (x, P, hc_on, kp, kd) -> (xd, grf, u, y, swing toe) and
        "dop853_step".
    """
    key = (model.params_hash, M)
    if key not in _COMPILED:
        f = closed_loop_function(model, M)
        _COMPILED[key] = compile_functions(f"closed_loop_{model.params_hash}_d{M}", [f, step_function(f)])
    return _COMPILED[key]
