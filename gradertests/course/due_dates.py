"""Due dates: ``c.GraspkitCourse.due`` of ``nbgrader_config.py``, given to nbgrader's gradebook.

The config is the one place a due date is written; nbgrader keeps its own copy in the
gradebook (``Assignment.duedate``), from which the formgrader shows it, ``nbgrader export``
(``grades.csv``) writes it and ``AssignLatePenalties`` finds a submission late. Every kit
command that tells nbgrader of an assignment copies the config's date there: ``make grade``
(:func:`gradertests.grading.gradebook.ensure_assignment`, on every run) and every
``nbgrader generate_assignment`` (``make release``, the formgrader's Generate button), whose
steps in ``nbgrader_config.py`` end with :class:`SaveDueDate`.

An assignment without a date in the config keeps whatever date the gradebook has.
"""

from __future__ import annotations

from datetime import datetime

from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets.config import Config

from gradertests.course.config import GraspkitCourse, configured

__all__ = ["SaveDueDate", "due_date", "save_due_date"]


def due_date(config: Config, assignment: str) -> datetime | None:
    """When ``assignment`` is due by ``c.GraspkitCourse.due``, in UTC as nbgrader keeps it.

    nbgrader's gradebook stores dates as naive UTC (``nbgrader.utils.parse_utc``).

    Examples
    --------
    >>> c = Config()
    >>> c.GraspkitCourse.due = {"02_wrenches": "2027-02-19 23:59:00 UTC"}
    >>> due_date(c, "02_wrenches")
    datetime.datetime(2027, 2, 19, 23, 59)
    >>> due_date(c, "03_grasp_map") is None
    True
    >>> due_date(c, "")
    Traceback (most recent call last):
    ...
    ValueError: assignment: expected an assignment id, got ''
    """
    from nbgrader.utils import parse_utc

    if not isinstance(assignment, str) or not assignment:
        raise ValueError(f"assignment: expected an assignment id, got {assignment!r}")
    due = configured(GraspkitCourse, config).due.get(assignment)
    return None if due is None else parse_utc(due)


def save_due_date(gradebook, config: Config, assignment: str):
    """Create ``assignment`` in ``gradebook`` if needed, with the config's due date; return it.

    ``gradebook`` is an open ``nbgrader.api.Gradebook``; nbgrader's
    ``update_or_create_assignment`` writes the date (and commits).

    Examples
    --------
    >>> class Gradebook:  # what is asked of nbgrader's, shown
    ...     def update_or_create_assignment(self, name, **kwargs):
    ...         return name, kwargs
    >>> c = Config()
    >>> c.GraspkitCourse.due = {"02_wrenches": "2027-02-19 23:59:00 UTC"}
    >>> save_due_date(Gradebook(), c, "02_wrenches")
    ('02_wrenches', {'duedate': datetime.datetime(2027, 2, 19, 23, 59)})
    >>> save_due_date(Gradebook(), c, "03_grasp_map")  # no date: the gradebook's is kept
    ('03_grasp_map', {})
    """
    due = due_date(config, assignment)
    if due is None:
        return gradebook.update_or_create_assignment(assignment)
    return gradebook.update_or_create_assignment(assignment, duedate=due)


class SaveDueDate(NbGraderPreprocessor):
    """A step of ``nbgrader generate_assignment``: the gradebook gets the config's due date.

    Listed in ``c.GenerateAssignment.preprocessors`` of ``nbgrader_config.py`` (after
    nbgrader's ``SaveCells``, which registers the notebook), so every generation of an
    assignment, from the command line, ``make release`` or the formgrader, gives the
    gradebook the due date of ``c.GraspkitCourse.due``. The notebook is not changed.
    """

    def preprocess(self, nb, resources):
        """Write the assignment's due date into the gradebook of ``resources``."""
        from nbgrader.api import Gradebook

        ids = resources["nbgrader"]
        with Gradebook(ids["db_url"]) as gradebook:
            save_due_date(gradebook, self.config, ids["assignment"])
        return nb, resources
