"""Staff-only course folders: the modes of what the kit's staff commands write.

``make collect``, ``make grade`` and ``make release-feedback`` write the course's private
records: ``submitted/``, ``autograded/``, ``feedback/``, ``reports/``, the gradebook (the
SQLite file that ``c.CourseDirectory.db_url`` names, with its journal) and ``grades.csv``
(:func:`staff_paths`). Each command starts with :func:`prepare_staff_only` (the record
folders made with the staff modes, so nothing written in them is reachable by others) and
ends with :func:`make_staff_only`, a pass over those paths that gives every entry the
staff modes; ``make collect`` and ``make release-feedback`` also run nbgrader under the
staff umask (``make grade`` cannot: its sandboxed children, an unprivileged uid of their
own, read what the grader writes for them). The pass is needed as well: nbgrader sets some
modes itself (``nbgrader collect`` copies, with ``shutil.copytree``, the modes of the
student's inbound entry, so a submission is ``0777`` when she submitted with a umask of 0).

- No staff group (``c.GraspkitCourse.staff_group`` empty): folders ``0700``, files ``0600``,
  umask ``077``: the owner only.
- A staff group: folders ``2770`` (what is made in them inherits the group), files
  ``0660``, umask ``007``, and every entry is given to the group.

Nothing else of the course folder is touched (not ``work/``, not the exchange, not the
folder itself: its mode is the server's set-up, see the README's "On a shared server").
``make check-course`` (:mod:`gradertests.course.check`) shows what a student can reach.

    python -m gradertests.course.permissions [--course DIR] nbgrader ARGS...

runs ``nbgrader ARGS`` in the course folder under the staff umask, then the pass.
"""

from __future__ import annotations

import argparse
import grp
import os
import stat
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from traitlets.config import Config

from gradertests.course.config import GraspkitCourse, configured, gradebook_url, load_config
from graspkit.exchange.folders import user_name

__all__ = [
    "StaffModes",
    "gradebook_file",
    "make_staff_only",
    "prepare_staff_only",
    "record_folders",
    "say_problems",
    "staff_modes",
    "staff_paths",
]


@dataclass(frozen=True)
class StaffModes:
    """The modes of the course's private records: the owner's, or a staff group's.

    Examples
    --------
    >>> alone = StaffModes()
    >>> oct(alone.folder), oct(alone.file), oct(alone.umask)
    ('0o700', '0o600', '0o77')
    >>> shared = StaffModes(gid=1234)
    >>> oct(shared.folder), oct(shared.file), oct(shared.umask)
    ('0o2770', '0o660', '0o7')
    """

    gid: int | None = None  # the staff group, or None: the owner only

    @property
    def folder(self) -> int:
        """The mode of a folder."""
        return 0o700 if self.gid is None else 0o2770

    @property
    def file(self) -> int:
        """The mode of a file."""
        return 0o600 if self.gid is None else 0o660

    @property
    def umask(self) -> int:
        """The umask of the staff commands."""
        return 0o077 if self.gid is None else 0o007


def staff_modes(config: Config) -> StaffModes:
    """The staff modes of a course config: its ``c.GraspkitCourse.staff_group``.

    Examples
    --------
    >>> staff_modes(Config())
    StaffModes(gid=None)
    >>> c = Config()
    >>> c.GraspkitCourse.staff_group = "no-such-group"
    >>> staff_modes(c)
    Traceback (most recent call last):
    ...
    ValueError: c.GraspkitCourse.staff_group: expected the name of a unix group, got 'no-such-group'
    """
    name = configured(GraspkitCourse, config).staff_group
    if not name:
        return StaffModes()
    try:
        return StaffModes(gid=grp.getgrnam(name).gr_gid)
    except KeyError:
        raise ValueError(
            f"c.GraspkitCourse.staff_group: expected the name of a unix group, got {name!r}"
        ) from None


def gradebook_file(url: str) -> Path | None:
    """The file of a SQLite gradebook URL, or None for a database that is not a file.

    Examples
    --------
    >>> gradebook_file("sqlite:////srv/course/gradebook.db")
    PosixPath('/srv/course/gradebook.db')
    >>> gradebook_file("postgresql://grader@db.example/graspkit") is None
    True
    """
    from sqlalchemy.engine import make_url

    parsed = make_url(url)
    if not parsed.drivername.startswith("sqlite") or parsed.database in (None, "", ":memory:"):
        return None
    return Path(parsed.database)


def record_folders(course_root: Path, config: Config) -> list[Path]:
    """The folders of the course's records: nbgrader's three, and the class reports.

    Examples
    --------
    >>> [p.name for p in record_folders(Path("/srv/course"), Config())]
    ['submitted', 'autograded', 'feedback', 'reports']
    """
    from nbgrader.coursedir import CourseDirectory

    root = Path(course_root)
    coursedir = CourseDirectory(config=config, root=str(root))
    folders = [
        coursedir.submitted_directory,
        coursedir.autograded_directory,
        coursedir.feedback_directory,
    ]
    return [root / folder for folder in folders] + [root / "reports"]


