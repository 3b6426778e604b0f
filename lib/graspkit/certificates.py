"""Certificates that settle whether an LP or a convex QP is infeasible, unbounded or solvable.

A solver's status is its opinion; a certificate is a vector anyone can check with a
matrix product. For a problem in the standard form

    minimize  1/2 x^T P x + q^T x   subject to   A x = b,  F x <= g

(``P`` positive semidefinite; the form cvxpy hands to QP solvers), exactly one of
these holds (Farkas' lemma and the Frank-Wolfe theorem):

- **infeasible**: there are ``y`` and ``z >= 0`` with ``A^T y + F^T z = 0`` and
  ``b^T y + g^T z < 0``;
- **unbounded**: there is a feasible ``x`` and a ray ``d`` with ``A d = 0``,
  ``F d <= 0``, ``P d = 0`` and ``q^T d < 0``;
- **solvable**: there is a feasible ``x`` and no such ray; then an optimum exists.

:func:`classify_qp` looks for each certificate with HiGHS (through
:func:`scipy.optimize.linprog`) and believes only what it can check. This module
does not build problems from cvxpy; :mod:`graspkit.optimize` does that.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

__all__ = [
    "CERTIFICATE_TOL",
    "FEASIBILITY_TOL",
    "StandardQP",
    "Classification",
    "classify_qp",
    "is_farkas_certificate",
    "is_ray",
    "is_feasible_point",
]

#: A feasible point may violate a constraint by ``FEASIBILITY_TOL * (1 + |right-hand side|)``.
FEASIBILITY_TOL = 1e-7
#: A certificate's residual may be ``CERTIFICATE_TOL`` times the size of its terms.
CERTIFICATE_TOL = 1e-9


@dataclass(frozen=True)
class StandardQP:
    """``min 1/2 x^T P x + q^T x  s.t.  A x = b,  F x <= g`` with dense or sparse matrices."""

    P: sp.sparray | np.ndarray | None
    q: np.ndarray
    A: sp.sparray | np.ndarray
    b: np.ndarray
    F: sp.sparray | np.ndarray
    g: np.ndarray

    @property
    def n(self) -> int:
        """The number of variables."""
        return int(np.size(self.q))


@dataclass(frozen=True)
class Classification:
    """What the certificates proved, with the vectors found kept as evidence.

    ``status`` is ``infeasible``, ``unbounded``, ``solvable`` or ``undecided``.
    """

    status: str
    farkas: tuple[np.ndarray, np.ndarray] | None = None
    x: np.ndarray | None = None
    ray: np.ndarray | None = None


def _largest(*arrays) -> float:
    sizes = [abs(a).max() for a in arrays if a is not None and np.prod(a.shape) > 0]
    return float(max(sizes, default=0.0))


def is_feasible_point(qp: StandardQP, x: np.ndarray, tol: float = FEASIBILITY_TOL) -> bool:
    """Whether ``A x = b`` and ``F x <= g`` hold row by row to ``tol * (1 + |rhs|)``.

    Examples
    --------
    >>> qp = StandardQP(None, np.zeros(1), np.ones((1, 1)), np.ones(1), np.ones((1, 1)), np.ones(1))
    >>> is_feasible_point(qp, np.array([1.0])), is_feasible_point(qp, np.array([1.1]))
    (True, False)
    """
    x = np.asarray(x, dtype=float)
    if x.shape != (qp.n,) or not np.all(np.isfinite(x)):
        return False
    equal = np.abs(qp.A @ x - qp.b) <= tol * (1 + np.abs(qp.b))
    below = qp.F @ x - qp.g <= tol * (1 + np.abs(qp.g))
    return bool(np.all(equal) and np.all(below))


def is_farkas_certificate(
    qp: StandardQP, y: np.ndarray, z: np.ndarray, tol: float = CERTIFICATE_TOL
) -> bool:
    """Whether ``(y, z)`` proves ``A x = b, F x <= g`` has no solution.

    It must have ``z >= 0``, ``b^T y + g^T z = -s < 0`` and a residual
    ``r = |A^T y + F^T z|_inf <= tol * s``. Then every feasible ``x`` would need
    ``|x|_1 >= s / r >= 1 / tol``: the certificate rules out every point of
    reasonable size (all of them, when ``r = 0``).

    Examples
    --------
    >>> A, F = np.zeros((0, 1)), np.array([[1.0], [-1.0]])
    >>> qp = StandardQP(None, np.zeros(1), A, np.zeros(0), F, np.array([0.0, -1.0]))
    >>> is_farkas_certificate(qp, np.zeros(0), np.array([1.0, 1.0]))  # x <= 0 and x >= 1
    True
    >>> is_farkas_certificate(qp, np.zeros(0), np.array([1.0, 0.0]))
    False
    """
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    if np.any(z < 0) or not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
        return False
    gap = float(qp.b @ y + qp.g @ z)
    residual = float(np.abs(qp.A.T @ y + qp.F.T @ z).max(initial=0.0))
    return gap < 0 and residual <= tol * -gap


def is_ray(qp: StandardQP, d: np.ndarray, tol: float = CERTIFICATE_TOL) -> bool:
    """Whether ``d`` is a direction of unbounded decrease of the objective.

    It must have ``q^T d < 0`` and ``A d = 0``, ``F d <= 0``, ``P d = 0`` to
    ``tol`` times ``|d|`` and the size of the matrices.

    Examples
    --------
    >>> F = np.array([[-1.0]])  # x >= -1, minimize x: bounded
    >>> qp = StandardQP(None, np.ones(1), np.zeros((0, 1)), np.zeros(0), F, np.ones(1))
    >>> is_ray(qp, np.array([-1.0])), is_ray(qp, np.array([1.0]))
    (False, False)
    """
    d = np.asarray(d, dtype=float)
    if d.shape != (qp.n,) or not np.all(np.isfinite(d)) or not float(qp.q @ d) < 0:
        return False
    bound = tol * _largest(d) * max(_largest(qp.A, qp.F, qp.P), 1.0)
    residuals = [np.abs(qp.A @ d).max(initial=0.0), (qp.F @ d).max(initial=0.0)]
    if qp.P is not None:
        residuals.append(np.abs(qp.P @ d).max(initial=0.0))
    return bool(max(residuals) <= bound)


def _linprog_point(n: int, A_eq, b_eq, A_ub=None, b_ub=None, bounds=(None, None)):
    """A point of ``{A_eq v = b_eq, A_ub v <= b_ub, bounds}`` found by HiGHS, or ``None``."""
    if A_ub is not None and A_ub.shape[0] == 0:
        A_ub, b_ub = None, None
    if A_eq is not None and A_eq.shape[0] == 0:
        A_eq, b_eq = None, None
    result = linprog(
        np.zeros(n), A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs"
    )
    return result.x if result.status == 0 and result.x is not None else None


def _find_farkas(qp: StandardQP) -> tuple[np.ndarray, np.ndarray] | None:
    m_eq, m_ineq = qp.A.shape[0], qp.F.shape[0]
    if m_eq + m_ineq == 0:
        return None  # no constraints: nothing to contradict
    transposed = sp.hstack([sp.csr_array(qp.A.T), sp.csr_array(qp.F.T)])
    normalization = sp.csr_array(np.concatenate([qp.b, qp.g])[None, :])
    v = _linprog_point(
        m_eq + m_ineq,
        sp.vstack([transposed, normalization]).tocsc(),
        np.concatenate([np.zeros(qp.n), [-1.0]]),
        bounds=[(None, None)] * m_eq + [(0, None)] * m_ineq,
    )
    if v is None:
        return None
    y, z = v[:m_eq], np.maximum(v[m_eq:], 0.0)
    return (y, z) if is_farkas_certificate(qp, y, z) else None


def _find_point(qp: StandardQP) -> np.ndarray | None:
    x = _linprog_point(qp.n, sp.csc_array(qp.A), qp.b, sp.csc_array(qp.F), qp.g)
    return x if x is not None and is_feasible_point(qp, x) else None


def _find_ray(qp: StandardQP) -> np.ndarray | None:
    rows = [sp.csr_array(qp.A)] + ([] if qp.P is None else [sp.csr_array(qp.P)])
    rows.append(sp.csr_array(qp.q[None, :]))
    rhs = np.concatenate([np.zeros(sum(r.shape[0] for r in rows[:-1])), [-1.0]])
    F = sp.csc_array(qp.F)
    d = _linprog_point(qp.n, sp.vstack(rows).tocsc(), rhs, F, np.zeros(F.shape[0]))
    return d if d is not None and is_ray(qp, d) else None


def classify_qp(qp: StandardQP) -> Classification:
    """Decide by certificates whether ``qp`` is infeasible, unbounded or solvable.

    ``undecided`` means that no checkable certificate was found (a numerically
    borderline problem); the caller must then not claim any of the three.

    Examples
    --------
    >>> A, F = np.ones((1, 2)), np.zeros((0, 2))  # x1 + x2 = 1 and x1 + x2 = 2
    >>> qp = StandardQP(None, np.zeros(2), np.ones((2, 2)), np.array([1.0, 2.0]), F, np.zeros(0))
    >>> classify_qp(qp).status
    'infeasible'
    >>> qp = StandardQP(None, np.array([1.0, 0.0]), A, np.ones(1), F, np.zeros(0))
    >>> classify_qp(qp).status
    'unbounded'
    >>> qp = StandardQP(np.eye(2), np.array([1.0, 0.0]), A, np.ones(1), F, np.zeros(0))
    >>> classify_qp(qp).status
    'solvable'
    """
    farkas = _find_farkas(qp)
    if farkas is not None:
        return Classification("infeasible", farkas=farkas)
    x = _find_point(qp)
    if x is None:
        return Classification("undecided")
    ray = _find_ray(qp)
    return Classification("unbounded" if ray is not None else "solvable", x=x, ray=ray)
