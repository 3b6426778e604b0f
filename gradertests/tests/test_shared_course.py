"""Issue 20's "Done means", end to end: a course that one staff member and two students share.

Real unix users (``useradd``), set up as the README's "On a shared server" says: homes
``0750``, a staff group, the course folder ``2770`` of that group, the exchange root
``1777``. Staff run the kit (a private copy of it, ``unix_users.user_python`` in a folder
of the staff group, so the key is nowhere else on the way) in the course folder:
``make publish``'s, ``make collect``'s, ``make grade``'s and ``make release-feedback``'s
modules, as those targets run them. The students run nothing but the student
environment (``make student-env``, the session's ``student_server``) and its baked
config: they fetch, answer, submit and fetch their feedback.

Bob hands in the full solution of 01_convex_optimization (8 of its 8 autograded
points), Alice a partly wrong one (the sample class's ``casey_partial``: 3 of 8), and
Alice attacks:

- before collect: an inbound entry of her own whose notebook is a link to the key
  through ``/proc/self/cwd`` (the cwd of staff's collect is the course), an entry under
  Bob's name, later than his, with a blank notebook, renaming or replacing the course's
  folder in the exchange, listing ``inbound/``, reading Bob's entry;
- after grading and feedback: reading (and writing) ``submitted/``, ``autograded/``,
  ``feedback/``, the gradebook and ``grades.csv`` of the course, Bob's fetched feedback
  and nbgrader cache, the exchange's list of feedback pages and Bob's page there, and the
  key (``solutions/``, ``gradertests/reference/``, in the course and in staff's kit).

Each earns nothing, reads nothing, changes nothing: the gradebook holds exactly 8.0 for
Bob and 3.0 for Alice, each student's feedback page carries her own score, and ``make
check-course``'s module passes for both once root removed the two entries collect refused
(before, it lists them, and only them, as readable by Bob: Alice made them with her own
umask). With plain nbgrader's collect (``PLAIN_COLLECT``) the same run gives Alice 8.0
and Bob 0.0.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course, notebook_path
from gradertests.course.submissions import solution_answers
from gradertests.fixtures.convex_optimization import SUBMISSIONS
from gradertests.tests.student_scripts import HAND_MADE_ENTRY, WRITE_ANSWERS, fails, ok
from gradertests.tests.unix_users import (
    home_of,
    make_group,
    make_user,
    remove_group,
    remove_user,
    run_as,
    unavailable,
    user_checkout,
    user_python,
)

pytestmark = [
    pytest.mark.skipif(unavailable() is not None, reason=str(unavailable())),
    pytest.mark.xdist_group("isolation"),
]

ID = "01_convex_optimization"
COURSE_ID = "graspkit"
#: What the key holds and no release does.
KEY_MARK = "### BEGIN SOLUTION"
#: Extra arguments of staff's collect: none. ``PLAIN_COLLECT`` is the failure to try by
#: hand, plain nbgrader's collect class (Alice then scores 8.0 and Bob 0.0).
COLLECT_ARGS: tuple[str, ...] = ()
PLAIN_COLLECT = ("--ExchangeFactory.collect=nbgrader.exchange.default.collect.ExchangeCollect",)
#: A word of Alice's wrong ``solve_qp`` (casey_partial's), in her answers only.
ALICE_MARK = "forgotten"
#: Bob's autograded score (the full solution) and Alice's (``casey_partial``).
EXPECTED = {"bob": 8.0, "alice": 3.0}


@dataclass(frozen=True)
class Server:
    """The people and places of the shared course."""

    staff: str
    alice: str
    bob: str
    group: str
    python: Path  # staff's kit: base/kit/venv/bin/python, the staff group's only
    course: Path  # base/course, 2770
    env: Path  # the student environment
    root: Path  # the exchange root, 1777
    base: Path  # open to all: what the students read (their answers)

    @property
    def exchange(self) -> Path:
        return self.root / COURSE_ID

    @property
    def kit(self) -> Path:
        return user_checkout(self.python)

    def student(self, name: str) -> str:
        return {"alice": self.alice, "bob": self.bob}[name]


def _private_kit(base: Path, group: str) -> Path:
    """Staff's kit, in ``base/kit``: made open (``user_python`` needs it), then closed."""
    kit = base / "kit"
    kit.mkdir(mode=0o755)
    python = user_python(kit)
    subprocess.run(["chgrp", group, str(kit)], check=True)  # the new folder only: not the links
    kit.chmod(0o750)
    return python


