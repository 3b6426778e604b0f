"""Seeded random problems with known answers: LPs, QPs and linear systems.

Each generator builds its problem backwards from a certificate of what it is: the
optimality (KKT) conditions for a problem with an optimum, a Farkas vector for an
infeasible one, a feasible point and a ray for an unbounded one. So the answer is
known by construction, the certificate comes with the problem (see
:class:`ConvexProgram`), and a test can check it without solving anything. The
generators do not solve problems; they make them.

Every generator takes ``rng``: a ``numpy.random.Generator``, a seed, or ``None``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspkit.validation import as_positive_int

__all__ = [
    "ConvexProgram",
    "LinearSystem",
    "as_rng",
    "random_lp",
    "random_qp",
    "random_linear_system",
    "infeasible_lp",
    "unbounded_lp",
]


@dataclass(frozen=True)
class ConvexProgram:
    """An LP (``Q is None``) or QP ``min x^T Q x + q^T x s.t. A x <= b, D x = e``.

    For an LP the linear term is ``c``; for a QP it is ``q``. ``x_opt`` is the
    unique optimal point and ``value`` the optimal value, both known by construction
    (NaN and +-inf for a problem without an optimum).

    The certificates that prove what the problem is, each checkable with a matrix
    product (see ``tests/test_problems.py``):

    - ``lam`` (``>= 0``) and ``nu``: multipliers of ``A x <= b`` and ``D x = e``
      with ``2 Q x_opt + q + A^T lam + D^T nu = 0`` (``Q`` term absent for an LP)
      and ``lam_i > 0`` only on rows tight at ``x_opt``: the KKT conditions. For
      :func:`infeasible_lp`, ``c + A^T lam = 0``: a feasible point of the dual LP.
    - ``farkas`` (``>= 0``): ``A^T farkas = 0`` and ``b^T farkas < 0``, so no ``x``
      has ``A x <= b`` (:func:`infeasible_lp`).
    - ``ray`` and ``x_feasible``: ``A x_feasible <= b``, ``A ray <= 0`` and
      ``c^T ray < 0``, so ``c^T x`` decreases without bound (:func:`unbounded_lp`).
    """

    q: np.ndarray
    A: np.ndarray | None
    b: np.ndarray | None
    D: np.ndarray | None
    e: np.ndarray | None
    x_opt: np.ndarray
    value: float
    Q: np.ndarray | None = None
    lam: np.ndarray | None = None
    nu: np.ndarray | None = None
    farkas: np.ndarray | None = None
    ray: np.ndarray | None = None
    x_feasible: np.ndarray | None = None

    @property
    def c(self) -> np.ndarray:
        """The linear cost, named as in an LP."""
        return self.q

    def objective(self, x: np.ndarray) -> float:
        """Evaluate the objective at ``x``."""
        x = np.asarray(x, dtype=float)
        quadratic = 0.0 if self.Q is None else float(x @ self.Q @ x)
        return quadratic + float(self.q @ x)


@dataclass(frozen=True)
class LinearSystem:
    """A linear system ``A x = b``; ``consistent`` says whether it has a solution."""

    A: np.ndarray
    b: np.ndarray
    rank: int
    consistent: bool


def as_rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    """Return a ``numpy.random.Generator`` from a generator, a seed or ``None``.

    Examples
    --------
    >>> bool(as_rng(0).integers(10) == as_rng(0).integers(10))
    True
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, (int, np.integer)):
        return np.random.default_rng(rng)
    raise TypeError(
        f"rng: expected a numpy Generator, an int seed or None, got {type(rng).__name__}"
    )


def _kkt_constraints(n: int, m_ineq: int, m_eq: int, n_active: int, rng: np.random.Generator):
    """Constraints around a point ``x_opt`` with ``n_active`` tight inequalities.

    Returns ``(x_opt, A, b, D, e, lam, nu)`` where ``lam > 0`` on the tight rows and
    zero elsewhere, and ``nu`` is an arbitrary multiplier of the equalities.
    """
    x_opt = rng.normal(size=n)
    A = rng.normal(size=(m_ineq, n))
    slack = np.zeros(m_ineq)
    slack[n_active:] = rng.uniform(0.5, 2.0, size=m_ineq - n_active)
    b = A @ x_opt + slack
    lam = np.zeros(m_ineq)
    lam[:n_active] = rng.uniform(0.5, 2.0, size=n_active)
    D = rng.normal(size=(m_eq, n))
    e = D @ x_opt
    nu = rng.normal(size=m_eq)
    return x_opt, A, b, D, e, lam, nu


