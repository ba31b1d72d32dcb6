"""``finroll export``: a controller as a self-contained C library (docs/deploy.md)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from finroll.cli.checks import check_output_dir, positive_int, weights_option

__all__ = ["add_export_command", "cmd_export"]


def cmd_export(args: argparse.Namespace) -> int:
    """Write the C library; with ``--build`` compile it and replay the closed loop in C."""
    from finroll.export.writer import export_controller
    from finroll.scenario import load_scenario
    from finroll.tuned import run_options

    sc = load_scenario(args.scenario)
    out = check_output_dir(args.out)
    options = run_options(args.weights, [args.controller]).get(args.controller, {})
    meta = export_controller(args.controller, sc, out, options, daqp_sdist=args.daqp_sdist)
    print(
        f"wrote {args.controller} for {meta['scenario']} (N = {meta['N']}, Ts = {meta['Ts']} s, "
        f"DAQP {meta['daqp']}) to {out}/; build it with: make -C {out}"
    )
    if not args.build:
        return 0
    from finroll.export.build import build_export, python_replay, run_driver

    library = build_export(out)
    timing = run_driver(out, repeats=args.repeats)
    python_s, python_du = python_replay(out, repeats=args.repeats)
    print(f"built {library}")
    print(
        f"C driver (build/finroll_bench replay.csv {args.repeats}): {timing.steps} steps, "
        f"median {1e6 * timing.median:.1f} us, p99 {1e6 * timing.p99:.1f} us per step; "
        f"commands within {timing.max_abs_du:.1e} rad of the Python controller's"
    )
    print(
        f"Python {args.controller} on the same replay: median {1e6 * python_s:.1f} us per step "
        f"(commands within {python_du:.1e} rad of the recorded ones); C is "
        f"{python_s / timing.median:.1f}x faster"
    )
    if timing.max_abs_du > 1e-8:
        print("finroll export: the C commands differ from the Python ones", file=sys.stderr)
        return 1
    return 0


def add_export_command(subparsers: Any) -> None:
    """Register ``export`` on the main parser's ``add_subparsers()`` object."""
    p = subparsers.add_parser("export", help="write a controller as a C library")
    p.add_argument("--controller", required=True, choices=("mpc-qp", "nmpc-rti"))
    p.add_argument("--scenario", required=True, help="shipped scenario name or TOML file")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    weights_option(p)
    p.add_argument("--daqp-sdist", metavar="FILE", help="daqp source distribution (.tar.gz)")
    p.add_argument("--build", action="store_true", help="compile it and time the C driver")
    p.add_argument("--repeats", type=positive_int, default=5, help="--build: replays timed (>= 1)")
    p.set_defaults(func=cmd_export)
