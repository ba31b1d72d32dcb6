"""``finroll bench --peers``: print and write what :mod:`finroll.studies.peer_bench` measured."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import Any, TextIO

import numpy as np

from finroll.cli.bench_print import print_table, print_targets
from finroll.studies.peer_bench import GROUPS, LoopTiming, peer_targets, run_peer_bench

__all__ = ["cmd_peers"]


def cmd_peers(args: Any, out: TextIO, write_json: Callable[[Any, str], None]) -> int:
    """``finroll bench --peers``: checks, lockstep rows per run, targets; exit 1 on a wrong peer.

    ``args`` carries ``scenario``, ``steps``, ``repeats``, ``peer_groups`` and ``json`` (see
    ``finroll bench``).
    """
    groups = getattr(args, "peer_groups", None)
    bench = run_peer_bench(
        args.scenario,
        groups=groups if groups is not None else tuple(GROUPS),
        repeats=args.repeats,
        steps=args.steps,
        progress=lambda msg: print(f"  {msg}", file=sys.stderr, flush=True),
    )
    for group, why in bench.skipped.items():
        print(f"skipped {group}: {why}", file=out)
    checks = [
        {
            "peer": c.peer,
            "finroll": c.finroll,
            "max_diff_rad": c.max_diff,
            "tolerance_rad": c.tolerance,
            "steps": c.steps,
            "passed": c.passed,
        }
        for c in bench.checks
    ]
    print_table([{k: v for k, v in c.items() if k != "passed"} for c in checks], out)
    for c in bench.checks:
        print(f"{'pass' if c.passed else 'MISS'}  first move {c.peer} = {c.finroll}", file=out)
    print(file=out)
    print_settings(bench.settings, out)
    runs = [[_row(t) for t in run.values()] for run in bench.runs]
    for i, rows in enumerate(runs):
        print(f"lockstep run {i + 1} of {len(runs)}", file=out)
        print_table(rows, out)
    targets = peer_targets(bench)
    print_targets(targets, out)
    if args.json:
        payload = {
            "scenario": bench.scenario,
            "checks": checks,
            "runs": runs,
            "skipped": bench.skipped,
            "settings": bench.settings,
            "targets": [{**t.__dict__, "passed": t.passed} for t in targets],
        }
        write_json(payload, args.json)
    return 0 if all(c.passed for c in bench.checks) else 1


def print_settings(settings: dict[str, dict[str, object]], out: TextIO) -> None:
    """The NLP solver settings side by side: one line per option, a column per solver."""
    if not settings:
        return
    names = list(settings)
    keys = sorted({k for s in settings.values() for k in s})
    rows = [{"option": k, **{n: str(settings[n].get(k, "-")) for n in names}} for k in keys]
    print("NLP solver settings (finroll's beside the peers')", file=out)
    print_table(rows, out)
    print(file=out)


def _row(t: LoopTiming) -> dict[str, Any]:
    return {
        "controller": t.name,
        "wall_p50_ms": 1e3 * t.wall_p50,
        "cpu_p50_ms": 1e3 * t.cpu_p50,
        "solver_p50_ms": 1e3 * float(np.nanmedian(t.solver))
        if np.isfinite(t.solver).any()
        else math.nan,
        "wall_over_solver": t.overhead,
        "rms_roll_deg": t.rms_roll_deg,
    }
