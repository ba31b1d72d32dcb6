"""Fin sizing per formulation: what fin area reaches a roll reduction target, each tuned.

"What fin area reaches 50 % RMS roll reduction in sea state 6 beam seas at 18 kn, per
formulation?" For each fin area scale (times the paper's 4.18 m^2 per fin) the ship is
``paper-consistent`` with ``fin_area`` scaled and the hull damping held at the x1 value
(``kp`` passed explicitly: a bigger fin adds its own flow damping to an unchanged hull, so
the passive, fixed-fin damping ratio rises with the area, 0.127 at x1 to 0.139 at x8); every
controller is tuned on it (:func:`finroll.studies.tuning.run_tune`: its front on training
seeds, the best point on held-out seeds), and its best roll reduction against the area is
interpolated (linearly in log area) for the first scale that reaches the target. The physics
and the measured numbers are in ``docs/sizing.md``.

Run as a tool::

    python -m finroll.studies.fin_sizing --out sizing \\
        --controllers "phase-lead,lqr,mpc-qp,kf=mpc-qp[estimator=kalman;wave_estimate=true]" \\
        --scales 8,16,24,32,48 [--duration 1200] [--points 6] [--workers 2]

``--controllers`` takes variants (:mod:`finroll.variants`): the estimated, wave-predicting
formulations beside the full-state ones, each tuned with its estimator and options fixed.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from finroll.plant.params import preset
from finroll.variants import Variant

__all__ = ["SizingResult", "area_for_target", "run_sizing", "sized_scenario_toml"]

#: Fin area scales of the study [-] (times the paper's fin area).
SCALES = (8.0, 16.0, 24.0, 32.0, 48.0)


def sized_scenario_toml(
    scale: float,
    *,
    sea_state: int = 6,
    heading_deg: float = 90.0,
    speed_kn: float = 18.0,
    duration_s: float = 1200.0,
    transient_s: float = 120.0,
) -> str:
    """A scenario file: paper-consistent with ``scale`` x the fin area, hull damping fixed."""
    base = preset("paper-consistent")
    return f"""name = "ss{sea_state}-fins{scale:g}"
description = "Sea state {sea_state}, beam {heading_deg:g} deg, {speed_kn:g} kn, fins x{scale:g}"
duration_s = {duration_s!r}
Ts_s = 0.5
transient_s = {transient_s!r}

[plant]
preset = "paper-consistent"
speed_kn = {speed_kn!r}

[plant.overrides]
fin_area = {scale * base.fin_area!r}
kp = {base.kp!r}

[initial]
roll0_deg = 0.0

