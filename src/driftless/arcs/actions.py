"""The three walking-arc action models of Section IV: NWA (16), WAF (17) and AWAF (18).

All implement ``ActionModel.batch(p, Z) -> ArcBatch`` (``base.py``) for primitive index p = 0, 1, ...
(the paper's R_1, R_2, ...). Actions are (z_next, dq1, l, s): the next pre-impact state, the
heading change and the polar form (l, s) of the stride's CoM displacement in the heading frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from ..arc import ArcBatch, ArcMap
from ..errors import ConfigError, DriftlessError
from .box import TOL, Box
from .polyfit import PolyFit, monomial_matrix
from ..control.codegen import compile_c
import ctypes

FUNCTIONS = ("rho1", "rho2", "dq1", "l", "s")  # rho_p = (rho1, rho2): next (qdot1, thetadot)
_SMALL = 8  # batches up to this size take the scalar path (numpy's per-call cost dominates there)

# out[f] = sum_i u1^i sum_j u2^j T[f, n i + j], both sums by Horner's rule (the scalar AWAF path)
_HORNER_C = """
void awaf_horner(const double *T, int nf, int n, double u1, double u2, double *out) {
    for (int f = 0; f < nf; f++) {
        const double *t = T + (long)f * n * n;
        double acc = 0.0;
        for (int i = n - 1; i >= 0; i--) {
            double row = 0.0;
            for (int j = n - 1; j >= 0; j--) row = row * u2 + t[(long)i * n + j];
            acc = acc * u1 + row;
        }
        out[f] = acc;
    }
}
"""


def _states(Z) -> np.ndarray:
    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 2 or Z.shape[1] != 2:
        raise ConfigError(f"Z: expected an (n, 2) array of states, got shape {Z.shape}", "Z")
    return Z


def _primitive(p: int, primitives: tuple[str, ...]) -> int:
    if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or not 0 <= p < len(primitives):
        raise ConfigError(f"p: primitive index must be in 0..{len(primitives) - 1}, got {p!r}", "p", p)
    return int(p)


def default_primitives(n: int) -> tuple[str, ...]:
    """Names R1, R2, ... for n primitives (the paper's R_p)."""
    return tuple(f"R{p + 1}" for p in range(n))


@dataclass(frozen=True)
class NWA:
    """Nominal walking arcs (16): the actions at the fixed points z*_p, whatever the state z.

    For primitive p, ``batch`` returns z_next = z*_p, dq1_p(z*_p), l_p(z*_p), s_p(z*_p).
    """

    primitives: tuple[str, ...]
    fixed_points: tuple[tuple[float, float], ...]
    dq1: tuple[float, ...]
    l: tuple[float, ...]
    s: tuple[float, ...]
    name: ClassVar[str] = "nwa"

    def __post_init__(self):
        n = len(self.primitives)
        if not (len(self.fixed_points) == len(self.dq1) == len(self.l) == len(self.s) == n):
            raise ConfigError("NWA: primitives, fixed_points, dq1, l and s must have one entry per primitive")

    @classmethod
    def from_waf(cls, waf: ArcMap, fixed_points, primitives: tuple[str, ...] | None = None,
                   fixed_point_tol: float = 1e-6) -> "NWA":
        """Evaluate (17) at each z*_p; DriftlessError if it falls there or rho_p(z*_p) != z*_p."""
        zs = np.asarray(fixed_points, dtype=float).reshape(-1, 2)
        primitives = default_primitives(len(zs)) if primitives is None else tuple(primitives)
        arcs = [ArcBatch.checked(waf(p, zs[p:p + 1]), 1, p) for p in range(len(zs))]
        for p, arc in enumerate(arcs):
            err = float(np.max(np.abs(arc.z_next[0] - zs[p])))
            if not arc.ok[0] or not err <= fixed_point_tol:
                raise DriftlessError(f"NWA: z*_{p + 1} = {zs[p].tolist()} is not a fixed point of "
                                     f"{primitives[p]} (ok={bool(arc.ok[0])}, "
                                     f"|rho(z*) - z*|_inf = {err:.3g})")
        values = (tuple(float(getattr(a, f)[0]) for a in arcs) for f in ("dq1", "l", "s"))
        return cls(primitives, tuple(map(tuple, zs.tolist())), *values)

    def batch(self, p: int, Z) -> ArcBatch:
        """NWA (16) at states Z: the fixed-point actions of primitive p, whatever z.

        Args:
            p: primitive index.
            Z: (n, 2) states (rad/s).
        Returns:
            ArcBatch (ok everywhere).
        """
        p, n = _primitive(p, self.primitives), len(_states(Z))
        return ArcBatch(z_next=np.tile(self.fixed_points[p], (n, 1)), dq1=np.full(n, self.dq1[p]),
                        l=np.full(n, self.l[p]), s=np.full(n, self.s[p]), ok=np.ones(n, bool))

    def to_dict(self) -> dict:
        """JSON-friendly form (inverse of ``from_dict``)."""
        return {"primitives": list(self.primitives), "fixed_points": [list(z) for z in self.fixed_points],
                "dq1": list(self.dq1), "l": list(self.l), "s": list(self.s)}

    @classmethod
    def from_dict(cls, data: dict) -> "NWA":
        """NWA from ``to_dict``'s output.

        Args:
            data: the dict.
        Returns:
            NWA.
        Raises:
            ConfigError: malformed data.
        """
        try:
            return cls(tuple(data["primitives"]), tuple(tuple(map(float, z)) for z in data["fixed_points"]),
                       *(tuple(map(float, data[k])) for k in ("dq1", "l", "s")))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"NWA: invalid data ({exc})") from None


