"""Plain data across the sandbox boundary, as JSON: arrays, tuples, sympy, special floats.

The grading process sends cases into the sandbox and reads results back. Results
are written by student code, so decoding them must never run code: JSON is parsed
as data, and a sympy expression travels as its ``srepr`` text, rebuilt by walking
its syntax tree with a short list of sympy constructors (no ``eval``, no
``sympify``).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["encode", "decode", "WireError", "MAX_DEPTH"]

_SYMPY_NAMES = frozenset(
    {
        "Symbol", "Integer", "Rational", "Float", "Add", "Mul", "Pow", "Tuple",
        "ImmutableDenseMatrix", "MutableDenseMatrix", "Matrix", "Half", "One", "Zero",
        "NegativeOne", "Pi", "sin", "cos", "sqrt",
    }
)  # fmt: skip
_MAX_SREPR = 200_000


class WireError(ValueError):
    """Data that cannot cross the boundary (too large, or not made of allowed parts)."""


def _encode_float(value: float) -> Any:
    return value if math.isfinite(value) else {"__float__": repr(value)}


def encode(value: Any) -> Any:
    """Turn ``value`` into JSON-ready data; unknown objects become their type name.

    Examples
    --------
    >>> encode((np.array([1.0, np.inf]), None))
    {'__tuple__': [{'__ndarray__': [1.0, {'__float__': 'inf'}], 'shape': [2]}, None]}
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _encode_float(float(value))
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        flat = [_encode_float(float(x)) for x in value.astype(float).ravel()]
        return {"__ndarray__": flat, "shape": list(value.shape)}
    if isinstance(value, np.ndarray) and value.dtype == object:  # e.g. sympy entries
        return {"__objects__": [encode(v) for v in value.ravel()], "shape": list(value.shape)}
    if isinstance(value, tuple):
        return {"__tuple__": [encode(v) for v in value]}
    if isinstance(value, list):
        return [encode(v) for v in value]
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return {"__dict__": {k: encode(v) for k, v in value.items()}}
    module = type(value).__module__ or ""
    if module.startswith("sympy"):
        import sympy

        return {"__sympy__": sympy.srepr(value)}
    return {"__object__": type(value).__name__}


def decode(data: Any) -> Any:
    """Rebuild what :func:`encode` made, without running any code, with bounded work.

    Anything that :func:`encode` cannot have written raises :class:`WireError`:
    an unknown marker, an array whose shape does not fit its entries, nesting deeper
    than :data:`MAX_DEPTH`, a sympy expression that is too large to build.

    Examples
    --------
    >>> decode(encode((np.array([[1, 2]]), "x")))
    (array([[1., 2.]]), 'x')
    >>> decode({"__ndarray__": [1.0], "shape": [3]})
    Traceback (most recent call last):
    ...
    gradertests.wire.WireError: ndarray: shape [3] does not fit 1 entries
    >>> import sympy
    >>> decode(encode(np.array([0, -sympy.Symbol("r"), 0])))
    array([0, -r, 0], dtype=object)
    """
    try:
        return _decode(data, 0)
    except WireError:
        raise
    except Exception as exc:  # a sympy constructor refusing its arguments, and the like
        raise WireError(f"data: could not be rebuilt ({type(exc).__name__})") from exc


MAX_DEPTH = 64


def _decode(data: Any, depth: int) -> Any:
    if depth > MAX_DEPTH:
        raise WireError("data: nested too deeply")
    if isinstance(data, list):
        return [_decode(v, depth + 1) for v in data]
    if data is None or isinstance(data, (bool, int, float, str)):
        return data
    if not isinstance(data, dict):
        raise WireError(f"data: unexpected {type(data).__name__}")
    for marker, holds, rebuild in _MARKERS:
        if marker in data and (holds is None or isinstance(data[marker], holds)):
            return rebuild(data, depth)
    raise WireError(f"data: unknown encoding {sorted(data)[:5]}")


def _special_float(text: Any) -> float:
    if text not in ("inf", "-inf", "nan"):
        raise WireError("float: only inf, -inf and nan travel as text")
    return float(text)


def _check_shape(flat: Any, shape: Any) -> None:
    """Refuse entries and a shape that an encoded array cannot have."""
    if not isinstance(flat, list) or not isinstance(shape, list) or len(shape) > 32:
        raise WireError("ndarray: entries and shape must be lists")
    if not all(type(n) is int and n >= 0 for n in shape):
        raise WireError("ndarray: a shape holds non-negative integers")
    if math.prod(shape) != len(flat):
        raise WireError(f"ndarray: shape {shape} does not fit {len(flat)} entries")


def _objects(flat: Any, shape: Any, depth: int) -> np.ndarray:
    """An object array (e.g. of sympy entries) from its flat encoded entries and its shape."""
    _check_shape(flat, shape)
    array = np.empty(len(flat), dtype=object)
    array[:] = [_decode(v, depth + 1) for v in flat]
    return array.reshape(shape)


def _array(flat: Any, shape: Any) -> np.ndarray:
    """A float array from its flat entries (numbers, or special floats) and its shape."""
    _check_shape(flat, shape)
    values = []
    for x in flat:
        if isinstance(x, dict) and len(x) == 1 and "__float__" in x:
            values.append(_special_float(x["__float__"]))
        elif type(x) in (int, float):
            values.append(float(x))  # a JSON integer of up to 4300 digits may overflow
        else:
            raise WireError("ndarray: entries must be numbers")
    return np.array(values, dtype=float).reshape(shape)


