"""The kit's faster stand-ins for nbgrader steps decide as nbgrader's own do.

``CheckCellMetadataOnce`` (schema checked once) accepts and rejects the same notebooks
as nbgrader's ``CheckCellMetadata``; the shared gradebook of ``make grade`` is one
gradebook inside a run and none outside it. Whole-class equality of the gradebook
(scores, hand-grading flags) is test_class_grading's and test_feedback's.
"""

from __future__ import annotations

import copy
import datetime
import os
import sys

import nbformat
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from nbgrader.nbgraderformat import ValidationError
from nbgrader.preprocessors import CheckCellMetadata

from gradertests.course.layout import REPO_ROOT
from gradertests.grading.gradebook_steps import notebook_session, shared_gradebook
from gradertests.grading.preprocessors import CheckCellMetadataOnce

SOURCE = REPO_ROOT / "solutions" / "01_convex_optimization" / "01_convex_optimization.ipynb"


def _graded_cell(notebook):
    return next(c for c in notebook.cells if c.metadata.get("nbgrader", {}).get("grade"))


def _points_not_a_number(notebook):
    _graded_cell(notebook).metadata.nbgrader["points"] = "three"


def _no_points(notebook):
    del _graded_cell(notebook).metadata.nbgrader["points"]


def _old_schema(notebook):
    _graded_cell(notebook).metadata.nbgrader["schema_version"] = 1


def _nothing(notebook):
    pass


@pytest.mark.parametrize("damage", [_nothing, _points_not_a_number, _no_points, _old_schema])
def test_check_cell_metadata_once_decides_as_nbgrader(damage):
    notebook = nbformat.read(SOURCE, as_version=4)
    damage(notebook)
    verdicts = []
    for step in (CheckCellMetadata(), CheckCellMetadataOnce()):
        try:
            step(copy.deepcopy(notebook), {})
            verdicts.append("valid")
        except ValidationError as error:
            verdicts.append(str(error))
        except Exception as error:  # nbgrader's schema-version errors
            verdicts.append(type(error).__name__)
    assert verdicts[0] == verdicts[1]
    assert (verdicts[0] == "valid") == (damage is _nothing)


