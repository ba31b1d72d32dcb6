"""``finroll robustness``: what robustness costs (:mod:`finroll.studies.robustness`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from finroll.cli.checks import (
    check_output_dir,
    controller_list,
    finite_positive_float,
    integer_at_least,
)

__all__ = ["add_robustness_command", "cmd_robustness"]


def cmd_robustness(args: argparse.Namespace) -> int:
    """Run (or resume) the study, print its tables, write ``robustness.json`` and ``.md``."""
    from finroll.controllers.registry import spec
    from finroll.io import atomic_write_text, dumps_strict
    from finroll.scenario import load_scenario
    from finroll.studies.robustness import failed_runs, format_tables, run_robustness
    from finroll.studies.tuning import knob_for

    for name in args.controllers or ():
        spec(name)
        knob_for(name)
    load_scenario(args.scenario)
    check_output_dir(args.out)
    result = run_robustness(
        args.out,
        args.controllers,
        scenario=args.scenario,
        points=args.points,
        samples=args.samples,
        duration=args.duration,
        rms_fin_deg=args.rms_fin_deg,
        workers=args.workers,
        progress=not args.no_progress,
    )
    text = format_tables(result)
    atomic_write_text(Path(args.out) / "robustness.json", dumps_strict(result, indent=2) + "\n")
    atomic_write_text(Path(args.out) / "robustness.md", text)
    print(text, end="")
    failed = failed_runs(result)
    if failed:
        print(f"finroll robustness: {failed} runs did not end ok", file=sys.stderr)
    return 1 if failed else 0


def add_robustness_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``robustness`` on the ``add_subparsers()`` object of the main parser."""
    p = subparsers.add_parser(
        "robustness",
        help="what robustness costs: every formulation on the 12 truth plants",
        description="Each formulation's knob on the nominal plant, then the truth plants at "
        "equal nominal RMS fin angle and at its best; resumes what OUT holds.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (resumed)")
    p.add_argument(
        "--controllers",
        type=controller_list,
        default=None,
        help="controllers with an effort knob (default: all of them)",
    )
    p.add_argument("--scenario", default="ss6-fins4", help="base scenario (an irregular sea)")
    p.add_argument("--points", type=integer_at_least(2), default=6, help="knob values each")
    p.add_argument("--samples", type=integer_at_least(1), default=12, help="truth plants")
    p.add_argument(
        "--duration", type=finite_positive_float, default=1800.0, help="simulated time per run [s]"
    )
    p.add_argument(
        "--rms-fin-deg",
        type=finite_positive_float,
        default=10.0,
        metavar="X",
        help="the nominal RMS fin angle of the equal-effort reading [deg]",
    )
    p.add_argument(
        "--workers",
        type=integer_at_least(0),
        metavar="N",
        help="local processes (default: all CPUs; 0: in this process)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=cmd_robustness)
    return p
