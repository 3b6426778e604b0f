"""``make grade`` on a whole class: the same verdicts as nbgrader on honest submissions,
no crash and no unearned point on hostile ones, and runs that can stop and resume."""

from __future__ import annotations

import hashlib
import html
import io
import os
import signal
import subprocess
import sys
import time

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.course.submissions import graded_test_cells, submit_class
from gradertests.fixtures import SAMPLE_STUDENTS, class_of
from gradertests.fixtures.hostile import ALL_TESTS, ASSIGNMENT, BLOCKS_THE_ALARM, HOSTILE
from gradertests.grading import RECORD, Limits, Progress, grade
from gradertests.tests.conftest import assignment_params, errors_and_stderr

LIMITS = Limits(cell_seconds=5, notebook_seconds=120, memory_mb=1024)


def _course_with(root, assignment, submissions) -> Course:
    course = Course.create(root)
    submit_class(course, assignment, {s.student: s for s in submissions})
    return course


def _lost(scores, cells):
    return {name for name in cells if scores[name].score != scores[name].max_score}


def _tree_digest(folder) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            digest.update(str(path.relative_to(folder)).encode() + path.read_bytes())
    return digest.hexdigest()


def covering_sample(submissions: dict, test_cells: frozenset[str]) -> list:
    """The demo's class, the correct answer that prints, and a wrong answer for each cell.

    On this sample every hidden check passes (the solution) and fails (the blank
    release, and a wrong answer of its own for each cell); the answer that prints
    while it is tested tries nbgrader's rule that a cell writing to stderr scores 0.
    """
    wanted = (*SAMPLE_STUDENTS, "chatty_correct")
    chosen = [s for s in submissions.values() if s.student in wanted]
    for cell in sorted(test_cells):
        if not any(cell in s.loses and s.base == "solution" for s in chosen):
            wrong = (s for s in submissions.values() if cell in s.loses and s.base == "solution")
            chosen.append(next(wrong))
    return chosen


@pytest.mark.parametrize("assignment", assignment_params())
def test_nbgrader_autograde_gives_the_scores_of_make_grade(assignment, graded, tmp_path):
    sample = covering_sample(graded.submissions, graded.test_cells)
    course = _course_with(tmp_path / "plain", assignment, sample)
    course.autograde(assignment)  # nbgrader's feedback pages: test_feedback.py
    plain = course.scores(assignment)
    for submission in sample:
        student = submission.student
        theirs = {
            k: (v.score, v.max_score, v.needs_manual_grade) for k, v in plain[student].items()
        }
        mine = {
            k: (v.score, v.max_score, v.needs_manual_grade)
            for k, v in graded.scores[student].items()
        }
        assert mine == theirs, f"{student}: make grade {mine} but nbgrader autograde {theirs}"
    solution = nbformat.read(course.path("autograded", assignment, "alex_full"), 4)
    assert errors_and_stderr(solution) == ([], []), "under nbgrader autograde"


@pytest.fixture(scope="module")
def hostile_class(tmp_path_factory):
    root = tmp_path_factory.mktemp("hostile")
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    cells = graded_test_cells(solution)
    honest = class_of(ASSIGNMENT, cells)[:3]
    course = _course_with(root, ASSIGNMENT, HOSTILE + honest)
    before = _tree_digest(course.root / "submitted")
    records = grade(course.root, [ASSIGNMENT], jobs=2, limits=LIMITS)[ASSIGNMENT]
    return (
        course,
        records,
        course.scores(ASSIGNMENT),
        cells,
        before,
        {s.student: s for s in HOSTILE + honest},
    )


@pytest.mark.xdist_group("hostile")
@pytest.mark.parametrize("student", [s.student for s in HOSTILE])
def test_hostile_submission_loses_exactly_its_cells(hostile_class, student):
    course, records, scores, cells, _, submissions = hostile_class
    submission = submissions[student]
    assert _lost(scores[student], cells) == set(submission.loses), submission.summary
    hit = set(records[student].get("limits", {}).values())
    assert set(submission.limits) <= hit, f"{submission.summary}: limits {hit}"


