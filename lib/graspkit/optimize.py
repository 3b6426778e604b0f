"""Solving cvxpy problems without taking a solver's status on trust.

This module holds :func:`solve_problem`, the one place where a cvxpy problem is
solved and its status checked. It does not build any problem: modelling an LP or
a QP is the student's job.

A status is evidence, not truth. :func:`solve_problem`

- picks the solver for the problem's class (:func:`solvers_for`): HiGHS for LPs,
  Clarabel for QPs and other cone programs (``docs/conventions.md`` says why);
- accepts an optimum only after checking the returned point against every
  constraint (:func:`max_violation`, within :data:`FEASIBILITY_TOL`);
- for any other outcome of an LP or a QP, settles "infeasible" or "unbounded"
  with a certificate (:mod:`graspkit.certificates`), and when the certificates
  show that an optimum exists, asks the next solver for it.
"""

from __future__ import annotations

import functools
import warnings
from typing import Any

import cvxpy as cp
import numpy as np

from graspkit.certificates import FEASIBILITY_TOL, StandardQP, classify_qp

__all__ = ["solve_problem", "SolveError", "solvers_for", "max_violation", "FEASIBILITY_TOL"]


class SolveError(ValueError):
    """A cvxpy problem ended without an optimal solution.

    A subclass of ``ValueError``; ``status`` holds a cvxpy status string. When it
    is ``infeasible`` or ``unbounded`` for an LP or a QP, a certificate proved it.
    """

    def __init__(self, status: str, detail: str = "") -> None:
        self.status = status
        message = f"problem status is '{status}': {_EXPLANATIONS.get(status, 'no optimum found')}"
        super().__init__(message + (f" ({detail})" if detail else ""))


_EXPLANATIONS = {
    cp.INFEASIBLE: "no point satisfies all the constraints",
    cp.INFEASIBLE_INACCURATE: "the solver believes no point satisfies all the constraints",
    cp.UNBOUNDED: "the objective decreases without bound on the feasible set",
    cp.UNBOUNDED_INACCURATE: "the solver believes the objective decreases without bound",
    cp.settings.INFEASIBLE_OR_UNBOUNDED: "the solver found the problem infeasible or unbounded",
    cp.OPTIMAL_INACCURATE: "the solver stopped before reaching the requested accuracy",
    cp.USER_LIMIT: "the solver hit an iteration or time limit",
    cp.SOLVER_ERROR: "the solver failed",
}

#: What proves a status that certificates settled, for the error message.
_PROOFS = {
    cp.INFEASIBLE: "proved by a Farkas certificate",
    cp.UNBOUNDED: "proved by a feasible point and a ray",
}

#: Options every cvxpy solver understands; only these are passed to a fallback solver.
_GENERIC_OPTIONS = ("verbose",)


def solvers_for(problem: cp.Problem) -> tuple[str, ...]:
    """The solvers :func:`solve_problem` tries on ``problem``, in order.

    LPs go to HiGHS (simplex: it ends at a vertex with an exact basis and tells
    infeasible from unbounded), then Clarabel. QPs go to Clarabel (interior point,
    accurate to about 1e-8 with infeasibility certificates), then HiGHS. Other
    cone programs (second-order cones, ...) go to Clarabel, then SCS. Solvers that
    are not installed are skipped.

    Examples
    --------
    >>> x = cp.Variable(2)
    >>> solvers_for(cp.Problem(cp.Minimize(cp.sum(x)), [x >= 0]))
    ('HIGHS', 'CLARABEL')
    >>> solvers_for(cp.Problem(cp.Minimize(cp.sum_squares(x)), [x >= 0]))
    ('CLARABEL', 'HIGHS')
    >>> solvers_for(cp.Problem(cp.Minimize(cp.norm(x)), [x >= 1]))
    ('CLARABEL', 'SCS')
    """
    if problem.is_lp():
        order = (cp.HIGHS, cp.CLARABEL)
    elif problem.is_qp():
        order = (cp.CLARABEL, cp.HIGHS)
    else:
        order = (cp.CLARABEL, cp.SCS)
    return tuple(name for name in order if name in _installed_solvers())


@functools.cache
def _installed_solvers() -> frozenset[str]:
    return frozenset(cp.installed_solvers())  # about 50 ms: it tries every import


def max_violation(problem: cp.Problem) -> float:
    """The largest constraint violation at the variables' values, relative to the data.

    A constraint ``lhs <= rhs`` (or ``==``, or a cone) violated by ``v`` counts
    ``v / (1 + max |lhs|, |rhs|)``; ``inf`` when a variable has no value.

    Examples
    --------
    >>> x = cp.Variable()
    >>> problem = cp.Problem(cp.Minimize(x), [x >= 2])
    >>> x.value = np.array(1.0)
    >>> max_violation(problem)
    0.3333333333333333
    """
    if any(v.value is None or not np.all(np.isfinite(v.value)) for v in problem.variables()):
        return float("inf")
    worst = 0.0
    for constraint in problem.constraints:
        violation = np.max(constraint.violation(), initial=0.0)
        size = max((np.max(np.abs(arg.value), initial=0.0) for arg in constraint.args), default=0)
        worst = max(worst, float(violation) / (1.0 + float(size)))
    return worst


