"""Bivariate least-squares polynomial fits on the box B_R(z_bar) of (19), the building block of (18).

A fit of total degree d approximates a scalar function of the reduced state z = (qdot1, thetadot)
in the scaled coordinates u = (z - z_bar)/R in [-1, 1]^2 (see ``box.py``):

    monomial   f(z) = sum_{i+j<=d} c_ij u1^i u2^j          (the paper's least-squares polynomials)
    chebyshev  f(z) = sum_{i+j<=d} c_ij T_i(u1) T_j(u2)    (the same space, better conditioned)

Coefficients are stored i-major: (0,0), (0,1), ..., (0,d), (1,0), ..., (1,d-1), ..., (d,0).
The basis matters for the conditioning of the least-squares problem. For evaluation a fit is
converted once to the monomial form in u (exact up to rounding: for the degrees allowed, <= 12, on
[-1, 1]^2 that rounding is below 1e-11 relative, far below any fit residual) and evaluated by
nested Horner, in u2 and then in u1. The same code runs on Python floats (the single-state path,
about 2 us at degree 6) and on numpy arrays (batches, about 1e7 states/s at degree 6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.polynomial import chebyshev, polynomial

from ..schema import check_choice, load_dataclass
from ..errors import ConfigError, DriftlessError
from .box import TOL, Box

BASES = ("monomial", "chebyshev")
CHECKS = ("raise", "flag", "off")
MAX_DEGREE = 12
_VANDER = {"monomial": polynomial.polyvander, "chebyshev": chebyshev.chebvander}


def n_terms(degree: int) -> int:
    """Number of coefficients of a bivariate polynomial of total degree ``degree``."""
    return (degree + 1) * (degree + 2) // 2


def exponents(degree: int) -> np.ndarray:
    """(n_terms, 2) table of the exponents (i, j), i + j <= degree, in coefficient order."""
    return np.array([(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)], dtype=int)


def design_matrix(basis: str, degree: int, u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
    """Least-squares design matrix (n, n_terms): column (i, j) is b_i(u1) b_j(u2)."""
    e = exponents(degree)
    vander = _VANDER[basis]
    return vander(u1, degree)[:, e[:, 0]] * vander(u2, degree)[:, e[:, 1]]


def _power_matrix(basis: str, degree: int) -> np.ndarray:
    """P with P[k, i] = coefficient of x^k in the i-th basis polynomial (identity for monomials)."""
    if basis == "monomial":
        return np.eye(degree + 1)
    columns = [chebyshev.cheb2poly(np.eye(degree + 1)[i]) for i in range(degree + 1)]
    return np.column_stack([np.pad(c, (0, degree + 1 - len(c))) for c in columns])


def monomial_matrix(basis: str, degree: int, coefficients) -> np.ndarray:
    """M with value = sum_ij M[i, j] u1^i u2^j (change of basis in each variable; keeps the degree)."""
    C = np.zeros((degree + 1, degree + 1))
    e = exponents(degree)
    C[e[:, 0], e[:, 1]] = coefficients
    P = _power_matrix(basis, degree)
    return P @ C @ P.T


def _horner_pairs(basis: str, degree: int, coefficients) -> tuple:
    """The fit in monomial form u1^i u2^j, arranged for ``_horner``: one (head, tail) pair per
    power of u1, highest first, each holding the u2-coefficients highest first."""
    M = monomial_matrix(basis, degree, coefficients)
    pairs = []
    for i in range(degree, -1, -1):
        row = [float(c) for c in M[i, degree - i::-1]]
        pairs.append((row[0], tuple(row[1:])))
    return tuple(pairs)


def _horner(pairs, u, v):
    """Nested Horner: in u2 for each power of u1, then in u1 (floats or arrays)."""
    acc = 0.0
    for head, tail in pairs:
        inner = head
        for c in tail:
            inner = inner * v + c
        acc = acc * u + inner
    return acc


@dataclass(frozen=True)
class PolyFit:
    """A fitted polynomial on B_R(center) with its residuals (train: at the fit nodes; heldout: at
    check points not used for the fit). ``coefficients`` are in ``exponents(degree)`` order."""

    basis: str
    degree: int
    center: tuple[float, float]
    radius: float
    coefficients: tuple[float, ...]
    train_rms: float
    train_max: float
    heldout_rms: float
    heldout_max: float

    def __post_init__(self):
        object.__setattr__(self, "center", tuple(float(x) for x in self.center))
        object.__setattr__(self, "coefficients", tuple(float(x) for x in self.coefficients))
        self.validate()

    def validate(self, prefix: str = ""):
        """Check the fit's basis, degree, coefficients and residuals.

        Args:
            prefix: prepended to field names in messages.
        Raises:
            ConfigError: naming the field.
        """
        check_choice(prefix + "basis", self.basis, BASES)
        if isinstance(self.degree, bool) or not isinstance(self.degree, int) \
                or not 0 <= self.degree <= MAX_DEGREE:
            raise ConfigError(f"{prefix}degree: expected an integer in [0, {MAX_DEGREE}], "
                              f"got {self.degree!r}", prefix + "degree", self.degree)
        if len(self.coefficients) != n_terms(self.degree):
            raise ConfigError(f"{prefix}coefficients: degree {self.degree} needs {n_terms(self.degree)} "
                              f"coefficients, got {len(self.coefficients)}", prefix + "coefficients")
        if not all(math.isfinite(c) for c in self.coefficients):
            raise ConfigError(f"{prefix}coefficients: not all finite", prefix + "coefficients")
        Box(self.center, self.radius)

    @cached_property
    def box(self) -> Box:
        """The box B_R (19) the fit lives on."""
        return Box(self.center, self.radius)

    @cached_property
    def _pairs(self) -> tuple:
        return _horner_pairs(self.basis, self.degree, self.coefficients)

    def eval_unit(self, u1, u2):
        """Value at scaled coordinates (floats or arrays), with no domain check."""
        return _horner(self._pairs, u1, u2)

    def value(self, z1: float, z2: float) -> float:
        """Value at one state (fast scalar path); DomainError outside the box."""
        (c1, c2), r = self.center, self.radius
        u1, u2 = (z1 - c1) / r, (z2 - c2) / r
        if abs(u1) > 1.0 + TOL or abs(u2) > 1.0 + TOL:
            raise self.box.domain_error((z1, z2))
        return self.eval_unit(u1, u2)

    def __call__(self, Z, check: str = "raise"):
        """Values at the states Z ((n, 2) or (2,)) as an (n,) array.

        ``check``: "raise" (DomainError if any state is outside the box), "flag" (return
        ``(values, inside)`` with NaN outside) or "off" (extrapolate, no check).
        """
        check_choice("check", check, CHECKS)
        u1, u2, inside = self.box.scale(Z)
        if check == "raise" and not inside.all():
            raise self.box.domain_error(Z, inside)
        values = self.eval_unit(u1, u2)
        if check == "flag":
            return np.where(inside, values, np.nan), inside
        return values

    def to_dict(self) -> dict:
        """JSON-friendly form (inverse of ``from_dict``)."""
        return {"basis": self.basis, "degree": self.degree, "center": list(self.center),
                "radius": self.radius, "coefficients": list(self.coefficients),
                "train_rms": self.train_rms, "train_max": self.train_max,
                "heldout_rms": self.heldout_rms, "heldout_max": self.heldout_max}

    @classmethod
    def from_dict(cls, data: dict, prefix: str = "") -> "PolyFit":
        """PolyFit from ``to_dict``'s output.

        Args:
            data: the dict.
            prefix: prepended to field names in messages.
        Returns:
            PolyFit.
        """
        return load_dataclass(cls, data, prefix)


def fit_poly(Z, y, *, basis: str, degree: int, box: Box, Z_check, y_check) -> PolyFit:
    """Least-squares fit (18)-(19) of the values y at the nodes Z ((n, 2)) on ``box``.

    The residuals at the nodes and at the held-out check points (Z_check, y_check) are stored in
    the fit. Raises DomainError for points outside the box, DriftlessError for mismatched lengths,
    too few nodes, a rank-deficient design matrix or non-finite values.
    """
    check_choice("basis", basis, BASES)
    A, y = _design_checked(basis, degree, box, Z, y, "nodes")
    A_check, y_check = _design_checked(basis, degree, box, Z_check, y_check, "check points")
    if A.shape[0] < A.shape[1]:
        raise DriftlessError(f"a degree-{degree} fit needs at least {A.shape[1]} nodes, got {A.shape[0]}")
    coef, _, rank, _ = np.linalg.lstsq(A, y, rcond=None)
    if rank < A.shape[1]:
        raise DriftlessError(f"degree-{degree} {basis} fit is rank deficient ({rank} < {A.shape[1]})")
    r_train, r_check = A @ coef - y, A_check @ coef - y_check
    return PolyFit(basis=basis, degree=degree, center=box.center, radius=box.radius,
                   coefficients=tuple(coef), train_rms=_rms(r_train), train_max=_max(r_train),
                   heldout_rms=_rms(r_check), heldout_max=_max(r_check))


def _design_checked(basis, degree, box, Z, y, what):
    u1, u2, inside = box.scale(Z)
    if not inside.all():
        raise box.domain_error(Z, inside)
    y = np.asarray(y, dtype=float).ravel()
    if len(y) != len(u1) or len(y) == 0:
        raise DriftlessError(f"fit_poly: {len(u1)} {what} but {len(y)} values (need at least one)")
    if not np.isfinite(y).all():
        raise DriftlessError(f"fit_poly: non-finite values at the {what} (a failed evaluation?)")
    return design_matrix(basis, degree, u1, u2), y


def _max(r: np.ndarray) -> float:
    return float(np.max(np.abs(r)))


def _rms(r: np.ndarray) -> float:
    return float(np.sqrt(np.mean(r * r)))
