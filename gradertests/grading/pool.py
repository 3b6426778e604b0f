"""The sandbox pool: the warm zygote, the children it forks, and what each child may see.

The zygote (:mod:`gradertests.grading.sandbox`) imports the heavy stack once and forks a
child per notebook. It is sent only paths: each child reads its own job file after the fork,
so no student's code or data is ever in the zygote's memory. A probe child reports the
protections this machine gives (:mod:`gradertests.grading.isolation`); without isolation the
grader refuses to run student code unless staff accept that.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.grading import events
from gradertests.grading.limits import Limits
from gradertests.grading.sandbox import LineReader

__all__ = [
    "ISOLATED",
    "NotIsolated",
    "SandboxPool",
    "check_isolation",
    "clean",
    "kill",
    "probe",
    "view",
    "write_job",
]


#: The environment variables the zygote (and so every child) gets; nothing else of the
#: grader's environment, which may hold a course secret, reaches student code.
ZYGOTE_ENVIRONMENT = ("PATH", "HOME", "LANG", "LC_ALL", "LC_CTYPE", "TZ", "MPLCONFIGDIR")
ISOLATED = "allow-list-view"


class NotIsolated(RuntimeError):
    """Raised when the sandbox cannot isolate student code and staff did not accept that."""


class SandboxPool:
    """The warm zygote process, and the children it forks for us."""

    def __init__(self) -> None:
        env = {name: os.environ[name] for name in ZYGOTE_ENVIRONMENT if name in os.environ}
        env.update(
            PYTHONPATH=str(REPO_ROOT),
            OPENBLAS_NUM_THREADS="1",
            OMP_NUM_THREADS="1",
            MKL_NUM_THREADS="1",
        )
        self.process = subprocess.Popen(
            [sys.executable, "-m", "gradertests.grading.sandbox"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
            env=env,
        )
        self.reader = LineReader(self.process.stdout.fileno())
        self.ready = False

    def submit(self, control: dict) -> None:
        """Ask for a child: ``control`` says where its job and results files are, no more."""
        if not self.ready:  # the zygote warms up while the first submissions are prepared
            if not self.reader.lines(timeout=300):
                raise RuntimeError("the sandbox zygote did not start (see its stderr above)")
            self.ready = True
        with contextlib.suppress(BrokenPipeError):  # a zygote that died: see `dead`
            self.process.stdin.write(json.dumps(control) + "\n")
            self.process.stdin.flush()

    def events(self, timeout: float) -> list[dict]:
        """The zygote's events; after its death (see :attr:`dead`), none."""
        found = []
        for line in self.reader.lines(timeout):
            with contextlib.suppress(ValueError):
                found.append(json.loads(line))
        return [e for e in found if events.kind_of(e)]

    @property
    def dead(self) -> bool:
        """Whether the zygote has exited (its children are then on their own)."""
        return self.reader.closed

    def close(self) -> None:
        """Let the zygote finish its children and exit; one never used need not warm up."""
        if not self.ready:
            self.process.kill()
        with contextlib.suppress(BrokenPipeError):
            self.process.stdin.close()
        self.process.wait(timeout=60)


def kill(pid: int) -> None:
    """Kill a child and its process group (whichever still exists)."""
    for target in (lambda: os.killpg(pid, signal.SIGKILL), lambda: os.kill(pid, signal.SIGKILL)):
        try:
            target()
            return
        except (ProcessLookupError, PermissionError):
            continue


