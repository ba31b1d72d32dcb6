"""Equal-effort comparisons of the rudder-roll study: points, fronts, reading one off another.

A *point* is one controller at one setting of its knobs, its metrics averaged over seeds
(:func:`summarize`). The comparisons of :mod:`finroll.studies.rrd` read one controller's roll
reduction at another's effort:

- :func:`pareto` keeps the points that no other point of the same controller beats on every
  objective (more roll reduction, no more of each effort);
- :func:`equal_rudder_and_heading`: ``rrd-mpc`` against ``rrd-lq`` at **equal RMS rudder
  angle and equal RMS heading error**: the other controller's roll reduction interpolated
  linearly over its points in the plane ``(log RMS rudder, log RMS heading error)``
  (a Delaunay triangulation, ``scipy.interpolate.LinearNDInterpolator``) at each point
  of the first that lies inside the other's hull; the difference at each, and their summary;
- :func:`front_value`: the upper envelope of roll reduction against one effort (the best a
  controller reaches with at most that effort), interpolated linearly between its front
  points and undefined outside them;
- :func:`combined_against_alone`: fins + rudder at ``(RMS rudder R, RMS fin F)`` against the
  rudder alone at ``R`` and the fins alone at ``F`` (each actuator's budget the same).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "STUDY_METRICS",
    "combined_against_alone",
    "equal_rudder_and_heading",
    "front_value",
    "paired_by_seed",
    "pareto",
    "summarize",
]

#: The metrics a point keeps (means over its seeds).
STUDY_METRICS = (
    "roll_reduction_pct",
    "rms_roll_ss_deg",
    "rms_rudder_ss_deg",
    "rms_heading_error_ss_deg",
    "rms_fin_deg",
    "rms_rudder_rate_ss_deg_s",
    "rudder_time_at_angle_limit_pct",
    "rudder_time_at_rate_limit_pct",
    "time_at_angle_limit_pct",
    "speed_loss_pct",
    "octave_roll_reduction_pct",
    "octave_sensitivity_peak",
)


def summarize(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Means of :data:`STUDY_METRICS` over the rows of one point, the roll reduction's sample
    standard deviation (``roll_reduction_std_pct``, ddof 1) and the number of ``seeds``.

    A metric a run leaves null (the octave's sensitivity peak when the reference has no roll
    outside the octave to amplify, a narrow swell) is the mean of the seeds that have it, NaN
    when none has."""
    out: dict[str, Any] = {k: _mean([r.get(k) for r in rows]) for k in STUDY_METRICS}
    rr = [float(r["roll_reduction_pct"]) for r in rows]
    out["roll_reduction_std_pct"] = float(np.std(rr, ddof=1)) if len(rr) > 1 else 0.0
    out["seeds"] = len(rows)
    if all("seed" in r for r in rows):  # for the paired reading (equal_rudder_and_heading)
        out["roll_reduction_by_seed_pct"] = {
            str(r["seed"]): float(r["roll_reduction_pct"]) for r in rows
        }
    return out


def _mean(values: Sequence[Any]) -> float:
    finite = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return float(np.mean(finite)) if finite else math.nan


