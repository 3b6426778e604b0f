"""``make demo``: grade the sample class on every assignment and print the table.

The sample class (``gradertests.fixtures.SAMPLE_STUDENTS``: a full solution, a blank
release and a partly wrong submission) is built from the current notebooks, graded
with the real ``nbgrader autograde`` into a fresh SQLite gradebook, given feedback
(``nbgrader generate_feedback``) and exported (``nbgrader export``) to ``grades.csv``.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import nbformat

from gradertests.course.layout import REPO_ROOT, CellScore, Course, present_assignments
from gradertests.course.submissions import graded_test_cells, submit_class
from gradertests.fixtures import sample_class

__all__ = ["grade_class", "score_table", "main"]


def grade_class(course: Course, assignment: str, submissions) -> dict[str, dict[str, CellScore]]:
    """Release, submit, autograde and give feedback on one assignment; return the scores."""
    submit_class(course, assignment, {s.student: s for s in submissions})
    course.autograde(assignment)
    course.generate_feedback(assignment)
    return course.scores(assignment)


def score_table(scores: dict[str, dict[str, dict[str, CellScore]]]) -> str:
    """A plain-text table: one row per student, autograded points per assignment."""
    assignments = list(scores)
    students = sorted({s for per in scores.values() for s in per})
    header = ["student"] + assignments + ["total"]
    rows = []
    for student in students:
        row, earned, possible = [student], 0.0, 0.0
        for assignment in assignments:
            cells = scores[assignment].get(student, {})
            auto = [c for c in cells.values() if not c.needs_manual_grade and c.max_score > 0]
            got = sum(c.score or 0.0 for c in auto)
            top = sum(c.max_score for c in cells.values() if c.max_score > 0)
            pending = sum(c.max_score for c in cells.values() if c.needs_manual_grade)
            earned, possible = earned + got, possible + top
            row.append(f"{got:g}/{top:g}" + (f" ({pending:g} to grade by hand)" if pending else ""))
        rows.append(row + [f"{earned:g}/{possible:g}"])
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    lines = [
        "  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)) for r in [header] + rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: ``python -m gradertests.course.demo``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument(
        "--dir", type=Path, default=REPO_ROOT / "build" / "demo", help="course folder"
    )
    args = parser.parse_args(argv)
    shutil.rmtree(args.dir, ignore_errors=True)
    course = Course.create(args.dir)
    scores = {}
    for assignment in args.assignments or present_assignments():
        solution = nbformat.read(course.path("solutions", assignment), as_version=4)
        print(f"grading {assignment} ...", flush=True)
        scores[assignment] = grade_class(
            course, assignment, sample_class(assignment, graded_test_cells(solution))
        )
    grades = course.export_grades(args.dir / "grades.csv")
    print()
    print(score_table(scores))
    print()
    print("Scores are autograded points; written answers are graded by hand in the formgrader.")
    print(f"gradebook: {course.gradebook_url()}")
    print(f"grades:    {grades}")
    print(f"feedback:  {course.root / 'feedback'}/<student>/<assignment>/")


if __name__ == "__main__":
    main()
