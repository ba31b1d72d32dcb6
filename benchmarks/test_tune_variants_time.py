"""Wall time of ``finroll tune`` of three variants on an irregular sea, 3 + 3 seeds, 2 workers.

The issue's target: under 15 minutes on 2 cores for three formulations (phase-lead led at the
sea's frequency, LQG and mpc-qp with the Kalman filter and the estimated wave) on
``ss6-fins4`` at 1320 s per run, training seeds 1-3 and held-out seeds 11-13, with the
default knob grids (10 points for phase-lead, 12 for the rho of lqr and mpc-qp). Each timing
is one whole CLI call into a fresh folder. ``FINROLL_BENCH_TUNE_VARIANTS`` and
``FINROLL_BENCH_TUNE_SCENARIO`` time others. The load average is printed beside the figure:
on a shared machine a neighbour's load only ever adds time.

Run::

    python -m pytest benchmarks/test_tune_variants_time.py -s                     # the figure
    python -m pytest benchmarks/test_tune_variants_time.py -s --benchmark-disable # smoke
    python benchmarks/test_tune_variants_time.py                                   # as a script

The figure is printed, never asserted. The same command from a shell:
``finroll tune --scenario ss6-fins4 --controllers "$VARIANTS" --duration 1320 --workers 2
--out DIR``.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from finroll.cli.main import main

TARGET_S = 900.0
KF = "estimator=kalman;wave_estimate=true"
VARIANTS = os.environ.get(
    "FINROLL_BENCH_TUNE_VARIANTS",
    f"pl-sea=phase-lead[omega=sea],lqg=lqr[{KF}],mpc-qp+kf=mpc-qp[{KF}]",
)
SCENARIO = os.environ.get("FINROLL_BENCH_TUNE_SCENARIO", "ss6-fins4")


def measure(quick: bool = False) -> dict[str, Any]:
    """Wall time [s] of one ``finroll tune`` call and the load average before and after."""
    with tempfile.TemporaryDirectory(prefix="finroll-bench-tune-") as tmp:
        args = ["tune", "--scenario", SCENARIO, "--controllers", VARIANTS]
        args += ["--seeds", "1-3", "--held-out-seeds", "11-13", "--workers", "2"]
        args += ["--no-progress", "--out", str(Path(tmp) / "tune")]
        args += ["--points", "2", "--duration", "40"] if quick else ["--duration", "1320"]
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        code = main(args)
        elapsed = time.perf_counter() - t0
        assert code == 0
    return {"wall_s": elapsed, "load_before": load, "load_after": os.getloadavg()[0]}


def report(m: dict[str, Any]) -> str:
    """One line with the figure."""
    verdict = "meets" if m["wall_s"] < TARGET_S else "misses"
    return (
        f"finroll tune on {SCENARIO} ({VARIANTS}; 1320 s, 3 + 3 seeds, 2 workers): "
        f"{m['wall_s'] / 60:.1f} min ({verdict} the {TARGET_S / 60:g} min target; load "
        f"average {m['load_before']:.1f} before, {m['load_after']:.1f} after)"
    )


def test_tune_three_variants_on_an_irregular_sea(benchmark: Any, quick: bool) -> None:
    result: dict[str, Any] = {}
    benchmark.pedantic(lambda: result.update(measure(quick)), rounds=1, iterations=1)
    benchmark.extra_info.update(result)
    print("\n" + report(result))


if __name__ == "__main__":
    print(report(measure("--quick" in sys.argv)))
