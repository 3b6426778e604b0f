"""The course's configuration: nbgrader's settings and the kit's, read from a course's own file.

Each test copies this repository's ``nbgrader_config.py`` into a course folder of its own and
changes it the way a TA would, by editing or adding a line.
"""

from __future__ import annotations

import re
import shutil
from datetime import datetime
from pathlib import Path

import pytest
from nbgrader.api import Gradebook

from gradertests.course.config import (
    course_settings,
    exchange_root,
    gradebook_url,
    load_config,
)
from gradertests.course.layout import REPO_ROOT, Course, present_assignments
from gradertests.course.publish import PublishRefused, check_publishable
from gradertests.grading.seeds import SECRET_VARIABLE, course_secret

CONFIG = "nbgrader_config.py"


def _course(root: Path, *lines: str, replace: tuple[str, str] | None = None) -> Path:
    """A course folder with this repository's config, one text replaced and lines added."""
    root.mkdir(parents=True, exist_ok=True)
    text = (REPO_ROOT / CONFIG).read_text()
    if replace is not None:
        old, new = replace
        assert text.count(old) == 1, f"{old!r} is not once in {CONFIG}"
        text = text.replace(old, new)
    (root / CONFIG).write_text("\n".join([text, *lines, ""]))
    return root


@pytest.fixture(autouse=True)
def _no_overrides(monkeypatch):
    """The developer's own environment does not reach the course's config."""
    monkeypatch.delenv("GRASPKIT_EXCHANGE", raising=False)
    monkeypatch.delenv(SECRET_VARIABLE, raising=False)


def test_a_db_url_in_the_config_is_the_gradebook_the_kit_uses(tmp_path, monkeypatch):
    plain = _course(tmp_path / "plain")
    assert gradebook_url(load_config(plain), plain) == f"sqlite:///{plain}/gradebook.db"

    url = f"sqlite:///{tmp_path / 'elsewhere' / 'grades.db'}"
    (tmp_path / "elsewhere").mkdir()
    root = _course(tmp_path / "course", f"c.CourseDirectory.db_url = {url!r}")
    assert gradebook_url(load_config(root), root) == url

    # a gradebook there, with one submission in it (nbgrader creates it with this venv's alembic)
    monkeypatch.setenv("PATH", Course(root).environment()["PATH"])
    with Gradebook(url) as gradebook:
        gradebook.add_assignment("a1")
        gradebook.add_notebook("a1", "a1")
        gradebook.add_grade_cell("q1", "a1", "a1", max_score=2.0, cell_type="code")
        gradebook.add_student("alex")
        gradebook.add_submission("a1", "alex")
    scores = Course(root).scores("a1")
    assert list(scores) == ["alex"] and scores["alex"]["q1"].max_score == 2.0
    assert not (root / "gradebook.db").exists()


def test_a_scratch_course_keeps_its_own_gradebook_whatever_db_url_its_source_names(tmp_path):
    url = f"sqlite:///{tmp_path / 'real' / 'grades.db'}"
    source = _course(tmp_path / "course", f"c.CourseDirectory.db_url = {url!r}")
    scratch = Course.create(tmp_path / "scratch", source=source).root
    assert gradebook_url(load_config(source), source) == url
    assert gradebook_url(load_config(scratch), scratch) == f"sqlite:///{scratch}/gradebook.db"
    assert course_settings(scratch).due == course_settings(source).due


def test_the_kit_settings_are_read_from_the_course_with_a_changed_value(tmp_path):
    repository = course_settings(REPO_ROOT)
    assert repository.due["03_grasp_map"] == "2027-03-05 23:59:00 UTC"
    root = _course(
        tmp_path / "course",
        'c.GraspkitCourse.assignments.remove("06_grasp_quality")',
        replace=('"03_grasp_map": "2027-03-05 23:59:00 UTC"', '"03_grasp_map": "2027-02-26 12:00"'),
    )
    settings = course_settings(root)
    assert settings.due["03_grasp_map"] == "2027-02-26 12:00"
    assert settings.assignments == repository.assignments[:-1]
    assert settings.gives_away == repository.gives_away
    assert course_settings(REPO_ROOT).due == repository.due, "the repository's own is unchanged"


