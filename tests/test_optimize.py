"""solve_problem: verified optima, statuses proved by certificates, solvers chosen by class."""

import cvxpy as cp
import numpy as np
import pytest

from graspkit.certificates import (
    StandardQP,
    classify_qp,
    is_farkas_certificate,
    is_feasible_point,
    is_ray,
)
from graspkit.optimize import FEASIBILITY_TOL, SolveError, max_violation, solve_problem, solvers_for
from graspkit.problems import infeasible_lp, random_lp, random_qp, unbounded_lp


def lp_problem(c, A=None, b=None, D=None, e=None):
    x = cp.Variable(len(c))
    constraints = [] if A is None else [A @ x <= b]
    constraints += [] if D is None else [D @ x == e]
    return x, cp.Problem(cp.Minimize(c @ x), constraints)


def status_of(problem, **options):
    try:
        solve_problem(problem, **options)
    except SolveError as error:
        return error.status
    return "optimal"


def test_optimal_value_is_returned_and_the_variable_holds_the_point():
    x = cp.Variable(2)
    value = solve_problem(cp.Problem(cp.Minimize(cp.sum(x)), [x >= 1]))
    assert value == pytest.approx(2.0)
    assert x.value == pytest.approx([1.0, 1.0])


@pytest.mark.parametrize(
    ("constraints", "status"),
    [(lambda x: [x >= 1, x <= 0], "infeasible"), (lambda x: [x <= 0], "unbounded")],
)
def test_non_optimal_status_is_a_value_error_naming_it(constraints, status):
    x = cp.Variable()
    with pytest.raises(ValueError, match=f"problem status is '{status}'") as error:
        solve_problem(cp.Problem(cp.Minimize(x), constraints(x)))
    assert isinstance(error.value, SolveError) and error.value.status == status


def test_inconsistent_equalities_are_infeasible_for_every_cost():
    # cvxpy's default solver (Clarabel) calls some of these optimal at x ~ 1e23,
    # others unbounded; x1 + x2 = 0 and x1 + x2 = 1 have no solution at all.
    rng = np.random.default_rng(12)
    for _ in range(100):
        _, problem = lp_problem(rng.normal(size=2), D=np.ones((2, 2)), e=np.array([0.0, 1.0]))
        assert status_of(problem) == "infeasible"


@pytest.mark.parametrize("seed", [*range(40), 117])
def test_generated_infeasible_and_unbounded_lps_are_told_apart(seed):
    bad = infeasible_lp(n=3, rng=seed)
    assert status_of(lp_problem(bad.c, bad.A, bad.b)[1]) == "infeasible"
    ray = unbounded_lp(n=3, rng=seed)
    assert status_of(lp_problem(ray.c, ray.A, ray.b)[1]) == "unbounded"


@pytest.mark.parametrize("seed", range(40))
def test_equality_only_lps_are_optimal_or_unbounded_by_the_cost(seed):
    rng = np.random.default_rng(seed)
    D, x0 = rng.normal(size=(2, 4)), rng.normal(size=4)
    in_row_space = D.T @ rng.normal(size=2)  # constant on the affine set: every point optimal
    x, bounded = lp_problem(in_row_space, D=D, e=D @ x0)
    assert solve_problem(bounded) == pytest.approx(in_row_space @ x0, abs=1e-7)
    assert np.allclose(D @ x.value, D @ x0, atol=1e-7)
    null_direction = np.linalg.svd(D)[2][-1]
    assert status_of(lp_problem(in_row_space + null_direction, D=D, e=D @ x0)[1]) == "unbounded"


@pytest.mark.parametrize("seed", range(20))
def test_generated_lps_and_qps_reach_their_known_optimum(seed):
    lp = random_lp(n=4, m_ineq=7, m_eq=1, rng=seed)
    x, problem = lp_problem(lp.c, lp.A, lp.b, lp.D, lp.e)
    assert solve_problem(problem) == pytest.approx(lp.value, abs=1e-7)
    assert np.allclose(x.value, lp.x_opt, atol=1e-6)
    qp = random_qp(n=4, m_ineq=5, m_eq=1, n_active=2, rng=seed)
    y = cp.Variable(4)
    objective = cp.quad_form(y, qp.Q) + qp.q @ y
    problem = cp.Problem(cp.Minimize(objective), [qp.A @ y <= qp.b, qp.D @ y == qp.e])
    assert solve_problem(problem) == pytest.approx(qp.value, abs=1e-6)
    assert np.allclose(y.value, qp.x_opt, atol=1e-5)


def test_qps_without_an_optimum_are_named_right():
    x = cp.Variable(3)
    M = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    singular = cp.quad_form(x, cp.psd_wrap(M @ M.T))
    assert status_of(cp.Problem(cp.Minimize(singular - x[2]))) == "unbounded"
    assert status_of(cp.Problem(cp.Minimize(singular + x[0]))) == "optimal"
    bad = infeasible_lp(n=3, rng=5)
    assert status_of(cp.Problem(cp.Minimize(cp.sum_squares(x)), [bad.A @ x <= bad.b])) == (
        "infeasible"
    )


