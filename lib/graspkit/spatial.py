"""Spatial-algebra basics: hat and vee, rotations, homogeneous transforms and the adjoint.

What lives here: ``hat``/``vee`` for 3-vectors, rotation checks and ``rotation_about``,
4 x 4 homogeneous transforms (build, split, invert, check), the adjoint ``Ad_g`` of a
transform, seeded samplers of rotations and transforms, and the named slices ``FORCE``
and ``TORQUE`` of a wrench ``F = (f, tau)``.

What does not live here: anything that moves a wrench from one frame to another, contact
bases and grasp maps. Those are what the assignments ask you to write from ``adjoint``
and ``inverse_transform``.

Conventions (see ``docs/conventions.md``): ``hat(p) @ q == cross(p, q)``; ``g_ab = (R_ab, p_ab)``
is the pose of frame B seen from frame A; twists are ``(v, omega)`` and wrenches
``(f, tau)``, linear part first as in Murray, Li and Sastry, so that
``Ad_g = [[R, hat(p) R], [0, R]]``.

Numbers and symbols
-------------------
Every function accepts numpy arrays (or anything array-like) and sympy matrices. When an
argument holds a sympy object (a ``Matrix``, a ``Symbol``, any expression, also inside a
list or an object array), the result is a sympy ``Matrix`` computed exactly: no rounding
and no simplification of the result. Float entries that are whole numbers become exact
integers on that path, so ``1.0 * r`` prints as ``r``. Otherwise the result is a float64
numpy array. Vectors come back as 1-D arrays (numbers) or 3 x 1 columns (symbols); a
symbolic vector may be given as a column or a row.

Symbolic checks reject only what sympy can prove wrong. ``R^T R - I`` and ``det R - 1`` are
simplified, and ``R`` is refused only when an entry simplifies to something provably
nonzero; a residual that is a plain number counts as nonzero only beyond ``atol``, so
float round-off among the symbols is tolerated. When sympy cannot decide (for example
entries that are free symbols) the input is accepted. The same rule applies to the
bottom row of a transform and to the skew-symmetry that ``vee`` checks. sympy itself is
imported only when symbolic input arrives.
"""

from __future__ import annotations

import numbers
import sys
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from graspkit.validation import as_float_array, as_matrix, as_vector

if TYPE_CHECKING:
    import sympy

__all__ = [
    "FORCE",
    "TORQUE",
    "DEFAULT_ATOL",
    "hat",
    "vee",
    "is_rotation",
    "check_rotation",
    "rotation_about",
    "is_transform",
    "check_transform",
    "transform_from",
    "rotation_and_translation",
    "inverse_transform",
    "adjoint",
    "random_rotation",
    "random_transform",
]

FORCE = slice(0, 3)
"""The force part ``f`` of a wrench ``F = (f, tau)`` (also the ``v`` part of a twist)."""

TORQUE = slice(3, 6)
"""The torque part ``tau`` of a wrench ``F = (f, tau)`` (also the ``omega`` part of a twist)."""

DEFAULT_ATOL = 1e-6
"""Absolute tolerance of the numeric checks (orthonormality, skew symmetry, bottom row)."""

_AXES = {"x": 0, "y": 1, "z": 2}
_ROTATION = "a rotation (orthonormal, det +1)"


# --- numbers or symbols ------------------------------------------------------------------


def _is_symbolic(*values: object) -> bool:
    """Return True when any value holds a sympy object; never imports sympy itself."""
    if "sympy" not in sys.modules:  # no sympy object can exist before sympy is imported
        return False
    import sympy

    return any(_holds_sympy(value, sympy) for value in values)


def _holds_sympy(value: object, sympy: Any) -> bool:
    if isinstance(value, sympy.Basic | sympy.MatrixBase):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype == object and any(_holds_sympy(v, sympy) for v in value.flat)
    if isinstance(value, list | tuple):
        return any(_holds_sympy(v, sympy) for v in value)
    return False


def _exact(entry: Any) -> Any:
    """Replace the whole-number Floats inside ``entry`` by Integers (1.0 -> 1)."""
    import sympy

    whole = {f: sympy.Integer(int(f)) for f in entry.atoms(sympy.Float) if float(f).is_integer()}
    return entry.xreplace(whole) if whole else entry


