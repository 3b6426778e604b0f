"""What a sandbox child writes back, read as the untrusted data it is.

Student code runs in the child and can write anything to the results file the child
holds open, print anything, and return values built to break or stall whoever reads
them. So every line is checked against the shape of an event, every output against
nbformat's schema, every text made writable, and a hidden cell's outcomes are decoded
and judged in a forked worker that is killed after :data:`JUDGE_SECONDS`. Whatever
fails costs the student the cells concerned, never the grader or the class.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import select
import signal
import time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import nbformat
import nbformat.validator

from gradertests.grading import events, judge_worker
from gradertests.harness import Verdict, judge, outcome_from_wire

__all__ = [
    "LIMIT_REASONS",
    "JUDGE_SECONDS",
    "writable",
    "event_from_line",
    "output_from_child",
    "outputs_from_child",
    "verdict_of_result",
    "bounded",
    "bounded_data",
    "judge_all",
]

LIMIT_REASONS = {
    "time": "ran past the time limit",
    "memory": "ran out of memory (hit the memory limit)",
    "output": "printed more than the output limit",
}
LIMITS = frozenset(LIMIT_REASONS)

#: Seconds the grading process spends at most on reading and judging one hidden cell's
#: results (the work is done in a forked worker that is killed at the limit).
JUDGE_SECONDS = 30.0


def verdict_of_result(hidden, result: dict) -> Verdict:
    """Read a hidden cell's outcomes (written by student code) and judge them.

    ``hidden`` is a :class:`gradertests.grading.hidden.HiddenCell`: its check and cases.
    """
    name = hidden.check.function
    try:
        outcomes = [outcome_from_wire(o) for o in result["outcomes"]]
    except Exception:  # anything that is not what the child writes: the student's loss
        return Verdict(False, f"{name}: returned results that could not be read.", 0)
    return judge(hidden.check, hidden.cases, outcomes)


def bounded(work: Callable[[], Verdict], seconds: float) -> Verdict | None:
    """Run ``work()`` (a verdict) in a forked worker; ``None`` if it fails or runs too long.

    Decoding and judging read data that student code wrote; a value that takes minutes
    to rebuild or to judge (an exact power with millions of digits, a huge problem to
    re-solve) must not stall the class, and C code cannot be interrupted by a signal,
    so the worker is a process that can be killed.
    """
    data = bounded_data(lambda: asdict(work()), seconds)
    try:
        return Verdict(**data)
    except TypeError:
        return None


def _verdicts(pairs: list[tuple]) -> list[dict]:
    return [asdict(verdict_of_result(hidden, result)) for hidden, result in pairs]


def judge_all(pairs: list[tuple], seconds: float = JUDGE_SECONDS) -> list[Verdict | None]:
    """The verdicts of ``(hidden, result)`` pairs (a notebook's), judged in one worker.

    The worker is the run's (:func:`gradertests.grading.judge_worker.judge_worker`); outside
    a run, or for checks that do not pickle (a judge patched with a lambda), one forked for
    these pairs. When it fails or runs past ``seconds`` per pair, each pair is judged again
    in a worker of its own, so one result built to stall the judge costs only its own cell.
    """
    if not pairs:
        return []
    worker, limit = judge_worker.current(), seconds * len(pairs)
    try:
        data = worker.run(_verdicts, pairs, limit) if worker else None
    except TypeError:  # work the worker cannot be sent
        worker = None
    if worker is None:
        data = bounded_data(lambda: _verdicts(pairs), limit)
    if isinstance(data, list) and len(data) == len(pairs):
        with contextlib.suppress(TypeError):
            return [Verdict(**item) for item in data]
    return [bounded(lambda h=h, r=r: verdict_of_result(h, r), seconds) for h, r in pairs]


def bounded_data(work: Callable[[], Any], seconds: float) -> Any | None:
    """Run ``work()`` (JSON data) in a forked worker; ``None`` if it fails or runs too long."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the worker: compute, write, leave without running any cleanup
        os.close(read)
        try:
            payload = json.dumps(work()).encode()
            while payload:
                payload = payload[os.write(write, payload) :]
        finally:
            os._exit(0)
    os.close(write)
    chunks = _read_until(read, pid, seconds)
    try:
        return json.loads(b"".join(chunks)) if chunks else None
    except ValueError:
        return None


def _read_until(read: int, pid: int, seconds: float) -> list[bytes]:
    """What the worker writes before it closes its end; nothing if it runs past ``seconds``."""
    chunks, deadline = [], time.monotonic() + seconds
    try:
        while (left := deadline - time.monotonic()) > 0:
            if not select.select([read], [], [], left)[0]:
                continue
            chunk = os.read(read, 1 << 16)
            if not chunk:
                return chunks
            chunks.append(chunk)
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
        return []
    finally:
        os.close(read)
        os.waitpid(pid, 0)


def writable(data: Any) -> Any:
    """JSON data that can be written as UTF-8, with every lone surrogate turned into ``?``.

    JSON may escape half a surrogate pair; Python reads it as a str that no UTF-8 file
    can hold, so one such character in a student's output would stop the notebook's
    writing (and, before, the run).
    """
    text = json.dumps(data, ensure_ascii=False)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return json.loads(text.encode("utf-8", errors="replace"))
    return data


#: A JSON escape of half a surrogate pair (``\\uD800`` to ``\\uDFFF``), in either case.
SURROGATE_ESCAPE = re.compile(rb"\\u[dD][89a-fA-F]")


def _surrogate_free(line: bytes) -> bool:
    r"""Whether no string read from ``line`` can hold a lone surrogate (most lines: quick).

    Only strict UTF-8 without a surrogate escape is; anything else goes through
    :func:`writable`.

    Examples
    --------
    >>> _surrogate_free(b'{"text": "caf\xc3\xa9 \\u00e9"}'), _surrogate_free(b'"\\ud800"')
    (True, False)
    >>> _surrogate_free(b'"\xed\xa0\x80"')  # a surrogate encoded as if it were UTF-8
    False
    """
    try:
        line.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return SURROGATE_ESCAPE.search(line) is None


def event_from_line(line: bytes, cells: list) -> dict | None:
    """One line of a child's results file as an event of the expected shape, else None.

    ``cells`` are the notebook's cells: an event names a code cell among them by its index.
    """
    try:
        event = json.loads(line)
        if not _surrogate_free(line):
            event = writable(event)
    except (ValueError, RecursionError, MemoryError):
        return None
    if not isinstance(event, dict):
        return None
    kind, cell = events.kind_of(event), event.get("cell")
    code_cell = type(cell) is int and 0 <= cell < len(cells) and cells[cell].cell_type == "code"
    if kind == events.END:
        return event
    if kind == events.READY and isinstance(event.get("protections"), list):
        return event | {"protections": [str(p)[:40] for p in event["protections"][:20]]}
    if kind == events.FAILED:
        return event | {"error": str(event.get("error", ""))[:2000]}
    if kind == events.START and code_cell:
        return event
    if kind == events.CELL and code_cell and isinstance(event.get("outputs"), list):
        if event.get("limit") in (None, *LIMITS) and isinstance(
            event.get("hidden"), (dict, type(None))
        ):
            return event
    return None


def output_from_child(data: object) -> nbformat.NotebookNode:
    """One output the child reported, if it is a valid nbformat output; else a note on stderr."""
    try:
        nbformat.validator.validate(data, ref="output", version=4, version_minor=5)
        return nbformat.from_dict(data)
    except Exception:
        note = "[an output that is not valid in a notebook was left out]\n"
        return nbformat.v4.new_output("stream", name="stderr", text=note)


def outputs_from_child(data: list) -> list[nbformat.NotebookNode]:
    """The outputs the child reported for one cell: each a valid nbformat output, or a note.

    All of them are checked at once, as the outputs of a one-cell notebook, with nbformat's
    fast validator; only when that fails is each checked alone (:func:`output_from_child`),
    so the valid ones are kept.

    Examples
    --------
    >>> good = {"output_type": "stream", "name": "stdout", "text": "hi"}
    >>> [o.name for o in outputs_from_child([good, good])]
    ['stdout', 'stdout']
    >>> [o.name for o in outputs_from_child([good, {"output_type": "nonsense"}])]
    ['stdout', 'stderr']
    """
    if not data:
        return []
    cell = {"id": "x", "cell_type": "code", "metadata": {}, "execution_count": None, "source": ""}
    notebook = {
        "nbformat": 4,
        "nbformat_minor": 5,
        "metadata": {},
        "cells": [cell | {"outputs": data}],
    }
    try:
        if nbformat.validator.isvalid(notebook):
            return [nbformat.from_dict(output) for output in data]
    except Exception:  # whatever it is, each output is checked alone
        pass
    return [output_from_child(output) for output in data]
