"""Sweep speed-up from 1 to 2 local workers on the same 40-run campaign.

The campaign: ss5 base, sea states 5 and 6, five seeds, beam and bow-quartering seas, passive
and ``mpc-qp`` (one OSQP solve per step): 2 x 5 x 2 x 2 = 40 runs in 20 tasks (one per
scenario point: waves and passive reference shared by the controllers of a point). Each
timing is one whole :func:`~finroll.sweep.run_campaign` call into a fresh folder: planning,
preflight, pool start, the runs, the store, the results table and the summary. The
forkserver is started once before both timings (a cost a CLI call pays once, whatever N).

Run::

    python -m pytest benchmarks/bench_sweep.py -s                      # 600 s runs
    python -m pytest benchmarks/bench_sweep.py -s --benchmark-disable  # 60 s runs, smoke
    python benchmarks/bench_sweep.py --duration 600                    # script, same figure

``FINROLL_BENCH_SWEEP_DURATION`` [s] overrides the simulated duration of each run. The figure
is printed, never asserted (the target is 1.6 x on 2 cores).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from finroll.sweep import run_campaign, sweep_config_from_dict
from finroll.sweep.config import SweepConfig

TARGET = 1.6


def campaign(duration: float) -> SweepConfig:
    """The 40-run campaign with runs of ``duration`` [s] simulated time."""
    raw = {
        "campaign": {"name": "bench", "base": "ss5", "duration_s": duration,
                     "transient_s": min(120.0, duration / 3)},
        "axes": {"sea_states": [5, 6], "seeds": {"start": 1, "count": 5},
                 "headings_deg": [90.0, 135.0], "controllers": ["passive", "mpc-qp"]},
    }  # fmt: skip
    return sweep_config_from_dict(raw)


def _timed(cfg: SweepConfig, workers: int, root: Path) -> tuple[float, list[dict[str, Any]]]:
    from finroll.sweep.store import read_table

    t0 = time.perf_counter()
    report = run_campaign(cfg, root / f"w{workers}", workers=workers, progress=False)
    elapsed = time.perf_counter() - t0
    assert report.ran == report.total == 40 and report.failed == 0
    return elapsed, read_table(report.results)


def measure(duration: float) -> dict[str, float]:
    """Wall time [s] of the campaign on 1 and on 2 workers, and their ratio."""
    cfg = campaign(duration)
    with tempfile.TemporaryDirectory(prefix="finroll-bench-") as tmp:
        root = Path(tmp)
        warm = campaign(20.0)
        run_campaign(warm, root / "warm", workers=2, progress=False)  # starts the forkserver
        t1, rows1 = _timed(cfg, 1, root)
        t2, rows2 = _timed(cfg, 2, root)
    keys = sorted(r["key"] for r in rows1)
    assert keys == sorted(r["key"] for r in rows2)
    run_s = sum(r["run_wall_s"] + r["reference_wall_s"] / 2 for r in rows1) / len(rows1)
    return {"duration_s": duration, "t1_s": t1, "t2_s": t2, "speedup": t1 / t2,
            "mean_run_s": run_s, "cpus": float(os.cpu_count() or 0)}  # fmt: skip


def report(m: dict[str, float]) -> str:
    """One paragraph with the figure."""
    verdict = "meets" if m["speedup"] >= TARGET else "is below"
    return (f"sweep speed-up, 40 runs of {m['duration_s']:g} s simulated "
            f"({m['mean_run_s']:.2f} s of work per run, {m['cpus']:g} CPUs): "
            f"1 worker {m['t1_s']:.2f} s, 2 workers {m['t2_s']:.2f} s, "
            f"speed-up {m['speedup']:.2f} x ({verdict} the {TARGET} x target)")  # fmt: skip


def test_sweep_speedup_1_to_2_workers(benchmark: Any) -> None:
    full = not getattr(benchmark, "disabled", False)
    duration = float(os.environ.get("FINROLL_BENCH_SWEEP_DURATION", 600.0 if full else 60.0))
    result: dict[str, float] = {}
    benchmark.pedantic(lambda: result.update(measure(duration)), rounds=1, iterations=1)
    benchmark.extra_info.update(result)
    print("\n" + report(result))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=600.0, help="simulated s per run")
    print(report(measure(parser.parse_args().duration)))