def _sym_matrix(value: object, name: str) -> sympy.Matrix:
    """Return ``value`` as a sympy Matrix of finite expressions, or raise naming ``name``."""
    import sympy

    try:
        matrix = sympy.Matrix(value.tolist() if isinstance(value, np.ndarray) else value)
    except (TypeError, ValueError, sympy.SympifyError) as exc:
        raise TypeError(
            f"{name}: expected a matrix of numbers or sympy expressions, got {type(value).__name__}"
        ) from exc
    if not all(isinstance(entry, sympy.Expr) for entry in matrix):
        raise TypeError(f"{name}: expected numbers or sympy expressions as entries")
    bad = (sympy.nan, sympy.zoo, sympy.oo, -sympy.oo)
    if any(entry.has(*bad) for entry in matrix):
        raise ValueError(f"{name}: expected finite numbers, got NaN or infinity")
    return matrix.applyfunc(_exact)


def _sym_square(value: object, name: str, size: int) -> sympy.Matrix:
    matrix = _sym_matrix(value, name)
    if matrix.shape != (size, size):
        raise ValueError(
            f"{name}: expected a matrix of shape ({size}, {size}), got shape {matrix.shape}"
        )
    return matrix


def _sym_vector(value: object, name: str, size: int) -> sympy.Matrix:
    matrix = _sym_matrix(value, name)
    if matrix.rows == 1 and matrix.cols != 1:
        matrix = matrix.T
    if matrix.shape != (size, 1):
        raise ValueError(
            f"{name}: expected a vector of length {size} (column or row), got shape {matrix.shape}"
        )
    return matrix


def _sym_scalar(value: object, name: str) -> sympy.Expr:
    import sympy

    if isinstance(value, sympy.MatrixBase | list | tuple | np.ndarray):
        raise ValueError(f"{name}: expected a scalar, got {type(value).__name__}")
    return _sym_matrix([value], name)[0]


def _is_zero(expr: sympy.Expr, atol: float) -> bool | None:
    """Decide whether ``expr`` is zero: True, False, or None when sympy cannot tell.

    A plain number (no free symbols) is zero when it is within ``atol`` of 0, so float
    round-off in symbolic input is tolerated; otherwise ``expr`` is simplified if needed.
    """
    import sympy

    if expr.is_number:
        return abs(complex(expr.evalf())) <= atol
    verdict = expr.is_zero
    return sympy.simplify(expr).is_zero if verdict is None else verdict


def _provably_nonzero(expr: sympy.Expr, atol: float) -> bool:
    return _is_zero(expr, atol) is False


def _skew(x: Any, y: Any, z: Any, symbolic: bool) -> Any:
    rows = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    if symbolic:
        import sympy

        return sympy.Matrix(rows)
    return np.array(rows, dtype=float) + 0.0  # + 0.0 turns -0.0 into 0.0 for printing


