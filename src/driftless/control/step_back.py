"""The step back (issue 28, item 4; docs/push_recovery.md): a transition planned by trajectory
optimisation from the state a push leaves, for pushes the step's own zero dynamics cannot carry
over the stance toe.

A point-foot robot pushed back beyond the bound (``walk.bound``) can only be saved by a foot put
behind it. The plan has three phases, in the pushed step's model coordinates (stance toe pinned):

1. **the catch** (single support): the swing toe comes back down to a point the optimiser
   chooses and arrives there at rest, so the touchdown carries no impulse;
2. **double support**: both toes held, the robot is over-actuated (7 torques for 6 degrees of
   freedom) and pushes its CoM forward against the ground, the rear toe's force a decision
   variable;
3. **the re-step**: the rear foot lifts and swings forward on virtual constraints of its own,
   degree-M Bezier polynomials in theta (an HZD step, ``hzd.StepOutputs``), and lands on the
   step's unpushed pre-impact state, so the library walks on from its own orbit.

Hermite-Simpson collocation in time, solved by IPOPT (CasADi). The catch and double support
collocate all nine coordinates under the pinned dynamics (1), M q'' + h = B u + J_rear^T lambda
(``symbolic.rnea``: the toes' forces from Newton-Euler); the re-step collocates its zero
dynamics in (q1, s), q_a = b(s) and theta = theta_start + s (theta_end - theta_start), with
u = tau[2:] and tau[:2] = 0 (q1, q2 unactuated), joined to double support's end at s = 0 and
ending on the target at s = 1. At every node and midpoint: each toe's force within a friction
cone of ``mu`` (below the walker's mu_s, a margin for tracking) and above ``min_force_n``; the
stance ankle-roll torque within the plate, |u3| <= ``cop_fraction`` max_cop F_z; every torque
within the motors' limit; the swing toe above the ground in single support (``clearance_m``
above it inside the catch and the re-step, ``mid_clearance_m`` in the re-step's middle). At every
node the knees bend the way a knee bends, at least ``knee_margin_rad`` from straight (the stance
knee q4 > 0, the swing knee q9 < 0; without it the optimiser bends the rear knee backwards), and
theta' >= ``min_thetadot`` through the re-step (its phase variable must advance). The cost is the
integral of 1e-2 |u|^2 + ``accel_weight`` |q''|^2 + ``speed_weight`` |q'|^2 (smooth, slow
motions a tracking controller can follow).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import GaitFailure
from ..model.chain import THETA_GRAD, build_chain
from ..model.params import RobotParams
from ..model.robot import B_MATRIX
from .bezier import bernstein, bezier
from .symbolic import rnea

PHASES = ("catch", "double support", "re-step")


@dataclass(frozen=True)
class StepBackConfig:
    """The step back's optimisation (module docstring): the planned friction coefficient, the
    fraction of the foot's lateral CoP it may use, the least normal force at a toe (N), the
    swing toe's clearances (m), how far from straight the knees stay on the side they bend to
    (rad), the re-step's least theta' (rad/s) and Bezier degree, the nodes
    and the (least, most) duration (s) of each phase, the cost weights and IPOPT's iteration
    limit; and its execution (``walk.step_back``): the controller's period (s), its PD gains on
    q and on the swing toe (1/s^2, 1/s), the weight of the rear leg's joints in double support
    (the front chain q1..q6 sets them) and of the swing toe's path in the catch (against 1 for
    the joints), the height (m) within which a toe at the planned catch counts as landed, the held toe's drift correction (1/s^2, 1/s), the downward speed below
    which the catch lands without impact (m/s), the front toe's pull allowed at an impact (its load over
    that long, s), the samples recorded (every so many periods) and where the re-step's h_c
    vanishes (fraction of the re-step)."""

    mu: float = 0.6
    cop_fraction: float = 0.9
    min_force_n: float = 10.0
    clearance_m: float = 0.005
    mid_clearance_m: float = 0.02
    knee_margin_rad: float = 0.02
    min_thetadot: float = 0.2
    degree: int = 5
    nodes: tuple[int, int, int] = (12, 6, 25)
    durations: tuple[tuple[float, float], ...] = ((0.08, 0.6), (0.05, 1.0), (0.3, 2.5))
    accel_weight: float = 1e-3
    speed_weight: float = 1e-2
    max_iter: int = 3000
    period_s: float = 5e-4
    kp: float = 400.0
    kd: float = 40.0
    rear_leg_weight: float = 0.01
    toe_weight: float = 100.0
    catch_tol_m: float = 0.001
    hold_gains: tuple[float, float] = (200.0, 20.0)
    soft_ms: float = 0.05
    pull_tol_s: float = 1e-3
    sample_every: int = 20
    restep_corr_frac: float = 0.3


@dataclass(frozen=True)
class StepBackPlan:
    """A planned step back: the durations of its three phases (s); at the nodes of the catch and
    of double support, q, q', q'', u and the rear toe's force lambda (model frame, N; zero in
    single support), with the collocation midpoints' q'', u, lambda; the catch point (model frame,
    m); the re-step's Bezier coefficients (7 x (M+1)) on theta in [theta_start, theta_end]."""

    durations: tuple[float, float, float]
    nodes: tuple[dict, dict] = field(repr=False)
    catch_point: np.ndarray = field(repr=False)
    alpha: np.ndarray = field(repr=False)
    theta_start: float
    theta_end: float

    @property
    def release_s(self) -> float:
        """The time the rear foot leaves the ground again (the end of double support, s)."""
        return self.durations[0] + self.durations[1]

    def reference(self, t: float) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The catch and double support at time t from the push (s): (phase index, q, q', q'',
        u, lambda), by the collocation's own interpolants (q'' quadratic through the node, the
        midpoint and the next node; q' and q its integrals; u and lambda quadratic).

        Args:
            t: time (s), clipped to [0, ``release_s``].
        Returns:
            (phase, q (9), q' (9), q'' (9), u (7), lambda (3)).
        """
        t = min(max(t, 0.0), self.release_s)
        i = 0 if t <= self.durations[0] else 1
        T, P = self.durations[i], self.nodes[i]
        n = P["q"].shape[1] - 1
        h = T / n
        s = min((t - (0.0 if i == 0 else self.durations[0])) / T * n, float(n))
        k = min(int(s), n - 1)
        f = s - k
        w0, wc, w1 = 1 - 3 * f + 2 * f * f, 4 * f - 4 * f * f, 2 * f * f - f
        a0, ac, a1 = P["qdd"][:, k], P["qdd_mid"][:, k], P["qdd"][:, k + 1]
        acc = w0 * a0 + wc * ac + w1 * a1
        vel = P["qd"][:, k] + h * (a0 * (f - 1.5 * f * f + 2 * f ** 3 / 3) + ac * (2 * f * f - 4 * f ** 3 / 3)
                                    + a1 * (2 * f ** 3 / 3 - 0.5 * f * f))
        pos = P["q"][:, k] + h * P["qd"][:, k] * f + h * h * (a0 * (f * f / 2 - f ** 3 / 2 + f ** 4 / 6)
                                                             + ac * (2 * f ** 3 / 3 - f ** 4 / 3)
                                                             + a1 * (f ** 4 / 6 - f ** 3 / 6))
        u = w0 * P["u"][:, k] + wc * P["u_mid"][:, k] + w1 * P["u"][:, k + 1]
        lam = w0 * P["lam"][:, k] + wc * P["lam_mid"][:, k] + w1 * P["lam"][:, k + 1]
        return i, pos, vel, acc, u, lam


@lru_cache(maxsize=8)
def _dynamics(params: RobotParams) -> ca.Function:
    """(q, q', q'') -> (tau (9), ground force on the stance toe (3), swing toe (3), its
    velocity (3), its Jacobian (3 x 9)) of the pinned chain, symbolic (``symbolic.rnea``)."""
    q, qd, qdd = ca.SX.sym("q", 9), ca.SX.sym("qd", 9), ca.SX.sym("qdd", 9)
    tau, force, toe = rnea(build_chain(params), q, qd, qdd)
    J = ca.jacobian(toe, q)
    return ca.Function("pinned", [q, qd, qdd], [tau, force, toe, J @ qd, J])


def _clearance(c: StepBackConfig, phase: int, k: int, n: int) -> float | None:
    """The least height of the swing toe at node k of n of a phase (m), None: not bounded (double
    support, and the re-step's ends, where the toe is on the ground)."""
    if phase == 1 or (phase == 2 and k in (0, n)):
        return None
    inner = 0 < k < n - 2 if phase == 0 else 1 < k < n - 2
    z = c.clearance_m if inner else 0.0
    return max(z, c.mid_clearance_m) if phase == 2 and 0.3 * n <= k <= 0.7 * n else z


def plan_step_back(params: RobotParams, q0, qd0, q_end, qd_end, guess_t, guess_q, guess_qd, max_cop: float,
                   max_torque: float, config: StepBackConfig = StepBackConfig()) -> StepBackPlan:
    """Plan a step back (module docstring) from the pushed state (q0, qd0) to the step's unpushed
    pre-impact state (q_end, qd_end), on the controller's robot. The problem is built once per
    robot, foot, motors and settings (``_problem``; its states and the re-step's least theta' are
    parameters, so a second plan, or the same with another ``min_thetadot``, costs IPOPT's
    iterations only).

    Args:
        params: the controller's robot.
        q0, qd0: the state the push left (the step's model coordinates).
        q_end, qd_end: the pre-impact state the re-step must reach (its yaw q1 is left free).
        guess_t, guess_q, guess_qd: samples (n,), (n, 9), (n, 9) of the unpushed step, the
            re-step's initial guess.
        max_cop: the foot's lateral centre of pressure (m); max_torque: the motors' limit (N m).
        config: the optimisation's settings.
    Returns:
        StepBackPlan.
    Raises:
        GaitFailure: IPOPT finds no plan (kind "step_back").
    """
    pb = _problem(params, float(max_cop), float(max_torque), replace(config, min_thetadot=0.0))
    opti = pb.opti
    q0, qd0, q_end, qd_end = (np.asarray(v, float) for v in (q0, qd0, q_end, qd_end))
    theta_end = float(THETA_GRAD @ q_end)
    with pb.lock:
        for par, value in zip(pb.parameters, (q0, qd0, q_end, qd_end, config.min_thetadot)):
            opti.set_value(par, value)
        _initial_guess(opti, pb.cols, pb.Ts, pb.catch, pb.restep, config, q0, qd0, np.asarray(guess_t, float),
                       np.asarray(guess_q, float), np.asarray(guess_qd, float), theta_end, _dynamics(params))
        try:
            sol = opti.solve()
        except RuntimeError as e:
            raise GaitFailure("step_back", f"no step back found: IPOPT stopped ({opti.stats()['return_status']})") from e
        value = lambda X: np.array(sol.value(X), float).reshape(X.shape)  # noqa: E731
        nodes = tuple({k: value(v) if isinstance(v, ca.MX) else np.zeros(v.shape) for k, v in P.items()}
                      for P in pb.cols)
        durations = tuple(float(sol.value(T)) for T in pb.Ts)
        return StepBackPlan(durations, nodes, value(pb.catch).ravel(), value(pb.restep[0]),
                            float(sol.value(pb.th_start)), theta_end)


@dataclass(frozen=True)
class _Problem:
    """A step back's optimisation, built (``_problem``): the Opti, its parameters (q0, qd0,
    q_end, qd_end, the re-step's least theta'), the catch's and double support's variables
    (``cols``), the durations, the catch point, the re-step's (alpha, Z, Z', Z'', Z''_mid), theta
    at the release, and a lock (one solve at a time: the Opti keeps its values)."""

    opti: ca.Opti
    parameters: tuple
    cols: list
    Ts: list
    catch: ca.MX
    restep: tuple
    th_start: ca.MX
    lock: threading.Lock = field(default_factory=threading.Lock)


@lru_cache(maxsize=1)  # one kept: a built problem holds about 1 GB (its expanded graph)
def _problem(params: RobotParams, max_cop: float, max_torque: float, c: StepBackConfig) -> _Problem:
    """The step back's collocation (module docstring) for a robot, foot (max_cop, m), motors
    (max_torque, N m) and settings ``c`` (its ``min_thetadot`` unused: a parameter), with the
    solver set up; building it (CasADi's expansion and derivatives) is most of a first plan's
    time (about 30 of 45 s for R1's on the 2-core EPYC). Not expanded, the build takes about 8 s
    but each plan 30 s (IPOPT's evaluations on the MX graph), and the expanded solver saved to
    disk is 2.7 GB, as slow to load as to build: neither is used."""
    f = _dynamics(params)
    B, g, M = ca.DM(B_MATRIX), ca.DM(THETA_GRAD), c.degree
    opti = ca.Opti()
    q0, qd0, q_end, qd_end = (opti.parameter(9) for _ in range(4))
    min_thetadot = opti.parameter()
    Ts = [opti.variable() for _ in PHASES]
    cop = c.cop_fraction * max_cop
    theta_end = ca.dot(g, q_end)

    def limits(tau_u, force, lam, toe, double, clearance):
        """The contacts' and motors' limits at one point (module docstring)."""
        front = force - lam
        opti.subject_to(front[2] >= c.min_force_n)
        opti.subject_to(front[0] ** 2 + front[1] ** 2 <= (c.mu * front[2]) ** 2)
        opti.subject_to(opti.bounded(-cop * front[2], tau_u[0], cop * front[2]))
        opti.subject_to(opti.bounded(-max_torque, tau_u, max_torque))
        if double:
            opti.subject_to(lam[2] >= c.min_force_n)
            opti.subject_to(lam[0] ** 2 + lam[1] ** 2 <= (c.mu * lam[2]) ** 2)
        elif clearance is not None:
            opti.subject_to(toe[2] >= clearance)

    def knees(q):
        """The knees bend one way: stance q4 >= margin, swing q9 <= -margin."""
        opti.subject_to(q[3] >= c.knee_margin_rad)
        opti.subject_to(q[8] <= -c.knee_margin_rad)

    # the catch and double support: all nine coordinates in time, u (and lambda) free
    cols, cost = [], 0
    catch = opti.variable(3)
    for i, n in enumerate(c.nodes[:2]):
        double = i == 1
        P = dict(q=opti.variable(9, n + 1), qd=opti.variable(9, n + 1), qdd=opti.variable(9, n + 1),
                 u=opti.variable(7, n + 1), lam=opti.variable(3, n + 1) if double else ca.DM.zeros(3, n + 1),
                 qdd_mid=opti.variable(9, n), u_mid=opti.variable(7, n),
                 lam_mid=opti.variable(3, n) if double else ca.DM.zeros(3, n))
        cols.append(P)
        opti.subject_to(opti.bounded(c.durations[i][0], Ts[i], c.durations[i][1]))
        h = Ts[i] / n
        for k in range(n + 1):
            tau, force, toe, toe_v, J = f(P["q"][:, k], P["qd"][:, k], P["qdd"][:, k])
            knees(P["q"][:, k])
            opti.subject_to(tau == B @ P["u"][:, k] + J.T @ P["lam"][:, k])
            limits(P["u"][:, k], force, P["lam"][:, k], toe, double, _clearance(c, i, k, n))
            if double:
                opti.subject_to(toe == catch)
            elif k >= n - 1:  # the catch comes down nearly vertically
                opti.subject_to(toe_v[0] ** 2 + toe_v[1] ** 2 <= 0.05 ** 2)
                opti.subject_to(opti.bounded(-0.1, toe_v[2], 0.0))
            if k == n:
                opti.subject_to(toe_v == 0)  # the catch lands at rest; the re-step starts from rest
            w = 0.5 if k in (0, n) else 1.0
            cost += h * w * (1e-2 * ca.sumsqr(P["u"][:, k]) + c.accel_weight * ca.sumsqr(P["qdd"][:, k])
                             + c.speed_weight * ca.sumsqr(P["qd"][:, k])) / 2
            if k == n:
                continue
            q_mid = (P["q"][:, k] + P["q"][:, k + 1]) / 2 + h / 8 * (P["qd"][:, k] - P["qd"][:, k + 1])
            qd_mid = (P["qd"][:, k] + P["qd"][:, k + 1]) / 2 + h / 8 * (P["qdd"][:, k] - P["qdd"][:, k + 1])
            tau, force, toe, _, J = f(q_mid, qd_mid, P["qdd_mid"][:, k])
            opti.subject_to(tau == B @ P["u_mid"][:, k] + J.T @ P["lam_mid"][:, k])
            limits(P["u_mid"][:, k], force, P["lam_mid"][:, k], toe, double,
                   c.clearance_m if k < n - 2 else 0.0)
            cost += h * (1e-2 * ca.sumsqr(P["u_mid"][:, k]) + c.accel_weight * ca.sumsqr(P["qdd_mid"][:, k]))
            opti.subject_to(P["q"][:, k + 1] - P["q"][:, k] == h / 6 * (P["qd"][:, k] + 4 * qd_mid + P["qd"][:, k + 1]))
            opti.subject_to(P["qd"][:, k + 1] - P["qd"][:, k]
                            == h / 6 * (P["qdd"][:, k] + 4 * P["qdd_mid"][:, k] + P["qdd"][:, k + 1]))
    opti.subject_to(cols[0]["q"][:, -1] == cols[1]["q"][:, 0])
    opti.subject_to(cols[0]["qd"][:, -1] == cols[1]["qd"][:, 0])
    opti.subject_to(catch[2] == 0)
    opti.subject_to(cols[0]["q"][:, 0] == q0)
    opti.subject_to(cols[0]["qd"][:, 0] == qd0)

    # the re-step: an HZD step, q_a = b(s), theta = theta_start + s (theta_end - theta_start); its
    # zero dynamics in (q1, s) in time, u = tau[2:] and tau[:2] = 0 (q1, q2 unactuated)
    n3 = c.nodes[2]
    alpha = opti.variable(7, M + 1)
    Z, Zd, Zdd = (opti.variable(2, n3 + 1) for _ in range(3))
    Zdd_mid = opti.variable(2, n3)
    q_ds, qd_ds = cols[1]["q"][:, -1], cols[1]["qd"][:, -1]
    th_start = ca.dot(g, q_ds)
    span = theta_end - th_start

    def manifold(z, zd, zdd):
        s, sd, sdd = z[1], zd[1], zdd[1]
        b, b1, b2 = (bezier(alpha, s, d) for d in range(3))
        qa, qad, qadd = b, b1 * sd, b2 * sd ** 2 + b1 * sdd
        q = ca.vertcat(z[0], -(th_start + s * span) - qa[1] / 2, qa)
        qd = ca.vertcat(zd[0], -span * sd - qad[1] / 2, qad)
        qdd = ca.vertcat(zdd[0], -span * sdd - qadd[1] / 2, qadd)
        return q, qd, qdd

    opti.subject_to(opti.bounded(c.durations[2][0], Ts[2], c.durations[2][1]))
    h = Ts[2] / n3
    for k in range(n3 + 1):
        q, qd, qdd = manifold(Z[:, k], Zd[:, k], Zdd[:, k])
        knees(q)
        tau, force, toe, _, _ = f(q, qd, qdd)
        opti.subject_to(tau[:2] == 0)
        limits(tau[2:], force, ca.DM.zeros(3), toe, False, _clearance(c, 2, k, n3))
        opti.subject_to(span * Zd[1, k] >= min_thetadot)
        w = 0.5 if k in (0, n3) else 1.0
        cost += h * w * (1e-2 * ca.sumsqr(tau[2:]) + c.accel_weight * ca.sumsqr(qdd)
                         + c.speed_weight * ca.sumsqr(qd)) / 2
        if k == n3:
            continue
        z_mid = (Z[:, k] + Z[:, k + 1]) / 2 + h / 8 * (Zd[:, k] - Zd[:, k + 1])
        zd_mid = (Zd[:, k] + Zd[:, k + 1]) / 2 + h / 8 * (Zdd[:, k] - Zdd[:, k + 1])
        q, qd, qdd = manifold(z_mid, zd_mid, Zdd_mid[:, k])
        tau, force, toe, _, _ = f(q, qd, qdd)
        opti.subject_to(tau[:2] == 0)
        limits(tau[2:], force, ca.DM.zeros(3), toe, False, 0.0)
        cost += h * (1e-2 * ca.sumsqr(tau[2:]) + c.accel_weight * ca.sumsqr(qdd))
        opti.subject_to(Z[:, k + 1] - Z[:, k] == h / 6 * (Zd[:, k] + 4 * zd_mid + Zd[:, k + 1]))
        opti.subject_to(Zd[:, k + 1] - Zd[:, k] == h / 6 * (Zdd[:, k] + 4 * Zdd_mid[:, k] + Zdd[:, k + 1]))
    # joined to double support's end (on the path at s = 0) and ending on the target (s = 1)
    opti.subject_to(Z[:, 0] == ca.vertcat(q_ds[0], 0))
    opti.subject_to(alpha[:, 0] == q_ds[2:])
    opti.subject_to(Zd[0, 0] == qd_ds[0])
    opti.subject_to(span * Zd[1, 0] == ca.dot(g, qd_ds))
    opti.subject_to((alpha[:, 1] - alpha[:, 0]) * M * Zd[1, 0] == qd_ds[2:])
    opti.subject_to(Z[1, -1] == 1)
    opti.subject_to(alpha[:, M] == q_end[2:])
    opti.subject_to(Zd[0, -1] == qd_end[0])
    opti.subject_to(span * Zd[1, -1] == ca.dot(g, qd_end))
    opti.subject_to((alpha[:, M] - alpha[:, M - 1]) * M * Zd[1, -1] == qd_end[2:])
    opti.minimize(cost)
    opti.solver("ipopt", {"print_time": False, "expand": True},
                {"max_iter": c.max_iter, "print_level": 0, "sb": "yes", "tol": 1e-6, "acceptable_tol": 1e-4,
                 "mu_strategy": "adaptive"})
    return _Problem(opti, (q0, qd0, q_end, qd_end, min_thetadot), cols, Ts, catch, (alpha, Z, Zd, Zdd, Zdd_mid),
                    th_start)


def _initial_guess(opti, cols, Ts, catch, restep, c, q0, qd0, guess_t, guess_q, guess_qd, theta_end, f):
    """The catch decelerates the pushed state to rest in 0.2 s, double support holds it 0.3 s,
    the re-step is the unpushed step resampled (its Bezier fitted to it); q'' by differences, u
    from inverse dynamics."""
    alpha, Z, Zd, Zdd, Zdd_mid = restep
    n1, n2, n3 = c.nodes
    T1, T2, T3 = 0.2, 0.3, float(guess_t[-1] - guess_t[0])
    t = np.linspace(0.0, T1, n1 + 1)
    Q1 = q0[:, None] + qd0[:, None] * (t * (1 - t / (2 * T1)))[None]
    V1 = qd0[:, None] * (1 - t / T1)[None]
    Q2, V2 = np.tile(Q1[:, -1:], (1, n2 + 1)), np.zeros((9, n2 + 1))
    for P, T, Q, V, n in zip(cols, (T1, T2), (Q1, Q2), (V1, V2), (n1, n2)):
        A = np.gradient(V, T / n, axis=1)
        U = np.array([np.array(f(Q[:, k], V[:, k], A[:, k])[0]).ravel()[2:] for k in range(n + 1)]).T
        opti.set_initial(P["q"], Q)
        opti.set_initial(P["qd"], V)
        opti.set_initial(P["qdd"], A)
        opti.set_initial(P["u"], U)
        opti.set_initial(P["qdd_mid"], (A[:, :-1] + A[:, 1:]) / 2)
        opti.set_initial(P["u_mid"], (U[:, :-1] + U[:, 1:]) / 2)
        if isinstance(P["lam"], ca.MX):
            opti.set_initial(P["lam"], np.tile([[0.0], [0.0], [100.0]], (1, n + 1)))
            opti.set_initial(P["lam_mid"], np.tile([[0.0], [0.0], [100.0]], (1, n)))
    for T, v in zip(Ts, (T1, T2, T3)):
        opti.set_initial(T, v)
    opti.set_initial(catch, np.array(f(Q2[:, 0], V2[:, 0], np.zeros(9))[2]).ravel())
    tt = np.linspace(guess_t[0], guess_t[-1], n3 + 1)
    Q3 = np.array([np.interp(tt, guess_t, guess_q[:, j]) for j in range(9)])
    V3 = np.array([np.interp(tt, guess_t, guess_qd[:, j]) for j in range(9)])
    th, thd = THETA_GRAD @ Q3, THETA_GRAD @ V3
    s = np.clip((th - th[0]) / (theta_end - th[0]), 0.0, 1.0)
    sd = thd / (theta_end - th[0])
    opti.set_initial(alpha, np.linalg.lstsq(np.array(bernstein(c.degree, s)).T, Q3[2:].T, rcond=None)[0].T)
    opti.set_initial(Z, np.vstack([Q3[0], s]))
    opti.set_initial(Zd, np.vstack([V3[0], sd]))
    A3 = np.gradient(np.vstack([V3[0], sd]), T3 / n3, axis=1)
    opti.set_initial(Zdd, A3)
    opti.set_initial(Zdd_mid, (A3[:, :-1] + A3[:, 1:]) / 2)
