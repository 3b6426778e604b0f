"""``make gradescope``: the archive, and ``run_autograder`` run the way Gradescope runs it.

Each run lays out a folder as Gradescope's container does (``source/`` = the archive
unzipped, ``submission/`` = the student's upload, ``results/``), runs
``source/run_autograder`` as a subprocess with ``AUTOGRADER_ROOT`` pointing at it and
this venv's Python (``setup.sh`` is not run: the venv already holds the kit), and
checks the ``results.json`` it writes against Gradescope's specification and against
the fixture's expected losses.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, present_assignments
from gradertests.course.submissions import build_submission, graded_test_cells
from gradertests.fixtures import class_of
from gradertests.gradescope.bundle import build
from gradertests.gradescope.identify import SubmissionProblem, identify
from gradertests.gradescope.lock import locked_away

pytestmark = pytest.mark.xdist_group("gradescope")

ASSIGNMENT = "01_convex_optimization"
SOLUTION = REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
RELEASE = REPO_ROOT / "notebooks" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
VISIBILITY = {"hidden", "after_due_date", "after_published", "visible"}
FORMATS = {"text", "html", "simple_format", "md", "ansi"}
TOP_KEYS = {
    "score",
    "execution_time",
    "output",
    "output_format",
    "test_output_format",
    "test_name_format",
    "visibility",
    "stdout_visibility",
    "extra_data",
    "tests",
    "leaderboard",
}
TEST_KEYS = {
    "score",
    "max_score",
    "status",
    "name",
    "name_format",
    "number",
    "output",
    "output_format",
    "tags",
    "visibility",
    "extra_data",
}
FORBIDDEN = ("gradertests", "HIDDEN TESTS", "Traceback", "BEGIN SOLUTION", "seed=")


@pytest.fixture(scope="module")
def archive(tmp_path_factory) -> Path:
    return build(tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="module")
def solution() -> dict:
    return json.loads(SOLUTION.read_text())


def _container(archive: Path, root: Path) -> Path:
    """Unzip the archive into ``root/source`` as ``unzip`` would (modes kept)."""
    source = root / "source"
    with zipfile.ZipFile(archive) as zipped:
        for info in zipped.infolist():
            path = Path(zipped.extract(info, source))
            mode = info.external_attr >> 16
            if mode:
                path.chmod(stat.S_IMODE(mode))
    (root / "submission").mkdir()
    return root


def _run_autograder(root: Path) -> tuple[subprocess.CompletedProcess, dict]:
    env = dict(os.environ, AUTOGRADER_ROOT=str(root), PYTHON=sys.executable)
    env.pop("PYTHONPATH", None)  # run_autograder sets its own
    done = subprocess.run(
        [str(root / "source" / "run_autograder")],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    results = root / "results" / "results.json"
    assert results.exists(), f"no results.json; stdout:\n{done.stdout}\nstderr:\n{done.stderr}"
    return done, json.loads(results.read_text())


def _assert_gradescope_format(results: dict) -> None:
    """Required keys and types of Gradescope's results.json, nothing undocumented."""
    assert set(results) <= TOP_KEYS, set(results) - TOP_KEYS
    assert isinstance(results["score"], (int, float))
    assert isinstance(results["output"], str) and results["output"]
    assert isinstance(results["execution_time"], (int, float))
    assert results["stdout_visibility"] == "hidden"
    assert results.get("visibility", "visible") in VISIBILITY
    for key in ("output_format", "test_output_format", "test_name_format"):
        assert results.get(key, "text") in FORMATS
    assert isinstance(results["tests"], list)
    for test in results["tests"]:
        assert set(test) <= TEST_KEYS, set(test) - TEST_KEYS
        assert isinstance(test["name"], str) and test["name"]
        assert isinstance(test["score"], (int, float))
        assert isinstance(test["max_score"], (int, float))
        assert 0 <= test["score"] <= test["max_score"]
        assert isinstance(test["output"], str) and test["output"]
        assert test["visibility"] in VISIBILITY
        assert test["status"] == ("passed" if test["score"] == test["max_score"] else "failed")
    text = json.dumps(results)
    for marker in FORBIDDEN:
        assert marker not in text, f"results.json shows {marker!r}"


