"""Gradescope's ``results.json``, from the grade record of one submission.

- one test per autograded cell with points, in notebook order, named like
  ``Exercise 1: solve_lp (test_solve_lp)``, with its ``score``, ``max_score``,
  ``status`` and as ``output`` the check's one sentence (the failed property and the
  kind of input) or a pass line; cells with hidden tests are ``"after_due_date"``
  (Gradescope then also hides the total until the due date);
- no test for the written answers: they are graded by hand as manual questions of
  the Gradescope assignment; the top-level ``output`` names them and their points;
- top-level ``score`` (the sum of the tests), ``output`` (which notebook was graded
  as which assignment, nothing about the score), ``execution_time``,
  ``stdout_visibility: "hidden"`` (the grader's log on stdout is for staff) and
  ``extra_data`` (the assignment, the protections that were in force).

Nothing of the grader's internals reaches a student: an output that shows any of
:data:`FORBIDDEN` is replaced by a neutral sentence.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from gradertests.course.config import load_config
from gradertests.course.layout import REPO_ROOT, CellScore
from gradertests.course.markers import HIDDEN_CALL, Markers, markers
from gradertests.gradescope.identify import Identified
from gradertests.gradescope.notebooks import solution_of, source_of

__all__ = [
    "FAILED_TO_START",
    "FORBIDDEN",
    "GRADER_FAILED",
    "GradedCell",
    "graded_cells",
    "problem_results",
    "results_for",
    "summary",
    "write_results",
]

#: Text that must never reach a student through ``results.json``.
FORBIDDEN = ("Traceback", "gradertests", "HIDDEN TESTS", "### BEGIN", "seed=")
#: The longest ``output`` of one test, in characters.
MAX_OUTPUT = 2000
GRADER_FAILED = (
    "The autograder failed on this submission: a problem of the grader, not of your "
    "notebook. Course staff can see what happened; you may resubmit later."
)
#: What ``run_autograder`` leaves when Python cannot even start the grader.
FAILED_TO_START = "The autograder failed to start (a problem of the grader, not of your notebook)."
#: A row of the intro's points table: ``| Exercise 2 | `solve_qp` | ...``.
EXERCISE_ROW = re.compile(r"^\|\s*Exercise\s+(\w+)\s*\|\s*`(\w+)`", re.M)


@dataclass(frozen=True)
class GradedCell:
    """An autograded cell of the instructor notebook, as one Gradescope test.

    ``function`` is the graded function its hidden call checks (else the grade id
    without ``test_``); ``hidden`` says whether the cell has hidden tests.
    """

    grade_id: str
    points: float
    function: str
    hidden: bool


def _graded_cell(cell: dict, grade_id: str, points: float, delimiters: Markers) -> GradedCell:
    region = delimiters.hidden_region(source_of(cell))
    call = HIDDEN_CALL.search(region.strip()) if region is not None else None
    function = call.group(2) if call else grade_id.removeprefix("test_")
    return GradedCell(grade_id, points, function, region is not None)


def graded_cells(
    solution: dict, delimiters: Markers | None = None
) -> tuple[list[GradedCell], list[str]]:
    r"""The autograded cells with points of an instructor notebook, and its written answers.

    Parameters
    ----------
    solution : dict
        The instructor notebook as JSON.
    delimiters : Markers, optional
        nbgrader's region markers (default: those of the course's ``nbgrader_config.py``).

    Returns
    -------
    tuple of (list of GradedCell, list of str)
        The autograded cells in notebook order, and one line per answer cell graded by
        hand (``"answer_x (2 points)"``).

    Examples
    --------
    >>> hidden = "from gradertests.wrenches import check_wrench\ncheck_wrench(wrench, seed=3)\n"
    >>> test = {"source": f"### BEGIN HIDDEN TESTS\n{hidden}### END HIDDEN TESTS\n",
    ...     "metadata": {"nbgrader": {"grade": True, "grade_id": "test_w", "points": 2}}}
    >>> answer = {"metadata": {"nbgrader": {"grade": True, "solution": True,
    ...     "grade_id": "answer_why", "points": 1}}}
    >>> cells, manual = graded_cells({"cells": [test, answer]})
    >>> cells
    [GradedCell(grade_id='test_w', points=2.0, function='wrench', hidden=True)]
    >>> manual
    ['answer_why (1 points)']
    """
    delimiters = delimiters or markers(load_config(REPO_ROOT))
    cells, manual = [], []
    for cell in solution.get("cells", []):
        meta = cell.get("metadata", {}).get("nbgrader", {})
        points = float(meta.get("points") or 0)
        if not meta.get("grade") or points <= 0:
            continue
        if meta.get("solution"):
            manual.append(f"{meta['grade_id']} ({points:g} points)")
        else:
            cells.append(_graded_cell(cell, meta["grade_id"], points, delimiters))
    return cells, manual


def _exercise_numbers(notebook: dict) -> dict[str, str]:
    """Map graded functions to their exercise numbers, from the intro's points table."""
    cells = notebook.get("cells") or []
    intro = source_of(cells[0]) if cells else ""
    return {function: number for number, function in EXERCISE_ROW.findall(intro)}


