"""The container ship's parts of a comparison report: a table per actuator set, the rudder's
right-half-plane limit beside the results, and the heading and rudder time series.

- :func:`actuator_tables`: one table per actuator set the runs use (heading keeping only, the
  rudder, the fins with the autopilot on the rudder, fins and rudder), each with the roll, the
  heading error, the rudder's and the fins' effort and limits, the speed loss and the step time;
- :func:`rudder_limit_section`: the zero of rudder to roll and what Poisson's integral implies
  in the octave about the roll resonance (:func:`finroll.plant.son_nomoto.limit.rudder_roll_limit`),
  and each run's measured reduction in that band, its measured sensitivity peak outside it and
  Poisson's floor for that peak (:func:`finroll.simulation.ship_limit.band_sensitivity`), as
  the 1-DOF report puts the fin-authority bound beside its results;
- :func:`plot_ship_series`: heading error, rudder angle, roll and fin angle of every run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from finroll.report.document import Document
from finroll.simulation.comparison import Comparison
from finroll.simulation.ship_result import ACTUATOR_SETS, ShipSimResult

__all__ = ["SHIP_COLUMNS", "actuator_tables", "plot_ship_series", "rudder_limit_section"]

#: (metric key, column title) of the tables per actuator set.
SHIP_COLUMNS = [
    ("rms_roll_ss_deg", "RMS roll [deg]"),
    ("roll_reduction_pct", "roll reduction [%]"),
    ("rms_heading_error_ss_deg", "RMS heading error [deg]"),
    ("max_heading_error_deg", "max heading error [deg]"),
    ("rms_rudder_ss_deg", "RMS rudder [deg]"),
    ("rms_rudder_rate_ss_deg_s", "RMS rudder rate [deg/s]"),
    ("rudder_time_at_angle_limit_pct", "rudder at limit [%]"),
    ("rudder_time_at_rate_limit_pct", "rudder at rate limit [%]"),
    ("rms_fin_deg", "RMS fin [deg]"),
    ("time_at_angle_limit_pct", "fin at limit [%]"),
    ("speed_loss_pct", "speed loss [%]"),
    ("step_wall_ms_p50", "step p50 [ms]"),
]
_TITLES = {
    "none": "Heading keeping only",
    "rudder": "Roll damped by the rudder",
    "fins": "Roll damped by the fins (the rudder keeps the heading)",
    "fins+rudder": "Roll damped by fins and rudder together",
}


def _value(run: Any, key: str) -> float:
    return float(run.metrics.get(key, run.timing.get(key, math.nan)))


def actuator_tables(doc: Document, comparison: Comparison) -> None:
    """One table per actuator set of the runs (the reference in the first)."""
    groups: dict[str, list[tuple[str, Any]]] = {a: [] for a in ACTUATOR_SETS}
    groups["none"].append((f"{comparison.reference_name} (reference)", _Reference(comparison)))
    for name, run in comparison.runs.items():
        kind = getattr(run.result, "actuators", None) or "none"
        if name != comparison.reference_name or kind != "none":
            groups[kind].append((name, run))
    doc.heading("Per actuator set")
    doc.paragraph(
        "The container ship's runs by what damps the roll, each against the heading autopilot "
        f"alone ({comparison.reference_name}) on the same waves. RMS values after the "
        "transient; the rudder is 'at limit' while its command is saturated; speed loss "
        "against straight running at the same shaft speed."
    )
    for kind, rows in groups.items():
        if not rows:
            continue
        doc.heading(_TITLES[kind], level=3)
        doc.table(
            ["controller", *(t for _, t in SHIP_COLUMNS)],
            [[name, *(_value(run, k) for k, _ in SHIP_COLUMNS)] for name, run in rows],
        )


class _Reference:
    """The reference run with the metrics the comparison computed for it."""

    def __init__(self, comparison: Comparison) -> None:
        from finroll.simulation.metrics import compute_metrics, timing_summary

        ref = comparison.reference
        self.result = ref
        self.metrics = compute_metrics(ref, reference=ref)
        self.timing = timing_summary(ref)


def rudder_limit_section(doc: Document, comparison: Comparison) -> None:
    """The rudder's zero, Poisson's bound in the octave about the resonance, and each
    rudder-using run's measured band reduction against it."""
    from finroll.plant.son_nomoto.limit import rudder_roll_limit
    from finroll.simulation.ship_limit import band_sensitivity

    lim = rudder_roll_limit(comparison.resolved.problem.linear_continuous)  # type: ignore[arg-type]
    doc.heading("The rudder's right-half-plane zero")
    if lim["zero_rad_s"] is None:
        doc.paragraph("Rudder to roll has no right-half-plane zero on this ship.")
        return
    lo, hi = lim["band_rad_s"]
    bounds = ", ".join(f"{v:.1f} % for |S| <= {k}" for k, v in lim["bound_by_peak"].items())
    doc.paragraph(
        f"Rudder to roll has a real zero at {lim['zero_rad_s']:.4f} rad/s, beside the roll "
        f"resonance at {lim['roll_frequency_rad_s']:.4f} rad/s. Poisson's integral gives the "
        f"octave {lo:.3f}-{hi:.3f} rad/s {100 * lim['band_weight_share']:.1f} % of its weight: "
        f"a linear rudder-roll loop reduces roll in it by at most {bounds} elsewhere. Below, "
        "each run's measured reduction in the octave (roll spectra against the reference's), "
        "its largest measured sensitivity outside it where the sea excites roll, and the "
        "floor Poisson sets for that peak (fins have no such zero)."
    )
    ref = comparison.reference
    rows = []
    for name, run in comparison.runs.items():
        r = run.result
        if not isinstance(r, ShipSimResult) or not r.ok or not ref.ok:
            continue
        if r.actuators not in ("rudder", "fins+rudder", "fins"):
            continue
        s = band_sensitivity(r, ref, lim["zero_rad_s"], (lo, hi))
        rows.append(
            [
                name,
                r.actuators,
                s["band_reduction_pct"],
                s["peak_outside"],
                s["peak_frequency_rad_s"],
                s["poisson_floor_pct"] if r.actuators != "fins" else math.nan,
            ]
        )
    if rows:
        doc.table(
            [
                "controller",
                "actuators",
                "reduction in the octave [%]",
                "peak |S| outside",
                "at [rad/s]",
                "Poisson's most for that peak [%]",
            ],
            rows,
        )


def plot_ship_series(results: Mapping[str, ShipSimResult]) -> Figure:
    """Heading error, rudder angle, roll and fin angle of every run, on one time axis."""
    from finroll.simulation.ship_metrics import heading_error

    fig, axes = plt.subplots(4, 1, figsize=(9.0, 9.0), sharex=True, layout="constrained")
    panels = [
        ("heading error [deg]", heading_error),
        ("rudder delta [deg]", lambda r: r.state("delta")),
        ("roll phi [deg]", lambda r: r.state("phi")),
        ("fin alpha_m [deg]", lambda r: r.x[:, 2]),
    ]
    for ax, (label, get) in zip(axes, panels, strict=True):
        for i, (name, r) in enumerate(results.items()):
            ax.plot(r.t, np.rad2deg(get(r)), lw=1.0, color=f"C{i % 10}", label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    first = next(iter(results.values()))
    for sign in (1, -1):
        axes[1].axhline(sign * np.rad2deg(first.rudder_max), color="k", ls="--", lw=0.8)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    axes[-1].set_xlabel("time t [s]")
    return fig
