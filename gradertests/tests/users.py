"""Real unix users for the tests (the approach of test_isolation_user.py's ``grader_user``).

A stopgap until the shared ``gradertests/tests/unix_users.py`` is merged: users with random
names (``gk`` + hex), removed at the end; a Python they may run with the kit's packages.
"""

from __future__ import annotations

import contextlib
import secrets
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Iterator
from pathlib import Path

from gradertests.course.layout import REPO_ROOT


def make_user(groups: tuple[str, ...] = ()) -> str:
    """A fresh user (no home made), in ``groups`` besides its own; return its name."""
    name = f"gk{secrets.token_hex(4)}"
    extra = ["--groups", ",".join(groups)] if groups else []
    subprocess.run(["useradd", "--no-create-home", "--shell", "/bin/sh", *extra, name], check=True)
    return name


def make_group() -> str:
    """A fresh group (``gk`` + hex); return its name."""
    name = f"gk{secrets.token_hex(4)}"
    subprocess.run(["groupadd", name], check=True)
    return name


def remove_user(name: str) -> None:
    """Remove a user made by :func:`make_user` (its group with it)."""
    subprocess.run(["userdel", name], check=False, capture_output=True)


def remove_group(name: str) -> None:
    """Remove a group made by :func:`make_group`."""
    subprocess.run(["groupdel", name], check=False, capture_output=True)


@contextlib.contextmanager
def scratch_folder() -> Iterator[Path]:
    """A folder under /tmp every user can search (pytest's own are root's, 0700)."""
    base = Path(tempfile.mkdtemp(prefix="graspkit-users-"))
    base.chmod(0o755)
    try:
        yield base
    finally:
        shutil.rmtree(base, ignore_errors=True)


def _wrapper(venv: Path, name: str) -> None:
    """A console script of the kit's venv (nbgrader, alembic) for the users' interpreter."""
    lines = (Path(sys.executable).parent / name).read_text().splitlines()
    (venv / "bin" / name).write_text("\n".join([f"#!{venv}/bin/python", *lines[1:]]) + "\n")
    (venv / "bin" / name).chmod(0o755)


def user_python(root: Path) -> Path:
    """A Python under ``root`` that any user may run, with the kit's packages (made once).

    The kit's interpreter (pyenv's, under /root, 0700) is closed to other users: this is a
    venv of the system's Python of the same minor version that adds the kit's site-packages.
    """
    venv = Path(root) / "user-venv"
    python = venv / "bin" / "python"
    if python.exists():
        return python
    system = Path(f"/usr/bin/python{sys.version_info.major}.{sys.version_info.minor}")
    subprocess.run([str(system), "-m", "venv", "--without-pip", str(venv)], check=True)
    site_dir = next((venv / "lib").glob("python3*/site-packages"))
    kit_site = sysconfig.get_paths()["purelib"]
    (site_dir / "graspkit-kit.pth").write_text(f"import site; site.addsitedir({kit_site!r})\n")
    for script in ("nbgrader", "alembic"):
        _wrapper(venv, script)
    return python


def run_as(user: str, *argv: str, env: dict | None = None, cwd: Path | None = None):
    """Run ``argv`` as ``user`` with a clean environment (the kit importable)."""
    base = {
        "PATH": f"{Path(argv[0]).parent}:/usr/bin:/bin",
        "HOME": str(cwd or "/nonexistent"),
        "PYTHONPATH": str(REPO_ROOT),
        "LANG": "C.UTF-8",
        "MPLBACKEND": "Agg",
        "JUPYTER_PATH": str(Path(sys.prefix) / "share" / "jupyter"),
    }
    base |= env or {}
    command = ["runuser", "-u", user, "--", "env", "-i", *(f"{k}={v}" for k, v in base.items())]
    return subprocess.run([*command, *argv], capture_output=True, text=True, cwd=cwd, timeout=900)
