import logging
import sys
import warnings

import cvxpy as cp
import numpy as np
import pytest

from graspkit.checks import assert_close, assert_feasible, assert_raises, assert_shape, quiet


def test_quiet_holds_back_print_warnings_logs_and_solver_output(capfd):
    with quiet(prints=False) as held:
        print("to stdout")
        print("to stderr", file=sys.stderr)
        warnings.warn("a warning", stacklevel=1)
        logging.getLogger("somebody").error("a log record")
        x = cp.Variable()
        cp.Problem(cp.Minimize(x), [x >= 1]).solve(verbose=True)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert "to stdout" in held.getvalue() and "to stderr" in held.getvalue()
    assert logging.root.manager.disable == logging.NOTSET


def test_quiet_shows_the_students_own_prints_after_the_block(capfd):
    with quiet():
        print("my own print")
        print("to stderr", file=sys.stderr)
        warnings.warn("a warning", stacklevel=1)
    out, err = capfd.readouterr()
    assert out == "my own print\n" and err == ""


def test_quiet_restores_output_after_an_exception(capfd):
    with pytest.raises(RuntimeError), quiet():
        raise RuntimeError("boom")
    print("visible again")
    assert "visible again" in capfd.readouterr().out


def test_assert_shape_names_what_it_wanted():
    with pytest.raises(
        AssertionError, match=r"shape: f\(\.\.\.\) should have shape \(3,\), got \(3, 1\)"
    ):
        assert_shape(np.zeros((3, 1)), (3,), name="f(...)")
    with pytest.raises(AssertionError, match="type: x should be an array of numbers, got NoneType"):
        assert_shape(None, (3,))
    with pytest.raises(AssertionError, match="finite: x holds NaN"):
        assert_shape([np.nan], (1,))


def test_assert_close_is_relative_and_names_the_property():
    assert_close(1000.001, 1000.0, name="value")
    with pytest.raises(AssertionError, match="objective: off by"):
        assert_close(1.1, 1.0, name="objective")
    with pytest.raises(AssertionError, match="objective: should have shape"):
        assert_close([1.0, 2.0], [1.0], name="objective")
    with pytest.raises(AssertionError, match="off by"):
        assert_close(np.nan, 1.0)


def test_assert_feasible_reports_the_violated_row():
    A, b, D, e = np.eye(2), np.ones(2), np.array([[1.0, -1.0]]), np.zeros(1)
    assert_feasible([0.5, 0.5], A, b, D, e)
    with pytest.raises(AssertionError, match=r"A x <= b by 1 in row 1"):
        assert_feasible([0.0, 2.0], A, b)
    with pytest.raises(AssertionError, match=r"D x = e by 0.5 in row 0"):
        assert_feasible([0.5, 0.0], A, b, D, e)


def test_assert_raises_checks_type_and_message():
    def fails():
        raise ValueError("problem status is 'infeasible'")

    assert_raises(ValueError, fails, match="INFEASIBLE")
    with pytest.raises(AssertionError, match="does not mention 'unbounded'"):
        assert_raises(ValueError, fails, match="unbounded")
    with pytest.raises(AssertionError, match="should raise ValueError, but it returned 1"):
        assert_raises(ValueError, lambda: 1)
    with pytest.raises(KeyError):
        assert_raises(ValueError, {}.__getitem__, "missing")
