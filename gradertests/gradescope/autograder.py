"""``make gradescope``: the kit as a Gradescope autograder, one container per submission.

    python -m gradertests.gradescope.autograder build [--to DIR] [--assignment ID ...]
    python -m gradertests.gradescope.autograder run [--root DIR]

:func:`build` writes ``DIR/autograder.zip`` (default ``dist/gradescope/``), the file
staff upload as a programming assignment's autograder. At the root of the archive:

- ``setup.sh``, which Gradescope runs once, as root, when it builds the image: it
  finds (or installs with apt) a Python of 3.11 or newer, makes a virtual environment
  in ``/opt/graspkit/venv`` and installs the kit there with its dependencies at the
  pinned versions of ``constraints.txt`` (a venv, because Ubuntu's own Python refuses
  ``pip install`` since 23.04);
- ``run_autograder``, which Gradescope runs once per submission: it starts
  ``python -m gradertests.gradescope.autograder run`` from ``/autograder/source`` (environment
  variables ``AUTOGRADER_ROOT``, default ``/autograder``, and ``PYTHON``, default the
  venv's Python, else ``python3``, let a test run it anywhere);
- ``gradescope.json``, the assignments this archive grades;
- what grading needs: ``pyproject.toml``, ``constraints.txt``, ``README.md``,
  ``nbgrader_config.py``, ``lib/graspkit/``, ``gradertests/`` (without its tests) and
  the instructor notebooks ``solutions/<id>/`` (nbgrader takes the test cells from
  them; student code never sees them, see below).

:func:`run` grades the one submission of the container with the engine of ``make
grade`` (:func:`gradertests.grading.grade`: sanitize with nbgrader's preprocessors, run
the cells in a forked child of the warm sandbox, judge the hidden cells here) in a
scratch nbgrader course, and writes ``/autograder/results/results.json``:

- one test per autograded cell with points, in notebook order, named like
  ``Exercise 1: solve_lp (test_solve_lp)``, with its ``score``, ``max_score``,
  ``status`` and as ``output`` the check's one sentence (the failed property and the
  kind of input) or a pass line; cells with hidden tests are ``"after_due_date"``
  (Gradescope then also hides the total until the due date);
- no test for the written answers: they are graded by hand as manual questions of
  the Gradescope assignment; the top-level ``output`` names them and their points;
- top-level ``score`` (the sum of the tests), ``output`` (which notebook was graded
  as which assignment, nothing about the score), ``execution_time``,
  ``stdout_visibility: "hidden"`` (the grader's log on stdout is for staff) and
  ``extra_data`` (the assignment, the protections that were in force).

The submitted notebook is the one ``.ipynb`` in ``/autograder/submission`` (subfolders
too) named ``<assignment id>.ipynb``, or else the one whose nbgrader cell ids match an
assignment's. Only regular files count: a symbolic link in an upload is never followed.
No notebook, or no way to tell which: ``score`` 0 and a message saying
what to upload. A notebook that is not valid JSON is graded like any broken
submission (zero, with a reason). The exit status is 0 whenever ``results.json``
describes the submission, 1 when the grader itself failed (``results.json`` then says
so, with score 0).

Student code runs in the sandbox child of :mod:`gradertests.grading.sandbox`. Where the
container allows namespaces, the child has the same allow-listed view as under ``make
grade``: the Python stack and its own submission, nothing else. Docker's default
capabilities and seccomp profile usually refuse them; the child then still becomes an
unprivileged uid of its own (Gradescope runs the autograder as root), and ``run`` hands
``source/gradertests``, ``source/solutions``, the scratch course and ``results/`` to the
``nobody`` user with mode 0700 while the notebook runs, so the child can neither read
the checks and solutions nor write a ``results.json`` of its own; the grading process
keeps its capabilities and is not hindered. Everything is given back afterwards. The
protections in force are listed in ``extra_data`` and in the log.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import shutil
import stat
import sys
import tempfile
import time
import traceback
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from gradertests.course.layout import REPO_ROOT, Course, present_assignments
from gradertests.course.markers import HIDDEN_CALL, markers
from gradertests.grading import Limits, grade

__all__ = ["Identified", "SubmissionProblem", "build", "identify", "results_for", "run", "main"]

STUDENT = "student"
MANIFEST = "gradescope.json"
VENV = "/opt/graspkit/venv"
NOBODY = 65534
#: Text that must never reach a student through ``results.json``.
FORBIDDEN = ("Traceback", "gradertests", "HIDDEN TESTS", "### BEGIN", "seed=")
MAX_OUTPUT = 2000

SETUP_SH = f"""#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image:
# a Python >= 3.11 (installed with apt if the image has none), a venv, the kit in it.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
VENV={VENV}
python=""
for candidate in python3.13 python3.12 python3.11 python3; do
  if command -v "$candidate" >/dev/null 2>&1 &&
     "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    python="$candidate"
    break
  fi
