"""Judging a class again from its grade records, without running a notebook.

Mid-semester a check's judge is fixed: every submission's grade is out of date, but what the
students' code *did* is not. The grade record keeps, for each hidden cell, the outcomes its
run returned and a digest of the call it ran (:func:`gradertests.grading.hidden.cases_digest`).
When a submission's run would be the same as last time (same submission, source notebook,
sandbox and harness: the record's ``run_fingerprint``) and every hidden cell's cases are the
same, its hidden cells are judged again from those outcomes and recorded with nbgrader's
recording steps, as a full regrade would record them. When a check's cases changed, the
cells concerned are named and the notebook runs again.
"""

from __future__ import annotations

import sys

import nbformat

from gradertests.course.layout import Course
from gradertests.course.markers import grade_id
from gradertests.grading import gradebook
from gradertests.grading.hidden import cases_digest, hidden_calls, hidden_cells
from gradertests.grading.record import (
    hidden_output,
    save_scores,
    verdicts,
    write_autograded,
    write_record,
)
from gradertests.grading.submission import Job, Submitted, resources_for

__all__ = ["rejudge_submission", "say_rejudged", "stale_cells"]


def stale_cells(hidden: dict, old: dict) -> list[str]:
    """The grade ids of the ``hidden`` cells that the grade record ``old`` cannot judge.

    A cell's outcomes judge it only when they were kept and ran on the same inputs.
    """
    kept = old.get("outcomes", {})
    stale = []
    for cell in hidden.values():
        entry = kept.get(cell.grade_id)
        if entry is None:
            if cell.grade_id not in old.get("reasons", {}):
                stale.append(cell.grade_id)  # it ran, and its outcomes were not kept
            continue
        if entry.get("digest") != cases_digest(cell):
            stale.append(cell.grade_id)
    return stale


def _judge_again(hidden: dict, notebook, old: dict) -> dict[str, str]:
    """Put fresh verdicts into the hidden cells that ran; return the new reasons."""
    kept = old.get("outcomes", {})
    reasons = dict(old.get("reasons", {}))
    cells = {grade_id(cell): cell for cell in notebook.cells}
    tested = [h for h in hidden.values() if h.grade_id in kept and h.grade_id in cells]
    triples = [(h, kept[h.grade_id].get("hidden"), kept[h.grade_id].get("limit")) for h in tested]
    for cell, verdict in zip(tested, verdicts(triples), strict=True):
        cells[cell.grade_id].outputs = hidden_output(verdict)
        reasons.pop(cell.grade_id, None)
        if not verdict.passed:
            reasons[cell.grade_id] = verdict.reason
    return reasons


def _rejudgeable(course: Course, submitted: Submitted) -> bool:
    """Whether the last grade record can give the grade: only the judges changed since."""
    old = submitted.record
    if submitted.graded or not old.get("run_fingerprint"):
        return False
    if old["run_fingerprint"] != submitted.run_print or "outcomes" not in old:
        return False
    return course.path("autograded", submitted.assignment, submitted.student).exists()


def rejudge_submission(
    course: Course, config, submitted: Submitted, secret, recorders: list
) -> bool:
    """Judge a submission again from its grade record when its run would not change.

    Returns whether it was done; when it was not, the submission goes the usual way (it
    must run). Cells whose cases changed are named on stderr.
    """
    if not _rejudgeable(course, submitted):
        return False
    assignment, student, old = submitted.assignment, submitted.student, submitted.record
    autograded = course.path("autograded", assignment, student)
    notebook = nbformat.read(autograded, as_version=4)
    calls = hidden_calls(course.path("solutions", assignment))
    hidden = hidden_cells(notebook, calls, assignment, student, secret)
    stale = stale_cells(hidden, old)
    if stale:
        print(
            f"make grade: {assignment}/{student}: the cases of {', '.join(stale)} "
            "changed; running the notebook again",
            file=sys.stderr,
        )
        return False
    reasons = _judge_again(hidden, notebook, old)
    gradebook.register(course, config, assignment, student)  # its time may be a new one
    resources = resources_for(course, config, assignment, student)
    job = Job(student, assignment, notebook, resources, submitted.full_print, hidden)
    notebook, unscorable = save_scores(course, config, job, notebook, recorders)
    write_autograded(course, job, notebook)
    entry = old | {"fingerprint": submitted.full_print, "reasons": reasons, "rejudged": True}
    if unscorable:
        entry |= {"reasons": unscorable[0], "limits": unscorable[1], "outcomes": {}}
    write_record(autograded.parent, entry)
    return True


def say_rejudged(rejudged: list[tuple[str, str]]) -> None:
    """One line on stderr: how many submissions were judged again without running."""
    if rejudged:
        print(
            f"make grade: {len(rejudged)} submissions judged again from their grade records "
            "(their runs had not changed)",
            file=sys.stderr,
        )