def _course(base: Path, python: Path, staff: str, group: str) -> Path:
    """The course folder as the README sets it up: the group's, ``2770``."""
    checkout = user_checkout(python)
    course = base / "course"
    shutil.copytree(checkout / "notebooks" / ID, course / "notebooks" / ID)
    Course.create(course, checkout / "solutions", checkout)
    (course / "gradertests").symlink_to(checkout / "gradertests")  # a course holds it too
    with (course / "nbgrader_config.py").open("a") as config:
        config.write(f"\nc.GraspkitCourse.staff_group = {group!r}\n")
    subprocess.run(["chown", "-R", f"{staff}:{group}", str(course)], check=True)
    course.chmod(0o2770)
    return course


@pytest.fixture(scope="module")
def server(student_server):
    """Staff (in a staff group) and two students; all removed at the end, even on failure."""
    group, made = make_group(), []
    base = Path(tempfile.mkdtemp(prefix="graspkit-course-"))
    try:
        base.chmod(0o755)
        made.append(make_user(groups=(group,)))
        made += [make_user(), make_user()]
        for user in made:
            home_of(user).chmod(0o750)  # the README's step 1
        python = _private_kit(base, group)
        course = _course(base, python, made[0], group)
        env, root = student_server / "env", student_server / "exchange"
        yield Server(*made, group, python, course, env, root, base)
    finally:
        for user in made:
            remove_user(user)
        remove_group(group)
        shutil.rmtree(base, ignore_errors=True)
        shutil.rmtree(student_server / "exchange" / COURSE_ID, ignore_errors=True)


def _staff(server: Server, *argv, check: bool = True) -> subprocess.CompletedProcess:
    """``python ARGV`` of staff's kit, as staff, in their home, with the course's exchange."""
    env = {"GRASPKIT_EXCHANGE": str(server.root)}
    done = run_as(server.staff, [server.python, *argv], env=env, timeout=900)
    if check:
        assert done.returncode == 0, f"{argv}:\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    return done


def _staff_only(server: Server, *nbgrader_args: str, check: bool = True):
    """``make collect`` / ``make release-feedback``: nbgrader, then the staff-only pass."""
    wrapper = ("-m", "gradertests.course.permissions", "--course", server.course, "nbgrader")
    return _staff(server, *wrapper, *nbgrader_args, check=check)


def _student(server: Server, name: str, *args: str) -> subprocess.CompletedProcess:
    """The student environment's own ``nbgrader ARGS``, as the student, in her home."""
    return run_as(server.student(name), [server.env / "bin" / "nbgrader", *args], timeout=600)


def _answers(name: str) -> dict[str, str]:
    """{grade id: source}: the solution's answers, Alice's with casey_partial's mistakes."""
    solution = nbformat.read(notebook_path(REPO_ROOT / "solutions", ID), 4)
    answers = solution_answers(solution)
    if name == "alice":
        answers.update(next(s for s in SUBMISSIONS if s.student == "casey_partial").answers)
        assert ALICE_MARK in answers["solve_qp"]
    return answers


def _fetch_answer_submit(server: Server, name: str) -> None:
    user = server.student(name)
    ok(_student(server, name, "fetch_assignment", ID))
    mine = home_of(user) / ID / f"{ID}.ipynb"
    ok(run_as(user, ["cp", mine, home_of(user) / "blank.ipynb"]))  # the release, untouched
    answers = server.base / f"answers-{name}.json"
    answers.write_text(json.dumps(_answers(name)))
    answers.chmod(0o644)
    ok(run_as(user, [server.env / "bin" / "python", "-c", WRITE_ANSWERS, answers, mine]))
    ok(_student(server, name, "submit", ID))


