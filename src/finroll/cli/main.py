"""The ``finroll`` command line.

Every subcommand is a thin shell over the library. Usage errors (a bad name, a bad value, a
missing or unreadable file, an output path that cannot be written, a run too large for the
memory limit) exit with code 2 and one line on stderr, before anything is simulated; a run
that fails, capsizes or diverges exits with code 1 and says so in one line per run; an OS
error while writing exits 1 in one line. Results go to stdout or to files; JSON is standard
JSON (null for NaN and infinities).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from finroll import __version__
from finroll.cli.checks import (
    OneLineParser,
    add_variant_options,
    check_output_dir,
    check_output_file,
    controller_list,
    one_line,
    positive_int,
    weights_option,
    workers_option,
)
from finroll.cli.compare import (
    add_compare_command,
    add_run_command,
    add_tuned_option,
    prepare_variants,
)
from finroll.cli.estimators import add_estimators_command, prepare_scenario
from finroll.cli.export import add_export_command
from finroll.cli.linearize import add_linearize_command
from finroll.cli.manoeuvre import add_manoeuvre_command
from finroll.cli.paper import add_consistency_command, add_reproduce_command
from finroll.cli.robustness import add_robustness_command
from finroll.cli.rrd import add_rrd_command
from finroll.cli.tune import add_fronts_option, add_tune_command, fronts_of
from finroll.errors import FinrollError
from finroll.tuned import run_options
from finroll.variants import parse_variant

__all__ = ["main"]


def _write_json(data: Any, target: str | None) -> None:
    """Write standard JSON (NaN and inf as null) to a file path, or to stdout for ``-``."""
    from finroll.io import atomic_write_text, dumps_strict

    text = dumps_strict(data, indent=2)
    if target in (None, "-"):
        print(text)
    else:
        atomic_write_text(Path(target), text + "\n")


def _say(command: str, lines: Sequence[str]) -> None:
    for line in lines:
        print(f"finroll {command}: {one_line(line)}", file=sys.stderr)


def cmd_controllers(args: argparse.Namespace) -> int:
    """List the registered controllers (usable here or not), or one controller's options."""
    from finroll.controllers.registry import REGISTRY, describe

    if args.name:
        print(describe(args.name))
        return 0
    width = max(len(n) for n in REGISTRY)
    for name, spec in REGISTRY.items():
        missing = spec.missing()
        state = "ok" if not missing else f"missing {', '.join(missing)}"
        source = f" (plugin {spec.plugin})" if spec.plugin else ""
        print(f"{name:<{width}}  {state:<8}  {spec.headline()}{source}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Time every controller interleaved in one process; print the table and the targets."""
    from finroll.cli.bench_print import print_table, print_targets
    from finroll.studies import bench

    names = args.controllers
    prepare_scenario(args.scenario, names or [])
    if args.json:
        check_output_file(args.json, "--json")
    table = sys.stderr if args.json == "-" else sys.stdout  # stdout then carries only JSON
    if args.peers:
        from finroll.cli.peers import cmd_peers

        return cmd_peers(args, table, _write_json)
    extra = {} if names and "rmpc-lmi" not in names else {"rmpc-naive": bench.naive_factory}
    extra.update(bench.floor_factories(names or ["mpc-qp", "nmpc-rti"]))
    results = bench.run_bench(
        names,
        args.scenario,
        extra=extra,
        steps=args.steps,
        progress=lambda msg: print(f"  {msg}", file=sys.stderr, flush=True),
    )
    rows = [r.row() for r in results.values()]
    targets = bench.check_targets(results, bench.time_passive_hour())
    print_table(rows, table)
    print_targets(targets, table)
    if args.json:
        _write_json(
            {
                "scenario": str(args.scenario),
                "rows": rows,
                "targets": [{**t.__dict__, "passed": t.passed} for t in targets],
            },
            args.json,
        )
    return 0


def cmd_at_sea(args: argparse.Namespace) -> int:
    """Run (or resume) the at-sea, robustness and sizing studies and write their report."""
    from finroll.controllers.registry import REGISTRY
    from finroll.report.at_sea import write_studies_report
    from finroll.studies.at_sea import ESTIMATED_VARIANTS, run_studies

    if not args.controllers and not args.tuned:  # every registered one, and the estimated
        args.controllers = [parse_variant(n) for n in (*REGISTRY, *ESTIMATED_VARIANTS)]
    variants, fronts = prepare_variants(args), fronts_of(args)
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
    cost = studies_cost(variants, args.studies, workers=args.workers, **kw)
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
    )
    written = write_studies_report(tables, args.out, fronts)
    print(f"wrote {len(written)} files to {args.out}/ (open report.html)")
    stopped = sum(
        e["failed"] for k in ("at-sea", "robustness", "sizing") for e in tables.get(k, [])
    )
    if stopped:
        print(f"finroll at-sea: {stopped} runs did not end ok (see the report)", file=sys.stderr)
    return 1 if stopped else 0


