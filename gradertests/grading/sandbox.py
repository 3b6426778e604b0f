"""Running student notebooks fast and apart: a warm zygote that forks one child per notebook.

``python -m gradertests.grading.sandbox`` starts the *zygote*: it imports the heavy stack once
(numpy, scipy, sympy, cvxpy, matplotlib, IPython, graspkit) and then waits for jobs
on stdin, one JSON line each. A line says only where the job is (a file in the
child's own folder), never what it holds: the child reads its job after the fork, so
no student's code or data ever enters the zygote's memory, and so none can be found in
a later child's. For every job it forks a child that:

1. cuts itself off (:mod:`gradertests.grading.isolation`): a new session, no inherited files
   but its results file, its own namespaces and an allow-listed view of the file
   system (the Python stack and its own submission, nothing of the course), an
   unprivileged identity, a process limit, no capabilities, and resource limits
   (address space, file size);
2. runs the notebook's code cells in an in-process IPython shell, in a private,
   size-limited working folder that holds the submission alone, with a time limit per
   cell and an output limit per cell and per notebook;
3. for a hidden test cell runs no test code at all: it calls the student's function
   on the cases it was sent (plain data, no expected values) and writes what came out;
4. writes one JSON line per event to the job's results file.

The zygote never imports the checks, their cases' reference values or the reference
answers, so a child cannot find them in its memory. Verdicts are computed by the
grading process (:mod:`gradertests.grading.grader`) from the plain results.
"""

from __future__ import annotations

import contextlib
import json
import os
import pkgutil
import resource
import select
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

from gradertests.grading import events
from gradertests.grading.shell import CellTimeout, OutputLimit, Run, capture, make_shell, time_limit

__all__ = ["CellTimeout", "OutputLimit", "run_job", "main"]


class LineReader:
    """Whole lines from a file descriptor, without the buffering that hides them from select."""

    def __init__(self, fd: int) -> None:
        self.fd, self.buffer, self.closed = fd, b"", False

    def lines(self, timeout: float) -> list[str]:
        """The complete lines available within ``timeout`` seconds (none if nothing came)."""
        if self.closed or not select.select([self.fd], [], [], timeout)[0]:
            return []
        chunk = os.read(self.fd, 1 << 16)
        if not chunk:
            self.closed = True
            return []
        self.buffer += chunk
        *complete, self.buffer = self.buffer.split(b"\n")
        return [line.decode() for line in complete]


# --- warming up ----------------------------------------------------------------------


INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


def warm_up() -> None:
    """Import what notebooks use, so that every forked child starts with it loaded.

    Figures are drawn as in a Jupyter kernel: matplotlib's inline backend, so a
    graded notebook carries the student's plots, as under ``nbgrader autograde``.
    """
    os.environ["MPLBACKEND"] = INLINE_BACKEND
    import cvxpy  # noqa: F401
    import IPython.core.interactiveshell  # noqa: F401
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    import scipy.optimize  # noqa: F401
    import scipy.spatial  # noqa: F401
    import stack_data  # noqa: F401  (IPython formats tracebacks with it)
    import sympy  # noqa: F401

    import graspkit

    for module in pkgutil.walk_packages(graspkit.__path__, "graspkit."):
        __import__(module.name)
    import cvxpy as cp
    from IPython.core.interactiveshell import InteractiveShell
    from traitlets.config import Config

    config = Config()
    config.HistoryManager.hist_file = ":memory:"
    shell = InteractiveShell.instance(config=config, colors="nocolor")
    shell.enable_gui = lambda gui=None: None  # inline figures need no event loop (ipykernel)
    shell.enable_matplotlib("inline")  # imports pyplot with the inline backend
    _draw_once()
    x = cp.Variable(2)  # the first solve of each kind loads solver code
    cp.Problem(cp.Minimize(cp.sum_squares(x)), [x >= 1]).solve()
    cp.Problem(cp.Minimize(cp.sum(x)), [x >= 1]).solve()


def _draw_once() -> None:
    """Draw one throw-away figure, so fonts and renderer caches are loaded before the fork."""
    import matplotlib.pyplot as plt
    from IPython.core.pylabtools import print_figure

    fig = plt.figure()
    flat, solid = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2, projection="3d")
    flat.plot([0, 1], [0, 1], label=r"$\mu \cos(\pi / n)$")
    flat.fill([0, 1, 0], [0, 0, 1], alpha=0.3)
    flat.legend()
    flat.set(title="title", xlabel="x", ylabel="y")
    solid.quiver(0, 0, 0, 1, 1, 1)
    solid.text(0, 0, 0, "C1")
    print_figure(fig, "png", bbox_inches="tight")
    plt.close(fig)


# --- the child: isolation -------------------------------------------------------------