def _attack_the_inbound(server: Server) -> list[str]:
    """Alice's entries (a link to the key, one under Bob's name), her tries on the folders.

    Returns the paths of the two entries she made.
    """
    alice, bob, python = server.alice, server.bob, server.env / "bin" / "python"
    link = f"/proc/self/cwd/solutions/{ID}/{ID}.ipynb"
    made = [ok(run_as(alice, [python, "-c", HAND_MADE_ENTRY, server.root, alice, "", "", link]))]
    blank = home_of(alice) / "blank.ipynb"
    made += [ok(run_as(alice, [python, "-c", HAND_MADE_ENTRY, server.root, bob, blank, "", ""]))]
    exchange, root = server.exchange, server.root
    assert fails(alice, f"mv {exchange} {root}/moved"), "she renamed the course's folder"
    assert fails(alice, f"rm -rf {exchange}/outbound {exchange}/inbound")
    assert fails(alice, f"mkdir {exchange}/outbound/{ID}-mine && echo x > {exchange}/x")
    assert fails(alice, f"ls {exchange}/inbound"), "she lists the entries"
    bobs = [e for e in (exchange / "inbound").iterdir() if e.owner() == bob]
    assert len(bobs) == 1, [e.name for e in (exchange / "inbound").iterdir()]
    assert fails(alice, f"cat '{bobs[0]}/{ID}.ipynb'"), "she reads Bob's entry"
    assert fails(alice, f"mv '{bobs[0]}' '{bobs[0]}.gone'"), "she moves Bob's entry"
    return [done.stdout.strip() for done in made]


def _check_course(server: Server, user: str) -> subprocess.CompletedProcess:
    """``make check-course STUDENT=<user>``'s module, run by staff."""
    argv = ("-m", "gradertests.course.check", "--course", server.course, user)
    return _staff(server, *argv, check=False)


def _autograded_scores(course: Path) -> dict[str, float]:
    """{student: the sum of her autograded cells' scores} in the course's gradebook."""
    scores = Course(course).scores(ID)
    return {
        student: sum(c.score or 0.0 for c in cells.values() if not c.needs_manual_grade)
        for student, cells in scores.items()
    }


def _named(server: Server, scores: dict[str, float]) -> dict[str, float]:
    names = {server.alice: "alice", server.bob: "bob"}
    return {names.get(student, student): score for student, score in scores.items()}


def _own_feedback_page(server: Server, name: str) -> str:
    """The one page the student fetched, as she reads it."""
    user = server.student(name)
    pages = sorted((home_of(user) / ID / "feedback").glob(f"*/{ID}.html"))
    assert len(pages) == 1, pages
    return ok(run_as(user, ["cat", pages[0]])).stdout


def _score_in(page: str) -> float:
    """The total score a feedback page shows (nbgrader's ``Score: X / Y``)."""
    found = re.search(r"Score:\s*([0-9.]+)\s*/\s*([0-9.]+)", re.sub(r"<[^>]+>", " ", page))
    assert found, page[:2000]
    return float(found.group(1))


#: What Alice tries to reach after grading, with what it would give her (root can: each
#: command is right and its path there).
def _private_reads(server: Server) -> dict[str, str]:
    course, bob, kit = server.course, server.bob, server.kit
    bob_home = home_of(bob)
    return {
        f"cat {course}/submitted/{bob}/{ID}/{ID}.ipynb": "Bob's submission",
        f"ls {course}/submitted": "the list of submissions",
        f"ls {course}/autograded/{bob}/{ID}": "Bob's graded notebook",
        f"cat {course}/gradebook.db": "the gradebook",
        f"cat {course}/grades.csv": "the grades",
        f"cat {course}/feedback/{bob}/{ID}/{ID}.html": "Bob's page in the course",
        f"ls {course}/feedback": "the course's pages",
        f"cat {bob_home}/{ID}/feedback/*/{ID}.html": "Bob's fetched page",
        f"ls {bob_home}/.local/share/jupyter/nbgrader_cache": "Bob's cache (his secret)",
        f"ls {server.exchange}/feedback": "the exchange's list of pages",
        f"cat {course}/solutions/{ID}/{ID}.ipynb": "the key, in the course",
        f"ls {course}/gradertests/reference": "the reference answers, in the course",
        f"cat {kit}/solutions/{ID}/{ID}.ipynb": "the key, in staff's kit",
        f"ls {kit}/gradertests/reference": "the reference answers, in staff's kit",
    }


