import numpy as np
import pytest

from gradertests.reference.convex_optimization import lp_optimum, qp_optimum
from graspkit.problems import (
    as_rng,
    infeasible_lp,
    random_linear_system,
    random_lp,
    random_qp,
    unbounded_lp,
)

SEEDS = range(6)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_lp_optimum_is_the_one_a_solver_finds(seed):
    lp = random_lp(n=4, m_ineq=7, m_eq=1, rng=seed)
    reference = lp_optimum(lp.c, lp.A, lp.b, lp.D, lp.e)
    assert reference.status == "optimal"
    assert np.isclose(reference.value, lp.value, atol=1e-6)
    assert np.allclose(reference.x, lp.x_opt, atol=1e-5)  # the vertex optimum is unique


@pytest.mark.parametrize("seed", SEEDS)
def test_random_qp_optimum_is_the_one_a_solver_finds(seed):
    qp = random_qp(n=4, m_ineq=5, m_eq=1, n_active=2, rng=seed)
    reference = qp_optimum(qp.Q, qp.q, qp.A, qp.b, qp.D, qp.e)
    assert reference.status == "optimal"
    assert np.isclose(reference.value, qp.value, atol=1e-6)
    assert np.allclose(reference.x, qp.x_opt, atol=1e-5)


@pytest.mark.parametrize("seed", SEEDS)
def test_infeasible_and_unbounded_lps_are_what_they_say(seed):
    bad = infeasible_lp(n=3, rng=seed)
    assert lp_optimum(bad.c, bad.A, bad.b).status == "infeasible"
    ray = unbounded_lp(n=3, rng=seed)
    assert lp_optimum(ray.c, ray.A, ray.b).status == "unbounded"


@pytest.mark.parametrize("seed", SEEDS)
def test_linear_systems_have_the_asked_rank_and_consistency(seed):
    system = random_linear_system(4, 6, rank=2, rng=seed)
    assert np.linalg.matrix_rank(system.A) == 2
    x = np.linalg.pinv(system.A) @ system.b
    assert np.allclose(system.A @ x, system.b)
    broken = random_linear_system(4, 3, rank=2, consistent=False, rng=seed)
    x = np.linalg.pinv(broken.A) @ broken.b
    assert np.linalg.norm(broken.A @ x - broken.b) > 0.1


def test_same_seed_same_problem_and_generators_pass_through():
    assert np.array_equal(random_lp(rng=3).c, random_lp(rng=3).c)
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
