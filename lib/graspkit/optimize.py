"""Solving cvxpy problems with a clear error when they have no optimal solution.

This module holds :func:`solve_problem`, the one place where a cvxpy problem is
solved and its status checked. It does not build any problem: modelling an LP or
a QP is the student's job.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp

__all__ = ["solve_problem", "SolveError"]


class SolveError(ValueError):
    """A cvxpy problem ended without an optimal solution.

    A subclass of ``ValueError``; ``status`` holds cvxpy's status string.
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
    cp.OPTIMAL_INACCURATE: "the solver stopped before reaching the requested accuracy",
    cp.USER_LIMIT: "the solver hit an iteration or time limit",
    cp.SOLVER_ERROR: "the solver failed",
}


def solve_problem(problem: cp.Problem, **solve_options: Any) -> float:
    """Solve ``problem`` and return its optimal value, or raise if there is none.

    No solver is hard-coded: cvxpy picks one unless ``solve_options`` names it.

    Parameters
    ----------
    problem : cvxpy.Problem
        The problem to solve.
    **solve_options
        Passed on to :meth:`cvxpy.Problem.solve` (for example ``verbose=True``).

    Returns
    -------
    float
        The optimal value; the variables hold an optimal point.

    Raises
    ------
    SolveError
        (a ``ValueError``) naming the status when it is anything but ``optimal``,
        for example ``infeasible`` or ``unbounded``.
    TypeError
        If ``problem`` is not a cvxpy Problem.

    Examples
    --------
    >>> import cvxpy as cp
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
    """
    if not isinstance(problem, cp.Problem):
        raise TypeError(f"problem: expected a cvxpy.Problem, got {type(problem).__name__}")
    try:
        value = problem.solve(**solve_options)
    except cp.error.SolverError as exc:
        raise SolveError(cp.SOLVER_ERROR, str(exc)) from exc
    if problem.status != cp.OPTIMAL:
        raise SolveError(problem.status)
    return float(value)
