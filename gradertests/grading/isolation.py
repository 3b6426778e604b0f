"""Cutting a sandbox child off from the machine, with Linux namespaces and nothing else.

A child of the sandbox zygote calls :func:`isolate` right after the fork. There are two
routes to the same protections, chosen by who runs the grader:

- **as root**: new mount, PID, IPC and network namespaces, made with root's own
  capabilities; once its view is built the child becomes an unprivileged uid of its own
  (:data:`CHILD_UID_BASE` plus its process id), which owns nothing on the machine and is
  held to ``RLIMIT_NPROC`` (root is not);
- **as an ordinary user**: the same namespaces inside a new *user namespace*
  (unprivileged user namespaces, on by default on most distributions): the child has
  capabilities over its own namespaces only, and the rest of the machine sees it as the
  user who runs the grader.

Either way it has its own network namespace with no interface up (no connection to
anything, not even on the grading machine), and it lives in a *view* built from an
allow-list: a new, read-only root holding bind mounts (read-only) of the system folders
and of the Python stack the notebooks need (the interpreter, the venv, the ``graspkit``
package) and nothing else; a private ``/tmp`` (its working folder) and ``/dev/shm``,
both small, size-limited tmpfs; a private ``/dev`` with the usual devices only; its own
``/proc`` (its own processes only) whose kernel settings are read-only; no ``/sys`` at
all. The old root is detached, so no path leads back to the course, its history
(``.git``), its build outputs or another run's scratch folder. Finally every capability
is dropped and ``no_new_privs`` is set. Where a step is refused by the kernel (a
container without ``CAP_SYS_ADMIN``, user namespaces switched off), the child keeps what
it has and says so: :func:`isolate` returns the names of the protections in force
(:data:`PROTECTIONS`).

Python 3.11 has no wrapper for these calls (``os.unshare`` came in 3.12), so they go
through libc with named constants, and every failure is an ``OSError`` with its errno.
"""

from __future__ import annotations

import ctypes
import os
import platform
import resource
import signal
from dataclasses import dataclass
from pathlib import Path

__all__ = ["PROTECTIONS", "CHILD_UID_BASE", "REFUSED", "View", "isolate"]

CLONE_NEWNS, CLONE_NEWIPC, CLONE_NEWNET = 0x00020000, 0x08000000, 0x40000000
CLONE_NEWUSER, CLONE_NEWPID = 0x10000000, 0x20000000
MS_RDONLY, MS_NOSUID, MS_NODEV, MS_NOEXEC = 1, 2, 4, 8
MS_REMOUNT, MS_NOATIME, MS_NODIRATIME, MS_BIND = 32, 1024, 2048, 4096
MS_REC, MS_PRIVATE, MS_RELATIME = 16384, 1 << 18, 1 << 21
MNT_DETACH = 2
PR_SET_PDEATHSIG, PR_SET_DUMPABLE, PR_CAPBSET_DROP, PR_SET_NO_NEW_PRIVS = 1, 4, 24, 38
LINUX_CAPABILITY_VERSION_3 = 0x20080522
SYS_PIVOT_ROOT = {"x86_64": 155, "aarch64": 41, "riscv64": 41}
#: statvfs flags of a mount that a bind mount made in a user namespace must keep.
_KEPT_FLAGS = {
    os.ST_NOSUID: MS_NOSUID,
    os.ST_NODEV: MS_NODEV,
    os.ST_NOEXEC: MS_NOEXEC,
    os.ST_NOATIME: MS_NOATIME,
    os.ST_NODIRATIME: MS_NODIRATIME,
    os.ST_RELATIME: MS_RELATIME,
}
#: A root-run child becomes uid CHILD_UID_BASE + its pid: one uid per child, no user's.
CHILD_UID_BASE = 2_000_000_000
DEVICES = ("null", "zero", "full", "random", "urandom", "tty")
SYSTEM_FOLDERS = ("/usr", "/etc", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32")
#: Parts of the child's own /proc that stay read-only even for its namespace's root.
READ_ONLY_PROC = ("sys", "sysrq-trigger", "irq", "bus", "fs")

#: Every protection :func:`isolate` can report, and what it means.
PROTECTIONS = {
    "limits": "time, memory, file-size and output limits",
    "own-pids": "its own PID namespace: it cannot see or signal other processes",
    "no-network": "its own network namespace with no interface up: no network, no localhost",
    "user-namespace": "an unprivileged user namespace (the grader runs as an ordinary user)",
    "own-uid": "an unprivileged uid of its own (the grader runs as root)",
    "process-limit": "a limit on the number of processes and threads it may start",
    "allow-list-view": "a read-only view of the Python stack and its own folder, nothing else",
    "private-tmp": "a private, size-limited /tmp and /dev/shm",
    "private-dev": "a private /dev with only the usual devices",
    "read-only-kernel": "no /sys, and /proc/sys read-only",
    "no-capabilities": "every capability dropped, no_new_privs set",
}


#: Why the protections that :func:`isolate` could not have were refused (one line each).
REFUSED: list[str] = []


@dataclass(frozen=True)
class View:
    """What a child may see and use.

    Parameters
    ----------
    visible : list of str
        Absolute paths bound read-only into the view (folders or files).
    covered : list of str
        Absolute paths hidden by an empty mount where they fall inside a visible folder
        (the course and the kit's repository, should they live under ``/usr``, say).
    tmp_mb : int
        Size of the private ``/tmp`` (the working folder lives there).
    shm_mb : int
        Size of the private ``/dev/shm``.
    processes : int
        The most processes and threads the child may run at once.
    """

    visible: list[str]
    covered: list[str]
    tmp_mb: int
    shm_mb: int
    processes: int


# --- libc -----------------------------------------------------------------------------------

_LIBC = ctypes.CDLL(None, use_errno=True)


def _call(result: int, what: str) -> None:
    if result != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, f"{what}: {os.strerror(errno)}")


