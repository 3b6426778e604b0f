"""Staff's release: the exchange's folders made with safe modes, unsafe ones refused.

:class:`SafeReleaseAssignment` is nbgrader's ``release_assignment`` (``make publish``
runs it), except for the folders (:mod:`graspkit.exchange.folders` has the modes):

- a missing exchange root is created ``1777``; an existing one is refused when it, or a
  folder above it, is unsafe (nbgrader instead makes it ``0777``, no sticky bit: a
  student could rename the course folder and put her own in its place); a safe one that
  the caller owns gets ``1777``, since every student's nbgrader command needs to write it;
- the course folder is created staff-owned ``0755``, ``inbound`` ``3733``, ``outbound``
  ``0755``; an existing one that another user owns (a student who made it first) or that
  others may write is refused, naming the path, its mode and the fix.

With ``CourseDirectory.groupshared``, the group may also write the course folder,
``outbound`` and ``inbound`` (and list ``inbound``), as nbgrader does.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from nbgrader.exchange.default import ExchangeReleaseAssignment

from .folders import (
    COURSE_MODE,
    INBOUND_MODE,
    OUTBOUND_MODE,
    ROOT_MODE,
    UnsafeFolder,
    check_root_path,
    ensure_folder,
)

__all__ = ["SafeReleaseAssignment", "course_groups", "ensure_course"]


def course_groups(groupshared: bool) -> frozenset[int]:
    """The groups trusted to write the course's folders: the caller's, under ``groupshared``.

    Examples
    --------
    >>> course_groups(False)
    frozenset()
    >>> os.getegid() in course_groups(True) or not os.getgroups()
    True
    """
    return frozenset(os.getgroups()) if groupshared else frozenset()


def ensure_course(exchange, *, groupshared: bool) -> None:
    """Check the exchange ``exchange`` is under (its root) and make its course folder.

    ``exchange`` is an nbgrader exchange object (``root``, ``coursedir``, ``log``,
    ``fail``). Refuses (``exchange.fail``, an ``ExchangeError``) an unsafe folder.
    """
    root = Path(os.path.abspath(exchange.root))
    group = 0o2020 if groupshared else 0
    mine = course_groups(groupshared)
    try:
        check_root_path(root)
        if not os.path.lexists(root):
            exchange.log.warning(f"Creating exchange directory: {root}")
            os.makedirs(root.parent, exist_ok=True)
            check_root_path(root)
        ensure_folder(root, ROOT_MODE, shared=True, log=exchange.log)
        course = root / exchange.coursedir.course_id
        for name, mode, shared in (
            ("", COURSE_MODE | group, False),
            ("outbound", OUTBOUND_MODE | group, False),
            ("inbound", INBOUND_MODE | (stat.S_IRGRP if groupshared else 0), True),
        ):
            ensure_folder(course / name, mode, shared=shared, log=exchange.log, groups=mine)
    except UnsafeFolder as unsafe:
        exchange.fail(f"the exchange is unsafe, nothing was released: {unsafe}")
    except PermissionError as error:
        exchange.fail(f"could not make the exchange's folders: {error}")


class SafeReleaseAssignment(ExchangeReleaseAssignment):
    """nbgrader's release, creating the exchange with safe modes and refusing unsafe ones."""

    def ensure_root(self):
        """Check and make the root in :meth:`init_dest`, with the course folder."""

    def init_dest(self):
        """Check or make the root, the course folder and its folders, then nbgrader's paths."""
        if self.coursedir.course_id == "":
            self.fail("No course id specified. Re-run with --course flag.")
        ensure_course(self, groupshared=self.coursedir.groupshared)
        super().init_dest()
