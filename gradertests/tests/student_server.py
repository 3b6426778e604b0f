"""The student environment of a course server, built as staff build it (``make student-env``).

:func:`make_in_checkout` runs a make target of the checkout the way staff type it;
:func:`build_student_server` lays out a server folder with it: ``env/`` (the shared,
read-only student environment, of the system's Python), ``exchange/`` (the course's
exchange root, ``1777``, baked into the environment's config) and ``dist/`` (the wheel).
The tests' conftest builds one per test session (the fixture ``student_server``).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from gradertests.course.layout import REPO_ROOT
from gradertests.tests.unix_users import system_python

__all__ = ["build_student_server", "make_in_checkout"]


def make_in_checkout(*args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """``make ARGS`` in the checkout, with the kit's venv taken as installed.

    Examples
    --------
    >>> make_in_checkout("need-id", "ID=01_convex_optimization").returncode
    0
    """
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MAKEFLAGS")}
    command = ["make", "--no-print-directory", "-o", ".venv/.installed", *args]
    return subprocess.run(
        command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=timeout
    )


def build_student_server(root: Path) -> Path:
    """Make ``root/exchange`` (``1777``) and ``root/env`` with ``make student-env``.

    Parameters
    ----------
    root : Path
        An empty folder every user may traverse.

    Returns
    -------
    Path
        ``root``.

    Raises
    ------
    RuntimeError
        When ``make student-env`` fails (its log ends the message).
    """
    exchange = Path(root) / "exchange"
    exchange.mkdir(mode=0o1777)
    exchange.chmod(0o1777)  # mkdir's mode goes through the umask
    built = make_in_checkout(
        "student-env",
        f"STUDENT_ENV={root / 'env'}",
        f"STUDENT_PYTHON={system_python()}",
        f"COURSE_EXCHANGE={exchange}",
        f"DIST={root / 'dist'}",
    )
    if built.returncode != 0:
        raise RuntimeError(f"make student-env failed:\n{built.stderr[-4000:]}")
    return Path(root)
