"""The folders of the exchange: the modes the kit gives them, and when one is unsafe.

nbgrader's exchange is one folder, the root, that everyone must be able to write; in it,
one folder per course, holding ``outbound`` (releases), ``inbound`` (submissions) and
``feedback`` (pages). The kit's modes:

============  ========  ===========================================================
folder        mode      why
============  ========  ===========================================================
root          ``1777``  everyone creates a course folder there; the sticky bit stops
                        anyone renaming or deleting what another user made
course        ``0755``  staff's; students traverse and read it, never write it
``inbound``   ``3733``  students write entries but cannot list them (so no one
                        learns another's entry name); sticky: no one moves another's
                        entry; setgid: entries get the course's group
``outbound``  ``0755``  releases, readable by every student
``feedback``  ``0711``  pages are reached by name only (the name is a hash of the
                        submission's secret); no one lists them
============  ========  ===========================================================

A folder is unsafe when a user other than root or the staff member running the command
owns it (its owner can replace anything in it), or when others may write it without the
sticky bit (they can rename or delete what is in it; for the course folder and its
``outbound`` and ``feedback``, when others may write it at all). A group's write is
trusted only for root's group and the caller's own primary group. ACLs are not read.
"""

from __future__ import annotations

import os
import pwd
import stat
from pathlib import Path

from nbgrader.exchange import ExchangeError

__all__ = [
    "COURSE_MODE",
    "FEEDBACK_MODE",
    "INBOUND_MODE",
    "OUTBOUND_MODE",
    "ROOT_MODE",
    "UnsafeFolder",
    "check_folder",
    "check_root_path",
    "ensure_folder",
    "unsafe_reason",
]

ROOT_MODE = 0o1777
COURSE_MODE = 0o755
INBOUND_MODE = 0o3733
OUTBOUND_MODE = 0o755
FEEDBACK_MODE = 0o711


class UnsafeFolder(ExchangeError):
    """A folder of the exchange that the kit will not use; the message names the fix."""


def user_name(uid: int) -> str:
    """The name of the user ``uid`` (its number when it has none).

    Examples
    --------
    >>> user_name(0)
    'root'
    >>> user_name(2**31 - 7)
    'uid 2147483641'
    """
    try:
        return pwd.getpwuid(uid).pw_name
    except KeyError:
        return f"uid {uid}"


def _trusted_owner(uid: int) -> bool:
    return uid in (0, os.geteuid())


def unsafe_reason(
    status: os.stat_result, *, shared: bool, groups: frozenset[int] = frozenset()
) -> str | None:
    """Why a folder with this ``lstat`` is unsafe, or None when it is safe.

    Parameters
    ----------
    status : os.stat_result
        The folder's ``os.lstat``.
    shared : bool
        True for the folders others must write (the root, ``inbound``): writable by
        others is safe with the sticky bit. False for folders only staff may write.
    groups : frozenset of int
        More groups trusted to write (the course's group under nbgrader's
        ``groupshared``), besides root's and the caller's own primary group.

    Returns
    -------
    str or None
        What is wrong, as the end of a sentence about the folder.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> os.chmod(folder, 0o1777)
    >>> unsafe_reason(os.lstat(folder), shared=True) is None
    True
    >>> unsafe_reason(os.lstat(folder), shared=False)
    'may be written by others'
    >>> os.chmod(folder, 0o777)
    >>> unsafe_reason(os.lstat(folder), shared=True)
    'may be written by others and has no sticky bit'
    >>> os.rmdir(folder)
    """
    mode = status.st_mode
    if stat.S_ISLNK(mode):
        return "is a symbolic link"
    if not stat.S_ISDIR(mode):
        return "is not a folder"
    if not _trusted_owner(status.st_uid):
        return f"is owned by {user_name(status.st_uid)}, not by {user_name(os.geteuid())} or root"
    group_writes = mode & stat.S_IWGRP and status.st_gid not in {0, os.getegid(), *groups}
    if mode & stat.S_IWOTH or group_writes:
        if not shared:
            return "may be written by others"
        if not mode & stat.S_ISVTX:
            return "may be written by others and has no sticky bit"
    return None


def _consequence_and_fix(path: Path, reason: str, mode: int) -> tuple[str, str]:
    if reason.startswith("is owned by"):
        owner = "its owner can replace anything in it"
        return owner, f"have it removed (as root: rm -r {path}), then publish again"
    if reason.startswith("is not") or reason.startswith("is a symbolic"):
        return "the kit does not follow it", f"remove it (rm {path}), then publish again"
    return "anyone can rename or replace what is in it", f"chmod {mode:o} {path}"


