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
from gradertests.grading.hidden import cases_digest
from gradertests.grading.record import (
    RECORD,
    hidden_output,
    read_record,
    save_scores,
    verdicts,
    write_autograded,
    write_record,
)

__all__ = ["rejudge_job", "say_rejudged", "stale_cells"]


def stale_cells(job, old: dict) -> list[str]:
    """The hidden cells of ``job`` that its last run's outcomes cannot judge."""
    kept = old.get("outcomes", {})
    stale = []
    for hidden in job.hidden.values():
        entry = kept.get(hidden.grade_id)
        if entry is None:
            if hidden.grade_id not in old.get("reasons", {}):
                stale.append(hidden.grade_id)  # it ran, and its outcomes were not kept
            continue
        if entry.get("digest") != cases_digest(hidden):
            stale.append(hidden.grade_id)
    return stale


def _judge_again(job, notebook, old: dict) -> dict[str, str]:
    """Put fresh verdicts into the hidden cells that ran; return the new reasons."""
    kept = old.get("outcomes", {})
    reasons = dict(old.get("reasons", {}))
    cells = {cell.metadata.get("nbgrader", {}).get("grade_id"): cell for cell in notebook.cells}
    tested = [h for h in job.hidden.values() if h.grade_id in kept and h.grade_id in cells]
    triples = [(h, kept[h.grade_id].get("hidden"), kept[h.grade_id].get("limit")) for h in tested]
    for hidden, verdict in zip(tested, verdicts(triples), strict=True):
        cells[hidden.grade_id].outputs = hidden_output(verdict)
        reasons.pop(hidden.grade_id, None)
        if not verdict.passed:
            reasons[hidden.grade_id] = verdict.reason
    return reasons


def rejudge_job(course: Course, config, job, recorders: list) -> bool:
    """Judge ``job`` again from its last grade record when its run would not change.

    Returns whether it was done; when it was not, the notebook must run. Cells whose cases
    changed are named on stderr.
    """
    folder = course.path("autograded", job.assignment, job.student).parent
    old = read_record(folder / RECORD)
    autograded = folder / f"{job.assignment}.ipynb"
    if not job.run_fingerprint or old.get("run_fingerprint") != job.run_fingerprint:
        return False
    if "outcomes" not in old or not autograded.exists():
        return False
    stale = stale_cells(job, old)
    if stale:
        print(
            f"make grade: {job.assignment}/{job.student}: the cases of {', '.join(stale)} "
            "changed; running the notebook again",
            file=sys.stderr,
        )
        return False
    notebook = nbformat.read(autograded, as_version=4)
    reasons = _judge_again(job, notebook, old)
    notebook, unscorable = save_scores(course, config, job, notebook, recorders)
    write_autograded(course, job, notebook)
    entry = old | {"fingerprint": job.fingerprint, "reasons": reasons, "rejudged": True}
    if unscorable:
        entry |= {"reasons": unscorable[0], "limits": unscorable[1], "outcomes": {}}
    write_record(folder, entry)
    return True


def say_rejudged(rejudged: list[tuple[str, str]]) -> None:
    """One line on stderr: how many submissions were judged again without running."""
    if rejudged:
        print(
            f"make grade: {len(rejudged)} submissions judged again from their grade records "
            "(their runs had not changed)",
            file=sys.stderr,
        )