def test_an_inaccurate_first_solver_is_checked_and_replaced():
    lp = random_lp(n=4, m_ineq=7, m_eq=1, rng=3)
    x, problem = lp_problem(lp.c, lp.A, lp.b, lp.D, lp.e)
    # SCS stopped after a few iterations reports an inaccurate point or an iteration limit;
    # either way the answer must come from a solve whose point checks out.
    value = solve_problem(problem, solver=cp.SCS, max_iters=5)
    assert value == pytest.approx(lp.value, abs=1e-7)
    assert max_violation(problem) <= FEASIBILITY_TOL


def test_a_coarse_optimum_that_violates_the_constraints_is_not_returned():
    lp = random_lp(n=4, m_ineq=7, m_eq=1, rng=4)
    x, problem = lp_problem(lp.c, lp.A, lp.b, lp.D, lp.e)
    problem.solve(solver=cp.SCS, eps_abs=1e-2, eps_rel=1e-2)
    assert problem.status == "optimal" and max_violation(problem) > FEASIBILITY_TOL
    solve_problem(problem, solver=cp.SCS, eps_abs=1e-2, eps_rel=1e-2)
    assert max_violation(problem) <= FEASIBILITY_TOL and np.allclose(x.value, lp.x_opt, atol=1e-6)


def test_other_cone_programs_are_solved_and_checked():
    x = cp.Variable(2)
    value = solve_problem(cp.Problem(cp.Minimize(cp.norm(x)), [x >= 1]))
    assert value == pytest.approx(np.sqrt(2), abs=1e-7)
    assert status_of(cp.Problem(cp.Minimize(cp.norm(x)), [cp.norm(x) <= 1, x >= 1])) == (
        "infeasible"
    )


def test_solvers_are_chosen_by_problem_class():
    x = cp.Variable(2)
    assert solvers_for(cp.Problem(cp.Minimize(cp.sum(x)), [x >= 0]))[0] == "HIGHS"
    assert solvers_for(cp.Problem(cp.Minimize(cp.sum_squares(x)), [x >= 0]))[0] == "CLARABEL"
    assert solvers_for(cp.Problem(cp.Minimize(cp.norm(x)), [x >= 0]))[0] == "CLARABEL"


def test_max_violation_is_relative_and_infinite_without_values():
    x = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(cp.sum(x)), [x <= 1, x[0] == 3])
    assert max_violation(problem) == np.inf
    x.value = np.array([1.0, 1.0])
    assert max_violation(problem) == pytest.approx(2 / 4)  # x[0] == 3 misses by 2, size 3
    x.value = np.array([3.0, 0.0])
    assert max_violation(problem) == pytest.approx(2 / 4)  # x <= 1 misses by 2, size 3


def test_certificates_are_checked_not_believed():
    # x <= 0 and -x <= -1 (x >= 1): infeasible, proved by z = (1, 1) and only by a z like it.
    qp = StandardQP(
        None,
        np.ones(1),
        np.zeros((0, 1)),
        np.zeros(0),
        np.array([[1.0], [-1.0]]),
        np.array([0.0, -1.0]),
    )
    assert is_farkas_certificate(qp, np.zeros(0), np.array([1.0, 1.0]))
    assert not is_farkas_certificate(qp, np.zeros(0), np.array([2.0, 1.0]))  # A^T z != 0
    assert not is_farkas_certificate(qp, np.zeros(0), np.array([-1.0, -1.0]))  # z < 0
    assert classify_qp(qp).status == "infeasible"
    free = StandardQP(
        None,
        np.array([1.0, 0.0]),
        np.zeros((0, 2)),
        np.zeros(0),
        np.array([[0.0, 1.0]]),
        np.ones(1),
    )
    verdict = classify_qp(free)
    assert verdict.status == "unbounded" and is_ray(free, verdict.ray)
    assert is_feasible_point(free, verdict.x)
    assert not is_ray(free, np.array([1.0, 0.0]))  # uphill


def test_solver_options_pass_through(capfd):
    x = cp.Variable()
    solve_problem(cp.Problem(cp.Minimize(x), [x >= 1]), verbose=True)
    out, err = capfd.readouterr()
    assert "CVXPY" in out + err


def test_a_named_solver_is_used_first():
    x = cp.Variable()
    problem = cp.Problem(cp.Minimize(x), [x >= 1])
    solve_problem(problem, solver=cp.CLARABEL)
    assert problem.solver_stats.solver_name == "CLARABEL"
    with pytest.raises(SolveError, match="solver 'NO_SUCH_SOLVER' is not installed"):
        solve_problem(problem, solver="NO_SUCH_SOLVER")


def test_not_a_problem_is_a_type_error():
    with pytest.raises(TypeError, match="problem: expected a cvxpy.Problem, got int"):
        solve_problem(3)


def test_integer_problems_are_not_judged_by_their_relaxation():
    x = cp.Variable(2, integer=True)
    # The relaxation is feasible (x = 0.6); no integer point lies in [0.5, 0.7].
    assert status_of(cp.Problem(cp.Minimize(cp.sum(x)), [x >= 0.5, x <= 0.7])) == "infeasible"
    assert solve_problem(cp.Problem(cp.Minimize(cp.sum(x)), [x >= 0.5, x <= 1.7])) == 2.0