done
if [ -z "$python" ]; then
  apt-get update
  apt-get install -y --no-install-recommends python3.11 python3.11-venv
  python=python3.11
fi
if ! "$python" -c 'import ensurepip, venv' >/dev/null 2>&1; then
  apt-get update
  apt-get install -y --no-install-recommends python3-pip \\
    "$("$python" -c 'import sys; print("python%d.%d-venv" % sys.version_info[:2])')"
fi
"$python" -m venv "$VENV"
"$VENV/bin/python" -m pip install --upgrade pip
# The same pinned versions as every other install of the kit (make, CI): constraints.txt.
"$VENV/bin/python" -m pip install /autograder/source --constraint /autograder/source/constraints.txt
"$VENV/bin/python" -c 'import graspkit, nbgrader, cvxpy'
"""

RUN_AUTOGRADER = f"""#!/usr/bin/env bash
# Gradescope runs this once per submission, as root. It grades the notebook in
# $AUTOGRADER_ROOT/submission and writes $AUTOGRADER_ROOT/results/results.json.
root="${{AUTOGRADER_ROOT:-/autograder}}"
if [ -z "${{PYTHON:-}}" ]; then
  PYTHON={VENV}/bin/python
  [ -x "$PYTHON" ] || PYTHON=python3
fi
mkdir -p "$root/results"
# Until the grader writes its own (if Python cannot even start, this one stays):
cat >"$root/results/results.json" <<'JSON'
{{"score": 0.0, "tests": [], "stdout_visibility": "hidden",
 "output": "The autograder failed to start (a problem of the grader, not of your notebook)."}}
JSON
cd "$root/source" || exit 1
export AUTOGRADER_ROOT="$root" PYTHONPATH="$root/source" MPLBACKEND=Agg
# exec: bash reads a script as it runs it, so nothing after this line may run.
exec "$PYTHON" -m gradertests.gradescope.autograder run "$@"
"""


# --- build ----------------------------------------------------------------------------


#: Parts of gradertests/ the autograder never needs: the tests, benchmarks and fixtures.
SKIPPED = {("gradertests", "tests"), ("gradertests", "bench"), ("gradertests", "fixtures")}


def _kit_files(assignments: list[str]) -> list[str]:
    """The repository files the autograder needs, as paths relative to the repository."""
    files = ["pyproject.toml", "constraints.txt", "README.md", "nbgrader_config.py"]
    trees = ["lib/graspkit", "gradertests"] + [f"solutions/{a}" for a in assignments]
    for tree in trees:
        for path in sorted((REPO_ROOT / tree).rglob("*")):
            relative = path.relative_to(REPO_ROOT)
            parts = relative.parts
            if not path.is_file() or path.suffix in {".pyc", ".pyo"}:
                continue
            if any(p == "__pycache__" or p.startswith(".") for p in parts):
                continue
            if parts[:2] in SKIPPED:
                continue
            files.append(relative.as_posix())
    return files


def _add(archive: zipfile.ZipFile, name: str, data: bytes, mode: int) -> None:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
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
    """
    present = present_assignments()
    assignments = list(assignments or present)
    unknown = sorted(set(assignments) - set(present))
    if unknown:
        raise ValueError(f"no solution notebook for {unknown}; present: {present}")
    target = Path(target)
    target.mkdir(parents=True, exist_ok=True)
    zip_path = target / "autograder.zip"
    partial = zip_path.with_suffix(".partial")
    with zipfile.ZipFile(partial, "w") as archive:
        _add(archive, "setup.sh", SETUP_SH.encode(), 0o755)
        _add(archive, "run_autograder", RUN_AUTOGRADER.encode(), 0o755)
        manifest = {"assignments": assignments}
        _add(archive, MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode(), 0o644)
        for name in _kit_files(assignments):
            _add(archive, name, (REPO_ROOT / name).read_bytes(), 0o644)
    partial.replace(zip_path)
    return zip_path


