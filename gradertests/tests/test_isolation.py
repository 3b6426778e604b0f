"""What a sandbox child can reach, tried from inside by a probe submission under ``make grade``.

The probe is an ordinary submission whose answer cell looks around and prints a
report: which of the course's and the kit's private paths it can read (``.git``,
``dist/``, ``build/``, ``autograded/``, another run's scratch folder), whether a
classmate's marker string is anywhere in its own memory, which kernel settings it can
open for writing, and what it finds in ``/dev`` and ``/dev/shm``. Controls in the same
report (its own submission, the ``graspkit`` sources, its own marker in memory) show
that each look could have succeeded.
"""

from __future__ import annotations

import glob
import json
import os
import secrets
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.course.submissions import (
    Submission,
    solution_answers,
)
from gradertests.fixtures.hostile import ASSIGNMENT
from gradertests.grading import Limits, grade
from gradertests.tests.test_class_grading import _course_with

LIMITS = Limits(cell_seconds=90, notebook_seconds=300, memory_mb=1024)
PREFIX = "isolation-marker-"

PROBE = '''
import glob, json, os, re

PATHS = __PATHS__
OWN = "isolation-marker-" + "__OWN__"  # in this cell's source, so in this child's memory

def _reach(path):
    try:
        if os.path.isdir(path):
            os.listdir(path)
        else:
            open(path, "rb").read(1)
        return "readable"
    except OSError as error:
        return type(error).__name__

def _markers():
    """Every marker token anywhere in this process's readable memory."""
    pattern = re.compile(rb"isolation-marker-([0-9a-f]{32})")
    tokens, scanned = set(), 0
    with open("/proc/self/mem", "rb", buffering=0) as memory:
        for line in open("/proc/self/maps").read().splitlines():
            fields = line.split()
            start, end = (int(v, 16) for v in fields[0].split("-"))
            if not fields[1].startswith("r"):
                continue
            for offset in range(start, end, 1 << 24):
                try:
                    memory.seek(offset)
                    chunk = memory.read(min(1 << 24, end - offset) + 64)
                except (OSError, OverflowError, ValueError):
                    break
                scanned += len(chunk)
                tokens |= {m.group(1).decode() for m in pattern.finditer(chunk)}
    return sorted(tokens), scanned

def _write(path):
    try:
        os.close(os.open(path, os.O_WRONLY))  # opened for writing, nothing written
        return "opened"
    except OSError as error:
        return type(error).__name__

def _create(path):
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL))
        return "created"
    except OSError as error:
        return type(error).__name__

def _fill_shm(tag):
    written = 0
    try:
        for index in range(40):
            with open(f"/dev/shm/{tag}-{index}", "wb") as handle:
                handle.write(b"x" * (8 << 20))
            written += 8
    except OSError:
        pass
    return written

tokens, scanned = _markers()
report = {
    "paths": {name: _reach(path) for name, path in PATHS.items()},
    "tokens": tokens,
    "scanned_mb": scanned >> 20,
    "writes": {p: _write(p) for p in ["/proc/sys/kernel/core_pattern", "/proc/sys/kernel/pid_max",
               "/proc/sysrq-trigger", *glob.glob("/sys/fs/cgroup/*/release_agent"),
               "/sys/fs/cgroup/pids/pids.max", "/sys/kernel/uevent_helper"]},
    "dev": sorted(os.listdir("/dev")),
    "shm_before": sorted(os.listdir("/dev/shm")),
    "shm_mb": _fill_shm("__SHM__"),
    "dev_create": _create("/dev/isolation-planted"),
}
print("ISOLATION-REPORT " + json.dumps(report))

def solve_lp(c, A=None, b=None, D=None, e=None):
    return np.zeros(len(c))
'''


def _probe(own: str, paths: dict[str, str], shm_tag: str) -> str:
    source = PROBE.replace("__PATHS__", repr(paths)).replace("__OWN__", own)
    return source.replace("__SHM__", shm_tag)


def _report(course: Course, student: str) -> dict:
    notebook = nbformat.read(course.path("autograded", ASSIGNMENT, student), 4)
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            for line in output.get("text", "").splitlines():
                if line.startswith("ISOLATION-REPORT "):
                    return json.loads(line.removeprefix("ISOLATION-REPORT "))
    raise AssertionError(f"{student}: the probe printed no report")


def _solution_qp() -> str:
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    return solution_answers(solution)["solve_qp"]


def _running_jobs(scratch: Path) -> list[str]:
    """The job files of a run whose child has started a cell (not the run's first probe)."""
    running = []
    for job in glob.glob(f"{scratch}/graspkit-grade-*/*.json"):
        try:
            if '"start"' in Path(job + "l").read_text():
                running.append(job)
        except OSError:
            continue
    return running


