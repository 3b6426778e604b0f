"""Real unix users for tests, and a Python every one of them can run with the kit.

A test that proves something about people sharing a machine (an ordinary user grading,
students and staff handing notebooks through an exchange) makes real users with
``useradd``, runs their commands with ``runuser`` and removes them with ``userdel``:
:func:`make_user`, :func:`run_as`, :func:`remove_user` (or :func:`unix_user`, both at
once), and :func:`make_group` for a staff group.

Such a user cannot run the kit's own interpreter when it sits in a folder closed to
others (pyenv's under ``/root``, a checkout in a ``0700`` home). :func:`user_python`
builds one it can: a venv of the system's Python of the kit's version holding a
hard-linked copy of the kit venv's packages and of the checkout, under a folder
anyone may traverse, so nothing is reached through the private paths.
"""

from __future__ import annotations

import contextlib
import os
import pwd
import re
import secrets
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from gradertests.course.layout import REPO_ROOT

__all__ = [
    "home_of",
    "make_group",
    "make_user",
    "open_folder",
    "remove_group",
    "remove_user",
    "run_as",
    "system_python",
    "unavailable",
    "unix_user",
    "user_checkout",
    "user_python",
]

#: What a prefix of a user or group name may look like (the rest is random hex).
PREFIX = re.compile(r"[a-z][a-z0-9]{0,15}")
#: The folders of a checkout a user's copy holds, when it is not a git work tree.
CHECKOUT_PARTS = ("gradertests", "lib", "solutions", "notebooks", "docs")
#: The top-level files of a checkout a user's copy holds, when it is not a git work tree.
CHECKOUT_FILES = ("nbgrader_config.py", "pyproject.toml", "Makefile", "constraints.txt")
#: A venv's site-packages folder, relative to the venv (same version as the kit's).
SITE = Path("lib", f"python{sys.version_info.major}.{sys.version_info.minor}", "site-packages")


def system_python() -> Path:
    """The system's interpreter of the running Python's version, ``/usr/bin/pythonX.Y``.

    Returns
    -------
    Path
        Where it would be; it may not exist (see :func:`unavailable`).

    Examples
    --------
    >>> system_python().name == "python%d.%d" % sys.version_info[:2]
    True
    """
    return Path("/usr/bin") / f"python{sys.version_info.major}.{sys.version_info.minor}"


def unavailable() -> str | None:
    """Why real users cannot be made here, or None when they can.

    Needs root, ``useradd``, ``userdel``, ``groupadd``, ``groupdel`` and ``runuser``, and
    the system's Python of the kit's version (:func:`system_python`).

    Returns
    -------
    str or None
        A reason to skip a test, naming what is missing.

    Examples
    --------
    >>> unavailable() is None or "needs" in unavailable()
    True
    """
    if os.geteuid() != 0:
        return "real unix users needs root"
    tools = ("useradd", "userdel", "groupadd", "groupdel", "runuser")
    missing = [t for t in tools if not shutil.which(t)]
    if not system_python().exists():
        missing.append(str(system_python()))
    return f"real unix users needs {', '.join(missing)}" if missing else None


def _fresh_name(prefix: str, taken) -> str:
    if not isinstance(prefix, str) or not PREFIX.fullmatch(prefix):
        raise ValueError(
            f"prefix must be 1 to 16 lowercase letters or digits starting with a letter, "
            f"got {prefix!r}"
        )
    while True:
        name = f"{prefix}{secrets.token_hex(4)}"
        try:
            taken(name)
        except KeyError:
            return name


def make_group(prefix: str = "gk") -> str:
    """Create a unix group with a random name (``groupadd``).

    Parameters
    ----------
    prefix : str
        The start of the name, lowercase letters or digits; eight hex digits follow.

    Returns
    -------
    str
        The group's name; remove it with :func:`remove_group`.

    Examples
    --------
    >>> import grp, pytest
    >>> if unavailable():
    ...     pytest.skip(unavailable())
    >>> staff = make_group("gkstaff")
    >>> grp.getgrnam(staff).gr_name == staff
    True
    >>> remove_group(staff)
    """
    import grp

    name = _fresh_name(prefix, grp.getgrnam)
    subprocess.run(["groupadd", name], check=True, capture_output=True)
    return name


def remove_group(name: str) -> None:
    """Delete a group made by :func:`make_group`; nothing happens if it is gone.

    Parameters
    ----------
    name : str
        The group.

    Examples
    --------
    >>> remove_group("gk-no-such-group")
    """
    import grp

    try:
        grp.getgrnam(name)
    except KeyError:
        return
    subprocess.run(["groupdel", name], check=True, capture_output=True)