def staff_paths(course_root: Path, config: Config) -> list[Path]:
    """The course's private records: what the staff commands write.

    Examples
    --------
    >>> paths = staff_paths(Path("/srv/course"), Config())
    >>> [str(p) for p in paths]  # doctest: +NORMALIZE_WHITESPACE
    ['/srv/course/submitted', '/srv/course/autograded', '/srv/course/feedback',
     '/srv/course/reports', '/srv/course/grades.csv', '/srv/course/gradebook.db',
     '/srv/course/gradebook.db-journal', '/srv/course/gradebook.db-wal',
     '/srv/course/gradebook.db-shm']
    """
    root = Path(course_root)
    paths = [*record_folders(root, config), root / "grades.csv"]
    database = gradebook_file(gradebook_url(config, root))
    if database is not None:  # SQLite's journals take the database's mode
        paths += [database.with_name(database.name + end) for end in ("", "-journal", "-wal")]
        paths.append(database.with_name(database.name + "-shm"))
    return paths


def _fix(path: Path, modes: StaffModes) -> str | None:
    """Give one entry the staff modes (and group); None, or why it could not."""
    found = path.lstat()
    if stat.S_ISLNK(found.st_mode):  # chmod would follow it; a link is not ours to judge
        return None
    wanted = modes.folder if stat.S_ISDIR(found.st_mode) else modes.file
    try:
        if modes.gid is not None and found.st_gid != modes.gid:
            os.chown(path, -1, modes.gid, follow_symlinks=False)
        if stat.S_IMODE(found.st_mode) != wanted:
            os.chmod(path, wanted)
    except PermissionError:
        return (
            f"{path}: owned by {user_name(found.st_uid)}, mode {oct(stat.S_IMODE(found.st_mode))}; "
            f"it should be {oct(wanted)}"
        )
    return None


def _entries(top: Path):
    """``top`` and everything below it, without following links."""
    if not top.exists() and not top.is_symlink():
        return
    yield top
    for folder, dirs, files in os.walk(top):
        for name in dirs + files:
            yield Path(folder) / name


def make_staff_only(course_root: Path, config: Config | None = None) -> list[str]:
    """Give the course's private records (:func:`staff_paths`) the staff modes.

    Returns what could not be changed (an entry of another owner, which only its owner or
    root may change), one sentence each; an empty list when everything is staff-only.
    """
    config = load_config(course_root) if config is None else config
    modes = staff_modes(config)
    problems = []
    for top in staff_paths(course_root, config):
        for path in _entries(top):
            problem = _fix(path, modes)
            if problem:
                problems.append(problem)
    return problems


def prepare_staff_only(course_root: Path, config: Config | None = None) -> list[str]:
    """Before a staff command: the record folders made (with the staff modes), then the pass.

    Whatever the command then writes inside ``submitted/``, ``autograded/``, ``feedback/``
    and ``reports/`` is out of others' reach from the start, even where the command cannot
    run under the staff umask (``make grade``: its sandboxed children, an unprivileged uid
    of their own, read what the grader writes for them).
    """
    config = load_config(course_root) if config is None else config
    modes = staff_modes(config)
    for folder in record_folders(course_root, config):
        if not folder.exists():
            folder.mkdir(parents=True)
            folder.chmod(modes.folder)
    return make_staff_only(course_root, config)


def say_problems(problems: list[str], stream=sys.stderr) -> None:
    """Tell staff which entries stayed readable by others than staff."""
    if problems:
        print(
            f"NOT STAFF-ONLY: {len(problems)} entries could not be given the staff modes "
            "(run the command as their owner, or fix them by hand):",
            file=stream,
        )
        for problem in problems:
            print(f"  {problem}", file=stream)


def main(argv: list[str] | None = None) -> int:
    """``python -m gradertests.course.permissions [--course DIR] nbgrader ARGS...``."""
    from gradertests.course.layout import REPO_ROOT, Course

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--course", type=Path, default=REPO_ROOT, help="the course folder")
    parser.add_argument("command", choices=["nbgrader"], help="the command to run")
    parser.add_argument("arguments", nargs=argparse.REMAINDER, help="its arguments")
    args = parser.parse_args(argv)
    course = Course(args.course)
    config = load_config(course.root)
    say_problems(prepare_staff_only(course.root, config))
    os.umask(staff_modes(config).umask)
    nbgrader = str(Path(sys.executable).parent / "nbgrader")
    status = subprocess.run(
        [nbgrader, *args.arguments], cwd=course.root, env=course.environment()
    ).returncode
    problems = make_staff_only(course.root, config)
    say_problems(problems)
    return status or (1 if problems else 0)


if __name__ == "__main__":
    sys.exit(main())
