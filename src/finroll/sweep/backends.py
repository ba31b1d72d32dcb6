"""Where tasks run: in this process, on a local process pool, or on a Dask cluster.

Every backend has ``results(tasks)``, a generator of ``(task, rows or exception)`` in order of
completion, and ``workers``. Closing the generator (an interrupt, an error in the caller)
cancels what has not started.

Local pool: :class:`concurrent.futures.ProcessPoolExecutor` in a ``forkserver`` context (spawn
where there is none), never ``fork``: CasADi, OpenMP and BLAS state does not survive a fork
of a process that has used them. The forkserver imports the simulation modules once
(:data:`~finroll.sweep.worker.PRELOAD`) and forks each worker from that clean process, so a
pool starts in a fraction of a second instead of re-importing CasADi in every worker. A worker
that dies (a segfault in a solver, the OOM killer) breaks the whole pool; the backend then
restarts it, re-runs the tasks that were not running, and re-runs each task that was running
alone: a task that kills its worker alone is reported as failed, the others go on.

Workers run with single-threaded BLAS and OpenMP (``OMP_NUM_THREADS=1`` and friends, unless
the environment sets them), as the Dask nanny does for its workers: N processes do not
oversubscribe the cores with N BLAS threads each, and, because a multi-threaded BLAS sums in
another order, a run's numbers are then bit-identical on the local pool and on a Dask
cluster of the same machine type. In-process runs (:class:`SerialBackend`) use this
process's BLAS threads and agree with them to rounding (about 1e-16 relative).
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any, Protocol

from finroll.errors import FinrollError
from finroll.sweep.plan import Task
from finroll.sweep.worker import PRELOAD, execute_task

__all__ = ["THREAD_VARIABLES", "Backend", "DaskBackend", "ProcessBackend", "SerialBackend",
           "WorkerDiedError"]  # fmt: skip

#: Environment variables set to "1" (when unset) for local workers.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")  # fmt: skip

Outcome = tuple[Task, list[dict[str, Any]] | BaseException]


class WorkerDiedError(RuntimeError):
    """A task whose worker process died while it ran alone on it."""


class Backend(Protocol):
    """What the campaign needs from a backend."""

    name: str
    workers: int

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]: ...


class SerialBackend:
    """Run tasks one after the other in this process (debugging, tests)."""

    name = "serial"
    workers = 1

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        for task in tasks:
            yield task, execute_task(task)


def _watch_parent(pid: int, period: float = 1.0) -> None:
    """Worker initializer: exit when the campaign process ``pid`` is gone.

    A pool worker waits for work forever; if the campaign is killed (SIGKILL, or a SIGTERM
    nobody handled) its workers would be left behind, each holding a core's worth of memory.
    """

    def watch() -> None:
        while True:
            time.sleep(period)
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:  # pragma: no cover - the pid was reused by another user
                os._exit(1)

    threading.Thread(target=watch, name="finroll-watch-parent", daemon=True).start()


def _tracked(marker: str, task: Task) -> list[dict[str, Any]]:
    """Run a task with a marker file present while it runs (left behind if the worker dies)."""
    path = Path(marker)
    path.touch()
    try:
        return execute_task(task)
    finally:
        path.unlink(missing_ok=True)


@contextlib.contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Processes started inside see :data:`THREAD_VARIABLES` = 1 (unless set already)."""
    added = [k for k in THREAD_VARIABLES if k not in os.environ]
    for k in added:
        os.environ[k] = "1"
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def _context(method: str | None) -> Any:
    methods = mp.get_all_start_methods()
    method = method or ("forkserver" if "forkserver" in methods else "spawn")
    if method not in methods or method == "fork":
        raise FinrollError(f"start method {method!r}: use one of "
                           f"{[m for m in methods if m != 'fork']}")  # fmt: skip
    ctx = mp.get_context(method)
    if method == "forkserver":
        from multiprocessing import forkserver

        ctx.set_forkserver_preload(list(PRELOAD))
        with _single_threaded_children():  # the server's environment is its children's
            forkserver.ensure_running()
    return ctx


