"""The ``finroll sweep`` subcommand: ``finroll sweep CONFIG.toml [--out DIR] [--workers N]
[--scheduler ADDRESS] [--run-timeout S] [--max-runs N]``.

Registered on the main parser by :func:`add_sweep_command`; also runnable on its own as
``python -m finroll.cli.sweep CONFIG.toml ...``. Exit codes: 0 when every run of the campaign
is in the table and none failed, 1 when some runs failed (they are recorded with their
error) or the campaign could not go on (a disk error), 2 for a usage error (a bad config
names the key; checked before any run starts), 130 when interrupted and 143 when terminated
(SIGTERM); what was finished is stored: run the same command again to resume. Every error
is one line on stderr; so is each warning (a store file moved to quarantine).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
import threading
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from finroll.cli.checks import estimator_option, integer_at_least
from finroll.errors import FinrollError

__all__ = ["add_sweep_command", "cmd_sweep", "main"]


_workers = integer_at_least(0)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 [s], got {text!r}")
    return value


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _show_warning(
    message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None
) -> None:
    print(f"finroll sweep: warning: {_one_line(str(message))}", file=sys.stderr)


@contextlib.contextmanager
def _terminate_cleanly() -> Iterator[None]:
    """SIGTERM raises SystemExit(143) here, so the pool is shut down and the store closed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run (or resume) a campaign and print its summary.

    Errors are one line (a :class:`FinrollError`: exit 2); an ``OSError`` once runs have
    started (a full disk) is printed here and exits 1.
    """
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            return _sweep(args)
        except FinrollError as exc:
            raise FinrollError(_one_line(str(exc))) from None
        except OSError as exc:
            print(f"finroll sweep: error: {_one_line(str(exc))}", file=sys.stderr)
            return 1


def _dry_run(cfg: Any, out: Path, args: argparse.Namespace) -> int:
    from finroll.sweep import plan_runs, preflight, read_results
    from finroll.sweep.campaign import check_out_folder, check_size
    from finroll.sweep.store import default_format

    n = check_size(cfg, args.max_runs)
    check_out_folder(out, args.format or default_format())
    runs = plan_runs(cfg)
    stored = {r["key"] for r in read_results(out, cfg)} if (out / "runs").is_dir() else set()
    todo = [r for r in runs if r.key not in stored]
    if todo:
        preflight(todo, args.run_timeout or cfg.run_timeout_s)
    print(
        f"{cfg.name}: {n} runs ({n // len(cfg.controllers)} scenario points, "
        f"{len(cfg.controllers)} controllers); {n - len(todo)} stored in {out}, "
        f"{len(todo)} to run"
    )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from finroll.sweep import format_markdown, load_sweep_config, run_campaign
    from finroll.sweep.backends import check_scheduler_address
    from finroll.sweep.summary import summarize

    if args.scheduler is not None and args.workers is not None:
        raise FinrollError(
            "--workers is for the local pool; with --scheduler the cluster's workers are used"
        )
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    cfg = load_sweep_config(args.config)
    if args.estimator is not None:
        from finroll.studies.at_sea import with_estimator

        cfg = with_estimator(cfg, args.estimator)
    out = Path(args.out) if args.out else Path("sweeps") / cfg.name
    if args.dry_run:
        return _dry_run(cfg, out, args)
    with _terminate_cleanly():
        report = run_campaign(
            cfg,
            out,
            workers=args.workers,
            scheduler=args.scheduler,
            fmt=args.format,
            retry_failed=args.retry_failed,
            progress=not args.no_progress,
            run_timeout=args.run_timeout,
            max_runs=args.max_runs,
        )
    from finroll.sweep.store import read_table

    rows = read_table(report.results) if report.results.exists() else []
    print(format_markdown(summarize(rows)), end="")
    print(
        f"\n{report.total} runs: {report.skipped} already stored, {report.ran} run now "
        f"({report.backend}, {report.workers} workers, {report.elapsed_s:.1f} s), "
        f"{report.failed} failed"
    )
    if report.stale:
        print(f"{report.stale} stored rows from other configs kept in {out / 'runs'}")
    for path in (report.results, *report.summary):
        print(f"wrote {path}")
    return 1 if report.failed else 0


def add_sweep_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``sweep`` on the ``add_subparsers()`` object of the main parser."""
    from finroll.sweep.campaign import MAX_RUNS

    p = subparsers.add_parser(
        "sweep",
        help="run a campaign (product of sweep axes) locally or on a Dask cluster",
        description="Run the product of the axes of CONFIG; resumes what OUT already holds.",
    )
    p.add_argument("config", metavar="CONFIG.toml", help="sweep config (docs/sweeps.md)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: sweeps/<name>)")
    p.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="local processes (default: all CPUs; 0: in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="dask.distributed scheduler, e.g. tcp://host:8786 (finroll[cluster]); tcp:// "
        "is unauthenticated: trusted networks only, or tls:// (docs/sweeps.md)",
    )
    p.add_argument(
        "--format",
        choices=("parquet", "csv"),
        help="table format (default: parquet if pyarrow is installed, else csv)",
    )
    p.add_argument(
        "--retry-failed", action="store_true", help="also run again the runs stored as failed"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    estimator_option(p)
    p.add_argument(
        "--run-timeout",
        type=_seconds,
        metavar="S",
        help="fail a run that takes longer than S seconds (default: the config's "
        "campaign.run_timeout_s, else no limit; on Dask each task then runs in child "
        "interpreters)",
    )
    p.add_argument(
        "--max-runs",
        type=integer_at_least(1),
        default=MAX_RUNS,
        metavar="N",
        help=f"refuse a campaign of more than N runs (default {MAX_RUNS})",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="check everything (config, size, output folder, controllers), print "
        "the number of runs, stored and to run, and exit",
    )
    p.set_defaults(func=cmd_sweep)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m finroll.cli.sweep``: the ``sweep`` subcommand on its own."""
    parser = argparse.ArgumentParser(prog="finroll")
    add_sweep_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return int(args.func(args) or 0)
    except FinrollError as exc:
        print(f"finroll sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("finroll sweep: interrupted; run the same command again to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
