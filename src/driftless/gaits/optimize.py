"""Gait optimisation: one base gait (h_d, theta-) and the turning amplitudes beta_p, together.

Decision variables: the Bezier coefficients alpha[:, 1:] of h_d and one beta per turning rate
(R3 = mirror of R2 uses -beta). alpha[:, 0] is the relabeled pre-impact posture (so h_c only
corrects velocities) and theta- is where the swing toe of that posture touches the ground, both
derived, not free. Every evaluation finds each primitive's fixed point by Newton (warm-started).

Cost: actuator effort (sum of squared peak torques) + a weight on the lateral CoP offset |u3|/F_z
+ a penalty on the distance to the target heading change per stride. Constraints on every
primitive's orbit: spectral radius of d rho/dz <= 0.8, normal force margin, friction ratio
(stance and impact) below the limit, swing-toe clearance, no knee hyperextension, toes apart, step
length near the target, feasibility on a box around z* (room for B_R), and theta' above a margin (a slow gait that barely makes it over
mid-stance has almost no domain for the certificate and the mesh). SLSQP in a box around the current point, re-centred periodically (what the
feasibility prototype found to work; SLSQP over the whole space jumps into falling regions).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import pickle
import re
from dataclasses import dataclass
from importlib import resources

import numpy as np
from scipy.optimize import minimize
from tqdm import tqdm

from ..artifacts import content_hash
from ..control.gait import GaitParams, configuration
from ..control.stride_map import StrideMap
from ..control.surface import build_surface
from ..errors import ConfigError, DriftlessError, GaitFailure
from ..model.impact import impact
from ..model.params import RobotParams
from ..model.mjcf import PLATE_HALF_M, TORQUE_LIMIT_NM
from ..model.robot import BipedModel
from ..schema import SEED_MAX, Section, bounded, dataclass_dict
from ..sweep import Engine, memo
from .library import GaitLibrary, build_library, load_library
from .terms import Orbit, constraint_names, evaluate_terms


@dataclass(frozen=True)
class GaitOptConfig(Section):
    """Settings of the gait optimisation (targets, constraint limits, continuation, trust region).

    names, turn_deg: the primitives and their target heading change per stride (deg).
    step_length_m, step_length_tol_m: target step length and its tolerance (m).
    max_spectral_radius: bound on the stride map's eigenvalues at z*.
    min_normal_force_frac: least stance normal force, as a fraction of m g.
    max_friction: friction-ratio limit for the design (below the simulation's mu_s = 0.7).
    min_knee_rad, min_toe_distance_m, max_cop_m: knee bend (rad), toe separation (m), lateral CoP
        offset |u3|/F_z (m).
    max_torque_nm: the largest |u_i| along the orbit (N m): at most the motors the MJCF writes
        (150 N m), for every robot (the motors do not grow with it); the constraint is the
        fraction of the motors left, 1 - peak / max_torque_nm.
    min_thetadot: least theta' along the whole step (rad/s), a margin against falling back.
    turn_aux: also optimise the ratio hs_aux of h_s on a second output (``GaitParams``), a freedom
        that brings the fixed points of the turning primitives together.
    max_fixed_point_spread: the largest distance between two primitives' fixed points (rad/s):
        Theorem 1 needs M-bar (whose sets M_p reach at least that far) inside the certified domain.
    domain_margin, rounds: the continuation: the stride must stay feasible at z* + (+-d, +-d) for
        d = domain_margin[i] (rad/s), with rounds[i] trust-region rounds at stage i.
    cop_weight, turn_weight: cost weights; torque_scale_nm, cop_scale_m, turn_scale_deg: the
        cost terms' scales (peak torques, lateral CoP offset, turn error); clearance_scale,
        spread_scale: the scales of the toe-clearance (1/m) and fixed-point-spread (s/rad)
        constraints; margin_min_thetadot (rad/s), margin_min_normal_force_frac and
        margin_friction_slack: what the corners of the domain margin must keep (``gaits.terms``).
    box, recentre_every: trust-region half-width and the
        SLSQP iterations between re-centrings; extra_rounds: rounds added, once, to a stage that
        ends infeasible, before giving up.
    steps_per_step: RK4 steps in theta per step of the reduced map.
    seed, init_jitter: seed and std of a perturbation of the start point.
    scale_to_robot: the lengths (step length and tolerance, CoP offset: leg length; toe distance:
        hip width) and rates (theta', domain margin, fixed-point spread: sqrt(g / leg length), the
        Froude scaling) above are the built-in robot's and are scaled to the robot optimised for
        (``for_robot``), so the defaults give today's targets for today's robot.
    robot_step: for another robot, the optimisation continues from the shipped library in stages
        of at most this relative change of any robot parameter, each warm-started from the last.
    robot_step_halvings: a stage that finds no feasible library is retried from the last feasible
        robot at half the step (kept for the stages after it), at most this many times in all.
    theorem1_refinements, refine_spread_factor: when M-bar of the optimum is not inside the
        certified domain (Theorem 1 fails), the optimisation continues from the optimum with
        max_fixed_point_spread multiplied by refine_spread_factor, up to theorem1_refinements
        times (``refine_library``; the pipeline checks the certificate).
    """

    names: tuple[str, ...] = ("R1", "R2", "R3")
    turn_deg: tuple[float, ...] = bounded((0.0, 45.0, -45.0), -180.0, 180.0)
    step_length_m: float = bounded(0.34, 0.0, 2.0, lo_open=True)
    step_length_tol_m: float = bounded(0.05, 0.0, 1.0, lo_open=True)
    max_spectral_radius: float = bounded(0.8, 0.0, 1.0, lo_open=True, hi_open=True)
    min_normal_force_frac: float = bounded(0.15, 0.0, 1.0, hi_open=True)
    max_friction: float = bounded(0.6, 0.0, 2.0, lo_open=True)
    min_knee_rad: float = bounded(0.02, 0.0, 1.0)
    min_toe_distance_m: float = bounded(0.08, 0.0, 1.0)
    max_cop_m: float = bounded(PLATE_HALF_M, 0.0, 1.0, lo_open=True)
    max_torque_nm: float = bounded(TORQUE_LIMIT_NM, 0.0, TORQUE_LIMIT_NM, lo_open=True)
    min_thetadot: float = bounded(0.3, 0.0, 10.0)
    turn_aux: bool = True  # optimise the second turning coefficient hs_aux (on output hs_aux_index)
    max_fixed_point_spread: float = bounded(0.015, 0.0, 1.0, lo_open=True)  # rad/s, all pairs of z*_p
    domain_margin: tuple[float, ...] = bounded((0.06,), 0.0, 0.5)
    cop_weight: float = bounded(1.0, 0.0, 1e6)
    turn_weight: float = bounded(10.0, 0.0, 1e6)
    torque_scale_nm: float = bounded(20.0, 0.0, 1e4, lo_open=True)
    cop_scale_m: float = bounded(0.05, 0.0, 10.0, lo_open=True)
    turn_scale_deg: float = bounded(5.0, 0.0, 360.0, lo_open=True)
    clearance_scale: float = bounded(100.0, 0.0, 1e6, lo_open=True)
    spread_scale: float = bounded(10.0, 0.0, 1e6, lo_open=True)
    margin_min_thetadot: float = bounded(0.05, 0.0, 10.0)
    margin_min_normal_force_frac: float = bounded(0.05, 0.0, 1.0)
    margin_friction_slack: float = bounded(0.1, 0.0, 2.0)
    box: float = bounded(0.08, 0.0, 10.0, lo_open=True)
    recentre_every: int = bounded(10, 1, 1000)
    rounds: tuple[int, ...] = bounded((6,), 1, 1000)
    extra_rounds: int = bounded(6, 0, 1000)  # rounds added, once, to a stage that ends infeasible
    steps_per_step: int = bounded(40, 4, 2000)
    seed: int = bounded(0, 0, SEED_MAX)
    init_jitter: float = bounded(0.0, 0.0, 1.0)
    scale_to_robot: bool = True  # lengths and rates above are for the built-in robot: scale them
    robot_step: float = bounded(0.1, 0.005, 1.0)  # largest relative parameter change per stage
    robot_step_halvings: int = bounded(2, 0, 10)  # retries of a failed robot stage at half the step
    theorem1_refinements: int = bounded(3, 0, 20)  # re-optimisations with the fixed points closer
    refine_spread_factor: float = bounded(0.8, 0.05, 1.0, hi_open=True)  # spread limit factor per refinement

    def for_robot(self, robot) -> "GaitOptConfig":
        """The targets for ``robot``: scaled from the built-in robot (``scale_to_robot``).

        Args:
            robot: RobotParams.
        Returns:
            GaitOptConfig with absolute targets for that robot.
        """
        if not self.scale_to_robot:
            return self
        ref = RobotParams()
        k_len = robot.leg_length / ref.leg_length
        k_rate = math.sqrt((robot.gravity / robot.leg_length) / (ref.gravity / ref.leg_length))
        k_w = robot.hip_width / ref.hip_width
        return dataclasses.replace(
            self, step_length_m=self.step_length_m * k_len, step_length_tol_m=self.step_length_tol_m * k_len,
            max_cop_m=min(self.max_cop_m * k_len, PLATE_HALF_M), min_toe_distance_m=self.min_toe_distance_m * k_w,
            min_thetadot=self.min_thetadot * k_rate, domain_margin=tuple(d * k_rate for d in self.domain_margin),
            max_fixed_point_spread=self.max_fixed_point_spread * k_rate, scale_to_robot=False)

    def targets(self) -> dict:
        """The targets and limits that depend on the robot's size (for reports).

        Returns:
            dict of field name to value.
        """
        names = ("step_length_m", "step_length_tol_m", "max_cop_m", "min_toe_distance_m", "min_thetadot",
                 "domain_margin", "max_fixed_point_spread", "min_normal_force_frac", "turn_deg")
        return {n: (list(getattr(self, n)) if isinstance(getattr(self, n), tuple) else getattr(self, n))
                for n in names}

    def check(self, prefix: str = ""):
        """One target per primitive, unique names, one round count per continuation stage.

        Args:
            prefix: prepended to field names in messages.
        """
        if len(self.names) != len(self.turn_deg) or not self.names:
            raise ConfigError(f"{prefix}names/turn_deg: need one target per primitive", prefix + "names")
        if len(set(self.names)) != len(self.names):
            raise ConfigError(f"{prefix}names: primitive names must be unique, got {self.names}",
                              prefix + "names", self.names)
        for n in self.names:
            if not re.fullmatch(r"[A-Za-z0-9_.+-]{1,32}", n):
                raise ConfigError(f"{prefix}names: {n!r} is not a primitive name (1 to 32 letters, digits or _ . + -)",
                                  prefix + "names", self.names)
        if len(self.rounds) != len(self.domain_margin) or not self.rounds:
            raise ConfigError(f"{prefix}rounds: one count >= 1 per domain_margin stage, got {self.rounds}",
                              prefix + "rounds", self.rounds)
        if self.max_cop_m > PLATE_HALF_M + 1e-12:
            raise ConfigError(f"{prefix}max_cop_m: {self.max_cop_m:g} m asks for a lateral centre of pressure the "
                              f"foot cannot give: the robot's foot (the plate driftless mjcf writes) reaches "
                              f"{PLATE_HALF_M:g} m from the toe (point-foot robots of this size have about "
                              "0.02 m)", prefix + "max_cop_m", self.max_cop_m)


def solve_theta_minus(model: BipedModel, qa: np.ndarray, guess: float) -> float:
    """theta- at which the swing toe of posture qa touches the ground (Newton on its height)."""
    th = guess
    for _ in range(30):
        hz = model.swing_toe(configuration(th, qa))[2]
        if abs(hz) < 1e-13:
            return th
        e = 1e-7
        d = (model.swing_toe(configuration(th + e, qa))[2] - model.swing_toe(configuration(th - e, qa))[2]) / (2 * e)
        th -= hz / d
    raise GaitFailure("no_impact", "no touchdown angle theta- for this posture")


def make_base(model: BipedModel, template: GaitParams, tail: np.ndarray) -> GaitParams:
    """A base gait from alpha[:, 1:] (flattened): theta- and alpha[:, 0] derived."""
    M = template.degree
    alpha = np.zeros((7, M + 1))
    alpha[:, 1:] = tail.reshape(7, M)
    th_m = solve_theta_minus(model, alpha[:, -1], template.theta_minus)
    q_plus = impact(model, configuration(th_m, alpha[:, -1]), np.zeros(9)).q
    alpha[:, 0] = q_plus[2:]
    return GaitParams(alpha, th_m, 0.0, template.hs_index, template.corr_frac, "base")


@dataclass
class _Evaluation:
    cost: float
    cons: np.ndarray
    z: list
    turn_deg: list
    ok: bool


class GaitProblem:
    """Cost and constraints of the joint optimisation, cached per decision vector."""

    def __init__(self, model: BipedModel, template: GaitParams, cfg: GaitOptConfig, z0, margin: float = 0.0):
        self.model, self.template, self.cfg, self.margin = model, template, cfg, margin
        self.M = template.degree
        mags = sorted({abs(t) for t in cfg.turn_deg if t != 0})
        self.beta_index = {m: i for i, m in enumerate(mags)}
        self.z0 = np.asarray(z0, float).copy()
        self.z = [self.z0.copy() for _ in cfg.names]
        self._cache: dict = {}
        self.best: tuple | None = None  # (merit, v) of the best point evaluated so far
        self.last_failure = ""  # why the last point that could not be evaluated fell
        self.cons_names = constraint_names(cfg.names)
        self.n_cons = len(self.cons_names)

    def split(self, v):
        """(alpha tail, betas, hs_aux) of a decision vector."""
        n, nb = 7 * self.M, len(self.beta_index)
        aux = float(v[n + nb]) if self.cfg.turn_aux else self.template.hs_aux
        return v[:n], v[n:n + nb], aux

    def beta_of(self, p, betas):
        """beta_p of primitive p from the decision vector's betas (0 for a straight one)."""
        t = self.cfg.turn_deg[p]
        return 0.0 if t == 0 else float(np.sign(t) * betas[self.beta_index[abs(t)]])

    def evaluate(self, v) -> _Evaluation:
        """Cost and constraints at ``v``, each primitive's Newton started at the fixed points of
        the current centre (``recentre``): a pure function of v within a round, whatever was
        evaluated before, so gradient points can be computed anywhere (cached per v; the best
        point so far is tracked).

        Args:
            v: the decision vector.
        Returns:
            _Evaluation.
        """
        key = v.tobytes()
        if key not in self._cache:
            if len(self._cache) > 50000:
                self._cache.clear()
            self.record(v, self.evaluate_from(v, self.z))
        return self._cache[key]

    def recentre(self, v) -> _Evaluation:
        """Make ``v`` the centre: later evaluations start Newton at its fixed points.

        Args:
            v: the decision vector.
        Returns:
            The evaluation at v.
        """
        ev = self.evaluate(v)
        if ev.z:
            self.z = [np.array(z) for z in ev.z]
            self._cache = {v.tobytes(): ev}
        return ev

    def record(self, v, ev: _Evaluation):
        """Keep an evaluation of ``v`` (made here or by a worker from the same centre) in the
        cache and in the best-point tracking (falls are not tracked)."""
        self._cache.setdefault(v.tobytes(), ev)
        if not ev.z and not ev.ok and ev.cost >= 1e6:
            return
        merit = (0, ev.cost) if ev.ok else (1, float(np.sum(np.maximum(0.0, -ev.cons))))
        if self.best is None or merit < self.best[0]:
            self.best = (merit, np.array(v, copy=True))

    def evaluate_from(self, v, starts) -> _Evaluation:
        """Cost and constraints at ``v`` with each primitive's Newton started at ``starts[p]``
        (then at z0), with no side effect: a pure function of (v, starts), as a worker computes it.

        Args:
            v: the decision vector.
            starts: a start point per primitive (rad/s).
        Returns:
            _Evaluation (cost 1e6 and constraints -1 where the robot falls).
        """
        cfg = self.cfg
        bad = _Evaluation(1e6, -np.ones(self.n_cons), [], [], False)
        try:
            tail, betas, aux = self.split(v)
            base = dataclasses.replace(make_base(self.model, self.template, tail), hs_aux=aux)
            surf = build_surface(self.model, base)
        except (GaitFailure, np.linalg.LinAlgError) as exc:
            self.last_failure = str(exc)
            return bad
        mg = self.model.total_mass * self.model.params.gravity
        orbits = []
        try:
            for p, name in enumerate(cfg.names):
                g = base.with_beta(self.beta_of(p, betas), name)
                sm = StrideMap(self.model, g, cfg.steps_per_step, surface=surf)
                z = self._fixed_point(sm, starts[p])
                r = sm.evaluate(z, check=False)
                rho = np.max(np.abs(np.linalg.eigvals(sm.jacobian(z))))
                d = self.margin
                corners = [sm.evaluate(z + np.array(c), check=False).metrics
                           for c in ((d, d), (d, -d), (-d, d), (-d, -d))]
                orbits.append(Orbit(r.metrics["left"], r.metrics["right"], rho, np.degrees(r.dq1), cfg.turn_deg[p],
                                    mg, corners, r.l / 2, z))
            cost, cons = evaluate_terms(orbits, cfg)
        except (GaitFailure, np.linalg.LinAlgError) as exc:
            self.last_failure = str(exc)
            return bad
        cons = np.nan_to_num(np.array(cons), nan=-1.0, posinf=-1.0, neginf=-1.0)
        return _Evaluation(float(cost), cons, [o.z.tolist() for o in orbits], [o.turn_deg for o in orbits],
                           bool(np.all(cons >= 0)))

    def _fixed_point(self, sm, start):
        """Newton from ``start``, else from the start point z0."""
        try:
            return sm.fixed_point(start, tol=1e-11)
        except (GaitFailure, np.linalg.LinAlgError):
            return sm.fixed_point(self.z0, tol=1e-11)


FD_STEP = 1e-6  # forward-difference step of the SLSQP gradients (backward at an upper bound)


def _problem_task(spec: tuple, starts, v) -> _Evaluation:
    """One point of a finite-difference gradient (a Dask task): the evaluation at ``v`` of the
    problem ``spec`` = (robot, template, cfg, z0, margin), Newton started at ``starts``."""

    robot, template, cfg, z0, margin = spec
    model = memo(("model", content_hash(robot.to_dict())), lambda: BipedModel(robot))
    key = ("gait_problem", hashlib.sha256(pickle.dumps(spec)).hexdigest())
    prob = memo(key, lambda: GaitProblem(model, template, cfg, z0, margin))
    return prob.evaluate_from(v, starts)


class _Gradients:
    """Forward-difference gradients of the cost and the constraints at once, the n points of the
    columns spread over ``engine``; each is ``GaitProblem.evaluate`` of that point (Newton started
    at the centre's fixed points), so a column is the same bits whichever process computes it."""

    def __init__(self, prob: GaitProblem, hi: np.ndarray, engine):
        self.prob, self.hi, self.engine = prob, hi, engine
        self.spec = (prob.model.params, prob.template, prob.cfg, prob.z0, prob.margin)
        memo(("model", content_hash(prob.model.params.to_dict())), lambda: prob.model)
        self._key, self._J = None, None

    def _at(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        if x.tobytes() != self._key:
            base = self.prob.evaluate(x)
            steps = np.where(x + FD_STEP <= self.hi, FD_STEP, -FD_STEP)
            points = [x + steps[i] * np.eye(len(x))[i] for i in range(len(x))]
            evs = self.engine.map(_problem_task, [(pt,) for pt in points], shared=(self.spec, self.prob.z),
                                  progress=False)
            for pt, ev in zip(points, evs):
                self.prob.record(pt, ev)
            f0 = np.concatenate([[base.cost], base.cons])
            F = np.array([np.concatenate([[ev.cost], ev.cons]) for ev in evs])
            self._key, self._J = x.tobytes(), ((F - f0) / steps[:, None]).T
        return self._J

    def cost(self, x) -> np.ndarray:
        return self._at(x)[0]

    def cons(self, x) -> np.ndarray:
        return self._at(x)[1:]


def _trust_region(prob: GaitProblem, v, nb: int, n_rounds: int, cfg: GaitOptConfig, history: list, bar, engine):
    box = cfg.box
    for _ in range(n_rounds):
        lo, hi = v - box, v + box
        nt = len(v) - nb - int(cfg.turn_aux)
        lo[nt:nt + nb] = np.maximum(lo[nt:nt + nb], 0.0)  # betas >= 0 (the sign is the primitive's)
        prob.recentre(v)
        grad = _Gradients(prob, hi, engine)
        res = minimize(lambda x: prob.evaluate(x).cost, v, jac=grad.cost, method="SLSQP", bounds=list(zip(lo, hi)),
                       constraints=[{"type": "ineq", "fun": lambda x: prob.evaluate(x).cons, "jac": grad.cons}],
                       options={"maxiter": cfg.recentre_every, "ftol": 1e-9})
        prob.evaluate(res.x)
        # move to the best point SLSQP visited (feasible and cheapest, else least violating in
        # total) and grow the box; if it found nothing better, stay and shrink the box
        if prob.best is None:
            raise DriftlessError(f"gait optimisation at domain margin {prob.margin}: no point near the start "
                                 f"gait walks this robot (the robot falls at every point tried: "
                                 f"{prob.last_failure}); the start gait does not suit it")
        best = prob.best[1]
        if not np.array_equal(best, v):
            v, box = best, min(cfg.box, 1.5 * box)
        else:
            box *= 0.5
        cur = prob.evaluate(v)
        history.append({"margin": prob.margin, "cost": cur.cost, "feasible": cur.ok,
                        "turn_deg": [float(t) for t in cur.turn_deg], "worst_constraint": float(cur.cons.min()),
                        "box": box})
        if bar is not None:
            bar.update()
            bar.set_postfix(cost=f"{cur.cost:.3f}", feasible=cur.ok, margin=prob.margin)
    return v


def optimize_parameters(model: BipedModel, template: GaitParams, cfg: GaitOptConfig, z0,
                        beta0: float = 0.1, progress: bool = True, require_feasible: bool = True,
                        label: str = "gait optimisation", engine=None):
    """Run the boxed, re-centred SLSQP for each domain-margin stage.

    Args:
        model: the robot.
        template: the start gait (its alpha[:, 1:] is the start point; degree and h_s index kept).
        cfg: the settings.
        z0: start guess of the fixed points (rad/s).
        beta0: start turning amplitude.
        progress: show a progress bar.
        require_feasible: raise if a stage ends infeasible.
        label: the progress bar's text.
        engine: where the points of the finite-difference gradients are evaluated
            (``sweep.Engine``; default: this process); the result does not depend on it.
    Returns:
        (base gait, beta per primitive, fixed points, history).
    Raises:
        DriftlessError: no feasible library at some stage (naming it and the worst constraint).
    """
    cfg.validate()
    engine = engine or Engine()
    nb = len({abs(t) for t in cfg.turn_deg if t != 0})
    v = np.concatenate([template.alpha[:, 1:].ravel(), np.full(nb, beta0), [template.hs_aux] * int(cfg.turn_aux)])
    if cfg.init_jitter > 0:
        rng = np.random.default_rng(cfg.seed)
        v[: 7 * template.degree] += cfg.init_jitter * rng.standard_normal(7 * template.degree)
    history = []
    bar = None
    if progress:
        bar = tqdm(total=sum(cfg.rounds), desc=label, unit="round")
    z = np.asarray(z0, float)
    for margin, n_rounds in zip(cfg.domain_margin, cfg.rounds):
        prob = GaitProblem(model, template, cfg, z, margin)
        v = _trust_region(prob, v, nb, n_rounds, cfg, history, bar, engine)
        ev = prob.evaluate(v)
        if not ev.ok and cfg.extra_rounds:
            if bar is not None:
                bar.total += cfg.extra_rounds
            v = _trust_region(prob, v, nb, cfg.extra_rounds, cfg, history, bar, engine)
            ev = prob.evaluate(v)
        if require_feasible and not ev.ok:
            worst = int(np.argmin(ev.cons))
            raise DriftlessError(f"gait optimisation found no feasible library at domain margin {margin} "
                                 f"(worst constraint {prob.cons_names[worst]} = {ev.cons[worst]:.3g}); try "
                                 "more rounds or a smaller turn target")
        z = np.array(ev.z[0]) if ev.z else z
    if bar is not None:
        bar.close()
    tail, betas, aux = prob.split(v)
    base = dataclasses.replace(make_base(model, template, tail), hs_aux=aux)
    return base, [prob.beta_of(p, betas) for p in range(len(cfg.names))], ev.z, history


def initial_guess() -> tuple[GaitParams, np.ndarray, float]:
    """The optimiser's starting point shipped with the package.

    Returns:
        (base gait, z0 (rad/s), beta0).
    """
    d = json.loads((resources.files("driftless") / "data" / "initial_gait.json").read_text())
    return GaitParams.from_dict(d), np.array(d["z0"]), float(d["beta"])


def interpolate_robot(a, b, t: float):
    """The robot a fraction ``t`` of the way from ``a`` to ``b`` (every parameter linearly; the
    envelope and the inertias' triangle inequalities are convex, so every stage is valid).

    Args:
        a, b: RobotParams.
        t: in [0, 1].
    Returns:
        RobotParams.
    """
    da, db = a.to_dict(), b.to_dict()
    mix = {k: ([(1 - t) * x + t * y for x, y in zip(da[k], db[k])] if isinstance(da[k], list)
               else (1 - t) * da[k] + t * db[k]) for k in da}
    return RobotParams.from_dict(mix)


def robot_stages(a, b, step: float) -> int:
    """How many continuation stages go from robot ``a`` to ``b`` with at most ``step`` relative
    change of any parameter per stage.

    Args:
        a, b: RobotParams.
        step: the largest relative change per stage.
    Returns:
        int >= 1.
    """
    da, db = a.to_dict(), b.to_dict()
    rel = 0.0
    for k in da:
        xs = da[k] if isinstance(da[k], list) else [da[k]]
        ys = db[k] if isinstance(db[k], list) else [db[k]]
        for x, y in zip(xs, ys):
            rel = max(rel, abs(y - x) / max(abs(x), 1e-9))
    return max(1, math.ceil(rel / step - 1e-9))


def turning_beta(betas, default: float) -> float:
    """The turning amplitude of a library's turning primitives (``default`` when it has none)."""
    turning = [abs(b) for b in betas if b != 0]
    return turning[0] if turning else default


def optimize_library(model: BipedModel, cfg: GaitOptConfig, progress: bool = True, engine=None) -> GaitLibrary:
    """Optimise the shared base gait, the beta_p and hs_aux, then evaluate every primitive.

    The built-in robot starts from ``initial_guess``. Another robot starts from the shipped library
    and continues in robot parameters: stages from the built-in robot to ``model``'s, each
    warm-started from the last and each feasible (the progress bar names the stage); a stage that
    fails is retried at half the step, up to ``robot_step_halvings`` times. The targets are scaled
    to each stage's robot (``GaitOptConfig.for_robot``).

    Args:
        model: the robot.
        cfg: the settings.
        progress: show a progress bar.
        engine: where the gradients' points are evaluated (``sweep.Engine``; default: here).
    Returns:
        GaitLibrary with provenance (settings, targets, stages and history).
    Raises:
        DriftlessError: a stage found no feasible library (naming the stage and the binding constraint).
    """
    ref = RobotParams()
    if model.params == ref:
        template, z0, beta0 = initial_guess()
        n = 1
    else:
        lib = load_library()
        template, z0, beta0 = lib.base, lib.fixed_points[0], turning_beta(lib.betas, 0.1)
        n = robot_stages(ref, model.params, cfg.robot_step)
    history, stages = [], []
    done, step, halvings = 0.0, 1.0 / n, 0  # done: the fraction of the way to this robot solved
    while done < 1.0:
        t = 1.0 if done + step > 1.0 - 1e-9 else done + step
        m_k = model if t == 1.0 else BipedModel(interpolate_robot(ref, model.params, t))
        tcfg = cfg.for_robot(m_k.params)
        label = (f"gait optimisation, robot stage {len(stages) + 1} ({100 * t:.0f} % of the way)"
                 if model.params != ref else "gait optimisation")
        try:
            base, betas, zs, hist = optimize_parameters(m_k, template, tcfg, z0, beta0, progress, label=label,
                                                        engine=engine)
        except DriftlessError as exc:
            if model.params != ref and halvings < cfg.robot_step_halvings:
                step, halvings = step / 2, halvings + 1  # retry from the last feasible robot, closer
                continue
            where = ""
            if model.params != ref:
                where = (f"robot stage {len(stages) + 1} ({100 * t:.0f} % of the way to this robot"
                         f"{f', after {halvings} halvings of robot_step' if halvings else ''}): ")
            raise DriftlessError(f"{where}{exc}") from None
        history += hist
        stages.append({"stage": len(stages) + 1, "of": n, "fraction": t, "robot": m_k.params.to_dict()})
        template, z0, beta0 = base, np.array(zs[0]), turning_beta(betas, beta0)
        done = t
    prov = {"optimiser": "SLSQP in a re-centred box", "config": dataclass_dict(cfg), "targets": tcfg.targets(),
            "robot_stages": stages, "history": history}
    return build_library(model, base, cfg.names, betas, zs[0], cfg.steps_per_step, prov)


def refine_library(model: BipedModel, lib: GaitLibrary, cfg: GaitOptConfig, spread_factor: float,
                   progress: bool = True, engine=None) -> GaitLibrary:
    """Continue the optimisation from ``lib``'s optimum with the fixed points held closer together
    (``max_fixed_point_spread`` times ``spread_factor``): what Theorem 1 asks for when M-bar
    reaches outside the certified domain.

    Args:
        model: the robot of ``lib``.
        lib: the library to refine.
        cfg: the settings it was optimised with.
        spread_factor: the factor (0 < f < 1) on the spread limit.
        progress: show a progress bar.
        engine: where the gradients' points are evaluated.
    Returns:
        GaitLibrary (its provenance records the refinement).
    Raises:
        DriftlessError: no feasible library with the tighter limit.
    """
    tight = dataclasses.replace(cfg, max_fixed_point_spread=cfg.max_fixed_point_spread * spread_factor)
    tcfg = tight.for_robot(model.params)
    base, betas, zs, hist = optimize_parameters(model, lib.base, tcfg, lib.fixed_points[0],
                                                turning_beta(lib.betas, 0.1), progress,
                                                label=f"refinement for Theorem 1 (spread x {spread_factor:.3g})",
                                                engine=engine)
    prov = dict(lib.provenance)
    prov["history"] = list(prov.get("history", [])) + hist
    prov["refinements"] = list(prov.get("refinements", [])) + [{"spread_factor": spread_factor,
                                                               "max_fixed_point_spread": tcfg.max_fixed_point_spread}]
    prov["targets"] = tcfg.targets()
    return build_library(model, base, cfg.names, betas, zs[0], cfg.steps_per_step, prov)