def _generator(rng: object) -> np.random.Generator:
    """Return a Generator from a Generator, a non-negative integer seed or None."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ValueError(f"rng: expected a non-negative integer seed, got {rng}")
        return np.random.default_rng(int(rng))
    raise TypeError(
        f"rng: expected a numpy Generator, an integer seed or None, got {type(rng).__name__}"
    )


# --- hat and vee -------------------------------------------------------------------------


def hat(p: ArrayLike | sympy.MatrixBase) -> np.ndarray | sympy.Matrix:
    """Return the skew-symmetric matrix ``hat(p)`` with ``hat(p) @ q == cross(p, q)``.

    Parameters
    ----------
    p : array_like or sympy.Matrix, shape (3,)
        A 3-vector.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (3, 3)
        ``[[0, -p3, p2], [p3, 0, -p1], [-p2, p1, 0]]``.

    Raises
    ------
    ValueError
        If ``p`` is not a finite 3-vector.

    Examples
    --------
    >>> hat([1, 2, 3])
    array([[ 0., -3.,  2.],
           [ 3.,  0., -1.],
           [-2.,  1.,  0.]])
    >>> import sympy
    >>> x, y, z = sympy.symbols("x y z")
    >>> hat([x, y, z])
    Matrix([
    [ 0, -z,  y],
    [ z,  0, -x],
    [-y,  x,  0]])
    """
    if _is_symbolic(p):
        return _skew(*_sym_vector(p, "p", 3), symbolic=True)
    return _skew(*as_vector(p, "p", size=3), symbolic=False)


def vee(
    S: ArrayLike | sympy.MatrixBase, *, atol: float = DEFAULT_ATOL
) -> np.ndarray | sympy.Matrix:
    """Return the 3-vector ``p`` with ``hat(p) == S``; the inverse of :func:`hat`.

    Parameters
    ----------
    S : array_like or sympy.Matrix, shape (3, 3)
        A skew-symmetric matrix.
    atol : float, optional
        Largest accepted ``|S + S^T|`` entry; on symbolic input it applies to the
        residuals that are plain numbers.

    Returns
    -------
    numpy.ndarray, shape (3,), or sympy.Matrix, shape (3, 1)
        ``(S[2, 1], S[0, 2], S[1, 0])``.

    Raises
    ------
    ValueError
        If ``S`` is not a finite 3 x 3 matrix or not skew-symmetric.

    Examples
    --------
    >>> vee([[0, -3, 2], [3, 0, -1], [-2, 1, 0]])
    array([1., 2., 3.])
    >>> vee([[0, 1, 0], [1, 0, 0], [0, 0, 0]])
    Traceback (most recent call last):
    ...
    ValueError: S: expected a skew-symmetric matrix (S^T = -S), got max |S + S^T| = 2
    """
    if _is_symbolic(S):
        import sympy

        S = _sym_square(S, "S", 3)
        if any(_provably_nonzero(entry, atol) for entry in S + S.T):
            raise ValueError("S: expected a skew-symmetric matrix (S^T = -S), got S + S^T != 0")
        return sympy.Matrix([S[2, 1], S[0, 2], S[1, 0]])
    S = as_matrix(S, "S", shape=(3, 3))
    error = float(np.max(np.abs(S + S.T)))
    if error > atol:
        raise ValueError(
            f"S: expected a skew-symmetric matrix (S^T = -S), got max |S + S^T| = {error:.3g}"
        )
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


# --- rotations ---------------------------------------------------------------------------


def _rotation_problem(R: Any, symbolic: bool, atol: float) -> str | None:
    """Say why ``R`` (already 3 x 3 and finite) is not a rotation, or return None."""
    if symbolic:
        import sympy

        not_orthonormal = any(_provably_nonzero(e, atol) for e in R.T * R - sympy.eye(3))
        det = sympy.simplify(R.det())
        if not not_orthonormal and not _provably_nonzero(det - 1, atol):
            return None
        return f"got det {det}" + (" and R^T R != I" if not_orthonormal else "")
    error = float(np.max(np.abs(R.T @ R - np.eye(3))))
    det = float(np.linalg.det(R))
    if error <= atol and det > 0:
        return None
    message = f"got det {float(np.round(det, 6)) + 0.0}"  # + 0.0 turns -0.0 into 0.0
    return message + (f" and max |R^T R - I| = {error:.3g}" if error > atol else "")


def check_rotation(
    R: ArrayLike | sympy.MatrixBase, *, name: str = "R", atol: float = DEFAULT_ATOL
) -> np.ndarray | sympy.Matrix:
    """Return ``R`` as a rotation matrix, or raise a ``ValueError`` that says why not.

    Parameters
    ----------
    R : array_like or sympy.Matrix, shape (3, 3)
        The candidate rotation.
    name : str, optional
        The argument's name, used in the error message.
    atol : float, optional
        Largest accepted ``|R^T R - I|`` entry; on symbolic input it applies to the
        residuals that are plain numbers.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (3, 3)
        A float64 copy of ``R``, or ``R`` as a sympy Matrix.

    Raises
    ------
    ValueError
        If ``R`` is not a finite 3 x 3 matrix, not orthonormal or has det -1. Symbolic
        input is refused only when sympy proves it wrong (see the module docstring).

    Examples
    --------
    >>> check_rotation(rotation_about("z", np.pi / 2)).round(6) + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    >>> check_rotation(np.diag([1, 1, -1]))
    Traceback (most recent call last):
    ...
    ValueError: R: expected a rotation (orthonormal, det +1), got det -1.0
    """
    symbolic = _is_symbolic(R)
    R = _sym_square(R, name, 3) if symbolic else as_matrix(R, name, shape=(3, 3)).copy()
    problem = _rotation_problem(R, symbolic, atol)
    if problem is not None:
        raise ValueError(f"{name}: expected {_ROTATION}, {problem}")
    return R


def is_rotation(R: object, *, atol: float = DEFAULT_ATOL) -> bool:
    """Return whether ``R`` is a 3 x 3 rotation matrix; never raises.

    Examples
    --------
    >>> is_rotation(np.eye(3)), is_rotation(-np.eye(3)), is_rotation("eye")
    (True, False, False)
    """
    try:
        check_rotation(R, atol=atol)
    except Exception:  # a predicate: any failure, whatever raised it, means "no"
        return False
    return True


def rotation_about(
    axis: str | ArrayLike | sympy.MatrixBase, angle: float | sympy.Expr
) -> np.ndarray | sympy.Matrix:
    """Return the rotation by ``angle`` (radians, right-hand rule) about ``axis``.

    Rodrigues' formula ``R = cos(a) I + sin(a) hat(k) + (1 - cos(a)) k k^T`` with the unit
    axis ``k``.

    Parameters
    ----------
    axis : {"x", "y", "z"} or array_like or sympy.Matrix, shape (3,)
        A coordinate axis by name, or a nonzero 3-vector (normalized here).
    angle : float or sympy.Expr
        The angle in radians.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (3, 3)

    Raises
    ------
    ValueError
        If ``axis`` is neither an axis name nor a nonzero finite 3-vector, or ``angle`` is
        not a finite scalar.

    Examples
    --------
    >>> rotation_about("z", np.pi / 2) @ [1, 0, 0]
    array([0., 1., 0.])
    >>> import sympy
    >>> rotation_about("x", sympy.Symbol("t"))
    Matrix([
    [1,      0,       0],
    [0, cos(t), -sin(t)],
    [0, sin(t),  cos(t)]])
    >>> rotation_about("w", 1.0)
    Traceback (most recent call last):
    ...
    ValueError: axis: expected 'x', 'y', 'z' or a 3-vector, got 'w'
    """
    if isinstance(axis, str):
        if axis not in _AXES:
            raise ValueError(f"axis: expected 'x', 'y', 'z' or a 3-vector, got {axis!r}")
        axis = np.eye(3)[_AXES[axis]]
    if _is_symbolic(axis, angle):
        return _sym_rotation_about(axis, angle)
    k = as_vector(axis, "axis", size=3)
    norm = float(np.linalg.norm(k))
    if norm == 0.0:
        raise ValueError("axis: expected a nonzero 3-vector, got norm 0.0")
    k = k / norm
    a = as_float_array(angle, "angle")
    if a.ndim != 0:
        raise ValueError(f"angle: expected a scalar, got shape {a.shape}")
    c, s = np.cos(a), np.sin(a)
    return c * np.eye(3) + s * hat(k) + (1.0 - c) * np.outer(k, k)


def _sym_rotation_about(axis: object, angle: object) -> sympy.Matrix:
    import sympy

    k = _sym_vector(axis, "axis", 3)
    norm_squared = (k.T * k)[0]
    if _is_zero(norm_squared, 0.0):
        raise ValueError("axis: expected a nonzero 3-vector, got norm 0")
    if norm_squared != 1:
        k = k / sympy.sqrt(norm_squared)
    a = _sym_scalar(angle, "angle")
    c, s = sympy.cos(a), sympy.sin(a)
    return c * sympy.eye(3) + s * hat(k) + (1 - c) * k * k.T


# --- homogeneous transforms --------------------------------------------------------------


def check_transform(
    g: ArrayLike | sympy.MatrixBase, *, name: str = "g", atol: float = DEFAULT_ATOL
) -> np.ndarray | sympy.Matrix:
    """Return ``g`` as a 4 x 4 homogeneous transform, or raise a ``ValueError`` saying why not.

    A homogeneous transform is ``[[R, p], [0, 0, 0, 1]]`` with a rotation ``R``.

    Parameters
    ----------
    g : array_like or sympy.Matrix, shape (4, 4)
        The candidate transform.
    name : str, optional
        The argument's name, used in the error message.
    atol : float, optional
        Tolerance of the numeric checks of the bottom row and of ``R``.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (4, 4)
        A float64 copy of ``g``, or ``g`` as a sympy Matrix.

    Raises
    ------
    ValueError
        If ``g`` is not a finite 4 x 4 matrix, its bottom row is not ``(0, 0, 0, 1)`` or its
        top-left block is not a rotation.

    Examples
    --------
    >>> check_transform(np.diag([1, 1, 1, 2]))
    Traceback (most recent call last):
    ...
    ValueError: g: expected a 4x4 homogeneous transform with bottom row (0, 0, 0, 1),
    got bottom row (0, 0, 0, 2)
    """
    symbolic = _is_symbolic(g)
    if symbolic:
        g = _sym_square(g, name, 4)
        bottom = list(g[3, :])
        wrong_bottom = any(
            _provably_nonzero(e - t, atol) for e, t in zip(bottom, (0, 0, 0, 1), strict=True)
        )
    else:
        g = as_matrix(g, name, shape=(4, 4)).copy()
        bottom = [f"{x:g}" for x in g[3]]
        wrong_bottom = bool(np.max(np.abs(g[3] - [0, 0, 0, 1])) > atol)
    if wrong_bottom:
        raise ValueError(
            f"{name}: expected a 4x4 homogeneous transform with bottom row (0, 0, 0, 1), "
            f"got bottom row ({', '.join(str(e) for e in bottom)})"
        )
    problem = _rotation_problem(g[:3, :3], symbolic, atol)
    if problem is not None:
        raise ValueError(
            f"{name}: expected a 4x4 homogeneous transform whose top-left block is "
            f"{_ROTATION}, {problem}"
        )
    return g


def is_transform(g: object, *, atol: float = DEFAULT_ATOL) -> bool:
    """Return whether ``g`` is a 4 x 4 homogeneous transform; never raises.

    Examples
    --------
    >>> is_transform(np.eye(4)), is_transform(np.eye(3))
    (True, False)
    """
    try:
        check_transform(g, atol=atol)
    except Exception:  # a predicate: any failure, whatever raised it, means "no"
        return False
    return True


def _assemble(R: Any, p: Any, symbolic: bool) -> Any:
    """Stack an already validated ``R`` and ``p`` into ``[[R, p], [0, 0, 0, 1]]``."""
    if symbolic:
        import sympy

        return sympy.Matrix.vstack(sympy.Matrix.hstack(R, p), sympy.Matrix([[0, 0, 0, 1]]))
    g = np.eye(4)
    g[:3, :3] = R
    g[:3, 3] = p
    return g


def transform_from(
    R: ArrayLike | sympy.MatrixBase, p: ArrayLike | sympy.MatrixBase
) -> np.ndarray | sympy.Matrix:
    """Return the homogeneous transform ``g = [[R, p], [0, 0, 0, 1]]``.

    With ``R = R_ab`` and ``p = p_ab`` the result is ``g_ab``, the pose of B seen from A:
    ``g_ab @ (q_b, 1) = (q_a, 1)``.

    Parameters
    ----------
    R : array_like or sympy.Matrix, shape (3, 3)
        A rotation (checked with :func:`check_rotation`).
    p : array_like or sympy.Matrix, shape (3,)
        A translation.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (4, 4)

    Raises
    ------
    ValueError
        If ``R`` is not a rotation or ``p`` is not a finite 3-vector.

    Examples
    --------
    >>> transform_from(np.eye(3), [1, 2, 3])
    array([[1., 0., 0., 1.],
           [0., 1., 0., 2.],
           [0., 0., 1., 3.],
           [0., 0., 0., 1.]])
    """
    if _is_symbolic(R, p):
        return _assemble(check_rotation(_sym_square(R, "R", 3)), _sym_vector(p, "p", 3), True)
    return _assemble(check_rotation(R), as_vector(p, "p", size=3), False)


def rotation_and_translation(
    g: ArrayLike | sympy.MatrixBase,
) -> tuple[np.ndarray, np.ndarray] | tuple[sympy.Matrix, sympy.Matrix]:
    """Split a homogeneous transform ``g`` into its rotation ``R`` and translation ``p``.

    Parameters
    ----------
    g : array_like or sympy.Matrix, shape (4, 4)
        A homogeneous transform (checked with :func:`check_transform`).

    Returns
    -------
    R : numpy.ndarray or sympy.Matrix, shape (3, 3)
    p : numpy.ndarray, shape (3,), or sympy.Matrix, shape (3, 1)

    Examples
    --------
    >>> R, p = rotation_and_translation(transform_from(np.eye(3), [1, 2, 3]))
    >>> p
    array([1., 2., 3.])
    """
    g = check_transform(g)
    return g[:3, :3], g[:3, 3]


def inverse_transform(g: ArrayLike | sympy.MatrixBase) -> np.ndarray | sympy.Matrix:
    """Return ``g^{-1} = [[R^T, -R^T p], [0, 0, 0, 1]]``: the inverse of ``g = (R, p)``.

    ``inverse_transform(g_ab)`` is ``g_ba``, the pose of A seen from B.

    Parameters
    ----------
    g : array_like or sympy.Matrix, shape (4, 4)
        A homogeneous transform.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (4, 4)

    Examples
    --------
    >>> g_ab = transform_from(rotation_about("z", np.pi / 2), [1, 0, 0])
    >>> np.allclose(inverse_transform(g_ab) @ g_ab, np.eye(4))
    True
    """
    symbolic = _is_symbolic(g)
    R, p = rotation_and_translation(g)
    return _assemble(R.T, -R.T @ p, symbolic)


def adjoint(g: ArrayLike | sympy.MatrixBase) -> np.ndarray | sympy.Matrix:
    """Return the 6 x 6 adjoint ``Ad_g = [[R, hat(p) R], [0, R]]`` of ``g = (R, p)``.

    In the ``(v, omega)`` ordering of twists, ``Ad_g`` maps a twist written in frame B to
    the same twist written in frame A when ``g = g_ab``; it satisfies
    ``Ad_{g1 g2} = Ad_{g1} Ad_{g2}``.

    Parameters
    ----------
    g : array_like or sympy.Matrix, shape (4, 4)
        A homogeneous transform.

    Returns
    -------
    numpy.ndarray or sympy.Matrix, shape (6, 6)

    Examples
    --------
    A pure rotation has the block-diagonal adjoint ``diag(R, R)``; a pure translation
    ``p`` has ``hat(p)`` in the top-right block:

    >>> Ad = adjoint(transform_from(rotation_about("z", np.pi / 2), [0, 0, 0]))
    >>> np.allclose(Ad[:3, :3], Ad[3:, 3:]), np.allclose(Ad[:3, 3:], 0)
    (True, True)
    >>> adjoint(transform_from(np.eye(3), [0, 0, 2]))[:3, 3:]
    array([[ 0., -2.,  0.],
           [ 2.,  0.,  0.],
           [ 0.,  0.,  0.]])
    """
    symbolic = _is_symbolic(g)
    R, p = rotation_and_translation(g)
    top_right = _skew(*p, symbolic=symbolic) @ R
    if symbolic:
        import sympy

        return sympy.Matrix.vstack(
            sympy.Matrix.hstack(R, top_right), sympy.Matrix.hstack(sympy.zeros(3), R)
        )
    return np.block([[R, top_right], [np.zeros((3, 3)), R]])


# --- samplers ----------------------------------------------------------------------------


def random_rotation(rng: np.random.Generator | int | None = None) -> np.ndarray:
    """Return a rotation drawn uniformly from SO(3) (a normalized Gaussian quaternion).

    Parameters
    ----------
    rng : numpy.random.Generator or int or None, optional
        The random generator, or a seed for a new one; None draws fresh entropy.

    Returns
    -------
    numpy.ndarray, shape (3, 3)

    Examples
    --------
    >>> R = random_rotation(0)
    >>> is_rotation(R), np.allclose(R, random_rotation(0))
    (True, True)
    """
    w, x, y, z = _unit_quaternion(_generator(rng))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _unit_quaternion(rng: np.random.Generator) -> np.ndarray:
    while True:  # a Gaussian 4-vector is (almost surely) nonzero; retry if it is not
        q = rng.standard_normal(4)
        norm = np.linalg.norm(q)
        if norm > 1e-12:
            return q / norm


def random_transform(
    rng: np.random.Generator | int | None = None, *, scale: float = 1.0
) -> np.ndarray:
    """Return a homogeneous transform with a uniform rotation and a translation in a cube.

    Parameters
    ----------
    rng : numpy.random.Generator or int or None, optional
        The random generator, or a seed for a new one; None draws fresh entropy.
    scale : float, optional
        The translation is drawn uniformly from ``[-scale, scale]^3``.

    Returns
    -------
    numpy.ndarray, shape (4, 4)

    Examples
    --------
    >>> g = random_transform(1, scale=2.0)
    >>> is_transform(g), bool(np.all(np.abs(g[:3, 3]) <= 2.0))
    (True, True)
    """
    generator = _generator(rng)
    size = as_float_array(scale, "scale")
    if size.ndim != 0 or size < 0:
        raise ValueError(f"scale: expected a non-negative scalar, got {scale!r}")
    R = random_rotation(generator)
    return _assemble(R, generator.uniform(-size, size, 3), False)
