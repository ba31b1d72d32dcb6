"""Running a campaign: plan, skip what is stored, execute the rest, write table and summary.

Output folder ``OUT``::

    runs/            the incremental store (:mod:`finroll.sweep.store`), the resume state
    results.parquet  one row per run of this config, in plan order (``.csv`` without pyarrow)
    summary.csv  summary.md  summary.png
    campaign.toml    a copy of the config that produced them (when read from a file)

Everything that can be checked is checked before any run starts: the config, the size of
the campaign (at most ``max_runs``, counted without planning it), the output folder (a
folder, writable, no symbolic link where an output file goes), the scheduler address, and
each controller, built once.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError, ScenarioError
from finroll.io import atomic_write_bytes, refused_link
from finroll.sweep.backends import (
    Backend,
    DaskBackend,
    ProcessBackend,
    SerialBackend,
    check_scheduler_address,
)
from finroll.sweep.config import SweepConfig, load_sweep_config
from finroll.sweep.plan import (
    Run,
    Task,
    axis_sizes,
    count_runs,
    group_tasks,
    longest_first,
    plan_runs,
)
from finroll.sweep.progress import Progress
from finroll.sweep.store import ResultStore, default_format, write_table
from finroll.sweep.summary import SUMMARY_FILES, write_summary
from finroll.sweep.timelimit import RunTimeoutError, TimeLimit
from finroll.sweep.worker import failed_row, resolve_controller

__all__ = [
    "MAX_RUNS",
    "CampaignReport",
    "check_out_folder",
    "check_size",
    "preflight",
    "read_results",
    "run_campaign",
]

#: Largest campaign run without raising ``max_runs``. Planning costs about 0.3 ms and 1.5 kB
#: per run (12 000 runs: 3.6 s), and every stored row is held in memory while it runs.
MAX_RUNS = 100_000


@dataclass(frozen=True)
class CampaignReport:
    """What a call of :func:`run_campaign` did.

    Attributes
    ----------
    name : str
    total : int
        Runs in the campaign.
    skipped : int
        Runs already stored when it started (not run again).
    ran : int
        Runs executed by this call.
    failed : int
        Failed runs in the final table (from this call or earlier ones).
    stale : int
        Stored rows whose keys are not in this config (kept in ``runs/``, not in results).
    elapsed_s : float [s]
    backend : str
    workers : int
    results : Path
        The results table.
    summary : tuple of Path
    """

    name: str
    total: int
    skipped: int
    ran: int
    failed: int
    stale: int
    elapsed_s: float
    backend: str
    workers: int
    results: Path
    summary: tuple[Path, ...]

    @property
    def complete(self) -> bool:
        """True when every run of the campaign is in the table."""
        return self.skipped + self.ran >= self.total


def check_size(cfg: SweepConfig, max_runs: int = MAX_RUNS) -> int:
    """The number of runs of ``cfg`` (counted, not planned); an error above ``max_runs``."""
    n = count_runs(cfg)
    if n > max_runs:
        sizes = " x ".join(f"{v:,} {k}" for k, v in axis_sizes(cfg).items() if v > 1)
        raise FinrollError(
            f"campaign {cfg.name!r} has {n:,} runs ({sizes}), more than the "
            f"limit of {max_runs:,}: check the axes, or raise the limit "
            "(--max-runs)"
        )
    return n


def preflight(runs: list[Run], run_timeout: float | None = None) -> None:
    """Build each controller once on the first scenario, here, before any work is sent.

    Raises
    ------
    ScenarioError
        Naming ``controllers.LABEL.options`` (or ``axes.controllers``) when a controller
        is not a controller class, rejects its options, needs a module that is not
        installed, raises while it is built (or takes longer than ``run_timeout``), or
        samples at another ``Ts`` than the scenario (or has none).
    """
    from finroll.controllers.registry import make_controller
    from finroll.simulation.harness import check_sample_time

    first: dict[str, Run] = {}
    for run in runs:
        first.setdefault(run.entry.label, run)
    for run in first.values():
        entry = run.entry
        where = f"controllers.{entry.label}.options" if entry.options else "axes.controllers"
        limit = TimeLimit(run_timeout)
        try:
            with limit:
                limit.restart()
                cls = resolve_controller(entry.controller)
                problem = run.scenario.resolve().problem
                controller = make_controller(cls, problem, **dict(entry.options))
                check_sample_time(controller, problem.Ts)
        except Exception as exc:  # a user's class may raise anything while it is built
            text = str(exc) if isinstance(exc, FinrollError) else f"{type(exc).__name__}: {exc}"
            if limit.fired and not isinstance(exc, RunTimeoutError):
                text = f"RunTimeoutError: {limit.message} (it surfaced as {text})"
            raise ScenarioError(f"{where}: controller {entry.label!r}: {text}") from None


def check_out_folder(out: Path, fmt: str) -> None:
    """``out`` is (or can be) a folder, and no output file in it is a symbolic link."""
    if out.exists() and not out.is_dir():
        raise FinrollError(f"{out}: is a file; the output folder of a campaign is a folder")
    for name in (f"results.{fmt}", *SUMMARY_FILES, "campaign.toml", "runs"):
        if (out / name).is_symlink():
            raise refused_link(out / name)


def _backend(
    workers: int | None,
    scheduler: str | None,
    client: Any,
    start_method: str | None,
    run_timeout: float | None,
) -> Backend:
    if client is not None or scheduler is not None:
        return DaskBackend(scheduler, client, run_timeout)
    if workers == 0:
        return SerialBackend(run_timeout)
    return ProcessBackend(workers, start_method, run_timeout)


def read_results(out: str | Path, config: SweepConfig | str | Path | None = None) -> list[dict]:
    """The stored rows of ``OUT/runs``: of ``config`` in plan order, or all of them.

    Read-only: works while a campaign is writing there (it sees the rows stored so far).
    """
    rows = ResultStore(Path(out) / "runs", readonly=True).rows()
    if config is None:
        return list(rows.values())
    cfg = config if isinstance(config, SweepConfig) else load_sweep_config(config)
    return [rows[r.key] for r in plan_runs(cfg) if r.key in rows]


def run_campaign(
    config: SweepConfig | str | Path,
    out: str | Path | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    fmt: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    batch_rows: int = 200,
    start_method: str | None = None,
    on_row: Callable[[dict[str, Any]], Any] | None = None,
    run_timeout: float | None = None,
    max_runs: int = MAX_RUNS,
    task_runs: int | None = None,
    run_cost: Mapping[str, float] | None = None,
) -> CampaignReport:
    """Run every run of ``config`` that ``out`` does not hold yet.

    Parameters
    ----------
    config : SweepConfig or path
        The campaign (a path is read with :func:`~finroll.sweep.config.load_sweep_config`).
    out : path, optional
        Output folder; default ``sweeps/<campaign name>``.
    workers : int, optional
        Local processes (default: all CPUs); 0 runs in this process.
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (needs ``finroll[cluster]``).
    client : distributed.Client, optional
        An existing Dask client (e.g. of a ``LocalCluster``); left open.
    fmt : {"parquet", "csv"}, optional
        Table format; default Parquet when pyarrow is installed, else CSV.
    retry_failed : bool
        Also run again the runs stored as failed (their new rows supersede the old).
    progress : bool
        Show the progress bar on stderr (labelled with the campaign's name; drawn only on a
        terminal).
    batch_rows : int
        Rows per part file of the store (each row is durable as soon as it finishes).
    start_method : {"forkserver", "spawn"}, optional
        Start method of the local pool.
    on_row : callable, optional
        Called with each row after it is stored (an exception stops the campaign; what
        was stored stays).
    run_timeout : float, optional
        Time limit of each run [s] (controller build and simulation); default the config's
        ``campaign.run_timeout_s``; none when both are None. A run past it fails with
        ``RunTimeoutError`` (on Dask too: each task then runs in child interpreters of its
        worker, :mod:`finroll.sweep.isolated`).
    max_runs : int
        Refuse a campaign of more runs (:data:`MAX_RUNS`).
    task_runs : int, optional
        At most this many runs per work unit (:func:`~finroll.sweep.plan.group_tasks`);
        default: every controller of a scenario point in one.
    run_cost : mapping, optional
        Controller name -> time per simulated second [s/s]: the work units start longest
        first (:func:`~finroll.sweep.plan.longest_first`); default: plan order.

    Returns
    -------
    CampaignReport

    Raises
    ------
    FinrollError
        Before any run starts, for a bad config, a campaign above ``max_runs``, an output
        folder that cannot be used, or a bad scheduler address.
    """
    t0 = time.perf_counter()
    if not isinstance(config, SweepConfig):
        config = load_sweep_config(config)
    source = Path(config.source)
    out = Path(out) if out is not None else Path("sweeps") / config.name
    fmt = fmt or default_format()
    run_timeout = run_timeout if run_timeout is not None else config.run_timeout_s
    if scheduler is not None and client is None:
        check_scheduler_address(scheduler)
    check_size(config, max_runs)
    check_out_folder(out, fmt)
    runs = plan_runs(config)
    keys = {r.key for r in runs}
    be: Backend | None = None
    with ResultStore(out / "runs", fmt, batch_rows) as store:
        stored = store.rows()
        todo = [
            r
            for r in runs
            if r.key not in stored or (retry_failed and stored[r.key].get("status") != "ok")
        ]
        again = {r.key for r in todo}
        stopped = [k for k in keys - again if stored.get(k, {}).get("status") not in (None, "ok")]
        n_failed = len(stopped)
        if todo:
            preflight(todo, run_timeout)
            be = _backend(workers, scheduler, client, start_method, run_timeout)
        bar = Progress(
            len(runs),
            len(runs) - len(todo),
            n_failed,
            label=config.name,
            enabled=progress and bool(todo),
        )
        try:
            if be is not None:
                tasks = group_tasks(todo, task_runs)
                if run_cost:
                    tasks = longest_first(tasks, run_cost)
                _execute(be, tasks, store, bar, on_row)
        finally:
            bar.close()
            if isinstance(be, DaskBackend):
                be.close()
        stored = store.rows()
    rows = [stored[r.key] for r in runs if r.key in stored]
    results = write_table(out / f"results.{fmt}", rows, fmt) if rows else out / f"results.{fmt}"
    summary = write_summary(rows, out, title=f"finroll sweep {config.name}") if rows else []
    copy = out / "campaign.toml"
    if source.is_file() and not (copy.exists() and os.path.samefile(source, copy)):
        atomic_write_bytes(copy, source.read_bytes(), follow_symlinks=False)
    return CampaignReport(
        name=config.name,
        total=len(runs),
        skipped=len(runs) - len(todo),
        ran=len(todo),
        failed=sum(1 for r in rows if r.get("status") != "ok"),
        stale=sum(1 for k in stored if k not in keys),
        elapsed_s=time.perf_counter() - t0,
        backend=be.name if be else "none",
        workers=be.workers if be else 0,
        results=results,
        summary=tuple(summary),
    )


def _execute(
    be: Backend,
    tasks: list[Task],
    store: ResultStore,
    bar: Progress,
    on_row: Callable[[dict[str, Any]], Any] | None,
) -> None:
    def keep(rows: list[dict[str, Any]]) -> None:
        for row in rows:
            store.append(row)
            if on_row is not None:
                on_row(row)
        bar.update(len(rows), failed=sum(1 for r in rows if r.get("status") != "ok"))

    if isinstance(be, SerialBackend):  # runs in this process: a crash takes it down
        be.attach(
            lambda task, run: store.set_in_flight(_crash_rows(task, run)), lambda r: keep([r])
        )
    outcomes = be.results(tasks)
    try:
        for runs, outcome in outcomes:
            if isinstance(outcome, BaseException):
                message = f"{type(outcome).__name__}: {outcome}"
                keep([failed_row(r, message) for r in runs])
            else:
                keep(outcome)
    finally:
        outcomes.close()  # type: ignore[attr-defined]


def _crash_rows(task: Task, run: Run | None) -> list[dict[str, Any]]:
    """The rows of ``run`` (None: of the task's passive reference, every run of the task)
    should the campaign process die while it runs (``--workers 0``)."""
    why = (
        "WorkerDiedError: the campaign process died while running this run in it (--workers "
        "0; a crash in the run?)"
    )
    if run is None:
        return [failed_row(r, f"passive reference: {why}") for r in task.runs]
    return [failed_row(run, why)]
