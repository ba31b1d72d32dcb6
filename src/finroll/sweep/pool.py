"""A local pool of worker processes that reports each run as it starts and each row as it ends.

Each worker runs one task at a time (:func:`~finroll.sweep.worker.run_task`) and sends back
``("ready",)`` once it is up, ``("start", key)`` before each run (``key`` None for the
passive reference), ``("row", row)``
when a run is done and ``("done",)`` at the end of the task. The pool therefore knows, at
every moment, which run each worker is in, and a row is handed on (and stored) the moment it
exists, not when its task ends. That isolates the two ways a run can take a worker down:

* **A crash** (a segfault in a solver, the OOM killer): the worker's exit is seen at once.
  The rows it had sent are kept, the run it was in is tried once more in a fresh worker (the
  crash may have come from outside it), and if it kills its worker again it alone is failed
  with :class:`WorkerDiedError`; the rest of its task goes on in a fresh worker.
* **A run past its time limit**: the pool kills that worker at the limit, fails that run with
  :class:`~finroll.sweep.timelimit.RunTimeoutError` and goes on with the rest of its task in a
  fresh worker. Other workers are not touched. Killing the process stops any run, also one
  stuck inside a C call, and leaves no half-done state behind (an exception raised into a
  solver's C code can).

Workers ignore SIGINT (the pool ends them when the campaign stops) and exit when the
campaign process is gone.
"""

from __future__ import annotations

import collections
import contextlib
import os
import signal
import threading
import time
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from multiprocessing.connection import Connection, wait
from typing import Any

from finroll.sweep.plan import Run, Task
from finroll.sweep.timelimit import RunTimeoutError
from finroll.sweep.worker import run_task

__all__ = ["PoolError", "PoolWarning", "WorkerDiedError", "WorkerPool"]

#: Times a run may kill its worker before it is failed.
CRASH_ATTEMPTS = 2
#: Tries to start a worker, a forkserver that died being replaced in between.
START_ATTEMPTS = 3
#: Time a new worker may take to say it is ready, beyond the run time limit [s] (a child
#: interpreter of :mod:`finroll.sweep.isolated` imports finroll and CasADi first).
STARTUP_S = 120.0

Outcome = tuple[tuple[Run, ...], list[dict[str, Any]] | BaseException]


class WorkerDiedError(RuntimeError):
    """A run whose worker process died while it ran, every time it was tried."""


class PoolError(OSError):
    """The local pool cannot start worker processes (the campaign stops; rows are kept).

    An ``OSError``: the command line reports it in one line and exits 1, as a full disk.
    """


class PoolWarning(UserWarning):
    """The pool lost its forkserver and replaced it: the runs in flight run again."""


def _watch_parent(pid: int, period: float = 1.0) -> None:
    """Exit when the campaign process ``pid`` is gone (a killed campaign leaves no worker)."""

    def watch() -> None:
        while True:
            time.sleep(period)
            try:
                os.kill(pid, 0)
            except (ProcessLookupError, PermissionError):  # gone, or the pid was reused
                os._exit(1)

    threading.Thread(target=watch, name="finroll-watch-parent", daemon=True).start()


