"""Student mode of JupyterLab: nbgrader's student tools on, its staff tools off.

A student's JupyterLab shows nbgrader's Assignment List (fetch, submit, fetch
feedback) and the Validate button, and none of the staff tools (Formgrader, Course
List, Create Assignment). nbgrader's installation guide turns tools off with
``jupyter labextension disable`` and ``jupyter server extension disable``; this
module writes the same settings into a Jupyter config folder, together with the
student's ``nbgrader_config.py`` (course id, exchange folder and the kit's exchange
classes, :data:`graspkit.exchange.STUDENT_EXCHANGE`). It is the one home of those
settings, read by:

- ``make student-env``, which writes them into ``<env>/etc/jupyter/`` of a shared
  student environment, so plain ``<env>/bin/jupyter lab`` is the student mode;
- ``graspkit-lab``, the console script of the wheel (a laptop without that env);
- ``make lab`` of a checkout of the kit, for the kit's developers.

Turning the tools off is the convenience of a clear student interface, not a lock:
what keeps the course's answers from a student is that she holds none of them and
cannot read staff's folders.

Examples
--------
>>> import tempfile
>>> folder = write_student_config(tempfile.mkdtemp(), "graspkit", "/srv/nbgrader/exchange")
>>> sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
... # doctest: +NORMALIZE_WHITESPACE
['jupyter_server_config.d/zz_graspkit_student_mode.json', 'labconfig/page_config.json',
 'nbgrader_config.py']
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "STAFF_LAB_PLUGINS",
    "STAFF_SERVER_EXTENSIONS",
    "SERVER_SETTINGS",
    "write_tool_settings",
    "nbgrader_settings",
    "write_student_config",
    "lab_command",
    "main",
]

#: nbgrader's Lab plugins for staff, turned off (and locked) in student mode.
STAFF_LAB_PLUGINS: tuple[str, ...] = (
    "@jupyter/nbgrader:formgrader",
    "@jupyter/nbgrader:course-list",
    "@jupyter/nbgrader:create-assignment",
)

#: nbgrader's server extensions behind the staff plugins.
STAFF_SERVER_EXTENSIONS: tuple[str, ...] = (
    "nbgrader.server_extensions.formgrader",
    "nbgrader.server_extensions.course_list",
)

#: The server settings file, in ``jupyter_server_config.d/``. Jupyter merges that
#: folder's files in sorted order, the later winning, and nbgrader installs its own
#: ``nbgrader.json`` there that turns every extension on: this name sorts after it.
SERVER_SETTINGS = "zz_graspkit_student_mode.json"

_COURSE_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def _write_json(path: Path, content: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(content, indent=2, sort_keys=True) + "\n")
    return path


def write_tool_settings(folder: str | Path, staff_tools: bool = False) -> Path:
    """Write which of nbgrader's tools JupyterLab offers into a Jupyter config folder.

    Parameters
    ----------
    folder : str or Path
        A Jupyter config folder (``<env>/etc/jupyter``, or a folder put first on
        ``JUPYTER_CONFIG_PATH``); created if missing.
    staff_tools : bool
        ``False`` (student mode): the staff plugins are disabled and locked (what
        ``jupyter labextension disable`` and ``jupyter labextension lock`` write) and
        their server extensions disabled (what ``jupyter server extension disable``
        writes). ``True`` (staff mode): they are enabled, as ``jupyter labextension
        enable`` and ``jupyter server extension enable`` write it, so this folder wins
        over a folder behind it on the config path that turns them off.

    Returns
    -------
    Path
        The folder.

    Examples
    --------
    >>> import tempfile
    >>> folder = write_tool_settings(tempfile.mkdtemp())
    >>> page = json.loads((folder / "labconfig" / "page_config.json").read_text())
    >>> sorted(page["lockedExtensions"]) == sorted(STAFF_LAB_PLUGINS)
    True
    >>> server = json.loads((folder / "jupyter_server_config.d" / SERVER_SETTINGS).read_text())
    >>> server["ServerApp"]["jpserver_extensions"]["nbgrader.server_extensions.formgrader"]
    False
    >>> page = json.loads((write_tool_settings(folder, staff_tools=True) / "labconfig" /
    ...     "page_config.json").read_text())
    >>> page["disabledExtensions"]["@jupyter/nbgrader:formgrader"], page["lockedExtensions"]
    (False, {})
    >>> write_tool_settings(folder, staff_tools="yes")
    Traceback (most recent call last):
    ...
    TypeError: staff_tools: expected a bool, got 'yes'
    """
    if not isinstance(staff_tools, bool):
        raise TypeError(f"staff_tools: expected a bool, got {staff_tools!r}")
    folder = Path(folder)
    disabled = dict.fromkeys(STAFF_LAB_PLUGINS, not staff_tools)
    locked = {} if staff_tools else disabled
    _write_json(
        folder / "labconfig" / "page_config.json",
        {"disabledExtensions": disabled, "lockedExtensions": locked},
    )
    extensions = dict.fromkeys(STAFF_SERVER_EXTENSIONS, staff_tools)
    _write_json(
        folder / "jupyter_server_config.d" / SERVER_SETTINGS,
        {"ServerApp": {"jpserver_extensions": extensions}},
    )
    return folder


def nbgrader_settings(
    course_id: str, exchange: str | Path | None = None, timeout: int | None = None
) -> str:
    """The text of a student's ``nbgrader_config.py``.

    Parameters
    ----------
    course_id : str
        The course's ``c.CourseDirectory.course_id`` (letters, digits, ``_``, ``.``, ``-``).
    exchange : str or Path, optional
        The course's exchange folder, ``c.Exchange.root``: an absolute path. ``None``
        leaves nbgrader's default, ``/srv/nbgrader/exchange``.
    timeout : int, optional
        ``c.Execute.timeout`` of Validate, in seconds (nbgrader's default: 30).

    Returns
    -------
    str
        Python source for nbgrader's config loader; it sets the kit's exchange classes
        of students, :data:`graspkit.exchange.STUDENT_EXCHANGE`.

    Examples
    --------
    >>> print(nbgrader_settings("graspkit", "/srv/nbgrader/exchange", timeout=120))
    ... # doctest: +NORMALIZE_WHITESPACE
    # nbgrader settings of a graspkit student (graspkit.student_mode writes this file).
    c = get_config()  # noqa: F821
    c.CourseDirectory.course_id = 'graspkit'
    c.Exchange.root = '/srv/nbgrader/exchange'
    c.Execute.timeout = 120
    from graspkit.exchange import STUDENT_EXCHANGE, configure
    configure(c, STUDENT_EXCHANGE)
    >>> nbgrader_settings("graspkit", "exchange")
    Traceback (most recent call last):
    ...
    ValueError: exchange: expected an absolute path, got 'exchange'
    >>> nbgrader_settings("my course")
    Traceback (most recent call last):
    ...
    ValueError: course_id: expected letters, digits, '_', '.' or '-', got 'my course'
    """
    if not isinstance(course_id, str) or not _COURSE_ID.fullmatch(course_id):
        raise ValueError(f"course_id: expected letters, digits, '_', '.' or '-', got {course_id!r}")
    lines = [
        "# nbgrader settings of a graspkit student (graspkit.student_mode writes this file).",
        "c = get_config()  # noqa: F821",
        f"c.CourseDirectory.course_id = {course_id!r}",
    ]
    if exchange is not None:
        if not os.path.isabs(exchange):
            raise ValueError(f"exchange: expected an absolute path, got {str(exchange)!r}")
        lines.append(f"c.Exchange.root = {os.path.normpath(exchange)!r}")
    if timeout is not None:
        if isinstance(timeout, bool) or not isinstance(timeout, int) or timeout <= 0:
            raise ValueError(f"timeout: expected a positive number of seconds, got {timeout!r}")
        lines.append(f"c.Execute.timeout = {timeout}")
    lines += [
        "from graspkit.exchange import STUDENT_EXCHANGE, configure",
        "configure(c, STUDENT_EXCHANGE)",
    ]
    return "\n".join(lines) + "\n"


def write_student_config(
    folder: str | Path,
    course_id: str,
    exchange: str | Path | None = None,
    timeout: int | None = None,
) -> Path:
    """Write the whole student mode into a Jupyter config folder; return the folder.

    The folder gets the tool settings of :func:`write_tool_settings` (staff tools
    off) and the ``nbgrader_config.py`` of :func:`nbgrader_settings` (the arguments
    are theirs). nbgrader and JupyterLab read it wherever it is on Jupyter's config
    path: ``<env>/etc/jupyter`` of the Python environment, or a folder of
    ``JUPYTER_CONFIG_PATH``.

    Examples
    --------
    >>> import tempfile
    >>> folder = write_student_config(tempfile.mkdtemp(), "graspkit", "/srv/exchange")
    >>> "c.Exchange.root = '/srv/exchange'" in (folder / "nbgrader_config.py").read_text()
    True
    """
    text = nbgrader_settings(course_id, exchange, timeout)
    folder = write_tool_settings(folder, staff_tools=False)
    (folder / "nbgrader_config.py").write_text(text)
    return folder


def lab_command(lab_args: Sequence[str], is_root: bool) -> list[str]:
    """The ``jupyter lab`` command line of this Python environment.

    JupyterLab refuses to run as root without ``--allow-root`` (a container, a cloud
    VM): it is added when ``is_root`` and not given already.

    Examples
    --------
    >>> lab_command(["work", "--no-browser"], is_root=True)[1:]
    ['lab', '--allow-root', 'work', '--no-browser']
    >>> lab_command([], is_root=False)[1:]
    ['lab']
    """
    jupyter = str(Path(sys.executable).parent / "jupyter")
    root = ["--allow-root"] if is_root and "--allow-root" not in lab_args else []
    return [jupyter, "lab", *root, *lab_args]


def _default_config_dir() -> Path:
    from jupyter_core.paths import jupyter_data_dir

    return Path(jupyter_data_dir()) / "graspkit" / "student-mode"


def main(argv: Sequence[str] | None = None) -> None:
    """``graspkit-lab``: JupyterLab in student mode, or ``--write-config`` only.

    ``graspkit-lab --exchange PATH --course-id ID [LAB ARGS...]`` writes the student
    mode into a config folder of the user's (``--config-dir``, default
    ``<jupyter data dir>/graspkit/student-mode``), puts it first on
    ``JUPYTER_CONFIG_PATH`` and runs ``jupyter lab LAB ARGS`` of this environment in
    the current folder (fetched assignments land there). With ``--write-config
    FOLDER`` it writes that folder and exits (``make student-env`` writes
    ``<env>/etc/jupyter`` this way).
    """
    parser = argparse.ArgumentParser(
        prog="graspkit-lab",
        description="JupyterLab for a graspkit student: nbgrader's student tools only.",
        allow_abbrev=False,  # --config (JupyterLab's) is not --config-dir
    )
    parser.add_argument("--exchange", help="the course's exchange folder (absolute path)")
    parser.add_argument("--course-id", default="graspkit", help="the course id (graspkit)")
    parser.add_argument("--timeout", type=int, help="Validate's time limit per cell, seconds")
    parser.add_argument("--config-dir", type=Path, help="where to write the student mode")
    parser.add_argument(
        "--write-config", type=Path, metavar="FOLDER", help="write the config folder and exit"
    )
    args, lab_args = parser.parse_known_args(argv)
    target = args.write_config or args.config_dir or _default_config_dir()
    try:
        folder = write_student_config(target, args.course_id, args.exchange, args.timeout)
    except ValueError as error:
        parser.error(str(error))
    if args.write_config is not None:
        print(f"wrote the student mode of {args.course_id} into {folder}")
        return
    lab_args = lab_args[1:] if lab_args[:1] == ["--"] else lab_args
    env = dict(os.environ)
    paths = [str(folder.resolve()), env.get("JUPYTER_CONFIG_PATH", "")]
    env["JUPYTER_CONFIG_PATH"] = os.pathsep.join(filter(None, paths))
    command = lab_command(lab_args, is_root=os.geteuid() == 0)
    print(f"JupyterLab for students of {args.course_id}: {' '.join(command[1:])}", flush=True)
    os.execve(command[0], command, env)


if __name__ == "__main__":
    main()
