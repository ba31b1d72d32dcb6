"""The ``finroll`` command line.

Every subcommand is a thin shell over the library. Usage errors (a bad name, a bad value, a
missing file) exit with code 2 and one line on stderr; results go to stdout or to files.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError

__all__ = ["main"]


def _write_json(data: Any, target: str | None) -> None:
    """Write JSON to a file path, or to stdout for ``-``."""
    text = json.dumps(data, indent=2, allow_nan=True)
    if target in (None, "-"):
        print(text)
    else:
        from finroll.io import atomic_write_text

        atomic_write_text(Path(target), text + "\n")


def cmd_consistency(args: argparse.Namespace) -> int:
    """Print the paper's contradictions with the numbers finroll computes."""
    from finroll.plant.consistency import consistency_report, format_report

    findings = consistency_report()
    if args.json:
        _write_json([f.__dict__ for f in findings], args.json)
    else:
        print(format_report(findings))
    return 0


def cmd_linearize(args: argparse.Namespace) -> int:
    """Linearise a preset at the origin and write A, B, E, C, D, poles, wn and zeta as JSON."""
    from finroll.plant.linearize import linearize
    from finroll.plant.params import preset

    lin = linearize(preset(args.preset), Ts=args.Ts if args.discrete else None)
    _write_json(lin.to_dict(), args.json or "-")
    return 0


def cmd_controllers(args: argparse.Namespace) -> int:
    """List registered controllers, their summaries and whether they are usable here."""
    from finroll.controllers.registry import REGISTRY

    width = max(len(n) for n in REGISTRY)
    for name, spec in REGISTRY.items():
        missing = spec.missing()
        state = "ok" if not missing else f"missing {', '.join(missing)}"
        print(f"{name:<{width}}  {state:<8}  {spec.summary}")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="finroll", description="Ship roll stabilisation with active fins."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("consistency", help="compute the paper's contradictions")
    p.add_argument("--json", metavar="FILE", help="write the findings as JSON ('-': stdout)")
    p.set_defaults(func=cmd_consistency)

    p = sub.add_parser("linearize", help="linearised model of a preset as JSON")
    p.add_argument("--preset", default="paper-consistent", help="plant preset")
    p.add_argument("--discrete", action="store_true", help="Jacobians of the sampled map")
    p.add_argument("--Ts", type=float, default=0.5, help="sample time [s] for --discrete")
    p.add_argument("--json", metavar="FILE", help="output file ('-' or omitted: stdout)")
    p.set_defaults(func=cmd_linearize)

    p = sub.add_parser("controllers", help="list the registered controllers")
    p.set_defaults(func=cmd_controllers)

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``finroll`` console script."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (FinrollError, FileNotFoundError) as exc:
        print(f"finroll {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"finroll {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
