"""The scheduler: runs every submission in the sandbox, ``jobs`` at a time, and records it.

Submissions are prepared while earlier ones run. Each child's events are read from its
results file as it goes; a child past its cell's limit or its submission's wall-clock budget
is killed; a child that died in a cell is run again without that cell (:func:`retry`); when
the zygote itself dies, the notebooks that were running are run again, alone, so the one that
killed it is found and an honest classmate loses nothing.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from gradertests.course.layout import Course
from gradertests.grading import events
from gradertests.grading.hidden import child_cells
from gradertests.grading.limits import Limits
from gradertests.grading.pool import (
    SandboxPool,
    check_isolation,
    clean,
    kill,
    probe,
    view,
    write_job,
)
from gradertests.grading.results import event_from_line
from gradertests.grading.submission import Job

__all__ = ["MAX_RESTARTS", "MAX_ZYGOTES", "Scheduler", "retry"]

#: Times a notebook is run again after its child died in a cell, at most.
MAX_RESTARTS = 3
#: Zygotes started again in one run, at most, after one died (a grader failure beyond).
MAX_ZYGOTES = 10


@dataclass
class Attempt:
    """One run of one job in one child."""

    job: Job
    results: Path
    started: float
    pid: int | None = None
    offset: int = 0
    cell: int | None = None
    cell_started: float = 0.0


def read_events(attempt: Attempt) -> list[dict]:
    """The child's new complete lines, as events; a line that is not one is counted, skipped.

    Student code can write to the results file the child holds open, so a line may be
    anything: it can cost the student the cells whose events it spoils, nothing more.
    """
    found: list[dict] = []
    if attempt.results.stat().st_size <= attempt.offset:  # nothing new: not even opened
        return found
    with attempt.results.open("rb") as handle:
        handle.seek(attempt.offset)
        for line in handle:
            if not line.endswith(b"\n"):
                break
            attempt.offset += len(line)
            event = event_from_line(line, attempt.job.notebook.cells)
            if event is None:
                attempt.job.garbled += 1
            else:
                found.append(event)
    return found


def absorb(attempt: Attempt, found: list[dict]) -> bool:
    """Take a child's events into its job; return whether the child reached the end."""
    finished, job = False, attempt.job
    for event in found:
        kind = events.kind_of(event)
        if kind == events.READY:
            job.protections = event.get("protections", [])
        elif kind == events.START:
            attempt.cell, attempt.cell_started = event["cell"], time.monotonic()
        elif kind == events.CELL:
            job.results[event["cell"]] = event
            attempt.cell = None
        elif kind == events.END:
            finished = True
        elif kind == events.FAILED:
            job.stopped = "the grader could not run this notebook"
            job.grader_error = event.get("error", "")
    return finished


def retry(attempt: Attempt, finished: bool, refused: bool = False) -> bool:
    """After a child died in a cell, run the notebook again without that cell.

    Never past the submission's wall-clock budget, and at most :data:`MAX_RESTARTS`
    times; a child the zygote could not fork (``refused``) is tried again likewise.
    """
    job = attempt.job
    if finished or (attempt.cell is None and not refused):
        return False
    if attempt.cell is not None and attempt.cell not in job.skip:
        job.skip[attempt.cell] = (
            "crash",
            "the kernel died while running this cell (a crash, os._exit or similar)",
        )
    if time.monotonic() >= job.deadline:
        job.stopped = "the notebook ran past its time limit"
        return False
    if job.restarts >= MAX_RESTARTS:
        job.stopped = job.stopped or "the kernel died too many times"
        return False
    job.restarts += 1
    job.stopped = None
    if refused:
        time.sleep(0.5)  # the machine is out of processes for a moment
    return True


