"""One open nbgrader gradebook per process, for every step of ``make grade`` that needs one.

nbgrader's preprocessors that read or write the gradebook (``OverwriteCells``,
``OverwriteKernelspec``, ``SaveAutoGrades``, ``AssignLatePenalties``, ``GetGrades``) each
open a new ``nbgrader.api.Gradebook`` for every notebook: a new SQLAlchemy engine, and
nbgrader's check that every table of its schema exists. The classes here are those
preprocessors, unchanged in what they read and write, taking the gradebook a run of
``make grade`` keeps open (:func:`shared_gradebook`) instead; outside one, each opens and
closes its own as nbgrader's do. Each ends its session when its notebook is done, so no
transaction (and no SQLite lock) is held between notebooks while formgrader or another
process use the same database.

The URL is nbgrader's own: ``resources["nbgrader"]["db_url"]``, which ``make grade``
fills from ``c.CourseDirectory.db_url`` (:func:`gradertests.course.config.gradebook_url`)
and nbgrader's converters from their ``CourseDirectory``.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator

from nbgrader import preprocessors as nbgrader_steps
from nbgrader.api import Gradebook
from nbgrader.preprocessors import NbGraderPreprocessor

__all__ = [
    "AssignLatePenalties",
    "CellLookups",
    "OverwriteCells",
    "OverwriteKernelspec",
    "SaveAutoGrades",
    "ids_of",
    "notebook_session",
    "one_transaction",
    "shared_gradebook",
]

_OPEN: dict[tuple[int, str], Gradebook] = {}


@contextlib.contextmanager
def shared_gradebook(db_url: str) -> Iterator[Gradebook]:
    """For the length of the block, one open gradebook at ``db_url`` for this process.

    Opened (engine made, nbgrader's schema checked) once, and closed at the end of the
    outermost such block; every :func:`notebook_session` inside uses it. Keyed by process:
    a worker forked inside the block opens its own, so a database connection is never
    used on both sides of a fork.
    """
    key = (os.getpid(), db_url)
    opened = key not in _OPEN
    if opened:
        _OPEN[key] = Gradebook(db_url)
    try:
        yield _OPEN[key]
    finally:
        if opened:
            _OPEN.pop(key).close()


@contextlib.contextmanager
def notebook_session(db_url: str) -> Iterator[Gradebook]:
    """The gradebook for the work on one notebook; its session ends afterwards.

    Inside :func:`shared_gradebook`, the shared one (what was not committed is rolled
    back, as when nbgrader closes its own); elsewhere (a formgrader server, plain
    ``nbgrader generate_feedback``) a gradebook of its own, closed afterwards, as
    nbgrader's steps do.
    """
    gradebook = _OPEN.get((os.getpid(), db_url))
    if gradebook is None:
        with Gradebook(db_url) as own:
            yield own
        return
    try:
        yield gradebook
    finally:
        gradebook.db.remove()


class CellLookups:
    """A gradebook whose lookups of one notebook's cells come from a few queries, not one each.

    nbgrader's steps ask the gradebook for each cell of a notebook in turn (``find_grade``,
    ``find_comment``, ``find_source_cell``, ``find_graded_cell``; ``find_notebook`` twice):
    a query built and run per cell. Here the cells of the one notebook a step is working on
    are read up front, one query per kind, and those lookups are answered from them: the
    same objects, in the same session. A lookup of anything else, and every other
    attribute, is the gradebook's.
    """

    def __init__(
        self, gradebook: Gradebook, notebook: str, assignment: str, student: str | None = None
    ) -> None:
        self.gradebook, self.ids = gradebook, (notebook, assignment)
        self.found: dict[tuple, object] = {}
        self.student = student

    def __getattr__(self, name: str):
        return getattr(self.gradebook, name)

    def with_source_cells(self) -> CellLookups:
        """Read the source notebook's source cells and graded cells (grade and task cells)."""
        from nbgrader.api import GradeCell, TaskCell

        notebook = self.gradebook.find_notebook(*self.ids)
        self.found[("notebook", *self.ids)] = notebook
        for cell in notebook.source_cells:  # loaded once, for nbgrader's missing-cell steps too
            self.found[("source", cell.name, *self.ids)] = cell
        for table in (TaskCell, GradeCell):  # whole rows: their max_score without a query each
            for cell in self.gradebook.db.query(table).filter(table.notebook_id == notebook.id):
                self.found[("graded", cell.name, *self.ids)] = cell
        return self

    def with_entries(self, submitted=None) -> CellLookups:
        """Read the submitted notebook's grades (with their ``max_score``) and comments."""
        from nbgrader.api import BaseCell, Comment, Grade
        from sqlalchemy.orm import undefer

        submitted = submitted or self.gradebook.find_submission_notebook(*self.ids, self.student)
        for kind, table, options in (
            ("grade", Grade, [undefer(Grade.max_score)]),
            ("comment", Comment, []),
        ):
            rows = (
                self.gradebook.db.query(table, BaseCell.name)
                .join(BaseCell, BaseCell.id == table.cell_id)
                .filter(table.notebook_id == submitted.id)
                .options(*options)
            )
            for entry, name in rows:
                self.found[(kind, name, *self.ids, self.student)] = entry
        return self

    def _found(self, kind: str, method: str, *ids: str):
        """What the read-up-front cells hold for ``(kind, *ids)``; else the gradebook's answer."""
        return self.found.get((kind, *ids)) or getattr(self.gradebook, method)(*ids)

    def find_notebook(self, name: str, assignment: str):
        """As nbgrader's ``Gradebook.find_notebook``."""
        return self._found("notebook", "find_notebook", name, assignment)

    def find_grade(self, grade_cell: str, notebook: str, assignment: str, student: str):
        """As nbgrader's ``Gradebook.find_grade``."""
        return self._found("grade", "find_grade", grade_cell, notebook, assignment, student)

    def find_comment(self, solution_cell: str, notebook: str, assignment: str, student: str):
        """As nbgrader's ``Gradebook.find_comment``."""
        return self._found("comment", "find_comment", solution_cell, notebook, assignment, student)

    def find_source_cell(self, name: str, notebook: str, assignment: str):
        """As nbgrader's ``Gradebook.find_source_cell``."""
        return self._found("source", "find_source_cell", name, notebook, assignment)

    def find_graded_cell(self, name: str, notebook: str, assignment: str):
        """As nbgrader's ``Gradebook.find_graded_cell`` (a grade cell before a task cell)."""
        return self._found("graded", "find_graded_cell", name, notebook, assignment)


