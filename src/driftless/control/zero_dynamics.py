"""Hybrid zero dynamics and the reduced step / stride maps rho_p (paper (14)-(15)).

See docs/architecture.md §3-§4.

On Z~_p the configuration is q = Psi(q1, theta) and the two unactuated rows of (1) give a 2-DoF
system in z = (q1', theta'). q1 is cyclic (yaw equivariance, (8)-(9)), so with theta as the
independent variable a step is an ODE in (q1', theta', q1, t) over [theta+, theta-] with no event
detection. It is integrated by a fixed-step Runge-Kutta method (RK4, or the 8th-order method of
DOP853 for the same accuracy in far fewer evaluations) on two segments, [theta+, theta_c] where h_c
acts and [theta_c, theta-], so no step straddles the kink of h_c. The whole stride (impact restricted to
S cap Z, left step with +beta, impact, right step with -beta) is one CasADi function compiled to C.

Diagnostics are taken at every RK node (and, with RK8, at two inner stages of each step): min theta' (theta monotonic), min normal force, max
friction ratio |F_xy|/F_z, min swing-toe height inside the step, max lateral CoP offset |u3|/F_z and
peak |u_i|, the knee angles (no hyperextension) and the horizontal distance between the toes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.chain import Chain
from .gait import path_terms
from .symbolic import rnea
from scipy.integrate._ivp import dop853_coefficients as dop
from .bezier import bezier

DIAG_NAMES = ("min_thetadot", "min_normal_force", "max_friction_ratio", "min_clearance",
              "max_cop_offset", "u3", "u4", "u5", "u6", "u7", "u8", "u9",
              "min_stance_knee", "max_swing_knee", "min_toe_distance", "min_q1", "max_q1", "max_abs_dy0")
ND = len(DIAG_NAMES)


def _unpack_path(P, M):
    na = 7 * (M + 1)
    alpha = ca.reshape(P[:na], 7, M + 1)
    th_p, th_m, th_c = P[na], P[na + 1], P[na + 2]
    y0, dy0, hs = P[na + 3:na + 10], P[na + 10:na + 17], P[na + 17:na + 24]
    return alpha, th_p, th_m, th_c, y0, dy0, hs


def n_path_params(M: int) -> int:
    return 7 * (M + 1) + 24


def zd_rhs_function(chain: Chain, M: int) -> ca.Function:
    """d/dtheta of (q1', theta', q1, t) on Z~_p, and the node diagnostics (u, ground force, toe)."""
    th = ca.SX.sym("theta")
    x = ca.SX.sym("x", 4)
    hc_on = ca.SX.sym("hc_on")
    P = ca.SX.sym("P", n_path_params(M))
    alpha, th_p, th_m, th_c, y0, dy0, hs = _unpack_path(P, M)
    qa, dqa, ddqa = path_terms(th, alpha, th_p, th_m, th_c, y0, dy0, hs, hc_on)
    xi1, xi2 = x[0], x[1]
    q = ca.vertcat(0, -th - qa[1] / 2, qa)
    dq2, ddq2 = -1 - dqa[1] / 2, -ddqa[1] / 2
    qd = ca.vertcat(xi1, dq2 * xi2, dqa * xi2)
    acc = ca.SX.sym("acc", 2)  # (q1'', theta'')
    qdd = ca.vertcat(acc[0], dq2 * acc[1] + ddq2 * xi2**2, dqa * acc[1] + ddqa * xi2**2)
    tau, F, toe = rnea(chain, q, qd, qdd)
    zero = ca.DM.zeros(2)
    Jt = ca.jacobian(tau, acc)
    t0 = ca.substitute(tau, acc, zero)
    JF = ca.jacobian(F, acc)
    F0 = ca.substitute(F, acc, zero)
    A, b = Jt[0:2, :], t0[0:2]
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    sol = -ca.vertcat(A[1, 1] * b[0] - A[0, 1] * b[1], -A[1, 0] * b[0] + A[0, 0] * b[1]) / det
    tau_s = t0 + Jt @ sol
    F_s = F0 + JF @ sol
    dx = ca.vertcat(sol / xi2, xi1 / xi2, 1 / xi2)
    diag = ca.vertcat(tau_s[2:9], F_s, toe[2], qa[1], qa[6], ca.sqrt(toe[0] ** 2 + toe[1] ** 2))
    return ca.Function("zd_rhs", [th, x, hc_on, P], [dx, diag]).expand()


def _node_diag(x, diag, excl):
    """Diagnostics at one node; ``excl`` = 1 leaves the node out of the clearance check."""
    u = diag[0:7]
    F = diag[7:10]
    fric = ca.sqrt(F[0] ** 2 + F[1] ** 2 + 1e-30) / F[2]
    return ca.vertcat(x[1], F[2], fric, diag[10] + 1e9 * excl, ca.fabs(u[0]) / F[2], ca.fabs(u),
                      diag[11:14], x[2], x[2])


_FOLD_MIN = (0, 1, 3, 12, 14, 15)  # rows of the node diagnostics folded by min; the others by max


def _fold(d):
    """Fold the node diagnostics (one row per DIAG_NAMES entry but the last, n columns) over a step."""
    return ca.vertcat(*[(ca.mmin if i in _FOLD_MIN else ca.mmax)(d[i, :]) for i in range(d.shape[0])])


def rk4_function(rhs: ca.Function, M: int) -> ca.Function:
    """One RK4 step in theta, with the diagnostics at its first node."""
    x = ca.SX.sym("x", 4)
    th, h, on, excl = ca.SX.sym("th"), ca.SX.sym("h"), ca.SX.sym("on"), ca.SX.sym("excl")
    P = ca.SX.sym("P", n_path_params(M))
    k1, dg = rhs(th, x, on, P)
    k2, _ = rhs(th + h / 2, x + h / 2 * k1, on, P)
    k3, _ = rhs(th + h / 2, x + h / 2 * k2, on, P)
    k4, _ = rhs(th + h, x + h * k3, on, P)
    xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("zd_rk4", [x, th, h, on, excl, P], [xn, _node_diag(x, dg, excl)])


def rk8_function(rhs: ca.Function, M: int) -> ca.Function:
    """One step in theta of the explicit 8th-order Runge-Kutta method of Dormand and Prince (the
    12 stages of DOP853, coefficients from SciPy), with the diagnostics folded over three samples:
    the step's first node and the two stages nearest 1/3 and 2/3 of it (as dense as 3 RK4 steps)."""
    S = dop.N_STAGES
    A, b, c = dop.A[:S, :S], dop.B, dop.C[:S]
    sampled = {int(np.argmin(np.abs(c - f))) for f in (1 / 3, 2 / 3)}
    x = ca.SX.sym("x", 4)
    th, h, on, excl = ca.SX.sym("th"), ca.SX.sym("h"), ca.SX.sym("on"), ca.SX.sym("excl")
    P = ca.SX.sym("P", n_path_params(M))
    k, dg = rhs(th, x, on, P)
    ks, diags = [k], [_node_diag(x, dg, excl)]
    for i in range(1, S):
        xi = x + h * sum(float(A[i, j]) * ks[j] for j in range(i) if A[i, j] != 0)
        k, dg = rhs(th + float(c[i]) * h, xi, on, P)
        ks.append(k)
        if i in sampled:
            diags.append(_node_diag(xi, dg, excl))
    xn = x + h * sum(float(b[j]) * ks[j] for j in range(S) if b[j] != 0)
    return ca.Function("zd_rk8", [x, th, h, on, excl, P], [xn, _fold(ca.horzcat(*diags))])


