"""The full-order closed loop (1) under u*_p, compiled: x = (q, qd) -> (xd, ground force, u, y,
swing toe), with one DOP853 step of it (``dop853.py``).

The same CasADi RNEA as the zero dynamics gives M(q) (its Jacobian in qdd) and h(q, qd); the
IO-linearising law of ``hzd.py`` is then formed symbolically and the whole right-hand side compiled
to C. ``hzd.IOLinearizingController`` with Pinocchio is the reference it is tested against.

The motors and the foot are the robot's (the MJCF's): every torque is first held within the
motors' limit ``umax`` (N m, the last input; ``motor_limited``; the MJCF's motors have 150 N m,
the library's orbits peak at about 30), and then the ankle-roll torque u3 is clipped so that the
plant's ground force keeps the lateral centre of pressure |u3| / F_z within ``cop`` (m;
``foot_limited``), as MuJoCo's walker clips it with the measured force. The other torques are
u*'s within the limit. The unpushed library needs at most 0.048 m, so neither clip acts on its
orbits.

A plant that is not the controller's model (``foreign_closed_loop_function``): the law's u* comes
from the controller's numbers, the motion from the plant's, whose parameters are an input
(``symbolic.param_vector``). One library per controller serves every plant of the structure, so a
perturbed plant runs the same compiled DOP853 steps as the model, with no Pinocchio call within a
step (its impacts stay Pinocchio's).
"""

from __future__ import annotations

import casadi as ca

from ..model.chain import THETA_GRAD
from ..model.robot import B_MATRIX, BipedModel
from .codegen import compile_functions
from .gait import path_terms
from .dop853 import step_function
from .symbolic import N_PARAMS, rnea, symbolic_chain
from .zero_dynamics import _unpack_path, n_path_params

_COMPILED: dict = {}


def _dynamics(chain, q, qd):
    """(M, h, dF/dqdd, F at qdd = 0, swing toe) of the chain's inverse dynamics."""
    acc = ca.SX.sym("acc", 9)
    tau, F, toe = rnea(chain, q, qd, acc)
    return ca.jacobian(tau, acc), ca.substitute(tau, acc, ca.DM.zeros(9)), ca.jacobian(F, acc), \
        ca.substitute(F, acc, ca.DM.zeros(9)), toe


def _spd_solve(Mm, rhs):
    """M^-1 rhs for a mass matrix M (symmetric positive definite) by its LDL^T factors, read from
    M's upper triangle: half the operations of the general symbolic QR (1689 against 3600
    instructions for 9 x 8), and no pivoting is needed for a positive definite matrix."""
    sym = ca.triu(Mm) + ca.triu(Mm, False).T
    D, LT, p = ca.ldl(sym)
    return ca.ldl_solve(rhs, D, LT, p)


NO_LIMIT = 1e9  # a ``cop`` (m) or ``umax`` (N m) input that never clips (a plant that clips itself)


def motor_limited(u, umax):
    """u with every torque held within the motors' limit: |u_i| <= umax.

    Args:
        u: (7,) torques (N m); umax: the limit (N m).
    Returns:
        (7,) torques (CasADi).
    """
    return ca.fmin(ca.fmax(u, -umax), umax)


def foot_limited(u, X, JF, F0, cop):
    """u with u3 clipped to the foot: |u3| <= cop F_z, F_z the plant's normal force under u.

    F_z is affine in u (qdd = X[:, :7] u - X[:, 7], F = JF qdd + F0): F_z = a + b u, so the clipped
    u3 solves u3 = sign(u3*) cop (a + b u) with the other torques held. Without load (F_z <= 0:
    the walker's normal-force event ends the step there) u is left alone.

    Args:
        u: (7,) torques; X: the plant's M^-1 [B h] (9 x 8); JF, F0: its ground force's terms;
        cop: the largest |u3| / F_z (m).
    Returns:
        (7,) torques (CasADi).
    """
    b = JF[2, :] @ X[:, :7]
    a = F0[2] - JF[2, :] @ X[:, 7]
    sgn, fz = ca.sign(u[0]), a + b @ u
    clipped = sgn * cop * (a + b[1:] @ u[1:]) / (1 - sgn * cop * b[0])
    u0 = ca.if_else(ca.logic_and(fz > 0, ca.fabs(u[0]) > cop * fz), clipped, u[0])
    return ca.vertcat(u0, u[1:])


def _law(chain, M: int, q, qd, P, hc_on, kp, kd):
    """u* + PD of the outputs under ``chain``'s dynamics, and the outputs y."""
    alpha, th_p, th_m, th_c, y0, dy0, hs = _unpack_path(P, M)
    th = ca.dot(ca.DM(THETA_GRAD), q)
    thd = ca.dot(ca.DM(THETA_GRAD), qd)
    h, h1, h2 = path_terms(th, alpha, th_p, th_m, th_c, y0, dy0, hs, hc_on)
    Mm, hv, JF, F0, toe = _dynamics(chain, q, qd)
    H = ca.horzcat(ca.DM.zeros(7, 2), ca.DM.eye(7)) - h1 @ ca.DM(THETA_GRAD).T
    y = q[2:] - h
    yd = H @ qd
    X = _spd_solve(Mm, ca.horzcat(ca.DM(B_MATRIX), hv))
    A = H @ X[:, :7]
    u = ca.solve(A, H @ X[:, 7] + h2 * thd**2 - kp * y - kd * yd)
    return u, y, (X, JF, F0, toe)


