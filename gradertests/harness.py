"""The three parts of every hidden check: cases, evaluation, judgement.

A :class:`Check` names the graded function, makes seeded :class:`Case` objects,
and judges each :class:`Outcome` with a pure function of plain data. Only
:func:`evaluate` touches the student's code: it calls the function on every case
with its output held back, records what came out (a value or an exception) and,
for checks that must see how a helper is used, the calls the function made to
that helper. :func:`judge` never runs student code, so it can later run in
another process than the student's kernel.

:func:`run` ties the parts together for a hidden test cell: it prints one line on
success, and on failure writes one sentence to stderr (which nbgrader scores as a
failed test cell) without a traceback, expected values or grader source.
"""

from __future__ import annotations

import copy
import inspect
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gradertests.wire import WireError, decode, encode
from graspkit.checks import quiet

__all__ = [
    "Case",
    "Call",
    "Outcome",
    "Check",
    "Verdict",
    "evaluate",
    "judge",
    "verdict_of",
    "run",
    "as_result",
    "as_verdict",
    "array_result",
    "magnitude",
    "judge_known_verdict",
    "bind",
    "helper_signature",
    "outcome_to_wire",
    "outcome_from_wire",
]


@dataclass(frozen=True)
class Case:
    """One input to the graded function.

    ``kind`` describes the input in words for failure messages ("a random feasible
    LP with equality constraints"); ``args`` are passed to the function; ``data``
    holds what the judge needs (a reference problem, a known property) and is
    never shown to the student's code.
    """

    kind: str
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)
    data: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Call:
    """A recorded call to a helper of the student's, named ``helper`` (e.g. ``solve_qp``)."""

    args: tuple
    kwargs: dict
    outcome: Outcome
    helper: str = ""


@dataclass(frozen=True)
class Outcome:
    """What the graded function did on one case: returned ``value`` or raised ``error``."""

    value: Any = None
    error: str | None = None
    message: str = ""
    calls: tuple[Call, ...] = ()

    @property
    def raised(self) -> bool:
        """Whether the function raised."""
        return self.error is not None

    def describe_error(self) -> str:
        """The exception as ``Type ('message')``, shortened to one line."""
        text = " ".join(self.message.split())
        text = text if len(text) <= 80 else text[:77] + "..."
        return f"{self.error} ('{text}')" if text else str(self.error)


#: A judge returns ``None`` when the outcome is right, or the failed property in a phrase.
Judge = Callable[[Case, Outcome], "str | None"]


@dataclass(frozen=True)
class Check:
    """A hidden check of one graded function.

    ``make_cases(seed)`` returns the cases; ``judge_case(case, outcome)`` returns
    ``None`` or a short phrase naming the property that failed; ``spies`` names
    helpers in the student's namespace whose calls are recorded during evaluation.
    """

    function: str
    make_cases: Callable[[int], Sequence[Case]]
    judge_case: Judge
    spies: tuple[str, ...] = ()


@dataclass(frozen=True)
class Verdict:
    """The result of a check: ``passed`` and, when it failed, a one-sentence ``reason``."""

    passed: bool
    reason: str
    cases: int


def as_result(value: Any) -> Any:
    """Turn a returned value into plain data: a float array when it is numeric.

    Examples
    --------
    >>> as_result([1, 2])
    array([1., 2.])
    >>> as_result("text")
    'text'
    """
    if isinstance(value, (str, bytes, bool)) or value is None:
        return value
    try:
        array = np.array(value, dtype=float)
    except Exception:  # an int too large for a float, a student's own __float__, ...
        return value
    return array


def as_verdict(value: object) -> bool | None:
    """A returned True/False (numpy booleans arrive as 0-d arrays of 0.0 or 1.0), else None."""
    if isinstance(value, bool):
        return value
    if isinstance(value, np.ndarray) and value.shape == () and float(value) in (0.0, 1.0):
        return bool(value)
    return None


