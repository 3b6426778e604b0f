"""Hidden checks of assignment 01_convex_optimization: solve_lp, solve_qp, min_norm_solution.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed. Every judgement is a property of the returned point: feasibility and an
objective value no worse than the optimum (optimal points need not be unique), or
the right error on an infeasible or unbounded problem.

What each case expects comes from how it was built, never from a solver's status:
every LP and QP case is made from a certificate of what it is (KKT multipliers, a
Farkas vector, a ray; see :mod:`graspkit.problems`), so its status and optimal
value are known before anything is solved.
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import (
    Call,
    Case,
    Check,
    Outcome,
    array_result,
    bind,
    helper_signature,
    magnitude,
    run,
)
from gradertests.reference.convex_optimization import min_norm_point, qp_optimum
from graspkit.problems import (
    as_rng,
    infeasible_lp,
    random_linear_system,
    random_lp,
    random_qp,
    unbounded_lp,
)

__all__ = ["check_solve_lp", "check_solve_qp", "check_min_norm_solution", "CHECKS"]

FEASIBILITY_TOL = 1e-6
OBJECTIVE_TOL = 1e-5
POINT_TOL = 1e-5


def _infeasibility(x: np.ndarray, A, b, D, e) -> str | None:
    if A is not None and np.any(A @ x - b > FEASIBILITY_TOL * magnitude(b)):
        return "the returned x violates A x <= b"
    if D is not None and np.any(np.abs(D @ x - e) > FEASIBILITY_TOL * magnitude(e)):
        return "the returned x violates D x = e"
    return None


def _expected_error(outcome: Outcome, status: str) -> str | None:
    """Judge a case that must raise a ValueError whose message names ``status``."""
    if not outcome.raised:
        return f"returned a value instead of raising ValueError for an {status} problem"
    if outcome.error not in {"ValueError", "SolveError"}:
        return f"raised {outcome.error} instead of ValueError for an {status} problem"
    if status[:7] not in outcome.message.lower():
        return f"raised ValueError, but its message does not name the status '{status}'"
    return None


def _judge_program(case: Case, outcome: Outcome, objective) -> str | None:
    """Shared judge of solve_lp and solve_qp: the error cases, then feasibility and value."""
    status = case.data["status"]
    if status != "optimal":
        return _expected_error(outcome, status)
    A, b, D, e = (case.data[k] for k in ("A", "b", "D", "e"))
    x, problem = array_result(outcome, (case.data["n"],), " where an optimal point exists")
    if problem:
        return problem
    problem = _infeasibility(x, A, b, D, e)
    if problem:
        return problem
    best = case.data["value"]
    if objective(x) > best + OBJECTIVE_TOL * magnitude(best):
        return "the returned x is feasible but its objective value is not the minimum"
    return None


# --- solve_lp ----------------------------------------------------------------------


def _lp_case(
    kind: str, status: str, value: float, c, A=None, b=None, D=None, e=None, certificate=None
) -> Case:
    """A case whose ``status`` and ``value`` are known by construction.

    ``certificate`` proves the status: ``(x, lam, nu)`` satisfying the KKT conditions
    for an optimal case (its objective at ``x`` is ``value``), a Farkas vector of
    ``A x <= b`` for an infeasible one, a ray for an unbounded one. The tests check
    it; the judge does not need it.
    """
    data = dict(c=c, A=A, b=b, D=D, e=e, n=len(c), status=status, value=value)
    return Case(kind, args=(c, A, b, D, e), data=data | dict(certificate=certificate))


def _box(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The box ``-1 <= x_i <= 1`` as ``A x <= b``."""
    return np.vstack([np.eye(n), -np.eye(n)]), np.ones(2 * n)


def lp_cases(seed: int) -> list[Case]:
    """Feasible LPs of several shapes, one with a face of optima, one infeasible, one unbounded.

    Every expected status and value is known by construction: ``random_lp`` from its
    KKT point; over the box ``|x_i| <= 1`` the minimum of ``c^T x`` is ``-|c|_1``;
    with ``c = D^T y`` the cost is constant, ``c^T x0``, on ``D x = D x0``;
    ``infeasible_lp`` has a Farkas vector and ``unbounded_lp`` a ray.
    """
    rng = as_rng(seed)
    lp = random_lp(n=3, m_ineq=7, rng=rng)
    lp_eq = random_lp(n=4, m_ineq=8, m_eq=2, rng=rng)
    face_c = rng.normal(size=4) * np.array([1.0, 1.0, 0.0, 0.0])
    D_only = rng.normal(size=(2, 3))
    x0 = rng.normal(size=3)
    y_only = rng.normal(size=2)
    c_row_space = D_only.T @ y_only
    face_x = -np.sign(face_c)
    face_lam = np.concatenate([np.maximum(-face_c, 0), np.maximum(face_c, 0)])
    bad, unbounded = infeasible_lp(n=3, rng=rng), unbounded_lp(n=3, rng=rng)
    optimal = "optimal"
    return [
        _lp_case(
            "a random LP with inequality constraints only",
            optimal,
            lp.value,
            lp.c,
            lp.A,
            lp.b,
            certificate=(lp.x_opt, lp.lam, None),
        ),
        _lp_case(
            "a random LP with inequality and equality constraints",
            optimal,
            lp_eq.value,
            *_lp_args(lp_eq),
            certificate=(lp_eq.x_opt, lp_eq.lam, lp_eq.nu),
        ),
        _lp_case(
            "an LP over a box whose optimal points form a whole face",
            optimal,
            -float(np.abs(face_c).sum()),
            face_c,
            *_box(4),
            certificate=(face_x, face_lam, None),
        ),
        _lp_case(
            "an LP with equality constraints only (A and b are None)",
            optimal,
            float(c_row_space @ x0),
            c_row_space,
            None,
            None,
            D_only,
            D_only @ x0,
            certificate=(x0, None, -y_only),
        ),
        _lp_case(
            "an infeasible LP", "infeasible", np.inf, bad.c, bad.A, bad.b, certificate=bad.farkas
        ),
        _lp_case(
            "an unbounded LP",
            "unbounded",
            -np.inf,
            unbounded.c,
            unbounded.A,
            unbounded.b,
            certificate=unbounded.ray,
        ),
    ]