def _attempt(problem: cp.Problem, solver: str, options: dict) -> str:
    """Solve with ``solver``; the status, with an optimum kept only if its point checks out."""
    try:
        with warnings.catch_warnings():  # an inaccurate solve is handled here, not on stderr
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            value = problem.solve(solver=solver, **options)
    except cp.error.SolverError:
        return cp.SOLVER_ERROR
    if problem.status != cp.OPTIMAL:
        return problem.status
    if value is None or not np.isfinite(value) or max_violation(problem) > FEASIBILITY_TOL:
        return "unverified"
    return cp.OPTIMAL


def _standard_form(problem: cp.Problem) -> StandardQP | None:
    """The problem as ``min 1/2 x^T P x + q^T x, A x = b, F x <= g``; ``None`` if not a QP."""
    if not problem.is_qp() or problem.is_mixed_integer():
        return None  # integer variables: the certificates would speak of the relaxation
    try:
        data = problem.get_problem_data(cp.OSQP)[0]
    except cp.error.SolverError:
        return None
    return StandardQP(data["P"], data["q"], data["A"], data["b"], data["F"], data["G"])


def _settle(problem: cp.Problem) -> str | None:
    """What certificates prove about an LP or a QP.

    ``infeasible``, ``unbounded`` or ``solvable`` (an optimum exists); ``None`` when
    nothing was proved or the problem is not an LP or a QP.
    """
    qp = _standard_form(problem)
    if qp is None:
        return None
    verdict = classify_qp(qp).status
    return None if verdict == "undecided" else verdict


def solve_problem(problem: cp.Problem, **solve_options: Any) -> float:
    """Solve ``problem`` and return its optimal value, or raise if there is none.

    The solver is chosen by the problem's class (:func:`solvers_for`) unless
    ``solve_options`` names one with ``solver=``; the named one is tried first.
    A reported optimum is returned only when the point satisfies every constraint
    to :data:`FEASIBILITY_TOL` (relative, see :func:`max_violation`). Otherwise,
    for an LP or a QP, certificates decide: ``infeasible`` (a Farkas vector),
    ``unbounded`` (a feasible point and a ray), or "an optimum exists", and then
    the next solver is asked and checked the same way.

    Parameters
    ----------
    problem : cvxpy.Problem
        The problem to solve.
    **solve_options
        Passed on to :meth:`cvxpy.Problem.solve` for the first solver (for example
        ``verbose=True``); a fallback solver gets only ``verbose``.

    Returns
    -------
    float
        The optimal value; the variables hold an optimal point.

    Raises
    ------
    SolveError
        (a ``ValueError``) naming the status when there is no verified optimum:
        ``infeasible`` or ``unbounded`` (for an LP or QP, proved by a certificate),
        or the last solver's status (``solver_error`` when its optimum failed the
        check).
    TypeError
        If ``problem`` is not a cvxpy Problem.

    Examples
    --------
    >>> x = cp.Variable()
    >>> round(solve_problem(cp.Problem(cp.Minimize(x), [x >= 2])), 6)
    2.0
    >>> solve_problem(cp.Problem(cp.Minimize(x), [x >= 2, x <= 1]))
    Traceback (most recent call last):
    ...
    graspkit.optimize.SolveError: problem status is 'infeasible': ...
    >>> solve_problem(cp.Problem(cp.Minimize(x)))
    Traceback (most recent call last):
    ...
    graspkit.optimize.SolveError: problem status is 'unbounded': ...

    Inconsistent equalities that cvxpy's default solver reports as optimal (at a
    point near 1e23):

    >>> y = cp.Variable(2)
    >>> solve_problem(cp.Problem(cp.Minimize(0 * y[0]), [cp.sum(y) == 0, cp.sum(y) == 1]))
    Traceback (most recent call last):
    ...
    graspkit.optimize.SolveError: problem status is 'infeasible': ...
    """
    if not isinstance(problem, cp.Problem):
        raise TypeError(f"problem: expected a cvxpy.Problem, got {type(problem).__name__}")
    options = dict(solve_options)
    requested = options.pop("solver", None)
    order = solvers_for(problem)
    if requested is not None:
        if str(requested).upper() not in _installed_solvers():
            raise SolveError(cp.SOLVER_ERROR, f"solver {requested!r} is not installed")
        order = (requested, *(name for name in order if name != str(requested).upper()))
    fallback_options = {k: v for k, v in options.items() if k in _GENERIC_OPTIONS}
    status = cp.SOLVER_ERROR
    for attempt, solver in enumerate(order):
        status = _attempt(problem, solver, options if attempt == 0 else fallback_options)
        if status == cp.OPTIMAL:
            return float(problem.value)
        if attempt == 0:
            verdict = _settle(problem)
            if verdict in (cp.INFEASIBLE, cp.UNBOUNDED):
                raise SolveError(verdict, _PROOFS[verdict])
            if verdict is None and status in (cp.INFEASIBLE, cp.UNBOUNDED):
                raise SolveError(status)  # the solver's word: nothing could check it
    if status == "unverified":
        raise SolveError(cp.SOLVER_ERROR, "the reported optimum violates the constraints")
    raise SolveError(status, "no solver reached a verified optimum")
