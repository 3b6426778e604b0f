"""The child's kernel: an in-process IPython shell whose outputs are kept within limits.

A code cell runs as in a Jupyter kernel (results, displays, inline figures, tracebacks), but
every output lands in a :class:`Run`, which counts what the cell and the notebook printed and
displayed and stops a cell that goes past its limit. :func:`time_limit` stops a cell that runs
too long. Both raise exceptions that are not ``Exception``, so a student's ``except Exception``
cannot swallow them.
"""

from __future__ import annotations

import contextlib
import io
import signal

__all__ = ["CellTimeout", "OutputLimit", "Run", "capture", "make_shell", "time_limit"]


class CellTimeout(BaseException):
    """Raised inside a cell that ran past its time limit (not an ``Exception``)."""


class OutputLimit(BaseException):
    """Raised inside a cell that printed more than its output limit."""


class _Capture(io.TextIOBase):
    """A stream that turns writes into nbformat stream outputs, within limits."""

    def __init__(self, run: Run, name: str) -> None:
        self.run, self.name = run, name

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.run.add_text(self.name, str(text))
        return len(text)


class Run:
    """The outputs of the cell being run, and the limits it has hit."""

    def __init__(self, limits: dict) -> None:
        self.cell_bytes = limits["output_kb_per_cell"] * 1024
        self.notebook_bytes = limits["output_kb_per_notebook"] * 1024
        self.display_bytes = limits["display_mb_per_notebook"] * 1024 * 1024
        self.total = self.displayed = 0
        self.start_cell()

    def start_cell(self) -> None:
        """Forget the last cell's outputs and limit; the notebook's totals stay."""
        self.outputs: list[dict] = []
        self.size = 0
        self.limit: str | None = None

    def add_text(self, name: str, text: str) -> None:
        """Keep printed text as a stream output; past the output limit, stop the cell."""
        if self.limit == "output":
            return
        if self.size + len(text) > self.cell_bytes or self.total + len(text) > self.notebook_bytes:
            self.limit = "output"
            text = text[: max(0, self.cell_bytes - self.size)] + "\n[output limit reached]\n"
            self._append_stream(name, text)
            raise OutputLimit("the cell printed more than its output limit")
        self.size += len(text)
        self.total += len(text)
        self._append_stream(name, text)

    def _append_stream(self, name: str, text: str) -> None:
        last = self.outputs[-1] if self.outputs else None
        if last and last["output_type"] == "stream" and last["name"] == name:
            last["text"] += text
        else:
            self.outputs.append({"output_type": "stream", "name": name, "text": text})

    def add(self, output: dict) -> None:
        """Keep a rich output (a figure, a result); figures count against their own budget."""
        if self.limit == "output":
            return
        self.displayed += sum(len(str(value)) for value in output.get("data", {}).values())
        if self.displayed > self.display_bytes:
            self.limit = "output"
            self._append_stream("stderr", "[display limit reached]\n")
            raise OutputLimit("the notebook displayed more than its output limit")
        self.outputs.append(output)


def make_shell(run: Run):
    """An in-process IPython shell whose results, displays and errors land in ``run``."""
    from IPython.core.displayhook import DisplayHook
    from IPython.core.displaypub import DisplayPublisher
    from IPython.core.interactiveshell import InteractiveShell

    class ResultHook(DisplayHook):
        def write_output_prompt(self) -> None:
            pass

        def write_format_data(self, format_dict, md_dict=None) -> None:
            run.add(
                {
                    "output_type": "execute_result",
                    "data": format_dict,
                    "metadata": md_dict or {},
                    "execution_count": self.shell.execution_count,
                }
            )

    class Publisher(DisplayPublisher):
        def publish(self, data, metadata=None, **kwargs) -> None:
            run.add({"output_type": "display_data", "data": data, "metadata": metadata or {}})

    shell = InteractiveShell.instance()  # made by warm_up before the fork
    shell.displayhook = ResultHook(shell=shell, cache_size=0)
    shell.display_pub = Publisher(shell=shell)

    def show(etype, evalue, stb) -> None:
        if isinstance(evalue, (CellTimeout, OutputLimit)):  # the sandbox's own frames stay out
            run.limit = "time" if isinstance(evalue, CellTimeout) else "output"
            stb = [f"{etype.__name__}: {evalue}"]
        elif isinstance(evalue, MemoryError):
            run.limit = "memory"
        run.add(
            {
                "output_type": "error",
                "ename": etype.__name__ if etype else "Error",
                "evalue": str(evalue),
                "traceback": list(stb),
            }
        )

    shell._showtraceback = show
    return shell


@contextlib.contextmanager
def time_limit(seconds: float):
    """Raise :class:`CellTimeout` in the code run inside, after ``seconds``."""

    def expire(signum, frame):
        raise CellTimeout(f"the cell ran longer than {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def capture(run: Run, name: str) -> io.TextIOBase:
    """A ``sys.stdout``/``sys.stderr`` replacement writing ``name`` stream outputs into ``run``."""
    return _Capture(run, name)
