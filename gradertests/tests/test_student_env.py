"""What a student installs holds no answer, and works: ``make wheel``, ``make student-env``.

One student environment is built per test session, exactly as staff build it on a
server (``make student-env`` with the system's Python, in a folder every user may
traverse), and then:

- every file installed in it is searched for the answer key: a file of ``solutions/``
  or ``gradertests/`` (by content), nbgrader's solution and hidden-test markers outside
  nbgrader's own package, a distinctive line of a solution region or a hidden test of
  ``solutions/*/*.ipynb``, a ``gradertests`` module; and ``import gradertests`` fails
  for a student;
- a real unix student, with nothing but that environment and its baked config, fetches
  an assignment that staff released, writes a working answer, validates it and submits;
- the environment's JupyterLab lists nbgrader's staff tools as disabled.

Each search is also run on a planted tree, to prove that it finds what it looks for.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course, notebook_path
from gradertests.course.student_env import wheel_name
from gradertests.tests.unix_users import home_of, run_as, system_python, unavailable, unix_user
from graspkit.student_mode import STAFF_LAB_PLUGINS, STAFF_SERVER_EXTENSIONS, write_tool_settings

ONE = "01_convex_optimization"
MARKERS = (b"### BEGIN SOLUTION", b"### END SOLUTION", b"### BEGIN HIDDEN TESTS")
#: A line shorter than this is too common to tell an answer (``return x``).
DISTINCTIVE = 24
#: Files bigger than this are compiled code, fonts or bundles, searched for markers only.
LINE_SEARCH_LIMIT = 4 << 20
ANSI = re.compile(r"\x1b\[[0-9;]*m")

# ---------------------------------------------------------------------------------------
# The answer key, and the search for it


def _regions(source: str, begin: str, end: str) -> Iterator[str]:
    inside = False
    for line in source.splitlines():
        if line.strip() == begin:
            inside = True
        elif line.strip() == end:
            inside = False
        elif inside:
            yield line


def _secret_lines(cell) -> Iterator[str]:
    """The lines of a cell that the release does not hand out."""
    yield from _regions(cell.source, "### BEGIN HIDDEN TESTS", "### END HIDDEN TESTS")
    if cell.metadata.get("nbgrader", {}).get("solution"):
        if "### BEGIN SOLUTION" in cell.source:
            yield from _regions(cell.source, "### BEGIN SOLUTION", "### END SOLUTION")
        else:
            yield from cell.source.splitlines()


def _normal(line: str) -> str:
    """A line with its indentation and a notebook's JSON quoting taken off."""
    line = line.strip().removesuffix(",").removesuffix('"').removesuffix("\\n")
    return line.removeprefix('"').strip()


def answer_lines(solutions: Path = REPO_ROOT / "solutions") -> set[str]:
    """The distinctive lines of every solution region and hidden test of ``solutions/``.

    A line that the release notebook of the assignment holds too is no secret (a
    signature, a comment repeated in the instructions) and is left out.
    """
    lines = set()
    for path in sorted(Path(solutions).glob("*/*.ipynb")):
        release = notebook_path(REPO_ROOT / "notebooks", path.parent.name)
        public = (
            {_normal(x) for x in release.read_text().splitlines()} if release.exists() else set()
        )
        for cell in nbformat.read(path, as_version=4).cells:
            for line in map(_normal, _secret_lines(cell)):
                if len(line) >= DISTINCTIVE and line not in public:
                    lines.add(line)
    return lines


def key_files() -> dict[str, str]:
    """{sha256: path} of every file of ``solutions/`` and ``gradertests/`` (not tiny ones)."""
    found = {}
    for tree in ("solutions", "gradertests"):
        for path in (REPO_ROOT / tree).rglob("*"):
            if path.is_file() and not path.is_symlink() and "__pycache__" not in path.parts:
                data = path.read_bytes()
                if len(data) >= 200:
                    found[hashlib.sha256(data).hexdigest()] = str(path.relative_to(REPO_ROOT))
    return found


def _installed_by(tree: Path, distribution: str) -> set[Path]:
    """The files a distribution's ``RECORD`` lists, in the environment ``tree``."""
    found = set()
    for record in tree.glob(f"lib/python3*/site-packages/{distribution}-*.dist-info/RECORD"):
        site = record.parent.parent
        for row in record.read_text().splitlines():
            found.add((site / row.split(",")[0]).resolve())
    return found


def leaks(tree: Path, lines: set[str], keys: dict[str, str], markers_allowed: set[Path]) -> list:
    """Every place in ``tree`` that holds a piece of the answer key, as readable strings.

    Symbolic links are not followed (a venv's ``lib64`` is one). ``markers_allowed`` are
    the files that may name nbgrader's markers (nbgrader's own code and documentation).
    """
    found = []
    for folder, dirs, files in os.walk(tree):
        where = Path(folder)
        found += [f"a folder {where / d}" for d in dirs if d == "gradertests"]
        for name in files:
            path = where / name
            if path.is_symlink() or not path.is_file():
                continue
            data = path.read_bytes()
            if hashlib.sha256(data).hexdigest() in keys:
                found.append(f"{path} is {keys[hashlib.sha256(data).hexdigest()]}")
            if path.resolve() not in markers_allowed and any(m in data for m in MARKERS):
                found.append(f"{path} holds nbgrader's solution markers")
            if len(data) <= LINE_SEARCH_LIMIT:
                text = data.decode("utf-8", errors="ignore")
                hits = {_normal(x) for x in text.splitlines()} & lines
                found += [f"{path} holds the answer line {hit!r}" for hit in sorted(hits)[:3]]
    return found


