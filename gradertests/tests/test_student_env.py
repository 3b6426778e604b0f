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
- the environment's JupyterLab lists nbgrader's staff tools as disabled (and the kit's
  own venv, without the student mode, as enabled: the listings are read right);
- the student's JupyterLab, started as plain ``<env>/bin/jupyter lab`` (the server) and
  as ``graspkit-lab`` (the wheel on a laptop), lists the released assignment and serves
  no Formgrader.

The search for the answer key (``answer_key.py``) is proven on planted trees in
``test_answer_key.py``.
"""

from __future__ import annotations

import contextlib
import json
import re
import secrets
import shutil
import sys
import tempfile
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course, notebook_path
from gradertests.course.student_env import wheel_name
from gradertests.tests.answer_key import answer_lines, key_files, leaks, published_files
from gradertests.tests.servers import free_port, serving
from gradertests.tests.student_scripts import WRITE_ANSWERS
from gradertests.tests.student_server import make_in_checkout
from gradertests.tests.unix_users import home_of, open_folder, run_as, system_python, unix_user
from graspkit.student_mode import STAFF_LAB_PLUGINS, STAFF_SERVER_EXTENSIONS

#: One environment per test session, on the worker of the other real-user tests.
pytestmark = pytest.mark.xdist_group("isolation")

ONE = "01_convex_optimization"
ANSI = re.compile(r"\x1b\[[0-9;]*m")

# ---------------------------------------------------------------------------------------
# The environment: ``student_server`` of conftest.py, built once per session


@pytest.fixture(scope="module")
def student() -> Iterator[str]:
    with unix_user("gk") as name:
        yield name


# ---------------------------------------------------------------------------------------
# What was installed


def test_the_wheel_holds_the_library_only(student_server):
    import zipfile

    with zipfile.ZipFile(student_server / "dist" / wheel_name()) as wheel:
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


def _distributions(venv: Path) -> set[str]:
    """The distributions installed in a venv, by their normalized names."""
    infos = venv.glob("lib/python3*/site-packages/*.dist-info")
    return {info.name.split("-")[0].lower().replace("_", "-") for info in infos}


#: The development extras of pyproject.toml, and what unneeded.txt removes.
NOT_FOR_STUDENTS = {"pytest", "pytest-xdist", "hypothesis", "ruff", "playwright"}
NOT_FOR_STUDENTS |= {"django-static-mathjax", "rfc3987-syntax"}


def test_the_environment_has_the_runtime_dependencies_only(student_server):
    installed = _distributions(student_server / "env")
    assert {"graspkit", "jupyterlab", "nbgrader", "cvxpy", "trimesh"} <= installed
    assert "pip" not in installed
    assert installed & NOT_FOR_STUDENTS == set()
    # the same look at the kit's own venv (its dev extras) finds them
    assert {"pytest", "ruff", "playwright"} <= _distributions(Path(sys.prefix))


def _build_outputs() -> dict[str, int]:
    """What an in-tree build writes (``lib/*.egg-info``, ``build/lib``...), with mtimes."""
    found = {}
    for pattern in ("lib/**/*", "build/lib*/**/*", "build/bdist*/**/*", "dist/*"):
        for path in REPO_ROOT.glob(pattern):
            if "__pycache__" not in path.parts:
                found[str(path.relative_to(REPO_ROOT))] = path.stat().st_mtime_ns
    return found


def test_make_wheel_writes_nothing_into_the_checkout(tmp_path):
    before = _build_outputs()
    built = make_in_checkout("wheel", f"DIST={tmp_path / 'dist'}")
    assert built.returncode == 0, built.stderr[-3000:]
    assert (tmp_path / "dist" / wheel_name()).is_file()
    assert _build_outputs() == before


def test_nothing_installed_holds_an_answer(student_server):
    env = student_server / "env"
    assert "nbgrader" in {d for d, _ in published_files(env).values()}
    found = leaks(env, answer_lines(), key_files())
    assert found == [], "\n".join(found[:20])


def test_a_student_imports_graspkit_and_not_gradertests(student_server, student):
    python = student_server / "env" / "bin" / "python"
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
        if meta.get("solution"):  # code, and the written answers graded by hand
            kept = [
                x
                for x in cell.source.splitlines()
                if x.strip() not in ("### BEGIN SOLUTION", "### END SOLUTION")
            ]
            answers[meta["grade_id"]] = "\n".join(kept)
    return answers


@pytest.fixture(scope="module")
def published(student_server, tmp_path_factory) -> Iterator[Course]:
    """A staff course (closed to students) that published 01 into the server's exchange."""
    from gradertests.course.publish import publish

    course = Course.create(tmp_path_factory.mktemp("staff-course"))
    with (course.root / "nbgrader_config.py").open("a") as config:  # as on a shared server
        config.write(f"\nc.Exchange.root = {str(student_server / 'exchange')!r}\n")
    release = notebook_path(REPO_ROOT / "notebooks", ONE).parent
    shutil.copytree(release, course.root / "notebooks" / ONE)
    publish(ONE, course=course.root)
    yield course
    shutil.rmtree(student_server / "exchange" / "graspkit")  # the exchange as it was: empty


def test_a_student_fetches_works_validates_and_submits(
    student_server, student, published, tmp_path
):
    env_bin = student_server / "env" / "bin"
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

    answers = student_server / f"answers-{student}.json"
    answers.write_text(json.dumps(_answers(ONE)))
    answers.chmod(0o644)
    script = student_server / "write_answers.py"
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
    inbound = student_server / "exchange" / "graspkit" / "inbound"
    entries = [e for e in inbound.iterdir() if e.name.startswith(f"{student}+{ONE}+")]
    assert len(entries) == 1, sorted(p.name for p in inbound.iterdir())
    handed_in = entries[0] / f"{ONE}.ipynb"
    assert handed_in.owner() == student
    assert handed_in.read_text() == mine.read_text()


def _listed(jupyter: Path, user: str, env: dict | None = None) -> dict[str, str]:
    """{extension or plugin: 'enabled' | 'disabled'} of a Jupyter's own listings.

    ``jupyter server extension list`` lists each config folder's settings, in the order
    of Jupyter's config path: the first one listed is the one the server applies.
    """
    state = {}
    server = run_as(user, [jupyter, "server", "extension", "list"], env=env)
    for line in ANSI.sub("", server.stdout + server.stderr).splitlines():
        words = line.split()
        if (
            len(words) == 2
            and words[0] in STAFF_SERVER_EXTENSIONS
            and words[1] in ("enabled", "disabled")
        ):
            state.setdefault(words[0], words[1])  # the first config dir listed wins
    lab = run_as(user, [jupyter, "labextension", "list"], env=env)
    text = ANSI.sub("", lab.stdout + lab.stderr)
    disabled = text.split("Disabled extensions:")[1] if "Disabled extensions:" in text else ""
    for plugin in STAFF_LAB_PLUGINS:
        state[plugin] = "disabled" if plugin in disabled.split() else "enabled"
        if re.search(rf"plugins: [^)]*{re.escape(plugin)}[^)]* locked", text):
            state[plugin] += ", locked"
    return state


def test_the_environment_has_the_staff_tools_off(student_server, student, tmp_path):
    jupyter = student_server / "env" / "bin" / "jupyter"
    state = _listed(jupyter, student)
    assert state == {
        **dict.fromkeys(STAFF_SERVER_EXTENSIONS, "disabled"),
        **dict.fromkeys(STAFF_LAB_PLUGINS, "disabled, locked"),
    }
    # The same listings of an environment without the student mode (the kit's own venv,
    # as root with an empty home) see them on: the listings are read right.
    empty = tmp_path / "home"
    empty.mkdir()
    state = _listed(Path(sys.executable).parent / "jupyter", "root", env={"HOME": str(empty)})
    assert state == dict.fromkeys([*STAFF_SERVER_EXTENSIONS, *STAFF_LAB_PLUGINS], "enabled")


@contextlib.contextmanager
def _lab_as(user: str, argv: list, home: Path) -> Iterator[tuple[str, str]]:
    """Start ``argv`` (a JupyterLab) as ``user``, in its home; yield (base url, token)."""
    port, token = free_port(), "t" + secrets.token_hex(8)
    argv = [*map(str, argv), "--no-browser", "--ServerApp.ip=127.0.0.1", f"--port={port}"]
    argv.append(f"--IdentityProvider.token={token}")
    clean = [f"HOME={home}", "LANG=C.UTF-8", f"PATH={Path(argv[0]).parent}:/usr/bin:/bin"]
    command = ["runuser", "-u", user, "--", "env", "-i", *clean, *argv]
    with tempfile.TemporaryDirectory() as scratch:
        with serving(command, port, token, Path(scratch) / "lab.log", cwd=home) as base:
            yield base, token


def _get(url: str) -> tuple[int, str]:
    try:
        with urllib.request.urlopen(url, timeout=60) as answer:
            return answer.status, answer.read().decode()
    except urllib.error.HTTPError as error:
        return error.code, ""


@pytest.mark.parametrize("launch", ["jupyter lab", "graspkit-lab"])
def test_the_student_s_jupyterlab_lists_the_course_and_serves_no_staff_tool(
    student_server, student, published, launch
):
    """On the server, plain ``<env>/bin/jupyter lab``; on a laptop, ``graspkit-lab``."""
    env_bin = student_server / "env" / "bin"
    if launch == "jupyter lab":
        argv = [env_bin / "jupyter", "lab"]
    else:  # the wheel's console script, told the exchange on its command line
        argv = [env_bin / "graspkit-lab", f"--exchange={student_server / 'exchange'}", "--"]
    with _lab_as(student, argv, home_of(student)) as (base, token):
        found = re.search(
            r'<script id="jupyter-config-data"[^>]*>(.*?)</script>',
            _get(f"{base}/lab?token={token}")[1],
            re.S,
        )
        page = json.loads(found.group(1))
        disabled = set(page["disabledExtensions"])
        assert set(STAFF_LAB_PLUGINS) <= disabled
        assert set(STAFF_LAB_PLUGINS) <= set(page["lockedExtensions"])
        assert "@jupyter/nbgrader:assignment-list" not in disabled
        assert _get(f"{base}/formgrader?token={token}")[0] == 404
        assert _get(f"{base}/formgrader/api/assignments?token={token}")[0] == 404
        status, listing = _get(f"{base}/assignments?course_id=graspkit&token={token}")
        assert status == 200 and json.loads(listing)["success"] is True, listing
        ids = {a["assignment_id"] for a in json.loads(listing)["value"]}
        assert ONE in ids, listing


# ---------------------------------------------------------------------------------------
# What make student-env refuses


def test_a_python_some_user_cannot_run_is_refused(tmp_path):
    from gradertests.course.student_env import check_runnable_by_all

    with open_folder("graspkit-python-") as folder:
        python = folder / "python3"
        shutil.copy("/usr/bin/env", python)
        python.chmod(0o755)
        assert check_runnable_by_all(python) == python.resolve()
        python.chmod(0o700)
        with pytest.raises(ValueError, match="every user may run, got .*python3'; pick"):
            check_runnable_by_all(python)
        python.chmod(0o755)
        folder.chmod(0o700)  # as pyenv's under /root
        with pytest.raises(ValueError, match=f"{folder} is closed to other users"):
            check_runnable_by_all(python)


def test_student_env_replaces_only_an_environment_it_made(tmp_path):
    from gradertests.course.student_env import STUDENT_MODE_MARK, _clear_previous

    mine = tmp_path / "not-an-env"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    refused = make_in_checkout(
        "student-env",
        f"STUDENT_ENV={mine}",
        f"STUDENT_PYTHON={system_python() if system_python().exists() else '/usr/bin/env'}",
        f"COURSE_EXCHANGE={tmp_path / 'exchange'}",
        f"DIST={tmp_path / 'dist'}",
    )
    assert refused.returncode != 0
    assert "holds something else; pick another STUDENT_ENV" in refused.stderr, refused.stderr
    assert (mine / "thesis.tex").read_text() == "years of work"

    made = tmp_path / "env"
    (made / "etc" / "jupyter").mkdir(parents=True)
    (made / "pyvenv.cfg").write_text("home = /usr/bin\n")
    (made / "etc" / "jupyter" / "nbgrader_config.py").write_text(f"# {STUDENT_MODE_MARK}\n")
    _clear_previous(made)
    assert not made.exists()
