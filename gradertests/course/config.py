"""The course's configuration, read through nbgrader's and traitlets' own objects.

``nbgrader_config.py`` at the course root is the one place a course is configured: nbgrader's
settings (``c.CourseDirectory...``, ``c.Execute.timeout``, ``c.Exchange.root``, the gradebook's
``c.CourseDirectory.db_url``) and the kit's, which are the traits of two configurables here:
:class:`GraspkitCourse` (the assignments, their due dates, what a release hands out) and
:class:`GraspkitGrade` (the course secret of ``make grade``). Every kit command reads the file
here, with traitlets' loader; nothing else executes it.
"""

from __future__ import annotations

import difflib
import functools
import os
from pathlib import Path
from typing import TypeVar

from traitlets import Dict, List, TraitError, Unicode, validate
from traitlets.config import Config, Configurable

__all__ = [
    "GraspkitCourse",
    "GraspkitGrade",
    "configured",
    "course_settings",
    "exchange_root",
    "gradebook_url",
    "load_config",
]


class GraspkitCourse(Configurable):
    """The kit's course settings: ``c.GraspkitCourse.<trait>`` in ``nbgrader_config.py``.

    Examples
    --------
    >>> c = Config()
    >>> c.GraspkitCourse.assignments = ["01_convex_optimization", "02_wrenches"]
    >>> c.GraspkitCourse.due = {"02_wrenches": "2027-02-19 23:59:00 UTC"}
    >>> course = GraspkitCourse(config=c)
    >>> course.assignments, course.gives_away
    (['01_convex_optimization', '02_wrenches'], {})
    >>> c.GraspkitCourse.due = {"02_wrenches": "end of February"}
    >>> GraspkitCourse(config=c)
    Traceback (most recent call last):
    ...
    traitlets.traitlets.TraitError: c.GraspkitCourse.due: the due date of 02_wrenches is not
    a date, got 'end of February'
    """

    assignments = List(
        Unicode(),
        help="The course's assignment ids, in teaching order. nbgrader learns of an assignment "
        "when `nbgrader generate_assignment` first runs on it; the kit's commands read this list.",
    ).tag(config=True)

    due = Dict(
        value_trait=Unicode(),
        help="When each assignment is due, {assignment id: date}, for example "
        "'2027-02-05 23:59:00 UTC'. nbgrader's gradebook gets these dates (`make grade`, "
        "`nbgrader generate_assignment`), so the formgrader, `grades.csv` and nbgrader's late "
        "penalties go by them; `make publish` refuses a release that hands out answers of an "
        "assignment not yet past its due date.",
    ).tag(config=True)

    gives_away = Dict(
        value_trait=List(Unicode()),
        help="{assignment id: [earlier assignment ids]}: the assignments whose answers the "
        "locked cells of a release hand out under other names than their graded functions "
        "(functions of the same name are found without it).",
    ).tag(config=True)

    staff_group = Unicode(
        "",
        help="The unix group of the course's staff, for example 'graspkit-staff'. With it, "
        "what `make collect`, `make grade` and `make release-feedback` write (submitted/, "
        "autograded/, feedback/, reports/, the gradebook, grades.csv) is the group's: folders "
        "2770, files 0660. Empty: the owner's only (folders 0700, files 0600).",
    ).tag(config=True)

    @validate("due")
    def _dates(self, proposal: dict) -> dict:
        from nbgrader.utils import parse_utc

        for assignment, date in proposal["value"].items():
            try:
                parse_utc(date)
            except (ValueError, OverflowError) as error:
                raise TraitError(
                    f"c.GraspkitCourse.due: the due date of {assignment} is not a date, "
                    f"got {date!r}"
                ) from error
        return proposal["value"]


class GraspkitGrade(Configurable):
    """The kit's grading settings: ``c.GraspkitGrade.<trait>`` in ``nbgrader_config.py``."""

    secret_file = Unicode(
        "",
        help="A staff-only file outside the repository holding the course secret: with it, "
        "every student's hidden inputs are their own (the environment variable "
        "GRASPKIT_SECRET_FILE overrides this path). Empty: the seeds written in the notebook.",
    ).tag(config=True)


@functools.cache
def _load(root: Path, text: bytes) -> Config:
    from traitlets.config.loader import PyFileConfigLoader

    return PyFileConfigLoader("nbgrader_config.py", path=str(root)).load_config()


def load_config(course_root: Path) -> Config:
    """The course's ``nbgrader_config.py`` as a traitlets ``Config``.

    It is executed once per process, and again when its text changed. A copy is returned, so a
    caller may change it without changing anyone else's.
    """
    root = Path(course_root).resolve()
    return Config(_load(root, (root / "nbgrader_config.py").read_bytes()).copy())


Settings = TypeVar("Settings", GraspkitCourse, GraspkitGrade)


def configured(kind: type[Settings], config: Config) -> Settings:
    """The kit's ``kind`` of settings from ``config``, refusing a setting it does not have.

    traitlets checks the type of every setting; a name the kit does not know would only be
    warned about, and a misspelled due date or secret file must not go unnoticed.

    Examples
    --------
    >>> c = Config()
    >>> c.GraspkitCourse.assignment = ["01_convex_optimization"]
    >>> configured(GraspkitCourse, c)
    Traceback (most recent call last):
    ...
    ValueError: c.GraspkitCourse.assignment is not a setting of the kit; did you mean
    c.GraspkitCourse.assignments?
    """
    section = kind.__name__
    known = kind.class_trait_names(config=True)
    for name in config[section] if section in config else []:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean c.{section}.{close[0]}?" if close else ""
            raise ValueError(f"c.{section}.{name} is not a setting of the kit{hint}")
    return kind(config=config)


def course_settings(course_root: Path) -> GraspkitCourse:
    """The kit's settings of the course at ``course_root`` (``c.GraspkitCourse`` of its config).

    Raises ``ValueError`` naming the file and the setting when one is unknown or of a wrong type.
    """
    where = Path(course_root) / "nbgrader_config.py"
    try:
        return configured(GraspkitCourse, load_config(course_root))
    except (TraitError, ValueError) as error:
        raise ValueError(f"{where}: {error}") from error


def exchange_root(config: Config) -> Path:
    """The exchange folder: nbgrader's ``c.Exchange.root``.

    Examples
    --------
    >>> c = Config()
    >>> c.Exchange.root = "/srv/nbgrader/exchange"
    >>> exchange_root(c)
    PosixPath('/srv/nbgrader/exchange')
    """
    from nbgrader.exchange.default import Exchange

    return Path(os.path.expanduser(Exchange(config=config).root))


def gradebook_url(config: Config, course_root: Path) -> str:
    """The gradebook's database URL: ``c.CourseDirectory.db_url``, else nbgrader's default.

    Examples
    --------
    >>> c = Config()
    >>> gradebook_url(c, Path("/srv/course"))
    'sqlite:////srv/course/gradebook.db'
    >>> c.CourseDirectory.db_url = "sqlite:////var/lib/grades.db"
    >>> gradebook_url(c, Path("/srv/course"))
    'sqlite:////var/lib/grades.db'
    """
    from nbgrader.coursedir import CourseDirectory

    return CourseDirectory(config=config, root=str(course_root)).db_url
