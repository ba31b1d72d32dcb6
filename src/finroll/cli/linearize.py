"""``finroll linearize``: the linearised model of a preset as JSON.

1-DOF presets (:data:`finroll.plant.params.PRESETS`): A, B, E, C, D at the upright origin,
poles, roll natural frequency and damping. Container-ship presets
(:data:`finroll.plant.son_nomoto.params.SHIP_PRESETS`): the MIMO model at straight running at
``--rpm`` with its named states, inputs, wave inputs and outputs, poles, the zeros of each
command to roll and heading, and the rudder-roll limit of the right-half-plane zero.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from finroll.cli.checks import UsageError, check_output_file
from finroll.errors import UnknownNameError

__all__ = ["add_linearize_command", "cmd_linearize", "write_json"]


def write_json(data: Any, target: str | None) -> None:
    """Standard JSON (NaN and inf as null) to a file, or to stdout for ``-`` or None."""
    from finroll.io import atomic_write_text, dumps_strict

    text = dumps_strict(data, indent=2)
    if target in (None, "-"):
        print(text)
    else:
        atomic_write_text(Path(target), text + "\n")


class _AllPresets:
    """Both preset tables, for ``--help`` (imported only when it is shown)."""

    def __iter__(self) -> Iterator[str]:
        from finroll.plant.params import PRESETS
        from finroll.plant.son_nomoto.params import SHIP_PRESETS

        return iter([*PRESETS, *SHIP_PRESETS])

    def __contains__(self, value: object) -> bool:
        return True


def _zeros(lin: Any) -> dict[str, dict[str, dict[str, list[float]]]]:
    out: dict[str, dict[str, dict[str, list[float]]]] = {}
    for name in lin.input_names:
        if name == "n_c":
            continue
        out[name] = {}
        for output in ("phi", "psi"):
            z = lin.zeros(name, output)
            out[name][output] = {"real": z.real.tolist(), "imag": z.imag.tolist()}
    return out


def cmd_linearize(args: argparse.Namespace) -> int:
    """Linearise a preset and write the model as JSON."""
    from finroll.plant.params import PRESETS, preset
    from finroll.plant.son_nomoto.params import SHIP_PRESETS, ship_preset

    if args.preset not in PRESETS and args.preset not in SHIP_PRESETS:
        raise UnknownNameError("preset", args.preset, [*PRESETS, *SHIP_PRESETS])
    check_output_file(args.json or "-", "--json")
    Ts = args.Ts if args.discrete else None
    if args.preset in PRESETS:
        if args.rpm is not None:
            raise UsageError("--rpm applies to the container-ship presets only")
        from finroll.plant.linearize import linearize

        write_json(linearize(preset(args.preset), Ts=Ts).to_dict(), args.json)
        return 0
    from finroll.plant.son_nomoto.limit import rudder_roll_limit
    from finroll.plant.son_nomoto.linear import linearize_ship

    ship = ship_preset(args.preset)
    rpm = 70.0 if args.rpm is None else args.rpm
    lin = linearize_ship(ship, rpm=rpm, Ts=Ts)
    payload = lin.to_dict()
    payload["zeros"] = _zeros(lin)
    cont = lin if Ts is None else linearize_ship(ship, rpm=rpm)
    payload["rudder_roll_limit"] = rudder_roll_limit(cont)
    write_json(payload, args.json)
    return 0


def add_linearize_command(subparsers: Any) -> None:
    """Register ``linearize`` on the main parser's ``add_subparsers()`` object."""
    p = subparsers.add_parser("linearize", help="linearised model of a preset as JSON")
    p.add_argument("--preset", default="paper-consistent", choices=_AllPresets(), help="preset")
    p.add_argument("--discrete", action="store_true", help="Jacobians of the sampled map")
    p.add_argument("--Ts", type=float, default=0.5, help="sample time [s] for --discrete")
    p.add_argument("--rpm", type=float, default=None, help="shaft speed (son-nomoto*; 70)")
    p.add_argument("--json", metavar="FILE", help="output file ('-' or omitted: stdout)")
    p.set_defaults(func=cmd_linearize)
