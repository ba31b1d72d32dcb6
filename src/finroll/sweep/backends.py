"""Where tasks run: in this process, on a local process pool, or on a Dask cluster.

Every backend has ``results(tasks)``, a generator of ``(runs, rows)`` (rows of those runs)
and ``(runs, exception)`` (those runs failed with it) in order of completion, and
``workers``. Closing the generator (an interrupt, an error in the caller) cancels what has
not started.

Local pool: :class:`~finroll.sweep.pool.WorkerPool` processes in a ``forkserver`` context
(spawn where there is none), never ``fork``: CasADi, OpenMP and BLAS state does not survive a
fork of a process that has used them. The forkserver imports the simulation modules once
(:data:`~finroll.sweep.worker.PRELOAD`) and forks each worker from that clean process, so a
pool starts in a fraction of a second instead of re-importing CasADi in every worker. Rows
come back one by one as runs finish; a run that kills its worker (twice) or outlives its
time limit fails alone (see :mod:`finroll.sweep.pool`).

Workers run with single-threaded BLAS and OpenMP (``OMP_NUM_THREADS=1`` and friends, unless
the environment sets them), as the Dask nanny does for its workers: N processes do not
oversubscribe the cores with N BLAS threads each, and, because a multi-threaded BLAS sums in
another order, a run's numbers are then bit-identical on the local pool and on a Dask
cluster of the same machine type. In-process runs (:class:`SerialBackend`) use this
process's BLAS threads and agree with them to rounding (about 1e-16 relative).

Dask: ``tcp://`` carries pickled tasks and results without authentication or encryption;
anyone who can reach the scheduler can run code on the workers. Use it on a trusted network
only, or ``tls://`` addresses with Dask's security settings (``distributed.comm.tls.*`` in
the Dask config), which the client picks up. A task whose workers keep dying
(``KilledWorker``) is split into its runs, submitted one after the other, so that the run
that kills its workers fails and the others of its task do not (other tasks that shared a
dying worker count it against Dask's ``distributed.scheduler.allowed-failures``). Dask runs
tasks in worker threads, where no alarm can interrupt a run, so with a run time limit each
task runs in child interpreters of its Dask worker, killed at the limit
(:mod:`finroll.sweep.isolated`): the limit holds as on the local pool, for the price of
starting an interpreter per task.
"""

from __future__ import annotations

import collections
import contextlib
import functools
import multiprocessing as mp
import os
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from typing import Any, Protocol

from finroll.errors import FinrollError
from finroll.sweep.plan import Run, Task
from finroll.sweep.pool import WorkerDiedError, WorkerPool
from finroll.sweep.worker import PRELOAD, run_task

__all__ = [
    "THREAD_VARIABLES",
    "Backend",
    "DaskBackend",
    "ProcessBackend",
    "SerialBackend",
    "WorkerDiedError",
    "check_scheduler_address",
    "run_remote",
]

#: Environment variables set to "1" (when unset) for local workers.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

Outcome = tuple[tuple[Run, ...], list[dict[str, Any]] | BaseException]


class Backend(Protocol):
    """What the campaign needs from a backend."""

    name: str
    workers: int

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]: ...


class SerialBackend:
    """Run tasks one after the other in this process (debugging, tests).

    Parameters
    ----------
    run_timeout : float, optional
        Time limit of each run [s] (an alarm; this must be the main thread to enforce it).
    """

    name = "serial"
    workers = 1

    def __init__(self, run_timeout: float | None = None) -> None:
        self.run_timeout = run_timeout
        self._in_flight: Callable[[Task, Run | None], Any] | None = None
        self._on_row: Callable[[dict[str, Any]], Any] | None = None

    def attach(
        self,
        in_flight: Callable[[Task, Run | None], Any],
        on_row: Callable[[dict[str, Any]], Any],
    ) -> None:
        """Be told before each run starts (``None``: the task's passive reference) and hand
        each row on the moment it is made (then ``results()`` yields no rows): a run that
        crashes this process costs that run only
        (:meth:`~finroll.sweep.store.ResultStore.set_in_flight`), and the rows before it are
        stored."""
        self._in_flight, self._on_row = in_flight, on_row

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        for task in tasks:
            if self._in_flight is None:
                yield task.runs, run_task(task, self.run_timeout)
                continue
            started = functools.partial(self._in_flight, task)
            run_task(task, self.run_timeout, started, self._on_row)
            yield task.runs, []  # every row was handed to on_row as it was made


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
        raise FinrollError(
            f"start method {method!r}: use one of {[m for m in methods if m != 'fork']}"
        )
    ctx = mp.get_context(method)
    if method == "forkserver":
        from multiprocessing import forkserver

        ctx.set_forkserver_preload(list(PRELOAD))
        with _single_threaded_children():  # the server's environment is its children's
            forkserver.ensure_running()
    return ctx