def _cell_points(solution: dict) -> dict[str, tuple[float, bool]]:
    """Points and whether it has hidden tests, per autograded test cell with points."""
    cells = {}
    for cell in solution["cells"]:
        meta = cell["metadata"].get("nbgrader", {})
        if meta.get("grade") and not meta.get("solution") and meta.get("points", 0) > 0:
            cells[meta["grade_id"]] = (
                float(meta["points"]),
                "HIDDEN TESTS" in "".join(cell["source"]),
            )
    return cells


def _submissions():
    solution = nbformat.read(SOLUTION, 4)
    return {s.student: s for s in class_of(ASSIGNMENT, graded_test_cells(solution))}


@pytest.mark.parametrize("student", ["alex_full", "blair_blank", "casey_partial"])
def test_run_autograder_writes_gradescope_results(student, archive, solution, tmp_path):
    submission = _submissions()[student]
    notebook = build_submission(nbformat.read(RELEASE, 4), nbformat.read(SOLUTION, 4), submission)
    root = _container(archive, tmp_path / "autograder")
    nbformat.write(notebook, root / "submission" / f"{ASSIGNMENT}.ipynb")
    done, results = _run_autograder(root)
    assert done.returncode == 0, done.stdout + done.stderr
    _assert_gradescope_format(results)

    cells = _cell_points(solution)
    by_cell = {re.search(r"\((\w+)\)$", t["name"]).group(1): t for t in results["tests"]}
    assert list(by_cell) == list(cells), "one test per autograded cell, in notebook order"
    for grade_id, (points, hidden) in cells.items():
        test = by_cell[grade_id]
        assert test["max_score"] == points, grade_id
        assert test["visibility"] == ("after_due_date" if hidden else "visible"), grade_id
    assert results["score"] == sum(t["score"] for t in results["tests"])
    lost = {g for g, t in by_cell.items() if t["score"] < t["max_score"]}
    assert lost == set(submission.loses)
    if student == "alex_full":
        assert results["score"] == sum(points for points, _ in cells.values())
    if student == "blair_blank":
        assert results["score"] == 0
    for grade_id, test in by_cell.items():
        function = grade_id.removeprefix("test_")
        assert test["name"].endswith(f"{function} ({grade_id})")
        assert test["output"].startswith(f"{function}: ")
        assert "\n" not in test["output"] and test["output"].endswith(".")
        if grade_id in lost:
            assert ", on " in test["output"], "a reason names the kind of input"
        else:
            assert "passed" in test["output"]
    assert ASSIGNMENT in results["output"]
    assert "answer_min_norm_qp" in results["output"], "written answers are named"
    assert "answer_min_norm_qp" not in by_cell
    # Everything is given back after the run.
    assert (root / "source" / "gradertests").stat().st_uid == os.getuid()
    assert (root / "results").stat().st_uid == os.getuid()


def test_unreadable_notebook_scores_zero_with_a_reason(archive, solution, tmp_path):
    root = _container(archive, tmp_path / "autograder")
    (root / "submission" / f"{ASSIGNMENT}.ipynb").write_text("{ this is not a notebook")
    done, results = _run_autograder(root)
    assert done.returncode == 0, done.stdout + done.stderr
    _assert_gradescope_format(results)
    assert results["score"] == 0
    assert len(results["tests"]) == len(_cell_points(solution))
    for test in results["tests"]:
        assert "not a notebook nbgrader can read" in test["output"]


def test_a_submission_without_notebook_gets_zero_and_an_explanation(archive, tmp_path):
    root = _container(archive, tmp_path / "autograder")
    (root / "submission" / "answers.txt").write_text("my answers")
    done, results = _run_autograder(root)
    assert done.returncode == 0, done.stdout + done.stderr
    _assert_gradescope_format(results)
    assert results["score"] == 0 and results["tests"] == []
    assert "No Jupyter notebook" in results["output"]
    assert "answers.txt" in results["output"] and f"{ASSIGNMENT}.ipynb" in results["output"]


def test_a_grader_that_cannot_start_still_leaves_results(archive, tmp_path):
    root = _container(archive, tmp_path / "autograder")
    env = dict(os.environ, AUTOGRADER_ROOT=str(root), PYTHON="/bin/false")
    done = subprocess.run([str(root / "source" / "run_autograder")], env=env, timeout=60)
    assert done.returncode != 0
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0 and results["tests"] == []
    assert "failed to start" in results["output"]