class Scheduler:
    """Prepare, run and record every pending submission, ``jobs`` at a time.

    ``todo`` holds ``(assignment, student)`` pairs still to prepare (``prepare`` turns one
    into a :class:`Job`, or records it at once and returns None) and jobs to run again
    after a crash. ``record`` saves a finished job. Each submission has one wall-clock
    budget, ``limits.notebook_seconds``, for all its attempts together, kept here.
    """

    def __init__(
        self,
        course: Course,
        limits: Limits,
        scratch: Path,
        prepare: Callable[[str, str], Job | None],
        record: Callable[[Job], None],
        jobs: int,
    ) -> None:
        self.course, self.limits, self.scratch, self.jobs = course, limits, scratch, jobs
        self.prepare, self.record = prepare, record
        self.running: dict[str, Attempt] = {}
        self.suspects: set[int] = set()  # jobs that ran when a zygote died: they now run alone
        self.todo: deque = deque()
        self.graded: list[Job] = []
        self.done = 0  # submissions finished, prepared-and-recorded ones included
        self.attempts = self.zygotes = 0
        visible, hide_roots = view(course, limits)
        self.base = {"limits": asdict(limits), "view": visible, "hide_roots": hide_roots}
        self.pool: SandboxPool | None = None
        self.step, self.unisolated_ok = (lambda: None), False

    def run(self, todo: list, unisolated_ok: bool = False, step=lambda: None) -> list[Job]:
        """Run everything in ``todo``; ``step()`` after each submission; return the jobs run.

        The zygote is started for the first job that must run, so a class that is only
        judged again from its records (or was graded already) runs no sandbox at all.
        """
        self.todo.extend(todo)
        self.step, self.unisolated_ok = step, unisolated_ok
        try:
            while self.todo or self.running:
                self._fill()
                if self.pool is None:
                    continue
                if self.pool.dead:
                    self._zygote_died()
                    continue
                self._take_events()
                self._watch()
        finally:
            if self.pool is not None:
                self.pool.close()
        return self.graded

    def _open_pool(self) -> None:
        self.pool = SandboxPool()
        check_isolation(self._protections(), self.unisolated_ok)

    def _new_zygote(self) -> None:
        self.zygotes += 1
        if self.zygotes > MAX_ZYGOTES:
            raise RuntimeError("the sandbox zygote keeps dying (see its stderr above)")
        self.pool.close()
        self.pool = SandboxPool()

    def _protections(self) -> list[str]:
        protections = probe(self.pool, self.scratch, self.base)
        while protections is None:  # the zygote died while it probed
            self._new_zygote()
            protections = probe(self.pool, self.scratch, self.base)
        return protections

    def _may_start(self) -> bool:
        """Whether the next job may start now: a suspect of a zygote's death runs alone."""
        if not self.todo or len(self.running) >= self.jobs:
            return False
        if not self.running:
            return True
        running = {id(a.job) for a in self.running.values()}
        return id(self.todo[0]) not in self.suspects and not running & self.suspects

    def _fill(self) -> None:
        while self._may_start():
            job = self.todo.popleft()
            if not isinstance(job, Job):
                job = self.prepare(*job)
                if job is None:
                    self.step()
                    continue
            self._start(job)

    def _start(self, job: Job) -> None:
        if self.pool is None:
            self._open_pool()
        self.attempts += 1
        attempt_id = f"{self.attempts:05d}"
        spec = {
            **self.base,
            "cells": child_cells(job.notebook, job.hidden),
            "skip": sorted(job.skip),
        }
        submitted = self.course.path("submitted", job.assignment, job.student)
        control = write_job(self.scratch, spec, submitted)
        self.pool.submit({"id": attempt_id, **control})
        job.results = {}
        if job.deadline is None:
            job.deadline = time.monotonic() + self.limits.notebook_seconds
        self.running[attempt_id] = Attempt(job, Path(control["results"]), time.monotonic())

    def _take_events(self) -> None:
        for event in self.pool.events(timeout=0.05):
            attempt = self.running.get(event.get("id"))
            kind = events.kind_of(event)
            if attempt is None:
                continue
            if kind == events.STARTED:
                attempt.pid = event["pid"]
            elif kind in events.GONE:
                del self.running[event["id"]]
                attempt.job.cpu_seconds += event.get("cpu_seconds", 0.0)
                self._finish(attempt, refused=kind == events.REFUSED)

    def _finish(self, attempt: Attempt, refused: bool = False) -> None:
        finished = absorb(attempt, read_events(attempt))
        clean(attempt.results)
        if retry(attempt, finished, refused=refused):
            self.todo.appendleft(attempt.job)
        else:
            self._recorded(attempt.job)

    def _recorded(self, job: Job) -> None:
        self.record(job)
        self.graded.append(job)
        self.step()

    def _zygote_died(self) -> None:
        """After the zygote's death, run again every notebook that was running.

        Which child killed it is known only when one ran alone: that one is treated as a
        child that died in its cell (run again without it). Otherwise each notebook that
        was running is run again, alone, so that an honest classmate loses nothing.
        """
        alone = len(self.running) == 1
        for attempt in list(self.running.values()):
            if attempt.pid:
                kill(attempt.pid)
            job = attempt.job
            finished = absorb(attempt, read_events(attempt))
            clean(attempt.results)
            if alone and id(job) in self.suspects and not retry(attempt, finished):
                job.stopped = job.stopped or "the sandbox died while it ran this notebook"
                self._recorded(job)
                continue
            self.suspects.add(id(job))
            self.todo.appendleft(job)
        self.running.clear()
        self._new_zygote()

    def _watch(self) -> None:
        """Stop the children past their cell's limit or their submission's budget."""
        now = time.monotonic()
        for attempt in self.running.values():
            absorb(attempt, read_events(attempt))
            over_budget = now > attempt.job.deadline
            over_cell = (
                attempt.cell is not None
                and now - attempt.cell_started > self.limits.cell_seconds + 10
            )
            if attempt.pid and (over_budget or over_cell):
                attempt.job.stopped = "the notebook ran past its time limit"
                if over_cell and not over_budget:
                    attempt.job.skip[attempt.cell] = ("time", "the cell ran past the time limit")
                kill(attempt.pid)