class ProcessBackend:
    """A local pool of ``workers`` processes (:class:`~finroll.sweep.pool.WorkerPool`).

    Parameters
    ----------
    workers : int, optional
        Number of processes; default the CPUs this process may use.
    start_method : {"forkserver", "spawn"}, optional
        Default ``forkserver`` where available.
    run_timeout : float, optional
        Time limit of each run [s].
    """

    name = "process"

    def __init__(
        self,
        workers: int | None = None,
        start_method: str | None = None,
        run_timeout: float | None = None,
    ) -> None:
        self.workers = int(workers or _cpu_count())
        if self.workers < 1:
            raise FinrollError(f"--workers {self.workers}: must be >= 1")
        self._ctx = _context(start_method)
        self.run_timeout = run_timeout

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        pool = WorkerPool(self._ctx, min(self.workers, max(1, len(tasks))), self.run_timeout)
        with _single_threaded_children():  # spawn and forkserver children read it at start
            yield from pool.results(tasks)


def check_scheduler_address(address: str) -> str:
    """``address`` if it names a Dask scheduler in a known protocol, else a one-line error.

    ``host:port`` (no protocol) means ``tcp://``. Known: the protocols of the installed
    ``distributed`` (``tcp``, ``tls``, ``inproc``, ``ws``, ``wss``, ``ucx``, ...).
    """
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    try:
        from distributed.comm.registry import backends
    except ImportError:
        raise FinrollError(
            "--scheduler needs dask.distributed: pip install 'finroll[cluster]'"
        ) from None
    known = sorted(backends)
    if scheme not in backends:
        raise FinrollError(
            f"--scheduler {address!r}: unknown protocol {scheme!r} (known: "
            f"{', '.join(known)}; e.g. tcp://10.0.0.5:8786)"
        )
    if scheme != "inproc" and not re.fullmatch(r"\[?[\w.:-]+\]?(:\d+)?", rest):
        raise FinrollError(f"--scheduler {address!r}: expected {scheme}://HOST:PORT")
    return address


class DaskBackend:
    """Tasks submitted to a ``dask.distributed`` scheduler.

    Parameters
    ----------
    address : str, optional
        Scheduler address, e.g. ``"tcp://10.0.0.5:8786"``; a client is made and closed.
    client : distributed.Client, optional
        An existing client (e.g. of a ``LocalCluster``), used and left open.

    run_timeout : float, optional
        Time limit of each run [s]: each task then runs in child interpreters of its worker
        (:func:`~finroll.sweep.isolated.run_isolated`), the child of a run past it killed.

    Notes
    -----
    Every worker needs finroll (same version) installed: tasks are sent by reference.
    """

    name = "dask"

    def __init__(
        self, address: str | None = None, client: Any = None, run_timeout: float | None = None
    ) -> None:
        self.run_timeout = run_timeout
        try:
            import distributed
        except ImportError:
            raise FinrollError(
                "--scheduler needs dask.distributed: pip install 'finroll[cluster]'"
            ) from None
        self._distributed = distributed
        self._own = client is None
        if client is None:
            check_scheduler_address(str(address))
            try:
                client = distributed.Client(address, timeout="10s")
            except Exception as exc:  # OSError, TimeoutError, ValueError from a comm backend
                raise FinrollError(
                    f"--scheduler {address}: cannot connect: {type(exc).__name__}: {exc}"
                ) from None
        self.client = client
        self.workers = max(1, sum(client.nthreads().values()))

    def results(self, tasks: Sequence[Task]) -> Iterator[Outcome]:
        limit = [self.run_timeout] * len(tasks)
        futures = self.client.map(run_remote, list(tasks), limit, pure=False)
        index = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        pending = dict(zip(index, futures, strict=True))
        left: dict[str, collections.deque[Run]] = {}  # a single's key -> runs of its task left
        done = self._distributed.as_completed(futures)

        def submit_next(task: Task, runs: collections.deque[Run]) -> None:
            single = replace(task, runs=(runs.popleft(),))
            new = self.client.submit(run_remote, single, self.run_timeout, pure=False)
            index[new.key], pending[new.key], left[new.key] = single, new, runs
            done.add(new)

        try:
            for fut in done:
                task, runs = index.pop(fut.key), left.pop(fut.key, None)
                pending.pop(fut.key, None)
                try:
                    outcome: Any = fut.result()
                except Exception as exc:  # a KilledWorker, a lost connection
                    outcome = exc
                fut.release()
                if isinstance(outcome, BaseException) and len(task.runs) > 1:
                    # its runs one after the other, so that only a poisonous run fails
                    submit_next(task, collections.deque(task.runs))
                    continue
                yield task.runs, outcome
                if runs:
                    submit_next(task, runs)
        finally:
            if pending:
                self.client.cancel(list(pending.values()))

    def close(self) -> None:
        """Close the client if this backend made it."""
        if self._own:
            self.client.close()


def run_remote(task: Task, run_timeout: float | None) -> list[dict[str, Any]]:
    """What a Dask worker runs: the task here, or with a limit in child interpreters."""
    if run_timeout is None:
        return run_task(task)
    from finroll.sweep.isolated import run_isolated

    return run_isolated(task, run_timeout)


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
