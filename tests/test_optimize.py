import cvxpy as cp
import pytest

from graspkit.optimize import SolveError, solve_problem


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


def test_solver_options_pass_through(capfd):
    x = cp.Variable()
    solve_problem(cp.Problem(cp.Minimize(x), [x >= 1]), verbose=True)
    out, err = capfd.readouterr()
    assert "CVXPY" in out + err


def test_not_a_problem_is_a_type_error():
    with pytest.raises(TypeError, match="problem: expected a cvxpy.Problem, got int"):
        solve_problem(3)