class _Opaque:
    """Stands for an object that could not cross the boundary; only its type name did."""

    def __init__(self, type_name: str) -> None:
        self.type_name = type_name

    def __repr__(self) -> str:
        return f"<{self.type_name}>"


#: The markers of :func:`encode`, in the order they are looked for: each with the type
#: its value must have (``None``: any, checked by the rebuilder) and how it is rebuilt.
_MARKERS: tuple[tuple[str, type | None, Callable[[dict, int], Any]], ...] = (
    ("__ndarray__", None, lambda data, _: _array(data.get("__ndarray__"), data.get("shape"))),
    (
        "__objects__",
        None,
        lambda data, depth: _objects(data.get("__objects__"), data.get("shape"), depth),
    ),
    ("__float__", None, lambda data, _: _special_float(data["__float__"])),
    (
        "__tuple__",
        list,
        lambda data, depth: tuple(_decode(v, depth + 1) for v in data["__tuple__"]),
    ),
    (
        "__dict__",
        dict,
        lambda data, depth: {k: _decode(v, depth + 1) for k, v in data["__dict__"].items()},
    ),
    ("__sympy__", None, lambda data, _: _sympy_from_srepr(data["__sympy__"])),
    ("__object__", None, lambda data, _: _Opaque(str(data["__object__"])[:200])),
)


#: Bounds on a sympy expression rebuilt from text: calls in it, digits of a number
#: literal, and bits of all exact numbers made along the way (``Pow(3, 10**7)`` alone
#: would take seconds to compute; a product never has more bits than its factors).
MAX_SYMPY_CALLS = 5000
MAX_SYMPY_DIGITS = 100
MAX_EXACT_BITS = 1_000_000


def _power_bits(base: Any, exponent: Any) -> int:
    """Bits of an exact power that sympy would compute at once (0 when it stays symbolic)."""
    import sympy

    if not isinstance(base, sympy.Rational) or not isinstance(exponent, sympy.Rational):
        return 0
    bits = max(abs(int(base.p)).bit_length(), int(base.q).bit_length(), 1)
    if int(exponent.q) > 1000:
        raise WireError("sympy: an exact root of too high an order")
    return abs(int(exponent.p)) * bits


#: The sympy constructors of numbers, whose arguments are bounded in size.
_NUMBER_NAMES = frozenset({"Integer", "Rational", "Float"})


def _sympy_from_srepr(text: str) -> Any:
    """Rebuild a sympy object from ``srepr`` text by walking its syntax tree, within bounds."""
    if not isinstance(text, str) or len(text) > _MAX_SREPR:
        raise WireError("sympy: expression text missing or too long")
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        raise WireError("sympy: expression text is not valid") from exc
    return _SympyBuilder().build(tree.body)


class _SympyBuilder:
    """Builds sympy objects from an ``srepr`` syntax tree, counting the work it spends.

    Only literals, negation, lists and calls of :data:`_SYMPY_NAMES` are built; the
    calls made and the bits of exact numbers are bounded by :data:`MAX_SYMPY_CALLS` and
    :data:`MAX_EXACT_BITS`.
    """

    def __init__(self) -> None:
        import sympy

        self.sympy = sympy
        self.calls = 0
        self.exact_bits = 0

    def build(self, node: ast.AST) -> Any:
        """The value of one node of the tree."""
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool)):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -self.number(self.build(node.operand))
        if isinstance(node, (ast.List, ast.Tuple)):
            return [self.build(e) for e in node.elts]
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            return self.call(node.func.id, node)
        raise WireError(f"sympy: unexpected syntax {type(node).__name__}")

    def call(self, name: str, node: ast.Call) -> Any:
        """A call of the allowed sympy constructor ``name``, its arguments built first."""
        if name not in _SYMPY_NAMES:
            raise WireError(f"sympy: {name} is not an allowed constructor")
        self.calls += 1
        if self.calls > MAX_SYMPY_CALLS:
            raise WireError("sympy: expression too large")
        args = [self.build(a) for a in node.args]
        kwargs = {k.arg: self.build(k.value) for k in node.keywords if k.arg}
        constructor = getattr(self.sympy, name)
        if name in _NUMBER_NAMES:
            return constructor(*self.number_arguments(name, args))
        if name == "Symbol" and not all(isinstance(v, bool) for v in kwargs.values()):
            raise WireError("sympy: a symbol's assumptions are True or False")
        if name == "Pow" and len(args) == 2:
            self.spend(_power_bits(*args))
        return constructor(*args, **kwargs)

    def number_arguments(self, name: str, args: list) -> list:
        """The arguments of a number constructor, refused when they are too large."""
        if len(args) > 2 or (name == "Float" and len(args) == 2 and not 0 < args[1] <= 50):
            raise WireError("sympy: a number with too many digits of precision")
        return [self.number(a) for a in args]

    def number(self, value: Any) -> Any:
        """``value`` itself, refused when it is a number literal with too many digits."""
        if isinstance(value, int) and not isinstance(value, bool):
            if len(str(abs(value))) > MAX_SYMPY_DIGITS:
                raise WireError("sympy: an integer with too many digits")
            self.spend(value.bit_length())
        elif isinstance(value, str) and len(value) > MAX_SYMPY_DIGITS + 30:
            raise WireError("sympy: a number written with too many digits")
        return value

    def spend(self, bits: int) -> None:
        """Count ``bits`` of exact numbers made; refuse when the total is too large."""
        self.exact_bits += bits
        if self.exact_bits > MAX_EXACT_BITS:
            raise WireError("sympy: exact numbers too large to compute")
