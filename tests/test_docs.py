"""The written conventions: the pages the library points to exist; the handout table is there."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONVENTIONS = ROOT / "docs" / "conventions.md"


def _section(text: str, title: str) -> str:
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end != -1 else None]


def test_library_docstrings_point_to_pages_that_exist():
    pointers = {}
    for module in (ROOT / "lib" / "graspkit").rglob("*.py"):
        text = module.read_text()
        assert "CONVENTIONS.md" not in text, f"{module.name} points to CONVENTIONS.md"
        for page in re.findall(r"``(docs/[\w./-]+\.md)``", text):
            pointers.setdefault(page, []).append(module.name)
    assert "docs/conventions.md" in pointers
    missing = {page: names for page, names in pointers.items() if not (ROOT / page).exists()}
    assert not missing, f"docstrings point to pages that do not exist: {missing}"


def test_conventions_translate_every_overloaded_or_different_handout_term():
    table = _section(CONVENTIONS.read_text(), "The handout in the kit's notation")
    handout_column = [row.split("|")[1] for row in table.splitlines() if row.startswith("| ")]
    terms = [
        "world frame",
        "center of mass",
        "f3 > 0",
        "f_0",
        "circumscribed",
        '"inside"',
        "b^T x",
        "`e`",
        "`F`",
        "`n`",
        "`k`",
        "hat(p_oc)",
    ]
    missing = [term for term in terms if not any(term in cell for cell in handout_column)]
    assert not missing, f"no row of the handout table for {missing}"


def test_conventions_state_the_arrow_convention():
    figures = " ".join(_section(CONVENTIONS.read_text(), "Figures").split())
    assert "Force arrows start at the point of application" in figures
    assert "point along the force applied **to the object**" in figures
