"""The sandbox's protections when an ordinary user grades: the hostile corpus earns nothing
with user namespaces, and make grade refuses loudly where it cannot isolate."""

from __future__ import annotations

import glob
import json
import os
import secrets
import subprocess
import sysconfig
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.course.submissions import Submission, graded_test_cells, submit_class
from gradertests.fixtures import class_of
from gradertests.fixtures.hostile import ASSIGNMENT, HOSTILE, OUTLIVE_MARKER
from gradertests.grading import RECORD
from gradertests.tests.unix_users import SITE, home_of, run_as, unix_user, user_checkout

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


@pytest.fixture(scope="module")
def grader_user(kit_python):
    """A fresh unprivileged user, its home, and a Python it may run with the kit's packages."""
    with unix_user() as name:
        yield name, kit_python, home_of(name)


def _course_for(user: str, python: Path, root: Path, submissions: list[Submission]) -> Course:
    """A course of ``user`` made from the user's copy of the checkout (its solutions)."""
    checkout = user_checkout(python)
    course = Course.create(root, checkout / "solutions", checkout)
    submit_class(course, ASSIGNMENT, {s.student: s for s in submissions})
    subprocess.run(["chown", "-R", f"{user}:{user}", str(course.root)], check=True)
    return course


def _as_user(user: str, python: Path, *args: str) -> subprocess.CompletedProcess:
    """Run ``python args`` as ``user``.

    With Debian's Python 3.11.2 running packages pinned for 3.11.7, soupsieve cannot
    compile a selector nbconvert's HTML export uses, so the user runs grade with
    ``--no-feedback``: the pages are made by the grading process from the graded
    notebooks, with no student code, and are tested as root.
    """
    return run_as(user, [python, *args], env={"MPLBACKEND": "Agg"}, timeout=1800)


@pytest.mark.xdist_group("isolation")
def test_the_hostile_corpus_earns_nothing_when_an_ordinary_user_grades(grader_user):
    user, python, home = grader_user
    attacks = [s for s in HOSTILE if s.student in AS_A_USER]
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    cells = graded_test_cells(solution)
    honest = [s for s in class_of(ASSIGNMENT, cells) if s.student == "alex_full"]
    course = _course_for(user, python, home / "course", attacks + honest)
    sites = [Path(sysconfig.get_paths()["purelib"]), python.parents[1] / SITE]
    graded = _as_user(
        user,
        python,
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
    assert not [p for s in sites for p in s.glob("graspkit_planted*")], "a .pth file was planted"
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
            os.chdir(home)  # the test's own folder may be closed to the user
            out = os.open(log, os.O_WRONLY | os.O_CREAT, 0o644)
            os.dup2(out, 2)
            os.dup2(out, 1)
            env = {"PATH": f"{python.parent}:/usr/bin:/bin", "HOME": str(home)}
            env |= {"LANG": "C.UTF-8", "MPLBACKEND": "Agg"}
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
    honest = [Submission("alex_full", "the full solution")]
    course = _course_for(user, python, home / "refusing", honest)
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