def serve(conn: Connection, parent: int) -> None:
    """A worker process's main loop: run each task received, report starts and rows.

    When the campaign no longer listens (its end of the pipe closed: it stopped this worker,
    or took it for dead when its forkserver died), the worker exits at once, quietly.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _watch_parent(parent)

    def send(message: tuple[Any, ...]) -> None:
        try:
            conn.send(message)
        except (OSError, EOFError):  # nobody listens: nothing to report to, nothing to keep
            os._exit(0)

    def started(run: Run | None) -> None:
        send(("start", None if run is None else run.key))

    send(("ready",))
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            run_task(task, None, started, lambda row: send(("row", row)))
            send(("done",))
        except Exception as exc:  # outside any run: a row that does not pickle
            send(("error", f"{type(exc).__name__}: {exc}"))


@dataclass
class _Worker:
    proc: Any
    conn: Connection
    task: Task | None = None
    current: str | None = None  # key of the run in progress (None: the reference)
    since: float = 0.0
    ready: bool = False  # it has said so: its interpreter is up (the limit counts from then)
    finished: set[str] = field(default_factory=set)


def _describe_exit(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class WorkerPool:
    """Up to ``workers`` processes of the multiprocessing context ``ctx``.

    Parameters
    ----------
    ctx : multiprocessing context
    workers : int
    run_timeout : float, optional
        Time limit of each run [s] (and of the passive reference of a task); the worker of a
        run past it is killed.
    """

    def __init__(self, ctx: Any, workers: int, run_timeout: float | None = None) -> None:
        self._ctx, self._n, self._timeout = ctx, workers, run_timeout
        self._warned = False

    def _start(self) -> _Worker:
        """A new worker; a forkserver that died is replaced (a warning says so, once)."""
        for attempt in range(START_ATTEMPTS):
            here, there = self._ctx.Pipe()
            proc = self._ctx.Process(
                target=serve,
                args=(there, os.getpid()),
                name="finroll-sweep-worker",
                daemon=True,
            )
            try:
                proc.start()
            except (EOFError, OSError) as exc:  # the forkserver is gone mid-request
                here.close()
                there.close()
                if attempt == START_ATTEMPTS - 1:
                    raise PoolError(
                        f"cannot start a worker process ({type(exc).__name__}: {exc}); the "
                        "runs stored so far are kept: run the same command to resume"
                    ) from None
                self._forkserver_lost()
                time.sleep(0.1 * (attempt + 1))  # ensure_running then sees it dead, starts one
                continue
            there.close()
            return _Worker(proc, here)
        raise AssertionError("unreachable")  # pragma: no cover

    def _forkserver_lost(self) -> None:
        if not self._warned:
            self._warned = True
            warnings.warn(
                "the forkserver of the local pool died (killed?): a new one is started, and "
                "the runs that were in flight run again",
                PoolWarning,
                stacklevel=2,
            )

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        """Run ``tasks``; yield ``(runs, rows)`` as rows arrive, ``(runs, error)`` for failures."""
        queue = collections.deque(tasks)
        crashes: collections.Counter[str | None] = collections.Counter()
        workers: list[_Worker] = []
        try:
            while queue or any(w.task for w in workers):
                for w in [w for w in workers if w.task is None and not w.proc.is_alive()]:
                    if _stop(w):  # its forkserver died while it was idle: it is replaced too
                        self._forkserver_lost()
                    workers.remove(w)  # died between tasks (the OOM killer): replaced below
                while queue and (any(w.task is None for w in workers) or len(workers) < self._n):
                    idle = next((w for w in workers if w.task is None), None)
                    if idle is None:
                        idle = self._start()
                        workers.append(idle)
                    idle.task, idle.current, idle.since = queue.popleft(), None, time.monotonic()
                    idle.finished = set()
                    try:
                        idle.conn.send(idle.task)
                    except OSError:  # it died just now: its sentinel tells, the task is requeued
                        pass
                busy = [w for w in workers if w.task is not None]
                ready = wait(
                    [w.conn for w in busy] + [w.proc.sentinel for w in busy],
                    timeout=self._wait_time(busy),
                )
                for w in busy:
                    if w.conn in ready or w.proc.sentinel in ready:
                        yield from self._receive(w)  # what it sent before it exited
                    died = w.proc.sentinel in ready
                    if w.task is not None and (died or self._late(w)):
                        yield from self._lost(w, not died, queue, crashes)
                        workers.remove(w)
        finally:
            for w in workers:
                _stop(w)

    def _limit(self, w: _Worker) -> float:
        assert self._timeout is not None
        return self._timeout if w.ready else self._timeout + STARTUP_S

    def _wait_time(self, busy: list[_Worker]) -> float | None:
        if self._timeout is None:
            return None
        due = min(w.since + self._limit(w) for w in busy)
        return max(0.0, due - time.monotonic()) + 0.005

    def _late(self, w: _Worker) -> bool:
        return self._timeout is not None and time.monotonic() - w.since > self._limit(w)

    def _receive(self, w: _Worker) -> Iterator[Outcome]:
        assert w.task is not None
        while w.task is not None and w.conn.poll():
            try:
                msg = w.conn.recv()
            except (EOFError, OSError):  # the worker is gone: its sentinel says how
                return
            if msg[0] == "ready":  # the start of its interpreter is not the run's time
                w.ready, w.since = True, time.monotonic()
            elif msg[0] == "start":
                w.current, w.since = msg[1], time.monotonic()
            elif msg[0] == "row":
                run = next(r for r in w.task.runs if r.key == msg[1]["key"])
                w.finished.add(run.key)
                yield (run,), [msg[1]]
            elif msg[0] == "done":
                w.task = None
            else:  # "error"
                left = tuple(r for r in w.task.runs if r.key not in w.finished)
                w.task = None
                yield left, RuntimeError(msg[1])

    def _lost(
        self,
        w: _Worker,
        late: bool,
        queue: collections.deque[Task],
        crashes: collections.Counter[str | None],
    ) -> Iterator[Outcome]:
        """The worker died or ran late: fail or retry the run it was in, requeue the rest."""
        assert w.task is not None
        if _stop(w):
            self._forkserver_lost()
        task, key = w.task, w.current
        left = tuple(r for r in task.runs if r.key not in w.finished)
        w.task = None
        if late:
            error: BaseException = RunTimeoutError(
                f"the run took longer than {self._timeout:g} s (run timeout); its worker was "
                "stopped"
            )
        else:
            who = key if key is not None else f"reference {task.point}"
            crashes[who] += 1
            count = crashes[who]
            if count < CRASH_ATTEMPTS:
                queue.appendleft(replace(task, runs=left))
                return
            error = WorkerDiedError(
                f"the worker process died ({_describe_exit(w.proc.exitcode)}) "
                f"while running this run, {count} times"
            )
        if key is None:  # the passive reference: every run of the task needs it
            yield left, type(error)(f"passive reference: {error}")
            return
        culprit = tuple(r for r in left if r.key == key)
        rest = tuple(r for r in left if r.key != key)
        yield culprit, error
        if rest:
            queue.appendleft(replace(task, runs=rest))


def _stop(w: _Worker) -> bool:
    """End a worker: ask an idle one to exit, kill a busy one; wait for it.

    Returns True when the worker was alive although its exit had been reported: its
    forkserver died (the forkserver reports a worker's exit, and its death reads as the
    exit of every worker it started). Such a worker is killed by its pid, which is still
    its own: its end of the pipe is open, so it has not exited.
    """
    if w.proc.is_alive() and w.task is None:
        try:
            w.conn.send(None)
        except OSError:
            pass
        w.proc.join(timeout=2.0)
    if w.proc.is_alive():
        w.proc.kill()
        w.proc.join(timeout=5.0)
    orphan = False
    try:
        orphan = not w.conn.poll()  # no EOF: the worker still holds its end of the pipe
    except (OSError, EOFError):
        pass
    if orphan and w.proc.pid is not None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(w.proc.pid, signal.SIGKILL)
    w.conn.close()
    return orphan