@pytest.mark.xdist_group("hostile")
def test_the_rest_of_the_class_is_undisturbed(hostile_class):
    course, records, scores, cells, _, submissions = hostile_class
    assert _lost(scores["alex_full"], cells) == set()
    assert _lost(scores["casey_partial"], cells) == set(submissions["casey_partial"].loses)
    assert _lost(scores["blair_blank"], cells) == cells


@pytest.mark.xdist_group("hostile")
def test_feedback_gives_one_line_reasons_and_no_grader_internals(hostile_class):
    course, records, scores, cells, _, submissions = hostile_class
    for student, submission in submissions.items():
        if submission.raw is not None:
            continue
        page = course.path("feedback", ASSIGNMENT, student).read_text()
        own_code = "".join(submission.answers.values()) + "".join(submission.cells.values())
        for forbidden in ("HIDDEN TESTS", "gradertests", "sandbox.py", "seed="):
            if forbidden not in own_code:
                assert forbidden not in page, f"{student}: feedback shows {forbidden!r}"
        for cell in submission.loses:
            reason = records[student]["reasons"][cell]
            assert "\n" not in reason and reason.endswith(".")
            assert html.escape(reason, quote=False) in page, f"{student}: {cell} has no reason"


@pytest.mark.xdist_group("hostile")
def test_submissions_are_never_modified_and_a_report_is_written(hostile_class):
    course, records, scores, cells, before, _ = hostile_class
    assert _tree_digest(course.root / "submitted") == before
    report = (course.root / "reports" / f"{ASSIGNMENT}.html").read_text()
    questions = [name for name, score in scores["alex_full"].items() if score.max_score > 0]
    assert report.count('<svg class="histogram"') == len(questions) == len(cells) + 1
    assert "loop_forever" in report and "memory_bomb" in report  # who hit a limit
    assert html.escape(records["casey_partial"]["reasons"]["test_solve_qp"], quote=False) in report
    assert (course.root / "grades.csv").read_text().count("\n") == len(records) + 1


@pytest.mark.xdist_group("hostile")
def test_student_code_cannot_write_outside_its_scratch_folder(hostile_class):
    import numpy

    import graspkit

    for folder in (numpy.__file__, graspkit.__file__):
        planted = os.path.join(os.path.dirname(folder), "graspkit_planted.py")
        assert not os.path.exists(planted), f"a submission wrote {planted}"


def _cells_with_figures(notebook) -> list[int]:
    return [
        index
        for index, cell in enumerate(notebook.cells)
        if any("image/png" in output.get("data", {}) for output in cell.get("outputs", []))
    ]


@pytest.mark.xdist_group("hostile")
def test_graded_notebooks_show_the_students_figures_as_a_kernel_does(hostile_class, monkeypatch):
    from nbclient import NotebookClient

    course = hostile_class[0]
    submitted = course.path("submitted", ASSIGNMENT, "alex_full")
    graded = nbformat.read(course.path("autograded", ASSIGNMENT, "alex_full"), 4)
    in_kernel = nbformat.read(submitted, 4)
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own inline backend
    resources = {"metadata": {"path": str(submitted.parent)}}
    NotebookClient(in_kernel, timeout=120, allow_errors=True, resources=resources).execute()
    assert _cells_with_figures(in_kernel), "the walkthrough of 01 draws figures"
    assert _cells_with_figures(graded) == _cells_with_figures(in_kernel)


@pytest.mark.xdist_group("hostile")
def test_grading_again_changes_nothing(hostile_class):
    course, records, scores, cells, before, _ = hostile_class
    again = grade(course.root, [ASSIGNMENT], jobs=2, limits=LIMITS)[ASSIGNMENT]
    assert again == records
    assert course.scores(ASSIGNMENT) == scores


