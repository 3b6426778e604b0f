"""The class report of an assignment: what staff look at first after a deadline.

``reports/<assignment>.html`` is one self-contained page: the class's score per question
drawn as a histogram (inline SVG, drawn by the template from :func:`histogram`), the most
frequent failure reasons per question, and the submissions that hit a limit or crashed
the kernel.
The page is the jinja2 template ``templates/class_report.html.j2`` (autoescaped);
this module only gathers what it shows.
"""

from __future__ import annotations

import functools
from collections import Counter
from pathlib import Path

from gradertests.course.layout import Course

__all__ = ["TEMPLATE", "histogram", "question_summaries", "write_report"]

#: The report's template, in the kit's templates folder.
TEMPLATE = "class_report.html.j2"
TEMPLATES = Path(__file__).parents[1] / "templates"
#: Failure reasons listed per question, most frequent first.
TOP_REASONS = 5


#: The size of a histogram, in CSS pixels, and the margins of its plot area.
WIDTH, HEIGHT, LEFT, RIGHT, TOP, BOTTOM = 288, 192, 48, 12, 28, 40


def histogram(scores: list[float], max_score: float) -> dict:
    """The scores of one question as a histogram the report's template draws (inline SVG).

    Half-point bins from 0 to ``max_score`` (numpy's, last bin closed), each bar placed
    in the plot area; ``ticks`` label the y axis with whole counts.

    Examples
    --------
    >>> drawn = histogram([0.0, 1.0, 1.0, 2.0], 2.0)
    >>> [bar["count"] for bar in drawn["bars"]], drawn["ticks"][-1]["count"]
    ([1, 0, 2, 0, 1], 2)
    >>> drawn["bars"][2]["label"]
    '2 submissions with 0.8 to 1.2 points'
    """
    import numpy as np

    bins = max(2, int(max_score * 2) + 1) if max_score else 2
    counts, edges = np.histogram(scores, bins=bins, range=(0, max_score or 1))
    top = max(1, int(counts.max()))
    width, height = WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM
    step = width / bins
    bars = [
        {
            "x": round(LEFT + i * step, 1),
            "width": round(step, 1),
            "y": round(TOP + height * (1 - count / top), 1),
            "height": round(height * count / top, 1),
            "count": int(count),
            "label": f"{count} submission{'s' if count != 1 else ''} with "
            f"{edges[i]:.2g} to {edges[i + 1]:.2g} points",
        }
        for i, count in enumerate(counts)
    ]
    ticks = [
        {"count": c, "y": round(TOP + height * (1 - c / top), 1)}
        for c in sorted({0, top // 2, top})
    ]
    edges_drawn = [{"x": round(LEFT + i * step, 1), "value": f"{e:g}"} for i, e in enumerate(edges)]
    every = max(1, len(edges_drawn) // 6)  # at most about six labels on the x axis
    return {
        "bars": bars,
        "ticks": ticks,
        "edges": edges_drawn[::every],
        "size": {
            "width": WIDTH,
            "height": HEIGHT,
            "left": LEFT,
            "right": WIDTH - RIGHT,
            "top": TOP,
            "bottom": HEIGHT - BOTTOM,
        },
    }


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
        question["histogram"] = histogram(question["scores"], question["max_score"])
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