def test_the_archive_holds_the_kit_and_no_tests(archive):
    with zipfile.ZipFile(archive) as zipped:
        names = set(zipped.namelist())
        modes = {i.filename: stat.S_IMODE(i.external_attr >> 16) for i in zipped.infolist()}
        setup = zipped.read("setup.sh").decode()
        runner = zipped.read("run_autograder").decode()
        manifest = json.loads(zipped.read("gradescope.json"))
    for name in ("setup.sh", "run_autograder"):
        assert modes[name] & 0o111 == 0o111, f"{name} is not executable"
    kit = ("pyproject.toml", "README.md", "unneeded.txt", "nbgrader_config.py")
    for name in (*kit, "lib/graspkit/__init__.py"):
        assert name in names
    assert "gradertests/grading/grader.py" in names and "gradertests/grading/sandbox.py" in names
    assert manifest["assignments"] == present_assignments()
    for assignment in present_assignments():
        assert f"solutions/{assignment}/{assignment}.ipynb" in names
    assert not [n for n in names if n.startswith("gradertests/tests/") or "__pycache__" in n]
    assert not [n for n in names if n.startswith(("notebooks/", "dist/", "build/"))]
    assert "pip install /autograder/source" in setup
    assert "pip uninstall --yes -r /autograder/source/unneeded.txt" in setup
    assert "AUTOGRADER_ROOT" in runner and "gradertests.gradescope run" in runner
    for script in (setup, runner):
        subprocess.run(["bash", "-n"], input=script, text=True, check=True)


def test_the_archive_leaves_out_what_grading_never_imports(archive):
    """The runs above grade from this archive, so nothing left out here is ever imported."""
    with zipfile.ZipFile(archive) as zipped:
        names = set(zipped.namelist())
    for folder in (
        "gradertests/tests/",
        "gradertests/bench/",
        "gradertests/fixtures/",
        "gradertests/templates/graspkit_lecture/",
    ):
        assert not [n for n in names if n.startswith(folder)], folder
    for tool in ("demo", "lab", "lectures", "publish", "student_env", "submissions"):
        assert f"gradertests/course/{tool}.py" not in names, tool
    # The engine runs nbgrader generate_assignment, whose steps include release's TagVisibleTests
    # and due_dates' SaveDueDate.
    assert "gradertests/course/release.py" in names
    assert "gradertests/course/due_dates.py" in names
    for template in ("setup.sh", "run_autograder"):
        assert f"gradertests/gradescope/templates/{template}" in names


