"""``make lab``: JupyterLab for a student or for course staff.

Two modes, chosen per launch (nothing is changed in the Python environment or in the
user's own Jupyter settings):

- ``student``: exactly what a student's environment runs (``make student-env``,
  ``graspkit-lab``): nbgrader's student tools only, the Assignment List panel (fetch,
  submit, fetch feedback) and the Validate button, with the student's nbgrader settings
  (the course id, exchange folder and Validate's time limit of the course, the kit's
  exchange classes of students). :mod:`graspkit.student_mode` writes them (it is their one
  home) into a config folder of this launch (``build/lab/student``) that is put first on
  ``JUPYTER_CONFIG_PATH``.
- ``staff``: every nbgrader tool, with the course's own ``nbgrader_config.py`` and the
  course folder (the repository) as the Formgrader's course. The formgrader is the kit's
  (:mod:`gradertests.course.formgrader`: nbgrader's, with ``make release``'s safety on its
  Generate button and ``make publish``'s gate on its Release button), loaded in place of
  nbgrader's server extension.

Both modes create the exchange folder when it is missing (so the Assignment List says
"no assignments" rather than failing before the first ``make publish``), pass
``--allow-root`` when run as root (JupyterLab refuses root without it) and pass any
further arguments to ``jupyter lab``.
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
from graspkit.student_mode import (
    SERVER_SETTINGS,
    lab_command,
    write_student_config,
    write_tool_settings,
)

__all__ = ["config_dir", "main"]

NBGRADER_FORMGRADER = "nbgrader.server_extensions.formgrader"
#: Staff's formgrader: nbgrader's, with the kit's Generate and staff-only records.
KIT_FORMGRADER = "gradertests.course.formgrader"


def _kit_formgrader(folder: Path) -> None:
    """Load the kit's formgrader in place of nbgrader's, in the staff tools' settings."""
    path = folder / "jupyter_server_config.d" / SERVER_SETTINGS
    settings = json.loads(path.read_text())
    extensions = settings["ServerApp"]["jpserver_extensions"]
    extensions |= {NBGRADER_FORMGRADER: False, KIT_FORMGRADER: True}
    path.write_text(json.dumps(settings, indent=2, sort_keys=True) + "\n")


def config_dir(mode: str, course: Path = REPO_ROOT) -> Path:
    """Write the Jupyter config folder of a launch in ``mode``; return it."""
    if mode not in ("student", "staff"):
        raise ValueError(f"mode must be 'student' or 'staff', got {mode!r}")
    folder = Path(course) / "build" / "lab" / mode
    config = load_config(course)
    if mode == "student":
        timeout = config.Execute.timeout if "timeout" in config.Execute else None
        course_id = config.CourseDirectory.get("course_id", "graspkit")
        return write_student_config(folder, course_id, exchange_root(config).resolve(), timeout)
    settings = [
        "c = get_config()  # noqa: F821",
        "# the course's own nbgrader settings: course id, exchange folder, assignments",
        f"load_subconfig({str(Path(course) / 'nbgrader_config.py')!r})  # noqa: F821",
        f"c.CourseDirectory.root = {str(course)!r}",
    ]
    _kit_formgrader(write_tool_settings(folder, staff_tools=True))
    (folder / "nbgrader_config.py").write_text("\n".join(settings) + "\n")
    return folder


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
    argv = lab_command([str(directory), *lab_args], is_root=os.geteuid() == 0)
    print(f"JupyterLab for {args.mode}s in {directory}/: {' '.join(argv[1:])}", flush=True)
    # The Assignment List fetches into the server's working folder (nbgrader reads its
    # Exchange.assignment_dir, ".", there), so the server starts in the folder it serves.
    os.chdir(directory)
    os.execve(argv[0], argv, env)


if __name__ == "__main__":
    main()
