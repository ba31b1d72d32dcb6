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
from pathlib import Path
from typing import Any

from finroll import __version__
from finroll.cli.at_sea import add_at_sea_command
from finroll.cli.checks import (
    OneLineParser,
    check_output_file,
    controller_list,
    one_line,
    positive_int,
)
from finroll.cli.compare import (
    add_compare_command,
    add_run_command,
)
from finroll.cli.estimators import add_estimators_command, prepare_scenario
from finroll.cli.export import add_export_command
from finroll.cli.linearize import add_linearize_command
from finroll.cli.manoeuvre import add_manoeuvre_command
from finroll.cli.paper import add_consistency_command, add_reproduce_command
from finroll.cli.robustness import add_robustness_command
from finroll.cli.rrd import add_rrd_command
from finroll.cli.tune import add_tune_command
from finroll.errors import FinrollError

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
    from finroll.scenario import load_scenario

    one_dof = load_scenario(args.scenario).family == "roll"  # the passive hour is ss6's
    targets = bench.check_targets(results, bench.time_passive_hour() if one_dof else None)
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

    add_at_sea_command(sub)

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