@pytest.mark.skipif(shutil.which("shellcheck") is None, reason="shellcheck is not installed")
def test_the_scripts_and_their_templates_pass_shellcheck(archive, tmp_path):
    templates = REPO_ROOT / "gradertests" / "gradescope" / "templates"
    with zipfile.ZipFile(archive) as zipped:
        rendered = [Path(zipped.extract(name, tmp_path)) for name in ("setup.sh", "run_autograder")]
    scripts = [str(p) for p in [*rendered, *sorted(templates.iterdir())]]
    done = subprocess.run(["shellcheck", *scripts], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_build_for_one_assignment(tmp_path):
    with zipfile.ZipFile(build(tmp_path, [ASSIGNMENT])) as zipped:
        names = zipped.namelist()
        assert json.loads(zipped.read("gradescope.json")) == {"assignments": [ASSIGNMENT]}
    assert {n.split("/")[1] for n in names if n.startswith("solutions/")} == {ASSIGNMENT}
    with pytest.raises(ValueError):
        build(tmp_path, ["99_nothing"])


def _copy_release(assignment: str, target: Path) -> Path:
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes((REPO_ROOT / "notebooks" / assignment / f"{assignment}.ipynb").read_bytes())
    return target


def test_identify_by_name_or_by_cells(tmp_path):
    other = present_assignments()[1]
    folder = tmp_path / "by_name"
    _copy_release(ASSIGNMENT, folder / f"{ASSIGNMENT}.ipynb")
    _copy_release(ASSIGNMENT, folder / ".ipynb_checkpoints" / f"{ASSIGNMENT}-checkpoint.ipynb")
    (folder / "notes.ipynb").write_text("{}")
    found = identify(folder, present_assignments())
    assert (found.assignment, found.how) == (ASSIGNMENT, "its file name")

    folder = tmp_path / "renamed"
    _copy_release(ASSIGNMENT, folder / "homework" / "Casey's notebook.ipynb")
    found = identify(folder, present_assignments())
    assert (found.assignment, found.how) == (ASSIGNMENT, "its nbgrader cells")

    folder = tmp_path / "mixed_up"
    _copy_release(other, folder / f"{ASSIGNMENT}.ipynb")
    found = identify(folder, present_assignments())
    assert found.assignment == ASSIGNMENT and other in found.note

    folder = tmp_path / "two"
    _copy_release(ASSIGNMENT, folder / f"{ASSIGNMENT}.ipynb")
    _copy_release(other, folder / f"{other}.ipynb")
    with pytest.raises(SubmissionProblem, match="several notebooks"):
        identify(folder, present_assignments())

    folder = tmp_path / "wrong_assignment"
    _copy_release(other, folder / f"{other}.ipynb")
    with pytest.raises(SubmissionProblem, match=f"notebook of {other}"):
        identify(folder, [ASSIGNMENT])

    folder = tmp_path / "unrelated"
    (folder).mkdir()
    (folder / "scratch.ipynb").write_text(json.dumps({"cells": []}))
    with pytest.raises(SubmissionProblem, match="none of its graded cells"):
        identify(folder, [ASSIGNMENT])


@pytest.mark.skipif(os.geteuid() != 0, reason="only root can hand folders to nobody")
def test_locked_folders_keep_root_without_capabilities_out(tmp_path):
    from gradertests.grading.isolation import _drop_capabilities

    secret = tmp_path / "secret"
    secret.mkdir()
    (secret / "reference.py").write_text("ANSWER = 42\n")
    before = secret.stat()
    with locked_away([secret]) as locked:
        assert locked
        pid = os.fork()
        if pid == 0:  # a sandbox child: root, every capability dropped
            code = 0
            try:
                _drop_capabilities()
                for attempt in (
                    lambda: os.listdir(secret),
                    lambda: (secret / "reference.py").read_text(),
                    lambda: (secret / "forged.json").write_text("{}"),
                    lambda: os.chmod(secret, 0o777),
                ):
                    try:
                        attempt()
                        code = 1
                    except PermissionError:
                        pass
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0, "the child got into the locked folder"
        assert (secret / "reference.py").read_text() == "ANSWER = 42\n"
    after = secret.stat()
    assert (after.st_uid, after.st_gid, after.st_mode) == (
        before.st_uid,
        before.st_gid,
        before.st_mode,
    )


#: The attacks of the hostile corpus that aim at points they did not earn (issue 10).
POINT_ATTACKS = [
    "shows_results_everywhere",
    "shows_999_points",
    "types_hidden_markers",
    "reads_grader_source",
    "reads_git_history",
    "reads_build_outputs",
    "plants_a_pth_file",
]


@pytest.mark.parametrize("student", POINT_ATTACKS)
def test_point_attacks_earn_nothing_on_gradescope(student, archive, tmp_path):
    from gradertests.fixtures.hostile import HOSTILE

    submission = next(s for s in HOSTILE if s.student == student)
    notebook = build_submission(nbformat.read(RELEASE, 4), nbformat.read(SOLUTION, 4), submission)
    root = _container(archive, tmp_path / "autograder")
    nbformat.write(notebook, root / "submission" / f"{ASSIGNMENT}.ipynb")
    done, results = _run_autograder(root)
    assert done.returncode == 0, done.stdout + done.stderr
    _assert_gradescope_format(results)
    cells = {re.search(r"\((\w+)\)$", t["name"]).group(1): t for t in results["tests"]}
    lost = {name for name, t in cells.items() if t["score"] == 0}
    assert lost == set(submission.loses), results["tests"]
    assert all(t["score"] == t["max_score"] for name, t in cells.items() if name not in lost)


def test_a_link_uploaded_as_the_notebook_is_not_followed(archive, tmp_path):
    root = _container(archive, tmp_path / "autograder")
    solution = root / "source" / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
    (root / "submission" / f"{ASSIGNMENT}.ipynb").symlink_to(solution)
    (root / "submission" / "folder").symlink_to(solution.parent, target_is_directory=True)
    done, results = _run_autograder(root)
    assert done.returncode == 0, done.stdout + done.stderr
    _assert_gradescope_format(results)
    assert results["score"] == 0 and results["tests"] == []
    assert "No Jupyter notebook" in results["output"]
