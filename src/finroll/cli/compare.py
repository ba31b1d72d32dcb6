"""``finroll run`` and ``finroll compare``: one run, or a comparison report, of variants.

A controller entry is a name or a variant (:mod:`finroll.variants`,
``LABEL=NAME[KEY=VALUE;...;estimator=NAME]``), with ``--set LABEL.OPTION=VALUE``; ``compare``
also runs the tables of a ``tuned.toml`` (``--tuned FILE``, labelled ``LABEL@tuned``) and,
on an irregular sea, the same comparison on several wave seeds (``--seeds 11-13``: means,
standard errors and paired differences). Everything is checked before anything runs.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from finroll.cli.checks import (
    UsageError,
    add_variant_options,
    check_output_dir,
    check_output_file,
    checked_variants,
    figures_option,
    memory_option,
    one_line,
    plot_format,
    weights_option,
)
from finroll.errors import FinrollError

__all__ = ["add_compare_command", "add_run_command", "add_tuned_option", "prepare_variants"]


def add_tuned_option(p: argparse.ArgumentParser) -> None:
    """``--tuned FILE``: run every table of a ``tuned.toml`` as a variant ``LABEL@tuned``."""
    p.add_argument(
        "--tuned",
        metavar="FILE",
        default=None,
        help="a tuned.toml (finroll tune, or a shipped one, docs/tuning.md): run each of its "
        "tables, labelled LABEL@tuned",
    )


def prepare_variants(args: argparse.Namespace) -> list[Any]:
    """``--controllers`` with ``--set``, then the ``--tuned`` tables; all checked."""
    from finroll.tuned import tuned_variants

    tuned = []
    if getattr(args, "tuned", None):
        from finroll.tuned import resolve_tuned

        tuned = tuned_variants(resolve_tuned(args.tuned))
    variants = checked_variants([*(args.controllers or []), *tuned], args.set)
    if not variants:
        raise UsageError("--controllers: give at least one controller (or --tuned FILE)")
    return variants


def _prepare(scenario: str, variants: Sequence[Any], estimator: str | None, command: str) -> Any:
    """Load the scenario (with ``--estimator``:
    :meth:`~finroll.scenario.scenario.Scenario.with_estimator`); check that a wave-predicting
    variant gets an estimator with a wave model; print the resolved scenario's notes on stderr,
    one line each (as ``prepare_scenario`` of cli/estimators.py)."""
    from finroll.scenario import load_scenario

    sc = load_scenario(scenario)
    sc = sc if estimator is None else sc.with_estimator(estimator)
    for note in sc.resolve().notes():
        print(f"finroll {command}: note: {one_line(note)}", file=sys.stderr)
    for v in variants:
        uses = v.options_dict.get("wave_estimate") is True
        given = v.estimator or sc.estimator.estimator_name
        if uses and given == "ideal":
            which = "kalman" if sc.family == "ship4" else "kalman or ekf"  # no ekf on the ship
            raise UsageError(
                f"--controllers {v.name!r}: wave_estimate = true needs an estimator with a "
                f"wave model (estimator={which} in its brackets, or --estimator kalman)"
            )
    return sc


def _say(command: str, lines: Sequence[str]) -> None:
    for line in lines:
        print(f"finroll {command}: {one_line(line)}", file=sys.stderr)


def cmd_run(args: argparse.Namespace, write_json: Callable[[Any, str | None], None]) -> int:
    """Run one controller entry on one scenario; print one line, its metrics as JSON on
    request (``--json FILE``; ``--json -``: stdout holds only the JSON, the line goes to
    stderr)."""
    from finroll.progress import step_reporter
    from finroll.report.reading import run_line
    from finroll.simulation.comparison import run_comparison
    from finroll.variants import parse_variant

    try:
        entry = parse_variant(args.controller, "--controller")
    except FinrollError as exc:
        raise UsageError(str(exc)) from None
    (variant,) = checked_variants([entry], args.set)
    sc = _prepare(args.scenario, [variant], args.estimator, "run")
    if args.json:
        check_output_file(args.json, "--json")
    if args.plot:
        check_output_file(args.plot, "--plot", stdout=False)
        plot_format(args.plot)
    comparison = run_comparison(
        sc, [variant], progress=step_reporter(), memory_limit_gb=args.max_memory_gb
    )
    run = comparison.runs[variant.name]
    payload = {"scenario": comparison.scenario.name, **run.to_dict()}
    if variant.estimator is not None:
        payload["estimator"] = variant.estimator
    payload["provenance"] = comparison.provenance()
    if args.json:
        write_json(payload, args.json)
    if args.plot and run.result is not None:
        _write_roll_plot(comparison, variant.name, args.plot)
    if run.outcome == "ok":  # a run that stopped early is said once, by the lines below
        human = sys.stderr if args.json == "-" else sys.stdout  # stdout: only JSON then
        print(f"finroll run: {run_line(comparison, variant.name)}", file=human)
    _say("run", comparison.problems())
    return 0 if comparison.ok else 1


def _write_roll_plot(comparison: Any, name: str, path: str) -> None:
    import io

    from finroll.io import atomic_write_bytes
    from finroll.report.figures import plot_series

    series = {comparison.reference_name: comparison.reference, name: comparison.runs[name].result}
    fig = plot_series(series, "roll")
    buf = io.BytesIO()
    fig.savefig(buf, format=plot_format(path), dpi=110)
    atomic_write_bytes(Path(path), buf.getvalue())


def cmd_compare(args: argparse.Namespace) -> int:
    """Run several controller entries on one scenario (on each seed) and write the report."""
    from finroll.cli.tune import fronts_of
    from finroll.progress import step_reporter
    from finroll.report.comparison import write_comparison_report
    from finroll.simulation.comparison import run_comparison
    from finroll.tuned import run_options

    variants = prepare_variants(args)
    sc, fronts = _prepare(args.scenario, variants, args.estimator, "compare"), fronts_of(args)
    options = run_options(args.weights, [v.name for v in variants], allow_code=args.allow_code)
    if args.figures == "html":
        from finroll.report.interactive import require_plotly

        require_plotly()  # a usage error before anything runs
    if args.seeds and sc.sea.type != "spectrum":
        raise UsageError(
            f"--seeds: scenario {sc.name!r} has a {sc.sea.type!r} sea, not a spectrum: its "
            "runs have no wave seeds"
        )
    check_output_dir(args.out)
    scenarios = [sc.replace(seed=s) for s in args.seeds] if args.seeds else [sc]
    comparisons = [
        run_comparison(
            one,
            variants,
            options=options,
            progress=step_reporter(),
            memory_limit_gb=args.max_memory_gb,
        )
        for one in scenarios
    ]
    written = write_comparison_report(comparisons[0], args.out, fronts, args.figures, comparisons)
    from finroll.report.reading import compare_line

    print(f"wrote {len(written)} files to {args.out}/ (open {Path(args.out) / 'report.html'})")
    for c in comparisons:
        where = f"seed {c.scenario.sea.seed}: " if len(comparisons) > 1 else ""
        _say("compare", [f"{where}{p}" for p in c.problems()])
    print(f"finroll compare: {compare_line(comparisons[0])}")
    return 0 if all(c.ok for c in comparisons) else 1


def add_run_command(sub: Any, write_json: Callable[[Any, str | None], None]) -> None:
    """Register ``run`` on the main parser's subparsers."""
    p = sub.add_parser("run", help="run one controller on one scenario")
    p.add_argument("--scenario", required=True, help="shipped scenario name or TOML file")
    p.add_argument(
        "--controller",
        required=True,
        metavar="ENTRY",
        help="a controller (a registered name, or package.module:Class) or a variant "
        "[LABEL=]NAME[KEY=VALUE;...;estimator=NAME]",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="LABEL.OPTION=VALUE",
        help="set one option of the controller (repeatable)",
    )
    p.add_argument(
        "--json",
        metavar="FILE",
        help="also write the metrics and timing as JSON ('-': stdout, which then holds only "
        "the JSON; the summary line goes to stderr)",
    )
    p.add_argument(
        "--plot", metavar="FILE", help="roll angle against passive; .png, .svg or .pdf by suffix"
    )
    memory_option(p)
    p.set_defaults(func=lambda args: cmd_run(args, write_json))


def add_compare_command(sub: Any) -> None:
    """Register ``compare`` on the main parser's subparsers."""
    from finroll.cli.tune import add_fronts_option, seed_list

    p = sub.add_parser("compare", help="compare controllers on one scenario, write a report")
    p.add_argument("--scenario", required=True, help="shipped scenario name or TOML file")
    add_variant_options(p)
    add_tuned_option(p)
    p.add_argument(
        "--seeds",
        type=seed_list,
        default=None,
        help="wave seeds (irregular seas): the comparison on each, with means, standard "
        "errors and paired differences (default: the scenario's one seed)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    memory_option(p)
    weights_option(p)
    add_fronts_option(p)
    figures_option(p)
    p.set_defaults(func=cmd_compare)