def _unshare(flags: int) -> None:
    _call(_LIBC.unshare(flags), "unshare")


def _mount(source, target, fstype, flags: int, data=None) -> None:
    encode = lambda value: None if value is None else os.fsencode(value)  # noqa: E731
    result = _LIBC.mount(encode(source), encode(target), encode(fstype), flags, encode(data))
    _call(result, f"mount {target}")


def _prctl(option: int, value: int) -> None:
    _call(_LIBC.prctl(option, value, 0, 0, 0), f"prctl {option}")


# --- namespaces ------------------------------------------------------------------------------


NAMESPACES = CLONE_NEWNS | CLONE_NEWPID | CLONE_NEWIPC | CLONE_NEWNET


def _enter_namespaces(as_root: bool) -> list[str]:
    """New mount, PID, IPC and network namespaces (inside a new user namespace unless root).

    The new network namespace has no interface up, not even loopback: no connection to
    the network or to a server on the grading machine (a Jupyter server, say).
    """
    if as_root:
        _unshare(NAMESPACES)
        return ["no-network"]
    uid, gid = os.getuid(), os.getgid()
    _unshare(CLONE_NEWUSER | NAMESPACES)
    Path("/proc/self/setgroups").write_text("deny")
    Path("/proc/self/uid_map").write_text(f"{uid} {uid} 1")
    Path("/proc/self/gid_map").write_text(f"{gid} {gid} 1")
    return ["user-namespace", "no-network"]


def _become_process_one() -> None:
    """Fork into the new PID namespace; the parent stays behind, waits and exits likewise.

    The parent is what the zygote and the grader know: killing it kills the child (its
    parent-death signal), and whatever the child starts ends when the child ends.
    """
    pid = os.fork()
    if pid == 0:
        _die_with_parent()
        return
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    os._exit(code if code >= 0 else 128 - code)


def _die_with_parent() -> None:
    _prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


# --- the view --------------------------------------------------------------------------------


def _kept_flags(path: str) -> int:
    flags = os.statvfs(path).f_flag
    return sum(ms for st, ms in _KEPT_FLAGS.items() if flags & st)


def _bind_read_only(source: str, target: str) -> None:
    if os.path.isdir(source):
        os.makedirs(target, exist_ok=True)
    else:
        os.makedirs(os.path.dirname(target), exist_ok=True)
        if not os.path.exists(target):
            Path(target).touch()
    _mount(source, target, None, MS_BIND)
    remount = MS_REMOUNT | MS_BIND | MS_RDONLY | _kept_flags(source)
    _mount(None, target, None, remount)


def _place(root: str, path: str) -> str:
    return os.path.join(root, path.lstrip("/"))


def _bind_visible(root: str, view: View) -> None:
    """Bind the allow-listed paths, parents first; recreate top-level symlinks (/bin...)."""
    covered = [p for p in view.covered if any(p.startswith(v + "/") for v in view.visible)]
    for path in sorted(set(view.visible) | set(covered), key=lambda p: (p.count("/"), p)):
        target = _place(root, path)
        if path in covered:
            if os.path.isdir(target):
                _mount("none", target, "tmpfs", MS_NOSUID | MS_NODEV, "size=16k,mode=000")
        elif os.path.islink(path) and os.path.dirname(path) == "/":
            if not os.path.lexists(target):
                os.symlink(os.readlink(path), target)
        elif os.path.exists(path):
            _bind_read_only(os.path.realpath(path), target)


def _make_dev(root: str, shm_mb: int) -> None:
    dev = _place(root, "/dev")
    os.makedirs(dev)
    _mount("none", dev, "tmpfs", MS_NOSUID | MS_NOEXEC, "size=64k,mode=755")
    for name in DEVICES:
        if os.path.exists(f"/dev/{name}"):
            Path(dev, name).touch()
            _mount(f"/dev/{name}", os.path.join(dev, name), None, MS_BIND)
    for index, name in enumerate(("stdin", "stdout", "stderr")):
        os.symlink(f"/proc/self/fd/{index}", os.path.join(dev, name))
    os.symlink("/proc/self/fd", os.path.join(dev, "fd"))
    shm = os.path.join(dev, "shm")
    os.mkdir(shm)
    flags = MS_NOSUID | MS_NODEV | MS_NOEXEC
    _mount("none", shm, "tmpfs", flags, f"size={shm_mb}m,mode=1777")
    _mount(None, dev, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NOEXEC)


