"""Judging a run and recording it: the notebook's outputs, nbgrader's scores, the grade record.

A hidden test cell shows the grader's verdict alone (the pass line on stdout, or the
one-sentence reason on stderr, as the in-kernel check prints under plain nbgrader). Then
nbgrader's recording steps (:data:`gradertests.grading.pipeline.RECORDERS`) save the scores,
the autograded notebook goes where the formgrader and ``nbgrader generate_feedback`` look for
it, and the grade record (``graspkit-grade.json`` beside it) keeps what the run found:
reasons, limits, protections, and each hidden cell's outcomes, from which the cell can be
judged again without running the notebook (:mod:`gradertests.grading.rejudge`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import nbformat

from gradertests.course.layout import Course
from gradertests.grading import gradebook
from gradertests.grading.hidden import HiddenCell, cases_digest
from gradertests.grading.results import JUDGE_SECONDS, LIMIT_REASONS, judge_all, outputs_from_child
from gradertests.harness import Verdict

__all__ = ["RECORD", "MAX_OUTCOMES_BYTES", "hidden_output", "read_record", "record", "verdicts"]

RECORD = "graspkit-grade.json"
#: A hidden cell's outcomes are kept in the record for rejudging up to this size (encoded).
MAX_OUTCOMES_BYTES = 1 << 20


def read_record(path: Path) -> dict:
    """A grade record, or ``{}`` when there is none (or it is not one the grader wrote)."""
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return record if isinstance(record, dict) else {}


def stream(name: str, text: str) -> dict:
    """A stream output of one line."""
    return nbformat.v4.new_output("stream", name=name, text=text + "\n")


def _one_line(text: object, width: int = 200) -> str:
    """Text of the child's (a student's) as one short line."""
    return " ".join(str(text).split())[:width]


def _plain_verdict(name: str, result: dict | None, limit: str | None) -> Verdict | None:
    """The verdict of a hidden cell that returned no outcomes to judge, else None."""
    if limit:
        return Verdict(False, f"{name}: {LIMIT_REASONS[limit]} while being tested.", 0)
    if result is None:
        return Verdict(False, f"{name}: could not be tested.", 0)
    if "missing" in result:
        reason = f"{name}: is not defined (was the function renamed or its cell deleted?)."
        return Verdict(False, reason, 0)
    if "crashed" in result:
        reason = f"{name}: stopped the tests by raising {_one_line(result['crashed'])}."
        return Verdict(False, reason, 0)
    return None


def verdicts(cells: list[tuple[HiddenCell, dict | None, str | None]]) -> list[Verdict]:
    """The verdict of each ``(hidden, result, limit)``; outcomes are judged in one worker."""
    found = [_plain_verdict(h.check.function, r, limit) for h, r, limit in cells]
    pending = [(h, r) for (h, r, _), v in zip(cells, found, strict=True) if v is None]
    judged = iter(judge_all(pending))
    out = []
    for (hidden, _, _), verdict in zip(cells, found, strict=True):
        verdict = (
            verdict
            or next(judged)
            or Verdict(
                False,
                f"{hidden.check.function}: returned results the grader could not read or judge "
                f"within {JUDGE_SECONDS:g} s.",
                0,
            )
        )
        out.append(verdict)
    return out


def hidden_output(verdict: Verdict) -> list[dict]:
    """The outputs of a hidden test cell: its verdict alone."""
    return [stream("stdout" if verdict.passed else "stderr", verdict.reason)]


def _fill_outputs(job) -> tuple[dict[str, str], dict[str, str]]:
    """Put every cell's outputs into the notebook; return reasons and limits per graded cell.

    A hidden test cell shows the grader's verdict alone: whatever the student's
    function displayed while it was tested (a value nbgrader would score, the hidden
    inputs) is left out.
    """
    reasons, limits, count, tested = {}, {}, 0, []
    for index, cell in enumerate(job.notebook.cells):
        if cell.cell_type != "code":
            continue
        count += 1
        grade_id = cell.metadata.get("nbgrader", {}).get("grade_id", f"cell {index}")
        result = job.results.get(index)
        if result is None:
            limit, reason = job.skip.get(index, ("stopped", job.stopped or "not run"))
            text = f"{grade_id}: not graded: {reason}."
            cell.outputs = [stream("stderr", text)]
            reasons[grade_id], limits[grade_id] = text, limit
            continue
        cell.execution_count = count
        if result.get("limit"):
            limits[grade_id] = result["limit"]
        if index in job.hidden:
            tested.append((index, grade_id, result))
        else:
            cell.outputs = outputs_from_child(result["outputs"])
    cells = [(job.hidden[i], r.get("hidden"), r.get("limit")) for i, _, r in tested]
    for (index, grade_id, _), verdict in zip(tested, verdicts(cells), strict=True):
        job.notebook.cells[index].outputs = hidden_output(verdict)
        if not verdict.passed:
            reasons[grade_id] = verdict.reason
    return reasons, limits


def _outcomes(job) -> dict[str, dict]:
    """What each hidden cell's run returned, kept for rejudging (when not too large)."""
    kept = {}
    for index, hidden in job.hidden.items():
        result = job.results.get(index)
        if result is None:
            continue
        entry = {"digest": cases_digest(hidden), "hidden": result.get("hidden")}
        entry["limit"] = result.get("limit")
        if len(json.dumps(entry)) <= MAX_OUTCOMES_BYTES:
            kept[hidden.grade_id] = entry
    return kept


