"""One judging worker per run: a forked process that decodes and judges what student code returned.

A hidden cell's outcomes are data that student code wrote; decoding and judging them can take
minutes or never end (an exact power with millions of digits, a huge problem to re-solve), and
C code cannot be interrupted by a signal, so the work is done in a process that can be killed
(:mod:`gradertests.grading.results`). Forking one per notebook cost a fork of the grading
process each time and threw away what the judges had warmed up (sympy's caches: 03's exact
judges took twice as long in a fresh fork). So a run keeps one worker
(:func:`judge_worker`): it is sent the work as a pickle over a pipe and answers in JSON; when
it runs past its time, fails or dies, it is killed, and the next piece of work forks a fresh
one. The worker holds no file of the grading process but its two pipes: in particular not the
zygote's, whose end would keep the zygote from seeing the grader finish.
"""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import select
import signal
import struct
import time
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["JudgeWorker", "current", "judge_worker"]

_HEADER = struct.Struct("!Q")  # the length of the frame that follows
_WORKERS: dict[int, JudgeWorker] = {}


class JudgeWorker:
    """A forked process that runs ``function(argument)`` and answers with its JSON data.

    Examples
    --------
    >>> worker = JudgeWorker()
    >>> worker.run(sorted, [3, 1, 2], seconds=30)
    [1, 2, 3]
    >>> worker.run(int, "not a number", seconds=30) is None  # it raised
    True
    >>> worker.run(lambda x: x, 1, seconds=30)
    Traceback (most recent call last):
    ...
    TypeError: the work cannot be sent to the judging worker: ...
    >>> worker.stop()
    """

    def __init__(self) -> None:
        self.pid: int | None = None
        self.requests = self.replies = -1

    def run(self, function: Callable[[Any], Any], argument: Any, seconds: float) -> Any | None:
        """``function(argument)`` (JSON data) in the worker; ``None`` if it fails or overruns.

        ``function`` and ``argument`` must pickle (a module-level function, plain data and
        the checks' objects do; else :class:`TypeError`, before anything is sent). A worker
        that overran or died is replaced by the next call.
        """
        try:
            request = pickle.dumps((function, argument))
        except (pickle.PicklingError, AttributeError, TypeError) as error:
            raise TypeError(f"the work cannot be sent to the judging worker: {error}") from None
        if self.pid is None:
            self._start()
        try:
            _write_frame(self.requests, request)
            reply = _read_frame(self.replies, time.monotonic() + seconds)
        except OSError:
            reply = None
        if reply is None:
            self.stop()
            return None
        answer = json.loads(reply)
        return answer.get("result") if isinstance(answer, dict) else None

    def stop(self) -> None:
        """Kill the worker (it holds nothing that needs a clean exit) and close its pipes."""
        if self.pid is None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGKILL)
        os.waitpid(self.pid, 0)
        for fd in (self.requests, self.replies):
            with contextlib.suppress(OSError):
                os.close(fd)
        self.pid, self.requests, self.replies = None, -1, -1

    def _start(self) -> None:
        requests_in, requests_out = os.pipe()
        replies_in, replies_out = os.pipe()
        pid = os.fork()
        if pid == 0:  # the worker
            try:
                _close_all_but({0, 1, 2, requests_in, replies_out})
                _serve(requests_in, replies_out)
            finally:
                os._exit(0)
        os.close(requests_in)
        os.close(replies_out)
        self.pid, self.requests, self.replies = pid, requests_out, replies_in


def _serve(requests: int, replies: int) -> None:
    """The worker's life: answer each request until the grading process closes the pipe."""
    while (request := _read_frame(requests, None)) is not None:
        try:
            function, argument = pickle.loads(request)
            answer = json.dumps({"result": function(argument)})
        except Exception:  # the caller learns only that it failed, as from a killed worker
            answer = json.dumps({"failed": True})
        _write_frame(replies, answer.encode())


def _close_all_but(kept: set[int]) -> None:
    """Close every file descriptor of this process that is not in ``kept``."""
    for fd in [int(name) for name in os.listdir("/proc/self/fd")]:
        if fd not in kept:
            with contextlib.suppress(OSError):
                os.close(fd)


def _write_frame(fd: int, payload: bytes) -> None:
    data = memoryview(_HEADER.pack(len(payload)) + payload)
    while data:
        data = data[os.write(fd, data) :]


def _read_frame(fd: int, deadline: float | None) -> bytes | None:
    """One frame from ``fd``; ``None`` at the end of the pipe or past ``deadline``."""
    buffer, size = b"", None
    while size is None or len(buffer) < _HEADER.size + size:
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and (left <= 0 or not select.select([fd], [], [], left)[0]):
            return None
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return None
        buffer += chunk
        if size is None and len(buffer) >= _HEADER.size:
            (size,) = _HEADER.unpack_from(buffer)
    return buffer[_HEADER.size :]


@contextlib.contextmanager
def judge_worker() -> Iterator[JudgeWorker]:
    """For the length of the block, one judging worker for this process (:func:`current`).

    The worker is forked when the first piece of work comes, so from the grading process as
    it is then, judges and checks imported, and killed at the end of the outermost block. A
    process forked inside the block does not use it.
    """
    key = os.getpid()
    opened = key not in _WORKERS
    if opened:
        _WORKERS[key] = JudgeWorker()
    try:
        yield _WORKERS[key]
    finally:
        if opened:
            _WORKERS.pop(key).stop()


def current() -> JudgeWorker | None:
    """The judging worker of this process inside :func:`judge_worker`; else ``None``."""
    return _WORKERS.get(os.getpid())