_ODD = st.one_of(
    st.none(),
    st.integers(-2, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(alphabet="ab_-1 \n$", max_size=34),
    st.lists(st.integers(), max_size=2),
)
#: Well-formed values of each key of nbgrader's cell metadata (schema version 3).
_WELL_FORMED = {
    "grade": st.booleans(),
    "locked": st.booleans(),
    "solution": st.booleans(),
    "task": st.booleans(),
    "grade_id": st.sampled_from(["q1", "test_solve_lp", "a-b"]),
    "points": st.sampled_from([0, 1, 2.5]),
    "checksum": st.just("0123456789abcdef" * 2),
    "cell_type": st.sampled_from(["code", "markdown", "raw"]),
}


@st.composite
def _metadata(draw) -> dict:
    """Cell metadata that is mostly well formed: present keys, then a few values gone wrong."""
    optional = draw(
        st.sets(st.sampled_from(["task", "grade_id", "points", "checksum", "cell_type"]))
    )
    keys = ["grade", "locked", "solution", *sorted(optional)]
    meta = {"schema_version": 3} | {key: draw(_WELL_FORMED[key]) for key in keys}
    for key in draw(st.lists(st.sampled_from([*meta, "extra"]), max_size=2)):
        if draw(st.booleans()):
            meta[key] = draw(_ODD | st.booleans())
        else:
            meta.pop(key, None)
    return meta


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(meta=_metadata(), cell_type=st.sampled_from(["code", "markdown"]))
def test_the_fast_metadata_check_decides_as_nbgraders_on_any_metadata(meta, cell_type):
    cell = (nbformat.v4.new_code_cell if cell_type == "code" else nbformat.v4.new_markdown_cell)()
    cell.metadata["nbgrader"] = meta
    notebook = nbformat.v4.new_notebook(cells=[cell])
    verdicts = []
    for step in (CheckCellMetadata(), CheckCellMetadataOnce()):
        checked = copy.deepcopy(notebook)
        try:
            step(checked, {})
            verdicts.append("valid")
        except ValidationError as error:
            verdicts.append(str(error))
        except Exception as error:  # nbgrader's schema-version errors
            verdicts.append(type(error).__name__)
        assert checked == notebook, "the check changed the notebook"
    assert verdicts[0] == verdicts[1]
    note(verdicts[0])


def test_one_gradebook_inside_a_run_and_none_kept_outside(tmp_path, monkeypatch):
    bin_dir = os.path.dirname(sys.executable)  # a new gradebook runs `alembic`
    monkeypatch.setenv("PATH", bin_dir + os.pathsep + os.environ.get("PATH", ""))
    url = f"sqlite:///{tmp_path / 'gradebook.db'}"
    with shared_gradebook(url) as run:
        with notebook_session(url) as first, notebook_session(url) as second:
            assert first is run and second is run
        with shared_gradebook(url) as nested:
            assert nested is run
    with notebook_session(url) as outside:
        assert outside is not run
    with notebook_session(url) as again:
        assert again is not outside


def _late_course(path, monkeypatch) -> str:
    """A gradebook with one submission a day late, its one graded cell scored 2 of 3."""
    from nbgrader.api import Gradebook

    bin_dir = os.path.dirname(sys.executable)  # a new gradebook runs `alembic`
    monkeypatch.setenv("PATH", bin_dir + os.pathsep + os.environ.get("PATH", ""))
    url = f"sqlite:///{path}"
    with Gradebook(url) as gradebook:
        gradebook.add_assignment("a", duedate=datetime.datetime(2027, 1, 1))
        gradebook.add_notebook("a", "a")
        gradebook.add_grade_cell("q", "a", "a", max_score=3, cell_type="code")
        gradebook.add_student("s")
        gradebook.add_submission("a", "s", timestamp=datetime.datetime(2027, 1, 2))
        grade = gradebook.find_grade("q", "a", "a", "s")
        grade.auto_score = 2
        gradebook.db.commit()
    return url


@pytest.mark.parametrize("method", ["none", "zero"])
def test_late_penalties_as_nbgrader_assigns_them(tmp_path, monkeypatch, method):
    from nbgrader.api import Gradebook
    from nbgrader.preprocessors import AssignLatePenalties as Nbgrader
    from traitlets.config import Config

    from gradertests.grading.gradebook_steps import AssignLatePenalties as Shared

    config = Config()
    config.LateSubmissionPlugin.penalty_method = method
    penalties = []
    for name, step in (("nbgrader", Nbgrader), ("shared", Shared)):
        url = _late_course(tmp_path / f"{name}.db", monkeypatch)
        resources = {"nbgrader": {"notebook": "a", "assignment": "a", "student": "s"}}
        resources["nbgrader"]["db_url"] = url
        with shared_gradebook(url):
            step(config=config)(nbformat.v4.new_notebook(), resources)
        with Gradebook(url) as gradebook:
            penalties.append(
                gradebook.find_submission_notebook("a", "a", "s").late_submission_penalty
            )
    assert penalties[0] == penalties[1] == {"none": None, "zero": 2.0}[method]


def _failed_notebook() -> nbformat.NotebookNode:
    """A notebook whose one graded cell ``q`` (3 points) raised an error: it scores 0."""
    cell = nbformat.v4.new_code_cell("check()")
    cell.metadata["nbgrader"] = {
        "grade": True,
        "solution": False,
        "locked": True,
        "grade_id": "q",
        "points": 3,
        "schema_version": 3,
    }
    cell.outputs = [nbformat.v4.new_output("error", ename="E", evalue="", traceback=[])]
    return nbformat.v4.new_notebook(cells=[cell])


def _fails_after_saving(step):
    """``step``'s cell by cell work, failing once the cell's score is saved."""
    save = step.preprocess_cell

    def cell_then_fail(cell, resources, index):
        save(cell, resources, index)
        raise ZeroDivisionError

    return cell_then_fail


@pytest.mark.parametrize("fails", [False, True])
def test_a_notebooks_scores_are_saved_as_nbgrader_saves_them_or_not_at_all(
    tmp_path, monkeypatch, fails
):
    from nbgrader.api import Gradebook
    from nbgrader.preprocessors import SaveAutoGrades as Nbgrader

    from gradertests.grading.gradebook_steps import SaveAutoGrades as Shared

    saved = {}
    for name, step in (("nbgrader", Nbgrader), ("shared", Shared)):
        url = _late_course(tmp_path / f"{name}.db", monkeypatch)
        resources = {"nbgrader": {"notebook": "a", "assignment": "a", "student": "s"}}
        resources["nbgrader"]["db_url"] = url
        saving = step()
        if fails and name == "shared":  # saving fails once the cell's score is written
            saving.preprocess_cell = _fails_after_saving(saving)
        with shared_gradebook(url):
            try:
                saving(_failed_notebook(), resources)
            except ZeroDivisionError:
                pass
        with Gradebook(url) as gradebook:  # another connection: what was committed
            grade = gradebook.find_grade("q", "a", "a", "s")
            saved[name] = (grade.auto_score, grade.needs_manual_grade)
    assert saved["nbgrader"] == (0, False)
    untouched = (2, True)  # as _late_course left it: 2 points, not yet reviewed
    assert saved["shared"] == (untouched if fails else saved["nbgrader"])
