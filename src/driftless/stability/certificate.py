"""The switched-system certificate of Theorem 1 (paper Sections III and IV-C, Fig. 3, (19)).

``certify`` takes, for each gait primitive p, the reduced stride map rho_p, its fixed point z*_p
and Jacobian J_p, and returns a ``Certificate``: V_p with S_p from the discrete Lyapunov equation,
the level c_p up to which (12) holds (SOS on a polynomial model, re-checked on the true map), and
for the chosen kappa the quantities of Theorem 1 -- omega_p(kappa), mu(kappa), the dwell time N_d
of (13) -- and the sets N(kappa), M_p(kappa), M-bar, M-underbar, the domain D (the intersection of
the certified sub-level sets, where every V_p satisfies (11)-(12)) and the box B_R of (19).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..errors import ConfigError, DriftlessError
from . import dwell, sets
from .config import CertificateConfig
from .lyapunov import ellipse_boundary, linear_decrease_ratio, lyapunov_matrix, lyapunov_value
from .region import estimate_region

_FIXED_POINT_TOL = 1e-3  # allowed |rho_p(z*_p) - z*_p|, as a fraction of fit_radius


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PrimitiveCertificate:
    """Lyapunov function V_p(z) = (z - z_star)' S (z - z_star) and its certified level.

    V_p satisfies (11) with chi_1(r) = lambda_min(S) r^2, chi_2(r) = lambda_max(S) r^2, and (12) on
    {V_p <= c}. States z = (q1', theta') are in rad/s, levels of V_p in (rad/s)^2.

    Args:
        z_star: fixed point z*_p of rho_p, (2,), rad/s.
        S: Lyapunov matrix from the discrete Lyapunov equation of the linearisation, (2, 2).
        jacobian: J_p = d rho_p/dz at z*_p, (2, 2).
        c: level such that (12) holds with the certificate's epsilon on {V_p <= c} (after the
            sampling re-check of the true map).
        c_sos: the level the SOS program gave on the polynomial model.
        c_cap: the SOS search cap.
        linear_ratio: max V_p(J z)/V_p(z) for the linearisation.
        sampled_max_ratio: max of V_p(rho_p(z))/V_p(z) over the re-check samples.
        fit_rms: RMS error of the polynomial model on its fit samples, rad/s.
    """

    z_star: np.ndarray
    S: np.ndarray
    jacobian: np.ndarray
    c: float
    c_sos: float
    c_cap: float
    linear_ratio: float
    sampled_max_ratio: float
    fit_rms: float

    def __post_init__(self):
        for name in ("z_star", "S", "jacobian"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def V(self, Z) -> np.ndarray:
        """The Lyapunov function V_p.

        Args:
            Z: states, (n, 2) or (2,), rad/s.

        Returns:
            V_p at every row, (n,), (rad/s)^2.
        """
        return lyapunov_value(Z, self.z_star, self.S)

    def to_dict(self) -> dict:
        """JSON-friendly form (arrays as nested lists).

        Returns:
            {field: value}; ``PrimitiveCertificate(**d)`` rebuilds it.
        """
        return {f.name: (v.tolist() if isinstance(v, np.ndarray) else v)
                for f in dataclasses.fields(self) for v in [getattr(self, f.name)]}


@dataclass(frozen=True, eq=False)
class Certificate:
    """Result of ``certify``: Theorem 1 for the switched system (10), and the box B_R of (19).

    Set memberships take points Z of shape (n, 2) (rad/s) and return (n,) bools; boundary points
    count as inside. Levels of V_p are in (rad/s)^2.

    Args:
        primitives: one PrimitiveCertificate per gait primitive (V_p satisfying (11)-(12)).
        epsilon: the decrease rate of (12), common to all primitives, in (0, 1).
        kappa: level of N(kappa), (rad/s)^2.
        omega: omega_p(kappa) for every p, (P,), (rad/s)^2.
        mu: mu(kappa) of Theorem 1: a certified upper bound by the S-procedure (``dwell.mu_bound``;
            inf when the S-procedure gives none), used in (13).
        mu_sampled: the dense-sampling estimate of mu(kappa) (``dwell.mu``), a check: never above mu.
        dwell_bound: right-hand side of (13), strides.
        N_d: the dwell time, the smallest integer >= dwell_bound and >= 1, strides.
        z_bar: centroid of the fixed points, (2,), rad/s.
        R_required: smallest R with M-bar inside B_R (19), rad/s.
        R: the box used, max(config.R, R_required), rad/s.
        mbar_in_domain: whether M-bar(kappa) lies in D (if not, Theorem 1 does not apply with
            these numbers).
        munder_fixed_points: indices of the fixed points inside M-underbar(kappa) (all of them in
            theory, so M-underbar is non-empty).
        config: the CertificateConfig it was computed with.
    """

    primitives: tuple[PrimitiveCertificate, ...]
    epsilon: float
    kappa: float
    omega: np.ndarray
    mu: float
    mu_sampled: float
    dwell_bound: float
    N_d: int
    z_bar: np.ndarray
    R_required: float
    R: float
    mbar_in_domain: bool
    munder_fixed_points: tuple[int, ...]
    config: CertificateConfig

    def __post_init__(self):
        object.__setattr__(self, "primitives", tuple(self.primitives))
        object.__setattr__(self, "munder_fixed_points", tuple(int(i) for i in self.munder_fixed_points))
        for name in ("omega", "z_bar"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    @property
    def z_stars(self) -> list[np.ndarray]:
        """The fixed points.

        Returns:
            z*_p for every primitive, P arrays (2,), rad/s.
        """
        return [p.z_star for p in self.primitives]

    @property
    def Ss(self) -> list[np.ndarray]:
        """The Lyapunov matrices.

        Returns:
            S_p for every primitive, P arrays (2, 2).
        """
        return [p.S for p in self.primitives]

    @property
    def levels(self) -> np.ndarray:
        """Certified levels c_p (D is the intersection of {V_p <= c_p}).

        Returns:
            Array (P,), (rad/s)^2.
        """
        return np.array([p.c for p in self.primitives])

    @property
    def omega_max(self) -> float:
        """omega_max(kappa) of (13).

        Returns:
            max_p omega_p(kappa), (rad/s)^2.
        """
        return float(np.max(self.omega))

    @property
    def omega_min(self) -> float:
        """omega_min(kappa) of (13).

        Returns:
            min_p omega_p(kappa), (rad/s)^2.
        """
        return float(np.min(self.omega))

    @property
    def munder_nonempty(self) -> bool:
        """Whether M-underbar(kappa), Theorem 1's set of initial states, is non-empty.

        Returns:
            True iff at least one fixed point lies in M-underbar(kappa).
        """
        return len(self.munder_fixed_points) > 0

    def in_domain(self, Z) -> np.ndarray:
        """Membership in D, the intersection of {V_p <= c_p}, where every V_p satisfies (11)-(12).

        Args:
            Z: states, (n, 2), rad/s.

        Returns:
            Bool array (n,).
        """
        return sets.in_intersection(Z, self.z_stars, self.Ss, self.levels)

    def in_N(self, Z) -> np.ndarray:
        """Membership in N(kappa) = union_p {V_p <= kappa}.

        Args:
            Z: states, (n, 2), rad/s.

        Returns:
            Bool array (n,).
        """
        return sets.in_union(Z, self.z_stars, self.Ss, np.full(len(self.primitives), self.kappa))

    def in_M(self, p: int, Z) -> np.ndarray:
        """Membership in M_p(kappa) = {V_p <= omega_p(kappa)}.

        Args:
            p: primitive index.
            Z: states, (n, 2), rad/s.

        Returns:
            Bool array (n,).
        """
        return sets.in_intersection(Z, [self.z_stars[p]], [self.Ss[p]], [self.omega[p]])

    def in_Mbar(self, Z) -> np.ndarray:
        """Membership in M-bar(kappa) = union_p M_p(kappa), the trapping set of Theorem 1.

        Args:
            Z: states, (n, 2), rad/s.

        Returns:
            Bool array (n,).
        """
        return sets.in_union(Z, self.z_stars, self.Ss, self.omega)

    def in_Munder(self, Z) -> np.ndarray:
        """Membership in M-underbar(kappa) = intersection_p M_p(kappa) (Theorem 1's initial states).

        Args:
            Z: states, (n, 2), rad/s.

        Returns:
            Bool array (n,).
        """
        return sets.in_intersection(Z, self.z_stars, self.Ss, self.omega)

    def in_ball(self, Z, R: float | None = None) -> np.ndarray:
        """Membership in B_R(z_bar) of (19).

        Args:
            Z: states, (n, 2), rad/s.
            R: half-width of the box, rad/s; the certificate's R if None.

        Returns:
            Bool array (n,).
        """
        return sets.in_box(Z, self.z_bar, self.R if R is None else R)

    def boundary(self, p: int, which: str = "M", n: int = 200) -> np.ndarray:
        """Boundary points of M_p(kappa) ("M"), N_p(kappa) ("N") or {V_p <= c_p} ("D") (Fig. 3).

        Args:
            p: primitive index.
            which: "M", "N" or "D".
            n: number of points.

        Returns:
            Array (n, 2) of states, rad/s, counter-clockwise.
        """
        level = {"M": self.omega[p], "N": self.kappa, "D": self.levels[p]}[which]
        return ellipse_boundary(self.primitives[p].z_star, self.primitives[p].S, level, n)

    def with_kappa(self, kappa: float) -> "Certificate":
        """The same Lyapunov functions and levels, with the Theorem-1 quantities for another kappa.

        Args:
            kappa: the new level of N(kappa), (rad/s)^2, > 0.

        Returns:
            A new Certificate (omega, mu, N_d of (13), R of (19) recomputed; epsilon, c_p kept).

        Raises:
            ConfigError: kappa is not positive.
        """
        config = dataclasses.replace(self.config, kappa=kappa)
        config.validate()
        return _assemble(self.primitives, self.epsilon, config)

    @property
    def mu_is_bound(self) -> bool:
        """Whether ``mu`` is a certified (finite) upper bound of mu(kappa), so (13) is a bound."""
        return bool(np.isfinite(self.mu) and self.mu >= self.mu_sampled)

    def mbar_violations(self) -> list[tuple[int, int, float]]:
        """Where M-bar(kappa) leaves D: (p, q, r) for each sub-level set M_q(kappa) that reaches
        r = max over M_q of V_p / c_p > 1 past the certified level c_p.

        Returns:
            list of (p, q, ratio), worst first.
        """
        out = []
        for p, pc in enumerate(self.primitives):
            for q, qc in enumerate(self.primitives):
                r = sets.max_on_ellipse(pc.z_star, pc.S, qc.z_star, qc.S, self.omega[q]) / pc.c
                if r > 1.0 + 1e-12:
                    out.append((p, q, float(r)))
        return sorted(out, key=lambda t: -t[2])

    @property
    def theorem1_holds(self) -> bool:
        """True only when M-bar(kappa) lies in D and every number of (13) is a bound."""
        return bool(self.mbar_in_domain and self.mu_is_bound)

    def premise_failure(self, names=None) -> str:
        """One line saying why Theorem 1 does not hold ("" when it does).

        Args:
            names: the primitives' names (default R1, R2, ...).
        Returns:
            str.
        """
        if self.theorem1_holds:
            return ""
        names = names or [f"R{p + 1}" for p in range(len(self.primitives))]
        why = []
        v = self.mbar_violations()
        if v:
            why.append("M-bar is not inside the certified domain D: " + ", ".join(
                f"M_{q + 1} ({names[q]}) reaches {r:.3g}x the level c_{p + 1} of {{V_{p + 1} <= c_{p + 1}}}"
                for p, q, r in v[:3]) + (f" (and {len(v) - 3} more)" if len(v) > 3 else ""))
        if not self.mu_is_bound:
            why.append("the S-procedure gave no finite bound of mu(kappa)")
        if not why:
            why.append("M-bar is not inside the certified domain D")
        return f"Theorem 1 does not hold for this library: {'; '.join(why)}, so N_d = {self.N_d} guarantees nothing"

    def summary(self) -> dict:
        """The numbers of Theorem 1 a reader wants (``driftless certify``, the report).

        Returns:
            Dict with epsilon, kappa, mu, omega, dwell_bound, N_d, R, R_required, z_bar, levels_c
            mbar_in_domain and theorem1_holds (JSON-friendly).
        """
        return {"epsilon": self.epsilon, "kappa": self.kappa, "mu": self.mu, "mu_sampled": self.mu_sampled, "omega": self.omega.tolist(),
                "dwell_bound": self.dwell_bound, "N_d": self.N_d, "R": self.R, "R_required": self.R_required,
                "z_bar": self.z_bar.tolist(), "levels_c": [p.c for p in self.primitives],
                "mbar_in_domain": self.mbar_in_domain, "theorem1_holds": self.theorem1_holds}

    def to_dict(self) -> dict:
        """JSON-friendly form (the payload of the ``certificate`` artifact).

        Returns:
            {field: value} with arrays as lists and the config as a dict; ``from_dict`` inverts it.
        """
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["primitives"] = [p.to_dict() for p in self.primitives]
        out["omega"] = self.omega.tolist()
        out["z_bar"] = self.z_bar.tolist()
        out["munder_fixed_points"] = list(self.munder_fixed_points)
        out["config"] = self.config.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Certificate":
        """Rebuild a Certificate from ``to_dict``'s output.

        Args:
            data: the dict (e.g. a loaded artifact payload).

        Returns:
            The Certificate.

        Raises:
            ConfigError: a field is missing or the config is invalid.
        """
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [n for n in names if n not in data]
        if missing:
            raise ConfigError(f"certificate: missing keys {missing}", missing[0])
        kwargs = {n: data[n] for n in names}
        kwargs["primitives"] = tuple(PrimitiveCertificate(**p) for p in data["primitives"])
        kwargs["config"] = CertificateConfig.from_dict(data["config"])
        cert = cls(**kwargs)
        p = cert.primitives
        contained = sets.union_contained([c.z_star for c in p], [c.S for c in p], cert.omega,
                                         np.array([c.c for c in p]))
        if bool(contained) != bool(cert.mbar_in_domain):
            raise ConfigError("certificate: mbar_in_domain disagrees with the certificate's own sets (forged or "
                              "damaged)", "mbar_in_domain", cert.mbar_in_domain)
        return cert


def _assemble(primitives: Sequence[PrimitiveCertificate], epsilon: float,
              config: CertificateConfig) -> Certificate:
    """Theorem 1 and (19) for config.kappa from the per-primitive certificates."""
    z_stars = [p.z_star for p in primitives]
    Ss = [p.S for p in primitives]
    levels = np.array([p.c for p in primitives])
    kappa = config.kappa
    om = sets.omega(kappa, z_stars, Ss)
    mu_sampled = dwell.mu(kappa, z_stars, Ss, levels, config.n_set_samples,
                          np.random.default_rng([config.seed, 1]))
    mu = dwell.mu_bound(kappa, z_stars, Ss, levels)
    if mu < mu_sampled:
        raise DriftlessError(f"the certified bound of mu(kappa) ({mu:.6g}) is below the sampled estimate "
                             f"({mu_sampled:.6g}): the S-procedure's certificate is wrong")
    bound = dwell.dwell_bound(mu, om, epsilon) if np.isfinite(mu) else math.inf
    z_bar = np.mean(z_stars, axis=0)
    R_required = sets.required_radius(z_stars, Ss, om, z_bar)
    munder = sets.in_intersection(np.array(z_stars), z_stars, Ss, om)
    return Certificate(primitives=tuple(primitives), epsilon=float(epsilon), kappa=float(kappa),
                       omega=om, mu=float(mu), mu_sampled=float(mu_sampled), dwell_bound=float(bound),
                       N_d=dwell.dwell_time(bound) if np.isfinite(bound) else 0,
                       z_bar=z_bar, R_required=R_required, R=max(config.R, R_required),
                       mbar_in_domain=sets.union_contained(z_stars, Ss, om, levels),
                       munder_fixed_points=tuple(int(i) for i in np.flatnonzero(munder)),
                       config=config)


def _check_inputs(maps, fixed_points, jacobians):
    P = len(maps)
    if P == 0 or len(fixed_points) != P or len(jacobians) != P:
        raise ConfigError(f"certify: need one map, fixed point and Jacobian per primitive, got "
                          f"{P}, {len(fixed_points)}, {len(jacobians)}", "maps", P)
    z_stars, Js = [], []
    for p in range(P):
        z, J = np.asarray(fixed_points[p], dtype=float), np.asarray(jacobians[p], dtype=float)
        if z.shape != (2,) or not np.all(np.isfinite(z)):
            raise ConfigError(f"fixed_points[{p}]: expected 2 finite numbers, got {z.tolist()}",
                              f"fixed_points[{p}]", z.tolist())
        if J.shape != (2, 2) or not np.all(np.isfinite(J)):
            raise ConfigError(f"jacobians[{p}]: expected a finite 2x2 matrix, got {J.tolist()}",
                              f"jacobians[{p}]", J.tolist())
        z_stars.append(z)
        Js.append(J)
    return z_stars, Js


def certify(maps: Sequence[Callable[[np.ndarray], np.ndarray]], fixed_points, jacobians,
            config: CertificateConfig | None = None) -> Certificate:
    """Certificate of Theorem 1 for the switched system (10) of the primitives' stride maps.

    V_p from the discrete Lyapunov equation, satisfying (11); the level up to which (12) holds,
    by SOS on a polynomial model and a re-check of the true map; then omega_p, mu, N_d of (13) and
    B_R of (19) for config.kappa.

    Args:
        maps: per primitive p, the vectorised reduced stride map rho_p, (n, 2) -> (n, 2), with NaN
            rows where the map fails (outside its domain); states z = (q1', theta') in rad/s.
        fixed_points: per primitive, z*_p, (2,), rad/s.
        jacobians: per primitive, d rho_p/dz at z*_p, (2, 2).
        config: settings; the defaults (the paper's kappa = 0.0002, R = 0.05) if None.

    Returns:
        The Certificate.

    Raises:
        ConfigError: inconsistent inputs (counts, shapes, non-finite values) or an invalid config.
        DriftlessError: a fixed point is unstable or not a fixed point, epsilon is below a
            primitive's linear rate, or no positive level is certified for some primitive.
    """
    config = CertificateConfig() if config is None else config
    config.validate()
    z_stars, Js = _check_inputs(maps, fixed_points, jacobians)
    Ss = [lyapunov_matrix(J) for J in Js]
    lin = [linear_decrease_ratio(J, S) for J, S in zip(Js, Ss)]
    if config.epsilon is None:
        epsilon = max(lin) + config.epsilon_margin * (1.0 - max(lin))
    else:
        epsilon = config.epsilon
        worst = int(np.argmax(lin))
        if epsilon <= lin[worst]:
            raise DriftlessError(f"epsilon = {epsilon:.4g} is below the linear decrease rate "
                                 f"{lin[worst]:.4g} of primitive {worst}: (12) fails near z*_{worst}")
    primitives = []
    for p, (rho, z, J, S) in enumerate(zip(maps, z_stars, Js, Ss)):
        residual = np.asarray(rho(z[None, :]), dtype=float)[0] - z
        if not np.linalg.norm(residual) <= _FIXED_POINT_TOL * config.fit_radius:
            raise DriftlessError(f"primitive {p}: z* = {z.tolist()} is not a fixed point of its map "
                                 f"(rho(z*) - z* = {residual.tolist()})")
        est = estimate_region(rho, z, J, S, epsilon, degree=config.poly_degree,
                              fit_radius=config.fit_radius, n_fit=config.n_fit_samples,
                              n_check=config.n_check_samples,
                              bisection_iters=config.bisection_iters,
                              check_rounds=config.check_rounds, check_shrink=config.check_shrink,
                              rng=np.random.default_rng([config.seed, 0, p]))
        if not est.c > 0.0:
            why = ("the SOS program found no positive level" if est.c_sos <= 0.0 else
                   f"sampling the true map contradicted every level down from c_sos = {est.c_sos:.3g}")
            raise DriftlessError(f"primitive {p}: certification failed with epsilon = {epsilon:.4g}: "
                                 f"{why}")
        primitives.append(PrimitiveCertificate(
            z_star=z, S=S, jacobian=J, c=est.c, c_sos=est.c_sos, c_cap=est.cap,
            linear_ratio=lin[p], sampled_max_ratio=est.max_ratio, fit_rms=est.fit_rms))
    return _assemble(primitives, epsilon, config)