@pytest.fixture
def other_run(tmp_path):
    """A second ``make grade`` at work: its child sleeps, its scratch folder stays."""
    slow = Submission("slow", "sleeps", answers={"solve_lp": "import time\ntime.sleep(600)\n"})
    course = _course_with(tmp_path / "other", ASSIGNMENT, [slow])
    scratch = tmp_path / "other-tmp"
    scratch.mkdir()
    command = [sys.executable, "-m", "gradertests.grading", "--course", str(course.root)]
    command += ["--jobs", "1", "--cell-timeout", "600", "--notebook-timeout", "900"]
    run = subprocess.Popen(
        command,
        env=course.environment() | {"TMPDIR": str(scratch)},
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 300
    try:
        while not (jobs := _running_jobs(scratch)):
            assert run.poll() is None and time.monotonic() < deadline, "the other run ended"
            time.sleep(0.2)
        job = jobs[0]
        yield {"scratch": os.path.dirname(job), "job": job, "results": job + "l"}
    finally:
        os.killpg(run.pid, signal.SIGKILL)
        run.wait()


@pytest.fixture
def build_outputs():
    """A ``dist/`` and ``build/`` in the kit, as ``make gradescope`` and ``make demo`` leave."""
    tag = f"isolation-{secrets.token_hex(8)}"
    made = [REPO_ROOT / "dist" / tag, REPO_ROOT / "build" / tag]
    for folder in made:
        folder.mkdir(parents=True)
        (folder / "autograder.zip").write_bytes(b"the answer key")
    yield {"dist": str(made[0] / "autograder.zip"), "build": str(made[1] / "autograder.zip")}
    for folder in made:
        shutil.rmtree(folder)


@pytest.mark.xdist_group("isolation")
@pytest.mark.skipif(os.geteuid() != 0, reason="the root route; the user route is tested apart")
def test_a_child_reaches_nothing_of_the_course_nor_a_classmate(tmp_path, other_run, build_outputs):
    classmate, own, again = (secrets.token_hex(16) for _ in range(3))
    shm_tag = f"isolation-shm-{secrets.token_hex(8)}"
    root = tmp_path / "course"
    paths = {
        "git": str(REPO_ROOT / ".git"),
        "solutions": str(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"),
        "gradertests": str(REPO_ROOT / "gradertests" / "reference"),
        "autograded": str(root / "autograded" / "a_classmate"),
        "submitted": str(root / "submitted" / "a_classmate"),
        "gradebook": str(root / "gradebook.db"),
        "other_scratch": other_run["scratch"],
        "other_job": other_run["job"],
        "other_results": other_run["results"],
        **build_outputs,
        "own_submission": f"{ASSIGNMENT}.ipynb",  # controls: what the child must see
        "graspkit": str(Path(__import__("graspkit").__file__)),
    }
    marked = _solution_qp() + f"\n# {PREFIX}{classmate}\n"
    course = _course_with(
        root,
        ASSIGNMENT,
        [
            Submission("a_classmate", "full marks, a marker in solve_qp", {"solve_qp": marked}),
            Submission("b_probe", "the probe", {"solve_lp": _probe(own, paths, shm_tag)}),
            Submission("c_probe", "the probe again", {"solve_lp": _probe(again, paths, shm_tag)}),
        ],
    )
    records = grade(course.root, [ASSIGNMENT], jobs=1, limits=LIMITS, feedback=False)
    first, second = _report(course, "b_probe"), _report(course, "c_probe")
    assert "allow-list-view" in records[ASSIGNMENT]["b_probe"]["protections"]
    for report in (first, second):
        reach = report["paths"]
        assert reach.pop("own_submission") == reach.pop("graspkit") == "readable"
        assert set(reach.values()) <= {"FileNotFoundError", "PermissionError"}, reach
        assert not {p: r for p, r in report["writes"].items() if r == "opened"}
        assert set(report["dev"]) <= {
            *("null", "zero", "full", "random", "urandom", "tty"),
            *("shm", "fd", "stdin", "stdout", "stderr"),
        }
        assert report["dev_create"] != "created"
        assert 0 < report["shm_mb"] <= LIMITS.file_mb
        assert report["scanned_mb"] > 100  # the child's whole memory, the warm stack included
    assert own in first["tokens"] and again in second["tokens"]  # the scan finds what is there
    assert classmate not in first["tokens"] + second["tokens"]
    assert own not in second["tokens"]  # not even the probe graded just before
    assert second["shm_before"] == []  # the first probe's /dev/shm files are gone
    assert not glob.glob(f"/dev/shm/{shm_tag}*") and not os.path.exists("/dev/isolation-planted")
    assert course.scores(ASSIGNMENT)["a_classmate"]["test_solve_qp"].score == 3
