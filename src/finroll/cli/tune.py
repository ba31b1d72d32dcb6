"""The ``finroll tune`` subcommand.

``finroll tune --scenario S --controllers a,b,... [--set LABEL.OPTION=VALUE] [--estimator NAME]
[--seeds 1-3] [--held-out-seeds 11-13]
[--budget-rms-fin-deg X] [--budget-rms-rudder-deg X] [--max-heading-error-deg X]
[--points N] [--duration S] --out DIR [--json FILE|-] [--workers N]
[--scheduler ADDRESS] [--no-progress]``

Registered on the main parser by :func:`add_tune_command`. Exit codes: 0 when every run ended
ok, 1 when some did not (their points are left out of the fronts and listed) or when a
controller has no front point within ``--budget-rms-fin-deg`` (it is left out of
``tuned.toml``, which is not written when no controller is left), 2 for a usage
error (checked before any run starts), 130 when interrupted: the runs finished are stored,
and the same command resumes. Progress goes to stderr; the table goes to stdout unless
``--json -`` takes it.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, overload

from finroll.cli.checks import (
    add_variant_options,
    check_output_dir,
    check_output_file,
    estimator_option,
    finite_positive_float,
    integer_at_least,
    one_line,
    positive_int,
)

__all__ = [
    "SeedRanges",
    "add_fronts_option",
    "add_tune_command",
    "cmd_tune",
    "fronts_of",
    "seed_list",
]


class SeedRanges(Sequence[int]):
    """Seeds given as ranges, counted without being listed: ``1-3000000000`` is 3e9 seeds
    in a few bytes, so that the run cap can refuse it before anything is built.

    Parameters
    ----------
    ranges : tuple of range
        Disjoint, in the order given.
    """

    def __init__(self, ranges: tuple[range, ...]) -> None:
        self.ranges = ranges

    def __len__(self) -> int:
        return sum(len(r) for r in self.ranges)

    def __iter__(self) -> Iterator[int]:
        return itertools.chain.from_iterable(self.ranges)

    @overload
    def __getitem__(self, i: int) -> int: ...
    @overload
    def __getitem__(self, i: slice) -> Sequence[int]: ...
    def __getitem__(self, i: int | slice) -> int | Sequence[int]:
        if isinstance(i, slice):
            return tuple(self)[i]
        if i < 0:
            i += len(self)
        for r in self.ranges:
            if 0 <= i < len(r):
                return r[i]
            i -= len(r)
        raise IndexError("seed index out of range")

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Sequence)
            and len(self) == len(other)
            and all(a == b for a, b in zip(self, other, strict=False))
        )

    def __hash__(self) -> int:
        return hash(self.ranges)

    def __repr__(self) -> str:
        return f"SeedRanges({self.ranges!r})"


def seed_list(text: str) -> SeedRanges:
    """argparse type: ``1,2,3`` or ``1-5`` (or a mix, ``1-3,7``): distinct integers >= 0.

    The seeds are kept as ranges (:class:`SeedRanges`), never listed here: a range of
    billions costs nothing until the run cap (:func:`finroll.studies.tuning.check_tune_size`)
    has compared its count with the limit.
    """
    ranges: list[range] = []
    for part in (p.strip() for p in text.split(",")):
        lo, sep, hi = part.partition("-")
        try:
            first, last = (int(lo), int(hi)) if sep else (int(part), int(part))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected seeds as 1,2,3 or 1-5, got {text[:60]!r}"
            ) from None
        if first < 0 or last < first:
            raise argparse.ArgumentTypeError(f"{part[:60]!r}: seeds are integers >= 0, low-high")
        ranges.append(range(first, last + 1))
    by_start = sorted(ranges, key=lambda r: r.start)
    for a, b in itertools.pairwise(by_start):
        if b.start < a.stop:  # ranges sorted by start overlap iff one starts inside another
            raise argparse.ArgumentTypeError(f"{text[:60]!r}: seed {b.start} appears twice")
    return SeedRanges(tuple(ranges))


def cmd_tune(args: argparse.Namespace) -> int:
    """Run (or resume) the tuning campaigns and write the fronts, table, tuned.toml, JSON."""
    from finroll.cli.checks import checked_variants
    from finroll.io import atomic_write_text, dumps_strict
    from finroll.report.tune import front_table_rows, ship_front_rows, write_tune_outputs
    from finroll.studies.tuning import TuneSpec, run_tune
    from finroll.studies.tuning.tune import tune_variants

    variants = checked_variants(args.controllers, args.set)
    check_output_dir(args.out)
    if args.json:
        check_output_file(args.json, "--json")
    tune_spec = TuneSpec(
        scenario=args.scenario,
        controllers=tuple(variants),
        estimator=args.estimator,
        seeds=args.seeds,
        held_out_seeds=args.held_out_seeds,
        budget_rms_fin_deg=args.budget_rms_fin_deg,
        budget_rms_rudder_deg=args.budget_rms_rudder_deg,
        max_heading_error_deg=args.max_heading_error_deg,
        duration_s=args.duration,
        points=args.points,
    )
    tune_variants(tune_spec)  # every knob and label checked before any run
    result = run_tune(
        tune_spec,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    written = write_tune_outputs(result, args.out, tune_spec)
    text = dumps_strict(result.data, indent=2)
    if args.json == "-":
        print(text)
    else:
        if args.json:
            atomic_write_text(args.json, text + "\n")
        if result.data.get("plant") == "ship4":
            for row in ship_front_rows(result.data):
                name, knob, value, effort, rr, _, rudder, fin, heading = row[:9]
                mark = "  <- best" if row[-1] else ""
                print(
                    f"{name:<22} {f'{knob} = {value:g}':<16} RR {rr:6.2f} %  RMS rudder "
                    f"{rudder:5.2f} deg  RMS fin {fin:5.2f} deg  RMS heading error "
                    f"{heading:5.2f} deg  (front against {effort}){mark}"
                )
        else:
            for row in front_table_rows(result.data):
                name, knob, value, rr, fin = row[:5]
                mark = "  <- best" if row[-1] else ""
                point = f"{knob} = {value:g}"
                print(f"{name:<22} {point:<20} RR {rr:6.2f} %  RMS fin {fin:5.2f} deg{mark}")
    names = [p.name for p in written if p.name in ("tuned.toml", "tune.json", "report.html")]
    print(
        f"finroll tune: {result.ran} runs now, {result.stored} reused; wrote "
        f"{len(written)} files to {args.out}/ ({', '.join(names)})",
        file=sys.stderr,
    )
    for line in result.failed:
        print(f"finroll tune: not ok: {one_line(line)}", file=sys.stderr)
    for line in result.over_budget:
        print(f"finroll tune: over the budget: {one_line(line)}", file=sys.stderr)
    for line in result.heading:
        print(f"finroll tune: heading not held: {one_line(line)}", file=sys.stderr)
    return 1 if result.failed or result.over_budget else 0


def add_fronts_option(p: argparse.ArgumentParser) -> None:
    """``--fronts FILE`` (repeatable) on a report command: its equal-effort tables."""
    p.add_argument(
        "--fronts",
        action="append",
        default=[],
        metavar="FILE",
        help="a finroll tune JSON: adds the equal-effort table of its fronts (repeatable)",
    )


def fronts_of(args: argparse.Namespace) -> list[tuple[str, dict]]:
    """The ``--fronts`` files, read and checked (a usage error before anything runs)."""
    from finroll.report.equal_effort import load_fronts

    return [(Path(f).name, load_fronts(f)) for f in args.fronts]


def add_tune_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``tune`` on the ``add_subparsers()`` object of the main parser."""
    p = subparsers.add_parser(
        "tune",
        help="each controller's front of roll reduction against effort, tuned.toml",
        description="Sweep each controller's effort knob on training seeds, Pareto-filter, "
        "evaluate the front on held-out seeds; resumes what OUT holds.",
    )
    p.add_argument("--scenario", required=True, help="shipped scenario name or TOML file")
    add_variant_options(p, required=True)
    estimator_option(p)
    p.add_argument("--seeds", type=seed_list, help="training wave seeds (default 1-3)")
    p.add_argument("--held-out-seeds", type=seed_list, help="evaluation wave seeds (default 11-13)")
    p.add_argument(
        "--budget-rms-fin-deg",
        type=finite_positive_float,
        metavar="X",
        help="RMS fin angle budget [deg]: at_budget and tuned.toml take the best point within it",
    )
    p.add_argument(
        "--budget-rms-rudder-deg",
        type=finite_positive_float,
        metavar="X",
        help="container ship: the same for the fronts drawn against the RMS rudder angle",
    )
    p.add_argument(
        "--max-heading-error-deg",
        type=finite_positive_float,
        metavar="X",
        help="container ship: leave out of the fronts the points whose RMS heading error "
        "exceeds X [deg] on the training seeds",
    )
    p.add_argument(
        "--points", type=positive_int, metavar="N", help="thin every knob grid to N points"
    )
    p.add_argument(
        "--duration", type=finite_positive_float, metavar="S", help="simulated time per run [s]"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (resumed)")
    p.add_argument("--json", metavar="FILE", help="the fronts as JSON ('-': stdout)")
    p.add_argument(
        "--workers",
        type=integer_at_least(0),
        metavar="N",
        help="local processes (default: all CPUs; 0: in this process)",
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=cmd_tune)
    return p
