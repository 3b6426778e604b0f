"""``autograder.zip``: what staff upload as the autograder of a Gradescope assignment.

At the root of the archive:

- ``setup.sh``, which Gradescope runs once, as root, when it builds the image: it
  finds (or installs with apt) a Python of 3.11 or newer, makes a virtual environment
  in :data:`VENV` and installs the kit there with its dependencies at the pinned
  versions of ``constraints.txt`` (a venv, because Ubuntu's own Python refuses
  ``pip install`` since 23.04);
- ``run_autograder``, which Gradescope runs once per submission: it starts
  ``python -m gradertests.gradescope run`` from ``/autograder/source`` (environment
  variables ``AUTOGRADER_ROOT``, default ``/autograder``, and ``PYTHON``, default the
  venv's Python, else ``python3``, let a test run it anywhere);
- :data:`MANIFEST`, the assignments this archive grades;
- what grading needs: ``pyproject.toml``, ``constraints.txt``, ``unneeded.txt``, ``README.md``,
  ``nbgrader_config.py``, ``lib/graspkit/``, ``gradertests/`` without what
  :data:`LEFT_OUT` names, and the instructor notebooks ``solutions/<id>/`` (nbgrader
  takes the test cells from them; student code never sees them).

Both scripts are rendered with jinja2 from ``templates/`` beside this module.
"""

from __future__ import annotations

import json
import stat
import zipfile
from pathlib import Path, PurePosixPath

import jinja2

from gradertests.course.layout import REPO_ROOT, present_assignments
from gradertests.gradescope.notebooks import read_json
from gradertests.gradescope.results import FAILED_TO_START, problem_results

__all__ = [
    "LEFT_OUT",
    "MANIFEST",
    "VENV",
    "build",
    "kit_files",
    "manifest_assignments",
    "render",
]

MANIFEST = "gradescope.json"
#: Where ``setup.sh`` installs the kit and ``run_autograder`` finds its Python.
VENV = "/opt/graspkit/venv"
TEMPLATES = Path(__file__).parent / "templates"
#: The scripts at the root of the archive, rendered from ``templates/``.
SCRIPTS = ("setup.sh", "run_autograder")
#: The files always shipped, besides the trees of :data:`TREES` and the solutions.
FILES = ("pyproject.toml", "constraints.txt", "unneeded.txt", "README.md", "nbgrader_config.py")
TREES = ("lib/graspkit", "gradertests")
#: Parts of ``gradertests/`` that grading never loads (no process of a graded
#: ``run_autograder`` imports them): the tests, benchmarks and fixtures, and the course
#: tools of ``make demo``, ``lab``, ``student-env``, ``lectures`` and ``publish`` with the
#: submission builder they share with the tests, and the lecture site's template.
#: ``course/release.py`` and ``course/due_dates.py`` stay: the engine runs ``nbgrader
#: generate_assignment``, whose steps include their ``TagVisibleTests`` and ``SaveDueDate``.
LEFT_OUT = tuple(
    PurePosixPath(p)
    for p in (
        "gradertests/tests",
        "gradertests/bench",
        "gradertests/fixtures",
        "gradertests/course/demo.py",
        "gradertests/course/lab.py",
        "gradertests/course/student_env.py",
        "gradertests/course/lectures.py",
        "gradertests/course/publish.py",
        "gradertests/course/submissions.py",
        "gradertests/templates/graspkit_lecture",
    )
)
#: One fixed timestamp, so that the same kit gives the same archive.
EPOCH = (2020, 1, 1, 0, 0, 0)


def _shipped(relative: PurePosixPath) -> bool:
    """Whether a file of the kit's trees goes into the archive."""
    if relative.suffix in {".pyc", ".pyo"}:
        return False
    if any(part == "__pycache__" or part.startswith(".") for part in relative.parts):
        return False
    return not any(relative.is_relative_to(left_out) for left_out in LEFT_OUT)


def kit_files(assignments: list[str]) -> list[str]:
    """The repository files the autograder needs, as paths relative to the repository.

    Parameters
    ----------
    assignments : list of str
        The assignments whose instructor notebooks are shipped.

    Returns
    -------
    list of str
        POSIX paths relative to the repository root, the fixed files first.

    Examples
    --------
    >>> files = kit_files(["01_convex_optimization"])
    >>> "gradertests/harness.py" in files, "gradertests/course/demo.py" in files
    (True, False)
    """
    files = list(FILES)
    for tree in [*TREES, *(f"solutions/{a}" for a in assignments)]:
        for path in sorted((REPO_ROOT / tree).rglob("*")):
            relative = PurePosixPath(path.relative_to(REPO_ROOT).as_posix())
            if path.is_file() and _shipped(relative):
                files.append(str(relative))
    return files


def render(script: str) -> str:
    """The text of one of :data:`SCRIPTS`, rendered from its template.

    Examples
    --------
    >>> 'VENV="/opt/graspkit/venv"' in render("setup.sh")
    True
    >>> 'exec "$PYTHON" -m gradertests.gradescope run' in render("run_autograder")
    True
    """
    environment = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    return environment.get_template(script).render(
        venv=VENV,
        failed_to_start=json.dumps(problem_results(FAILED_TO_START)),
    )


def _add(archive: zipfile.ZipFile, name: str, data: bytes, mode: int) -> None:
    info = zipfile.ZipInfo(name, date_time=EPOCH)
    info.external_attr = (stat.S_IFREG | mode) << 16
    info.compress_type = zipfile.ZIP_DEFLATED
    archive.writestr(info, data)


def build(
    target: Path = REPO_ROOT / "dist" / "gradescope", assignments: list[str] | None = None
) -> Path:
    """Write ``autograder.zip`` for Gradescope into ``target``; return its path.

    Parameters
    ----------
    target : path
        The folder to write into (created if needed).
    assignments : list of str, optional
        The assignments the archive grades (default: every present assignment).
        Only their instructor notebooks go into the archive.

    Returns
    -------
    Path
        The archive written.

    Raises
    ------
    ValueError
        When an assignment has no solution notebook.
    """
    present = present_assignments()
    assignments = list(assignments or present)
    unknown = sorted(set(assignments) - set(present))
    if unknown:
        raise ValueError(f"assignments: no solution notebook for {unknown}; present: {present}")
    target = Path(target)
    target.mkdir(parents=True, exist_ok=True)
    zip_path = target / "autograder.zip"
    partial = zip_path.with_suffix(".partial")
    with zipfile.ZipFile(partial, "w") as archive:
        for script in SCRIPTS:
            _add(archive, script, render(script).encode(), 0o755)
        manifest = json.dumps({"assignments": assignments}, indent=1) + "\n"
        _add(archive, MANIFEST, manifest.encode(), 0o644)
        for name in kit_files(assignments):
            _add(archive, name, (REPO_ROOT / name).read_bytes(), 0o644)
    partial.replace(zip_path)
    return zip_path


def manifest_assignments() -> list[str]:
    """The assignments this archive grades: its manifest's, else every present one."""
    manifest = read_json(REPO_ROOT / MANIFEST)
    present = present_assignments()
    listed = manifest.get("assignments") if isinstance(manifest, dict) else None
    return [a for a in listed if a in present] if isinstance(listed, list) else present