METHODS = {"rk4": rk4_function, "rk8": rk8_function}  # fixed-step methods of the reduced map
STAGES = {"rk4": 4, "rk8": 12}  # right-hand-side evaluations per step of each


def step_function(chain: Chain, M: int, n1: int, n2: int, method: str = "rk4") -> ca.Function:
    """One step of the zero dynamics from theta+ to theta- by ``method`` (n1 + n2 fixed steps,
    looped in C).

    Inputs: x0 = (q1', theta', 0, 0) just after impact, P (path parameters).
    Outputs: x at theta- and the folded diagnostics (DIAG_NAMES but the last).
    """
    rhs = zd_rhs_function(chain, M)
    rk = METHODS[method](rhs, M)
    x0 = ca.MX.sym("x0", 4)
    P = ca.MX.sym("P", n_path_params(M))
    na = 7 * (M + 1)
    th_p, th_m, th_c = P[na], P[na + 1], P[na + 2]
    x = x0
    ds = []
    for (a, b, n, on) in ((th_p, th_c, n1, 1.0), (th_c, th_m, n2, 0.0)):
        h = (b - a) / n
        ths = a + h * ca.DM(np.arange(n)).T
        excl = ca.DM([[1.0 if (k == 0 and on) else 0.0 for k in range(n)]])
        X, Dg = rk.mapaccum(n)(x, ths, h, on, excl, P)
        x = X[:, -1]
        ds.append(Dg)
    _, dg = rhs(th_m, x, 0.0, P)
    ds.append(_node_diag(x, dg, 1.0))
    return ca.Function("zd_step", [x0, P], [x, _fold(ca.horzcat(*ds))])


