"""``finroll estimators [NAME]``: the registered estimators, or one estimator's options."""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Sequence
from typing import Any

from finroll.cli.checks import estimator_name, estimator_option, one_line

__all__ = [
    "WITH_ESTIMATOR",
    "add_estimators_command",
    "cmd_estimators",
    "describe_estimator",
    "prepare_scenario",
]


def prepare_scenario(
    scenario: str, controllers: Sequence[str], estimator: str | None = None, command: str = ""
) -> Any:
    """Load and resolve the scenario (with ``--estimator``:
    :meth:`~finroll.scenario.scenario.Scenario.with_estimator`)
    and check the controller names before anything runs; print the resolved scenario's notes
    (e.g. sensors that ``ideal`` does not read) on stderr, one line each, as ``command``."""
    from finroll.controllers.registry import spec
    from finroll.scenario import load_scenario

    sc = load_scenario(scenario)
    for name in controllers:
        spec(name)
    resolved = (sc if estimator is None else sc.with_estimator(estimator)).resolve()
    for note in resolved.notes() if command else []:
        print(f"finroll {command}: note: {one_line(note)}", file=sys.stderr)
    return resolved


def describe_estimator(name: str, width: int = 79) -> str:
    """The page ``finroll estimators NAME`` prints: summary, options, wave models."""
    from finroll.estimation.design import WAVE_MODELS
    from finroll.estimation.registry import ESTIMATORS, PLANT_NAMES

    entry = ESTIMATORS[name]
    lines = textwrap.wrap(f"{name}: {entry.summary}", width, subsequent_indent="  ")
    lines.append("works on: " + ", ".join(PLANT_NAMES[f] for f in entry.plants))
    infos = entry.options.describe()
    lines.append("options ([estimator] keys beside name):" if infos else "options: none")
    indent = " " * 6
    for info in infos:
        unit = f"  [{info.unit}]" if info.unit else ""
        lines.append(f"  {info.name} = {info.default}{unit}")
        text = f"{info.doc} Allowed: {info.allowed}."
        lines += textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent)
    if "wave_model" in entry.options.names():
        lines.append("wave models:")
        lines += [f"  {w.name}: {w.summary}" for w in WAVE_MODELS.values()]
    return "\n".join(lines)


def cmd_estimators(args: argparse.Namespace) -> int:
    """List the registered estimators and their options, or one estimator's page."""
    from finroll.estimation.registry import ESTIMATORS, PLANT_NAMES

    if args.name:
        print(describe_estimator(args.name))
        return 0
    width = max(len(n) for n in ESTIMATORS)
    for name, entry in ESTIMATORS.items():
        options = ", ".join(entry.options.names()) or "none"
        print(f"{name:<{width}}  {entry.summary}")
        print(f"{'':<{width}}  options: {options}")
        plants = ", ".join(PLANT_NAMES[f] for f in entry.plants)
        print(f"{'':<{width}}  works on: {plants}")
    return 0


#: The commands of the main parser given ``--estimator NAME`` here (``sweep`` adds its own,
#: for ``python -m finroll.cli.sweep`` too).
WITH_ESTIMATOR = ("run", "compare", "at-sea")


def add_estimators_command(subparsers: Any) -> None:
    """Register ``estimators`` on the main parser's ``add_subparsers()`` object, and
    ``--estimator`` on the commands of :data:`WITH_ESTIMATOR` (registered before)."""
    for name in WITH_ESTIMATOR:
        estimator_option(subparsers.choices[name])
    p = subparsers.add_parser("estimators", help="list the estimators, or one's options")
    p.add_argument(
        "name",
        nargs="?",
        type=estimator_name,
        metavar="NAME",
        help="show this estimator's options and wave models",
    )
    p.set_defaults(func=cmd_estimators)
