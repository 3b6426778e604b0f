"""The course's configuration, read through nbgrader's and traitlets' own objects.

``nbgrader_config.py`` at the course root is the one place a course is configured: nbgrader's
settings (``c.CourseDirectory...``, ``c.Execute.timeout``, ``c.Exchange.root``, the gradebook's
``c.CourseDirectory.db_url``) and the kit's. Every kit command reads it here, once.
"""

from __future__ import annotations

import functools
from pathlib import Path

from traitlets.config import Config

__all__ = ["gradebook_url", "load_config"]


@functools.cache
def _load(root: Path) -> Config:
    from traitlets.config.loader import PyFileConfigLoader

    return PyFileConfigLoader("nbgrader_config.py", path=str(root)).load_config()


def load_config(course_root: Path) -> Config:
    """The course's ``nbgrader_config.py`` as a traitlets ``Config`` (read once per process).

    A copy is returned, so a caller may change it without changing anyone else's.
    """
    return Config(_load(Path(course_root).resolve()).copy())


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
