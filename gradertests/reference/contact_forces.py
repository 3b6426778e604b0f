"""Reference computations of assignment 05_contact_forces, for the judges only.

Soft-finger grasp maps written out from ``hat`` and ``R`` (independent of the 03
reference), the primitive wrenches of the pyramids, the optimal value of the
minimum-norm contact-force QP (solved over the pyramid weights, not over ``f``, so it is
an independent formulation, with Clarabel), pyramid membership by non-negative least
squares, the two margins that say how clearly a grasp is or is not in force closure (both
LPs solved with scipy's HiGHS, not cvxpy), the verdict they make clear (the rank of the
primitive wrenches ``W``, not of ``G``, so frictionless and torsionless contacts are
judged right), and the condition of the two-soft-finger theorem with exact cones.

Solvers are named on purpose: Clarabel (an interior-point method that solves to 1e-8)
for the QP, HiGHS (simplex) for the LPs; ``python -m gradertests.bench.contact_solvers``
measures that they never fail on random problems.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from scipy.linalg import block_diag
from scipy.optimize import linprog, nnls

from gradertests.reference.friction_cones import soft_finger_edges
from graspkit.spatial import hat

__all__ = [
    "SOFT_FINGER_BASIS",
    "contact_grasp_map",
    "grasp_map",
    "primitive_wrenches",
    "ForceOptimum",
    "min_norm_optimum",
    "pyramid_residual",
    "closure_margin",
    "separation_margin",
    "CLEAR_MARGIN",
    "clear_closure",
    "line_angles",
    "two_finger_closure",
]

SOFT_FINGER_BASIS = np.eye(6)[:, [0, 1, 2, 5]]
"""``B = [e1 e2 e3 e6]``: a soft finger transmits a force and a moment about its normal."""


def contact_grasp_map(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``G_i = [[R, 0], [hat(p) R, R]] B`` of a soft finger at the contact frame ``(R, p)``."""
    R, p = np.asarray(R, dtype=float), np.asarray(p, dtype=float)
    wrench_map = np.block([[R, np.zeros((3, 3))], [hat(p) @ R, R]])
    return wrench_map @ SOFT_FINGER_BASIS


def grasp_map(frames: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """``G = [G_1 ... G_k]`` (6 x 4k) of soft fingers at the contact frames ``(R, p)``."""
    return np.hstack([contact_grasp_map(R, p) for R, p in frames])


def primitive_wrenches(G: np.ndarray, mu: float, gamma: float, n: int) -> np.ndarray:
    """The 6 x 2nk wrenches ``G_i F`` of every pyramid edge of every contact."""
    k = G.shape[1] // 4
    return G @ block_diag(*[soft_finger_edges(mu, gamma, n)] * k)


@dataclass(frozen=True)
class ForceOptimum:
    """The minimum of ``|f|^2`` over balancing forces in the pyramids: status, value, point."""

    status: str
    value: float
    f: np.ndarray | None


def min_norm_optimum(G, w, mu: float, gamma: float, n: int) -> ForceOptimum:
    """Solve ``min |F_bar a|^2 s.t. G F_bar a = -w, a >= 0`` (the weights as the variables).

    Feasibility is decided first, by an LP solved with HiGHS (simplex: an infeasible
    problem is reported infeasible, never "inaccurate"); only a feasible problem goes to
    Clarabel for the QP. The status is ``"optimal"`` or ``"infeasible"``; anything else
    means the reference itself failed, which the bench counts. The weights need not be
    unique, but the optimal value and ``f = F_bar a`` are.
    """
    G, w = np.asarray(G, dtype=float), np.asarray(w, dtype=float)
    k = G.shape[1] // 4
    F_bar = block_diag(*[soft_finger_edges(mu, gamma, n)] * k)
    balance = G @ F_bar
    phase_one = linprog(
        np.zeros(F_bar.shape[1]), A_eq=balance, b_eq=-w, bounds=(0, None), method="highs"
    )
    if phase_one.status == 2:
        return ForceOptimum(cp.INFEASIBLE, float("nan"), None)
    if phase_one.status != 0:
        return ForceOptimum(cp.SOLVER_ERROR, float("nan"), None)
    weights = cp.Variable(F_bar.shape[1], nonneg=True)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(F_bar @ weights)), [balance @ weights == -w])
    try:
        problem.solve(solver=cp.CLARABEL)  # named for its accuracy: this is the grader's solve
    except cp.error.SolverError:
        return ForceOptimum(cp.SOLVER_ERROR, float("nan"), None)
    if problem.status != cp.OPTIMAL:
        return ForceOptimum(problem.status, float("nan"), None)
    f = F_bar @ weights.value
    return ForceOptimum(problem.status, float(f @ f), f)


