"""A step back on our model (``control.step_back``; docs/push_recovery.md): the catch and the
double support integrated on the plant, the re-step handed back to the walker as an HZD step.

Every period (``StepBackConfig.period_s``) the controller reads the plant's state, evaluates the
plan at that time and asks the contact QP (``control.contact_qp``, on the controller's model) for
torques that give the plan's q'' plus PD terms on its q and q' (in the catch on the swing toe's
path too; in double support on the front chain q1..q6, which with the held rear toe sets the rear
leg), within the friction pyramids, the plate and the motors. The plant's dynamics (its own model:
single support pinned at the stance toe, double support with the rear toe held by the force that
holds it) are integrated by RK4 under those torques, held over the period.

The catch ends when the swing toe reaches the ground. The plan lands it at rest; a toe that
hovers within ``catch_tol_m`` of the ground once the planned catch is due counts as landed (the
hold's drift correction takes the rest). A toe that comes
down slower than ``soft_ms`` is held from there on without an impulse (a rigid contact gives none
without a normal approach speed, and Coulomb's law bounds the tangential impulse by the normal
one); what is left of its speed is taken by the rear toe's force, in its friction cone as every
period checks. A faster one lands in an impact with both toes held (front pinned, rear stopped),
whose impulse must press on the ground at the rear within the friction cone, and at the front
pull by no more than the front toe's load returns in ``pull_tol_s``.

The walk falls ("step_back") where no torques meet the limits, where the rear toe's force leaves
its friction cone or unloads in double support, or where the swing toe does not come down within
0.1 s of the plan's catch; "friction" and "normal_force" where the stance toe's does. At the
plan's release the walker continues with ``restep_law``: the plan's own Bezier outputs, h_c
matched to the measured state.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..control.contact_qp import ContactTerms, contact_torques
from ..control.gait import GaitParams
from ..control.hzd import StepOutputs, theta_of
from ..control.law import HZDLaw, StepLaw
from ..control.reaction import RecoveryConfig
from ..control.step_back import StepBackConfig, StepBackPlan
from ..control.surface import Surface
from ..errors import GaitFailure
from ..model.robot import BipedModel
from ..model.simulate import StepRecord


def _step(plant: BipedModel, q, qd, u, hold, c: StepBackConfig):
    """One RK4 step of the plant under torques u held over the period (single support: hold None)."""
    def f(x):
        return np.concatenate([x[9:], ContactTerms.at(plant, x[:9], x[9:]).accelerations(u, hold, c.hold_gains)[0]])
    dt = c.period_s
    x = np.concatenate([q, qd])
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:9], x[9:]


def _catch_impact(terms: ContactTerms, qd, friction: float, pull_tol_s: float):
    """q' after the swing toe's touchdown with both toes held; a fall where the rear impulse
    pulls or leaves the cone, or the front pulls more than its load returns in ``pull_tol_s``."""
    K = np.block([[terms.M, -terms.J.T], [terms.J, np.zeros((3, 3))]])
    sol = np.linalg.solve(K, np.concatenate([terms.M @ qd, np.zeros(3)]))
    after, rear = sol[:9], sol[9:]
    front = terms.Mf @ (after - qd) - rear
    load = terms.stance_force(np.zeros(9), np.zeros(3))[2]  # the front's static load at the state (N)
    if rear[2] < 0 or np.hypot(*rear[:2]) > friction * rear[2]:
        raise GaitFailure("step_back", f"the catch's impulse {np.round(rear, 3)} N s is outside the friction cone")
    if front[2] < -pull_tol_s * max(load, 0.0):
        raise GaitFailure("step_back", f"the catch pulls the front toe off the ground ({front[2]:.3f} N s)")
    return after


NEAR_STALL = "near stall"  # ``step_back_reason``: the model predicts the step to pass, slowly


def step_back_reason(law: HZDLaw, predict, step: StepLaw, q, qd) -> str | None:
    """Why a walker takes a step back from the pushed state (q, qd), or None: ``[recovery]
    step_back`` is on and the controller's model predicts that the step, on the law the reaction
    picked, falls before its touchdown ("fall"), or, pushed before mid-stance (theta < 0: the hip
    behind the stance toe), passes with its least theta' below ``[recovery]
    step_back_below_rad_s`` (``NEAR_STALL``: a step that nearly stalls on the model may stall on a
    plant the model does not describe exactly; past mid-stance the swing foot is on its way to the
    next touchdown, and a step back there would undo it). A near stall's step back is optional:
    where no plan is found, the walker goes on with the step.

    Args:
        law: the controller; predict: its prediction of the rest of a step (step, q, qd) ->
            ``StepPrediction`` or None (``ModelWalker.finish_step``); step: the step's law;
        q, qd: the state the push left (model coordinates).
    Returns:
        "fall", ``NEAR_STALL`` or None.
    """
    reaction = law.reaction
    if reaction is None or not reaction.config.step_back:
        return None
    rest = predict(step, q, qd)
    if rest is None:
        return "fall"
    before_mid_stance = theta_of(q) < 0.0  # the hip still behind the stance toe
    return NEAR_STALL if before_mid_stance and rest.least_thetadot < reaction.config.step_back_below_rad_s else None


def restep_floors(config: StepBackConfig, recovery: RecoveryConfig, near_stall: bool) -> tuple[StepBackConfig, ...]:
    """The step back's settings to plan with, in the order tried, by the re-step's least theta'
    (``StepBackConfig.min_thetadot``): after a push the model predicts to fall, the step back's
    own (0.2 rad/s), where any re-step that passes is better than the fall; after a near stall
    (``step_back_reason``) first ``[recovery] prefer_thetadot_rad_s`` (0.3 rad/s, the margin the
    library's gaits keep), then the own. A near stall's step back is there to gain margin: a
    re-step planned to pass at the near stall's own threshold gains none (in MuJoCo R1's, after 2 N
    s backward at the step's start, stalled from a release state 0.07 rad off the plan at the rear
    hip; docs/push_recovery.md). The walker takes the first plan whose re-step stands
    (``restep_stands``).

    Args:
        config: the step back's settings; recovery: ``[recovery]``; near_stall: the step back
            answers a near stall.
    Returns:
        One or two ``StepBackConfig``.
    """
    prefer = max(config.min_thetadot, recovery.prefer_thetadot_rad_s)
    if not near_stall or prefer == config.min_thetadot:
        return (config,)
    return dataclasses.replace(config, min_thetadot=prefer), config


def restep_stands(law: HZDLaw, predict, start, plan: StepBackPlan, config: StepBackConfig) -> bool:
    """Whether the plan's re-step (``restep_law``), from the plan's own release state, reaches its
    touchdown on the controller's model. The HZD law on the plan's Bezier outputs is not the
    collocated re-step (whose forces are kept in the cone at its nodes only), and a re-step that
    falls from the plan's own state leaves no margin for the plant's.

    Args:
        law: the controller; predict: its prediction of the rest of a step (step, q, qd) ->
            ``StepPrediction`` or None (``ModelWalker.finish_step``); start: (the step's own law,
            its post-impact q, qd); plan: the step back; config: its settings.
    Returns:
        bool.
    """
    own = start[0]
    q, qd = plan.nodes[1]["q"][:, -1], plan.nodes[1]["qd"][:, -1]
    step = restep_law(law, own.surface, own.gait, plan, q, qd, own.outputs.sign, config)
    return predict(step, q, qd) is not None


def stretched(plan: StepBackPlan, config: StepBackConfig) -> bool:
    """Whether the plan's double support lasts its longest allowed (``config.durations[1]``, to 1
    ms): the optimiser found no shorter way to push the CoM forward within the friction cone.
    Measured: a near stall's plan with the preferred margin so stretched (1.0 s) fell in MuJoCo
    wherever it was run (R2 and R3 pushed back-right by 3 N s at the step's start fell 0.3 s into
    the re-step; R2's and R3's re-steps after 2 N s back fall on the model too), and their plans
    with the step back's own margin stand; R1's, 0.05 s, stands (docs/push_recovery.md).

    Args:
        plan: the step back; config: its settings.
    Returns:
        bool.
    """
    return plan.durations[1] >= config.durations[1][1] - 1e-3


def plan_if_found(step_back_plan, start, q, qd, optional: bool) -> StepBackPlan | None:
    """``step_back_plan(start, q, qd, optional)`` (``ModelWalker.step_back_plan``), or None where
    the step back is ``optional`` (a near stall, ``step_back_reason``) and no plan is found.

    Args:
        step_back_plan: the walker's planner; start, q, qd: its arguments; optional: whether the
            walk may go on without the step back (a near stall: the planner's ``near_stall``).
    Returns:
        StepBackPlan, or None.
    Raises:
        GaitFailure: no plan for a step back that is not optional.
    """
    try:
        return step_back_plan(start, q, qd, optional)
    except GaitFailure:
        if optional:
            return None
        raise


def tracking_torques(controller: BipedModel, here: ContactTerms, plan: StepBackPlan, t: float, q, qd,
                     hold: np.ndarray | None, max_cop: float, max_torque: float, config: StepBackConfig,
                     at_s: float, toe_drop_m: float = 0.0):
    """The step back's torques at time t of its plan (module docstring): the contact QP's, for the
    plan's q'' plus PD terms on its q and q' (every joint in the catch, with the swing toe's path
    above all; the front chain q1..q6 in double support, the rear leg's three joints weighted by
    ``rear_leg_weight``).

    Args:
        controller: the controller's model; here: its terms at the measured state (q, qd);
        plan: the step back; t: the time from the push (s); q, qd: the measured state;
        hold: the rear toe's point in double support (model frame, m), None in the catch;
        max_cop: the plate's lateral CoP (m); max_torque: the motors' limit (N m);
        config: the gains; at_s: the walk's time, for the error;
        toe_drop_m: how far below the plan's the swing toe is aimed in the catch (m; it comes down
            at ``soft_ms`` while it is not 0: MuJoCo's plate pressed onto the ground once the catch
            is due).
    Returns:
        (u (7), N m; the plan's q at t).
    Raises:
        GaitFailure: kind "step_back": no torques meet the limits.
    """
    c = config
    _, qr, vr, ar, _, _ = plan.reference(t)
    w = np.ones(9) if hold is None else np.array([1.0] * 6 + [c.rear_leg_weight] * 3)
    tasks = [(np.diag(w), w * (ar + c.kp * (qr - q) + c.kd * (vr - qd)), 1.0)]
    if hold is None:  # the catch: the swing toe on the plan's path to the catch point, above all
        ref = ContactTerms.at(controller, qr, vr)
        drop_p = np.array([0.0, 0.0, toe_drop_m])  # aimed below the plan's toe, coming down at soft_ms
        drop_v = np.array([0.0, 0.0, c.soft_ms if toe_drop_m > 0 else 0.0])
        toe = ref.J @ ar + ref.Jdqd + c.kp * (ref.p - drop_p - here.p) + c.kd * (ref.v - drop_v - here.v)
        tasks.append((here.J, toe - here.Jdqd, c.toe_weight))
    out = contact_torques(here, tasks, hold, c.mu, max_cop, max_torque, hold_gains=c.hold_gains)
    if out is None:
        raise GaitFailure("step_back", f"no torques within the limits at t = {at_s:.3f} s", at=at_s)
    return out[0], qr


def run_catch(plant: BipedModel, controller: BipedModel, plan: StepBackPlan, q, qd, t0: float, friction: float,
              max_cop: float, max_torque: float, config: StepBackConfig):
    """The plan's catch and double support from the pushed state (q, qd) at time t0.

    Args:
        plant: the robot simulated; controller: the controller's model (the QP's).
        plan: the step back; q, qd: the state the push left; t0: its time (s).
        friction: mu_s of the ground (the plant's cones); max_cop: the plate's lateral CoP (m);
        max_torque: the motors' limit (N m); config: the step back's settings (the QP's
        friction coefficient ``mu``, the period, gains and catch rules).
    Returns:
        (q, qd at the release, the release time (s), StepRecord of the samples; its y the
        tracking error q_a - q_a,plan).
    Raises:
        GaitFailure: a fall (module docstring), kind "step_back", "friction" or "normal_force".
    """
    c = config
    q, qd = np.asarray(q, float).copy(), np.asarray(qd, float).copy()
    t, hold, k = 0.0, None, 0
    rows: list = []
    terms = ContactTerms.at(plant, q, qd)  # the plant's, at the state the period starts from
    while t < plan.release_s - 1e-12:
        here = terms if controller is plant else ContactTerms.at(controller, q, qd)
        u, qr = tracking_torques(controller, here, plan, t, q, qd, hold, max_cop, max_torque, c, t0 + t)
        qdd, lam = terms.accelerations(u, hold, c.hold_gains)
        F = terms.stance_force(qdd, lam)
        if F[2] <= 0:
            raise GaitFailure("normal_force", f"stance normal force reached 0 in the step back's catch at t = "
                              f"{t0 + t:.4f} s", at=t0 + t)
        if np.hypot(*F[:2]) > friction * F[2]:
            raise GaitFailure("friction", f"friction ratio exceeded {friction} in the step back's catch at t = "
                              f"{t0 + t:.4f} s", at=t0 + t)
        if hold is not None and (lam[2] <= 0 or np.hypot(*lam[:2]) > friction * lam[2]):
            raise GaitFailure("step_back", f"the rear toe slips or unloads at t = {t0 + t:.4f} s", at=t0 + t)
        if k % c.sample_every == 0:
            rows.append((t0 + t, q.copy(), qd.copy(), u.copy(), F.copy(), q[2:] - qr[2:]))
        q, qd = _step(plant, q, qd, u, hold, c)
        t, k = t + c.period_s, k + 1
        terms = ContactTerms.at(plant, q, qd)
        if hold is None:
            landed = terms.p[2] <= 0.0 or (t >= plan.durations[0] and terms.p[2] <= c.catch_tol_m)
            if landed and t > 0.5 * plan.durations[0]:
                if -terms.v[2] > c.soft_ms:
                    qd = _catch_impact(terms, qd, friction, c.pull_tol_s)
                    terms = ContactTerms.at(plant, q, qd)
                hold = np.array([terms.p[0], terms.p[1], 0.0])
            elif t > plan.durations[0] + 0.1:
                raise GaitFailure("step_back", f"the swing toe did not come down by t = {t0 + t:.3f} s", at=t0 + t)
    ts, Q, V, U, F, Y = (np.array(col) for col in zip(*rows))
    return q, qd, t0 + t, StepRecord(ts, Q, V, U, F, t0 + t, q.copy(), qd.copy(), False, None, Y)


def restep_law(law: HZDLaw, surface: Surface, gait: GaitParams, plan: StepBackPlan, q, qd, sign: float,
               config: StepBackConfig) -> StepLaw:
    """The re-step's law from the measured release state: the plan's Bezier outputs on
    [theta_start, theta_end] (no turning term: the plan's coefficients are the whole path), h_c
    matched to (q, qd) and vanishing at ``config.restep_corr_frac`` of the re-step.

    Args:
        law: the controller; surface: the step's switching surface (its touchdown rule);
        gait: the primitive; plan: the step back; q, qd: the state at the release;
        sign: the step's sign (+1 left, -1 right); config: the step back's settings.
    Returns:
        StepLaw.
    """
    path = dataclasses.replace(gait, alpha=plan.alpha, beta=0.0, corr_frac=config.restep_corr_frac,
                               name=f"{gait.name} step back")
    return StepLaw(law, surface, StepOutputs.on_path(path, plan.theta_start, plan.theta_end, q, qd, sign), gait)
