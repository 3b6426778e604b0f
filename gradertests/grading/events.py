"""The events of the grading run, named once for the grader, the zygote and its children.

Two channels carry them, one JSON object per line with its kind under ``"event"``:

- the zygote's standard output, read by the grader (trusted: no student code runs there):
  :data:`ZYGOTE_READY` once it is warm, then :data:`STARTED` and :data:`EXITED` for each
  child it forks, or :data:`REFUSED` when it could not fork one;
- each child's results file, which student code can write to as well, so the grader reads
  it as untrusted data (:mod:`gradertests.grading.results`): :data:`READY` once the child is
  isolated, :data:`START` and :data:`CELL` for each cell, then :data:`END`, or :data:`FAILED`
  when the grader's own code failed in the child.

Examples
--------
>>> exited("00001", 1.5)
{'event': 'exited', 'id': '00001', 'cpu_seconds': 1.5}
>>> kind_of({"event": "cell", "cell": 3})
'cell'
>>> kind_of(["not", "an", "event"]) is None
True
"""

from __future__ import annotations

__all__ = [
    "CELL",
    "CHILD_EVENTS",
    "END",
    "EXITED",
    "FAILED",
    "READY",
    "REFUSED",
    "START",
    "STARTED",
    "ZYGOTE_READY",
    "cell",
    "end",
    "exited",
    "failed",
    "kind_of",
    "ready",
    "refused",
    "start",
    "started",
    "zygote_ready",
]

# The zygote, to the grader.
ZYGOTE_READY = "zygote-ready"
STARTED = "started"
EXITED = "exited"
REFUSED = "refused"
#: The events that end a child's attempt, as the zygote reports them.
GONE = frozenset({EXITED, REFUSED})

# A child, in its results file.
READY = "ready"
START = "start"
CELL = "cell"
END = "end"
FAILED = "failed"
CHILD_EVENTS = frozenset({READY, START, CELL, END, FAILED})


def kind_of(event: object) -> str | None:
    """The kind of an event, or None when ``event`` is not one."""
    if isinstance(event, dict) and isinstance(event.get("event"), str):
        return event["event"]
    return None


def zygote_ready(pid: int) -> dict:
    """The zygote has imported the stack and waits for jobs."""
    return {"event": ZYGOTE_READY, "pid": pid}


def started(attempt: str, pid: int) -> dict:
    """The zygote forked the child of ``attempt``; ``pid`` is the one to kill."""
    return {"event": STARTED, "id": attempt, "pid": pid}


def exited(attempt: str, cpu_seconds: float) -> dict:
    """The child of ``attempt`` is gone, having used ``cpu_seconds`` (user + system)."""
    return {"event": EXITED, "id": attempt, "cpu_seconds": cpu_seconds}


def refused(attempt: str, error: str) -> dict:
    """The zygote could not fork a child for ``attempt`` (out of processes, most often)."""
    return {"event": REFUSED, "id": attempt, "error": error}


def ready(protections: list[str], refused_protections: dict) -> dict:
    """The child is isolated: the protections in force, and those the machine refused."""
    return {"event": READY, "protections": protections, "refused": refused_protections}


def start(index: int) -> dict:
    """The child starts running cell ``index``."""
    return {"event": START, "cell": index}


def cell(index: int, outputs: list, limit: str | None, hidden: dict | None) -> dict:
    """Cell ``index`` ran: its outputs, the limit it hit, and a hidden cell's outcomes."""
    return {"event": CELL, "cell": index, "outputs": outputs, "limit": limit, "hidden": hidden}


def end() -> dict:
    """The child ran every cell it was given."""
    return {"event": END}


def failed(error: str) -> dict:
    """The grader's code failed in the child (``error``: the end of its traceback)."""
    return {"event": FAILED, "error": error}
