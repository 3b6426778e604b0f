"""The student's seat from the command line: what the make targets do to students' work.

The make targets run in a scratch copy of the repository (its tracked and new files,
with this checkout's ``.venv`` linked in and never reinstalled: ``make -o``), so the
tests can edit its ``notebooks/``, put a fetched copy in its ``work/`` and start its
``make lab`` without touching this checkout.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
import urllib.error
import urllib.request
from datetime import datetime
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from gradertests.course.layout import REPO_ROOT, notebook_path, present_assignments
from gradertests.course.publish import PublishRefused, answers_given_away, check_publishable
from gradertests.course.release import is_generated
from gradertests.tests.servers import free_port, serving

ONE = "01_convex_optimization"
MARK = "# my own work, typed in by a student"


@pytest.fixture(scope="module")
def clone(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("clone")
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=REPO_ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        source = REPO_ROOT / name
        if source.is_file():
            (root / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, root / name)
    (root / ".venv").symlink_to(REPO_ROOT / ".venv", target_is_directory=True)
    return root


def make(
    clone: Path, *args: str, timeout: float = 900, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    """``make ARGS`` in the clone, never (re)installing the linked venv; ``env`` is added."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MAKEFLAGS")} | (
        env or {}
    )
    return subprocess.run(
        ["make", "--no-print-directory", "-o", ".venv/.installed", *args],
        cwd=clone,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _edit(path: Path, mark: str) -> None:
    """Type ``mark`` into the first answer cell of a notebook, as a student would."""
    notebook = nbformat.read(path, as_version=4)
    answer = next(c for c in notebook.cells if c.metadata.get("nbgrader", {}).get("solution"))
    answer.source = answer.source.replace("raise NotImplementedError()", mark)
    nbformat.write(notebook, path)


def _kept_with(clone: Path, mark: str) -> list[Path]:
    return [p for p in (clone / "kept" / ONE).glob("*.ipynb") if mark in p.read_text()]


def test_release_and_demo_keep_edits_and_no_target_touches_a_fetched_copy(clone):
    release = notebook_path(clone / "notebooks", ONE)
    fetched = notebook_path(clone / "work", ONE)  # where the Assignment List fetches to
    fetched.parent.mkdir(parents=True)
    shutil.copy2(release, fetched)
    _edit(fetched, MARK + " (fetched)")
    before = (fetched.read_bytes(), fetched.stat().st_mtime_ns)
    notes = release.parent / "my-notes.txt"
    notes.write_text("not made by the release")

    _edit(release, MARK + " (release)")
    result = make(clone, "release", f"ID={ONE}")
    assert result.returncode == 0, result.stderr
    assert "KEPT:" in result.stdout and "kept" in result.stdout
    assert len(_kept_with(clone, MARK + " (release)")) == 1, "the edit is gone"
    assert is_generated(release) and MARK not in release.read_text()
    assert notes.read_text() == "not made by the release"

    _edit(release, MARK + " (demo)")
    result = make(clone, "demo", f"ID={ONE}")
    assert result.returncode == 0, result.stderr
    assert len(_kept_with(clone, MARK + " (demo)")) == 1, "make demo lost the edit"
    assert (clone / "build" / "demo" / "grades.csv").exists()

    targets = [
        ["publish", f"ID={ONE}"],
        ["collect", f"ID={ONE}"],
        ["grade"],
        ["release-feedback", f"ID={ONE}"],
        ["gradescope", f"GRADESCOPE_ARGS=--assignment {ONE}"],
        ["clean"],
    ]
    for target in targets:
        result = make(clone, *target)
        assert result.returncode == 0, f"make {' '.join(target)}: {result.stderr[-2000:]}"
    assert (clone / "exchange" / "graspkit" / "outbound" / ONE / f"{ONE}.ipynb").exists()
    assert (fetched.read_bytes(), fetched.stat().st_mtime_ns) == before


def test_a_changed_page_reaches_the_release_without_a_kept_copy(clone, tmp_path):
    """A copied page that staff changed (docs/conventions.md) replaces the committed copy."""
    repo = tmp_path / "repo"
    shutil.copytree(clone, repo, symlinks=True, ignore=shutil.ignore_patterns("kept", "build"))
    link = repo / "solutions" / ONE / "conventions.md"  # the clone holds a copy, not the link
    link.unlink()
    link.symlink_to("../../docs/conventions.md")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t.invalid"]
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    subprocess.run(["git", "add", "-A", "."], cwd=repo, check=True)
    subprocess.run([*git, "commit", "-qm", "x"], cwd=repo, check=True)
    docs = repo / "docs" / "conventions.md"
    docs.write_text(docs.read_text() + "\nA line staff added.\n")
    result = make(repo, "release", f"ID={ONE}")
    assert result.returncode == 0, result.stderr
    assert "KEPT:" not in result.stdout
    assert (repo / "notebooks" / ONE / "conventions.md").read_text() == docs.read_text()
    page = repo / "notebooks" / ONE / "conventions.md"
    page.write_text("a student's own edit of the page")
    result = make(repo, "release", f"ID={ONE}")
    assert "KEPT:" in result.stdout
    kept = list((repo / "kept" / ONE).glob("conventions-*.md"))
    assert [p.read_text() for p in kept] == ["a student's own edit of the page"]


def test_publish_on_an_unsafe_exchange_says_so_and_names_the_fix(clone, tmp_path):
    root = tmp_path / "exchange"
    root.mkdir()
    root.chmod(0o777)  # nbgrader's own mode for the root: no sticky bit
    result = make(clone, "publish", f"ID={ONE}", env={"GRASPKIT_EXCHANGE": str(root)})
    assert result.returncode != 0
    assert f"not published: the exchange is unsafe, nothing was released: {root}" in result.stderr
    assert f"fix: chmod 1777 {root}" in result.stderr and "Traceback" not in result.stderr
    assert not (root / "graspkit").exists()
    root.chmod(0o1777)
    result = make(clone, "publish", f"ID={ONE}", env={"GRASPKIT_EXCHANGE": str(root)})
    assert result.returncode == 0, result.stderr
    assert (root / "graspkit" / "outbound" / ONE / f"{ONE}.ipynb").exists()


def test_publish_refuses_an_edited_release_and_answers_of_open_assignments(clone):
    result = make(clone, "publish", "ID=05_contact_forces")
    assert result.returncode != 0
    assert "not published" in result.stderr and "open until" in result.stderr
    assert not (clone / "exchange" / "graspkit" / "outbound" / "05_contact_forces").exists()
    result = make(clone, "publish")
    assert result.returncode != 0 and "ID=" in result.stdout


@pytest.mark.skipif(
    "05_contact_forces" not in present_assignments(), reason="assignment 05 is not present"
)
def test_the_release_of_05_waits_for_03_and_04_to_be_due():
    given = answers_given_away("05_contact_forces")
    assert "soft_finger_edges" in given["04_friction_cones"]
    assert "soft_finger_grasp_map" in given["03_grasp_map"]
    with pytest.raises(PublishRefused, match="04_friction_cones"):
        check_publishable("05_contact_forces", datetime(2027, 3, 10))
    with pytest.raises(PublishRefused, match="soft_finger_edges"):
        check_publishable("05_contact_forces", datetime(2027, 3, 10))
    check_publishable("05_contact_forces", datetime(2027, 3, 20))
    check_publishable(ONE, datetime(2026, 1, 1))  # 01 hands out nothing


def test_an_edited_release_is_not_published(tmp_path):
    course = tmp_path / "course"
    for folder in ("notebooks", "solutions"):
        shutil.copytree(REPO_ROOT / folder / ONE, course / folder / ONE)
    shutil.copy(REPO_ROOT / "nbgrader_config.py", course)
    check_publishable(ONE, datetime(2026, 1, 1), course)
    _edit(notebook_path(course / "notebooks", ONE), MARK)
    with pytest.raises(PublishRefused, match="differs from what `make release` wrote"):
        check_publishable(ONE, datetime(2026, 1, 1), course)


@contextlib.contextmanager
def running_lab(clone: Path, lab_dir: str, timeout: float = 180):
    """``make lab LAB_DIR=... LAB_ARGS=...`` in its own process group; yields (url, token)."""
    port, token = free_port(), "t" + os.urandom(8).hex()
    args = f"--no-browser --ServerApp.ip=127.0.0.1 --port={port} --IdentityProvider.token={token}"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MAKEFLAGS")}
    env["JUPYTER_RUNTIME_DIR"] = str(clone / "build" / "runtime")
    log = clone / f"lab-{lab_dir.replace('/', '-')}.log"
    command = ["make", "-o", ".venv/.installed", "lab", f"LAB_DIR={lab_dir}", f"LAB_ARGS={args}"]
    with serving(command, port, token, log, cwd=clone, env=env, timeout=timeout) as base:
        yield base, token, log


def _status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=30) as answer:
            return answer.status
    except urllib.error.HTTPError as error:
        return error.code