def pyramid_residual(f_i: np.ndarray, mu: float, gamma: float, n: int) -> float:
    """Distance from ``f_i`` to the soft-finger pyramid (0 when ``f_i = F a`` with ``a >= 0``)."""
    return float(nnls(soft_finger_edges(mu, gamma, n), np.asarray(f_i, dtype=float))[1])


def closure_margin(W: np.ndarray) -> float:
    """``m t*`` of ``max t s.t. W a = 0, a >= t, sum a <= 1`` for the m columns of ``W``.

    It is the smallest weight of the best internal force divided by the mean weight:
    positive exactly when some internal force has every weight strictly positive, at most 1.
    """
    rows, m = W.shape
    result = linprog(
        c=np.r_[np.zeros(m), -1.0],
        A_ub=np.vstack([np.hstack([-np.eye(m), np.ones((m, 1))]), np.r_[np.ones(m), 0.0]]),
        b_ub=np.r_[np.zeros(m), 1.0],
        A_eq=np.hstack([W, np.zeros((rows, 1))]),
        b_eq=np.zeros(rows),
        bounds=[(None, None)] * (m + 1),
        method="highs",
    )
    return float(-result.fun * m) if result.status == 0 else float("nan")


def separation_margin(W: np.ndarray) -> float:
    """``max s s.t. y . w_j / |w_j| >= s for every column, |y|_inf <= 1``.

    Positive exactly when a hyperplane through the origin has every primitive wrench
    strictly on one side: then no non-zero internal force exists and the grasp is
    clearly not in force closure.
    """
    rows, m = W.shape
    unit = W / np.linalg.norm(W, axis=0)
    result = linprog(
        c=np.r_[np.zeros(rows), -1.0],
        A_ub=np.hstack([-unit.T, np.ones((m, 1))]),
        b_ub=np.zeros(m),
        bounds=[(-1.0, 1.0)] * rows + [(None, 1.0)],
        method="highs",
    )
    return float(-result.fun) if result.status == 0 else float("nan")


CLEAR_MARGIN = 1e-2
"""A closure or separation margin at least this large makes a force-closure verdict clear."""


def clear_closure(G: np.ndarray, mu: float, gamma: float, n: int) -> bool | None:
    """True or False when the grasp is clearly (not) in force closure, None when unclear.

    The primitive wrenches ``W = G blockdiag(F, ..., F)`` decide, not ``G``: with
    ``mu = 0`` or ``gamma = 0`` a pyramid is flat (rank 2 or 3, not 4), so ``rank W`` can
    be below 6 although ``rank G = 6``. Clear means: ``W`` exactly rank-deficient, or well
    conditioned with a closure margin of at least :data:`CLEAR_MARGIN`, or a separation
    margin of at least that.
    """
    W = primitive_wrenches(G, mu, gamma, n)
    singular = np.linalg.svd(W, compute_uv=False)
    if singular[-1] < 1e-10 * singular[0]:
        return False  # the primitive wrenches miss a direction: no force closure
    if singular[-1] >= 1e-3 * singular[0] and closure_margin(W) >= CLEAR_MARGIN:
        return True
    if separation_margin(W) >= CLEAR_MARGIN:
        return False
    return None


def _angle(direction: np.ndarray, normal: np.ndarray) -> float:
    cosine = direction @ normal / (np.linalg.norm(direction) * np.linalg.norm(normal))
    return float(np.arccos(np.clip(cosine, -1.0, 1.0)))


def line_angles(p1, z1, p2, z2) -> tuple[float, float]:
    """The angles between each inward normal and the line towards the other contact."""
    p1, z1, p2, z2 = (np.asarray(v, dtype=float) for v in (p1, z1, p2, z2))
    return _angle(p2 - p1, z1), _angle(p1 - p2, z2)


def two_finger_closure(p1, z1, p2, z2, mu: float) -> bool:
    """The condition of MLS Theorem 5.7: the segment strictly inside both exact cones.

    Finger 1 pushes along ``p2 - p1``, finger 2 along ``p1 - p2``. The condition is
    sufficient for force closure of two soft fingers (``gamma > 0``), and necessary when
    the normals and the segment are coplanar; with skew normals torsion can close a
    grasp it rejects. This is what ``two_soft_finger_force_closure`` is asked to apply.
    """
    return all(angle < np.arctan(mu) for angle in line_angles(p1, z1, p2, z2))
