"""The hidden checks on their own (no visible tests, no kernel): the solution passes every
check and every wrong-answer fixture fails exactly the checks of the cells it must lose."""

from __future__ import annotations

import importlib
import re

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, present_assignments, topic_of
from gradertests.course.submissions import answer_namespace
from gradertests.fixtures import _module
from gradertests.harness import verdict_of


def _solution_path(assignment):
    return REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb"


def hidden_seeds(assignment) -> dict[str, int]:
    """The seed each hidden test cell passes to its check, keyed by graded function."""
    seeds = {}
    for cell in nbformat.read(_solution_path(assignment), 4).cells:
        match = re.search(r"check_(\w+)\((\w+), seed=(\d+)\)", cell.source)
        if match:
            seeds[match.group(1)] = int(match.group(3))
    return seeds


def _checks(assignment):
    return importlib.import_module(f"gradertests.{topic_of(assignment)}").CHECKS


@pytest.mark.parametrize("assignment", present_assignments())
def test_every_graded_function_has_a_hidden_check(assignment):
    assert set(hidden_seeds(assignment)) == set(_checks(assignment))


@pytest.mark.parametrize("assignment", present_assignments())
@pytest.mark.parametrize("seed_offset", [0, 1, 2])
def test_solution_passes_every_check(assignment, seed_offset):
    namespace = answer_namespace(_solution_path(assignment))
    for function, seed in hidden_seeds(assignment).items():
        verdict = verdict_of(_checks(assignment)[function], namespace[function], seed + seed_offset)
        assert verdict.passed, verdict.reason


def _wrong_answers():
    for assignment in present_assignments():
        for submission in _module(assignment).SUBMISSIONS:
            if submission.base == "solution":
                yield pytest.param(assignment, submission, id=f"{assignment}-{submission.student}")


@pytest.mark.parametrize(("assignment", "submission"), list(_wrong_answers()))
def test_fixture_fails_exactly_its_checks(assignment, submission):
    namespace = answer_namespace(_solution_path(assignment), submission.answers)
    for function, seed in hidden_seeds(assignment).items():
        verdict = verdict_of(_checks(assignment)[function], namespace[function], seed)
        must_fail = f"test_{function}" in submission.loses
        assert verdict.passed != must_fail, f"{submission.summary}: {verdict.reason}"
        if must_fail:
            assert verdict.reason.startswith(f"{function}: ") and verdict.reason.endswith(".")


def _double(x):
    return 2 * x


def _uses_double(x):
    return _double(x) + 1


def test_spied_calls_keep_the_helper_name_across_the_wire():
    import json

    from gradertests.harness import Case, evaluate, outcome_from_wire, outcome_to_wire

    (outcome,) = evaluate(_uses_double, [Case("one", (3,), {})], spies=("_double",))
    back = outcome_from_wire(json.loads(json.dumps(outcome_to_wire(outcome))))
    assert back.value == 7
    assert [(call.helper, call.args, call.outcome.value) for call in back.calls] == [
        ("_double", (3,), 6)
    ]