def make_user(prefix: str = "gk", groups: Sequence[str] = ()) -> str:
    """Create an unprivileged unix user with a random name and a home of its own.

    The user gets its own group (Debian's user private groups), is also a member of
    ``groups``, has ``/bin/sh`` as shell and a fresh home in the temporary folder,
    created by ``useradd`` with the system's defaults (``HOME_MODE``/``UMASK`` of
    ``/etc/login.defs``).

    Parameters
    ----------
    prefix : str
        The start of the name, lowercase letters or digits; eight hex digits follow.
    groups : sequence of str
        Existing groups the user also belongs to (for example a staff group).

    Returns
    -------
    str
        The user's name; remove it with :func:`remove_user`.

    Examples
    --------
    >>> import pytest
    >>> if unavailable():
    ...     pytest.skip(unavailable())
    >>> name = make_user("gkdoc")
    >>> home_of(name).is_dir() and home_of(name).owner() == name
    True
    >>> remove_user(name)
    >>> home_of(name)
    Traceback (most recent call last):
    ...
    ValueError: user must name an existing user, got 'gkdoc...'
    """
    if isinstance(groups, str) or not all(isinstance(g, str) for g in groups):
        raise TypeError(f"groups must be a sequence of group names, got {groups!r}")
    name = _fresh_name(prefix, pwd.getpwnam)
    command = ["useradd", "--create-home", "--shell", "/bin/sh"]
    command += ["--home-dir", str(Path(tempfile.gettempdir()) / f"graspkit-home-{name}")]
    if groups:
        command += ["--groups", ",".join(groups)]
    done = subprocess.run([*command, name], capture_output=True, text=True)
    if done.returncode != 0:
        raise ValueError(f"useradd refused user {name} in groups {list(groups)}: {done.stderr}")
    return name


def home_of(user: str) -> Path:
    """The home folder of ``user``.

    Parameters
    ----------
    user : str
        An existing user.

    Returns
    -------
    Path
        Its home, as the password database says.

    Examples
    --------
    >>> home_of("root")
    PosixPath('/root')
    """
    try:
        return Path(pwd.getpwnam(user).pw_dir)
    except KeyError:
        raise ValueError(f"user must name an existing user, got {user!r}") from None


def _processes_of(uid: int) -> list[int]:
    pids = []
    for status in Path("/proc").glob("[0-9]*/status"):
        with contextlib.suppress(OSError):
            uids = next(line for line in status.read_text().splitlines() if line[:4] == "Uid:")
            if str(uid) in uids.split()[1:]:
                pids.append(int(status.parent.name))
    return pids


def remove_user(name: str) -> None:
    """Kill what ``name`` still runs, then delete it and its home; nothing if it is gone.

    Its processes are killed one by one, by process id (``userdel`` refuses a user
    that still runs something).

    Parameters
    ----------
    name : str
        A user made by :func:`make_user`.

    Raises
    ------
    RuntimeError
        When ``userdel`` fails.

    Examples
    --------
    >>> remove_user("gk-no-such-user")
    """
    try:
        uid = pwd.getpwnam(name).pw_uid
    except KeyError:
        return
    if uid == 0:
        raise ValueError(f"name must be an unprivileged user, got {name!r} (uid 0)")
    home = home_of(name)
    for pid in _processes_of(uid):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    done = subprocess.run(["userdel", "--remove", name], capture_output=True, text=True)
    if done.returncode not in (0, 12):  # 12: the home could not be removed entirely
        raise RuntimeError(f"userdel {name} failed: {done.stderr}")
    if home.name == f"graspkit-home-{name}":  # one of make_user's, whatever is left of it
        shutil.rmtree(home, ignore_errors=True)


@contextlib.contextmanager
def unix_user(prefix: str = "gk", groups: Sequence[str] = ()) -> Iterator[str]:
    """A user made by :func:`make_user`, removed on leaving, even when the block fails.

    Examples
    --------
    >>> import pytest
    >>> if unavailable():
    ...     pytest.skip(unavailable())
    >>> with unix_user() as name:
    ...     run_as(name, ["id", "-un"]).stdout.strip() == name
    True
    """
    name = make_user(prefix, groups)
    try:
        yield name
    finally:
        remove_user(name)