def _isolate(job: dict, results_fd: int) -> list[str]:
    """Apply the limits and protections (:mod:`.isolation`); return those in force."""
    from gradertests.grading.isolation import View, isolate

    os.setsid()
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.closerange(3, results_fd)  # the zygote's pipes and files are not the child's
    os.closerange(results_fd + 1, 1 << 16)
    folder = job["folder"]
    files = {name: Path(folder, name).read_bytes() for name in job["files"]}
    for name in os.listdir(folder):
        os.unlink(os.path.join(folder, name))  # the view is built on the emptied folder
    limits = job["limits"]
    os.chdir(folder)  # without the view, a root-run child may not pass the folders above
    active = isolate(folder, View(**job["view"]))
    viewed = "allow-list-view" in active
    workdir = "/tmp/submission" if viewed else "work"
    os.makedirs(workdir, mode=0o700)
    for name, content in files.items():
        Path(workdir, name).write_bytes(content)
    os.chdir(workdir)
    # Relative without the view, so that temporary files resolve through the working folder.
    tempfile.tempdir = "/tmp" if viewed else "."
    os.environ.update(TMPDIR=tempfile.tempdir, HOME=os.getcwd())
    vm_kb = _vm_size_kb()
    address_space = (vm_kb + limits["memory_mb"] * 1024) * 1024
    resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))
    size = limits["file_mb"] * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    for name in [m for m in sys.modules if m == "gradertests" or m.startswith("gradertests.")]:
        del sys.modules[name]
    sys.path[:] = [p for p in sys.path if p and os.path.realpath(p) not in job["hide_roots"]]
    os.environ.pop("PYTHONPATH", None)
    return ["limits", *active]


def _vm_size_kb() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmSize:"):
            return int(line.split()[1])
    return 0


def _evaluate_hidden(shell, cell: dict, run: Run, evaluate, case_type, outcome_wire, decode):
    """Call the student's function on the sent cases; return the outcomes as wire data."""
    func = shell.user_ns.get(cell["function"])
    if func is None:
        return {"missing": cell["function"]}
    cases = [
        case_type(kind="", args=decode(c["args"]), kwargs=decode(c["kwargs"]))
        for c in cell["cases"]
    ]
    outcomes = evaluate(func, cases, cell["spies"])
    return {"outcomes": [outcome_wire(o) for o in outcomes]}


def run_job(control: dict) -> None:
    """The child's whole life: read its job, isolate, run every cell, report, exit.

    ``control`` names the job's file and its results file; the job itself (the
    student's cells) is read here, in the child, so the zygote never holds it.
    Never returns.
    """
    results = open(control["results"], "a", buffering=1)  # opened before dropping privileges

    def emit(event: dict) -> None:
        results.write(json.dumps(event) + "\n")

    try:
        from gradertests.grading.isolation import REFUSED
        from gradertests.harness import Case, evaluate, outcome_to_wire
        from gradertests.wire import decode

        job = json.loads(Path(control["job"]).read_text())
        protections = _isolate(job, results.fileno())
        emit(events.ready(protections, REFUSED))
        run = Run(job["limits"])
        shell = make_shell(run)
        sys.stdout, sys.stderr = capture(run, "stdout"), capture(run, "stderr")
        for cell in job["cells"]:
            if cell["index"] in job["skip"]:
                continue
            emit(events.start(cell["index"]))
            run.start_cell()
            result = None
            try:
                with time_limit(job["limits"]["cell_seconds"]):
                    if cell["kind"] == "hidden":
                        result = _evaluate_hidden(
                            shell, cell, run, evaluate, Case, outcome_to_wire, decode
                        )
                    else:
                        shell.run_cell(cell["source"], store_history=False)
            except CellTimeout:
                run.limit = "time"
            except OutputLimit:
                run.limit = "output"
            except MemoryError:
                run.limit = "memory"
            except BaseException as exc:  # the student's function raised past the evaluator
                result = {"crashed": f"{type(exc).__name__}: {exc}"[:300]}
            emit(events.cell(cell["index"], run.outputs, run.limit, result))
        emit(events.end())
    except BaseException:
        emit(events.failed(traceback.format_exc()[-2000:]))
    finally:
        with contextlib.suppress(Exception):
            results.flush()
        os._exit(0)


# --- the zygote -------------------------------------------------------------------------


def main() -> None:
    """Warm up, then fork a child per job line on stdin; report starts and exits on stdout."""
    warm_up()
    import gradertests.grading.isolation  # noqa: F401
    import gradertests.harness  # noqa: F401  (no answers: cases' inputs arrive as data)
    import gradertests.wire  # noqa: F401

    out = sys.stdout
    out.write(json.dumps(events.zygote_ready(os.getpid())) + "\n")
    out.flush()
    children: dict[int, str] = {}
    reader = LineReader(sys.stdin.fileno())
    while not reader.closed or children:
        for line in reader.lines(timeout=0.02):
            control = json.loads(line)  # where the job is, not the job: no student data here
            try:
                pid = os.fork()
            except OSError as error:  # out of processes: the grader tries again later
                event = events.refused(control["id"], str(error))
                out.write(json.dumps(event) + "\n")
                out.flush()
                continue
            if pid == 0:
                run_job(control)
            children[pid] = control["id"]
            out.write(json.dumps(events.started(control["id"], pid)) + "\n")
            out.flush()
        if reader.closed:
            time.sleep(0.02)
        while children:
            pid, _status, usage = os.wait4(-1, os.WNOHANG)
            if pid == 0:
                break
            job_id = children.pop(pid, None)
            cpu = round(usage.ru_utime + usage.ru_stime, 3)
            event = events.exited(job_id, cpu)
            out.write(json.dumps(event) + "\n")
            out.flush()


if __name__ == "__main__":
    main()
