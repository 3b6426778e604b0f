"""Property checks for the visible tests in the notebooks.

Each ``assert_*`` function raises ``AssertionError`` with a message that names the
property that failed (feasibility, an objective value, a residual, a shape), so a
student knows what to look at. :func:`quiet` runs code with its warnings and solver
logs held back, so that chatter from a correct answer is not mistaken for a failure
by the autograder, while the student's own prints still show.

Nothing here computes an answer: the checks only look at what they are given.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

__all__ = [
    "quiet",
    "assert_shape",
    "assert_close",
    "assert_feasible",
    "assert_raises",
]


@contextlib.contextmanager
def _fds_silenced() -> Iterator[None]:
    """Point file descriptors 1 and 2 at a scratch file (output of compiled solvers)."""
    saved = []
    try:
        for stream in (sys.__stdout__, sys.__stderr__):
            if stream is not None:
                with contextlib.suppress(Exception):
                    stream.flush()
        scratch = tempfile.TemporaryFile()
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(scratch.fileno(), fd)
            except OSError:
                continue
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)


@contextlib.contextmanager
def quiet(prints: bool = True) -> Iterator[io.StringIO]:
    r"""Hold back warnings, log records, ``stderr`` and solver output.

    The visible tests call the student's function inside ``quiet()``: what the function
    itself prints (``print`` writes to ``sys.stdout``) is shown, after the block, so a
    student can debug with prints; everything else is held back, so that chatter from
    a correct answer is not mistaken for a failure. ``quiet(prints=False)`` holds the
    prints back too (the hidden tests use it). Text written to ``sys.stderr`` (and to
    ``sys.stdout`` when it is held) goes to the ``StringIO`` the context yields; output
    of compiled code (solver logs) is discarded; warnings are ignored and logging is
    disabled for the duration. What Python code prints to ``sys.stdout`` counts as a
    print (cvxpy's own ``verbose=True`` banner among it), so it shows under ``quiet()``.

    Examples
    --------
    >>> import warnings
    >>> with quiet():
    ...     print("a print of my own")
    ...     warnings.warn("a warning nobody sees")
    a print of my own
    >>> with quiet(prints=False) as held:
    ...     print("solver chatter")
    >>> held.getvalue()
    'solver chatter\n'
    """
    held = io.StringIO()
    printed = io.StringIO() if prints else held
    previous_disable = logging.root.manager.disable
    logging.disable(logging.CRITICAL)
    try:
        with (
            warnings.catch_warnings(),
            _fds_silenced(),
            contextlib.redirect_stdout(printed),
            contextlib.redirect_stderr(held),
        ):
            warnings.simplefilter("ignore")
            yield held
    finally:
        logging.disable(previous_disable)
        if prints and printed.getvalue():
            sys.stdout.write(printed.getvalue())


def assert_shape(x: object, shape: tuple[int, ...], name: str = "x") -> np.ndarray:
    """Assert that ``x`` is an array of numbers with the given shape; return it.

    Examples
    --------
    >>> assert_shape([1.0, 2.0], (2,)).shape
    (2,)
    >>> assert_shape([1.0, 2.0], (3,), name="solve_lp(...)")
    Traceback (most recent call last):
    ...
    AssertionError: shape: solve_lp(...) should have shape (3,), got (2,)
    """
    try:
        if x is None:
            raise TypeError
        array = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(
            f"type: {name} should be an array of numbers, got {type(x).__name__}"
        ) from None
    if array.shape != tuple(shape):
        raise AssertionError(f"shape: {name} should have shape {tuple(shape)}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise AssertionError(f"finite: {name} holds NaN or infinity")
    return array


def assert_close(
    actual: object,
    expected: object,
    name: str = "value",
    rtol: float = 1e-5,
    atol: float = 1e-6,
) -> None:
    """Assert that ``actual`` matches ``expected`` within ``atol + rtol * |expected|``.

    Examples
    --------
    >>> assert_close(1.0 + 1e-9, 1.0, name="objective value")
    >>> assert_close(1.5, 1.0, name="objective value")
    Traceback (most recent call last):
    ...
    AssertionError: objective value: off by 0.5 (tolerance 1e-06 + 1e-05 * |expected|)
    """
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    if actual.shape != expected.shape:
        raise AssertionError(f"{name}: should have shape {expected.shape}, got {actual.shape}")
    error = np.abs(actual - expected)
    if np.any(~np.isfinite(error)) or np.any(error > atol + rtol * np.abs(expected)):
        worst = float(np.max(error)) if error.size else 0.0
        raise AssertionError(
            f"{name}: off by {worst:.3g} (tolerance {atol:g} + {rtol:g} * |expected|)"
        )


def assert_feasible(
    x: object,
    A: object = None,
    b: object = None,
    D: object = None,
    e: object = None,
    tol: float = 1e-6,
) -> None:
    """Assert that ``x`` satisfies ``A x <= b`` and ``D x = e`` within ``tol``.

    Examples
    --------
    >>> A, b = np.array([[1.0, 1.0]]), np.array([1.0])
    >>> assert_feasible([0.5, 0.5], A, b)
    >>> assert_feasible([1.0, 1.0], A, b)
    Traceback (most recent call last):
    ...
    AssertionError: feasibility: x violates A x <= b by 1 in row 0
    """
    x = np.asarray(x, dtype=float)
    if A is not None:
        excess = np.asarray(A, dtype=float) @ x - np.asarray(b, dtype=float)
        row = int(np.argmax(excess))
        if excess[row] > tol:
            raise AssertionError(
                f"feasibility: x violates A x <= b by {excess[row]:.3g} in row {row}"
            )
    if D is not None:
        residual = np.abs(np.asarray(D, dtype=float) @ x - np.asarray(e, dtype=float))
        row = int(np.argmax(residual))
        if residual[row] > tol:
            raise AssertionError(
                f"feasibility: x violates D x = e by {residual[row]:.3g} in row {row}"
            )


def assert_raises(
    exception: type[BaseException],
    func: Callable[..., Any],
    *args: Any,
    match: str | None = None,
    **kwargs: Any,
) -> BaseException:
    """Assert that ``func(*args, **kwargs)`` raises ``exception``; return it.

    The call runs :func:`quiet`. ``match`` is a regular expression searched in the
    message, case-insensitively.

    Examples
    --------
    >>> assert_raises(ValueError, int, "seven", match="invalid literal")
    ValueError("invalid literal for int() with base 10: 'seven'")
    >>> assert_raises(ValueError, int, "7")
    Traceback (most recent call last):
    ...
    AssertionError: raises: int(...) should raise ValueError, but it returned 7
    """
    name = getattr(func, "__name__", "the function")
    try:
        with quiet():
            result = func(*args, **kwargs)
    except exception as exc:
        if match is not None and not re.search(match, str(exc), flags=re.IGNORECASE):
            raise AssertionError(
                f"message: {name}(...) raised {type(exc).__name__} but its message "
                f"does not mention {match!r}: {exc}"
            ) from None
        return exc
    raise AssertionError(
        f"raises: {name}(...) should raise {exception.__name__}, but it returned {result!r}"
    )