@contextlib.contextmanager
def open_folder(prefix: str = "graspkit-") -> Iterator[Path]:
    """A new folder in the temporary folder that every user may search, removed after the block.

    pytest's own temporary folders are ``0700``, closed to the users a test makes.

    Parameters
    ----------
    prefix : str
        The start of the folder's name.

    Yields
    ------
    Path
        The folder, mode ``0755``.

    Examples
    --------
    >>> with open_folder("graspkit-doctest-") as folder:
    ...     oct(folder.stat().st_mode & 0o777)
    '0o755'
    >>> folder.exists()
    False
    """
    folder = Path(tempfile.mkdtemp(prefix=prefix))
    try:
        folder.chmod(0o755)
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def run_as(
    user: str, argv: Sequence[str | os.PathLike], *, env: dict[str, str] | None = None, **kw
) -> subprocess.CompletedProcess:
    """Run ``argv`` as ``user`` (``runuser``) in a clean environment.

    The environment holds only ``HOME`` (the user's), ``LANG=C.UTF-8``, ``PATH`` and
    ``env``. ``PATH`` is ``/usr/bin:/bin``, behind the folder of ``argv[0]`` when that
    is a path: a venv's interpreter then finds its console scripts, as on ``make``'s
    ``PATH``. The command starts in the user's home unless ``cwd`` says otherwise (the
    caller's folder may be closed to the user).

    Parameters
    ----------
    user : str
        An existing user.
    argv : sequence of str or path
        The command and its arguments.
    env : dict, optional
        More environment variables (they win over the defaults).
    **kw
        Passed to :func:`subprocess.run`; ``capture_output`` and ``text`` default to
        True.

    Returns
    -------
    subprocess.CompletedProcess

    Examples
    --------
    >>> import pytest
    >>> if unavailable():
    ...     pytest.skip(unavailable())
    >>> run_as("nobody", ["sh", "-c", "id -un; echo $GREETING"], env={"GREETING": "hi"}).stdout
    'nobody\\nhi\\n'
    """
    if isinstance(argv, str) or not argv:
        raise TypeError(f"argv must be a non-empty sequence of arguments, got {argv!r}")
    home = home_of(user)
    path = "/usr/bin:/bin"
    if os.sep in str(argv[0]):
        path = f"{Path(argv[0]).parent}:{path}"
    clean = {"HOME": str(home), "LANG": "C.UTF-8", "PATH": path, **(env or {})}
    kw.setdefault("capture_output", True)
    kw.setdefault("text", True)
    kw.setdefault("cwd", home if home.is_dir() else "/")
    command = ["runuser", "-u", user, "--", "env", "-i", *(f"{k}={v}" for k, v in clean.items())]
    return subprocess.run([*command, *map(str, argv)], **kw)


def _check_traversable(root: Path) -> None:
    for folder in [root, *root.parents]:
        if not folder.stat().st_mode & stat.S_IXOTH:
            raise ValueError(
                f"root must lie in folders every user may enter, but {folder} is mode "
                f"{stat.S_IMODE(folder.stat().st_mode):04o} (root={root})"
            )


def _link_tree(source: Path, target: Path) -> None:
    """Hard-link ``source`` (a folder) as ``target``; a copy on another file system."""
    same = source.stat().st_dev == target.parent.stat().st_dev
    subprocess.run(["cp", "-al" if same else "-a", str(source), str(target)], check=True)


def _open_to_all(root: Path) -> None:
    """Let every user read what lies under ``root`` (made with a strict umask, say).

    Its folders are new ones and are opened; a linked file others may not read is
    replaced by a readable copy, so the original keeps its mode.
    """
    for folder, _, files in os.walk(root):
        os.chmod(folder, stat.S_IMODE(os.lstat(folder).st_mode) | 0o555)
        for name in files:
            path = Path(folder, name)
            mode = path.lstat().st_mode
            if stat.S_ISREG(mode) and not mode & stat.S_IROTH:
                shutil.copy2(path, path.with_name(f".{name}.readable"))
                path.with_name(f".{name}.readable").replace(path)
                path.chmod(stat.S_IMODE(mode) | 0o444 | (0o111 if mode & stat.S_IXUSR else 0))


def _checkout_files(checkout: Path) -> list[str]:
    listed = subprocess.run(
        ["git", "-C", str(checkout), "ls-files", "-z", "--cached", "--others"]
        + ["--exclude-standard"],
        capture_output=True,
        text=True,
    )
    if listed.returncode == 0:
        return [f for f in listed.stdout.split("\0") if f and (checkout / f).is_file()]
    files = [f for f in CHECKOUT_FILES if (checkout / f).is_file()]
    for part in CHECKOUT_PARTS:
        found = (checkout / part).rglob("*")
        files += [str(p.relative_to(checkout)) for p in found if p.is_file()]
    return [f for f in files if "__pycache__" not in f]


def _copy_checkout(checkout: Path, target: Path) -> None:
    """The checkout's files (those git tracks or would) linked into ``target``, committed.

    A git repository of its own, as a clone is: the isolation tests try to read its
    history from inside the sandbox.
    """
    same = checkout.stat().st_dev == target.parent.stat().st_dev
    for name in _checkout_files(checkout):
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        (os.link if same else shutil.copy2)(checkout / name, target / name)
    git = ["git", "-C", str(target), "-c", "user.name=graspkit", "-c", "user.email=t@invalid"]
    for args in (["init", "-q"], ["add", "-A"], ["commit", "-q", "-m", "the checkout"]):
        subprocess.run([*git, *args], check=True, capture_output=True)


