"""Running the real nbgrader commands on a course directory.

A :class:`Course` is a folder laid out the way nbgrader expects (``solutions/`` as
the source directory, ``notebooks/`` as the release directory, ``submitted/``,
``autograded/``, ``feedback/`` and the gradebook, the SQLite ``gradebook.db`` unless
``c.CourseDirectory.db_url`` says otherwise), built from this repository's
``nbgrader_config.py`` and ``solutions/``. The release command, the
demo and the tests all go through it, so they run exactly what course staff run.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import nbformat

from gradertests.course.config import course_settings, gradebook_url, load_config

__all__ = [
    "REPO_ROOT",
    "Course",
    "CellScore",
    "NbgraderFailed",
    "all_assignments",
    "present_assignments",
    "notebook_path",
    "topic_of",
]

REPO_ROOT = Path(__file__).resolve().parents[2]


def all_assignments() -> list[str]:
    """The assignment ids of ``c.GraspkitCourse.assignments`` in this repository's config."""
    return list(course_settings(REPO_ROOT).assignments)


def present_assignments() -> list[str]:
    """The listed assignments that have a solution notebook in ``solutions/``."""
    return [a for a in all_assignments() if notebook_path(REPO_ROOT / "solutions", a).exists()]


def notebook_path(directory: Path, assignment: str) -> Path:
    """Where an assignment's notebook lives in a ``solutions/``-style directory."""
    return Path(directory) / assignment / f"{assignment}.ipynb"


def topic_of(assignment: str) -> str:
    """The module name of an assignment: ``01_convex_optimization`` -> ``convex_optimization``."""
    return assignment.split("_", 1)[1]


class NbgraderFailed(RuntimeError):
    """An nbgrader command of :meth:`Course.nbgrader` failed; :attr:`reasons` says why.

    Examples
    --------
    >>> log = ["[App | CRITICAL] no root", "[App | ERROR] release_assignment failed"]
    >>> failed = NbgraderFailed("it failed", chr(10).join(log))
    >>> failed.reasons
    ['no root']
    """

    def __init__(self, message: str, stderr: str) -> None:
        super().__init__(message)
        self.stderr = stderr

    @property
    def reasons(self) -> list[str]:
        """What nbgrader logged as CRITICAL: the reasons it gave for stopping."""
        marker = "| CRITICAL] "
        return [line.split(marker, 1)[1] for line in self.stderr.splitlines() if marker in line]


@dataclass(frozen=True)
class CellScore:
    """One graded cell of one submission, as nbgrader's gradebook holds it."""

    score: float | None
    max_score: float
    needs_manual_grade: bool