def view(course: Course, limits: Limits) -> tuple[dict, list[str]]:
    """What a child may see (an allow-list), and the folders to drop from its ``sys.path``.

    Visible: the system folders, the Python installation and the venv (their standard
    library and every site-packages folder on ``sys.path``), and the ``graspkit``
    package itself; not the other folders that happen to be on ``sys.path`` (the
    current folder, the kit's repository). The kit's repository
    (its ``.git``, ``dist/``, ``build/``, ``gradertests/``, ``solutions/``) and the
    course (``submitted/``, ``autograded/``, the gradebook) are not, and are covered
    by empty mounts should a visible folder contain them.
    """
    import site
    import sysconfig

    import graspkit
    from gradertests.grading.isolation import SYSTEM_FOLDERS, View

    private = [REPO_ROOT.resolve(), course.root.resolve()]
    paths = [sys.prefix, sys.base_prefix, *site.getsitepackages()]
    paths += [sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")]
    paths += [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    if site.ENABLE_USER_SITE:
        paths.append(site.getusersitepackages())
    stack = [Path(p).resolve() for p in paths if os.path.isdir(p)]
    stack.append(Path(graspkit.__file__).parent.resolve())
    visible = [Path(p) for p in SYSTEM_FOLDERS if os.path.lexists(p)] + stack
    view = View(
        visible=[str(p) for p in outermost(visible)],
        covered=[str(p) for p in private],
        tmp_mb=4 * limits.file_mb,
        shm_mb=limits.file_mb,
        processes=limits.processes,
    )
    return asdict(view), [str(p) for p in private]


def outermost(paths: list[Path]) -> list[Path]:
    """The paths not already visible through another one (on the same file system)."""
    kept: list[Path] = []
    for path in sorted(set(paths), key=lambda p: len(p.parts)):
        device = path.lstat().st_dev
        if not any(k in path.parents and k.lstat().st_dev == device for k in kept):
            kept.append(path)
    return kept


def write_job(scratch: Path, spec: dict, submission: Path | None) -> dict[str, str]:
    """Write a child's job beside a folder of its own; return where its files are.

    The folder (a random name, mode 0700, in the run's own scratch folder) holds a copy
    of the submission; the job (``spec`` and where the folder is) and the results file
    lie beside it. The child reads the job itself, so the zygote, which forks every
    child, never holds a student's code or data.
    """
    folder = private_workdir(scratch)
    files = []
    if submission is not None:
        shutil.copy(submission, folder / submission.name)
        files.append(submission.name)
    results = scratch / f"{folder.name}.jsonl"
    results.touch(mode=0o600)
    job_file = scratch / f"{folder.name}.json"
    job_file.touch(mode=0o600)
    job_file.write_text(json.dumps({**spec, "folder": str(folder), "files": files}))
    return {"job": str(job_file), "results": str(results)}


def probe(pool: SandboxPool, scratch: Path, base: dict) -> list[str] | None:
    """The protections a child gets on this machine: run one with no cells and ask it.

    ``None`` when the zygote died before the probe ended (it is then started again).
    """
    control = write_job(scratch, {**base, "cells": [], "skip": []}, None)
    pool.submit({"id": "probe", **control})
    results = Path(control["results"])
    while not any(events.kind_of(e) in events.GONE for e in pool.events(timeout=1.0)):
        if pool.dead:
            clean(results)
            return None
    lines = [json.loads(line) for line in results.read_text().splitlines() if line]
    clean(results)
    ready = [e for e in lines if events.kind_of(e) == events.READY]
    return ready[0]["protections"] if ready else []


def check_isolation(protections: list[str], unisolated_ok: bool) -> None:
    """Say which protections are in force; refuse to grade without isolation unless told."""
    from gradertests.grading.isolation import PROTECTIONS

    print("make grade: student code runs with these protections:", file=sys.stderr)
    for name in protections:
        print(f"  {name}: {PROTECTIONS.get(name, name)}", file=sys.stderr)
    if ISOLATED in protections:
        return
    message = (
        "\n!!! make grade: THE SANDBOX CANNOT ISOLATE STUDENT CODE ON THIS MACHINE !!!\n"
        "No private namespaces (run as root, or allow unprivileged user namespaces:\n"
        "sysctl kernel.unprivileged_userns_clone=1 / user.max_user_namespaces > 0).\n"
        "Student code could then read the solutions, the other submissions and the\n"
        "gradebook, and change grades. Pass --allow-unisolated to grade anyway.\n"
    )
    if not unisolated_ok:
        raise NotIsolated(message)
    print(
        message.replace("Pass --allow-unisolated to grade anyway.", "Grading anyway."),
        file=sys.stderr,
    )


def clean(results: Path) -> None:
    """Remove a finished child's folder, job and results files."""
    shutil.rmtree(results.with_suffix(""), ignore_errors=True)
    for path in (results.with_suffix(".json"), results):
        path.unlink(missing_ok=True)


def private_workdir(scratch: Path) -> Path:
    """A folder with a random name, mode 0700, for one child (it builds its view on it)."""
    workdir = scratch / secrets.token_hex(16)
    workdir.mkdir(mode=0o700)
    return workdir
