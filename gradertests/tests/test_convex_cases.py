"""The 01 checks expect what each case was built to be, never what a solver said about it."""

from __future__ import annotations

import numpy as np
import pytest

from gradertests.convex_optimization import SOLVE_LP, SOLVE_QP, lp_cases, qp_cases
from gradertests.course.layout import REPO_ROOT
from gradertests.course.submissions import answer_namespace
from gradertests.harness import verdict_of

ASSIGNMENT = "01_convex_optimization"


def _is_kkt_point(data, x, lam, nu) -> bool:
    """Feasible, multipliers of the right signs, complementary, stationary: optimal."""
    A, b, D, e = data["A"], data["b"], data["D"], data["e"]
    Q = data.get("Q")
    gradient = data["c"] if Q is None else 2 * Q @ x + data["q"]
    residual = gradient.copy()
    if A is not None:
        slack = b - A @ x
        if np.any(slack < -1e-12) or np.any(lam < 0) or np.any(lam * slack > 1e-12):
            return False
        residual += A.T @ lam
    if D is not None:
        if not np.allclose(D @ x, e, atol=1e-12):
            return False
        residual += D.T @ nu
    objective = float(x @ Q @ x + data["q"] @ x) if Q is not None else float(data["c"] @ x)
    return bool(np.allclose(residual, 0, atol=1e-10) and np.isclose(objective, data["value"]))


def _proves_its_status(data) -> bool:
    """Whether the case's certificate proves its expected status and value."""
    certificate = data["certificate"]
    if data["status"] == "optimal":
        return _is_kkt_point(data, *certificate)
    y = certificate
    if data["status"] == "infeasible":  # y >= 0, A^T y = 0, b^T y < 0
        return bool(np.all(y >= 0) and np.allclose(data["A"].T @ y, 0, atol=1e-12)) and bool(
            data["b"] @ y < 0
        )
    cost = data.get("c", data.get("q"))
    # unbounded: x = 0 is feasible, y a ray of the feasible set along which the cost falls
    feasible = data["A"] is None or bool(np.all(data["b"] >= 0) and np.all(data["A"] @ y <= 0))
    flat = data.get("Q") is None or bool(np.allclose(data["Q"] @ y, 0, atol=1e-10))
    return data["status"] == "unbounded" and feasible and flat and bool(cost @ y < 0)


@pytest.mark.parametrize("seed", range(0, 3000, 7))
def test_every_case_status_is_proved_by_its_construction(seed):
    for case in [*lp_cases(seed), *qp_cases(seed)]:
        assert _proves_its_status(case.data), case.kind
    kinds = {case.kind: case.data["status"] for case in [*lp_cases(seed), *qp_cases(seed)]}
    assert kinds["an infeasible LP"] == "infeasible" and kinds["an unbounded LP"] == "unbounded"


@pytest.mark.parametrize("seed", range(8))
def test_the_model_answers_pass_on_many_seeds(seed):
    namespace = answer_namespace(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb")
    for check in (SOLVE_LP, SOLVE_QP):
        verdict = verdict_of(check, namespace[check.function], 5000 + seed)
        assert verdict.passed, verdict.reason