def random_lp(
    n: int = 2, m_ineq: int = 4, m_eq: int = 0, rng: np.random.Generator | int | None = None
) -> ConvexProgram:
    """A random LP ``min c^T x s.t. A x <= b, D x = e`` with a unique, known optimum.

    The optimum is a vertex: ``n - m_eq`` inequalities are tight there and carry
    positive multipliers, so no other point is optimal.

    Examples
    --------
    >>> lp = random_lp(n=3, m_ineq=6, m_eq=1, rng=0)
    >>> lp.A.shape, lp.D.shape
    ((6, 3), (1, 3))
    >>> bool(np.all(lp.A @ lp.x_opt <= lp.b + 1e-12))
    True
    """
    n = as_positive_int(n, "n")
    m_eq = as_positive_int(m_eq, "m_eq", minimum=0)
    if m_eq >= n:
        raise ValueError(f"m_eq: expected fewer equalities than variables ({n}), got {m_eq}")
    n_active = n - m_eq
    m_ineq = as_positive_int(m_ineq, "m_ineq", minimum=n_active)
    rng = as_rng(rng)
    x_opt, A, b, D, e, lam, nu = _kkt_constraints(n, m_ineq, m_eq, n_active, rng)
    c = -(A.T @ lam + D.T @ nu)
    return ConvexProgram(
        q=c,
        A=A,
        b=b,
        D=D if m_eq else None,
        e=e if m_eq else None,
        x_opt=x_opt,
        value=float(c @ x_opt),
        lam=lam,
        nu=nu if m_eq else None,
    )


def random_qp(
    n: int = 3,
    m_ineq: int = 4,
    m_eq: int = 1,
    n_active: int = 1,
    rng: np.random.Generator | int | None = None,
) -> ConvexProgram:
    """A random strictly convex QP ``min x^T Q x + q^T x s.t. A x <= b, D x = e``.

    ``Q`` is symmetric positive definite, so the optimum is unique; ``n_active``
    inequalities are tight at it.

    Examples
    --------
    >>> qp = random_qp(rng=1)
    >>> bool(np.allclose(qp.Q, qp.Q.T)), bool(np.all(np.linalg.eigvalsh(qp.Q) > 0))
    (True, True)
    >>> bool(np.isclose(qp.objective(qp.x_opt), qp.value))
    True
    """
    n = as_positive_int(n, "n")
    m_ineq = as_positive_int(m_ineq, "m_ineq", minimum=0)
    m_eq = as_positive_int(m_eq, "m_eq", minimum=0)
    n_active = as_positive_int(n_active, "n_active", minimum=0)
    if n_active > m_ineq or n_active + m_eq > n:
        raise ValueError(
            f"n_active: expected at most min(m_ineq, n - m_eq) = {min(m_ineq, n - m_eq)}, "
            f"got {n_active}"
        )
    rng = as_rng(rng)
    x_opt, A, b, D, e, lam, nu = _kkt_constraints(n, m_ineq, m_eq, n_active, rng)
    M = rng.normal(size=(n, n))
    Q = M @ M.T + 0.5 * np.eye(n)
    q = -(2 * Q @ x_opt + A.T @ lam + D.T @ nu)
    return ConvexProgram(
        q=q,
        A=A if m_ineq else None,
        b=b if m_ineq else None,
        D=D if m_eq else None,
        e=e if m_eq else None,
        x_opt=x_opt,
        value=float(x_opt @ Q @ x_opt + q @ x_opt),
        Q=Q,
        lam=lam if m_ineq else None,
        nu=nu if m_eq else None,
    )