def _page_config(base: str, token: str) -> dict:
    with urllib.request.urlopen(f"{base}/lab?token={token}", timeout=30) as answer:
        page = answer.read().decode()
    found = re.search(r'<script id="jupyter-config-data"[^>]*>(.*?)</script>', page, re.S)
    return json.loads(found.group(1))


def test_make_lab_for_students_and_for_staff(clone):
    with running_lab(clone, "work") as (base, token, log):
        if os.geteuid() == 0:
            assert "--allow-root" in log.read_text()
        disabled = set(_page_config(base, token)["disabledExtensions"])
        assert {"@jupyter/nbgrader:formgrader", "@jupyter/nbgrader:create-assignment"} <= disabled
        assert "@jupyter/nbgrader:assignment-list" not in disabled
        assert _status(f"{base}/formgrader?token={token}") == 404
        listing = f"{base}/assignments?course_id=graspkit&token={token}"
        with urllib.request.urlopen(listing, timeout=60) as answer:
            assert json.loads(answer.read())["success"] is True
    with running_lab(clone, "solutions") as (base, token, _):
        disabled = set(_page_config(base, token)["disabledExtensions"])
        assert not any(name.startswith("@jupyter/nbgrader") for name in disabled)
        assert _status(f"{base}/formgrader?token={token}") == 200


