"""Every generator keeps its promise, proved by the certificate it returns, not by a solver."""

import numpy as np
import pytest

from graspkit.problems import (
    as_rng,
    infeasible_lp,
    random_linear_system,
    random_lp,
    random_qp,
    unbounded_lp,
)

SEEDS = range(50)
TOL = 1e-9


def assert_unique_kkt_point(program, gradient):
    """KKT at x_opt with strict complementarity and independent active rows: a unique optimum."""
    x, A, b, D, e = program.x_opt, program.A, program.b, program.D, program.e
    n = x.size
    active_rows = []
    residual = gradient.copy()
    if A is not None:
        slack = b - A @ x
        assert np.all(slack >= -TOL), "x_opt is feasible"
        assert np.all(program.lam >= 0), "multipliers of A x <= b are non-negative"
        assert np.all(program.lam * slack <= TOL), "complementary slackness"
        residual += A.T @ program.lam
        active_rows.append(A[program.lam > 0])
        assert np.all(slack[program.lam == 0] >= 0.5), "inactive rows are strictly slack"
    if D is not None:
        assert np.allclose(D @ x, e, atol=TOL), "x_opt satisfies D x = e"
        residual += D.T @ program.nu
        active_rows.append(D)
    assert np.allclose(residual, 0, atol=1e-9), "stationarity of the Lagrangian"
    return np.vstack(active_rows) if active_rows else np.zeros((0, n))


@pytest.mark.parametrize("seed", SEEDS)
def test_random_lp_has_a_unique_vertex_optimum_with_the_stated_value(seed):
    lp = random_lp(n=4, m_ineq=7, m_eq=1, rng=seed)
    active = assert_unique_kkt_point(lp, lp.c.copy())
    # n independent active constraints with positive multipliers: x_opt is the only optimum.
    assert active.shape[0] == 4 and np.linalg.matrix_rank(active) == 4
    assert lp.value == pytest.approx(lp.c @ lp.x_opt, abs=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_qp_is_strictly_convex_with_a_kkt_optimum(seed):
    qp = random_qp(n=4, m_ineq=5, m_eq=1, n_active=2, rng=seed)
    assert np.allclose(qp.Q, qp.Q.T) and np.min(np.linalg.eigvalsh(qp.Q)) > 0
    assert_unique_kkt_point(qp, 2 * qp.Q @ qp.x_opt + qp.q)  # Q > 0: KKT point is unique
    assert qp.value == pytest.approx(qp.objective(qp.x_opt), abs=1e-12)


@pytest.mark.parametrize("seed", [*SEEDS, 117])
def test_infeasible_lp_has_a_farkas_certificate_and_a_feasible_dual(seed):
    lp = infeasible_lp(n=3, rng=seed)
    y = lp.farkas
    assert np.all(y >= 0) and np.allclose(lp.A.T @ y, 0, atol=TOL) and lp.b @ y < 0
    # Dual max -b^T lam s.t. A^T lam = -c, lam >= 0: feasible at lam, and lam + t y
    # stays feasible while -b^T (lam + t y) grows, so the dual is unbounded.
    assert np.all(lp.lam >= 0) and np.allclose(lp.A.T @ lp.lam + lp.c, 0, atol=TOL)
    assert lp.value == np.inf and np.all(np.isnan(lp.x_opt))


@pytest.mark.parametrize("seed", SEEDS)
def test_unbounded_lp_is_feasible_with_a_descent_ray(seed):
    lp = unbounded_lp(n=3, rng=seed)
    assert np.all(lp.A @ lp.x_feasible <= lp.b)
    assert np.all(lp.A @ lp.ray <= 0) and lp.c @ lp.ray < 0
    t = 1e6  # far along the ray: still feasible, and the objective is far below
    assert np.all(lp.A @ (lp.x_feasible + t * lp.ray) <= lp.b)
    assert lp.c @ (lp.x_feasible + t * lp.ray) < -1e5
    assert lp.value == -np.inf


@pytest.mark.parametrize("seed", SEEDS)
def test_linear_systems_have_the_asked_rank_and_consistency(seed):
    system = random_linear_system(4, 6, rank=2, rng=seed)
    assert np.linalg.matrix_rank(system.A) == 2
    x = np.linalg.pinv(system.A) @ system.b
    assert np.allclose(system.A @ x, system.b)
    broken = random_linear_system(4, 3, rank=2, consistent=False, rng=seed)
    # A left null vector y (y^T A = 0) with y^T b != 0 proves that A x = b has no solution.
    U = np.linalg.svd(broken.A)[0]
    y = U[:, 2:] @ (U[:, 2:].T @ broken.b)  # b's part in the left null space of A
    assert np.allclose(y @ broken.A, 0, atol=TOL) and y @ broken.b > 0.1


def test_same_seed_same_problem_and_generators_pass_through():
    assert np.array_equal(random_lp(rng=3).c, random_lp(rng=3).c)
    assert np.array_equal(infeasible_lp(rng=3).c, infeasible_lp(rng=3).c)
    rng = np.random.default_rng(0)
    assert as_rng(rng) is rng


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="m_eq: expected fewer equalities"):
        random_lp(n=2, m_eq=2)
    with pytest.raises(ValueError, match="rank: expected at most"):
        random_linear_system(2, 3, rank=3)
    with pytest.raises(ValueError, match="consistent: a system of full row rank"):
        random_linear_system(2, 3, consistent=False)
    with pytest.raises(TypeError, match="rng: expected a numpy Generator"):
        random_lp(rng="seed")
    with pytest.raises(ValueError, match="n_active: expected at most"):
        random_qp(n=2, m_ineq=1, m_eq=1, n_active=2)
