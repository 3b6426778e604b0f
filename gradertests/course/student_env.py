"""``make wheel`` and ``make student-env``: what a student installs, or is given.

- :func:`build_wheel` builds ``dist/graspkit-<version>-py3-none-any.whl`` from a clean
  copy of the library (``lib/graspkit``, ``pyproject.toml``, and ``lib/README.md`` as the
  wheel's page), so the wheel holds exactly the student library and nothing a build
  left behind.
- :func:`build_env` makes the shared, read-only student environment of a course server:
  a venv of a Python every user may run, the wheel installed in it with the pinned
  versions of ``constraints.txt`` (the runtime dependencies only), ``unneeded.txt``
  removed again, the student mode written into the environment's own Jupyter config
  (``<env>/etc/jupyter``, by the installed ``graspkit-lab --write-config``, so that
  plain ``<env>/bin/jupyter lab`` is the student mode) and everything made readable by
  all and writable by its owner only.

Neither reads ``solutions/`` or the rest of ``gradertests/``; the course id and
Validate's time limit come from the course's ``nbgrader_config.py``.
"""

from __future__ import annotations

import argparse
import shutil
import stat
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

from gradertests.course.config import exchange_root, load_config
from gradertests.course.layout import REPO_ROOT

__all__ = ["build_wheel", "build_env", "check_runnable_by_all", "wheel_name", "main"]

#: What the student's ``nbgrader_config.py`` of an environment made here says.
STUDENT_MODE_MARK = "graspkit.student_mode writes this file"
#: What the wheel is built from: {path in the build's copy: path in the repository}. The
#: wheel's page (``readme`` of ``pyproject.toml``) is the library's own ``lib/README.md``,
#: for students, not the kit's README for staff.
WHEEL_SOURCES = {
    "pyproject.toml": "pyproject.toml",
    "README.md": "lib/README.md",
    "lib/graspkit": "lib/graspkit",
}


def wheel_name(source: Path = REPO_ROOT) -> str:
    """The file name of the wheel of the version in ``pyproject.toml``.

    Examples
    --------
    >>> wheel_name().startswith("graspkit-") and wheel_name().endswith("-py3-none-any.whl")
    True
    """
    project = tomllib.loads((Path(source) / "pyproject.toml").read_text())["project"]
    return f"{project['name']}-{project['version']}-py3-none-any.whl"


def _pip(python: Path = Path(sys.executable)) -> list[str]:
    return [str(python), "-m", "pip", "--quiet", "--disable-pip-version-check"]


def build_wheel(dist: Path, source: Path = REPO_ROOT) -> Path:
    """Build the wheel of the library into ``dist``; return its path.

    The build runs in a temporary copy of :data:`WHEEL_SOURCES` (without
    ``__pycache__``), so nothing is written into the checkout and no file left in an
    old ``build/`` folder can slip into the wheel.
    """
    dist = Path(dist).resolve()
    dist.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    with tempfile.TemporaryDirectory(prefix="graspkit-wheel-") as scratch:
        for name, origin in WHEEL_SOURCES.items():
            origin, copy = Path(source) / origin, Path(scratch) / name
            copy.parent.mkdir(parents=True, exist_ok=True)
            if origin.is_dir():
                shutil.copytree(origin, copy, ignore=ignore)
            else:
                shutil.copy2(origin, copy)
        command = [*_pip(), "wheel", "--no-deps", "--wheel-dir", str(dist), scratch]
        subprocess.run(command, check=True)
    wheel = dist / wheel_name(source)
    if not wheel.is_file():
        raise RuntimeError(f"pip wheel wrote no {wheel.name} into {dist}")
    return wheel


def check_runnable_by_all(python: Path) -> Path:
    """Return the real path of ``python``, or raise ``ValueError`` if some user cannot run it.

    A venv runs its base interpreter: one under a private home (pyenv's, under
    ``/root``) makes an environment no student can start.

    Examples
    --------
    >>> check_runnable_by_all(Path("/usr/bin/env")).name
    'env'
    >>> check_runnable_by_all(Path("/no/such/python"))
    Traceback (most recent call last):
    ...
    ValueError: python: expected an interpreter, got '/no/such/python', which does not exist
    """
    real = Path(python).resolve()
    if not real.is_file():
        raise ValueError(f"python: expected an interpreter, got '{python}', which does not exist")
    closed = [
        folder
        for folder in real.parents
        if not folder.stat().st_mode & stat.S_IXOTH  # not traversable by others
    ]
    if closed or real.stat().st_mode & (stat.S_IROTH | stat.S_IXOTH) != (
        stat.S_IROTH | stat.S_IXOTH
    ):
        where = f" ({closed[0]} is closed to other users)" if closed else ""
        raise ValueError(
            f"python: expected an interpreter every user may run, got '{python}'{where}; "
            "pick the system's, e.g. STUDENT_PYTHON=/usr/bin/python3"
        )
    return real


