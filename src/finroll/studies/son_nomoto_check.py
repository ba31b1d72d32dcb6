"""The container ship against its published data: the numbers of ``docs/son-nomoto.md``.

Run as a tool::

    python -m finroll.studies.son_nomoto_check [--rpm 70] [--lipschitz] [--json FILE]

It prints (Markdown) the straight-running speed, the prime Jacobian of the nonlinear model
against the published linear model of [F21] at its 7 m/s (entry by entry, relative
difference), the roll mode and rudder-to-roll zero of both, the rudder-roll limit, the fins
the sizing rule gives, the RMS wave loads of sea states 5-7 at beam and quartering headings,
and with ``--lipschitz`` the remainder bound.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["son_nomoto_check"]

_ROWS = ("v", "r", "p")


def _prime_table(pd: Any, hull: Any) -> list[dict[str, Any]]:
    """Entries of ``M', N', G', b'``; ``rudder_*`` is each one's part from the rudder (less
    the same model without a rudder), in the model and in the print."""
    from finroll.plant.son_nomoto.data import PUBLISHED_LINEAR as P

    rows = []
    pairs = [("M", pd.M, P.M, hull.M), ("N", pd.N, P.N, hull.N)]
    pairs += [("G", pd.G[:, None], P.G[:, [2]], hull.G[:, None])]
    pairs += [("b", pd.b[:, None], P.b[:, None], hull.b[:, None])]
    for name, ours, printed, bare in pairs:
        for (i, j), value in np.ndenumerate(printed):
            col = "phi" if name == "G" else ("delta" if name == "b" else _ROWS[j])
            rel = None if value == 0 else float(ours[i, j] / value - 1.0)
            rows.append(
                {
                    "matrix": name,
                    "row": _ROWS[i],
                    "column": col,
                    "published": float(value),
                    "model": float(ours[i, j]),
                    "relative_difference": rel,
                    "rudder_model": float(ours[i, j] - bare[i, j]),
                    "rudder_published": float(value - bare[i, j]),
                }
            )
    return rows


def _mode_and_zero(A: np.ndarray, b: np.ndarray) -> dict[str, float]:
    from finroll.plant.son_nomoto.linear import transmission_zeros

    poles = np.linalg.eigvals(A)
    pole = poles[np.argmax(poles.imag)]
    z = transmission_zeros(A, b.reshape(-1, 1), np.eye(A.shape[0])[[3]])
    return {
        "roll_frequency_rad_s": float(abs(pole)),
        "roll_damping_ratio": float(-pole.real / abs(pole)),
        "rhp_zero_rad_s": float(z[z.real > 0].real.max()),
    }


def _wave_rms(ship: Any, speed: float) -> list[dict[str, Any]]:
    from finroll.plant.son_nomoto.waves import ShipIrregularSea
    from finroll.plant.waves import IrregularSea

    rows = []
    for code in (5, 6, 7):
        for heading in (90.0, 45.0):
            sea = IrregularSea.from_sea_state(code, heading=math.radians(heading), speed=speed)
            c = ShipIrregularSea(sea, ship).coefficients
            rms = np.sqrt(np.sum(c**2, axis=1) / 2.0)  # a sum of cosines: sum a_i^2 / 2
            rows.append(
                {
                    "sea_state": code,
                    "heading_deg": heading,
                    "rms_Y_N": float(rms[0]),
                    "rms_K_N_m": float(rms[1]),
                    "rms_N_N_m": float(rms[2]),
                }
            )
    return rows


def son_nomoto_check(rpm: float = 70.0, lipschitz: bool = False) -> dict[str, Any]:
    """The comparison as a dictionary (SI)."""
    from finroll.plant.son_nomoto.data import PUBLISHED_LINEAR, SON_NOMOTO
    from finroll.plant.son_nomoto.fins import reference_heel
    from finroll.plant.son_nomoto.limit import rudder_roll_limit
    from finroll.plant.son_nomoto.linear import linearize_ship, prime_derivatives
    from finroll.plant.son_nomoto.operating import rpm_for_speed, straight_running_speed
    from finroll.plant.son_nomoto.params import ship_preset

    ship = ship_preset("son-nomoto")
    U0 = PUBLISHED_LINEAR.U0
    rpm0 = rpm_for_speed(SON_NOMOTO, U0)
    pd = prime_derivatives(ship, rpm0)
    out: dict[str, Any] = {"rpm": rpm, "speed_m_s": straight_running_speed(SON_NOMOTO, rpm)}
    out["rpm_for_published_speed"] = rpm0
    no_rudder = ship.replace(data=dataclasses.replace(SON_NOMOTO, rudder_area=0.0))
    out["prime"] = _prime_table(pd, prime_derivatives(no_rudder, rpm0))
    out["rudder_inflow"] = pd.rudder_inflow
    d = SON_NOMOTO
    out["advance_ratio"] = (1.0 - d.w_p) * U0 / (rpm0 / 60.0 * d.propeller_diameter)
    b_pub = PUBLISHED_LINEAR.b
    out["printed_rudder_inflow"] = pd.rudder_inflow * math.sqrt(b_pub[0] / pd.b[0])
    out["rudder_levers"] = {
        "model": [-pd.b[1] / pd.b[0], -pd.b[2] / pd.b[0]],
        "published": [-b_pub[1] / b_pub[0], -b_pub[2] / b_pub[0]],
    }
    swapped = dataclasses.replace(PUBLISHED_LINEAR, b=pd.b)
    lin0 = linearize_ship(ship, rpm=rpm0)
    lateral = [lin0.state_names.index(k) for k in ("v", "r", "p", "phi")]
    col = lin0.state_names.index("delta")
    out["published_at_7_m_s"] = _mode_and_zero(*PUBLISHED_LINEAR.state_matrices(U0))
    out["model_at_7_m_s"] = _mode_and_zero(lin0.A[np.ix_(lateral, lateral)], lin0.A[lateral, col])
    out["published_with_model_b_at_7_m_s"] = _mode_and_zero(*swapped.state_matrices(U0))
    lin = linearize_ship(ship, rpm=rpm)
    q = 0.5 * d.rho * d.L**3 * out["speed_m_s"] ** 2
    out["rudder_yaw_moment_10_deg_N_m"] = float(pd.b[1] * q * math.radians(10.0))
    A1, b1 = PUBLISHED_LINEAR.state_matrices(out["speed_m_s"])
    out["published_at_rpm"] = _mode_and_zero(A1, b1)
    out["model_at_rpm"] = _mode_and_zero(lin.A[np.ix_(lateral, lateral)], lin.A[lateral, col])
    out["rudder_roll_limit"] = rudder_roll_limit(lin)
    fins = ship_preset("son-nomoto-fins")
    out["fins"] = {
        "area_m2": fins.fin_area,
        "lever_m": fins.fin_lever,
        "authority_heel_deg": math.degrees(reference_heel()),
        "roll_damping_ratio_fins_fixed": linearize_ship(fins, rpm=rpm).roll_mode()[1],
    }
    out["wave_rms"] = _wave_rms(ship, out["speed_m_s"])
    if lipschitz:
        from finroll.plant.son_nomoto.lipschitz import ship_lipschitz_bound

        out["lipschitz"] = {
            n: ship_lipschitz_bound(ship_preset(n), rpm=rpm).to_dict()
            for n in ("son-nomoto", "son-nomoto-fins")
        }
    return out


def format_check(out: dict[str, Any]) -> str:
    """The comparison as Markdown."""
    lev = out["rudder_levers"]
    lines = [
        f"straight running at {out['rpm']:g} rpm: {out['speed_m_s']:.4f} m/s; the "
        f"published 7 m/s needs {out['rpm_for_published_speed']:.2f} rpm; advance ratio "
        f"{out['advance_ratio']:.4f}; rudder inflow u_R' {out['rudder_inflow']:.4f} (the "
        f"print's b' corresponds to {out['printed_rudder_inflow']:.4f}); the rudder's yaw "
        f"and roll levers over its sway force {lev['model'][0]:.4f}, {lev['model'][1]:.4f} "
        f"(print {lev['published'][0]:.4f}, {lev['published'][1]:.4f}); rudder yaw moment at "
        f"10 deg {out['rudder_yaw_moment_10_deg_N_m']:.3g} N m",
        "",
        "| matrix | row | column | published | model | difference | rudder part: model, print |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in out["prime"]:
        rel = (
            "-" if r["relative_difference"] is None else f"{100 * r['relative_difference']:+.2f} %"
        )
        lines.append(
            f"| {r['matrix']}' | {r['row']} | {r['column']} | {r['published']:.6g} "
            f"| {r['model']:.6g} | {rel} | {r['rudder_model']:.3g}, {r['rudder_published']:.3g} |"
        )
    lines += [
        "",
        "| model | roll frequency rad/s | damping | RHP zero rad/s |",
        "|---|---|---|---|",
    ]
    keys = ("published_at_7_m_s", "model_at_7_m_s", "published_with_model_b_at_7_m_s")
    for key in (*keys, "published_at_rpm", "model_at_rpm"):
        m = out[key]
        lines.append(
            f"| {key} | {m['roll_frequency_rad_s']:.4f} | {m['roll_damping_ratio']:.4f} "
            f"| {m['rhp_zero_rad_s']:.4f} |"
        )
    lim = out["rudder_roll_limit"]
    lines += [
        "",
        f"rudder-roll limit: band {lim['band_rad_s'][0]:.4f}-{lim['band_rad_s'][1]:.4f} "
        f"rad/s holds {100 * lim['band_weight_share']:.1f} % of the Poisson weight; bound "
        + ", ".join(f"{v:.1f} % at |S| <= {k}" for k, v in lim["bound_by_peak"].items())
        + f"; 50 % needs |S| = {lim['peak_for_50_pct']:.3f} outside",
    ]
    f = out["fins"]
    lines += [
        "",
        f"fins: {f['area_m2']:.3f} m^2 at {f['lever_m']:.2f} m, authority "
        f"{f['authority_heel_deg']:.3f} deg; roll damping with fins fixed "
        f"{f['roll_damping_ratio_fins_fixed']:.4f}",
        "",
        "| sea state | heading deg | RMS Y_w N | RMS K_w N m | RMS N_w N m |",
        "|---|---|---|---|---|",
    ]
    for w in out["wave_rms"]:
        lines.append(
            f"| {w['sea_state']} | {w['heading_deg']:g} | {w['rms_Y_N']:.3g} | "
            f"{w['rms_K_N_m']:.3g} | {w['rms_N_N_m']:.3g} |"
        )
    for name, b in out.get("lipschitz", {}).items():
        lines += [
            "",
            f"Lipschitz {name}: w = {b['w']:.4g}, holds {b['holds']} "
            f"(worst ratios {b['worst_ratio_W']:.3f}, {b['worst_ratio_w']:.3f})",
        ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """The tool."""
    from finroll.errors import FinrollError

    p = argparse.ArgumentParser(prog="python -m finroll.studies.son_nomoto_check")
    p.add_argument("--rpm", type=float, default=70.0, help="shaft speed [rpm]")
    p.add_argument("--lipschitz", action="store_true", help="also the remainder bound (slow)")
    p.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    args = p.parse_args(argv)
    try:
        out = son_nomoto_check(args.rpm, args.lipschitz)
    except FinrollError as exc:
        print(f"son_nomoto_check: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        from pathlib import Path

        from finroll.io import atomic_write_text, dumps_strict

        atomic_write_text(Path(args.json), dumps_strict(out, indent=2) + "\n")
    print(format_check(out), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