class Course:
    """A course directory on which nbgrader commands run.

    Parameters
    ----------
    root : path
        The course folder. :meth:`create` lays it out; an existing folder is reused.
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root).resolve()

    @classmethod
    def create(
        cls, root: Path, solutions: Path = REPO_ROOT / "solutions", source: Path = REPO_ROOT
    ) -> Course:
        """Lay out a scratch course folder with the config of ``source`` and ``solutions``.

        The scratch course keeps a gradebook of its own (``gradebook.db`` in ``root``) even
        when the config of ``source`` names another with ``c.CourseDirectory.db_url``, so a
        release, a demo class or a test never writes into the course's own grades.
        """
        root = Path(root)
        root.mkdir(parents=True, exist_ok=True)
        config = (Path(source) / "nbgrader_config.py").read_text()
        if "db_url" in load_config(source).CourseDirectory:
            own = f"sqlite:///{root.resolve() / 'gradebook.db'}"
            config += "\n# A scratch course of Course.create: its own gradebook.\n"
            config += f"c.CourseDirectory.db_url = {own!r}\n"
        (root / "nbgrader_config.py").write_text(config)
        link = root / "solutions"
        if not link.exists():
            link.symlink_to(Path(solutions).resolve(), target_is_directory=True)
        return cls(root)

    def environment(self) -> dict[str, str]:
        """The environment of nbgrader and its kernels: this Python, gradertests importable.

        ``MPLBACKEND`` is removed, so a kernel draws figures with matplotlib's inline
        backend as in Jupyter: the autograded notebooks and the feedback pages carry the
        student's figures.
        """
        env = dict(os.environ)
        bin_dir = str(Path(sys.executable).parent)
        env["PATH"] = bin_dir + os.pathsep + env.get("PATH", "")
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
        env.pop("MPLBACKEND", None)
        return env

    def nbgrader(self, *args: str) -> subprocess.CompletedProcess:
        """Run ``nbgrader ARGS`` in the course folder; raise with its log if it fails."""
        command = [str(Path(sys.executable).parent / "nbgrader"), *args]
        result = subprocess.run(
            command, cwd=self.root, env=self.environment(), capture_output=True, text=True
        )
        log = self.root / "nbgrader.log"
        with log.open("a") as handle:
            handle.write(f"$ {' '.join(args)}\n{result.stdout}{result.stderr}\n")
        if result.returncode != 0:
            raise NbgraderFailed(
                f"nbgrader {' '.join(args)} failed with exit code {result.returncode}; "
                f"see {log}:\n{result.stderr[-3000:]}",
                result.stderr,
            )
        return result

    def path(self, kind: str, assignment: str, student: str | None = None) -> Path:
        """The notebook of ``assignment`` in the folder ``kind`` of the course.

        ``kind`` is ``solutions`` or ``notebooks``, or, with a ``student``,
        ``submitted``, ``autograded`` or ``feedback`` (an HTML page).
        """
        base = self.root / kind if student is None else self.root / kind / student
        suffix = ".html" if kind == "feedback" else ".ipynb"
        return base / assignment / f"{assignment}{suffix}"

    def gradebook_url(self) -> str:
        """The course's gradebook: ``c.CourseDirectory.db_url`` of its config, or nbgrader's."""
        return gradebook_url(load_config(self.root), self.root)

    def generate_release(self, assignment: str) -> Path:
        """``nbgrader generate_assignment``: write the release notebook; return its path."""
        self.nbgrader("generate_assignment", assignment, "--force")
        return self.path("notebooks", assignment)

    def submit(self, student: str, assignment: str, notebook: nbformat.NotebookNode | str) -> Path:
        """Place a submission (a notebook, or raw file text) where nbgrader looks for it."""
        target = self.path("submitted", assignment, student)
        target.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(notebook, str):
            target.write_text(notebook)
        else:
            nbformat.write(notebook, target)
        (target.parent / "timestamp.txt").write_text("2026-12-01 12:00:00.000000 UTC")
        return target

    def autograde(self, assignment: str) -> None:
        """``nbgrader autograde`` every submission of ``assignment`` into the gradebook."""
        self.nbgrader("autograde", assignment, "--force", "--create")

    def generate_feedback(self, assignment: str) -> None:
        """``nbgrader generate_feedback``: one HTML page per graded submission."""
        self.nbgrader("generate_feedback", assignment, "--force")

    def export_grades(self, target: Path) -> Path:
        """``nbgrader export``: the gradebook as CSV at ``target``."""
        self.nbgrader("export", "--to", str(Path(target).resolve()))
        return Path(target)

    def scores(self, assignment: str) -> dict[str, dict[str, CellScore]]:
        """Every student's score per graded cell of ``assignment``, from the gradebook.

        One query for the class (walking nbgrader's objects costs two per cell); a student
        whose submission has no graded cells maps to ``{}``, and an assignment the gradebook
        does not know raises nbgrader's ``MissingEntry``.
        """
        from nbgrader.api import (
            BaseCell,
            Grade,
            Gradebook,
            SubmittedAssignment,
            SubmittedNotebook,
        )
        from sqlalchemy.orm import undefer

        result: dict[str, dict[str, CellScore]] = {}
        with Gradebook(self.gradebook_url()) as gradebook:
            found = gradebook.find_assignment(assignment)
            rows = (
                gradebook.db.query(SubmittedAssignment.student_id, BaseCell.name, Grade)
                .select_from(SubmittedAssignment)
                .outerjoin(SubmittedNotebook)
                .outerjoin(Grade, Grade.notebook_id == SubmittedNotebook.id)
                .outerjoin(BaseCell, BaseCell.id == Grade.cell_id)
                .filter(SubmittedAssignment.assignment_id == found.id)
                .options(undefer(Grade.max_score))
            )
            for student, name, grade in rows:
                cells = result.setdefault(student, {})
                if grade is not None:
                    cells[name] = CellScore(
                        grade.score, grade.max_score, bool(grade.needs_manual_grade)
                    )
        return result
