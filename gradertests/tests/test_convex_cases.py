"""The 01 checks expect what each case was built to be, never what a solver said about it."""

from __future__ import annotations

import numpy as np
import pytest

from gradertests.convex_optimization import SOLVE_LP, SOLVE_QP, lp_cases, qp_cases
from gradertests.course import REPO_ROOT
from gradertests.harness import verdict_of
from gradertests.submissions import answer_namespace

ASSIGNMENT = "01_convex_optimization"


def _proves_its_status(data) -> bool:
    """Whether the case's certificate proves its expected status (optimal cases have none)."""
    y = data["certificate"]
    if data["status"] == "infeasible":  # y >= 0, A^T y = 0, b^T y < 0
        return bool(np.all(y >= 0) and np.allclose(data["A"].T @ y, 0, atol=1e-12)) and bool(
            data["b"] @ y < 0
        )
    cost = data.get("c", data.get("q"))
    if data["status"] == "unbounded":  # a ray of the feasible set (x = 0 feasible) going down
        feasible = data["A"] is None or bool(np.all(data["b"] >= 0) and np.all(data["A"] @ y <= 0))
        flat = "Q" not in data or bool(np.allclose(data["Q"] @ y, 0, atol=1e-10))
        return feasible and flat and bool(cost @ y < 0)
    return y is None and data["status"] == "optimal" and np.isfinite(data["value"])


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
