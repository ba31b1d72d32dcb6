"""Fronts of roll reduction against effort: points over seeds, the Pareto filter, reading off.

A *point* is one controller at one knob value, its metrics averaged over seeds. A front is
the points no other point beats on both counts (less or equal effort and more or equal
roll reduction), sorted by effort: along it the roll reduction rises with the effort. The
effort is the RMS fin angle (``rms_fin_deg``) unless a function is given another metric
(``effort``: ``rms_rudder_ss_deg`` for the container ship's rudder controllers,
:attr:`finroll.studies.tuning.knobs.EffortKnob.effort`); the ship's points keep
:data:`SHIP_FRONT_METRICS`, its RMS heading error among them.

LQR, PID and phase-lead fronts need the filter: past their best gain a clipped linear
law (or a relay with a fixed lead) switches on the wrong phase and loses roll reduction while
it spends the same fin, so the knob "overdrives" there.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "FRONT_METRICS",
    "SEED_METRICS",
    "SE_KEYS",
    "SHIP_FRONT_METRICS",
    "SHIP_SE_KEYS",
    "at_effort",
    "best_point",
    "budget_point",
    "dominating",
    "front_metrics",
    "pareto_front",
    "seeds_at_effort",
    "summarize_point",
]

#: The metrics of a front point (means over seeds), after its ``params``.
FRONT_METRICS = (
    "roll_reduction_pct",
    "rms_fin_deg",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "stall_fraction",
)
#: The metrics of a front point on the container ship (plant family ``ship4``).
SHIP_FRONT_METRICS = (
    "roll_reduction_pct",
    "rms_rudder_ss_deg",
    "rms_heading_error_ss_deg",
    "rms_rudder_rate_ss_deg_s",
    "rudder_time_at_angle_limit_pct",
    "rudder_time_at_rate_limit_pct",
    "rms_fin_deg",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "speed_loss_pct",
)


def front_metrics(plant: str = "roll") -> tuple[str, ...]:
    """The metrics of a front point on plant family ``plant`` (``roll`` or ``ship4``)."""
    return SHIP_FRONT_METRICS if plant == "ship4" else FRONT_METRICS


#: Per-seed values a point keeps (for paired differences between fronts), and the keys of
#: their standard errors over seeds.
SEED_METRICS = ("roll_reduction_pct", "rms_roll_reduction_pct", "rms_fin_deg")
SE_KEYS = {
    "roll_reduction_pct": "roll_reduction_se_pct",
    "rms_roll_reduction_pct": "rms_roll_reduction_se_pct",
    "rms_fin_deg": "rms_fin_se_deg",
}
#: The ship's per-seed values and their standard errors, beside :data:`SEED_METRICS`.
SHIP_SE_KEYS = {
    "rms_rudder_ss_deg": "rms_rudder_se_deg",
    "rms_heading_error_ss_deg": "rms_heading_error_se_deg",
}


def summarize_point(
    rows: Sequence[Mapping[str, Any]], metrics: Sequence[str] = FRONT_METRICS
) -> dict[str, Any]:
    """Mean, spread and standard error over the seeds of one point's rows (all ``ok``).

    Returns
    -------
    dict
        Every entry of ``metrics`` (:data:`FRONT_METRICS`, or :data:`SHIP_FRONT_METRICS`)
        and ``rms_roll_reduction_pct`` as the mean over the
        rows; ``roll_reduction_std_pct`` / ``rms_fin_std_deg`` (sample standard deviation,
        ddof 1; 0 for one row); the standard errors of the mean of :data:`SEED_METRICS`
        (:data:`SE_KEYS`, :func:`finroll.statistics.mean_se`; None for one row), and on the
        ship of the RMS rudder angle and heading error too; ``seeds``
        (the number of rows) and ``per_seed`` (seed as text -> those values of
        that seed's run; rows without a seed column are numbered).
    """
    from finroll.statistics import mean_se

    se_keys = {**SE_KEYS, **(SHIP_SE_KEYS if "rms_rudder_ss_deg" in metrics else {})}
    out: dict[str, Any] = {}
    for key in metrics:
        out[key] = float(np.mean([float(r[key]) for r in rows]))
    for key, name in (
        ("roll_reduction_pct", "roll_reduction_std_pct"),
        ("rms_fin_deg", "rms_fin_std_deg"),
    ):
        values = [float(r[key]) for r in rows]
        out[name] = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    have = [k for k in se_keys if all(k in r for r in rows)]
    for key in have:
        stats = mean_se([float(r[key]) for r in rows])
        out.setdefault(key, stats.mean)
        out[se_keys[key]] = stats.se if math.isfinite(stats.se) else None
    out["seeds"] = len(rows)
    out["per_seed"] = {
        str(r.get("seed", i)): {k: float(r[k]) for k in have} for i, r in enumerate(rows)
    }
    return out


def pareto_front(
    points: Iterable[Mapping[str, Any]], effort: str = "rms_fin_deg"
) -> list[dict[str, Any]]:
    """The non-dominated points, sorted by ``effort`` (roll reduction strictly rising).

    A point is kept when every point with less or equal ``effort`` (default the RMS fin
    angle) has less ``roll_reduction_pct``. Points with a NaN in either are dropped.
    """
    good = [
        dict(p)
        for p in points
        if math.isfinite(p[effort]) and math.isfinite(p["roll_reduction_pct"])
    ]
    good.sort(key=lambda p: (p[effort], -p["roll_reduction_pct"]))
    front: list[dict[str, Any]] = []
    for p in good:
        if not front or p["roll_reduction_pct"] > front[-1]["roll_reduction_pct"]:
            front.append(p)
    return front


def best_point(front: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """The point of largest roll reduction (the front's last), or None for an empty front."""
    return dict(max(front, key=lambda p: p["roll_reduction_pct"])) if front else None


def budget_point(
    front: Sequence[Mapping[str, Any]], budget_deg: float, effort: str = "rms_fin_deg"
) -> dict[str, Any] | None:
    """The point of largest roll reduction within a budget [deg] of ``effort`` (default the
    RMS fin angle), or None."""
    return best_point([p for p in front if p[effort] <= budget_deg])


def at_effort(
    front: Sequence[Mapping[str, Any]], rms_fin_deg: float, effort: str = "rms_fin_deg"
) -> float | None:
    """Roll reduction [%] at the RMS fin angle ``rms_fin_deg`` [deg], read off the front
    (at that value of ``effort`` when another is named).

    Linear interpolation between the two front points around it; None outside the front's
    range (no tuning of this controller spends exactly that fin; extrapolating would invent
    one). A front of one point answers only at its own RMS fin angle.
    """
    if not front:
        return None
    fin = np.array([p[effort] for p in front], dtype=float)
    rr = np.array([p["roll_reduction_pct"] for p in front], dtype=float)
    if not fin[0] <= rms_fin_deg <= fin[-1]:
        return None
    return float(np.interp(rms_fin_deg, fin, rr))


def dominating(
    front: Sequence[Mapping[str, Any]], point: Mapping[str, Any], effort: str = "rms_fin_deg"
) -> dict | None:
    """The front point that beats a dropped ``point``: of those with less or equal
    ``effort`` (default RMS fin angle), the one of largest roll reduction (None when there
    is none)."""
    within = [q for q in front if q[effort] <= point[effort]]
    return best_point(within)


def seeds_at_effort(
    front: Sequence[Mapping[str, Any]],
    rms_fin_deg: float,
    key: str = "roll_reduction_pct",
    effort: str = "rms_fin_deg",
) -> dict[str, float] | None:
    """Per seed, ``key`` at the RMS fin angle ``rms_fin_deg`` [deg], read off the front.

    The interpolation of :func:`at_effort` (its weights from the points' mean RMS fin
    angles) applied to each seed's values, so that its mean over seeds is
    :func:`at_effort`'s value; None outside the front's range or where the points do not
    carry ``per_seed`` values of the same seeds.
    """
    if not front or not all("per_seed" in p for p in front):
        return None
    fin = [p[effort] for p in front]
    if not fin[0] <= rms_fin_deg <= fin[-1]:
        return None
    i = max(0, min(int(np.searchsorted(fin, rms_fin_deg, side="right")) - 1, len(front) - 2))
    lo, hi = front[i], front[min(i + 1, len(front) - 1)]
    span = hi[effort] - lo[effort]
    w = 0.0 if span <= 0 else (rms_fin_deg - lo[effort]) / span
    seeds = lo["per_seed"].keys()
    if set(seeds) != set(hi["per_seed"]) or any(key not in lo["per_seed"][s] for s in seeds):
        return None
    return {s: (1.0 - w) * lo["per_seed"][s][key] + w * hi["per_seed"][s][key] for s in seeds}