def _clear_previous(prefix: Path) -> None:
    """Remove an environment this command made before; refuse any other existing folder."""
    if not prefix.exists():
        return
    settings = prefix / "etc" / "jupyter" / "nbgrader_config.py"
    made_here = (prefix / "pyvenv.cfg").is_file() and settings.is_file()
    if not made_here or STUDENT_MODE_MARK not in settings.read_text():
        raise ValueError(
            f"prefix: expected a new folder or a student environment made by this command, "
            f"got '{prefix}', which holds something else; pick another STUDENT_ENV"
        )
    shutil.rmtree(prefix)


def build_env(
    prefix: Path,
    wheel: Path,
    python: Path,
    exchange: Path,
    course: Path = REPO_ROOT,
) -> Path:
    """Make the shared, read-only student environment at ``prefix``; return it.

    Parameters
    ----------
    prefix : Path
        The environment's folder (``/opt/graspkit-student``): a new folder, or an
        environment this function made before, which is made anew.
    wheel : Path
        The wheel of :func:`build_wheel`.
    python : Path
        The interpreter of the venv: one every user may run
        (:func:`check_runnable_by_all`).
    exchange : Path
        The course's exchange folder, absolute, written into the environment's
        ``nbgrader_config.py``.
    course : Path
        The course, whose ``nbgrader_config.py`` gives the course id and Validate's
        ``c.Execute.timeout``, and whose ``constraints.txt`` and ``unneeded.txt`` pin and
        trim what is installed.
    """
    python = check_runnable_by_all(python)
    if not Path(exchange).is_absolute():
        raise ValueError(f"exchange: expected an absolute path, got '{exchange}'")
    config = load_config(course)
    prefix = Path(prefix).absolute()
    _clear_previous(prefix)
    subprocess.run([str(python), "-m", "venv", "--without-pip", str(prefix)], check=True)
    # The kit's own pip installs into the new venv: the environment carries no pip.
    target = [*_pip(), "--python", str(prefix / "bin" / "python")]
    subprocess.run(
        [*target, "install", "--constraint", str(course / "constraints.txt"), str(wheel)],
        check=True,
    )
    subprocess.run([*target, "uninstall", "--yes", "-r", str(course / "unneeded.txt")], check=True)
    student_mode = [
        str(prefix / "bin" / "graspkit-lab"),
        f"--write-config={prefix / 'etc' / 'jupyter'}",
        f"--course-id={config.CourseDirectory.get('course_id', 'graspkit')}",
        f"--exchange={exchange}",
    ]
    if "timeout" in config.Execute:
        student_mode.append(f"--timeout={config.Execute.timeout}")
    subprocess.run(student_mode, check=True)
    subprocess.run(["chmod", "-R", "a+rX,go-w", str(prefix)], check=True)
    return prefix


def main(argv: list[str] | None = None) -> int:
    """``python -m gradertests.course.student_env wheel|env [options]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["wheel", "env"])
    parser.add_argument("--dist", type=Path, default=REPO_ROOT / "dist", help="the wheel's folder")
    parser.add_argument("--prefix", type=Path, help="env: the environment's folder")
    parser.add_argument("--python", type=Path, help="env: the interpreter every user may run")
    parser.add_argument("--exchange", type=Path, help="env: the exchange (default: the course's)")
    parser.add_argument("--course", type=Path, default=REPO_ROOT)
    args = parser.parse_args(argv)
    wheel = build_wheel(args.dist, args.course)
    if args.what == "wheel":
        print(f"built {wheel}")
        return 0
    if args.prefix is None or args.python is None:
        parser.error("env needs --prefix (STUDENT_ENV=...) and --python (STUDENT_PYTHON=...)")
    exchange = args.exchange or exchange_root(load_config(args.course))
    try:
        prefix = build_env(args.prefix, wheel, args.python, exchange.absolute(), args.course)
    except ValueError as error:
        print(f"no student environment: {error}", file=sys.stderr)
        return 2
    print(
        f"built the student environment {prefix} (exchange {exchange}): students run "
        f"{prefix / 'bin' / 'jupyter'} lab"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