def array_result(
    outcome: Outcome, shape: tuple[int, ...], when_raised: str = ""
) -> tuple[np.ndarray | None, str | None]:
    """The returned value as a finite array of ``shape``, or ``None`` and the phrase why not.

    ``when_raised`` is added to the phrase for a function that raised (for example
    " where an optimal point exists").

    Examples
    --------
    >>> array_result(Outcome(value=np.zeros(3)), (3,))
    (array([0., 0., 0.]), None)
    >>> array_result(Outcome(value=np.zeros((2, 3))), (3,))
    (None, 'should return an array of shape (3,), got shape (2, 3)')
    >>> array_result(Outcome(value=[0, 0, 0]), (3,))
    (None, 'should return a numpy array of shape (3,), got list')
    >>> array_result(Outcome(error="ValueError"), (3,), " where an optimum exists")
    (None, 'raised ValueError where an optimum exists')
    """
    if outcome.raised:
        return None, f"raised {outcome.describe_error()}{when_raised}"
    value = outcome.value
    if not isinstance(value, np.ndarray):
        return None, f"should return a numpy array of shape {shape}, got {type(value).__name__}"
    if value.shape != shape:
        return None, f"should return an array of shape {shape}, got shape {value.shape}"
    if not np.all(np.isfinite(value)):
        return None, "returned an array holding NaN or infinity"
    return value, None


def magnitude(*arrays: object) -> float:
    """1 plus the largest absolute entry of ``arrays``: the size of the numbers involved.

    Tolerances of a judge are relative to it, so that large inputs are not held to a
    tighter bound than small ones. An empty array counts as 0.

    Examples
    --------
    >>> magnitude(np.array([1.0, -3.0]), np.array([2.0]))
    4.0
    >>> magnitude(np.zeros(0))
    1.0
    """
    return 1.0 + max(float(np.max(np.abs(a))) if np.size(a) else 0.0 for a in arrays)


def judge_known_verdict(case: Case, outcome: Outcome) -> str | None:
    """Judge a force-closure answer on a case whose verdict, ``case.data["expected"]``, is clear.

    Examples
    --------
    >>> case = Case("a grasp", data={"expected": False})
    >>> judge_known_verdict(case, Outcome(value=True))
    'says force closure where there is none'
    >>> judge_known_verdict(case, Outcome(value=np.array(0.0))) is None
    True
    """
    if outcome.raised:
        return f"raised {outcome.describe_error()}"
    verdict = as_verdict(outcome.value)
    if verdict is None:
        return f"should return True or False, got {type(outcome.value).__name__}"
    if verdict != case.data["expected"]:
        return "says force closure where there is none" if verdict else "misses force closure"
    return None


def _call(func: Callable[..., Any], args: tuple, kwargs: dict) -> Outcome:
    """Call ``func`` on copies of the arguments and record its outcome."""
    try:
        value = func(*copy.deepcopy(args), **copy.deepcopy(kwargs))
    except (Exception, SystemExit) as exc:  # the student's error is data, not a crash
        return Outcome(error=type(exc).__name__, message=str(exc))
    return Outcome(value=as_result(value))


class _Spy:
    """Wraps a helper of the student's and records every call made to it."""

    def __init__(self, name: str, helper: Callable[..., Any]) -> None:
        self.name, self.helper = name, helper
        self.calls: list[Call] = []

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        record = (copy.deepcopy(args), copy.deepcopy(kwargs))
        try:
            value = self.helper(*args, **kwargs)
        except Exception as exc:
            failed = Outcome(error=type(exc).__name__, message=str(exc))
            self.calls.append(Call(*record, failed, self.name))
            raise
        self.calls.append(Call(*record, Outcome(value=as_result(value)), self.name))
        return value


def evaluate(
    func: Callable[..., Any], cases: Sequence[Case], spies: Sequence[str] = ()
) -> list[Outcome]:
    """Run the student's ``func`` on every case, quietly, and record the outcomes.

    ``spies`` name helpers in the function's global namespace whose calls are
    recorded in each outcome. This is the only place where student code runs.
    """
    namespace = getattr(func, "__globals__", {})
    originals = {name: namespace.get(name) for name in spies}
    outcomes = []
    try:
        for case in cases:
            spies = {
                name: _Spy(name, helper) for name, helper in originals.items() if callable(helper)
            }
            namespace.update(spies)
            with quiet(prints=False):
                outcome = _call(func, case.args, case.kwargs)
            calls = tuple(call for spy in spies.values() for call in spy.calls)
            outcomes.append(Outcome(outcome.value, outcome.error, outcome.message, calls))
    finally:
        for name, helper in originals.items():
            if helper is not None:
                namespace[name] = helper
    return outcomes


