"""The class report of an assignment: what staff look at first after a deadline.

``reports/<assignment>.html`` is one self-contained page (figures embedded as PNG):
the class's score per question drawn as a histogram, the most frequent failure
reasons per question, and the submissions that hit a limit or crashed the kernel.
"""

from __future__ import annotations

import base64
import html
import io
from collections import Counter
from pathlib import Path

from gradertests.course.layout import Course

__all__ = ["write_report"]


def _histogram(name: str, scores: list[float], max_score: float) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3.6, 2.4))
    bins = max(2, int(max_score * 2) + 1) if max_score else 2
    ax.hist(scores, bins=bins, range=(0, max_score or 1), color="tab:blue", edgecolor="white")
    ax.set(title=name, xlabel="points", ylabel="submissions")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80)
    plt.close(fig)
    data = base64.b64encode(buffer.getvalue()).decode()
    return (
        f'<img alt="score distribution of {html.escape(name)}" src="data:image/png;base64,{data}">'
    )


def write_report(course: Course, assignment: str, records: dict[str, dict]) -> Path:
    """Write ``reports/<assignment>.html`` from the gradebook and the grade records."""
    scores = course.scores(assignment)
    questions = sorted(
        {name for cells in scores.values() for name, s in cells.items() if s.max_score > 0}
    )
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>Class report: {html.escape(assignment)}</title>",
        "<style>body{font-family:sans-serif;margin:2em} td,th{padding:2px 8px;text-align:left}"
        " .q{display:inline-block;vertical-align:top;margin:0 2em 2em 0;max-width:30em}</style>",
        f"</head><body><h1>Class report: {html.escape(assignment)}</h1>",
        f"<p>{len(scores)} submissions graded.</p><h2>Questions</h2>",
    ]
    for question in questions:
        cells = [s[question] for s in scores.values() if question in s]
        max_score = max(c.max_score for c in cells)
        got = [c.score or 0.0 for c in cells]
        pending = sum(c.needs_manual_grade for c in cells)
        reasons = Counter(
            record.get("reasons", {}).get(question)
            for record in records.values()
            if record.get("reasons", {}).get(question)
        )
        parts.append(f"<div class='q'><h3>{html.escape(question)} ({max_score:g} points)</h3>")
        parts.append(_histogram(question, got, max_score))
        mean = sum(got) / len(got) if got else 0.0
        parts.append(
            f"<p>mean {mean:.2f} of {max_score:g}"
            + (f"; {pending} to grade by hand" if pending else "")
            + "</p>"
        )
        if reasons:
            parts.append("<p>Most frequent failure reasons:</p><ol>")
            parts += [f"<li>{html.escape(r)} ({n})</li>" for r, n in reasons.most_common(5)]
            parts.append("</ol>")
        parts.append("</div>")
    limited = [
        (student, record) for student, record in sorted(records.items()) if record.get("limits")
    ]
    parts.append("<h2>Submissions that hit a limit</h2>")
    if limited:
        parts.append("<table><tr><th>student</th><th>cell</th><th>limit</th></tr>")
        for student, record in limited:
            for cell, limit in sorted(record["limits"].items()):
                parts.append(
                    f"<tr><td>{html.escape(student)}</td><td>{html.escape(cell)}</td>"
                    f"<td>{html.escape(limit)}</td></tr>"
                )
        parts.append("</table>")
    else:
        parts.append("<p>None.</p>")
    parts.append("</body></html>")
    target = course.root / "reports" / f"{assignment}.html"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text("\n".join(parts))
    return target
