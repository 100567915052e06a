"""Sum-of-squares constraints for bivariate polynomials with cvxpy (paper Section IV-C, [9]).

A polynomial p(x) is SOS iff p(x) = m(x)' G m(x) for a positive semidefinite Gram matrix G over a
monomial basis m(x). The solvers are open source: Clarabel, with SCS as a fallback.
"""

from __future__ import annotations

import warnings

import cvxpy as cp

from .polynomial import Exponent


def _gram_coefficients(basis: list[Exponent], G) -> dict:
    """Coefficients of m(x)' G m(x) as cvxpy expressions, keyed by exponent."""
    out: dict = {}
    for a, (ia, ja) in enumerate(basis):
        for b, (ib, jb) in enumerate(basis):
            e = (ia + ib, ja + jb)
            out[e] = out[e] + G[a, b] if e in out else G[a, b]
    return out


def sos_polynomial(basis: list[Exponent]) -> dict:
    """A new SOS polynomial variable m(x)' G m(x) with G a PSD cvxpy variable.

    Args:
        basis: exponents (i, j) of the monomials of m(x).

    Returns:
        The polynomial {(i, j): affine cvxpy expression}; the zero polynomial {} if basis is empty.
    """
    if not basis:
        return {}
    return _gram_coefficients(basis, cp.Variable((len(basis), len(basis)), PSD=True))


def sos_constraints(p: dict, basis: list[Exponent]) -> list:
    """Constraints making p (coefficients floats or affine cvxpy expressions) SOS over ``basis``.

    Every monomial of p must be a product of two basis monomials; a coefficient of p outside that
    set makes the constraints infeasible (correctly: p then cannot be SOS over this basis).

    Args:
        p: polynomial {(i, j): coefficient}.
        basis: exponents (i, j) of the Gram basis m(x).

    Returns:
        List of cvxpy constraints: p = m' G m with a new PSD variable G.
    """
    G = cp.Variable((len(basis), len(basis)), PSD=True)
    gram = _gram_coefficients(basis, G)
    cons = [gram[e] == p.get(e, 0.0) for e in gram]
    cons += [p[e] == 0.0 for e in p if e not in gram and not _is_zero(p[e])]
    return cons


def _is_zero(c) -> bool:
    return isinstance(c, (int, float)) and abs(c) == 0.0


def is_feasible(problem: cp.Problem) -> bool:
    """Solve a feasibility problem with Clarabel (SCS as fallback).

    Args:
        problem: a cvxpy Problem (objective constant).

    Returns:
        True iff a solver reports it optimal (feasible); False if infeasible, unbounded or unsolved.
    """
    for solver in (cp.CLARABEL, cp.SCS):
        try:
            with warnings.catch_warnings():  # an inaccurate solve is judged by its status below
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver)
        except cp.error.SolverError:
            continue
        if problem.status == cp.OPTIMAL:
            return True
        if problem.status in (cp.INFEASIBLE, cp.UNBOUNDED):
            return False
    return False