def check_folder(
    path: Path,
    mode: int,
    *,
    shared: bool,
    fix: str | None = None,
    groups: frozenset[int] = frozenset(),
) -> os.stat_result:
    """Raise :class:`UnsafeFolder` when the existing folder ``path`` is unsafe.

    Parameters
    ----------
    path : Path
        The folder (not followed if it is a symbolic link).
    mode : int
        The kit's mode for it, named in the fix.
    shared : bool
        See :func:`unsafe_reason`.
    fix : str, optional
        The fix to name, instead of ``chmod MODE PATH`` (or a removal).
    groups : frozenset of int
        See :func:`unsafe_reason`.

    Returns
    -------
    os.stat_result
        Its ``lstat``.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> os.chmod(folder, 0o777)
    >>> check_folder(folder, ROOT_MODE, shared=True)
    Traceback (most recent call last):
    ...
    graspkit.exchange.folders.UnsafeFolder: /tmp/... (mode 0777, owner ...) may be written by others and has no sticky bit: anyone can rename or replace what is in it; fix: chmod 1777 /tmp/...
    >>> os.chmod(folder, 0o1777)
    >>> oct(check_folder(folder, ROOT_MODE, shared=True).st_mode & 0o7777)
    '0o1777'
    >>> os.rmdir(folder)
    """  # noqa: E501
    status = os.lstat(path)
    reason = unsafe_reason(status, shared=shared, groups=groups)
    if reason is not None:
        consequence, kit_fix = _consequence_and_fix(path, reason, mode)
        raise UnsafeFolder(
            f"{path} (mode {stat.S_IMODE(status.st_mode):04o}, owner "
            f"{user_name(status.st_uid)}) {reason}: {consequence}; fix: {fix or kit_fix}"
        )
    return status


def check_root_path(root: Path) -> None:
    """Raise :class:`UnsafeFolder` when a folder above the exchange ``root`` is unsafe.

    Each folder on the way to ``root`` (after symbolic links are resolved) must be
    owned by root or the caller and not writable by others unless sticky (like
    ``/tmp``); each symbolic link on the way must be owned by root or the caller.
    Folders that do not exist yet are skipped (the caller creates them).

    Examples
    --------
    >>> check_root_path(Path("/tmp/course-exchange"))  # /tmp is sticky
    >>> check_root_path(Path("relative"))
    Traceback (most recent call last):
    ...
    ValueError: root: expected an absolute path, got 'relative'
    """
    if not root.is_absolute():
        raise ValueError(f"root: expected an absolute path, got {str(root)!r}")
    for folder in Path(os.path.normpath(root)).parents:
        if folder.is_symlink() and not _trusted_owner(os.lstat(folder).st_uid):
            owner = user_name(os.lstat(folder).st_uid)
            raise UnsafeFolder(
                f"{folder}, on the way to the exchange {root}, is a symbolic link owned by "
                f"{owner}: its owner decides where the exchange is; fix: point "
                f"c.Exchange.root at a path without it"
            )
    for folder in root.resolve().parents:
        if not os.path.lexists(folder):
            continue
        check_folder(folder, 0o755, shared=True, fix=f"chmod go-w {folder} (or chmod +t {folder})")


def ensure_folder(
    path: Path, mode: int, *, shared: bool, log, groups: frozenset[int] = frozenset()
) -> None:
    """Create the folder ``path`` with ``mode``, or check it and give it ``mode``.

    A missing folder is created with ``mode`` (never looser, even for a moment). An
    existing one is refused when unsafe (:func:`check_folder`); when it is safe and its
    mode differs, it gets ``mode`` if the caller owns it, and ``log`` warns either way.
    ``groups``: see :func:`unsafe_reason`.

    Examples
    --------
    >>> import logging, tempfile
    >>> folder = Path(tempfile.mkdtemp()) / "inbound"
    >>> ensure_folder(folder, INBOUND_MODE, shared=True, log=logging.getLogger())
    >>> oct(folder.stat().st_mode & 0o7777)
    '0o3733'
    >>> os.chmod(folder, 0o733)
    >>> ensure_folder(folder, INBOUND_MODE, shared=True, log=logging.getLogger())
    Traceback (most recent call last):
    ...
    graspkit.exchange.folders.UnsafeFolder: ...inbound (mode 0733, owner ...) may be written by others and has no sticky bit: ...; fix: chmod 3733 ...inbound
    >>> os.rmdir(folder); os.rmdir(folder.parent)
    """  # noqa: E501
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        status = check_folder(path, mode, shared=shared, groups=groups)
        have = stat.S_IMODE(status.st_mode)
        if have == mode:
            return
        if status.st_uid == os.geteuid():
            log.warning(f"{path}: mode {have:04o}, the exchange's is {mode:04o}: changing it")
            os.chmod(path, mode)
        else:
            log.warning(
                f"{path}: mode {have:04o}, the exchange's is {mode:04o} (students may not "
                f"reach what they need); its owner can fix it: chmod {mode:o} {path}"
            )
        return
    os.chmod(path, mode)