# --- which notebook, which assignment ---------------------------------------------------


class SubmissionProblem(Exception):
    """The submission cannot be graded; the message says what to upload instead."""


@dataclass(frozen=True)
class Identified:
    """The notebook to grade and its assignment; ``how`` says how it was recognised."""

    notebook: Path
    assignment: str
    how: str
    note: str = ""


def _cell_ids(notebook: dict) -> set[str]:
    ids = set()
    cells = notebook.get("cells") if isinstance(notebook, dict) else None
    for cell in cells if isinstance(cells, list) else []:
        meta = cell.get("metadata") if isinstance(cell, dict) else None
        nbgrader = meta.get("nbgrader") if isinstance(meta, dict) else None
        if isinstance(nbgrader, dict) and isinstance(nbgrader.get("grade_id"), str):
            ids.add(nbgrader["grade_id"])
    return ids


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8", errors="replace"))
    except (OSError, ValueError):
        return {}


def _signatures(assignments: list[str]) -> dict[str, set[str]]:
    """Each assignment's cell ids that no other assignment uses (intro, setup are shared)."""
    ids = {
        a: _cell_ids(_read_json(REPO_ROOT / "solutions" / a / f"{a}.ipynb")) for a in assignments
    }
    return {a: ids[a] - set().union(*(ids[b] for b in ids if b != a)) for a in ids}


def _best_match(notebook: dict, signatures: dict[str, set[str]]) -> str | None:
    found = _cell_ids(notebook)
    counts = {a: len(found & ids) for a, ids in signatures.items()}
    best = max(counts.values(), default=0)
    winners = [a for a, n in counts.items() if n == best]
    return winners[0] if best > 0 and len(winners) == 1 else None


def _regular_files(folder: Path) -> list[Path]:
    """The regular files under ``folder``; symbolic links (to files or folders) are not followed.

    An uploaded archive may hold links, and a link could point at anything in the
    container the grader can read, the instructor notebooks among them.
    """
    files = []
    for top, folders, names in os.walk(folder, followlinks=False):
        folders.sort()
        for name in names:
            path = Path(top, name)
            with contextlib.suppress(OSError):
                if stat.S_ISREG(path.lstat().st_mode):
                    files.append(path)
    return sorted(files)


def _notebooks(folder: Path) -> tuple[list[Path], list[str]]:
    """The notebooks of a submission folder (checkpoints, hidden folders and links left out)."""
    notebooks, others = [], []
    for path in _regular_files(folder):
        parts = path.relative_to(folder).parts
        if any(p.startswith(".") or p == "__MACOSX" for p in parts):
            continue
        (notebooks if path.suffix == ".ipynb" else others).append(path)
    return notebooks, [p.relative_to(folder).as_posix() for p in others]


