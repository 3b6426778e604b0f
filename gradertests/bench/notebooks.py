"""How long the notebooks take: each solution top to bottom, and ``import graspkit``.

Two measurements, printed one line each:

- ``notebook <id>: <seconds> s``: the wall time to execute the solution notebook of each
  present assignment top to bottom in a fresh kernel (nbclient; kernel start included,
  hidden tests included, the repository root on ``PYTHONPATH``, matplotlib's inline
  backend as in JupyterLab);
- ``import graspkit: +<seconds> s over numpy``: the median, over fresh interpreters,
  of the time ``import numpy`` then ``import graspkit`` takes, less the median of
  ``import numpy`` alone; what the kit adds to a student's first cell.

Run ``python -m gradertests.bench.notebooks``. Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import nbformat
from nbclient import NotebookClient

from gradertests.course.layout import REPO_ROOT, notebook_path, present_assignments

__all__ = ["ImportTiming", "import_timing", "main", "notebook_seconds", "time_notebooks"]

_TIMED_IMPORT = (
    "import time\n"
    "start = time.perf_counter()\n"
    "{imports}\n"
    "print(repr(time.perf_counter() - start))\n"
)


def _kernel_env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("MPLBACKEND", None)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
    return env


def notebook_seconds(path: Path, timeout: int = 120) -> float:
    """Wall time to execute the notebook at ``path`` in a fresh kernel, in seconds.

    Raises
    ------
    nbclient.exceptions.CellExecutionError
        If a cell raises: a time of a notebook that fails means nothing.
    """
    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(
        notebook,
        timeout=timeout,
        kernel_name="python3",
        allow_errors=False,
        resources={"metadata": {"path": str(Path(path).parent)}},
    )
    start = time.perf_counter()
    client.execute(env=_kernel_env())
    return time.perf_counter() - start


def time_notebooks(
    assignments: list[str] | None = None, solutions: Path = REPO_ROOT / "solutions"
) -> dict[str, float]:
    """:func:`notebook_seconds` of each solution notebook (default: all present ones)."""
    assignments = present_assignments() if assignments is None else list(assignments)
    return {a: notebook_seconds(notebook_path(solutions, a)) for a in assignments}


def _import_seconds(imports: str) -> float:
    """The time ``imports`` takes in a fresh interpreter (interpreter start excluded)."""
    result = subprocess.run(
        [sys.executable, "-c", _TIMED_IMPORT.format(imports=imports)],
        capture_output=True,
        text=True,
        check=True,
        env=_kernel_env(),
    )
    return float(result.stdout.strip().splitlines()[-1])


@dataclass(frozen=True)
class ImportTiming:
    """Median import times over fresh interpreters, in seconds."""

    numpy: float
    numpy_and_graspkit: float
    repetitions: int

    @property
    def overhead(self) -> float:
        """What ``import graspkit`` adds on top of ``import numpy``."""
        return self.numpy_and_graspkit - self.numpy


def import_timing(repetitions: int = 7) -> ImportTiming:
    """Time ``import numpy`` and ``import numpy; import graspkit``, alternating, medians."""
    if repetitions < 1:
        raise ValueError(f"repetitions: expected at least 1, got {repetitions}")
    alone, both = [], []
    for _ in range(repetitions):  # alternate, so drift in the machine's load hits both
        alone.append(_import_seconds("import numpy"))
        both.append(_import_seconds("import numpy\nimport graspkit"))
    return ImportTiming(statistics.median(alone), statistics.median(both), repetitions)


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: ``python -m gradertests.bench.notebooks [ASSIGNMENT ...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument("--repetitions", type=int, default=7, help="fresh interpreters per import")
    args = parser.parse_args(argv)
    for assignment, seconds in time_notebooks(args.assignments or None).items():
        print(f"notebook {assignment}: {seconds:.2f} s", flush=True)
    timing = import_timing(args.repetitions)
    print(f"import graspkit: {timing.overhead:+.3f} s over numpy")


if __name__ == "__main__":
    main()