def _lp_args(lp) -> tuple:
    return (lp.c, lp.A, lp.b, lp.D, lp.e)


def judge_lp(case: Case, outcome: Outcome) -> str | None:
    """Judge one solve_lp outcome."""
    c = case.data["c"]
    return _judge_program(case, outcome, lambda x: float(c @ x))


SOLVE_LP = Check("solve_lp", lp_cases, judge_lp)


def check_solve_lp(solve_lp, seed: int) -> None:
    """Hidden check of ``solve_lp(c, A=None, b=None, D=None, e=None)``."""
    run(SOLVE_LP, solve_lp, seed)


# --- solve_qp ----------------------------------------------------------------------


def _qp_case(
    kind: str, status: str, value: float, Q, q, A=None, b=None, D=None, e=None, certificate=None
) -> Case:
    """As :func:`_lp_case`, for ``min x^T Q x + q^T x``."""
    data = dict(Q=Q, q=q, A=A, b=b, D=D, e=e, n=len(q), status=status, value=value)
    return Case(kind, args=(Q, q, A, b, D, e), data=data | dict(certificate=certificate))


def _singular_box_qp(rng) -> tuple[np.ndarray, ...]:
    """``(Q, q, x_opt, lam)``: ``Q`` of rank 2 and a KKT point on the box ``|x_i| <= 1``.

    ``x_opt`` has two coordinates at the box's faces with positive multipliers
    ``lam``, and ``q = -(2 Q x_opt + A^T lam)``: a KKT point of a convex QP is
    optimal, so its value is the optimum (the optimal points need not be unique).
    """
    M = rng.normal(size=(4, 2))
    Q = M @ M.T
    A, _ = _box(4)
    x_opt = rng.uniform(-0.8, 0.8, size=4)
    signs = rng.choice([-1.0, 1.0], size=2)
    x_opt[:2] = signs
    lam = np.zeros(8)
    lam[[0 if signs[0] > 0 else 4, 1 if signs[1] > 0 else 5]] = rng.uniform(0.5, 2.0, size=2)
    q = -(2 * Q @ x_opt + A.T @ lam)
    return Q, q, x_opt, lam


def qp_cases(seed: int) -> list[Case]:
    """Strictly convex and singular QPs, with and without constraints, and two error cases.

    As for the LPs, every expected status and value is known by construction (a
    KKT point, a Farkas vector of the constraints, a ray ``d`` with ``Q d = 0`` and
    ``q^T d < 0``).
    """
    rng = as_rng(seed)
    qp = random_qp(n=4, m_ineq=5, m_eq=1, n_active=2, rng=rng)
    free = random_qp(n=3, m_ineq=0, m_eq=0, n_active=0, rng=rng)
    singular_Q, singular_q, singular_x, singular_lam = _singular_box_qp(rng)
    null_direction = np.linalg.svd(singular_Q)[2][-1]
    bad = infeasible_lp(n=3, rng=rng)
    optimal = "optimal"
    return [
        _qp_case(
            "a random strictly convex QP with inequality and equality constraints",
            optimal,
            qp.value,
            qp.Q,
            qp.q,
            qp.A,
            qp.b,
            qp.D,
            qp.e,
            certificate=(qp.x_opt, qp.lam, qp.nu),
        ),
        _qp_case(
            "an unconstrained strictly convex QP (A, b, D, e all None)",
            optimal,
            free.value,
            free.Q,
            free.q,
            certificate=(free.x_opt, None, None),
        ),
        _qp_case(
            "a QP with a singular Q over a box",
            optimal,
            float(singular_x @ singular_Q @ singular_x + singular_q @ singular_x),
            singular_Q,
            singular_q,
            *_box(4),
            certificate=(singular_x, singular_lam, None),
        ),
        _qp_case(
            "an infeasible QP",
            "infeasible",
            np.inf,
            np.eye(3),
            rng.normal(size=3),
            bad.A,
            bad.b,
            certificate=bad.farkas,
        ),
        _qp_case(
            "an unbounded QP with a singular Q and no constraints",
            "unbounded",
            -np.inf,
            singular_Q,
            -null_direction,
            certificate=null_direction,
        ),
    ]


