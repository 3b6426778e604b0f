"""The student's submit: her copy of each submission's secret stays hers.

nbgrader's submit keeps a copy of every submission, with its secret (the name of her
feedback page), in ``nbgrader_cache`` under ``~/.local/share/jupyter``: created with the
default mode, readable by every user under a ``0755`` home. :class:`PrivateSubmit` makes
the cache folder ``0700`` before anything is written in it (and fixes one that is looser),
and the inbound entry closed to classmates: nbgrader makes it ``0777`` (files ``0644``);
here, each folder and file whose group is not one of the student's (the course's group,
from nbgrader's setgid ``inbound``) gets ``0750``/``0640``, so staff read it through that
group; the others ``0755``/``0644`` (staff read them as others), never writable by anyone
else. The entry itself has the course's group, so no classmate reaches inside it.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from nbgrader.exchange.default import ExchangeList, ExchangeSubmit

__all__ = ["PrivateList", "PrivateSubmit", "private_folder"]

CACHE_MODE = 0o700


def private_folder(path: Path, log) -> None:
    """Make ``path`` (and missing parents) and give it mode ``0700``.

    Examples
    --------
    >>> import logging, tempfile
    >>> cache = Path(tempfile.mkdtemp()) / "nbgrader_cache"
    >>> private_folder(cache, logging.getLogger())
    >>> oct(cache.stat().st_mode & 0o777)
    '0o700'
    >>> cache.chmod(0o755)
    >>> private_folder(cache, logging.getLogger())
    >>> oct(cache.stat().st_mode & 0o777)
    '0o700'
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.mkdir(path, CACHE_MODE)
    except FileExistsError:
        mode = stat.S_IMODE(os.lstat(path).st_mode)
        if mode & 0o077:
            log.warning(f"{path}: mode {mode:04o} lets others read your submissions: 0700 now")
    os.chmod(path, CACHE_MODE)


def entry_modes(group: int, own_groups: set[int]) -> tuple[int, int]:
    """(folder mode, file mode) of an inbound entry whose group is ``group``.

    Examples
    --------
    >>> [oct(m) for m in entry_modes(1001, {1000})]  # the course's group: staff read
    ['0o750', '0o640']
    >>> [oct(m) for m in entry_modes(1000, {1000})]  # the student's own group
    ['0o755', '0o644']
    """
    if group not in own_groups:
        return 0o750, 0o640
    return 0o755, 0o644


class PrivateSubmit(ExchangeSubmit):
    """nbgrader's submit, keeping the student's cache (and its secrets) private."""

    def copy_files(self):
        """Submit as nbgrader does, into a private cache, leaving an entry closed to classmates."""
        private_folder(Path(self.cache), self.log)
        super().copy_files()
        own = {*os.getgroups(), os.getegid()}
        entry = os.path.join(self.inbound_path, self.assignment_filename)
        # Each by its own group: copytree's copystat drops the setgid bit of the entry,
        # so what nbgrader writes after the copy has the student's group, not the course's.
        for folder, _, files in os.walk(entry, topdown=False):
            for name in files:
                path = os.path.join(folder, name)
                os.chmod(path, entry_modes(os.lstat(path).st_gid, own)[1])
            os.chmod(folder, entry_modes(os.lstat(folder).st_gid, own)[0])


class PrivateList(ExchangeList):
    """nbgrader's list (the Assignment List calls it), closing a cache left open before.

    A cache that an earlier nbgrader's submit made readable by all is made ``0700`` the
    next time the student's Assignment List looks at the exchange, not only at her next
    submit; a missing cache is not created.
    """

    def start(self):
        """Close the cache if it exists, then list as nbgrader does."""
        if os.path.isdir(self.cache):
            private_folder(Path(self.cache), self.log)
        return super().start()