def judge(check: Check, cases: Sequence[Case], outcomes: Sequence[Outcome]) -> Verdict:
    """Judge every outcome; the first failure gives the verdict's reason.

    Outcomes come from student code, so a judge may meet anything (an int too large
    for a float, an infinite count, a nested object where an array belongs). Whatever
    a judge raises on an outcome is that outcome's failure, never the grader's: the
    verdict says so in one sentence and the class goes on.
    """
    if len(outcomes) != len(cases):
        return Verdict(False, f"{check.function}: returned results that could not be read.", 0)
    for case, outcome in zip(cases, outcomes, strict=True):
        try:
            with quiet(prints=False):
                problem = check.judge_case(case, outcome)
        except Exception as exc:  # see the docstring
            problem = f"gave results the grader could not judge ({type(exc).__name__})"
        if problem is not None:
            return Verdict(False, f"{check.function}: {problem}, on {case.kind}.", len(cases))
    return Verdict(True, f"{check.function}: all {len(cases)} hidden cases passed.", len(cases))


def verdict_of(check: Check, func: Callable[..., Any], seed: int) -> Verdict:
    """Make the cases for ``seed``, evaluate ``func`` on them and judge the outcomes."""
    if not callable(func):
        return Verdict(False, f"{check.function}: is not a function.", 0)
    with quiet(prints=False):  # reference solves may print (OSQP does)
        cases = check.make_cases(seed)
    return judge(check, cases, evaluate(func, cases, check.spies))


def run(check: Check, func: Callable[..., Any], seed: int) -> None:
    """Evaluate and judge ``func``; print the verdict as a hidden test cell should.

    A failure goes to stderr as one sentence, which nbgrader scores as zero for the
    cell; nothing is raised, so no traceback into the grader appears. Nothing is
    returned, so the cell shows no value that nbgrader could read as partial credit.
    """
    verdict = verdict_of(check, func, seed)
    print(verdict.reason, file=sys.stdout if verdict.passed else sys.stderr)


def helper_signature(*names: str, optional: Sequence[str] = ()) -> inspect.Signature:
    """A helper's signature for :func:`bind`: ``names`` required, ``optional`` default to None.

    Examples
    --------
    >>> helper_signature("Q", "q", optional=("A", "b"))
    <Signature (Q, q, A=None, b=None)>
    """
    kind = inspect.Parameter.POSITIONAL_OR_KEYWORD
    required = [inspect.Parameter(name, kind) for name in names]
    defaulted = [inspect.Parameter(name, kind, default=None) for name in optional]
    return inspect.Signature(required + defaulted)


def bind(signature: inspect.Signature, call: Call) -> dict[str, Any] | None:
    """Bind a recorded call to ``signature``; ``None`` if it does not fit."""
    try:
        bound = signature.bind(*call.args, **call.kwargs)
    except TypeError:
        return None
    bound.apply_defaults()
    return dict(bound.arguments)


def outcome_to_wire(outcome: Outcome) -> dict:
    """An outcome as JSON-ready data (see :mod:`gradertests.wire`)."""
    return {
        "value": encode(outcome.value),
        "error": outcome.error,
        "message": outcome.message[:2000],
        "calls": [
            {
                "helper": c.helper,
                "args": encode(c.args),
                "kwargs": encode(c.kwargs),
                "outcome": outcome_to_wire(c.outcome),
            }
            for c in outcome.calls[:50]
        ],
    }


def outcome_from_wire(data: object, _nested: bool = False) -> Outcome:
    """Rebuild an outcome written by untrusted code: plain data only, never code.

    Raises :class:`gradertests.wire.WireError` when ``data`` is not what
    :func:`outcome_to_wire` writes (the caller turns that into the cell's failure).
    """
    if not isinstance(data, dict):
        raise WireError("outcome: expected an object")
    raw_calls = data.get("calls") or []
    if not isinstance(raw_calls, list) or len(raw_calls) > 50 or (_nested and raw_calls):
        raise WireError("outcome: calls must be a short list of recorded calls")
    calls = []
    for call in raw_calls:
        if not isinstance(call, dict):
            raise WireError("outcome: a recorded call must be an object")
        args, kwargs = decode(call.get("args")), decode(call.get("kwargs"))
        if isinstance(args, tuple) and isinstance(kwargs, dict):
            helper = call.get("helper", "")
            outcome = outcome_from_wire(call.get("outcome"), _nested=True)
            calls.append(Call(args, kwargs, outcome, helper if isinstance(helper, str) else ""))
    error, message = data.get("error"), data.get("message", "")
    if not isinstance(error, (str, type(None))) or not isinstance(message, str):
        raise WireError("outcome: error and message must be text")
    value = decode(data.get("value"))
    return Outcome(value=value, error=error, message=message, calls=tuple(calls))
