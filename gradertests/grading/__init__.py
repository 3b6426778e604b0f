"""The grading engine: ``make grade``, its sandbox, feedback and report.

Its steps are declared in :mod:`gradertests.grading.pipeline`; :func:`grade` (in
:mod:`gradertests.grading.grader`) runs them on a class. The public names are imported when
first used, so that the sandbox's zygote, which imports :mod:`gradertests.grading.sandbox`,
loads none of the grader.
"""

import importlib

__all__ = ["RECORD", "Limits", "NotIsolated", "Progress", "grade"]

_HOMES = {
    "RECORD": "record",
    "Limits": "limits",
    "NotIsolated": "pool",
    "Progress": "grader",
    "grade": "grader",
}


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
