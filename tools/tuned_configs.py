"""Write the shipped tuned configurations: ``finroll tune`` of the standard variants per scenario.

For each scenario named, this runs (or resumes) ``finroll tune`` with the standard set of
formulations, training seeds 1-3, held-out seeds 11-13 and 1320 s runs, in ``WORK/tune-S``,
and copies its ``tuned.toml`` (with a header naming this command) and its ``tune.json`` to
``src/finroll/scenarios/tuned/S.toml`` and ``S.json``. ``finroll compare --tuned S`` and
``finroll at-sea --tuned S`` run the shipped file; ``tests/test_shipped_tuned.py`` checks
that each file is what this command writes, within the seed spread.

Usage::

    python tools/tuned_configs.py --work DIR [--points N] [--workers 2] SCENARIO [SCENARIO ...]

The standard variants (:data:`STANDARD`): phase-lead led at the natural and at the sea's
frequency, lqr and mpc-qp on the true state, and lqr (LQG) and mpc-qp with the Kalman
filter and the estimated wave (order-4 fitted wave model, ``wave_estimate = true``).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

KF = "estimator=kalman;wave_estimate=true"
#: The formulations every shipped configuration tunes.
STANDARD = (
    "pl-natural=phase-lead[omega=natural]",
    "pl-sea=phase-lead[omega=sea]",
    "lqr",
    "mpc-qp",
    f"lqg=lqr[{KF}]",
    f"mpc-qp+kf=mpc-qp[{KF}]",
)
SEEDS, HELD_OUT, DURATION_S = (1, 2, 3), (11, 12, 13), 1320.0
SHIPPED = Path(__file__).resolve().parents[1] / "src" / "finroll" / "scenarios" / "tuned"


def tune_spec(scenario: str, points: int | None) -> object:
    """The :class:`~finroll.studies.tuning.TuneSpec` of a shipped configuration."""
    from finroll.studies.tuning import TuneSpec

    return TuneSpec(scenario, STANDARD, SEEDS, HELD_OUT, duration_s=DURATION_S, points=points)


def command(scenario: str, points: int | None) -> str:
    """The ``finroll tune`` command line this tool runs for ``scenario``."""
    args = ["finroll", "tune", "--scenario", scenario, "--controllers", ",".join(STANDARD)]
    args += ["--seeds", "1-3", "--held-out-seeds", "11-13", "--duration", f"{DURATION_S:g}"]
    args += ["--points", str(points)] if points is not None else []
    return " ".join(shlex.quote(a) for a in args) + " --out DIR"


def main(argv: Sequence[str] | None = None) -> int:
    from finroll.io import atomic_write_text, dumps_strict
    from finroll.report.tune import tuned_toml, write_tune_outputs
    from finroll.studies.tuning import run_tune

    p = argparse.ArgumentParser(prog="python tools/tuned_configs.py")
    p.add_argument("scenarios", nargs="+", help="shipped irregular-sea scenarios")
    p.add_argument("--work", required=True, help="folder of the tune campaigns (resumed)")
    p.add_argument("--points", type=int, default=None, help="thin every knob grid to N points")
    p.add_argument("--workers", type=int, default=None, help="local processes")
    args = p.parse_args(argv)
    for scenario in args.scenarios:
        out = Path(args.work) / f"tune-{scenario}"
        result = run_tune(tune_spec(scenario, args.points), out, workers=args.workers)  # type: ignore[arg-type]
        write_tune_outputs(result, out)
        if result.failed:
            print(f"{scenario}: runs not ok: {result.failed}", file=sys.stderr)
            return 1
        points = "" if args.points is None else f" --points {args.points}"
        header = (
            f"finroll tune on {scenario}: the best point of each standard formulation, on\n"
            f"held-out seeds 11-13 (trained on 1-3), {DURATION_S:g} s runs. Written by:\n"
            f"python tools/tuned_configs.py --work DIR{points} {scenario}\n"
            f"which runs: {command(scenario, args.points)}\n"
            f"Run with: finroll compare --scenario {scenario} --tuned {scenario} --out DIR"
        )
        SHIPPED.mkdir(parents=True, exist_ok=True)
        atomic_write_text(SHIPPED / f"{scenario}.toml", tuned_toml(result.tuned, header))
        data = {
            **result.data,
            "written_by": {"points": args.points, "command": command(scenario, args.points)},
        }
        atomic_write_text(SHIPPED / f"{scenario}.json", dumps_strict(data, indent=1) + "\n")
        print(f"wrote {SHIPPED / scenario}.toml and .json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