def stride_function(chain: Chain, M: int, n1: int, n2: int, method: str = "rk4") -> ca.Function:
    """rho_p: pre-impact z -> next stride's pre-impact z, with per-step yaw change and duration.

    Gait inputs G = (alpha (7(M+1)), theta+, theta-, theta_c, qa+ (7), D (9x2), hs (7)); the
    impact restricted to S cap Z is qd+ = D z; h_c's coefficients (y0, dy0) follow from the
    post-impact state so that the output and its theta-derivative vanish at theta+ (hybrid
    invariance). Left step: +hs; right step (mirrored coordinates): -hs.
    Outputs: z+ (2), (dq1_L, dq1_R, T_L, T_R, z at the mid-stride impact (2)), diagnostics
    (ND x 2, one column per step).
    """

    step = step_function(chain, M, n1, n2, method)
    na = 7 * (M + 1)
    ng = na + 3 + 7 + 18 + 7
    z = ca.MX.sym("z", 2)
    G = ca.MX.sym("G", ng)
    alpha = ca.reshape(G[:na], 7, M + 1)
    th_p, th_m, th_c = G[na], G[na + 1], G[na + 2]
    qa_plus = G[na + 3:na + 10]
    D = ca.reshape(G[na + 10:na + 28], 9, 2)
    hs = G[na + 28:na + 35]
    ds = 1 / (th_m - th_p)
    hd0 = bezier(alpha, 0, 0)
    hd1 = bezier(alpha, 0, 1) * ds
    zi = z
    outs, diags = [], []
    for sign in (1.0, -1.0):
        qd = D @ zi
        thd = -qd[1] - qd[3] / 2
        y0 = qa_plus - hd0
        dy0 = qd[2:9] / thd - hd1  # h_s'(theta+) = 0
        P = ca.vertcat(G[:na], th_p, th_m, th_c, y0, dy0, sign * hs)
        xe, d = step(ca.vertcat(qd[0], thd, 0, 0), P)
        diags.append(ca.vertcat(d, ca.mmax(ca.fabs(dy0))))
        outs.append(xe)
        zi = xe[0:2]
    meta = ca.vertcat(outs[0][2], outs[1][2], outs[0][3], outs[1][3], outs[0][0:2])
    return ca.Function("zd_stride", [z, G], [zi, meta, ca.horzcat(*diags)])
