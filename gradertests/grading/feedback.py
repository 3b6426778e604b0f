"""Feedback pages a student understands, on both routes (``make grade`` and plain nbgrader).

``nbgrader generate_feedback`` runs the preprocessors of ``GenerateFeedback`` and then
nbconvert's ``HTMLExporter`` with the template named ``feedback``; the kit's
``nbgrader_config.py`` names the steps below and puts the kit's ``templates/`` folder,
whose ``feedback/`` template stands in for nbgrader's, first among the template folders.
``make grade`` builds its pages with the same converter and the same configuration, and
the formgrader's Generate Feedback button too:

1. :class:`GetGradesForFeedback`: nbgrader's ``GetGrades``, also noting which written
   answers still await a hand grade (nbgrader's page shows them as ``0 / points``);
2. nbgrader's ``ClearHiddenTests`` (the page must not show the hidden tests);
3. :class:`QuestionTable`: one row per graded question for the top of the page (name,
   points, and "passed", the check's one-sentence reason, or "awaiting hand grading");
   visible tests carry no points and get no row;
4. :class:`InlineMathJax`: the settings and the script of a local MathJax, inlined,
   since nbgrader's exchange hands a student the page alone;
5. nbconvert's ``CSSHTMLHeaderPreprocessor`` (the code highlighting styles).
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from pathlib import Path

from nbgrader.preprocessors import GetGrades, NbGraderPreprocessor

from gradertests.course.offline_math import inline_mathjax

__all__ = [
    "TEMPLATES",
    "GetGradesForFeedback",
    "InlineMathJax",
    "Question",
    "QuestionTable",
    "question_name",
    "reason_of",
]

#: The folder of the kit's nbconvert templates.
TEMPLATES = Path(__file__).parents[1] / "templates"
HEADING = re.compile(r"^#+\s+(.*\S)", re.M)
POINTS_NOTE = re.compile(r"\s*\([^)]*\bpoints?\b[^)]*\)\s*$")


class GetGradesForFeedback(GetGrades):
    """nbgrader's ``GetGrades``; a graded cell also learns how far its grading got.

    Sets ``needs_manual_grade`` (nbgrader's flag: a written answer nobody graded yet) and
    ``graded_by_hand`` (a grader set its score) beside nbgrader's ``score`` and
    ``points`` in the cell's ``nbgrader`` metadata.
    """

    def _get_score(self, cell, resources) -> None:
        grade = self.gradebook.find_grade(
            cell.metadata["nbgrader"]["grade_id"],
            self.notebook_id,
            self.assignment_id,
            self.student_id,
        )
        cell.metadata.nbgrader["score"] = grade.score
        cell.metadata.nbgrader["points"] = grade.max_score
        cell.metadata.nbgrader["needs_manual_grade"] = bool(grade.needs_manual_grade)
        cell.metadata.nbgrader["graded_by_hand"] = grade.manual_score is not None


@dataclass(frozen=True)
class Question:
    """One row of the table at the top of a feedback page."""

    grade_id: str
    name: str
    points: float
    score: float
    state: str  # "passed", "failed", "graded" (by hand, partly) or "pending"
    result: str


def question_name(heading: str | None, grade_id: str) -> str:
    """A question's name: its exercise heading without backticks or points note.

    Examples
    --------
    >>> question_name("Exercise 1: `solve_lp` (3 points)", "test_solve_lp")
    'Exercise 1: solve_lp'
    >>> question_name(None, "test_solve_lp")
    'test_solve_lp'
    """
    if not heading:
        return grade_id
    return POINTS_NOTE.sub("", heading.replace("`", "")).strip() or grade_id


def reason_of(outputs: list) -> str | None:
    r"""The first line a graded cell wrote to stderr, or its error; None when it wrote neither.

    Examples
    --------
    >>> from nbformat.v4 import new_output
    >>> reason_of([new_output("stream", name="stderr", text="f: wrong sign.\n")])
    'f: wrong sign.'
    >>> reason_of([new_output("error", ename="NameError", evalue="f", traceback=[])])
    'NameError: f'
    >>> reason_of([new_output("stream", name="stdout", text="passed")]) is None
    True
    """
    for output in outputs:
        if output.output_type == "stream" and output.name == "stderr":
            lines = [line.strip() for line in output.text.splitlines() if line.strip()]
            if lines:
                return lines[0]
        if output.output_type == "error":
            return f"{output.ename}: {output.evalue}".rstrip(": ")
    return None


def _row(cell, heading: str | None) -> Question:
    meta = cell.metadata["nbgrader"]
    points, score = float(meta.get("points") or 0), float(meta.get("score") or 0)
    name = question_name(heading, meta["grade_id"])
    if meta.get("needs_manual_grade"):
        return Question(meta["grade_id"], name, points, score, "pending", "awaiting hand grading")
    if score >= points:
        return Question(meta["grade_id"], name, points, score, "passed", "passed")
    if meta.get("graded_by_hand"):
        return Question(meta["grade_id"], name, points, score, "graded", "graded by hand")
    if cell.cell_type == "markdown":  # nbgrader gives 0 to an answer left as released
        return Question(meta["grade_id"], name, points, score, "failed", "not answered")
    reason = reason_of(cell.get("outputs", [])) or "failed (the test printed no reason)"
    return Question(meta["grade_id"], name, points, score, "failed", reason)


class QuestionTable(NbGraderPreprocessor):
    """Collect one :class:`Question` per graded cell with points, in notebook order.

    Run after :class:`GetGradesForFeedback`. Writes ``resources["graspkit"]``:
    ``questions`` (a list of dicts) and ``pending_points`` (the points of the written
    answers that await a hand grade). A question is named after the closest markdown
    heading above its cell.
    """

    def preprocess(self, nb, resources):
        """Walk the cells once, remembering the latest heading."""
        heading, questions = None, []
        for cell in nb.cells:
            meta = cell.metadata.get("nbgrader", {})
            if meta.get("grade") and float(meta.get("points") or 0) > 0:
                questions.append(_row(cell, heading))
            if cell.cell_type == "markdown" and not meta.get("solution"):
                found = HEADING.findall(cell.source)
                heading = found[-1] if found else heading
        summary = resources.setdefault("graspkit", {})
        summary["questions"] = [asdict(q) for q in questions]
        summary["pending_points"] = sum(q.points for q in questions if q.state == "pending")
        return nb, resources


class InlineMathJax(NbGraderPreprocessor):
    """Put the kit's MathJax settings and script into ``resources["graspkit"]["mathjax"]``."""

    def preprocess(self, nb, resources):
        """The template writes both into ``<script>`` elements of the page."""
        resources.setdefault("graspkit", {})["mathjax"] = inline_mathjax()
        return nb, resources