@dataclass(frozen=True)
class WAF:
    """Walking arc functions (17): the exact map, tracking the low-level state z."""

    arc_map: ArcMap  # the reduced stride maps' batch evaluation, (p, Z) -> ArcBatch
    primitives: tuple[str, ...]
    name: ClassVar[str] = "waf"

    def batch(self, p: int, Z) -> ArcBatch:
        """WAF (17) at states Z: the exact reduced map of primitive p.

        Args:
            p: primitive index.
            Z: (n, 2) states (rad/s).
        Returns:
            ArcBatch (ok False where the robot falls).
        """
        p, Z = _primitive(p, self.primitives), _states(Z)
        return ArcBatch.checked(self.arc_map(p, Z), len(Z), p)


@dataclass(frozen=True)
class AWAF:
    """Approximate walking arc functions (18): polynomial fits of (17) on the box B_R (19).

    ``fits[p][k]`` is the PolyFit of function ``FUNCTIONS[k]`` for primitive p; all share one box.
    ``batch`` marks states outside the box ok=False (values NaN) so a planner can prune them;
    ``strict`` and ``action`` raise DomainError there instead.
    """

    primitives: tuple[str, ...]
    fits: tuple[tuple[PolyFit, ...], ...]
    name: ClassVar[str] = "awaf"

    def __post_init__(self):
        if len(self.fits) != len(self.primitives) or any(len(f) != len(FUNCTIONS) for f in self.fits):
            raise ConfigError(f"AWAF: need {len(FUNCTIONS)} fits {FUNCTIONS} per primitive")
        if len({f.box for fp in self.fits for f in fp}) != 1:
            raise ConfigError("AWAF: all fits must share one box B_R")

    @property
    def box(self) -> Box:
        """The box B_R (19) all fits share."""
        return self.fits[0][0].box

    @cached_property
    def _tensors(self) -> tuple:
        """Per primitive, the 5 fits in monomial form as T[k, (d + 1) i + j] for u1^i u2^j, and
        the exponents 0..d."""
        out = []
        for fits in self.fits:
            d = max(f.degree for f in fits)
            T = np.zeros((len(fits), d + 1, d + 1))
            for k, f in enumerate(fits):
                T[k, : f.degree + 1, : f.degree + 1] = monomial_matrix(f.basis, f.degree, f.coefficients)
            out.append((np.ascontiguousarray(T.reshape(len(fits), -1)), np.arange(d + 1, dtype=float)))
        return tuple(out)

    @cached_property
    def _frame(self) -> tuple[float, float, float, float]:
        """(c1, c2, 1 / R, 1 + TOL) of the box, as floats for the scalar path."""
        (c1, c2), r = self.box.center, self.box.radius
        return float(c1), float(c2), 1.0 / float(r), 1.0 + TOL

    def __getstate__(self):  # the compiled evaluator holds ctypes pointers: rebuilt after unpickling
        return {k: v for k, v in self.__dict__.items() if k != "_compiled"}

    def __setstate__(self, state):
        self.__dict__.update(state)

    @cached_property
    def _compiled(self) -> tuple | None:
        """Per primitive, a ctypes call that evaluates its 5 fits at (u1, u2) into a buffer (the
        C Horner loop of ``_HORNER_C``), or None without a C compiler."""
        lib = compile_c("awaf_horner", _HORNER_C)
        if lib is None:
            return None
        fn = lib.awaf_horner
        fn.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_void_p]
        fn.restype = None
        out = []
        for T, k in self._tensors:
            buf = np.zeros(len(T))
            out.append((fn, T.ctypes.data, len(T), len(k), buf, buf.ctypes.data))
        return tuple(out)

    def _scalar(self, p: int, z1: float, z2: float):
        """The 5 values at one state of B_R, or None outside it (primitive index p already checked):
        compiled Horner (about 2 us), else numpy (one power call, an outer product, a product)."""
        c1, c2, inv_r, edge = self._frame
        u1, u2 = (float(z1) - c1) * inv_r, (float(z2) - c2) * inv_r
        if abs(u1) > edge or abs(u2) > edge:
            return None
        if self._compiled is not None:
            fn, T, nf, n, buf, out = self._compiled[p]
            fn(T, nf, n, u1, u2, out)
            return buf.tolist()
        T, k = self._tensors[p]
        P = np.power(((u1,), (u2,)), k)
        return (T @ (P[0][:, None] * P[1]).ravel()).tolist()

    def action(self, p: int, z) -> tuple[float, float, float, float, float]:
        """(z1_next, z2_next, dq1, l, s) at one state z (fast scalar path); DomainError outside B_R."""
        v = self._scalar(_primitive(p, self.primitives), z[0], z[1])
        if v is None:
            raise self.box.domain_error(z)
        return tuple(v)

    def batch(self, p: int, Z) -> ArcBatch:
        """AWAF (18) at states Z; states outside B_R get ok = False and NaN values.

        Args:
            p: primitive index.
            Z: (n, 2) states (rad/s).
        Returns:
            ArcBatch.
        """
        p, Z = _primitive(p, self.primitives), _states(Z)
        if len(Z) <= _SMALL:
            return self._batch_small(p, Z)
        u1, u2, inside = self.box.scale(Z)
        rho1, rho2, dq1, l, s = (np.where(inside, f.eval_unit(u1, u2), np.nan) for f in self.fits[p])
        return ArcBatch(z_next=np.column_stack([rho1, rho2]), dq1=dq1, l=l, s=s, ok=inside)

    def _batch_small(self, p: int, Z: np.ndarray) -> ArcBatch:
        """``batch`` for a few states: the scalar path per state (numpy's per-call cost dominates)."""
        rows, ok = [], []
        for z1, z2 in Z.tolist():
            v = self._scalar(p, z1, z2)
            rows.append([np.nan] * len(FUNCTIONS) if v is None else v)
            ok.append(v is not None)
        V = np.array(rows, dtype=float).reshape(len(Z), len(FUNCTIONS))
        return ArcBatch(z_next=V[:, :2], dq1=V[:, 2], l=V[:, 3], s=V[:, 4], ok=np.array(ok, dtype=bool))

    def strict(self, p: int, Z) -> ArcBatch:
        """As ``batch``, but DomainError if any state lies outside B_R."""
        arc = self.batch(p, Z)
        if not arc.ok.all():
            raise self.box.domain_error(Z, arc.ok)
        return arc

    def fit_errors(self) -> dict:
        """Held-out and node residuals {primitive: {function: {heldout_rms, heldout_max, train_rms,
        train_max}}} of every fit."""
        keys = ("heldout_rms", "heldout_max", "train_rms", "train_max")
        return {name: {fn: {k: getattr(f, k) for k in keys} for fn, f in zip(FUNCTIONS, fp)}
                for name, fp in zip(self.primitives, self.fits)}

    def to_dict(self) -> dict:
        """JSON-friendly form (inverse of ``from_dict``)."""
        return {"primitives": list(self.primitives),
                "fits": [{fn: f.to_dict() for fn, f in zip(FUNCTIONS, fp)} for fp in self.fits]}

    @classmethod
    def from_dict(cls, data: dict) -> "AWAF":
        """AWAF from ``to_dict``'s output.

        Args:
            data: the dict.
        Returns:
            AWAF.
        Raises:
            ConfigError: malformed data.
        """
        try:
            fits = tuple(tuple(PolyFit.from_dict(fp[fn], f"fits[{p}].{fn}.") for fn in FUNCTIONS)
                         for p, fp in enumerate(data["fits"]))
            return cls(tuple(data["primitives"]), fits)
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"AWAF: invalid data (missing or wrong {exc})") from None