@pytest.mark.skipif(
    not {"03_grasp_map", "04_friction_cones", "05_contact_forces"} <= set(present_assignments()),
    reason="assignments 03, 04 and 05 are not all present",
)
def test_publish_follows_the_due_dates_and_assignments_of_the_course_it_publishes(tmp_path):
    root = _course(
        tmp_path / "course",
        'c.GraspkitCourse.due["03_grasp_map"] = "2027-03-01 00:00:00 UTC"',
        'c.GraspkitCourse.due["04_friction_cones"] = "2027-03-01 00:00:00 UTC"',
        'c.GraspkitCourse.assignments.remove("06_grasp_quality")',
    )
    shutil.copytree(
        REPO_ROOT / "notebooks" / "05_contact_forces", root / "notebooks" / "05_contact_forces"
    )
    for assignment in ("03_grasp_map", "04_friction_cones", "05_contact_forces"):
        shutil.copytree(REPO_ROOT / "solutions" / assignment, root / "solutions" / assignment)
    with pytest.raises(PublishRefused, match="open until"):
        check_publishable("05_contact_forces", datetime(2027, 3, 10))  # the repository's dates
    check_publishable("05_contact_forces", datetime(2027, 3, 10), root)
    with pytest.raises(PublishRefused, match=r"not in c\.GraspkitCourse\.assignments"):
        check_publishable("06_grasp_quality", datetime(2027, 5, 1), root)


def test_the_exchange_is_nbgraders_exchange_root_and_the_variable_overrides_it(
    tmp_path, monkeypatch
):
    root = _course(tmp_path / "course")
    assert exchange_root(load_config(root)) == root / "exchange"
    monkeypatch.setenv("GRASPKIT_EXCHANGE", str(tmp_path / "shared"))
    other = _course(tmp_path / "other")
    assert exchange_root(load_config(other)) == tmp_path / "shared"


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (
            'c.GraspkitCourse.due = ["2027-02-05 23:59:00 UTC"]',
            r"'due' trait of a GraspkitCourse instance expected a dict, not the list",
        ),
        (
            'c.GraspkitCourse.assignments = ["01_convex_optimization", 2]',
            r"'assignments' trait of a GraspkitCourse .* expected a unicode string, not the int 2",
        ),
        (
            'c.GraspkitCourse.gives_away = {"05_contact_forces": "03_grasp_map"}',
            r"'gives_away' trait of a GraspkitCourse instance must be a list",
        ),
        (
            'c.GraspkitCourse.due["02_wrenches"] = "the week after 01"',
            r"c\.GraspkitCourse\.due: the due date of 02_wrenches is not a date",
        ),
        (
            'c.GraspkitCourse.assigments = ["01_convex_optimization"]',
            r"c\.GraspkitCourse\.assigments is not a setting .* c\.GraspkitCourse\.assignments\?",
        ),
    ],
    ids=[
        "due-not-a-dict",
        "assignment-not-a-string",
        "gives-away-not-a-list",
        "not-a-date",
        "misspelled",
    ],
)
def test_a_setting_of_a_wrong_type_or_name_is_refused_naming_it(tmp_path, line, message):
    root = _course(tmp_path / "course", line)
    with pytest.raises(ValueError, match=rf"{re.escape(str(root / CONFIG))}: .*{message}"):
        course_settings(root)


def test_the_secret_file_of_the_config_and_the_variable_that_overrides_it(tmp_path, monkeypatch):
    (tmp_path / "secret").write_text("the config's secret\n")
    (tmp_path / "other").write_text("the variable's secret\n")
    assert course_secret(load_config(_course(tmp_path / "plain"))) is None
    root = _course(
        tmp_path / "course", f"c.GraspkitGrade.secret_file = {str(tmp_path / 'secret')!r}"
    )
    assert course_secret(load_config(root)) == b"the config's secret"
    monkeypatch.setenv(SECRET_VARIABLE, str(tmp_path / "other"))
    assert course_secret(load_config(root)) == b"the variable's secret"
    monkeypatch.delenv(SECRET_VARIABLE)
    typo = _course(tmp_path / "typo", f"c.GraspkitGrade.secretfile = {str(tmp_path / 'secret')!r}")
    with pytest.raises(ValueError, match=r"did you mean c\.GraspkitGrade\.secret_file\?"):
        course_secret(load_config(typo))


def test_the_repository_config_dates_every_assignment_and_gives_away_only_earlier_ones():
    settings = course_settings(REPO_ROOT)
    assert set(settings.due) == set(settings.assignments), "a due date per listed assignment"
    order = {assignment: index for index, assignment in enumerate(settings.assignments)}
    for assignment, given in settings.gives_away.items():
        assert all(order[other] < order[assignment] for other in given), assignment


def test_the_venv_holds_nothing_unneeded_txt_removes():
    import importlib.metadata
    import subprocess
    import sys

    names = [
        line.strip()
        for line in (REPO_ROOT / "unneeded.txt").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    assert names
    for name in names:
        with pytest.raises(importlib.metadata.PackageNotFoundError):
            importlib.metadata.distribution(name)
    done = subprocess.run(
        [sys.executable, "-c", "import sys, nbformat; print(sorted(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "rfc3987_syntax" not in done.stdout
