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
from typing import Any

import numpy as np

__all__ = ["encode", "decode", "WireError"]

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
    """Rebuild what :func:`encode` made, without running any code.

    Examples
    --------
    >>> decode(encode((np.array([[1, 2]]), "x")))
    (array([[1., 2.]]), 'x')
    >>> import sympy
    >>> decode(encode(np.array([0, -sympy.Symbol("r"), 0])))
    array([0, -r, 0], dtype=object)
    """
    if isinstance(data, list):
        return [decode(v) for v in data]
    if not isinstance(data, dict):
        return data
    if "__ndarray__" in data:
        flat = [
            float(x["__float__"]) if isinstance(x, dict) else float(x) for x in data["__ndarray__"]
        ]
        return np.array(flat, dtype=float).reshape(data["shape"])
    if "__objects__" in data:
        items = [decode(v) for v in data["__objects__"]]
        array = np.empty(len(items), dtype=object)
        array[:] = items
        return array.reshape(data["shape"])
    if "__float__" in data:
        return float(data["__float__"])
    if "__tuple__" in data:
        return tuple(decode(v) for v in data["__tuple__"])
    if "__dict__" in data:
        return {k: decode(v) for k, v in data["__dict__"].items()}
    if "__sympy__" in data:
        return _sympy_from_srepr(data["__sympy__"])
    if "__object__" in data:
        return _Opaque(str(data["__object__"]))
    raise WireError(f"data: unknown encoding {sorted(data)}")


class _Opaque:
    """Stands for an object that could not cross the boundary; only its type name did."""

    def __init__(self, type_name: str) -> None:
        self.type_name = type_name

    def __repr__(self) -> str:
        return f"<{self.type_name}>"


def _sympy_from_srepr(text: str) -> Any:
    """Rebuild a sympy object from ``srepr`` text by walking its syntax tree."""
    if not isinstance(text, str) or len(text) > _MAX_SREPR:
        raise WireError("sympy: expression text missing or too long")
    import sympy

    def build(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool)):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -build(node.operand)
        if isinstance(node, (ast.List, ast.Tuple)):
            return [build(e) for e in node.elts]
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id not in _SYMPY_NAMES:
                raise WireError(f"sympy: {node.func.id} is not an allowed constructor")
            args = [build(a) for a in node.args]
            kwargs = {k.arg: build(k.value) for k in node.keywords if k.arg}
            constructor = getattr(sympy, node.func.id)
            if node.func.id in {"Integer", "Rational", "Float"}:
                return constructor(*args)
            return constructor(*args, **kwargs)
        raise WireError(f"sympy: unexpected syntax {type(node).__name__}")

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise WireError("sympy: expression text is not valid") from exc
    return build(tree.body)