def ids_of(step: NbGraderPreprocessor, resources: dict) -> str:
    """Set the ids nbgrader's steps read from ``resources``; return the gradebook URL."""
    ids = resources["nbgrader"]
    step.notebook_id, step.assignment_id = ids["notebook"], ids["assignment"]
    step.student_id = ids.get("student")
    return ids["db_url"]


class OverwriteCells(nbgrader_steps.OverwriteCells):
    """nbgrader's ``OverwriteCells`` on the shared gradebook, its cells read up front."""

    def preprocess(self, nb, resources):
        """Restore locked and test cells (and missing ones) from the source notebook."""
        with notebook_session(ids_of(self, resources)) as gradebook:
            lookups = CellLookups(gradebook, self.notebook_id, self.assignment_id)
            self.gradebook = lookups.with_source_cells()
            nb, resources = NbGraderPreprocessor.preprocess(self, nb, resources)
            if self.add_missing_cells:
                nb, resources = self.add_missing_grade_cells(nb, resources)
                nb, resources = self.add_missing_task_cells(nb, resources)
        return nb, resources


class OverwriteKernelspec(nbgrader_steps.OverwriteKernelspec):
    """nbgrader's ``OverwriteKernelspec`` on the shared gradebook."""

    def preprocess(self, nb, resources):
        """Give the notebook the kernelspec of the source notebook, when it has one."""
        with notebook_session(ids_of(self, resources)) as gradebook:
            kernelspec = gradebook.find_notebook(self.notebook_id, self.assignment_id).kernelspec
        if kernelspec is not None and json.loads(kernelspec):
            nb.metadata["kernelspec"] = json.loads(kernelspec)
        return nb, resources


@contextlib.contextmanager
def one_transaction(gradebook: Gradebook) -> Iterator[None]:
    """The block's writes committed together at its end, though nbgrader commits each one.

    Inside the block a commit of ``gradebook.db`` does nothing: nbgrader's session flushes
    the writes before each query that follows (``autoflush``), and the block commits them
    all once when it ends without an error. When it fails, nothing of it is committed.
    """
    session = gradebook.db
    session.commit = lambda: None  # an attribute of this session, over the class's method
    try:
        yield
    finally:
        del session.commit
    session.commit()


class SaveAutoGrades(nbgrader_steps.SaveAutoGrades):
    """nbgrader's ``SaveAutoGrades`` (its cell by cell scores and comments), shared gradebook.

    The notebook's grades and comments are read up front (:class:`CellLookups`).
    nbgrader commits after every cell; here a notebook's scores and comments are one
    transaction (:func:`one_transaction`), so saving that fails half way through a
    notebook leaves none of its scores in the gradebook.
    """

    def preprocess(self, nb, resources):
        """Save each graded cell's automatic score and each answer's automatic comment."""
        with notebook_session(ids_of(self, resources)) as gradebook:
            with one_transaction(gradebook):
                ids = (self.notebook_id, self.assignment_id, self.student_id)
                self.gradebook = CellLookups(gradebook, *ids).with_entries()
                return NbGraderPreprocessor.preprocess(self, nb, resources)


class AssignLatePenalties(nbgrader_steps.AssignLatePenalties):
    """nbgrader's ``AssignLatePenalties`` on the shared gradebook."""

    def preprocess(self, nb, resources):
        """Set the notebook's late penalty from its submission's lateness (none: zero)."""
        self.init_plugin()
        with notebook_session(ids_of(self, resources)) as self.gradebook:
            nb, resources = NbGraderPreprocessor.preprocess(self, nb, resources)
            late = self.gradebook.find_submission(self.assignment_id, self.student_id)
            notebook = self.gradebook.find_submission_notebook(
                self.notebook_id, self.assignment_id, self.student_id
            )
            notebook.late_submission_penalty = None
            if late.total_seconds_late > 0:
                self.log.warning("%s is %s seconds late", late, late.total_seconds_late)
                penalty = self.plugin_inst.late_submission_penalty(
                    self.student_id, notebook.score, late.total_seconds_late
                )
                self.log.warning("Late submission penalty: %s", penalty)
                if penalty is not None:
                    notebook.late_submission_penalty = self._check_late_penalty(notebook, penalty)
            self.gradebook.db.commit()
        return nb, resources
