"""``finroll rrd-study``: the rudder-roll damping study on the container ship.

``finroll rrd-study [--out DIR] [--seas sn-narrowband,sn-swell] [--controllers ...]
[--seeds 1-3] [--held-out-seeds 11-13] [--duration S] [--rudder rrd|course-keeping]
[--sensors none|default] [--workers N]`` runs (or resumes)
:func:`finroll.studies.rrd.run_rrd_study` and writes its report
(:func:`finroll.report.rrd.write_rrd_report`: ``rrd.json``, ``report.md``, ``report.html``).
Exit 2 for a usage error, 1 when some runs of a point were not ok (those points are left out
and named on stderr).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from finroll.cli.checks import UsageError, check_output_dir, finite_positive_float

__all__ = ["add_rrd_command", "cmd_rrd_study", "seed_list"]


def seed_list(text: str) -> tuple[int, ...]:
    """``1,2,3`` or ``1-3`` (or a mix) as a tuple of non-negative seeds."""
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            out += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected seeds like 1,2,3 or 1-3") from None
    if not out or min(out) < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected at least one seed >= 0")
    return tuple(out)


def _names(text: str) -> tuple[str, ...]:
    return tuple(s.strip() for s in text.split(",") if s.strip())


def cmd_rrd_study(args: argparse.Namespace) -> int:
    """Run the study into ``--out`` and write its report."""
    from finroll.report.rrd import write_rrd_report
    from finroll.scenario import load_scenario
    from finroll.studies.rrd import GRIDS, SEAS, RRDSpec, run_rrd_study
    from finroll.studies.rrd_compare import STUDY_METRICS
    from finroll.variant_runs import check_variant
    from finroll.variants import VariantError, parse_variants

    out = check_output_dir(args.out)
    seas = _names(args.seas or ",".join(SEAS))
    for sea in seas:
        if load_scenario(sea).family != "ship4":
            raise UsageError(f"--seas {sea}: not a container-ship scenario")
    try:
        variants = parse_variants(args.controllers)
    except VariantError as exc:
        raise UsageError(str(exc)) from None
    unknown = [v.name for v in variants if v.controller not in GRIDS]
    if unknown:
        raise UsageError(
            f"--controllers: choose from {', '.join(GRIDS)} (the base controllers, whose grids "
            f"are the study's; got {', '.join(unknown)})"
        )
    try:
        for v in variants:
            check_variant(v)
    except VariantError as exc:
        raise UsageError(str(exc)) from None
    spec = RRDSpec(
        seas=seas,
        controllers=tuple(variants),
        sensors=args.sensors,
        seeds=args.seeds,
        held_out_seeds=args.held_out_seeds,
        duration_s=args.duration,
        rudder=None if args.rudder == "rrd" else args.rudder,
    )
    result = run_rrd_study(spec, out, workers=args.workers, progress=not args.no_progress)
    written = write_rrd_report(result.data, out, STUDY_METRICS)
    print(f"wrote {len(written)} files to {out}/ (open report.html)")
    for line in result.failed:
        print(f"finroll rrd-study: {line}", file=sys.stderr)
    return 1 if result.failed else 0


def add_rrd_command(subparsers: Any) -> None:
    """Register ``rrd-study`` on the main parser's ``add_subparsers()`` object."""
    p = subparsers.add_parser(
        "rrd-study", help="rudder-roll damping fronts over held-out seeds on the container ship"
    )
    p.add_argument("--out", default="rrd-study", metavar="DIR", help="output folder (resumes)")
    p.add_argument("--seas", default=None, help="scenarios (default sn-narrowband,sn-swell)")
    p.add_argument(
        "--controllers",
        default="rrd-lq,rrd-mpc,fins-lq,rrd-fins-mpc",
        help="comma-separated variants of the study's controllers, e.g. "
        "'rrd-mpc+kf=rrd-mpc[estimator=kalman;wave_estimate=true]' (each runs its base's grid)",
    )
    p.add_argument(
        "--sensors",
        choices=("none", "default"),
        default="none",
        help="'default': the ship's default [sensors] on every sea (entries with an estimator "
        "read them; 'ideal' ones the true state)",
    )
    p.add_argument("--seeds", type=seed_list, default=(1, 2, 3), help="training seeds (1-3)")
    p.add_argument(
        "--held-out-seeds", type=seed_list, default=(11, 12, 13), help="evaluation seeds (11-13)"
    )
    p.add_argument(
        "--duration", type=finite_positive_float, default=None, help="simulated time per run [s]"
    )
    p.add_argument("--rudder", choices=("rrd", "course-keeping"), default="rrd")
    p.add_argument("--workers", type=int, default=None, help="local processes (0: this one)")
    p.add_argument("--no-progress", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_rrd_study)
