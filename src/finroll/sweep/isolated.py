"""A task run in a child interpreter that is killed at the run time limit (Dask workers).

A Dask worker runs tasks in threads, where no alarm can interrupt a run, and it is a daemonic
process, which ``multiprocessing`` does not let start children. So with a run time limit the
Dask backend runs each task through :func:`run_isolated`: a one-worker
:class:`~finroll.sweep.pool.WorkerPool` whose worker is a fresh interpreter started with
``subprocess`` (``python -m finroll.sweep.isolated FD PARENT``), connected by a socket pair.
The pool then does what it does locally: it kills the child of a run past its limit (also a
run stuck in a C call), fails that run with ``RunTimeoutError`` and goes on with the rest of
the task in a fresh child; a child that dies fails only its run. The child sees the worker's
``sys.path`` (``PYTHONPATH``), so a controller importable in the worker is importable there.
Each task pays for starting an interpreter (about a second, with the imports).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import threading
from collections.abc import Callable
from multiprocessing import Pipe
from multiprocessing.connection import Connection
from typing import Any

from finroll.sweep.plan import Task
from finroll.sweep.pool import WorkerPool, serve
from finroll.sweep.worker import failed_row

__all__ = ["ChildContext", "run_isolated"]


class _Child:
    """The part of ``multiprocessing.Process`` that the pool uses, over ``subprocess``."""

    def __init__(self, conn: Connection, parent: int) -> None:
        self._conn, self._parent = conn, parent
        self._popen: subprocess.Popen[bytes] | None = None
        self.sentinel: int = -1

    def start(self) -> None:
        fd = self._conn.fileno()
        path = os.pathsep.join(p for p in sys.path if p)
        env = {**os.environ, "PYTHONPATH": path}
        self._popen = subprocess.Popen(
            [sys.executable, "-m", "finroll.sweep.isolated", str(fd), str(self._parent)],
            pass_fds=[fd],
            env=env,
            stdin=subprocess.DEVNULL,
        )
        readable, writable = os.pipe()
        self.sentinel = readable  # readable (EOF) once the child has exited
        popen = self._popen

        def watch() -> None:
            popen.wait()
            os.close(writable)

        threading.Thread(target=watch, name="finroll-isolated-watch", daemon=True).start()

    @property
    def pid(self) -> int | None:
        return None if self._popen is None else self._popen.pid

    @property
    def exitcode(self) -> int | None:
        return None if self._popen is None else self._popen.poll()

    def is_alive(self) -> bool:
        return self._popen is not None and self._popen.poll() is None

    def join(self, timeout: float | None = None) -> None:
        if self._popen is not None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                self._popen.wait(timeout)
            if self._popen.poll() is not None and self.sentinel >= 0:
                with contextlib.suppress(OSError):
                    os.close(self.sentinel)
                self.sentinel = -1

    def kill(self) -> None:
        if self._popen is not None and self._popen.poll() is None:
            self._popen.kill()

    def __del__(self) -> None:  # the sentinel's descriptor, however the child ended
        if self.sentinel >= 0:
            with contextlib.suppress(OSError):
                os.close(self.sentinel)
            self.sentinel = -1


class ChildContext:
    """What :class:`~finroll.sweep.pool.WorkerPool` needs of a multiprocessing context,
    with workers started as fresh interpreters (usable in daemonic processes)."""

    def Pipe(self) -> tuple[Connection, Connection]:
        return Pipe()

    def Process(
        self, target: Callable[..., Any], args: tuple[Any, ...], name: str, daemon: bool
    ) -> _Child:
        assert target is serve, "a child interpreter runs the pool's serve loop only"
        return _Child(*args)


def run_isolated(task: Task, run_timeout: float) -> list[dict[str, Any]]:
    """The rows of ``task``, run in child interpreters killed at ``run_timeout`` [s] per run."""
    rows: list[dict[str, Any]] = []
    for runs, outcome in WorkerPool(ChildContext(), 1, run_timeout).results([task]):
        if isinstance(outcome, BaseException):
            rows += [failed_row(r, f"{type(outcome).__name__}: {outcome}") for r in runs]
        else:
            rows += outcome
    return rows


def _main(argv: list[str]) -> None:
    fd, parent = int(argv[0]), int(argv[1])
    serve(Connection(fd), parent)


if __name__ == "__main__":  # pragma: no cover - runs in the child interpreter
    _main(sys.argv[1:])