@pytest.mark.parametrize("assignment", present_assignments())
def test_run_all_in_a_fresh_release_reaches_the_last_cell(assignment):
    path = notebook_path(REPO_ROOT / "notebooks", assignment)
    notebook = nbformat.read(path, as_version=4)
    env_backend = os.environ.pop("MPLBACKEND", None)
    try:
        resources = {"metadata": {"path": str(path.parent)}}
        # raises CellExecutionError where a cell without the tag raises
        NotebookClient(notebook, timeout=300, kernel_name="python3", resources=resources).execute()
    finally:
        if env_backend is not None:
            os.environ["MPLBACKEND"] = env_backend
    errors = {}
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            if output.output_type == "error":
                errors[cell.metadata.get("nbgrader", {}).get("grade_id")] = output.ename
    visible = [
        c.metadata["nbgrader"]["grade_id"]
        for c in notebook.cells
        if "raises-exception" in c.metadata.get("tags", [])
    ]
    assert visible, "the release tags no visible test"
    assert set(errors) <= set(visible), f"cells other than visible tests fail: {errors}"
    assert set(errors.values()) == {"NotImplementedError"}, errors
    printed = [o.text for c in notebook.cells for o in c.get("outputs", []) if "text" in o]
    assert any("Write " in text for text in printed), "no cell says which function to write"
    last = [c for c in notebook.cells if c.cell_type == "code"][-1]
    assert last.execution_count is not None


def test_validate_still_reports_the_failed_visible_tests_of_a_fresh_release(tmp_path):
    release = shutil.copy(notebook_path(REPO_ROOT / "notebooks", ONE), tmp_path)
    result = subprocess.run(
        [str(Path(sys.executable).parent / "nbgrader"), "validate", str(release)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert "VALIDATION FAILED" in result.stdout, result.stdout + result.stderr
    assert "x_lp = solve_lp(" in result.stdout and "NotImplementedError" in result.stdout
