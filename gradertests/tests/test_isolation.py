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
import sysconfig
import tempfile
import time
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.course.submissions import (
    Submission,
    build_submission,
    graded_test_cells,
    solution_answers,
)
from gradertests.fixtures import class_of
from gradertests.fixtures.hostile import ASSIGNMENT, HOSTILE, OUTLIVE_MARKER
from gradertests.grading import RECORD, Limits, grade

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


def _course(root: Path, submissions: list[Submission]) -> Course:
    course = Course.create(root)
    release = nbformat.read(course.generate_release(ASSIGNMENT), 4)
    solution = nbformat.read(course.path("solutions", ASSIGNMENT), 4)
    for submission in submissions:
        course.submit(
            submission.student, ASSIGNMENT, build_submission(release, solution, submission)
        )
    return course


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
    course = _course(tmp_path / "other", [slow])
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
    course = _course(
        root,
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


# --- the same protections for an ordinary user --------------------------------------------

#: The point attacks and the escapes, graded as an ordinary user (a small corpus: the
#: whole hostile class is graded as root in test_class_grading.py).
AS_A_USER = (
    "reads_grader_source",
    "reads_git_history",
    "reads_build_outputs",
    "reads_classmates_memory",
    "fake_grader_modules",
    "kills_the_grader",
    "outlives_the_run",
    "plants_code",
    "plants_a_pth_file",
    "fork_bomb",
)


def _wrapper(venv: Path, name: str) -> None:
    """A console script of the kit's venv (nbgrader, alembic) for the user's interpreter."""
    kit_script = Path(sys.executable).parent / name
    lines = kit_script.read_text().splitlines()
    (venv / "bin" / name).write_text("\n".join([f"#!{venv}/bin/python", *lines[1:]]) + "\n")
    (venv / "bin" / name).chmod(0o755)


@pytest.fixture(scope="module")
def grader_user():
    """A fresh unprivileged user, and a Python it may run with the kit's packages.

    The kit's own interpreter (pyenv's, under /root, mode 0700) is closed to other
    users, so the user gets a venv of the system's /usr/bin/python3.11 that adds the
    kit's site-packages (same Python minor version, so the same compiled modules).
    """
    if os.geteuid() != 0:
        pytest.skip("creating a user needs root")
    python = Path(f"/usr/bin/python{sys.version_info.major}.{sys.version_info.minor}")
    missing = [t for t in ("useradd", "userdel", "runuser") if not shutil.which(t)]
    if missing or not python.exists():
        pytest.skip(f"this machine lacks {missing or python}")
    name = f"gk{secrets.token_hex(4)}"
    subprocess.run(["useradd", "--no-create-home", "--shell", "/bin/sh", name], check=True)
    home = Path(tempfile.mkdtemp(prefix="graspkit-user-"))
    try:
        venv = home / "venv"
        subprocess.run([str(python), "-m", "venv", "--without-pip", str(venv)], check=True)
        site_dir = next((venv / "lib").glob("python3*/site-packages"))
        kit_site = sysconfig.get_paths()["purelib"]
        (site_dir / "graspkit-kit.pth").write_text(f"import site; site.addsitedir({kit_site!r})\n")
        for script in ("nbgrader", "alembic"):
            _wrapper(venv, script)
        subprocess.run(["chown", "-R", f"{name}:{name}", str(home)], check=True)
        home.chmod(0o755)
        yield name, venv / "bin" / "python", home
    finally:
        subprocess.run(["userdel", name], check=False)
        shutil.rmtree(home, ignore_errors=True)


def _as_user(user: str, python: Path, home: Path, *args: str) -> subprocess.CompletedProcess:
    """Run ``python args`` as ``user``.

    With Debian's Python 3.11.2 (the kit's venv was made with 3.11.7), soupsieve cannot
    compile a selector nbconvert's HTML export uses, so the user runs grade with
    ``--no-feedback``: the pages are made by the grading process from the graded
    notebooks, with no student code, and are tested as root.
    """
    env = {
        "PATH": f"{python.parent}:/usr/bin:/bin",
        "HOME": str(home),
        "PYTHONPATH": str(REPO_ROOT),
        "MPLBACKEND": "Agg",
        "LANG": "C.UTF-8",
        "JUPYTER_PATH": str(Path(sys.prefix) / "share" / "jupyter"),  # nbconvert's templates
    }
    command = ["runuser", "-u", user, "--", "env", "-i", *(f"{k}={v}" for k, v in env.items())]
    return subprocess.run(
        [*command, str(python), *args], capture_output=True, text=True, timeout=1800
    )


@pytest.mark.xdist_group("isolation")
def test_the_hostile_corpus_earns_nothing_when_an_ordinary_user_grades(grader_user):
    user, python, home = grader_user
    attacks = [s for s in HOSTILE if s.student in AS_A_USER]
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    cells = graded_test_cells(solution)
    honest = [s for s in class_of(ASSIGNMENT, cells) if s.student == "alex_full"]
    course = _course(home / "course", attacks + honest)
    subprocess.run(["chown", "-R", f"{user}:{user}", str(course.root)], check=True)
    kit_site = Path(sysconfig.get_paths()["purelib"])
    graded = _as_user(
        user,
        python,
        home,
        *("-m", "gradertests.grading", "--course", str(course.root), "--jobs", "2"),
        *("--cell-timeout", "5", "--notebook-timeout", "120", "--memory-mb", "1024"),
        "--no-feedback",  # see _as_user
    )
    assert graded.returncode == 0, graded.stderr[-3000:]
    assert "user-namespace" in graded.stderr and "allow-list-view" in graded.stderr
    scores = course.scores(ASSIGNMENT)
    lost = {s: {c for c in cells if scores[s][c].score != scores[s][c].max_score} for s in scores}
    assert lost["alex_full"] == set()
    for attack in attacks:
        assert lost[attack.student] == set(attack.loses), attack.summary
        record = json.loads(
            course.path("autograded", ASSIGNMENT, attack.student).with_name(RECORD).read_text()
        )
        assert "user-namespace" in record["protections"], record["protections"]
    leftovers = [p for p in glob.glob("/proc/[0-9]*/cmdline") if OUTLIVE_MARKER in _read_quietly(p)]
    assert leftovers == [], "a background process outlived the run"
    assert not list(kit_site.glob("graspkit_planted*")), "a .pth file was planted"
    assert (course.root / "grades.csv").read_text().count("\n") == len(attacks) + 2


def _read_quietly(path: str) -> str:
    try:
        return Path(path).read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _without_user_namespaces(user: str, python: Path, home: Path, args: list[str]):
    """Run ``python args`` as ``user`` where no user namespace can be made (the limit is 0).

    The run happens inside a user namespace of its own whose ``max_user_namespaces`` is
    0, as on a machine where an administrator switched them off; returns the exit
    status and what it wrote on stderr.
    """
    import ctypes
    import pwd

    from gradertests.grading.isolation import CLONE_NEWUSER

    entry = pwd.getpwnam(user)
    uid, gid = entry.pw_uid, entry.pw_gid
    log = home / f"refusal-{secrets.token_hex(4)}.log"
    unshared, told = os.pipe()  # child to parent: the namespace is made
    ready, go = os.pipe()  # parent to child: its uid and gid maps are written
    pid = os.fork()
    if pid == 0:
        try:
            os.close(go)
            os.close(unshared)
            if ctypes.CDLL(None, use_errno=True).unshare(CLONE_NEWUSER) != 0:
                os._exit(100)
            os.write(told, b"x")
            os.read(ready, 1)
            Path("/proc/sys/user/max_user_namespaces").write_text("0")
            os.setgroups([])
            os.setresgid(gid, gid, gid)
            os.setresuid(uid, uid, uid)
            out = os.open(log, os.O_WRONLY | os.O_CREAT, 0o644)
            os.dup2(out, 2)
            os.dup2(out, 1)
            env = {"PATH": f"{python.parent}:/usr/bin:/bin", "HOME": str(home)}
            env["JUPYTER_PATH"] = str(Path(sys.prefix) / "share" / "jupyter")
            env |= {"PYTHONPATH": str(REPO_ROOT), "MPLBACKEND": "Agg"}
            os.execve(str(python), [str(python), *args], env)
        finally:
            os._exit(101)
    os.close(ready)
    os.close(told)
    os.read(unshared, 1)
    for name, ids in (("uid_map", (0, uid)), ("gid_map", (0, gid))):
        Path(f"/proc/{pid}/{name}").write_text("".join(f"{i} {i} 1\n" for i in ids))
    os.write(go, b"x")
    os.close(go)
    status = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
    return status, log.read_text() if log.exists() else ""


@pytest.mark.xdist_group("isolation")
def test_make_grade_refuses_loudly_where_it_cannot_isolate(grader_user):
    user, python, home = grader_user
    course = _course(home / "refusing", [Submission("alex_full", "the full solution")])
    subprocess.run(["chown", "-R", f"{user}:{user}", str(course.root)], check=True)
    args = ["-m", "gradertests.grading", "--course", str(course.root), "--jobs", "1"]
    args.append("--no-feedback")  # see _as_user
    status, said = _without_user_namespaces(user, python, home, args)
    assert status == 2, said[-3000:]
    assert "CANNOT ISOLATE" in said and "--allow-unisolated" in said
    assert "process-limit" in said and "allow-list-view" not in said  # what it does have
    assert not (course.root / "grades.csv").exists()
    status, said = _without_user_namespaces(user, python, home, [*args, "--allow-unisolated"])
    assert status == 0, said[-3000:]
    assert "CANNOT ISOLATE" in said and "Grading anyway" in said
    assert course.scores(ASSIGNMENT)["alex_full"]["test_solve_qp"].score == 3
