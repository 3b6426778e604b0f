"""What the grasp-map checks share: numeric comparisons and the student's recorded helper calls.

The judges of :mod:`gradertests.grasp_map` and :mod:`gradertests.grasp_map_cube` accept
a result built on the student's own helpers (see the isolation notes in
:mod:`gradertests.grasp_map`); this module reads those calls back, bound to their
parameters, and compares matrices of numbers to :data:`RTOL`.
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import Call, Outcome, bind, helper_signature

__all__ = ["RTOL", "floats", "same_floats", "helper_calls"]

#: Relative tolerance of the numeric comparisons.
RTOL = 1e-8


_CONTACT_MAP_SIGNATURE = helper_signature("R", "p", "B")
_GRASP_MAP_SIGNATURE = helper_signature("contacts")
_BASIS_SIGNATURE = helper_signature("model")
_CUBE_FRAMES_SIGNATURE = helper_signature("r")


def floats(value: object) -> np.ndarray | None:
    """``value`` as a float array, or None when it is not numeric (symbols, None, ...)."""
    if value is None or isinstance(value, str | bytes | bool):
        return None
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return array if np.all(np.isfinite(array)) else None


def same_floats(a: object, b: object, scale: float) -> bool:
    """Whether ``a`` and ``b`` are numeric arrays of one shape, equal to ``RTOL * scale``."""
    a, b = floats(a), floats(b)
    return (
        a is not None
        and b is not None
        and a.shape == b.shape
        and bool(np.allclose(a, b, rtol=0, atol=RTOL * scale))
    )


def helper_calls(outcome: Outcome) -> dict[str, list[tuple[Call, dict]]]:
    """The recorded helper calls, by helper, each with its arguments bound to their names."""
    signatures = {
        "contact_basis": ("basis", _BASIS_SIGNATURE),
        "grasp_map": ("grasp", _GRASP_MAP_SIGNATURE),
        "contact_grasp_map": ("contact", _CONTACT_MAP_SIGNATURE),
        "cube_contact_frames": ("frames", _CUBE_FRAMES_SIGNATURE),
    }
    calls: dict[str, list[tuple[Call, dict]]] = {kind: [] for kind, _ in signatures.values()}
    for call in outcome.calls:
        kind, signature = signatures.get(call.helper, (None, None))
        if kind and (arguments := bind(signature, call)) is not None:
            calls[kind].append((call, arguments))
    return calls
