"""The class report of an assignment: what staff look at first after a deadline.

``reports/<assignment>.html`` is one self-contained page (figures embedded as PNG):
the class's score per question drawn as a histogram, the most frequent failure
reasons per question, and the submissions that hit a limit or crashed the kernel.
The page is the jinja2 template ``templates/class_report.html.j2`` (autoescaped);
this module only gathers what it shows.
"""

from __future__ import annotations

import base64
import functools
import io
from collections import Counter
from pathlib import Path

from gradertests.course.layout import Course

__all__ = ["TEMPLATE", "question_summaries", "write_report"]

#: The report's template, in the kit's templates folder.
TEMPLATE = "class_report.html.j2"
TEMPLATES = Path(__file__).parents[1] / "templates"
#: Failure reasons listed per question, most frequent first.
TOP_REASONS = 5


def _histogram(name: str, scores: list[float], max_score: float) -> str:
    """The scores of one question drawn as a histogram: a base64 PNG.

    Drawn on a bare ``Figure`` with a fixed layout: no pyplot state, no layout solver,
    which made the report a noticeable part of a run's fixed cost.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.6, 2.4))
    fig.subplots_adjust(left=0.2, right=0.95, bottom=0.22, top=0.86)
    ax = fig.add_subplot()
    bins = max(2, int(max_score * 2) + 1) if max_score else 2
    ax.hist(scores, bins=bins, range=(0, max_score or 1), color="tab:blue", edgecolor="white")
    ax.set(title=name, xlabel="points", ylabel="submissions")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80)
    return base64.b64encode(buffer.getvalue()).decode()


def question_summaries(scores: dict, records: dict[str, dict]) -> list[dict]:
    """One summary per question with points: scores, mean, hand grades due, top reasons.

    Examples
    --------
    >>> from gradertests.course.layout import CellScore
    >>> scores = {"a": {"q": CellScore(1.0, 2.0, False)}, "b": {"q": CellScore(0.0, 2.0, True)}}
    >>> records = {"a": {}, "b": {"reasons": {"q": "q: wrong sign."}}}
    >>> (summary,) = question_summaries(scores, records)
    >>> summary["mean"], summary["pending"], summary["reasons"]
    (0.5, 1, [('q: wrong sign.', 1)])
    """
    names = sorted({n for cells in scores.values() for n, s in cells.items() if s.max_score > 0})
    summaries = []
    for name in names:
        cells = [s[name] for s in scores.values() if name in s]
        got = [c.score or 0.0 for c in cells]
        reasons = Counter(
            r.get("reasons", {})[name] for r in records.values() if r.get("reasons", {}).get(name)
        )
        summaries.append(
            {
                "name": name,
                "max_score": max(c.max_score for c in cells),
                "scores": got,
                "mean": sum(got) / len(got) if got else 0.0,
                "pending": sum(c.needs_manual_grade for c in cells),
                "reasons": reasons.most_common(TOP_REASONS),
            }
        )
    return summaries


@functools.cache
def _template():
    import jinja2

    environment = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True, keep_trailing_newline=True
    )
    return environment.get_template(TEMPLATE)


def write_report(course: Course, assignment: str, records: dict[str, dict]) -> Path:
    """Write ``reports/<assignment>.html`` from the gradebook and the grade records."""
    scores = course.scores(assignment)
    questions = question_summaries(scores, records)
    for question in questions:
        question["histogram"] = _histogram(
            question["name"], question["scores"], question["max_score"]
        )
    limited = [
        (student, cell, limit)
        for student, record in sorted(records.items())
        for cell, limit in sorted(record.get("limits", {}).items())
    ]
    page = _template().render(
        assignment=assignment, submissions=len(scores), questions=questions, limited=limited
    )
    target = course.root / "reports" / f"{assignment}.html"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(page, encoding="utf-8")
    return target
