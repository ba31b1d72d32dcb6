"""``finroll consistency`` and ``finroll reproduce``: the paper's numbers, and the paper redone."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from finroll.cli.checks import check_output_dir, check_output_file

__all__ = ["add_consistency_command", "add_reproduce_command"]


def cmd_consistency(args: argparse.Namespace, write_json: Callable[[Any, str], None]) -> int:
    """Print the paper's contradictions with the numbers finroll computes."""
    from finroll.paper.consistency import consistency_report, format_report

    if args.json:
        check_output_file(args.json, "--json")
    findings = consistency_report()
    if args.json:
        write_json([f.__dict__ for f in findings], args.json)
    else:
        print(format_report(findings))
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Reproduce the paper on three plants and write the explained report."""
    import time

    from finroll.progress import StageBar
    from finroll.report.reproduce import write_reproduction
    from finroll.studies.reproduce import STAGES, reproduce

    check_output_dir(args.out)
    start = time.perf_counter()
    with StageBar(STAGES, "reproduce") as stage:
        rep = reproduce(progress=stage)
    written = write_reproduction(rep, args.out)
    took = time.perf_counter() - start
    print(f"wrote {len(written)} files to {args.out}/ in {took:.0f} s (open report.html)")
    return 0


def add_consistency_command(sub: Any, write_json: Callable[[Any, str], None]) -> None:
    """Register ``consistency`` on the main parser's subparsers."""
    p = sub.add_parser("consistency", help="compute the paper's contradictions")
    p.add_argument("--json", metavar="FILE", help="write the findings as JSON ('-': stdout)")
    p.set_defaults(func=lambda args: cmd_consistency(args, write_json))


def add_reproduce_command(sub: Any) -> None:
    """Register ``reproduce`` on the main parser's subparsers."""
    p = sub.add_parser("reproduce", help="reproduce the paper, as printed and consistently")
    p.add_argument("--out", default="reproduce-report", metavar="DIR", help="output folder")
    p.set_defaults(func=cmd_reproduce)
