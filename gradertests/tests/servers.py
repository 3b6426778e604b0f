"""Jupyter servers that tests start: a free loopback port, and a server run for a block.

The server runs in a session of its own, so that stopping it stops everything it
started (``make lab`` starts ``jupyter lab``, which starts kernels).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import time
import urllib.request
from collections.abc import Iterator, Sequence
from pathlib import Path

__all__ = ["free_port", "serving"]


def free_port() -> int:
    """A TCP port of 127.0.0.1 that nothing listens on now.

    Examples
    --------
    >>> 1024 <= free_port() < 65536
    True
    """
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@contextlib.contextmanager
def serving(
    command: Sequence[str | os.PathLike],
    port: int,
    token: str,
    log: Path,
    *,
    cwd: Path,
    env: dict[str, str] | None = None,
    timeout: float = 180,
) -> Iterator[str]:
    """Run ``command``, a Jupyter server on ``127.0.0.1:port``, for the block.

    Parameters
    ----------
    command : sequence of str or path
        The command line; it must serve on ``port`` with the token ``token``.
    port : int
        Its port on 127.0.0.1.
    token : str
        Its token (``--IdentityProvider.token``).
    log : Path
        Where its output goes; shown when it exits or does not answer in time.
    cwd : Path
        Its working folder.
    env : dict, optional
        Its environment (default: this process's).
    timeout : float
        How long it may take to answer ``/api/status``, in seconds.

    Yields
    ------
    str
        Its base URL, once it answers. Afterwards its whole session is stopped
        (SIGTERM, then SIGKILL after 30 s).
    """
    with log.open("w") as out:
        process = subprocess.Popen(
            [str(part) for part in command],
            cwd=cwd,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + timeout
        while True:
            assert process.poll() is None, f"{command[0]} exited:\n{log.read_text()[-3000:]}"
            assert time.monotonic() < deadline, f"no answer:\n{log.read_text()[-3000:]}"
            with contextlib.suppress(OSError):
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                    break
            time.sleep(0.5)
        yield base
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=30)
