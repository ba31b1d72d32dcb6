"""``finroll manoeuvre``: turning circle or zig-zag of a container-ship preset.

``finroll manoeuvre --preset son-nomoto --kind turning-circle|zigzag --rudder-deg 10
[--switch-deg 10] [--rpm 70] [--json FILE|-] [--plot FILE]``: the measures of
:mod:`finroll.plant.son_nomoto.manoeuvres` as a table on stdout, or as JSON (``-``: stdout);
``--plot`` writes the track and the time series as PNG. Exit 1 when the manoeuvre did not
get through (the measures it could not reach are null).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from finroll.cli.checks import check_output_file
from finroll.cli.linearize import write_json
from finroll.errors import UnknownNameError

__all__ = ["add_manoeuvre_command", "cmd_manoeuvre"]

KINDS = ("turning-circle", "zigzag")


def _table(result: dict[str, Any]) -> str:
    lines = []
    for key, value in result.items():
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.4g}" for v in value)
        lines.append(f"{key:<26} {value}")
    return "\n".join(lines)


def _plot(result: Any, path: str) -> None:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from finroll.io import atomic_write_bytes
    from finroll.units import to_deg

    tr = result.track
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    ax[0, 0].plot(tr["y"], tr["x"])
    ax[0, 0].set(xlabel="east y [m]", ylabel="north x [m]", title="track", aspect="equal")
    ax[0, 1].plot(tr.t, to_deg(tr["psi"]), label="heading")
    ax[0, 1].plot(tr.t, to_deg(tr["delta"]), label="rudder")
    ax[0, 1].set(xlabel="t [s]", ylabel="[deg]")
    ax[0, 1].legend()
    ax[1, 0].plot(tr.t, to_deg(tr["phi"]))
    ax[1, 0].set(xlabel="t [s]", ylabel="roll [deg]")
    ax[1, 1].plot(tr.t, tr.speed)
    ax[1, 1].set(xlabel="t [s]", ylabel="speed [m/s]")
    for a in ax.flat:
        a.grid(True)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(Path(path), buf.getvalue())


def cmd_manoeuvre(args: argparse.Namespace) -> int:
    """Run the manoeuvre; print or write its measures."""
    from finroll.plant.son_nomoto.manoeuvres import turning_circle, zigzag
    from finroll.plant.son_nomoto.params import SHIP_PRESETS, ship_preset

    if args.preset not in SHIP_PRESETS:
        raise UnknownNameError("container-ship preset", args.preset, SHIP_PRESETS)
    if args.json:
        check_output_file(args.json, "--json")
    if args.plot:
        check_output_file(args.plot, "--plot", stdout=False)
    ship = ship_preset(args.preset)
    if args.kind == "turning-circle":
        result: Any = turning_circle(ship, args.rudder_deg, args.rpm)
    else:
        result = zigzag(ship, args.rudder_deg, args.switch_deg, args.rpm)
    payload = {"preset": args.preset, **result.to_dict()}
    if args.json:
        write_json(payload, args.json)
    else:
        print(_table(payload))
    if args.plot:
        _plot(result, args.plot)
    if not result.complete:
        print(
            f"finroll manoeuvre: the {args.kind} did not complete in the time allowed "
            "(its missing measures are null)",
            file=sys.stderr,
        )
        return 1
    return 0


def add_manoeuvre_command(subparsers: Any) -> None:
    """Register ``manoeuvre`` on the main parser's ``add_subparsers()`` object."""
    p = subparsers.add_parser("manoeuvre", help="turning circle or zig-zag of a ship preset")
    p.add_argument("--preset", default="son-nomoto", help="son-nomoto, -rrd or -fins")
    p.add_argument("--kind", required=True, choices=KINDS, help="the manoeuvre")
    p.add_argument("--rudder-deg", type=float, default=10.0, help="rudder angle [deg]")
    p.add_argument("--switch-deg", type=float, default=None, help="zigzag heading [deg]")
    p.add_argument("--rpm", type=float, default=70.0, help="shaft speed [rpm]")
    p.add_argument("--json", metavar="FILE", help="measures as JSON ('-': stdout)")
    p.add_argument("--plot", metavar="FILE", help="track and time series, PNG")
    p.set_defaults(func=cmd_manoeuvre)