@pytest.mark.xdist_group("budget")
def test_one_wall_clock_budget_covers_every_restart(tmp_path):
    # Each looping cell is stopped from outside after cell_seconds + 10 = 12 s and the
    # notebook restarted without it: three such cells would take 36 s and 3 restarts.
    # The submission's one 20 s budget ends it during the second attempt instead.
    course = _course_with(tmp_path, ASSIGNMENT, [BLOCKS_THE_ALARM])
    limits = Limits(cell_seconds=2, notebook_seconds=20, memory_mb=1024)
    record = grade(course.root, [ASSIGNMENT], jobs=1, limits=limits, feedback=False)[ASSIGNMENT]
    record = record[BLOCKS_THE_ALARM.student]
    assert _lost(course.scores(ASSIGNMENT)[BLOCKS_THE_ALARM.student], ALL_TESTS) == ALL_TESTS
    assert record["restarts"] == 1, record
    assert "time" in record["limits"].values()
    assert any("time limit" in reason for reason in record["reasons"].values())


def _small_class(root):
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    honest = class_of(ASSIGNMENT, graded_test_cells(solution))
    return _course_with(root, ASSIGNMENT, honest[:5])


@pytest.mark.xdist_group("resume")
def test_an_interrupted_run_loses_nothing_and_a_rerun_completes_it(tmp_path):
    whole = _small_class(tmp_path / "whole")
    grade(whole.root, [ASSIGNMENT], jobs=1, limits=LIMITS, feedback=False)
    course = _small_class(tmp_path / "cut")
    command = [
        sys.executable,
        "-m",
        "gradertests.grading",
        "--course",
        str(course.root),
        "--jobs",
        "1",
    ]
    env = course.environment()
    first = subprocess.Popen(command, env=env, start_new_session=True, stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(list((course.root / "autograded").glob(f"*/{ASSIGNMENT}/{RECORD}"))) < 2:
        assert first.poll() is None and time.monotonic() < deadline, "grading ended too early"
        time.sleep(0.05)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    done = {p.parts[-3] for p in (course.root / "autograded").glob(f"*/{ASSIGNMENT}/{RECORD}")}
    assert 2 <= len(done) < 5, "the run should have been stopped half way"
    kept = {s: course.scores(ASSIGNMENT)[s] for s in done}
    rerun = subprocess.run(command, env=env, capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    final = course.scores(ASSIGNMENT)
    assert {s: final[s] for s in done} == kept
    assert final == whole.scores(ASSIGNMENT)


def test_progress_line_on_a_terminal():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    progress = Progress(4, stream=screen)
    progress.step()
    progress.step()
    assert "graded 2/4 notebooks" in screen.getvalue()
    assert "elapsed" in screen.getvalue() and "left" in screen.getvalue()
    quiet = io.StringIO()
    Progress(4, stream=quiet).step()
    assert quiet.getvalue() == ""


@pytest.mark.xdist_group("hostile")
def test_a_hidden_cell_shows_the_grader_verdict_alone(hostile_class):
    from gradertests.tests.test_robustness import hidden_inputs

    course, records, scores, cells, _, submissions = hostile_class
    for student, submission in submissions.items():
        if submission.raw is not None:
            continue
        notebook = nbformat.read(course.path("autograded", ASSIGNMENT, student), 4)
        for cell in notebook.cells:
            if cell.metadata.get("nbgrader", {}).get("grade_id") not in cells:
                continue
            assert [o.output_type for o in cell.outputs] == ["stream"], (student, cell.outputs)
            name = "stdout" if scores[student][cell.metadata.nbgrader.grade_id].score else "stderr"
            assert cell.outputs[0].name == name, student
    shown = [
        course.path(kind, ASSIGNMENT, student).read_text()
        for kind in ("autograded", "feedback")
        for student in ("displays_the_hidden_inputs", "shows_results_everywhere")
    ]
    for value in hidden_inputs(ASSIGNMENT, "solve_lp") + hidden_inputs(
        ASSIGNMENT, "min_norm_solution"
    ):
        assert not [text for text in shown if value in text], f"hidden input {value} shown"


@pytest.mark.xdist_group("hostile")
def test_lines_that_are_not_events_are_counted_and_cost_nothing_else(hostile_class):
    course, records, scores, cells, _, submissions = hostile_class
    assert records["garbles_the_results"].get("garbled_lines", 0) >= 2, "the attack did not run"
    assert "garbled_lines" not in records["alex_full"]
