"""Folders handed to ``nobody`` while student code runs, where namespaces are refused.

Gradescope's containers (Docker's default capabilities and seccomp profile) usually
refuse the namespaces that give the sandbox child its allow-listed view. The child
still becomes an unprivileged uid of its own without capabilities, and
:func:`locked_away` gives the checks, the solutions, the scratch course and
``results/`` to the ``nobody`` user with mode 0700 while the notebook runs, so the
child can neither read them nor write a ``results.json`` of its own. The grading
process, root with its capabilities, is not hindered.
"""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Iterator
from pathlib import Path

__all__ = ["NOBODY", "locked_away"]

#: The uid and gid of ``nobody`` on Debian and Ubuntu.
NOBODY = 65534


@contextlib.contextmanager
def locked_away(paths: list[Path]) -> Iterator[bool]:
    """Give ``paths`` to ``nobody`` with mode 0700 (as root only); yield whether all were.

    Owners and modes are given back on exit, in reverse order, whatever happened.

    Parameters
    ----------
    paths : list of path
        The folders to lock (links are not followed).

    Yields
    ------
    bool
        True when every path was handed over; False when not root or a change failed
        (the paths handed over until then stay locked until exit).
    """
    if os.geteuid() != 0:
        yield False
        return
    saved, done = [], False
    with contextlib.suppress(OSError):
        for path in paths:
            info = path.lstat()
            os.chown(path, NOBODY, NOBODY, follow_symlinks=False)
            saved.append((path, info))
            os.chmod(path, 0o700)
        done = True
    try:
        yield done
    finally:
        for path, info in reversed(saved):
            with contextlib.suppress(OSError):
                os.chown(path, info.st_uid, info.st_gid, follow_symlinks=False)
                os.chmod(path, stat.S_IMODE(info.st_mode))