def _study_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in ("at-sea", "robustness", "sizing")]
    if bad or not names:
        raise argparse.ArgumentTypeError("choose from at-sea, robustness, sizing")
    return names


def _peer_groups(text: str) -> list[str]:
    from finroll.studies.peer_bench import GROUPS

    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names or any(n not in GROUPS for n in names):
        raise argparse.ArgumentTypeError(f"choose from {', '.join(GROUPS)}")
    return names


def _parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="finroll", description="Ship roll stabilisation with active fins.")
    parser.add_argument("--version", action="version", version=f"finroll {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    add_consistency_command(sub, _write_json)

    add_linearize_command(sub)
    add_manoeuvre_command(sub)
    add_rrd_command(sub)

    p = sub.add_parser("controllers", help="list the controllers, or one's options")
    p.add_argument("name", nargs="?", help="a registered controller: list its options")
    p.set_defaults(func=cmd_controllers)

    add_run_command(sub, _write_json)

    add_reproduce_command(sub)

    p = sub.add_parser("bench", help="per-step cost of controllers, interleaved, with targets")
    p.add_argument(
        "--controllers",
        type=controller_list,
        default=None,
        help="comma-separated names (default: all registered)",
    )
    p.add_argument("--scenario", default="paper", help="scenario giving the states")
    p.add_argument("--steps", type=positive_int, default=None, help="replay only this many steps")
    p.add_argument("--json", metavar="FILE", help="table and targets as JSON ('-': stdout)")
    p.add_argument("--peers", action="store_true", help="time against do-mpc, python-control")
    p.add_argument("--repeats", type=positive_int, default=1, help="--peers: lockstep runs")
    p.add_argument(
        "--peer-groups",
        type=_peer_groups,
        default=None,
        metavar="G,...",
        help="--peers: only these groups (nmpc, qp, lmi, multistage; default all)",
    )
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("at-sea", help="irregular seas, robustness and fin sizing studies")
    p.add_argument("--out", default="at-sea-report", metavar="DIR", help="output folder")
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

    from finroll.cli.sweep import add_sweep_command

    add_sweep_command(sub)
    add_tune_command(sub)
    add_robustness_command(sub)
    add_export_command(sub)

    add_compare_command(sub)
    add_estimators_command(sub)  # also --estimator on run, compare and at-sea

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``finroll`` console script."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already printed in one line
        return exc.code if isinstance(exc.code, int) else 2
    from finroll.provenance import set_command

    set_command(list(sys.argv[1:] if argv is None else argv))  # recorded in every output
    try:
        return int(args.func(args) or 0)
    except (FinrollError, FileNotFoundError) as exc:
        print(f"finroll {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into head
        return 0
    except KeyboardInterrupt:
        print(f"finroll {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a disk full, a folder removed while writing
        print(f"finroll {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: still one line, the traceback on request
        if os.environ.get("FINROLL_TRACEBACK"):
            raise
        print(
            f"finroll {args.command}: internal error: {type(exc).__name__}: {one_line(exc)} "
            "(please report it; FINROLL_TRACEBACK=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1


def run() -> None:
    """The ``finroll`` command: :func:`main`, then the process ends with its exit code.

    The Python exit handlers run and the output is flushed, then the process ends without
    the interpreter's teardown (``os._exit``). At that teardown a native thread of a
    compiled dependency could abort the process ("terminate called without an active
    exception", exit 134) after every result was written: 2 to 7 of 12 ``finroll sweep``
    resumes here, which then reported a crash instead of their exit code.
    """
    import atexit

    code = main()
    atexit._run_exitfuncs()  # what exit handlers the libraries registered (pools, logging)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