def random_linear_system(
    m: int = 3,
    n: int = 5,
    rank: int | None = None,
    consistent: bool = True,
    rng: np.random.Generator | int | None = None,
) -> LinearSystem:
    """A random ``m x n`` system ``A x = b`` of a chosen rank.

    ``rank`` defaults to ``min(m, n)``. An inconsistent system (``b`` outside the
    range of ``A``) needs ``rank < m``.

    Examples
    --------
    >>> system = random_linear_system(3, 5, rank=2, rng=0)
    >>> int(np.linalg.matrix_rank(system.A))
    2
    >>> x = np.linalg.lstsq(system.A, system.b, rcond=None)[0]
    >>> bool(np.allclose(system.A @ x, system.b))
    True
    """
    m = as_positive_int(m, "m")
    n = as_positive_int(n, "n")
    rank = min(m, n) if rank is None else as_positive_int(rank, "rank")
    if rank > min(m, n):
        raise ValueError(f"rank: expected at most min(m, n) = {min(m, n)}, got {rank}")
    if not consistent and rank == m:
        raise ValueError(f"consistent: a system of full row rank {m} is always consistent")
    rng = as_rng(rng)
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    singular_values = rng.uniform(0.5, 3.0, size=rank)
    A = U[:, :rank] @ np.diag(singular_values) @ V[:, :rank].T
    b = A @ rng.normal(size=n)
    if not consistent:
        b = b + U[:, rank] * rng.uniform(0.5, 2.0)
    return LinearSystem(A=A, b=b, rank=rank, consistent=consistent)


def infeasible_lp(n: int = 2, rng: np.random.Generator | int | None = None) -> ConvexProgram:
    """An LP whose constraints ``A x <= b`` have no solution, while its dual is feasible.

    Two of its rows ask ``a^T x <= beta`` and ``a^T x >= beta + 1``: the Farkas
    vector ``farkas = (1, 1, 0, ..., 0)`` has ``A^T farkas = 0`` and
    ``b^T farkas = -1 < 0``. The cost is ``c = -A^T lam`` for a random ``lam >= 0``,
    so the dual LP ``max -b^T lam s.t. A^T lam = -c, lam >= 0`` is feasible (and
    unbounded along ``farkas``): a clean primal infeasibility, which no correct
    solver can mistake for unboundedness. ``x_opt`` is NaN and ``value`` is ``+inf``
    (the convention for an infeasible minimum).

    Examples
    --------
    >>> lp = infeasible_lp(rng=0)
    >>> lp.value
    inf
    >>> float(lp.b @ lp.farkas), bool(np.allclose(lp.A.T @ lp.farkas, 0))
    (-1.0, True)
    >>> bool(np.all(lp.lam >= 0) and np.allclose(lp.c + lp.A.T @ lp.lam, 0))
    True
    """
    n = as_positive_int(n, "n")
    rng = as_rng(rng)
    a = rng.normal(size=n)
    beta = rng.normal()
    extra = rng.normal(size=(n, n))
    A = np.vstack([a, -a, extra])
    b = np.concatenate([[beta, -beta - 1.0], np.abs(rng.normal(size=n)) + 1.0])
    lam = rng.uniform(0.0, 1.0, size=n + 2)
    farkas = np.concatenate([[1.0, 1.0], np.zeros(n)])
    return ConvexProgram(
        q=-(A.T @ lam),
        A=A,
        b=b,
        D=None,
        e=None,
        x_opt=np.full(n, np.nan),
        value=np.inf,
        lam=lam,
        farkas=farkas,
    )


def unbounded_lp(n: int = 2, rng: np.random.Generator | int | None = None) -> ConvexProgram:
    """A feasible LP whose objective decreases without bound along a ray.

    ``x_feasible = 0`` satisfies ``A x <= b`` (``b > 0``), every row has
    ``a_i^T ray < 0`` and ``c^T ray = -1``, so ``c^T (t ray)`` goes to ``-inf``
    while ``t ray`` stays feasible. ``x_opt`` is NaN and ``value`` is ``-inf``.

    Examples
    --------
    >>> lp = unbounded_lp(rng=0)
    >>> lp.value
    -inf
    >>> bool(np.all(lp.A @ lp.ray < 0)), round(float(lp.c @ lp.ray), 12)
    (True, -1.0)
    """
    n = as_positive_int(n, "n")
    rng = as_rng(rng)
    d = rng.normal(size=n)
    d /= np.linalg.norm(d)
    A = rng.normal(size=(n + 2, n))
    A -= np.outer(A @ d + rng.uniform(0.1, 1.0, size=n + 2), d)  # now A d < 0
    b = rng.uniform(0.5, 2.0, size=n + 2)
    c = -d + 0.1 * rng.normal(size=n)
    c -= (c @ d + 1.0) * d  # c^T d = -1
    return ConvexProgram(
        q=c,
        A=A,
        b=b,
        D=None,
        e=None,
        x_opt=np.full(n, np.nan),
        value=-np.inf,
        ray=d,
        x_feasible=np.zeros(n),
    )