def closed_loop_function(model: BipedModel, M: int, foot: bool = True) -> ca.Function:
    """The closed loop with the controller's model as the plant: (x, P, hc_on, kp, kd, cop, umax)
    -> (xd, ground force, u, y, swing toe), the torques held within umax (``motor_limited``) and
    then u3 clipped to the foot (``foot_limited``).

    Args:
        model: the robot; M: the Bezier degree.
        foot: clip the torques (inputs ``cop``, ``umax``); False: no clip and neither input (a
            plant that clips them itself, MuJoCo's loop).
    Returns:
        CasADi Function.
    """
    x = ca.SX.sym("x", 18)
    P = ca.SX.sym("P", n_path_params(M))
    hc_on, kp, kd, cop = ca.SX.sym("hc_on"), ca.SX.sym("kp"), ca.SX.sym("kd"), ca.SX.sym("cop")
    umax = ca.SX.sym("umax")
    q, qd = x[:9], x[9:]
    u, y, (X, JF, F0, toe) = _law(model.chain, M, q, qd, P, hc_on, kp, kd)
    if foot:
        u = foot_limited(motor_limited(u, umax), X, JF, F0, cop)
    qdd = X[:, :7] @ u - X[:, 7]
    grf = JF @ qdd + F0
    return ca.Function("closed_loop", [x, P, hc_on, kp, kd] + ([cop, umax] if foot else []),
                       [ca.vertcat(qd, qdd), grf, u, y, toe])


def foreign_closed_loop_function(controller: BipedModel, M: int) -> ca.Function:
    """The controller's law on a plant of the same structure whose parameters are the last input:
    (x, P, hc_on, kp, kd, theta, cop, umax) -> (xd, ground force, u, y, swing toe), theta the
    plant's ``symbolic.param_vector``; the torques held within umax, then u3 clipped to the foot
    under the plant's ground force."""
    x = ca.SX.sym("x", 18)
    P = ca.SX.sym("P", n_path_params(M))
    hc_on, kp, kd, theta = ca.SX.sym("hc_on"), ca.SX.sym("kp"), ca.SX.sym("kd"), ca.SX.sym("theta", N_PARAMS)
    cop, umax = ca.SX.sym("cop"), ca.SX.sym("umax")
    q, qd = x[:9], x[9:]
    u, y, _ = _law(controller.chain, M, q, qd, P, hc_on, kp, kd)
    Mp, hp, JF, F0, toe = _dynamics(symbolic_chain(theta), q, qd)
    Xp = _spd_solve(Mp, ca.horzcat(ca.DM(B_MATRIX), hp))
    u = foot_limited(motor_limited(u, umax), Xp, JF, F0, cop)
    qdd = Xp[:, :7] @ u - Xp[:, 7]
    grf = JF @ qdd + F0
    return ca.Function("closed_loop", [x, P, hc_on, kp, kd, theta, cop, umax],
                       [ca.vertcat(qd, qdd), grf, u, y, toe])


def compiled_closed_loop(model: BipedModel, M: int) -> dict[str, ca.Function]:
    """The compiled closed loop and its DOP853 step (``dop853.step_function``), in one library.

    Args:
        model: the robot.
        M: the Bezier degree.
    Returns:
        dict with "closed_loop" (x, P, hc_on, kp, kd, cop, umax) -> (xd, grf, u, y, swing toe) and
        "dop853_step".
    """
    key = (model.params_hash, M)
    if key not in _COMPILED:
        f = closed_loop_function(model, M)
        _COMPILED[key] = compile_functions(f"closed_loop_{model.params_hash}_d{M}", [f, step_function(f)])
    return _COMPILED[key]


def compiled_foreign_closed_loop(controller: BipedModel, M: int) -> dict[str, ca.Function]:
    """``foreign_closed_loop_function`` and its DOP853 step, compiled once per controller.

    Args:
        controller: the controller's model; M: the Bezier degree.
    Returns:
        dict with "closed_loop" (x, P, hc_on, kp, kd, theta, cop, umax) and "dop853_step" (its
        inputs, theta, cop and umax).
    """
    key = ("foreign", controller.params_hash, M)
    if key not in _COMPILED:
        f = foreign_closed_loop_function(controller, M)
        _COMPILED[key] = compile_functions(f"foreign_loop_{controller.params_hash}_d{M}", [f, step_function(f)])
    return _COMPILED[key]
