"""Reference solves of LPs and QPs for the judges of assignment 01.

These return the optimal *value* and status; the judges compare objective values
and feasibility, never an argmin that need not be unique. They go through
:func:`graspkit.optimize.solve_problem`, so an optimum is one whose point was
checked and "infeasible" or "unbounded" was proved by a certificate. The graded
cases themselves do not need them: their answers are known by construction
(:func:`gradertests.convex_optimization.lp_cases`); these judge what a student's
own formulation poses (the QP that ``min_norm_solution`` hands to ``solve_qp``).
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from gradertests.reference import memoized
from graspkit.optimize import SolveError, solve_problem

__all__ = ["Optimum", "lp_optimum", "qp_optimum", "min_norm_point"]


@dataclass(frozen=True)
class Optimum:
    """A reference solve: the ``status``, the optimal ``value`` and a point ``x``."""

    status: str
    value: float
    x: np.ndarray | None


def _constraints(x: cp.Variable, A, b, D, e) -> list:
    constraints = []
    if A is not None:
        constraints.append(np.asarray(A, dtype=float) @ x <= np.asarray(b, dtype=float))
    if D is not None:
        constraints.append(np.asarray(D, dtype=float) @ x == np.asarray(e, dtype=float))
    return constraints


def _solve(objective, x: cp.Variable, constraints: list) -> Optimum:
    problem = cp.Problem(cp.Minimize(objective), constraints)
    try:
        value = solve_problem(problem)
    except SolveError as error:
        return Optimum(error.status, float("nan"), None)
    return Optimum(cp.OPTIMAL, value, np.array(x.value))


@memoized
def lp_optimum(c, A=None, b=None, D=None, e=None) -> Optimum:
    """Solve ``min c^T x s.t. A x <= b, D x = e``."""
    c = np.asarray(c, dtype=float)
    x = cp.Variable(c.shape[0])
    return _solve(c @ x, x, _constraints(x, A, b, D, e))


@memoized
def qp_optimum(Q, q, A=None, b=None, D=None, e=None) -> Optimum:
    """Solve ``min x^T Q x + q^T x s.t. A x <= b, D x = e`` for a PSD ``Q``.

    ``Q`` is symmetrized first; a ``Q`` that is not positive semidefinite gives the
    status ``"not_psd"``.
    """
    Q = np.asarray(Q, dtype=float)
    Q = (Q + Q.T) / 2
    if np.min(np.linalg.eigvalsh(Q)) < -1e-9 * max(1.0, float(np.max(np.abs(Q)))):
        return Optimum("not_psd", float("nan"), None)
    x = cp.Variable(Q.shape[0])
    objective = cp.quad_form(x, cp.psd_wrap(Q)) + np.asarray(q, dtype=float) @ x
    return _solve(objective, x, _constraints(x, A, b, D, e))


def min_norm_point(A, b) -> np.ndarray:
    """The minimum-norm least-squares point ``pinv(A) b``.

    It is the minimum-norm solution of ``A x = b`` whenever the system is consistent.
    """
    return np.linalg.pinv(np.asarray(A, dtype=float)) @ np.asarray(b, dtype=float)
