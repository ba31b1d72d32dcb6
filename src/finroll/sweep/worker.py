"""What a worker does with a task: the passive reference, then each controller, one row each.

Roll reduction needs the passive run on the same waves. It is computed inside the task, by the
one runner of comparisons (:func:`finroll.simulation.comparison.run_against_reference`) on the
task's
scenario resolved once for the reference and the controllers, rather than as a separate row
joined afterwards: a row is then complete the moment it is written (a resumed or
partly failed campaign never has a roll reduction waiting for a missing passive row), and
the reference is simulated once per scenario point because the planner groups every
controller of a point into one task. A passive run costs about as much as a PID run (the
truth integration dominates), so the duplicate reference that a resume may recompute is cheap.

Exceptions never leave :func:`execute_task`: a failing run becomes a row with ``status =
"failed"`` and its error text, and the other runs of the task go on. A run that capsized or
diverged has that as its ``status``; the metrics of every run that is not "ok" are NaN, and a
passive reference that stopped early leaves the roll reductions NaN, with the reason in
``notes``, in every row of its task.

:func:`run_task` adds a per-run time limit in this process (``--workers 0``): a ``SIGALRM`` raises
:class:`RunTimeoutError` inside the run, which then fails like any run that raises
(:mod:`finroll.sweep.timelimit`); the local pool kills the worker instead.

A ``controller = "module:Class"`` entry imports ``module``: a sweep config is code, as a
Python script is. :func:`resolve_controller` accepts only a class with ``reset`` and
``step`` (the :class:`~finroll.controllers.base.Controller` protocol), checked before
anything of it is called.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from finroll.sweep.plan import Run, Task
from finroll.sweep.timelimit import RunTimeoutError, TimeLimit

if TYPE_CHECKING:
    from finroll.controllers.base import Controller, ControlProblem
    from finroll.simulation.comparison import Comparison, ControllerRun, RunRequest
    from finroll.simulation.result import SimResult

__all__ = ["PRELOAD", "execute_task", "failed_row", "resolve_controller", "run_task"]

#: Modules a forkserver imports once, so that every worker starts warm.
PRELOAD = (
    "finroll.simulation.harness",
    "finroll.simulation.metrics",
    "finroll.simulation.comparison",
    "finroll.controllers.registry",
    "finroll.controllers.baselines",
    "finroll.sweep.worker",
)


def resolve_controller(name: str) -> str | type:
    """A registry name as it is, an entry point ``"module:Class"`` as the class.

    Raises
    ------
    FinrollError
        The module does not import, has no such attribute, or the attribute is not a class
        with callable ``reset`` and ``step`` (nothing of it is called to find out).
    """
    if ":" not in name:
        return name
    from finroll.controllers.registry import load_class

    return load_class(name)


def _worker_id() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def failed_row(run: Run, message: str) -> dict[str, Any]:
    """The row of a run that produced no metrics."""
    return {
        **dict(run.labels),
        "status": "failed",
        "error_message": message,
        "run_wall_s": float("nan"),
        "worker": _worker_id(),
    }


def _describe(exc: BaseException) -> str:
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" ({last[0].filename.rsplit(os.sep, 1)[-1]}:{last[0].lineno})" if last else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _result_row(run: ControllerRun, reference: SimResult, is_reference: bool) -> dict[str, Any]:
    """The columns of a simulated run: outcome, error, notes, metrics (NaN unless ok).

    ``status`` is the run's outcome ("ok", "failed", "capsized", "diverged"); ``notes`` says
    why each NaN metric is NaN (``"metric: reason; ..."``) and, in every row of the task,
    ``"reference: ..."`` when the passive reference stopped early; ``msi_point_m`` is where
    ``msi_pct`` was evaluated, the deck edge of the truth plant; ``finroll_version`` and
    ``options_json`` (the controller's resolved options, :mod:`finroll.provenance`) say
    where the row came from.
    """
    from finroll import __version__
    from finroll.io import dumps_strict
    from finroll.simulation.metrics import deck_edge

    result = run.result
    assert result is not None and result.truth is not None  # the caller passes simulated runs
    metrics = dict(run.metrics)
    msi = metrics.pop("msi_pct")  # after the timing columns, as the rows have always had it
    row: dict[str, Any] = {**metrics, **run.timing, "msi_pct": msi}
    row["msi_point_m"] = deck_edge(result.truth)
    row["status"] = result.outcome
    row["error_message"] = result.error or ""
    row["notes"] = _notes(run.notes, reference, is_reference)
    row["finroll_version"] = __version__
    row["options_json"] = dumps_strict(run.options)  # resolved: defaults, gains, estimator
    return row


def _notes(notes: dict[str, str], reference: SimResult, is_reference: bool = False) -> str:
    """``"metric: reason; ..."``, with ``reference: ...`` when the reference stopped early."""
    if not reference.ok and not is_reference:
        from finroll.simulation.outcome import stop_clause

        stopped = stop_clause(reference.outcome, reference.error)
        notes = {**notes, "reference": f"the passive reference {stopped}"}
    return "; ".join(f"{k}: {why}" for k, why in notes.items())


def _ignore(*args: Any) -> None:
    pass


def _request(run: Run, reference: str) -> RunRequest:
    """The runner's request of a sweep run: a registry name or ``module:Class``, options;
    ``reference`` is the scenario's reference controller (``passive``; ``heading-pid`` on the
    container ship), whose plain entry reuses the reference run."""
    from finroll.controllers.registry import make_controller
    from finroll.simulation.comparison import RunRequest

    entry = run.entry

    def build(problem: ControlProblem) -> Controller:
        cls = resolve_controller(entry.controller)
        return make_controller(cls, problem, **dict(entry.options))

    plain = entry.controller == reference and not entry.options and not entry.estimator
    return RunRequest(entry.label, build, is_reference=plain, estimator=entry.estimator)


def execute_task(
    task: Task,
    on_start: Callable[[Run | None], Any] | None = None,
    on_row: Callable[[dict[str, Any]], Any] | None = None,
) -> list[dict[str, Any]]:
    """Simulate every run of ``task`` and return one row per run (same order).

    The runs are made by the one runner of "passive reference, then each controller"
    (:func:`finroll.simulation.comparison.run_against_reference`, not strict: every exception of a
    run
    is its row's error) on the task's scenario, resolved once.

    Parameters
    ----------
    task : Task
    on_start : callable, optional
        Called with None before the passive reference and with each run before it starts.
    on_row : callable, optional
        Called with each row as soon as it is made.

    Returns
    -------
    list of dict
        Key columns, ``status`` (the outcome: "ok", "failed", "capsized" or "diverged"),
        ``error_message`` ("" when ok), ``notes`` (why a metric is NaN and how a passive
        reference that stopped early stopped; "" when all is well), the metrics of
        :func:`~finroll.simulation.metrics.compute_metrics` against the passive reference (NaN for
        a run
        that is not ok), the :func:`~finroll.simulation.metrics.timing_summary`, ``msi_point_m``
        [m],
        ``run_wall_s`` [s] (controller build, simulation and metrics), ``reference_wall_s``
        [s] (the passive reference) and ``worker``.
    """
    from finroll.simulation.comparison import run_against_reference
    from finroll.simulation.run_size import DEFAULT_MEMORY_LIMIT_GB

    notify, emit = on_start or _ignore, on_row or _ignore
    rows: list[dict[str, Any]] = []
    clock: dict[str, float] = {"reference": time.perf_counter()}
    notify(None)

    def started(i: int | None) -> None:
        if i is None:
            return  # notified above, before the scenario is resolved
        clock.setdefault("reference_wall", time.perf_counter() - clock["reference"])
        notify(task.runs[i])
        clock["run"] = time.perf_counter()

    def finished(comparison: Comparison, i: int) -> None:
        run, reference = task.runs[i], comparison.reference
        done = comparison.runs[run.entry.label]
        try:
            if done.result is None:
                row = failed_row(run, _describe(done.exception or RuntimeError(done.error)))
                row["notes"] = _notes({}, reference)
            else:
                row = _result_row(done, reference, done.result is reference)
                row.update(dict(run.labels))
        except Exception as exc:  # a time limit that fired while the row was made
            row = failed_row(run, _describe(exc))
        row["run_wall_s"] = time.perf_counter() - clock["run"]
        row["reference_wall_s"] = clock["reference_wall"]
        row["worker"] = _worker_id()
        rows.append(row)
        emit(row)

    try:
        resolved = task.scenario.resolve()
        run_against_reference(
            resolved,
            [_request(r, resolved.reference) for r in task.runs],
            strict=False,
            on_start=started,
            on_done=finished,
            memory_limit_gb=DEFAULT_MEMORY_LIMIT_GB,
        )
    except Exception as exc:
        if "reference_wall" in clock:  # the reference was made: not its failure, pass it on
            raise
        return [failed_row(r, f"passive reference: {_describe(exc)}") for r in task.runs]
    return rows


def run_task(
    task: Task,
    run_timeout: float | None = None,
    on_start: Callable[[Run | None], Any] | None = None,
    on_row: Callable[[dict[str, Any]], Any] | None = None,
) -> list[dict[str, Any]]:
    """:func:`execute_task` with each run (and the reference) limited to ``run_timeout`` [s].

    A run past its limit raises :class:`~finroll.sweep.timelimit.RunTimeoutError` where it is
    and ends as a failed row; the next run gets a fresh limit. An alarm that comes between
    two runs (a limit shorter than the step from one to the next) fails the runs not done.
    The callbacks are shielded from the alarm (a row is never sent half-way), and
    ``on_row`` sees every row of the task, also those of a failed reference.
    """
    done: list[dict[str, Any]] = []
    with TimeLimit(run_timeout) as limit:

        def started(run: Run | None) -> None:
            with limit.shielded():
                limit.restart()
                if on_start is not None:
                    on_start(run)

        def finished(row: dict[str, Any]) -> None:
            with limit.shielded():
                error = str(row.get("error_message") or "")
                run = next((r for r in task.runs if r.key == row.get("key")), None)
                if limit.fired and row.get("status") == "ok" and run is not None:
                    # the alarm's exception was caught inside the run: it still ran too long
                    swallowed = f"RunTimeoutError: {limit.message} (caught inside the run)"
                    row = {**failed_row(run, swallowed), "run_wall_s": row.get("run_wall_s")}
                elif limit.fired and row.get("status") != "ok" and "RunTimeoutError" not in error:
                    surfaced = f"RunTimeoutError: {limit.message} (it surfaced as {error})"
                    row = {**row, "error_message": surfaced}
                done.append(row)
                if on_row is not None:
                    on_row(row)

        try:
            rows = execute_task(task, started, finished)
        except RunTimeoutError as exc:  # outside the handler of any run
            rows = done + [failed_row(r, f"RunTimeoutError: {exc}") for r in task.runs[len(done) :]]
        for row in rows[len(done) :]:  # made without being passed on (a failed reference)
            finished(row)
    return done