def _safe(text: str) -> str:
    """What a student may read: the grader's sentences, never its internals."""
    text = str(text).strip()
    if any(marker in text for marker in FORBIDDEN):
        return "This test could not be run on your notebook."
    return text[:MAX_OUTPUT]


def _output(cell: GradedCell, passed: bool, reasons: dict[str, str]) -> str:
    """The test's one sentence: a pass line, else the check's reason for this cell."""
    if passed:
        return (
            f"{cell.function}: all hidden cases passed."
            if cell.hidden
            else f"{cell.grade_id}: passed."
        )
    return (
        reasons.get(cell.grade_id)
        or reasons.get("notebook")
        or f"{cell.function}: did not pass the hidden tests."
    )


def _test(cell: GradedCell, score: CellScore | None, reasons: dict, number: str | None) -> dict:
    """One entry of ``tests``; a cell missing from the gradebook scores 0."""
    max_score = float(score.max_score) if score else cell.points
    points = float(score.score or 0.0) if score else 0.0
    passed = points >= max_score
    name = f"{cell.function} ({cell.grade_id})"
    test = {
        "name": f"Exercise {number}: {name}" if number else name,
        "score": points,
        "max_score": max_score,
        "status": "passed" if passed else "failed",
        "output": _safe(_output(cell, passed, reasons)),
        "visibility": "after_due_date" if cell.hidden else "visible",
    }
    if number:
        test["number"] = number
    return test


def results_for(
    assignment: str, scores: dict[str, CellScore], record: dict, solution: dict | None = None
) -> tuple[dict, list[str]]:
    """Gradescope's ``results.json`` of one graded submission, and the manual cells.

    Parameters
    ----------
    assignment : str
        The assignment id.
    scores : dict
        The submission's :class:`gradertests.course.layout.CellScore` per grade id.
    record : dict
        The grade record of :func:`gradertests.grading.grade` (``reasons``,
        ``protections``, ``restarts``).
    solution : dict, optional
        The instructor notebook as JSON (default: read from ``solutions/``).

    Returns
    -------
    tuple of (dict, list of str)
        The results (without ``output`` and ``execution_time``) and one line per
        written answer graded by hand.
    """
    solution = solution_of(assignment) if solution is None else solution
    numbers = _exercise_numbers(solution)
    reasons = record.get("reasons", {})
    cells, manual = graded_cells(solution)
    tests = [_test(c, scores.get(c.grade_id), reasons, numbers.get(c.function)) for c in cells]
    results = {
        "score": sum(t["score"] for t in tests),
        "output_format": "text",
        "test_output_format": "text",
        "test_name_format": "text",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {
            "assignment": assignment,
            "autograded_points": sum(t["max_score"] for t in tests),
            "manual": manual,
            "protections": list(record.get("protections", [])),
            "restarts": record.get("restarts", 0),
        },
    }
    return results, manual


def summary(identified: Identified, results: dict, manual: list[str]) -> str:
    """The top-level ``output``: what was graded as what, and where the rest of the grade is."""
    hidden = sum(t["max_score"] for t in results["tests"] if t["visibility"] == "after_due_date")
    lines = [
        f"Your notebook {identified.notebook.name} was graded as {identified.assignment} "
        f"(recognised by {identified.how})."
    ]
    if identified.note:
        lines.append(identified.note)
    if hidden:
        lines.append(
            f"Hidden tests carry {hidden:g} autograded points; their results, and your score, "
            "are shown after the due date. A failed test names the property that failed "
            "and the kind of input."
        )
    if manual:
        lines.append(
            "Graded by hand on Gradescope, not by this autograder: " + ", ".join(manual) + "."
        )
    return "\n".join(lines)


def problem_results(message: str) -> dict:
    """The results of a submission that was not graded: score 0, no tests, ``message``.

    Examples
    --------
    >>> problem_results("Upload one notebook.")["tests"]
    []
    """
    return {
        "score": 0.0,
        "output": message,
        "output_format": "text",
        "stdout_visibility": "hidden",
        "tests": [],
    }


def write_results(folder: Path, results: dict) -> Path:
    """Write ``folder/results.json`` atomically (a file left there by anyone is replaced)."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / "results.json"
    temporary = folder / f".results-{os.getpid()}.json"
    temporary.write_text(json.dumps(results, indent=1) + "\n")
    if target.is_dir() and not target.is_symlink():
        shutil.rmtree(target)
    os.replace(temporary, target)
    return target
