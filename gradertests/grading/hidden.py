"""Hidden test cells: which check each one calls, on which cases, and what the child is sent.

A hidden region in ``solutions/`` is one thin call (:data:`gradertests.course.markers.HIDDEN_CALL`).
The grader reads those calls from the source notebook, never from a submission, makes each
check's cases once per run, and sends the child only the call's function name and the cases'
inputs; the child returns what the function did (outcomes), and the grader judges them.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
from dataclasses import dataclass
from pathlib import Path

import nbformat

from gradertests.course.markers import HIDDEN_CALL, grade_id, is_test_cell, markers
from gradertests.grading.seeds import hidden_seed
from gradertests.harness import Check
from gradertests.wire import encode

__all__ = ["HiddenCell", "cases_digest", "child_cells", "hidden_calls", "hidden_cells"]


@dataclass
class HiddenCell:
    """A thin hidden test cell: which check, on which function, with which cases."""

    index: int
    grade_id: str
    check: Check
    function: str
    cases: list

    @functools.cached_property
    def wire_cases(self) -> list[dict]:
        """The cases' inputs as the child receives them."""
        return [{"args": encode(c.args), "kwargs": encode(c.kwargs)} for c in self.cases]


def cases_digest(hidden: HiddenCell) -> str:
    """What a hidden cell ran the student's function on: a digest of the call and its inputs.

    Equal digests mean equal calls, so outcomes recorded under one can be judged again
    under the other (:mod:`gradertests.grading.rejudge`).
    """
    sent = {
        "function": hidden.function,
        "spies": list(hidden.check.spies),
        "cases": hidden.wire_cases,
    }
    return hashlib.sha256(json.dumps(sent, sort_keys=True).encode()).hexdigest()


@functools.cache
def hidden_calls(solution: Path) -> dict[str, tuple[str, str, str, int]]:
    """The thin hidden call of every test cell of the source notebook, by grade id.

    Read from ``solutions/`` once per run, never from a submission: what a student
    types (even the hidden-test markers, in an answer cell) cannot make a cell hidden.
    A hidden region not of the thin form is the course's mistake, and stops the run.
    """
    calls, delimiters = {}, markers()
    for cell in nbformat.read(solution, as_version=4).cells:
        meta = cell.metadata.get("nbgrader", {})
        region = delimiters.hidden_region(cell.source) if cell.cell_type == "code" else None
        if region is None:
            continue
        match = HIDDEN_CALL.search(region.strip())
        if not match or not is_test_cell(cell):
            raise RuntimeError(
                f"hidden tests of cell {meta.get('grade_id')!r} in {solution} are not of the thin "
                "form 'from gradertests.<topic> import check_<f>' + 'check_<f>(<f>, seed=N)'"
            )
        topic, function, argument, seed = match.groups()
        calls[meta["grade_id"]] = (topic, function, argument, int(seed))
    return calls


def hidden_cells(
    notebook: nbformat.NotebookNode,
    calls: dict,
    assignment: str = "",
    student: str = "",
    secret: bytes | None = None,
) -> dict[int, HiddenCell]:
    """The submission's test cells that the source notebook's hidden calls grade."""
    hidden = {}
    for index, cell in enumerate(notebook.cells):
        name = grade_id(cell)
        call = calls.get(name)
        if call is None or not is_test_cell(cell):
            continue
        topic, function, argument, seed = call
        seed = hidden_seed(seed, assignment, student, secret)
        check, cases = check_and_cases(topic, function, seed)
        hidden[index] = HiddenCell(index, name, check, argument, cases)
    return hidden


@functools.cache
def check_and_cases(topic: str, function: str, seed: int) -> tuple[Check, list]:
    """A check and its cases; the same for every student of a seed, so made once per run."""
    from graspkit.checks import quiet

    check = importlib.import_module(f"gradertests.{topic}").CHECKS[function]
    with quiet(prints=False):
        return check, list(check.make_cases(seed))


def child_cells(notebook: nbformat.NotebookNode, hidden: dict[int, HiddenCell]) -> list[dict]:
    """The code cells as the child runs them: a hidden cell without its region, plus its call."""
    cells, delimiters = [], markers()
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type != "code":
            continue
        if index not in hidden:
            cells.append({"index": index, "kind": "code", "source": cell.source})
            continue
        test = hidden[index]
        cells.append(
            {
                "index": index,
                "kind": "hidden",
                "source": delimiters.without_hidden_tests(cell.source),
                "function": test.function,
                "spies": list(test.check.spies),
                "cases": test.wire_cases,
            }
        )
    return cells