class ProcessBackend:
    """A local process pool of ``workers`` processes.

    Parameters
    ----------
    workers : int, optional
        Number of processes; default the CPUs this process may use.
    start_method : {"forkserver", "spawn"}, optional
        Default ``forkserver`` where available.
    """

    name = "process"

    def __init__(self, workers: int | None = None, start_method: str | None = None) -> None:
        self.workers = int(workers or _cpu_count())
        if self.workers < 1:
            raise FinrollError(f"--workers {self.workers}: must be >= 1")
        self._ctx = _context(start_method)

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        todo, suspects = list(tasks), []
        while todo:
            todo, running = yield from self._round(todo, self.workers)
            suspects += running
        for task in suspects:  # each alone: a second death is the task's own
            _, running = yield from self._round([task], 1)
            if running:
                yield task, WorkerDiedError("the worker process died while running this task alone")

    def _round(self, tasks: list[Task], workers: int) -> Iterator[Any]:
        """Run ``tasks``; on a broken pool return (not started, running) tasks."""
        with tempfile.TemporaryDirectory(prefix="finroll-sweep-") as tmp:
            pool = ProcessPoolExecutor(
                min(workers, len(tasks)),
                mp_context=self._ctx,
                initializer=_watch_parent,
                initargs=(os.getpid(),),
            )
            futures: dict[Future, int] = {}
            try:
                with _single_threaded_children():  # spawn starts processes on submit
                    for i, task in enumerate(tasks):
                        futures[pool.submit(_tracked, os.path.join(tmp, str(i)), task)] = i
                pending = set(futures)
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in done:
                        exc = fut.exception()
                        if isinstance(exc, BrokenProcessPool):
                            continue
                        yield tasks[futures[fut]], exc if exc is not None else fut.result()
                        del futures[fut]
                    if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
                        running = {int(p.name) for p in Path(tmp).iterdir()}
                        left = sorted(futures.values())
                        return ([tasks[i] for i in left if i not in running],
                                [tasks[i] for i in left if i in running])  # fmt: skip
                return [], []
            finally:
                procs = list((getattr(pool, "_processes", None) or {}).values())
                pool.shutdown(wait=False, cancel_futures=True)
                if futures:  # interrupted or broken: do not wait for runs nobody will read
                    for proc in procs:
                        if proc.is_alive():
                            proc.terminate()


class DaskBackend:
    """Tasks submitted to a ``dask.distributed`` scheduler.

    Parameters
    ----------
    address : str, optional
        Scheduler address, e.g. ``"tcp://10.0.0.5:8786"``; a client is made and closed.
    client : distributed.Client, optional
        An existing client (e.g. of a ``LocalCluster``), used and left open.

    Every worker needs finroll (same version) installed: tasks are sent by reference.
    """

    name = "dask"

    def __init__(self, address: str | None = None, client: Any = None) -> None:
        try:
            import distributed
        except ImportError:
            raise FinrollError(
                "--scheduler needs dask.distributed: pip install 'finroll[cluster]'"
            ) from None
        self._distributed = distributed
        self._own = client is None
        if client is None:
            try:
                client = distributed.Client(address, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise FinrollError(f"--scheduler {address}: cannot connect: {exc}") from None
        self.client = client
        self.workers = max(1, sum(client.nthreads().values()))

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        futures = self.client.map(execute_task, list(tasks), pure=False)
        index = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        left = set(index)
        try:
            for fut in self._distributed.as_completed(futures):
                left.discard(fut.key)
                try:
                    outcome: Any = fut.result()
                except Exception as exc:  # a KilledWorker, a lost connection
                    outcome = exc
                fut.release()
                yield index[fut.key], outcome
        finally:
            if left:
                self.client.cancel([f for f in futures if f.key in left])

    def close(self) -> None:
        """Close the client if this backend made it."""
        if self._own:
            self.client.close()


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
