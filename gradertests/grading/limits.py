"""What one notebook may use, and the command-line flags that set it: one home for both.

Every limit is a field of :class:`Limits`; the fields marked with a flag are options of
``make grade`` (``GRADE_ARGS``) and of the Gradescope runner, added by :func:`add_flags` and
read back by :func:`from_flags`. The time a cell may run defaults to the course's
``c.Execute.timeout`` (the limit plain ``nbgrader autograde`` applies), so the two routes
agree.

Examples
--------
>>> import argparse
>>> parser = argparse.ArgumentParser()
>>> add_flags(parser)
>>> limits = from_flags(parser.parse_args(["--memory-mb", "512"]))
>>> limits.memory_mb, limits.cell_seconds
(512, 60.0)
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field, fields, replace

__all__ = ["Limits", "add_flags", "from_config", "from_flags"]


def _flag(name: str, help: str) -> dict:
    return {"flag": name, "help": help}


@dataclass(frozen=True)
class Limits:
    """What one notebook may use. Times in seconds, sizes in MiB or KiB."""

    cell_seconds: float = field(
        default=60.0, metadata=_flag("--cell-timeout", "seconds a cell may run")
    )
    notebook_seconds: float = field(
        default=300.0,
        metadata=_flag(
            "--notebook-timeout", "wall-clock seconds for a whole notebook, restarts included"
        ),
    )
    memory_mb: int = field(
        default=2048, metadata=_flag("--memory-mb", "memory a notebook may use (MiB)")
    )
    file_mb: int = field(
        default=64, metadata=_flag("--file-mb", "size of one file a notebook may write (MiB)")
    )
    output_kb_per_cell: int = field(
        default=256, metadata=_flag("--output-kb-per-cell", "text output one cell may print (KiB)")
    )
    output_kb_per_notebook: int = field(
        default=2048,
        metadata=_flag("--output-kb-per-notebook", "text output of a whole notebook (KiB)"),
    )
    display_mb_per_notebook: int = field(
        default=32, metadata=_flag("--display-mb", "figures and other displays of a notebook (MiB)")
    )
    processes: int = field(
        default=32,
        metadata=_flag("--processes", "processes and threads a notebook may run at once"),
    )


def add_flags(parser: argparse.ArgumentParser) -> None:
    """Add one option per limit to ``parser``; an option left out keeps the limit's default."""
    for limit in fields(Limits):
        parser.add_argument(
            limit.metadata["flag"],
            dest=f"limit_{limit.name}",
            type=type(limit.default),
            default=None,
            help=f"{limit.metadata['help']} (default: {limit.default:g})",
        )


def from_flags(args: argparse.Namespace, base: Limits | None = None) -> Limits:
    """The limits of ``base`` (default: :class:`Limits`) with those given on the command line."""
    given = {
        limit.name: getattr(args, f"limit_{limit.name}")
        for limit in fields(Limits)
        if getattr(args, f"limit_{limit.name}", None) is not None
    }
    return replace(base or Limits(), **given)


def from_config(config) -> Limits:
    """The default limits of a course: the cell time limit is its ``c.Execute.timeout``.

    Examples
    --------
    >>> from traitlets.config import Config
    >>> c = Config()
    >>> c.Execute.timeout = 120
    >>> from_config(c).cell_seconds
    120.0
    """
    from nbgrader.preprocessors import Execute

    timeout = Execute(config=config).timeout
    return Limits(cell_seconds=float(timeout)) if timeout else Limits()