def save_scores(course: Course, config, job, notebook, recorders) -> tuple:
    """Run nbgrader's recording steps: the notebook, and why it is unscorable (or None).

    On a failure, every graded cell of the notebook gets 0.
    """
    resources = job.resources
    try:
        for preprocessor in recorders:
            notebook, resources = preprocessor(notebook, resources)
    except Exception as exc:  # nbgrader met something in this notebook it cannot score
        reason = f"the graded notebook could not be scored by nbgrader ({type(exc).__name__})"
        gradebook.zero_grades(course, config, job.assignment, job.student)
        return notebook, ({"notebook": reason}, {"notebook": "unscorable"})
    return notebook, None


def write_autograded(course: Course, job, notebook) -> Path:
    """Write the autograded notebook (and the submission's other files) where nbgrader looks."""
    from gradertests.grading.submission import regular_file

    target = course.path("autograded", job.assignment, job.student)
    target.parent.mkdir(parents=True, exist_ok=True)
    source_dir = course.path("submitted", job.assignment, job.student).parent
    for extra in source_dir.iterdir():
        if regular_file(extra) and extra.suffix != ".ipynb":
            shutil.copyfile(extra, target.parent / extra.name, follow_symlinks=False)
    temporary = target.with_suffix(".partial")
    nbformat.write(notebook, temporary)
    temporary.replace(target)
    return target


def record(course: Course, config, job, recorders: list) -> dict:
    """Judge the run, save the grades with nbgrader, write the notebook and the grade record."""
    reasons, limits = _fill_outputs(job)
    notebook, unscorable = save_scores(course, config, job, job.notebook, recorders)
    if unscorable:
        reasons, limits = unscorable
    target = write_autograded(course, job, notebook)
    entry = {
        "fingerprint": job.fingerprint,
        "run_fingerprint": job.run_fingerprint,
        "reasons": reasons,
        "limits": limits,
        "protections": job.protections,
        "restarts": job.restarts,
        "cpu_seconds": round(job.cpu_seconds, 3),
        "outcomes": {} if unscorable else _outcomes(job),
    }
    if job.grader_error:
        entry["grader_error"] = job.grader_error
    if job.garbled:
        entry["garbled_lines"] = job.garbled
    write_record(target.parent, entry)
    return entry


def write_record(folder: Path, entry: dict) -> None:
    """Write a grade record beside its autograded notebook."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RECORD).write_text(json.dumps(entry))  # compact: indenting is Python's slow encoder
