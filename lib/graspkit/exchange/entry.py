"""Copy an inbound entry without following anything a student could have planted.

nbgrader's collect copies an entry with ``shutil.copytree`` in staff's process, which
follows symbolic links: a link to ``/proc/self/cwd/solutions/...`` arrives as the answer
key. :func:`copy_entry` walks the entry through open folder descriptors instead: every
name is opened relative to its folder with ``O_NOFOLLOW`` (a link is never followed,
even one swapped in after a check), special files (fifos, sockets, devices) are never
opened, and each opened object is checked with ``fstat``: it is the object first looked
at, it is a regular file or a folder, and its owner is the student (so a hard link to a
file of someone else is refused). Limits on sizes, counts and depth are enforced while
copying, so nothing a student can grow is read beyond them.
"""

from __future__ import annotations

import errno
import fnmatch
import os
import pwd
import stat
from dataclasses import dataclass, field
from pathlib import Path

from .folders import user_name
from .submission import Refused

__all__ = ["Limits", "copy_entry", "student_uid"]

_READ = os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
_WRITE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
_CHUNK = 1 << 20


@dataclass(frozen=True)
class Limits:
    """What one entry may hold: sizes in bytes, counts, depth, and nbgrader's globs.

    ``ignore`` and ``include`` are nbgrader's ``CourseDirectory.ignore`` and ``include``:
    an ignored name (or a file not included) is skipped without being opened.
    """

    max_file_bytes: int = 100_000_000
    max_total_bytes: int = 100_000_000
    max_files: int = 1000
    max_depth: int = 10
    ignore: tuple[str, ...] = ()
    include: tuple[str, ...] = ("*",)

    def skips(self, name: str, is_dir: bool) -> bool:
        """True when nbgrader's globs leave ``name`` out of a copy.

        Examples
        --------
        >>> limits = Limits(ignore=("__pycache__", "*.pyc"), include=("*.ipynb", "*.txt"))
        >>> limits.skips("__pycache__", True), limits.skips("data", True)
        (True, False)
        >>> limits.skips("a.ipynb", False), limits.skips("a.csv", False)
        (False, True)
        """
        if any(fnmatch.fnmatch(name, glob) for glob in self.ignore):
            return True
        return not is_dir and not any(fnmatch.fnmatch(name, glob) for glob in self.include)


@dataclass
class _Walk:
    """The state of one copy: whose entry it is, what has been read so far."""

    student: str
    uid: int
    limits: Limits
    files: int = 0
    total_bytes: int = 0
    latest_change: float = field(default=0.0)

    def count(self, where: str) -> None:
        self.files += 1
        if self.files > self.limits.max_files:
            raise Refused(f"holds more than {self.limits.max_files} files and folders ({where})")

    def read(self, where: str, size: int, file_bytes: int) -> None:
        self.total_bytes += size
        if file_bytes > self.limits.max_file_bytes:
            raise Refused(f"{where} is larger than {self.limits.max_file_bytes} bytes")
        if self.total_bytes > self.limits.max_total_bytes:
            raise Refused(f"holds more than {self.limits.max_total_bytes} bytes")


def _kind(status: os.stat_result) -> str:
    for test, kind in (
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISFIFO, "a fifo"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a device"),
        (stat.S_ISBLK, "a device"),
    ):
        if test(status.st_mode):
            return kind
    return "not a regular file or folder"


def _look(folder: int, name: str, where: str) -> os.stat_result:
    """The ``lstat`` of ``name`` in the folder descriptor ``folder``, if a file or folder."""
    before = os.stat(name, dir_fd=folder, follow_symlinks=False)
    if not (stat.S_ISREG(before.st_mode) or stat.S_ISDIR(before.st_mode)):
        raise Refused(f"{where} is {_kind(before)}: only regular files and folders are taken")
    return before


def _open(
    folder: int, name: str, where: str, walk: _Walk, before: os.stat_result
) -> tuple[int, os.stat_result]:
    """Open what :func:`_look` saw as ``before``, refusing anything but that, the student's."""
    flags = _READ | (os.O_DIRECTORY if stat.S_ISDIR(before.st_mode) else 0)
    try:
        fd = os.open(name, flags, dir_fd=folder)
    except OSError as error:
        if error.errno in (errno.ELOOP, errno.ENOTDIR, errno.ENOENT, errno.ENXIO):
            raise Refused(f"{where} changed while it was being read") from None
        raise Refused(f"{where} cannot be read ({error.strerror})") from None
    status = os.fstat(fd)
    problem = None
    if not os.path.samestat(before, status) or status.st_mode != before.st_mode:
        problem = f"{where} changed while it was being read"
    elif status.st_uid != walk.uid:
        problem = f"{where} is owned by {user_name(status.st_uid)}, not by {walk.student}"
    if problem:
        os.close(fd)
        raise Refused(problem)
    walk.latest_change = max(walk.latest_change, status.st_ctime)
    return fd, status