# ---------------------------------------------------------------------------------------
# The environment, built once


def _make(*args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MAKEFLAGS")}
    command = ["make", "--no-print-directory", "-o", ".venv/.installed", *args]
    return subprocess.run(
        command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture(scope="session")
def server() -> Iterator[Path]:
    """A folder every user may traverse: ``env/`` (``make student-env``), ``exchange/``."""
    reason = unavailable()
    if reason:
        pytest.skip(reason)
    root = Path(tempfile.mkdtemp(prefix="graspkit-server-"))
    try:
        root.chmod(0o755)
        exchange = root / "exchange"
        exchange.mkdir(mode=0o1777)
        exchange.chmod(0o1777)  # mkdir's mode goes through the umask
        built = _make(
            "student-env",
            f"STUDENT_ENV={root / 'env'}",
            f"STUDENT_PYTHON={system_python()}",
            f"COURSE_EXCHANGE={exchange}",
            f"DIST={root / 'dist'}",
        )
        assert built.returncode == 0, f"make student-env failed:\n{built.stderr[-4000:]}"
        yield root
    finally:
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def student() -> Iterator[str]:
    with unix_user("gk") as name:
        yield name


# ---------------------------------------------------------------------------------------
# What was installed


def test_the_wheel_holds_the_library_only(server):
    import zipfile

    with zipfile.ZipFile(server / "dist" / wheel_name()) as wheel:
        names = wheel.namelist()
        entry_points = wheel.read(next(n for n in names if n.endswith("entry_points.txt")))
    tops = {name.split("/")[0] for name in names}
    assert tops == {"graspkit", wheel_name().split("-py3")[0] + ".dist-info"}, tops
    library = {
        p.relative_to(REPO_ROOT / "lib").as_posix()
        for p in (REPO_ROOT / "lib" / "graspkit").rglob("*.py")
    }
    assert {n for n in names if n.startswith("graspkit/")} == library
    assert b"graspkit-lab = graspkit.student_mode:main" in entry_points


def test_the_search_finds_every_kind_of_leak(tmp_path):
    lines = answer_lines()
    keys = key_files()
    assert len(lines) > 100, "too few answer lines to search for"
    one = sorted(lines)[len(lines) // 2]
    planted = tmp_path / "env"
    (planted / "lib" / "gradertests").mkdir(parents=True)
    (planted / "answer.py").write_text(f"def f():\n        {one}\n")
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(f"    {one}\n")])
    nbformat.write(notebook, planted / "copy.ipynb")
    (planted / "notes.txt").write_text("### BEGIN HIDDEN TESTS\n")
    shutil.copy(REPO_ROOT / "gradertests" / "harness.py", planted / "renamed.py")
    found = "\n".join(leaks(planted, lines, keys, set()))
    for expected in (
        "a folder",
        "answer.py holds the answer line",
        "copy.ipynb holds the answer",
        "notes.txt holds nbgrader's solution markers",
        "renamed.py is gradertests/harness.py",
    ):
        assert expected in found, found
    clean = tmp_path / "clean"
    clean.mkdir()
    (clean / "fine.py").write_text(
        "import numpy as np\nx = np.zeros(3)  # an ordinary line of code\n"
    )
    nbformat.write(nbformat.read(notebook_path(REPO_ROOT / "notebooks", ONE), 4), clean / "r.ipynb")
    assert leaks(clean, lines, keys, set()) == []


def test_nothing_installed_holds_an_answer(server):
    env = server / "env"
    allowed = _installed_by(env, "nbgrader")
    assert allowed, "nbgrader's RECORD was not found"
    found = leaks(env, answer_lines(), key_files(), allowed)
    assert found == [], "\n".join(found[:20])


def test_a_student_imports_graspkit_and_not_gradertests(server, student):
    python = server / "env" / "bin" / "python"
    done = run_as(student, [python, "-c", "import graspkit.checks, graspkit.student_mode"])
    assert done.returncode == 0, done.stderr
    for module in ("gradertests", "gradertests.reference"):
        done = run_as(student, [python, "-c", f"import {module}"])
        assert done.returncode != 0 and "No module named 'gradertests'" in done.stderr, done


# ---------------------------------------------------------------------------------------
# A student's round trip, and the staff tools


def _answers(assignment: str) -> dict[str, str]:
    """{grade id: source} of the solution cells, without the solution markers."""
    solution = nbformat.read(notebook_path(REPO_ROOT / "solutions", assignment), 4)
    answers = {}
    for cell in solution.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution") and cell.cell_type == "code":
            kept = [
                x
                for x in cell.source.splitlines()
                if x.strip() not in ("### BEGIN SOLUTION", "### END SOLUTION")
            ]
            answers[meta["grade_id"]] = "\n".join(kept)
    return answers


WRITE_ANSWERS = """
import json, sys
import nbformat
answers = json.load(open(sys.argv[1]))
notebook = nbformat.read(sys.argv[2], as_version=4)
for cell in notebook.cells:
    grade_id = cell.metadata.get("nbgrader", {}).get("grade_id")
    if grade_id in answers:
        cell.source = answers[grade_id]
nbformat.write(notebook, sys.argv[2])
"""


@pytest.fixture(scope="module")
def published(server, tmp_path_factory) -> Iterator[Course]:
    """A staff course (closed to students) that published 01 into the server's exchange."""
    from gradertests.course.publish import publish

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("GRASPKIT_EXCHANGE", str(server / "exchange"))
        course = Course.create(tmp_path_factory.mktemp("staff-course"))
        release = notebook_path(REPO_ROOT / "notebooks", ONE).parent
        shutil.copytree(release, course.root / "notebooks" / ONE)
        publish(ONE, course=course.root)
        yield course


def test_a_student_fetches_works_validates_and_submits(server, student, published, tmp_path):
    env_bin = server / "env" / "bin"
    fetched = run_as(student, [env_bin / "nbgrader", "fetch_assignment", ONE])
    assert fetched.returncode == 0, fetched.stderr
    home = home_of(student)
    mine = home / ONE / f"{ONE}.ipynb"
    assert mine.owner() == student

    blank = home / ONE / "blank.ipynb"
    run_as(student, ["cp", mine, blank], check=True)
    failed = run_as(student, [env_bin / "nbgrader", "validate", blank], timeout=600)
    assert "VALIDATION FAILED" in failed.stdout, failed.stdout[-2000:] + failed.stderr[-2000:]
    run_as(student, ["rm", blank], check=True)

    answers = server / f"answers-{student}.json"
    answers.write_text(json.dumps(_answers(ONE)))
    answers.chmod(0o644)
    script = server / "write_answers.py"
    script.write_text(WRITE_ANSWERS)
    script.chmod(0o644)
    wrote = run_as(student, [env_bin / "python", script, answers, mine])
    assert wrote.returncode == 0, wrote.stderr
    validated = run_as(student, [env_bin / "nbgrader", "validate", mine], timeout=600)
    assert "Success! Your notebook passes all the tests." in validated.stdout, (
        validated.stdout[-3000:] + validated.stderr[-2000:]
    )

    submitted = run_as(student, [env_bin / "nbgrader", "submit", ONE])
    assert submitted.returncode == 0, submitted.stderr
    inbound = server / "exchange" / "graspkit" / "inbound"
    entries = [e for e in inbound.iterdir() if e.name.startswith(f"{student}+{ONE}+")]
    assert len(entries) == 1, sorted(p.name for p in inbound.iterdir())
    handed_in = entries[0] / f"{ONE}.ipynb"
    assert handed_in.owner() == student
    assert handed_in.read_text() == mine.read_text()


def _listed(jupyter: Path, user: str, env: dict | None = None) -> dict[str, str]:
    """{extension or plugin: 'enabled' | 'disabled'} of a Jupyter's own listings."""
    state = {}
    server = run_as(user, [jupyter, "server", "extension", "list"], env=env)
    for line in ANSI.sub("", server.stdout + server.stderr).splitlines():
        words = line.split()
        if len(words) == 2 and words[0] in STAFF_SERVER_EXTENSIONS:
            state[words[0]] = words[1]
    lab = run_as(user, [jupyter, "labextension", "list"], env=env)
    text = ANSI.sub("", lab.stdout + lab.stderr)
    disabled = text.split("Disabled extensions:")[1] if "Disabled extensions:" in text else ""
    for plugin in STAFF_LAB_PLUGINS:
        state[plugin] = "disabled" if plugin in disabled.split() else "enabled"
        if re.search(rf"plugins: [^)]*{re.escape(plugin)}[^)]* locked", text):
            state[plugin] += ", locked"
    return state


def test_the_environment_has_the_staff_tools_off(server, student):
    jupyter = server / "env" / "bin" / "jupyter"
    state = _listed(jupyter, student)
    assert state == {
        **dict.fromkeys(STAFF_SERVER_EXTENSIONS, "disabled"),
        **dict.fromkeys(STAFF_LAB_PLUGINS, "disabled, locked"),
    }
    # the same listing, with staff-mode settings first on the config path, sees them on
    staff = server / f"staff-mode-{student}"
    write_tool_settings(staff, staff_tools=True)
    subprocess.run(["chmod", "-R", "a+rX", staff], check=True)
    state = _listed(jupyter, student, env={"JUPYTER_CONFIG_PATH": str(staff)})
    assert set(state.values()) <= {"enabled", "enabled, locked"}, state
    assert set(state) == {*STAFF_SERVER_EXTENSIONS, *STAFF_LAB_PLUGINS}