def identify(folder: Path, assignments: list[str]) -> Identified:
    """Find the submitted notebook in ``folder`` and the assignment it belongs to.

    A notebook named ``<assignment>.ipynb`` is taken first; otherwise the notebook
    whose nbgrader cell ids match one assignment's best. Exactly one notebook must be
    found either way.

    Parameters
    ----------
    folder : path
        Where Gradescope put the student's files.
    assignments : list of str
        The assignment ids the autograder grades.

    Returns
    -------
    Identified
        The notebook, its assignment and how it was recognised.

    Raises
    ------
    SubmissionProblem
        With a message for the student when there is no notebook or no way to tell.
    """
    names = ", ".join(f"{a}.ipynb" for a in assignments)
    folder = Path(folder)
    notebooks, others = _notebooks(folder) if folder.is_dir() else ([], [])
    if not notebooks:
        received = ", ".join(others[:10]) + (" ..." if len(others) > 10 else "")
        raise SubmissionProblem(
            "No Jupyter notebook (.ipynb file) was found in your submission"
            + (f" (it holds: {received})" if others else " (it is empty)")
            + f". Upload your notebook, {names}, as a .ipynb file."
        )
    signatures = _signatures(present_assignments())
    by_name = [nb for nb in notebooks if nb.stem in assignments]
    if len(by_name) > 1:
        listed = ", ".join(nb.relative_to(folder).as_posix() for nb in by_name)
        raise SubmissionProblem(f"Your submission holds several notebooks ({listed}); upload one.")
    if by_name:
        notebook = by_name[0]
        content = _best_match(_read_json(notebook), signatures)
        note = ""
        if content and content != notebook.stem:
            note = (
                f"Note: the cells of {notebook.name} look like those of {content}; "
                "check that you uploaded the right notebook."
            )
        return Identified(notebook, notebook.stem, "its file name", note)
    matches = [(nb, _best_match(_read_json(nb), signatures)) for nb in notebooks]
    matched = [(nb, a) for nb, a in matches if a]
    ours = [(nb, a) for nb, a in matched if a in assignments]
    if len(ours) == 1:
        notebook, assignment = ours[0]
        return Identified(notebook, assignment, "its nbgrader cells")
    if len(ours) > 1:
        listed = ", ".join(nb.relative_to(folder).as_posix() for nb, _ in ours)
        raise SubmissionProblem(f"Your submission holds several notebooks ({listed}); upload one.")
    if matched:
        notebook, other = matched[0]
        raise SubmissionProblem(
            f"{notebook.name} is a notebook of {other}, but this Gradescope assignment "
            f"grades {', '.join(assignments)}. Upload {names}."
        )
    listed = ", ".join(nb.relative_to(folder).as_posix() for nb in notebooks)
    raise SubmissionProblem(
        f"No notebook of this assignment was found: {listed} has none of its graded cells. "
        f"Upload {names}, the notebook you worked in (cells keep their ids)."
    )


# --- results.json ----------------------------------------------------------------------


def _safe(text: str) -> str:
    """What a student may read: the grader's sentences, never its internals."""
    text = str(text).strip()
    if any(marker in text for marker in FORBIDDEN):
        return "This test could not be run on your notebook."
    return text[:MAX_OUTPUT]


def _exercise_numbers(notebook: dict) -> dict[str, str]:
    """Map graded functions to their exercise numbers, from the intro's points table."""
    cells = notebook.get("cells") or []
    intro = cells[0].get("source", "") if cells else ""
    intro = "".join(intro) if isinstance(intro, list) else intro
    rows = re.findall(r"^\|\s*Exercise\s+(\w+)\s*\|\s*`(\w+)`", intro, re.M)
    return {function: number for number, function in rows}