def _make_proc(root: str) -> None:
    proc = _place(root, "/proc")
    os.makedirs(proc)
    _mount("proc", proc, "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC)
    for name in READ_ONLY_PROC:
        part = os.path.join(proc, name)
        if os.path.exists(part):
            _mount(part, part, None, MS_BIND | MS_REC)
            _mount(None, part, None, MS_REMOUNT | MS_BIND | MS_RDONLY | _kept_flags(part))


def _enter_view(root: str, view: View) -> None:
    """Build the view on a fresh tmpfs at ``root``, make it ``/``, detach the old root."""
    _mount(None, "/", None, MS_REC | MS_PRIVATE)
    _mount("none", root, "tmpfs", MS_NOSUID | MS_NODEV, "size=1m,mode=755")
    tmp = _place(root, "/tmp")  # first, so that a visible folder under /tmp shows through
    os.makedirs(tmp)
    _mount("none", tmp, "tmpfs", MS_NOSUID | MS_NODEV, f"size={view.tmp_mb}m,mode=1777")
    _bind_visible(root, view)
    _make_dev(root, view.shm_mb)
    _make_proc(root)
    os.chdir(root)
    number = SYS_PIVOT_ROOT.get(platform.machine())
    if number is None:
        raise OSError(0, f"pivot_root: unknown system call number on {platform.machine()}")
    _call(_LIBC.syscall(number, b".", b"."), "pivot_root")
    _call(_LIBC.umount2(b".", MNT_DETACH), "umount the old root")
    os.chdir("/")
    _mount(None, "/", None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)


# --- privileges ------------------------------------------------------------------------------


def _become_own_uid(uid: int, folder: str | None = None) -> None:
    """(root) Become ``uid`` (and gid), with no supplementary groups.

    ``folder``, if given, is handed to that uid first (its working folder).
    """
    if folder is not None:
        os.chown(folder, uid, uid)
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)


def _drop_capabilities() -> None:
    """Empty the bounding set and the capability sets; set no_new_privs."""
    _prctl(PR_SET_NO_NEW_PRIVS, 1)
    last = int(Path("/proc/sys/kernel/cap_last_cap").read_text())
    for capability in range(last + 1):
        _LIBC.prctl(PR_CAPBSET_DROP, capability, 0, 0, 0)  # refused once already dropped

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [(n, ctypes.c_uint32) for n in ("effective", "permitted", "inheritable")]

    header, data = Header(LINUX_CAPABILITY_VERSION_3, 0), (Data * 2)()
    _call(_LIBC.capset(ctypes.byref(header), data), "capset")


def _limit_processes(count: int) -> None:
    resource.setrlimit(resource.RLIMIT_NPROC, (count, count))


# --- all together ----------------------------------------------------------------------------


def isolate(root: str, view: View) -> list[str]:
    """Cut the calling process off (see the module docstring); return the protections won.

    Must be called by a freshly forked, single-threaded process, which may fork once
    more (the caller goes on in the grandchild, process 1 of a new PID namespace).

    Parameters
    ----------
    root : str
        An empty folder of the child's own. With the view, the view is assembled on it
        and the child works in the view's ``/tmp``; without, the child works in it.
    view : View
        What the child may see and use.

    Returns
    -------
    list of str
        Names from :data:`PROTECTIONS`, those actually in force.
    """
    as_root = os.geteuid() == 0
    uid = CHILD_UID_BASE + os.getpid()  # the zygote's children have distinct pids
    try:
        active = _enter_namespaces(as_root)
    except OSError as error:  # a container without CAP_SYS_ADMIN, or no user namespaces
        REFUSED.append(f"namespaces: {error}")
        active = None
    if active is not None:
        _become_process_one()
        active.append("own-pids")
        try:
            _enter_view(root, view)
            active += ["allow-list-view", "private-tmp", "private-dev", "read-only-kernel"]
        except OSError as error:
            REFUSED.append(f"allow-list view: {error}")
            _LIBC.umount2(os.fsencode(root), MNT_DETACH)  # back to the plain folder
    else:
        active = []
    if as_root:
        try:
            _become_own_uid(uid, None if "allow-list-view" in active else root)
            active.append("own-uid")
        except OSError as error:  # a container without CAP_SETUID
            REFUSED.append(f"own uid: {error}")
        if "own-pids" in active:
            _die_with_parent()  # again: the uid change cleared the parent-death signal
    _limit_processes(view.processes)
    active.append("process-limit")
    _prctl(PR_SET_DUMPABLE, 1)  # its /proc/self stays readable to it after the uid change
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    try:
        _drop_capabilities()
        active.append("no-capabilities")
    except OSError as error:
        REFUSED.append(f"capabilities: {error}")
    return active