[sea]
type = "spectrum"
spectrum = "jonswap"
sea_state = {sea_state}
gamma = 3.3
heading_deg = {heading_deg!r}
moment_model = "froude-krylov"
seed = 1
n_components = 200
"""


def area_for_target(
    scales: Sequence[float], rr: Sequence[float | None], target: float
) -> float | None:
    """The first fin scale at which ``rr`` [%] reaches ``target`` [%], linear in log scale.

    None when no scale reaches it (or the values before the crossing are missing).
    """
    prev: tuple[float, float] | None = None
    for s, r in zip(scales, rr, strict=True):
        if r is None or not math.isfinite(r):
            prev = None
            continue
        if r >= target:
            if prev is None:
                return s if s == scales[0] else None
            (s0, r0) = prev
            f = (target - r0) / (r - r0)
            return float(math.exp(math.log(s0) + f * (math.log(s) - math.log(s0))))
        prev = (s, r)
    return None


@dataclass
class SizingResult:
    """Best roll reduction per scale and controller, and the area for the target."""

    scales: tuple[float, ...]
    best: dict[str, list[dict[str, Any] | None]]
    area: dict[str, float | None]
    target_pct: float
    failed: list[str]

    def to_dict(self) -> dict[str, Any]:
        return {
            "scales": list(self.scales),
            "target_roll_reduction_pct": self.target_pct,
            "best": self.best,
            "area_scale_for_target": self.area,
            "failed": self.failed,
        }


def run_sizing(
    out: str | Path,
    controllers: Sequence[str | Variant],
    *,
    scales: Sequence[float] = SCALES,
    target_pct: float = 50.0,
    duration_s: float = 1200.0,
    transient_s: float = 120.0,
    seeds: tuple[int, ...] = (1, 2, 3),
    held_out_seeds: tuple[int, ...] = (11, 12, 13),
    points: int | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> SizingResult:
    """Tune every controller on every fin scale (``OUT/fins<k>/``, resumable; the fronts of
    each scale in ``OUT/fronts/fins<k>.json``, a ``finroll compare --fronts`` file); see above.

    ``controllers``: names or variants (:mod:`finroll.variants`); the result is keyed by label.
    """
    from finroll.io import atomic_write_text, dumps_strict
    from finroll.studies.tuning import TuneSpec, run_tune
    from finroll.variant_runs import as_variants

    out = Path(out)
    variants = as_variants(controllers)
    labels = [v.name for v in variants]
    best: dict[str, list[dict[str, Any] | None]] = {c: [] for c in labels}
    failed: list[str] = []
    for k in scales:
        path = out / "scenarios" / f"fins{k:g}.toml"
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(
            path, sized_scenario_toml(k, duration_s=duration_s, transient_s=transient_s)
        )
        spec = TuneSpec(str(path), tuple(variants), seeds, held_out_seeds, points=points)
        result = run_tune(spec, out / f"fins{k:g}", workers=workers, progress=progress)
        fronts = out / "fronts" / f"fins{k:g}.json"  # finroll compare --fronts reads it
        fronts.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(fronts, dumps_strict(result.data, indent=1) + "\n")
        failed += [f"x{k:g}: {line}" for line in result.failed]
        for c in labels:
            best[c].append(result.data["controllers"][c]["best"])
    area = {
        c: area_for_target(
            list(scales), [b["roll_reduction_pct"] if b else None for b in best[c]], target_pct
        )
        for c in labels
    }
    return SizingResult(tuple(scales), best, area, target_pct, failed)


def _se(point: dict[str, Any]) -> float:
    se = point.get("roll_reduction_se_pct")
    return float("nan") if se is None else float(se)


def format_table(result: SizingResult) -> str:
    """Markdown: best roll reduction [%] (held-out mean ± SE over seeds, at RMS fin) per scale."""
    head = ["controller", *(f"x{k:g}" for k in result.scales), f"area for {result.target_pct:g} %"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for c, points in result.best.items():
        cells = [
            "-"
            if b is None
            else f"{b['roll_reduction_pct']:.1f} ± {_se(b):.1f} ({b['rms_fin_deg']:.1f} deg)"
            for b in points
        ]
        a = result.area[c]
        top = max(result.scales)
        cells.append(f"x{a:.1f}" if a is not None else f"> x{top:g}")
        lines.append("| " + " | ".join([c, *cells]) + " |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """The tool: run the study, print the table, write ``OUT/sizing.json``."""
    from finroll.errors import FinrollError
    from finroll.io import atomic_write_text, dumps_strict
    from finroll.variants import parse_variants

    p = argparse.ArgumentParser(prog="python -m finroll.studies.fin_sizing")
    p.add_argument("--out", required=True)
    p.add_argument(
        "--controllers",
        default="phase-lead,lqr,mpc-qp,pid,lqg=lqr[estimator=kalman;wave_estimate=true],"
        "mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true]",
        help="names or variants (default: the full-state ones and the estimated LQG and mpc-qp)",
    )
    p.add_argument("--scales", default=",".join(f"{k:g}" for k in SCALES))
    p.add_argument("--target", type=float, default=50.0, help="roll reduction target [%%]")
    p.add_argument("--duration", type=float, default=1200.0, help="simulated time per run [s]")
    p.add_argument("--points", type=int, default=None, help="thin each knob grid")
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args(argv)
    try:
        result = run_sizing(
            args.out,
            parse_variants(args.controllers),
            scales=[float(k) for k in args.scales.split(",")],
            target_pct=args.target,
            duration_s=args.duration,
            transient_s=min(120.0, args.duration / 4),
            points=args.points,
            workers=args.workers,
        )
    except (FinrollError, ValueError) as exc:
        print(f"fin_sizing: error: {exc}", file=sys.stderr)
        return 2
    atomic_write_text(
        Path(args.out) / "sizing.json", dumps_strict(result.to_dict(), indent=2) + "\n"
    )
    print(format_table(result), end="")
    return 1 if result.failed else 0


if __name__ == "__main__":
    sys.exit(main())