def _source(cell: dict) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def results_for(
    assignment: str, scores: dict, record: dict, solution: dict | None = None
) -> tuple[dict, list[str]]:
    """Gradescope's ``results.json`` of one graded submission, and the manual cells.

    Parameters
    ----------
    assignment : str
        The assignment id.
    scores : dict
        The submission's :class:`gradertests.course.layout.CellScore` per grade id.
    record : dict
        The grade record of :func:`gradertests.grading.grade` (``reasons``, ``limits``).
    solution : dict, optional
        The instructor notebook as JSON (default: read from ``solutions/``).

    Returns
    -------
    tuple of (dict, list of str)
        The results (without ``output`` and ``execution_time``) and one line per
        written answer graded by hand.
    """
    if solution is None:
        solution = _read_json(REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb")
    numbers = _exercise_numbers(solution)
    reasons = record.get("reasons", {})
    tests, manual = [], []
    for cell in solution.get("cells", []):
        meta = cell.get("metadata", {}).get("nbgrader", {})
        points = float(meta.get("points") or 0)
        if not meta.get("grade") or points <= 0:
            continue
        grade_id = meta["grade_id"]
        if meta.get("solution"):
            manual.append(f"{grade_id} ({points:g} points)")
            continue
        source = _source(cell)
        region = markers().hidden_region(source)
        call = HIDDEN_CALL.search(region.strip()) if region else None
        function = call.group(2) if call else grade_id.removeprefix("test_")
        cell_score = scores.get(grade_id)
        max_score = float(cell_score.max_score) if cell_score else points
        score = float(cell_score.score or 0.0) if cell_score else 0.0
        passed = score >= max_score
        if passed:
            output = f"{function}: all hidden cases passed." if region else f"{grade_id}: passed."
        else:
            output = (
                reasons.get(grade_id)
                or reasons.get("notebook")
                or (f"{function}: did not pass the hidden tests.")
            )
        number = numbers.get(function)
        name = f"{function} ({grade_id})"
        test = {
            "name": f"Exercise {number}: {name}" if number else name,
            "score": score,
            "max_score": max_score,
            "status": "passed" if passed else "failed",
            "output": _safe(output),
            "visibility": "after_due_date" if region else "visible",
        }
        if number:
            test["number"] = number
        tests.append(test)
    results = {
        "score": sum(t["score"] for t in tests),
        "output_format": "text",
        "test_output_format": "text",
        "test_name_format": "text",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {
            "assignment": assignment,
            "autograded_points": sum(t["max_score"] for t in tests),
            "manual": manual,
            "protections": list(record.get("protections", [])),
            "restarts": record.get("restarts", 0),
        },
    }
    return results, manual


def _summary(identified: Identified, results: dict, manual: list[str]) -> str:
    tests = results["tests"]
    hidden = sum(t["max_score"] for t in tests if t["visibility"] == "after_due_date")
    lines = [
        f"Your notebook {identified.notebook.name} was graded as {identified.assignment} "
        f"(recognised by {identified.how})."
    ]
    if identified.note:
        lines.append(identified.note)
    if hidden:
        lines.append(
            f"Hidden tests carry {hidden:g} autograded points; their results, and your score, "
            "are shown after the due date. A failed test names the property that failed "
            "and the kind of input."
        )
    if manual:
        lines.append(
            "Graded by hand on Gradescope, not by this autograder: " + ", ".join(manual) + "."
        )
    return "\n".join(lines)


def _problem_results(message: str) -> dict:
    return {
        "score": 0.0,
        "output": message,
        "output_format": "text",
        "stdout_visibility": "hidden",
        "tests": [],
    }


GRADER_FAILED = (
    "The autograder failed on this submission: a problem of the grader, not of your "
    "notebook. Course staff can see what happened; you may resubmit later."
)


# --- run -------------------------------------------------------------------------------


def _write_results(folder: Path, results: dict) -> Path:
    """Write ``results.json`` atomically (a file left there by anyone is replaced)."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / "results.json"
    temporary = folder / f".results-{os.getpid()}.json"
    temporary.write_text(json.dumps(results, indent=1) + "\n")
    if target.is_dir() and not target.is_symlink():
        shutil.rmtree(target)
    os.replace(temporary, target)
    return target


@contextlib.contextmanager
def _locked(paths: list[Path]) -> Iterator[bool]:
    """Give ``paths`` to ``nobody`` with mode 0700 (as root only); yield whether done."""
    if os.geteuid() != 0:
        yield False
        return
    saved = []
    try:
        for path in paths:
            info = path.lstat()
            os.chown(path, NOBODY, NOBODY, follow_symlinks=False)
            saved.append((path, info))
            os.chmod(path, 0o700)
    except OSError:
        pass
    try:
        yield len(saved) == len(paths)
    finally:
        for path, info in reversed(saved):
            with contextlib.suppress(OSError):
                os.chown(path, info.st_uid, info.st_gid, follow_symlinks=False)
                os.chmod(path, stat.S_IMODE(info.st_mode))


def _allowed_assignments() -> list[str]:
    manifest = _read_json(REPO_ROOT / MANIFEST)
    present = present_assignments()
    listed = manifest.get("assignments") if isinstance(manifest, dict) else None
    return [a for a in listed if a in present] if isinstance(listed, list) else present


def _grade_one(root: Path, identified: Identified, limits: Limits) -> tuple[dict, int]:
    """Grade the identified notebook in a scratch course; return results and exit status."""
    assignment = identified.assignment
    scratch = Path(tempfile.mkdtemp(prefix="graspkit-gradescope-"))
    secrets = [root / "results", scratch]
    if REPO_ROOT.resolve() == (root / "source").resolve():
        secrets += [p for p in (REPO_ROOT / "gradertests", REPO_ROOT / "solutions") if p.exists()]
    previous_tempdir = tempfile.tempdir
    try:
        course = Course.create(scratch / "course")
        target = course.path("submitted", assignment, STUDENT)
        target.parent.mkdir(parents=True)
        shutil.copyfile(identified.notebook, target, follow_symlinks=False)
        with _locked(secrets) as locked:
            tempfile.tempdir = str(scratch)  # the sandbox's working folders go in there too
            try:
                # Gradescope's containers seldom allow namespaces: there the locked
                # folders and the child's own uid stand in for the view (see above).
                # One container per submission: no student id, no secret.
                records = grade(
                    course.root,
                    [assignment],
                    jobs=1,
                    feedback=False,
                    limits=limits,
                    per_student_seeds=False,
                    unisolated_ok=True,
                )
            finally:
                tempfile.tempdir = previous_tempdir
            record = records[assignment][STUDENT]
            scores = course.scores(assignment)[STUDENT]
        results, manual = results_for(assignment, scores, record)
        if locked:
            results["extra_data"]["protections"].append("locked-folders")
        results["output"] = _summary(identified, results, manual)
        _log(identified, results, record)
        if record.get("grader_error"):
            results["output"] = GRADER_FAILED
            return results, 1
        return results, 0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _log(identified: Identified, results: dict, record: dict) -> None:
    """What staff see in Gradescope's stdout box (students do not)."""
    extra = results["extra_data"]
    print(f"graded {identified.notebook} as {identified.assignment} ({identified.how})")
    for test in results["tests"]:
        print(f"  {test['score']:g}/{test['max_score']:g}  {test['name']}: {test['output']}")
    print(f"  score {results['score']:g} of {extra['autograded_points']:g} autograded points")
    print(f"  protections: {', '.join(extra['protections']) or 'none'}")
    if record.get("limits"):
        print(f"  limits hit: {record['limits']}")
    if record.get("grader_error"):
        print(f"  the sandbox failed:\n{record['grader_error']}")


def run(root: Path | None = None, limits: Limits | None = None) -> int:
    """Grade the submission of a Gradescope container and write ``results/results.json``.

    Parameters
    ----------
    root : path, optional
        The autograder folder (default: ``$AUTOGRADER_ROOT``, else ``/autograder``),
        holding ``source/``, ``submission/`` and ``results/``.
    limits : Limits, optional
        What the notebook may use (default: :class:`gradertests.grading.Limits`).

    Returns
    -------
    int
        0 when ``results.json`` describes the submission (broken or not), 1 when the
        grader itself failed (``results.json`` then says so).
    """
    root = Path(root or os.environ.get("AUTOGRADER_ROOT") or "/autograder").resolve()
    results_dir = root / "results"
    started = time.monotonic()
    status = 1
    _write_results(results_dir, _problem_results(GRADER_FAILED))  # until we know better
    try:
        identified = identify(root / "submission", _allowed_assignments())
        results, status = _grade_one(root, identified, limits or Limits())
    except SubmissionProblem as problem:
        print(f"not graded: {problem}")
        results, status = _problem_results(str(problem)), 0
    except Exception:
        traceback.print_exc(file=sys.stdout)
        results = _problem_results(GRADER_FAILED)
    results["execution_time"] = round(time.monotonic() - started)
    _write_results(results_dir, results)
    return status


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point: ``build`` the archive or ``run`` the autograder."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    make = commands.add_parser("build", help="write autograder.zip")
    make.add_argument("--to", type=Path, default=REPO_ROOT / "dist" / "gradescope")
    make.add_argument(
        "--assignment",
        action="append",
        dest="assignments",
        help="grade only this assignment (repeatable; default: every present one)",
    )
    grade_it = commands.add_parser("run", help="grade the submission of this container")
    grade_it.add_argument("--root", type=Path, default=None, help="default: $AUTOGRADER_ROOT")
    grade_it.add_argument("--cell-timeout", type=float, default=Limits.cell_seconds)
    grade_it.add_argument("--notebook-timeout", type=float, default=Limits.notebook_seconds)
    grade_it.add_argument("--memory-mb", type=int, default=Limits.memory_mb)
    args = parser.parse_args(argv)
    if args.command == "build":
        path = build(args.to, args.assignments)
        with zipfile.ZipFile(path) as archive:
            manifest = json.loads(archive.read(MANIFEST))
            count = len(archive.namelist())
        print(f"wrote {path} ({count} files, {path.stat().st_size // 1024} KiB)")
        print(f"grades: {', '.join(manifest['assignments'])}")
        return 0
    limits = Limits(
        cell_seconds=args.cell_timeout,
        notebook_seconds=args.notebook_timeout,
        memory_mb=args.memory_mb,
    )
    return run(args.root, limits)


if __name__ == "__main__":
    sys.exit(main())
