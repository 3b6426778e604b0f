"""``make publish ID=...``: put an assignment's release in the exchange for students.

It runs ``nbgrader release_assignment`` in the course folder (which creates the
exchange folder of ``nbgrader_config.py`` when it is missing), after two checks:

- the release in ``notebooks/<id>/`` is exactly what ``make release`` wrote (an edited
  release is not handed out);
- the release gives away no answer of an assignment that is still open. A release may
  define, in its locked cells, working versions of functions that students write in
  other assignments (05 gives ``soft_finger_edges`` of 04 and ``soft_finger_grasp_map``,
  the soft-finger ``grasp_map`` of 03). Functions named like a graded function of
  another assignment (the ids of its answer cells) are found by name;
  ``c.GraspkitCourse.gives_away`` in ``nbgrader_config.py`` declares the others. Publishing
  is refused until every such assignment is past its due date (``c.GraspkitCourse.due``).
"""

from __future__ import annotations

import argparse
import re
import sys
from datetime import UTC, datetime
from pathlib import Path

import nbformat
from nbgrader.utils import parse_utc

from gradertests.course.config import course_settings, exchange_root, load_config
from gradertests.course.layout import REPO_ROOT, Course, NbgraderFailed, notebook_path
from gradertests.course.release import is_generated

__all__ = ["PublishRefused", "answers_given_away", "check_publishable", "main"]

DEFINITION = re.compile(r"^\s*def\s+(\w+)\s*\(", re.M)


class PublishRefused(Exception):
    """The assignment must not be published now; the message says why."""


def graded_functions(notebook: nbformat.NotebookNode) -> set[str]:
    """The functions a notebook asks for: the grade ids of its code answer cells."""
    return {
        cell.metadata["nbgrader"]["grade_id"]
        for cell in notebook.cells
        if cell.cell_type == "code" and cell.metadata.get("nbgrader", {}).get("solution")
    }


def answers_given_away(assignment: str, course: Path = REPO_ROOT) -> dict[str, list[str]]:
    """The other assignments whose answers the release of ``assignment`` hands out.

    Returns ``{other assignment: [function, ...]}``: the functions the code cells of the
    release that are not answer cells define under the name of a graded function of the
    other assignment, and, for an assignment declared in ``c.GraspkitCourse.gives_away``
    of ``nbgrader_config.py``, every function its locked cells define.
    """
    course = Path(course)
    release = nbformat.read(notebook_path(course / "notebooks", assignment), as_version=4)
    defined, locked = set(), set()
    for cell in release.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type == "code" and not meta.get("solution"):
            names = set(DEFINITION.findall(cell.source))
            defined |= names
            locked |= names if meta.get("locked") else set()
    settings = course_settings(course)
    declared = settings.gives_away.get(assignment, [])
    given = {}
    for other in settings.assignments:
        source = notebook_path(course / "solutions", other)
        if other == assignment or not source.exists():
            continue
        names = sorted(defined & graded_functions(nbformat.read(source, as_version=4)))
        if other in declared:
            names = sorted(set(names) | locked)
        if names:
            given[other] = names
    return given


def check_publishable(assignment: str, now: datetime, course: Path = REPO_ROOT) -> None:
    """Raise :class:`PublishRefused` when ``assignment`` must not be published at ``now``."""
    course = Path(course)
    settings = course_settings(course)
    if assignment not in settings.assignments:
        raise PublishRefused(
            f"{assignment} is not in c.GraspkitCourse.assignments of nbgrader_config.py"
        )
    release = notebook_path(course / "notebooks", assignment)
    if not release.exists():
        raise PublishRefused(f"{release} does not exist: run `make release ID={assignment}`")
    if not is_generated(release):
        raise PublishRefused(
            f"{release} differs from what `make release` wrote; run `make release "
            f"ID={assignment}` (it keeps the edited copy under kept/) and publish again"
        )
    due = settings.due
    for other, names in answers_given_away(assignment, course).items():
        if other not in due:
            raise PublishRefused(
                f"the release of {assignment} hands out {', '.join(names)} of {other}, "
                f"which has no due date in c.GraspkitCourse.due of nbgrader_config.py"
            )
        if parse_utc(due[other]) > now:
            raise PublishRefused(
                f"the release of {assignment} hands out working {', '.join(names)}, answers "
                f"of {other}, which is open until {due[other]}; publish it after that date "
                f"(or change c.GraspkitCourse.due in nbgrader_config.py)"
            )


def publish(assignment: str, now: datetime | None = None, course: Path = REPO_ROOT) -> None:
    """Check, then ``nbgrader release_assignment`` (again if it was published before)."""
    now = datetime.now(UTC).replace(tzinfo=None) if now is None else now
    check_publishable(assignment, now, course)
    try:
        Course(course).nbgrader("release_assignment", assignment, "--force")
    except NbgraderFailed as failed:  # the exchange refused (graspkit.exchange says why)
        if not failed.reasons:
            raise
        raise PublishRefused("; ".join(failed.reasons)) from None


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point: ``python -m gradertests.course.publish ASSIGNMENT``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignment")
    parser.add_argument("--course", type=Path, default=REPO_ROOT)
    args = parser.parse_args(argv)
    try:
        publish(args.assignment, course=args.course)
    except PublishRefused as refused:
        print(f"not published: {refused}", file=sys.stderr)
        return 1
    exchange = exchange_root(load_config(args.course))
    print(f"published {args.assignment} to {exchange}: students fetch it from the Assignment List")
    return 0


if __name__ == "__main__":
    sys.exit(main())