def _copy_file(source: int, folder: int, name: str, where: str, walk: _Walk) -> None:
    target = os.open(name, _WRITE, 0o600, dir_fd=folder)
    try:
        copied = 0
        while chunk := os.read(source, _CHUNK):
            copied += len(chunk)
            walk.read(where, len(chunk), copied)
            os.write(target, chunk)
    finally:
        os.close(target)


def _copy_folder(source: int, target: int, where: str, depth: int, walk: _Walk) -> None:
    if depth > walk.limits.max_depth:
        raise Refused(f"{where} is more than {walk.limits.max_depth} folders deep")
    for entry in sorted(os.scandir(source), key=lambda entry: entry.name):
        path = f"{where}/{entry.name}"
        before = _look(source, entry.name, path)
        if walk.limits.skips(entry.name, stat.S_ISDIR(before.st_mode)):
            continue
        walk.count(path)
        fd, status = _open(source, entry.name, path, walk, before)
        try:
            if stat.S_ISDIR(status.st_mode):
                os.mkdir(entry.name, 0o700, dir_fd=target)
                inner = os.open(entry.name, _READ | os.O_DIRECTORY, dir_fd=target)
                try:
                    _copy_folder(fd, inner, path, depth + 1, walk)
                finally:
                    os.close(inner)
            else:
                _copy_file(fd, target, entry.name, path, walk)
        finally:
            os.close(fd)


def student_uid(student: str) -> int:
    """The uid of the unix user ``student``; :class:`Refused` when there is none.

    Examples
    --------
    >>> student_uid("root")
    0
    >>> student_uid("no-such-student")
    Traceback (most recent call last):
    ...
    graspkit.exchange.submission.Refused: there is no unix user named 'no-such-student'
    """
    try:
        return pwd.getpwnam(student).pw_uid
    except KeyError:
        raise Refused(f"there is no unix user named {student!r}") from None


def copy_entry(inbound: Path, name: str, dest: Path, student: str, limits: Limits) -> float:
    """Copy the entry ``inbound/name`` of ``student`` into the new folder ``dest``.

    Parameters
    ----------
    inbound : Path
        The exchange's inbound folder (staff's: not checked here).
    name : str
        The entry's name in it.
    dest : Path
        A folder that does not exist yet; it is created ``0700`` and its files ``0600``.
    student : str
        The unix user the entry must belong to, every file and folder of it.
    limits : Limits
        What the entry may hold.

    Returns
    -------
    float
        The latest ``st_ctime`` of the entry and of everything copied (when it was last
        changed, a time no user can set).

    Raises
    ------
    Refused
        When the entry holds anything else, or is beyond the limits; ``dest`` may then
        hold part of the copy (the caller removes it).

    Examples
    --------
    >>> import getpass, tempfile
    >>> inbound = Path(tempfile.mkdtemp())
    >>> (inbound / "entry").mkdir()
    >>> _ = (inbound / "entry" / "a.ipynb").write_text("{}")
    >>> dest = inbound / "copy"
    >>> copy_entry(inbound, "entry", dest, getpass.getuser(), Limits()) > 0
    True
    >>> oct((dest / "a.ipynb").stat().st_mode & 0o777)
    '0o600'
    >>> (inbound / "entry" / "key.ipynb").symlink_to("/etc/hostname")
    >>> copy_entry(inbound, "entry", inbound / "again", getpass.getuser(), Limits())
    Traceback (most recent call last):
    ...
    graspkit.exchange.submission.Refused: entry/key.ipynb is a symbolic link: only regular files and folders are taken
    """  # noqa: E501
    walk = _Walk(student, student_uid(student), limits)
    folder = os.open(inbound, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        before = _look(folder, name, name)
        if not stat.S_ISDIR(before.st_mode):
            raise Refused(f"{name} is not a folder")
        top, _ = _open(folder, name, name, walk, before)
    finally:
        os.close(folder)
    try:
        os.mkdir(dest, 0o700)
        target = os.open(dest, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
        try:
            _copy_folder(top, target, name, 1, walk)
        finally:
            os.close(target)
    finally:
        os.close(top)
    return walk.latest_change
