"""The course's nbgrader exchange, trusting nothing a student wrote.

nbgrader moves assignments, submissions and feedback through a shared folder (the
exchange) with the classes of :mod:`nbgrader.exchange.default`; nbgrader picks them
through ``c.ExchangeFactory``. This package holds the kit's subclasses of those, for
both sides of a course:

- students (the student environment, ``make lab``): :data:`STUDENT_EXCHANGE`;
- staff (``nbgrader_config.py`` of the course, the formgrader): :data:`STAFF_EXCHANGE`.

One module per step: :mod:`~graspkit.exchange.submit` (:class:`PrivateSubmit` and
:class:`PrivateList`, the student's), :mod:`~graspkit.exchange.release`
(:class:`SafeReleaseAssignment`), :mod:`~graspkit.exchange.collect` (:class:`SafeCollect`)
and :mod:`~graspkit.exchange.feedback` (:class:`SafeReleaseFeedback`), staff's; each
says what it refuses. :mod:`~graspkit.exchange.folders` holds the folders' modes,
:mod:`~graspkit.exchange.entry` the copy that follows no link,
:mod:`~graspkit.exchange.submission` what nbgrader's submit writes.

It holds no answer and nothing of the course: it lives in the student library so that
a student's Jupyter (which has no ``gradertests``) submits and fetches with it.

Examples
--------
>>> sorted(STAFF_EXCHANGE) == sorted(set(STAFF_EXCHANGE))
True
>>> all(path.startswith("graspkit.exchange.") for path in STUDENT_EXCHANGE.values())
True
"""

from __future__ import annotations

from .collect import SafeCollect
from .feedback import SafeReleaseFeedback
from .release import SafeReleaseAssignment
from .submit import PrivateList, PrivateSubmit

__all__ = [
    "STAFF_EXCHANGE",
    "STUDENT_EXCHANGE",
    "SafeCollect",
    "SafeReleaseAssignment",
    "SafeReleaseFeedback",
    "PrivateList",
    "PrivateSubmit",
    "configure",
]


#: ``c.ExchangeFactory`` settings of a student's Jupyter: trait name -> dotted class path.
STUDENT_EXCHANGE: dict[str, str] = {
    "submit": "graspkit.exchange.PrivateSubmit",
    "list": "graspkit.exchange.PrivateList",
}

#: ``c.ExchangeFactory`` settings of the course (staff's nbgrader and formgrader).
STAFF_EXCHANGE: dict[str, str] = {
    **STUDENT_EXCHANGE,
    "collect": "graspkit.exchange.SafeCollect",
    "release_assignment": "graspkit.exchange.SafeReleaseAssignment",
    "release_feedback": "graspkit.exchange.SafeReleaseFeedback",
}


def configure(c, classes: dict[str, str]) -> None:
    """Set ``c.ExchangeFactory`` of an nbgrader config ``c`` to ``classes``.

    Examples
    --------
    >>> from traitlets.config import Config
    >>> c = Config()
    >>> configure(c, STUDENT_EXCHANGE)
    >>> c.ExchangeFactory.submit
    'graspkit.exchange.PrivateSubmit'
    """
    for trait, path in classes.items():
        setattr(c.ExchangeFactory, trait, path)
