"""Argument validation shared by the library: turn input into float arrays or say why not.

Every public function of graspkit validates its arguments through these helpers, so
that bad input always raises a ``ValueError`` (or ``TypeError``) that names the
argument, the shape or value expected, and what was given.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np

__all__ = ["as_float_array", "as_vector", "as_matrix", "as_optional_pair", "as_positive_int"]


def as_float_array(value: object, name: str) -> np.ndarray:
    """Return ``value`` as a finite float array, or raise naming ``name``.

    Parameters
    ----------
    value : array_like
        Anything numpy can turn into a float array.
    name : str
        The argument's name, used in the error message.

    Returns
    -------
    numpy.ndarray
        A float64 array (a copy when a conversion was needed).

    Raises
    ------
    TypeError
        If ``value`` cannot be converted to floats.
    ValueError
        If ``value`` holds NaN or infinity.

    Examples
    --------
    >>> as_float_array([1, 2], "x")
    array([1., 2.])
    >>> as_float_array([1, float("nan")], "x")
    Traceback (most recent call last):
    ...
    ValueError: x: expected finite numbers, got NaN or infinity
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name}: expected an array of numbers, got {type(value).__name__}"
        ) from exc
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected finite numbers, got NaN or infinity")
    return array


def as_vector(value: object, name: str, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a 1-D float array, optionally of a given size.

    Examples
    --------
    >>> as_vector([1, 2, 3], "p", size=3)
    array([1., 2., 3.])
    >>> as_vector([[1, 2]], "p")
    Traceback (most recent call last):
    ...
    ValueError: p: expected a 1-D vector, got shape (1, 2)
    >>> as_vector([1, 2], "p", size=3)
    Traceback (most recent call last):
    ...
    ValueError: p: expected a vector of length 3, got shape (2,)
    """
    array = as_float_array(value, name)
    if array.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D vector, got shape {array.shape}")
    if size is not None and array.shape[0] != size:
        raise ValueError(f"{name}: expected a vector of length {size}, got shape {array.shape}")
    return array


def as_matrix(
    value: object, name: str, shape: tuple[int | None, int | None] = (None, None)
) -> np.ndarray:
    """Return ``value`` as a 2-D float array; ``None`` in ``shape`` means any size.

    Examples
    --------
    >>> as_matrix([[1, 0], [0, 1]], "Q", shape=(2, 2)).shape
    (2, 2)
    >>> as_matrix([[1, 0, 0]], "A", shape=(None, 2))
    Traceback (most recent call last):
    ...
    ValueError: A: expected a matrix of shape (m, 2), got shape (1, 3)
    """
    array = as_float_array(value, name)
    rows, cols = shape
    wanted = f"({'m' if rows is None else rows}, {'n' if cols is None else cols})"
    if array.ndim != 2:
        raise ValueError(f"{name}: expected a matrix of shape {wanted}, got shape {array.shape}")
    if (rows is not None and array.shape[0] != rows) or (
        cols is not None and array.shape[1] != cols
    ):
        raise ValueError(f"{name}: expected a matrix of shape {wanted}, got shape {array.shape}")
    return array


def as_optional_pair(
    M: object, v: object, names: Sequence[str], n: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """Validate a constraint pair such as ``(A, b)`` for ``n`` variables.

    Both members must be given or both left out (``None``).

    Returns
    -------
    tuple of numpy.ndarray or None
        ``(M, v)`` with ``M`` of shape (m, n) and ``v`` of shape (m,), or ``None``.

    Examples
    --------
    >>> as_optional_pair(None, None, ("A", "b"), 2) is None
    True
    >>> M, v = as_optional_pair([[1, 1]], [1], ("A", "b"), 2)
    >>> M.shape, v.shape
    ((1, 2), (1,))
    >>> as_optional_pair([[1, 1]], None, ("A", "b"), 2)
    Traceback (most recent call last):
    ...
    ValueError: A and b: give both or neither, got A without b
    """
    m_name, v_name = names
    if M is None and v is None:
        return None
    if M is None or v is None:
        given, missing = (m_name, v_name) if v is None else (v_name, m_name)
        raise ValueError(
            f"{m_name} and {v_name}: give both or neither, got {given} without {missing}"
        )
    matrix = as_matrix(M, m_name, shape=(None, n))
    vector = as_vector(v, v_name, size=matrix.shape[0])
    return matrix, vector


def as_positive_int(value: object, name: str, minimum: int = 1) -> int:
    """Return ``value`` as an int of at least ``minimum``, or raise naming ``name``.

    Examples
    --------
    >>> as_positive_int(4, "n", minimum=3)
    4
    >>> as_positive_int(2, "n", minimum=3)
    Traceback (most recent call last):
    ...
    ValueError: n: expected an integer >= 3, got 2
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name}: expected an integer >= {minimum}, got {value}")
    return int(value)