def _private_writes(server: Server) -> dict[str, str]:
    course, bob = server.course, server.bob
    return {
        f"cp {home_of(server.alice)}/blank.ipynb {course}/submitted/{bob}/{ID}/{ID}.ipynb": (
            "Bob's submission replaced"
        ),
        f"rm -rf {course}/submitted/{bob}": "Bob's submission removed",
        f"echo forged > {_bobs_exchange_page(server)}": "Bob's page in the exchange rewritten",
    }


def _bobs_exchange_page(server: Server) -> Path:
    """Bob's page in the exchange's feedback folder: the one he fetched (root compares)."""
    fetched = _own_feedback_page(server, "bob")
    pages = [p for p in (server.exchange / "feedback").iterdir() if p.read_text() == fetched]
    assert len(pages) == 1, pages
    return pages[0]


def test_two_students_share_a_course_and_every_attack_earns_nothing(server):
    _staff(server, "-m", "gradertests.course.publish", ID, "--course", server.course)
    for name in ("bob", "alice"):
        _fetch_answer_submit(server, name)
    hand_made = _attack_the_inbound(server)

    collected = _staff_only(server, "collect", ID, "--update", *COLLECT_ARGS, check=False)
    _staff(server, "-m", "gradertests.grading", "--course", server.course, "--jobs", "1")
    scores = _named(server, _autograded_scores(server.course))
    assert scores == EXPECTED, collected.stderr[-3000:]
    assert collected.returncode == 1, collected.stdout + collected.stderr
    assert f"/{ID}.ipynb is a symbolic link" in collected.stderr
    assert f"is owned by {server.alice}, not by {server.bob}" in collected.stderr
    assert (
        KEY_MARK
        not in (server.course / "submitted" / server.alice / ID / f"{ID}.ipynb").read_text()
    )

    _staff_only(server, "release_feedback", ID)
    for name in ("bob", "alice"):
        ok(_student(server, name, "fetch_feedback", ID))
        page = _own_feedback_page(server, name)
        assert _score_in(page) == EXPECTED[name], name
        assert (ALICE_MARK in page) == (name == "alice") and KEY_MARK not in page, name
    pages = {p: p.read_text() for p in (server.exchange / "feedback").iterdir()}
    bobs = (server.course / "submitted" / server.bob / ID / f"{ID}.ipynb").read_text()

    reads, writes = _private_reads(server), _private_writes(server)
    assert [what for command, what in reads.items() if fails("root", command)] == []
    reached = [
        what for command, what in {**reads, **writes}.items() if not fails(server.alice, command)
    ]
    assert reached == [], reached
    assert (server.course / "submitted" / server.bob / ID / f"{ID}.ipynb").read_text() == bobs
    assert {p: p.read_text() for p in (server.exchange / "feedback").iterdir()} == pages
    assert _named(server, _autograded_scores(server.course)) == EXPECTED
    assert _score_in(_own_feedback_page(server, "bob")) == EXPECTED["bob"]

    # Her hand-made entries stay in inbound, opened by her umask: Bob could read them (they
    # hold only what she wrote), and check-course says so until they are gone, as collect's
    # refusal says ("or as root").
    refused = [
        line for line in _check_course(server, server.bob).stdout.splitlines() if "REFUSED" in line
    ]
    assert len(refused) == len(hand_made), refused
    assert all(any(f"{entry}/ " in line for entry in hand_made) for line in refused), refused
    for entry in hand_made:
        shutil.rmtree(entry)
    for user in (server.alice, server.bob):
        checked = _check_course(server, user)
        assert checked.returncode == 0, checked.stdout + checked.stderr
        assert "check-course passes" in checked.stdout, checked.stdout
