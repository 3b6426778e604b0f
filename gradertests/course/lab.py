"""``make lab``: JupyterLab for a student or for course staff.

Two modes, chosen per launch (nothing is changed in the Python environment or in the
user's own Jupyter settings):

- ``student``: nbgrader's student tools only, the Assignment List panel (fetch, submit,
  fetch feedback) and the Validate button. The staff tools (Formgrader, Course List,
  Create Assignment) are disabled the way nbgrader's installation guide documents,
  ``jupyter labextension disable @jupyter/nbgrader:<plugin>`` and ``jupyter server
  extension disable nbgrader.server_extensions.<extension>``, but written into a config
  folder of this launch (``build/lab/student``) that is put first on
  ``JUPYTER_CONFIG_PATH``; the Lab plugins are also locked, so they cannot be switched
  back on from the plugin manager.
- ``staff``: every nbgrader tool, with the course folder (the repository) as the
  Formgrader's course. The formgrader is the kit's (:mod:`gradertests.course.formgrader`:
  nbgrader's, with ``make release``'s safety on its Generate button and ``make publish``'s
  gate on its Release button), loaded in place of nbgrader's server extension.

Both modes read the course's ``nbgrader_config.py`` (course id, exchange folder) through
a config file in their launch folder, create the exchange folder when it is missing (so
the Assignment List says "no assignments" rather than failing before the first
``make publish``), pass ``--allow-root`` when run as root (JupyterLab
refuses root without it) and pass any further arguments to ``jupyter lab``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from pathlib import Path

from gradertests.course.config import exchange_root, load_config
from gradertests.course.layout import REPO_ROOT

__all__ = ["STAFF_TOOLS", "config_dir", "command", "main"]

# nbgrader's staff tools: Lab plugins and the server extensions behind them.
STAFF_TOOLS = {
    "lab": [
        "@jupyter/nbgrader:formgrader",
        "@jupyter/nbgrader:course-list",
        "@jupyter/nbgrader:create-assignment",
    ],
    "server": [
        "nbgrader.server_extensions.formgrader",
        "nbgrader.server_extensions.course_list",
    ],
}


NBGRADER_FORMGRADER = "nbgrader.server_extensions.formgrader"
#: Staff's formgrader: nbgrader's, with the kit's Generate and staff-only records.
KIT_FORMGRADER = "gradertests.course.formgrader"


def _write_json(path: Path, content: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(content, indent=2, sort_keys=True) + "\n")


def config_dir(mode: str, course: Path = REPO_ROOT) -> Path:
    """Write the Jupyter config folder of a launch in ``mode``; return it."""
    if mode not in ("student", "staff"):
        raise ValueError(f"mode must be 'student' or 'staff', got {mode!r}")
    folder = Path(course) / "build" / "lab" / mode
    folder.mkdir(parents=True, exist_ok=True)
    settings = [
        "c = get_config()  # noqa: F821",
        "# the course's own nbgrader settings: course id, exchange folder, assignments",
        f"load_subconfig({str(Path(course) / 'nbgrader_config.py')!r})  # noqa: F821",
    ]
    if mode == "staff":
        settings.append(f"c.CourseDirectory.root = {str(course)!r}")
    (folder / "nbgrader_config.py").write_text("\n".join(settings) + "\n")
    disabled = STAFF_TOOLS if mode == "student" else {"lab": [], "server": [NBGRADER_FORMGRADER]}
    # What `jupyter labextension disable --level=user` and `jupyter labextension lock`
    # write into a config folder, and what `jupyter server extension disable --user` writes.
    plugins = {name: True for name in disabled["lab"]}
    _write_json(
        folder / "labconfig" / "page_config.json",
        {"disabledExtensions": plugins, "lockedExtensions": plugins},
    )
    extensions = {name: False for name in disabled["server"]}
    if mode == "staff":  # the formgrader through the kit's gates, in place of nbgrader's
        extensions[KIT_FORMGRADER] = True
    _write_json(
        folder / "jupyter_server_config.json", {"ServerApp": {"jpserver_extensions": extensions}}
    )
    return folder


def command(directory: Path, lab_args: list[str], is_root: bool) -> list[str]:
    """The ``jupyter lab`` command line of a launch.

    Examples
    --------
    >>> command(Path("work"), ["--no-browser"], is_root=True)[1:]
    ['lab', 'work', '--allow-root', '--no-browser']
    >>> command(Path("work"), [], is_root=False)[1:]
    ['lab', 'work']
    """
    jupyter = str(Path(sys.executable).parent / "jupyter")
    root = ["--allow-root"] if is_root and "--allow-root" not in lab_args else []
    return [jupyter, "lab", str(directory), *root, *lab_args]


def main(argv: list[str] | None = None) -> None:
    """``python -m gradertests.course.lab --mode student|staff DIRECTORY [-- LAB ARGS...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=["student", "staff"], default="student")
    parser.add_argument("--course", type=Path, default=REPO_ROOT, help="the course folder")
    parser.add_argument("directory", type=Path, help="the folder JupyterLab opens")
    parser.add_argument("lab_args", nargs=argparse.REMAINDER, help="passed to jupyter lab")
    args = parser.parse_args(argv)
    lab_args = args.lab_args[1:] if args.lab_args[:1] == ["--"] else args.lab_args
    directory = args.directory.resolve()
    directory.mkdir(parents=True, exist_ok=True)
    with contextlib.suppress(OSError):  # on a shared server, staff create it
        exchange_root(load_config(args.course)).mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    paths = [str(config_dir(args.mode, args.course.resolve())), env.get("JUPYTER_CONFIG_PATH", "")]
    env["JUPYTER_CONFIG_PATH"] = os.pathsep.join(filter(None, paths))
    if args.mode == "staff":  # the hidden tests of the instructor notebooks import gradertests
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
        # and the formgrader's gradebook runs `alembic`, a script of this Python's venv
        env["PATH"] = os.pathsep.join(
            filter(None, [str(Path(sys.executable).parent), env.get("PATH")])
        )
    argv = command(directory, lab_args, is_root=os.geteuid() == 0)
    print(f"JupyterLab for {args.mode}s in {directory}/: {' '.join(argv[1:])}", flush=True)
    # The Assignment List fetches into the server's working folder (nbgrader reads its
    # Exchange.assignment_dir, ".", there), so the server starts in the folder it serves.
    os.chdir(directory)
    os.execve(argv[0], argv, env)


if __name__ == "__main__":
    main()