def pareto(points: Sequence[Mapping[str, Any]], efforts: Sequence[str]) -> list[dict[str, Any]]:
    """The points not dominated on ``roll_reduction_pct`` (more) and each of ``efforts``
    (less); a point with a NaN in any of them is dropped."""
    keys = ("roll_reduction_pct", *efforts)
    good = [dict(p) for p in points if all(math.isfinite(float(p[k])) for k in keys)]

    def beats(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
        no_worse = a["roll_reduction_pct"] >= b["roll_reduction_pct"] and all(
            a[e] <= b[e] for e in efforts
        )
        better = a["roll_reduction_pct"] > b["roll_reduction_pct"] or any(
            a[e] < b[e] for e in efforts
        )
        return no_worse and better

    return [p for p in good if not any(beats(q, p) for q in good if q is not p)]


def _plane(points: Sequence[Mapping[str, Any]]) -> np.ndarray:
    return np.log(
        np.array([[p["rms_rudder_ss_deg"], p["rms_heading_error_ss_deg"]] for p in points])
    )


def equal_rudder_and_heading(
    first: Sequence[Mapping[str, Any]], other: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """``first``'s roll reduction minus ``other``'s at equal RMS rudder and heading error.

    Returns
    -------
    dict
        ``matches``: per point of ``first`` inside ``other``'s hull, its rudder, heading
        error, roll reduction, ``other``'s interpolated one and the difference [pp];
        ``n``, ``mean_pp``, ``min_pp``, ``max_pp`` and ``wins`` (matches with a positive
        difference); NaN summaries without a match (fewer than 3 points of ``other``).
    """
    from scipy.interpolate import LinearNDInterpolator

    out: dict[str, Any] = {"matches": [], "n": 0, "wins": 0}
    nan = dict.fromkeys(("mean_pp", "min_pp", "max_pp"), math.nan)
    if len(other) < 3 or not first:
        return {**out, **nan}
    try:
        f = LinearNDInterpolator(_plane(other), [p["roll_reduction_pct"] for p in other])
    except Exception:  # collinear points: no triangulation
        return {**out, **nan}
    values = f(_plane(first))
    for p, v in zip(first, values, strict=True):
        if math.isfinite(float(v)):
            d = float(p["roll_reduction_pct"]) - float(v)
            out["matches"].append(
                {
                    "params": p.get("params", {}),
                    "rms_rudder_ss_deg": p["rms_rudder_ss_deg"],
                    "rms_heading_error_ss_deg": p["rms_heading_error_ss_deg"],
                    "roll_reduction_pct": p["roll_reduction_pct"],
                    "other_roll_reduction_pct": float(v),
                    "difference_pp": d,
                }
            )
    diffs = [m["difference_pp"] for m in out["matches"]]
    if not diffs:
        return {**out, **nan}
    return {
        **out,
        "n": len(diffs),
        "wins": sum(d > 0 for d in diffs),
        "mean_pp": float(np.mean(diffs)),
        "min_pp": float(np.min(diffs)),
        "max_pp": float(np.max(diffs)),
        **paired_by_seed(first, other, values),
    }


def paired_by_seed(
    first: Sequence[Mapping[str, Any]], other: Sequence[Mapping[str, Any]], values: np.ndarray
) -> dict[str, Any]:
    """The reading of :func:`equal_rudder_and_heading` seed by seed: its standard error.

    Every point of both fronts ran on the same held-out seeds (the same waves). For each seed
    ``s`` the other front's roll reductions on ``s`` are interpolated at the same places (the
    points' mean efforts), and ``d_s`` is the mean over the matches of the first's roll
    reduction on ``s`` minus that. The mean of ``d_s`` is ``mean_pp`` (the interpolation is
    linear in the values); their spread over the seeds is the paired one, free of the
    sea-to-sea variation both fronts share.

    Returns
    -------
    dict
        ``paired_se_pp`` (sample standard deviation of ``d_s`` over the root of the number of
        seeds; NaN with fewer than 2 seeds) and ``by_seed_pp`` (``d_s`` per seed); empty when
        a point lacks ``roll_reduction_by_seed_pct`` or the two fronts ran on other seeds.
    """
    from scipy.interpolate import LinearNDInterpolator

    per_point = [p.get("roll_reduction_by_seed_pct") for p in (*first, *other)]
    seeds = sorted(per_point[0] or {}, key=int) if per_point else []
    if not seeds or any(s is None or set(s) != set(seeds) for s in per_point):
        return {}
    inside = np.isfinite(np.asarray(values, dtype=float))
    by_seed: dict[str, float] = {}
    for seed in seeds:
        f = LinearNDInterpolator(
            _plane(other), [p["roll_reduction_by_seed_pct"][seed] for p in other]
        )
        on_seed = np.asarray(f(_plane(first)), dtype=float)[inside]
        mine = np.array([p["roll_reduction_by_seed_pct"][seed] for p in first])[inside]
        by_seed[seed] = float(np.mean(mine - on_seed))
    d = np.array(list(by_seed.values()))
    se = float(np.std(d, ddof=1) / np.sqrt(d.size)) if d.size > 1 else math.nan
    return {"paired_se_pp": se, "by_seed_pp": by_seed}


def front_value(points: Sequence[Mapping[str, Any]], effort: str, at: float) -> float:
    """The best roll reduction with at most ``at`` of ``effort`` along the points' upper
    envelope, linear between its points; NaN below its first point or past its last."""
    front = sorted(pareto(points, [effort]), key=lambda p: p[effort])
    if not front or not front[0][effort] <= at <= front[-1][effort]:
        return math.nan
    xs = [p[effort] for p in front]
    ys = [p["roll_reduction_pct"] for p in front]
    return float(np.interp(at, xs, ys))


def combined_against_alone(
    combined: Sequence[Mapping[str, Any]],
    rudder: Sequence[Mapping[str, Any]],
    fins: Sequence[Mapping[str, Any]],
) -> dict[str, Any]:
    """Fins + rudder at each of its points against each actuator alone at the same budget.

    Returns
    -------
    dict
        ``matches``: per combined point its RMS rudder and fin, its roll reduction, the
        rudder alone's at that rudder (:func:`front_value` on ``rudder``), the fins alone's
        at that fin, and the differences against each and against the better [pp];
        ``n`` (points with both read off), ``beats_both`` and ``mean_pp_over_better``,
        ``min_pp_over_better``.
    """
    matches = []
    for p in combined:
        r = front_value(rudder, "rms_rudder_ss_deg", float(p["rms_rudder_ss_deg"]))
        f = front_value(fins, "rms_fin_deg", float(p["rms_fin_deg"]))
        rr = float(p["roll_reduction_pct"])
        if not (math.isfinite(r) and math.isfinite(f)):
            continue
        matches.append(
            {
                "params": p.get("params", {}),
                "rms_rudder_ss_deg": p["rms_rudder_ss_deg"],
                "rms_fin_deg": p["rms_fin_deg"],
                "roll_reduction_pct": rr,
                "rudder_alone_pct": r,
                "fins_alone_pct": f,
                "over_rudder_pp": rr - r,
                "over_fins_pp": rr - f,
                "over_better_pp": rr - max(r, f),
            }
        )
    over = [m["over_better_pp"] for m in matches]
    return {
        "matches": matches,
        "n": len(matches),
        "beats_both": sum(d > 0 for d in over),
        "mean_pp_over_better": float(np.mean(over)) if over else math.nan,
        "min_pp_over_better": float(np.min(over)) if over else math.nan,
    }