def judge_qp(case: Case, outcome: Outcome) -> str | None:
    """Judge one solve_qp outcome."""
    Q, q = case.data["Q"], case.data["q"]
    return _judge_program(case, outcome, lambda x: float(x @ Q @ x + q @ x))


SOLVE_QP = Check("solve_qp", qp_cases, judge_qp)


def check_solve_qp(solve_qp, seed: int) -> None:
    """Hidden check of ``solve_qp(Q, q, A=None, b=None, D=None, e=None)``."""
    run(SOLVE_QP, solve_qp, seed)


# --- min_norm_solution -----------------------------------------------------------

_QP_SIGNATURE = helper_signature("Q", "q", optional=("A", "b", "D", "e"))


def min_norm_cases(seed: int) -> list[Case]:
    """Full-row-rank, square, rank-deficient and inconsistent systems."""
    rng = as_rng(seed)
    systems = [
        ("a full-row-rank 3 x 6 system", random_linear_system(3, 6, rng=rng)),
        ("a square invertible 4 x 4 system", random_linear_system(4, 4, rng=rng)),
        ("a rank-deficient consistent 4 x 6 system", random_linear_system(4, 6, rank=2, rng=rng)),
        (
            "an inconsistent 4 x 3 system",
            random_linear_system(4, 3, rank=2, consistent=False, rng=rng),
        ),
    ]
    return [
        Case(
            kind,
            args=(s.A, s.b),
            data=dict(A=s.A, b=s.b, consistent=s.consistent, x=min_norm_point(s.A, s.b)),
        )
        for kind, s in systems
    ]


def _formulation_problem(call: Call, case: Case) -> str | None:
    """Whether a recorded solve_qp call poses the minimum-norm problem of the case."""
    arguments = bind(_QP_SIGNATURE, call)
    if arguments is None:
        return "calls solve_qp with arguments that do not fit solve_qp(Q, q, A, b, D, e)"
    try:
        reference = qp_optimum(**arguments)
    except (TypeError, ValueError, IndexError, np.linalg.LinAlgError):
        return "calls solve_qp with arguments of the wrong shapes"
    if not case.data["consistent"]:
        if reference.status != "infeasible":
            return "passes solve_qp a problem that is feasible although A x = b has no solution"
        return None
    x = case.data["x"]
    if reference.status != "optimal" or np.linalg.norm(reference.x - x) > POINT_TOL * magnitude(x):
        return "passes solve_qp a QP whose solution is not the minimum-norm solution of A x = b"
    return None


def _passes_on_what_solve_qp_did(outcome: Outcome, call: Call) -> bool:
    """Whether the function let through the error of ``call`` or returned what it returned."""
    if call.outcome.raised:
        return outcome.error == call.outcome.error
    if outcome.raised:
        return False
    value, found = outcome.value, call.outcome.value
    return bool(
        np.shape(value)
        and np.size(value) == np.size(found)
        and np.allclose(np.ravel(value), np.ravel(found), atol=1e-9)
    )


def _is_min_norm_point(value: object, case: Case) -> bool:
    """Whether ``value`` is the minimum-norm solution of a consistent system, to POINT_TOL."""
    x = case.data["x"]
    return bool(
        case.data["consistent"]
        and np.size(value) == x.size
        and np.linalg.norm(np.ravel(value) - x) <= POINT_TOL * magnitude(x)
    )


def judge_min_norm(case: Case, outcome: Outcome) -> str | None:
    """Judge one min_norm_solution outcome.

    The function must call the student's own ``solve_qp`` with a QP whose unique
    solution is the minimum-norm solution, and return what ``solve_qp`` gave (or
    let its error through). A wrong ``solve_qp`` is graded in its own cell, not here.
    """
    if not outcome.calls:
        return "does not call solve_qp"
    problems = [_formulation_problem(call, case) for call in outcome.calls]
    good = [call for call, problem in zip(outcome.calls, problems, strict=True) if problem is None]
    if not good:
        return problems[-1]
    if any(_passes_on_what_solve_qp_did(outcome, call) for call in good):
        return None
    if outcome.raised:
        return f"raised {outcome.describe_error()} that solve_qp did not raise"
    if _is_min_norm_point(outcome.value, case):
        return None
    return "does not return the solution that solve_qp found"


MIN_NORM_SOLUTION = Check("min_norm_solution", min_norm_cases, judge_min_norm, spies=("solve_qp",))


def check_min_norm_solution(min_norm_solution, seed: int) -> None:
    """Hidden check of ``min_norm_solution(A, b)``; it must go through ``solve_qp``."""
    run(MIN_NORM_SOLUTION, min_norm_solution, seed)


CHECKS = {check.function: check for check in (SOLVE_LP, SOLVE_QP, MIN_NORM_SOLUTION)}