def _rewrite_scripts(kit_bin: Path, bin_dir: Path) -> None:
    """The kit venv's console scripts, started by the new venv's interpreter."""
    for script in kit_bin.iterdir():
        if (bin_dir / script.name).exists() or not script.is_file():
            continue
        head = script.read_bytes()[:256]
        if head.startswith(b"#!") and b"python" in head.split(b"\n", 1)[0]:
            rest = script.read_text().split("\n", 1)[1]
            (bin_dir / script.name).write_text(f"#!{bin_dir / 'python'}\n{rest}")
            (bin_dir / script.name).chmod(0o755)
        elif not head.startswith(b"#!"):  # a compiled program (ruff): nothing to rewrite
            os.link(script, bin_dir / script.name)


def user_python(root: Path, checkout: Path = REPO_ROOT, kit: Path | None = None) -> Path:
    """A Python interpreter any user can run that imports the kit's packages.

    In ``root`` (an empty folder, every parent of it open to others): ``venv/``, a venv
    of :func:`system_python` whose site-packages, ``share/`` (Jupyter's templates) and
    ``etc/`` are a hard-linked copy of the kit venv's, its console scripts (nbgrader,
    alembic, jupyter, ...) rewritten to start the new interpreter; and ``checkout/``, a
    hard-linked copy of the checkout's files (a git repository of its own). A ``.pth``
    puts ``checkout/`` (``gradertests``) and ``checkout/lib`` (``graspkit``) on the path,
    in place of the kit's editable install. So the user needs neither the checkout nor
    the kit venv, which may sit in folders closed to it. Hard links need ``root`` on
    the same file system; elsewhere the files are copied (slower). The links share the
    files' owner and mode (root's, so the user cannot change them); a file others may
    not read (a checkout made with umask 077) is copied instead and opened to all.

    Parameters
    ----------
    root : Path
        An empty folder that every user may traverse (not one of pytest's, which are
        ``0700``).
    checkout : Path
        The kit's repository.
    kit : Path, optional
        The kit's venv (default: the running one, ``sys.prefix``).

    Returns
    -------
    Path
        ``root/venv/bin/python``.

    Examples
    --------
    A folder must be empty (the fixture ``kit_python`` of the tests' conftest makes one
    per test session):

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     (Path(folder) / "a file").touch()
    ...     user_python(Path(folder))
    Traceback (most recent call last):
    ...
    ValueError: root must be an existing empty folder, got /...
    """
    root, kit = Path(root), Path(kit or sys.prefix)
    if not root.is_dir() or any(root.iterdir()):
        raise ValueError(f"root must be an existing empty folder, got {root}")
    _check_traversable(root)
    python = system_python()
    if not python.exists():
        raise ValueError(f"no {python} for the kit's Python version: {unavailable()}")
    venv = root / "venv"
    subprocess.run([str(python), "-m", "venv", "--without-pip", str(venv)], check=True)
    site = venv / SITE
    site.rmdir()
    _link_tree(kit / SITE, site)
    for part in ("share", "etc"):
        if (kit / part).is_dir():
            _link_tree(kit / part, venv / part)
    _rewrite_scripts(kit / "bin", venv / "bin")
    mine = str(Path(checkout).resolve())
    for path in site.glob("__editable__*"):
        if mine in path.read_text(errors="replace"):
            path.unlink()
    (site / "graspkit-checkout.pth").write_text(f"{root / 'checkout'}\n{root / 'checkout/lib'}\n")
    (root / "checkout").mkdir()
    _copy_checkout(Path(checkout), root / "checkout")
    _open_to_all(root)
    return venv / "bin" / "python"


def user_checkout(python: Path) -> Path:
    """The copy of the checkout that goes with an interpreter of :func:`user_python`.

    What a course for the user is made from (``Course.create(root, checkout /
    "solutions", checkout)``): a course made from the real checkout links its
    ``solutions/`` there, maybe out of the user's reach.

    Parameters
    ----------
    python : Path
        What :func:`user_python` returned.

    Returns
    -------
    Path
        ``root/checkout``.

    Examples
    --------
    >>> user_checkout(Path("/tmp/kit/venv/bin/python"))
    PosixPath('/tmp/kit/checkout')
    >>> user_checkout(Path("/usr/bin/python3"))
    Traceback (most recent call last):
    ...
    ValueError: python must be ROOT/venv/bin/python from user_python, got /usr/bin/python3
    """
    python = Path(python)
    if python.parts[-3:] != ("venv", "bin", "python"):
        raise ValueError(f"python must be ROOT/venv/bin/python from user_python, got {python}")
    return python.parents[2] / "checkout"
