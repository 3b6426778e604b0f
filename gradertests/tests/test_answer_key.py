"""The search for the answer key finds every kind of leak, and nothing in a clean tree."""

from __future__ import annotations

import shutil
from pathlib import Path

import nbformat

from gradertests.course.layout import REPO_ROOT, notebook_path
from gradertests.tests.answer_key import answer_lines, key_files, leaks, record_digest

ONE = "01_convex_optimization"


def _plant_wheel(site: Path, distribution: str, files: dict[str, str], record: dict) -> None:
    """Files as a wheel of ``distribution`` installs them; ``record`` overrides RECORD's text."""
    rows = []
    for name, text in files.items():
        (site / name).parent.mkdir(parents=True, exist_ok=True)
        (site / name).write_text(text)
        shipped = record.get(name, text).encode()
        made_by_pip = name.endswith(".pyc")  # listed without a hash
        rows.append(f"{name},{'' if made_by_pip else record_digest(shipped)},{len(shipped)}")
    info = site / f"{distribution}-1.0.dist-info"
    info.mkdir()
    (info / "RECORD").write_text("\n".join(rows) + "\n")


def test_the_search_finds_every_kind_of_leak(tmp_path):
    lines, keys = answer_lines(), key_files()
    assert len(lines) > 100, "too few answer lines to search for"
    one = sorted(lines)[len(lines) // 2]
    planted = tmp_path / "env"
    site = planted / "lib" / "python3.11" / "site-packages"
    (planted / "lib" / "gradertests").mkdir(parents=True)
    (planted / "answer.py").write_text(f"def f():\n        {one}\n")
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(f"    {one}\n")])
    nbformat.write(notebook, planted / "copy.ipynb")
    (planted / "notes.txt").write_text("### BEGIN HIDDEN TESTS\n")
    shutil.copy(REPO_ROOT / "gradertests" / "harness.py", planted / "renamed.py")
    line = f"    {one}\n"
    _plant_wheel(
        site,
        "fake",
        {"fake/shipped.py": line, "fake/changed.py": line},
        {"fake/changed.py": "pass\n"},
    )
    _plant_wheel(site, "graspkit", {"graspkit/mine.py": line}, {})
    marker, pyc = "M = '### BEGIN SOLUTION'\n", "__pycache__/m.cpython-311.pyc"
    _plant_wheel(site, "other", {"other/doc.md": "### BEGIN SOLUTION\n"}, {})
    _plant_wheel(site, "plain", {"plain/m.py": "M = 1\n", f"plain/{pyc}": marker}, {})
    found = "\n".join(leaks(planted, lines, keys))
    for expected in (
        "a folder",
        "answer.py holds the answer line",
        "copy.ipynb holds the answer",
        "notes.txt holds nbgrader's solution markers",
        "renamed.py is gradertests/harness.py",
        "changed.py holds the answer line",  # RECORD says it was shipped otherwise
        "mine.py holds the answer line",  # graspkit's own files are never passed over
        "doc.md holds nbgrader's solution markers",  # only nbgrader's may name them
        "m.cpython-311.pyc holds nbgrader's solution markers",  # not nbgrader's
    ):
        assert expected in found, found
    assert "shipped.py" not in found, found

    clean = tmp_path / "clean"
    site = clean / "lib" / "python3.11" / "site-packages"
    (clean / "fine.py").parent.mkdir(parents=True)
    (clean / "fine.py").write_text("import numpy as np\nx = np.zeros(3)  # an ordinary line\n")
    nbformat.write(nbformat.read(notebook_path(REPO_ROOT / "notebooks", ONE), 4), clean / "r.ipynb")
    files = {"nbgrader/docs.md": "### BEGIN SOLUTION\n", "nbgrader/m.py": marker}
    _plant_wheel(site, "nbgrader", {**files, f"nbgrader/{pyc}": marker}, {})
    assert leaks(clean, lines, keys) == []
