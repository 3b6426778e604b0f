"""Reference answers the judges compare against; never imported by student code.

:func:`memoized` caches a reference solve by the exact values of its arguments: a
class of hundreds asks the same reference questions (same seeds, and most students
pose the same formulation), so each is answered once per grading process.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

__all__ = ["memoized"]

F = TypeVar("F", bound=Callable[..., Any])


def _key(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, tuple(_key(v) for v in value))
    if isinstance(value, dict):
        return ("dict", tuple(sorted((k, _key(v)) for k, v in value.items())))
    hash(value)  # anything else must be hashable to be a key
    return value


def memoized(func: F, maxsize: int = 4096) -> F:
    """Cache ``func`` by the values of its arguments (arrays by their bytes).

    Arguments that cannot be keyed (unhashable objects) skip the cache. Results are
    shared between callers, so they must not be modified.

    Examples
    --------
    >>> calls = []
    >>> @memoized
    ... def norm(x):
    ...     calls.append(1)
    ...     return float(np.linalg.norm(x))
    >>> norm(np.array([3.0, 4.0])), norm(np.array([3.0, 4.0])), len(calls)
    (5.0, 5.0, 1)
    """
    cache: dict = {}

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            key = (_key(args), _key(kwargs))
        except TypeError:
            return func(*args, **kwargs)
        if key not in cache:
            if len(cache) >= maxsize:
                cache.pop(next(iter(cache)))
            cache[key] = func(*args, **kwargs)
        return cache[key]

    return wrapper  # type: ignore[return-value]
