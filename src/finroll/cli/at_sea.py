"""The ``finroll at-sea`` subcommand.

``finroll at-sea [--plant roll|son-nomoto] [--out DIR] [--controllers ENTRIES] [--set ...]
[--tuned FILE] [--studies at-sea,robustness,sizing] [--seeds N] [--duration S] [--samples N]
[--workers N] [--scheduler ADDRESS] [--no-progress] [--weights ...] [--fronts FILE]
[--estimator NAME]``

Registered on the main parser by :func:`add_at_sea_command`. ``--plant`` picks the ship:
``roll`` (default), the 1-DOF roll plant in ``ss4``-``ss7``; ``son-nomoto``, the container ship
in ``sn-ss5``-``sn-ss7`` beam and quartering (:mod:`finroll.studies.at_sea_ship`), with the
reference ``heading-pid`` always among the controllers (its runs are the reference runs, at
no cost) and first in the paired differences. Without ``--controllers`` every registered
controller of that plant runs, and its estimated variants
(:data:`~finroll.studies.at_sea.ESTIMATED_VARIANTS`, on the ship
:data:`~finroll.studies.at_sea.SHIP_ESTIMATED_VARIANTS`).
Exit codes: 0 when every run ended ok, 1 when some did not (named in the report), 2 for a
usage error (one line, before any run).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from typing import Any

from finroll.cli.checks import (
    UsageError,
    add_variant_options,
    check_output_dir,
    positive_int,
    weights_option,
    workers_option,
)

__all__ = ["STUDIES", "add_at_sea_command", "check_plant_of", "cmd_at_sea"]

#: The studies of ``finroll at-sea``.
STUDIES = ("at-sea", "robustness", "sizing")


def check_plant_of(variants: list[Any], plant: str, flag: str) -> None:
    """Refuse, in one line, a registered controller of the other plant family than the
    ``--plant`` (``plant``: ``roll`` or ``son-nomoto``); a ``module:Class`` is not checked
    here (its run says so)."""
    from finroll.controllers.registry import REGISTRY, names_for
    from finroll.studies.at_sea import PLANTS

    family = PLANTS[plant]
    for v in variants:
        registered = REGISTRY.get(v.controller)
        if registered is not None and registered.plant != family:
            other = next(k for k, f in PLANTS.items() if f == registered.plant)
            raise UsageError(
                f"{flag}: {v.name!r} is a controller of --plant {other}, not of --plant "
                f"{plant} (its controllers: {', '.join(names_for(family))})"
            )


def cmd_at_sea(args: argparse.Namespace) -> int:
    """Run (or resume) the at-sea, robustness and sizing studies and write their report."""
    from finroll.cli.compare import prepare_variants
    from finroll.cli.tune import fronts_of
    from finroll.controllers.registry import names_for
    from finroll.report.at_sea import write_studies_report
    from finroll.scenario.ship import REFERENCE
    from finroll.studies.at_sea import (
        ESTIMATED_VARIANTS,
        PLANTS,
        SHIP_ESTIMATED_VARIANTS,
        run_studies,
    )
    from finroll.tuned import run_options
    from finroll.variants import parse_variant

    family = PLANTS[args.plant]
    if not args.controllers and not args.tuned:  # every registered one, and the estimated
        estimated = ESTIMATED_VARIANTS if family == "roll" else SHIP_ESTIMATED_VARIANTS
        defaults = (*names_for(family), *estimated)  # the other plant's ones cannot run
        args.controllers = [parse_variant(n) for n in defaults]
    variants, fronts = prepare_variants(args), fronts_of(args)
    check_plant_of(variants, args.plant, "--tuned" if not args.controllers else "--controllers")
    if family == "ship4" and REFERENCE not in {v.name for v in variants}:
        variants = [parse_variant(REFERENCE), *variants]  # its run is the reference's: free
    if args.estimator is not None:  # the probe of the cost runs each variant as it will run
        variants = [
            v if v.estimator else replace(v, estimator=args.estimator, label=v.name)
            for v in variants
        ]
    names = [v.name for v in variants]
    options = run_options(args.weights, names, allow_code=args.allow_code)
    from finroll.controllers.registry import check_run_options

    given = {v.name: {**options.get(v.name, {}), **v.options_dict} for v in variants}
    check_run_options(given, {v.name: v.controller for v in variants})  # before the folder
    check_output_dir(args.out)
    from finroll.studies.cost import studies_cost

    kw = {"seeds": args.seeds, "duration": args.duration, "samples": args.samples}
    cost = studies_cost(variants, args.studies, workers=args.workers, plant=family, **kw)
    print(f"finroll at-sea: {cost.line()}", flush=True)  # before hours of runs
    tables = run_studies(
        args.out,
        variants,
        options=options,
        **kw,
        run_cost=cost.per_s,
        studies=args.studies,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        estimator=args.estimator,
        plant=family,
    )
    written = write_studies_report(tables, args.out, fronts)
    print(f"wrote {len(written)} files to {args.out}/ (open report.html)")
    stopped = sum(e["failed"] for k in STUDIES for e in tables.get(k, []))
    if stopped:
        print(f"finroll at-sea: {stopped} runs did not end ok (see the report)", file=sys.stderr)
    return 1 if stopped else 0


def _study_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in STUDIES]
    if bad or not names:
        raise argparse.ArgumentTypeError("choose from at-sea, robustness, sizing")
    return names


def add_at_sea_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``at-sea`` on the ``add_subparsers()`` object of the main parser."""
    from finroll.cli.compare import add_tuned_option
    from finroll.cli.tune import add_fronts_option
    from finroll.studies.at_sea import PLANTS

    p = subparsers.add_parser("at-sea", help="irregular seas, robustness and fin sizing studies")
    p.add_argument("--out", default="at-sea-report", metavar="DIR", help="output folder")
    p.add_argument(
        "--plant",
        choices=tuple(PLANTS),
        default="roll",
        help="roll: the 1-DOF roll plant in ss4-ss7 beam seas (default); son-nomoto: the "
        "container ship in sn-ss5..7 beam and quartering seas, against heading-pid",
    )
    add_variant_options(p)
    add_tuned_option(p)
    p.add_argument(
        "--studies",
        type=_study_list,
        default=None,
        help="comma-separated subset of at-sea,robustness,sizing (default: all)",
    )
    p.add_argument("--seeds", type=positive_int, default=5, help="wave seeds per sea state (>= 1)")
    p.add_argument("--duration", type=float, default=1800.0, help="simulated time per run [s]")
    p.add_argument("--samples", type=positive_int, default=12, help="truth plants, nominal first")
    workers_option(p)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="dask scheduler")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    weights_option(p)
    add_fronts_option(p)
    p.set_defaults(func=cmd_at_sea)
    return p
