"""The tables of ``finroll at-sea``: statistics over seeds and plants, paired differences.

:func:`aggregate` (mean, spread, standard error of :data:`COLUMNS` per group, bounded runs,
the NORDFORSK criterion), :func:`paired_rows` (each controller minus a reference on the same
waves) and :func:`needed_scale` (the smallest fin scale meeting the criterion).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from finroll.simulation.metrics import NORDFORSK
from finroll.sweep.tables import as_float

__all__ = [
    "BOUNDED_ROLL_DEG",
    "COLUMNS",
    "SHIP_COLUMNS",
    "aggregate",
    "needed_scale",
    "paired_rows",
]

#: A run whose roll stays below this [deg] without failing counts as bounded (stable).
BOUNDED_ROLL_DEG = 45.0
#: Columns averaged over seeds (or uncertainty samples) in the study tables.
COLUMNS = (
    "rms_roll_ss_deg",
    "roll_reduction_pct",
    "rms_roll_reduction_pct",
    "rms_fin_deg",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "time_at_rate_limit_pct",
    "stall_fraction",
    "msi_pct",
    "max_roll_deg",
)
#: The container ship's columns besides :data:`COLUMNS` (:mod:`finroll.simulation.ship_metrics`).
SHIP_COLUMNS = (
    *COLUMNS,
    "rms_heading_error_ss_deg",
    "max_heading_error_deg",
    "rms_rudder_ss_deg",
    "rms_rudder_rate_ss_deg_s",
    "rudder_time_at_angle_limit_pct",
    "rudder_time_at_rate_limit_pct",
    "speed_loss_pct",
)


def aggregate(
    rows: Iterable[dict[str, Any]], by: Sequence[str], columns: Sequence[str] = COLUMNS
) -> list[dict[str, Any]]:
    """Mean, sample standard deviation and standard error of ``columns`` (:data:`COLUMNS`;
    :data:`SHIP_COLUMNS` on the container ship) over rows sharing ``by`` (``COL_mean``,
    ``COL_std``, ``COL_se`` = std / sqrt(n), ``COL_max``).

    Failed rows are counted (``failed``) and left out of the statistics.
    """
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in by)].append(row)
    out = []
    for key, members in groups.items():
        ok = [r for r in members if r.get("status") == "ok"]
        entry: dict[str, Any] = dict(zip(by, key, strict=True))
        entry["runs"], entry["failed"] = len(members), len(members) - len(ok)
        for col in columns:
            vals = np.array([as_float(r.get(col)) for r in ok], dtype=float)
            vals = vals[np.isfinite(vals)]
            entry[f"{col}_mean"] = float(vals.mean()) if vals.size else math.nan
            entry[f"{col}_std"] = float(vals.std(ddof=1)) if vals.size > 1 else math.nan
            entry[f"{col}_se"] = (
                entry[f"{col}_std"] / math.sqrt(vals.size) if vals.size else math.nan
            )
            entry[f"{col}_max"] = float(vals.max()) if vals.size else math.nan
        entry["bounded"] = (
            bool(ok)
            and len(ok) == len(members)
            and all(as_float(r.get("max_roll_deg")) < BOUNDED_ROLL_DEG for r in ok)
        )
        limit = NORDFORSK["merchant"].rms_roll_deg
        entry["nordforsk_pass"] = bool(entry["rms_roll_ss_deg_mean"] <= limit)
        out.append(entry)
    return out


def needed_scale(sizing: list[dict[str, Any]]) -> dict[str, float]:
    """Smallest fin scale at which each controller's mean RMS roll meets NORDFORSK (inf: none)."""
    best: dict[str, float] = {}
    for entry in sorted(sizing, key=lambda e: e["fin_scale"]):
        name = entry["controller"]
        best.setdefault(name, math.inf)
        if entry["nordforsk_pass"] and math.isinf(best[name]):
            best[name] = entry["fin_scale"]
    return best


def paired_rows(
    rows: Iterable[dict[str, Any]],
    by: Sequence[str],
    reference: str | None = None,
    key: str = "roll_reduction_pct",
) -> list[dict[str, Any]]:
    """Per group of ``by`` (e.g. the sea state) and controller: ``key`` minus the
    ``reference`` controller's (default: the first seen), paired over the seeds both ran ok
    (:func:`finroll.statistics.paired_difference`).

    Returns entries ``{**by, "controller", "reference", "mean", "se", "n", "verdict"}``.
    """
    from finroll.statistics import paired_difference

    groups: dict[tuple, dict[str, dict[int, float]]] = defaultdict(dict)
    for row in rows:
        value = as_float(row.get(key))
        if row.get("status") != "ok" or not math.isfinite(value):
            continue
        group = groups[tuple(row[k] for k in by)]
        group.setdefault(row["controller"], {})[int(row["seed"])] = value
    out = []
    for group_key, per in groups.items():
        ref = reference if reference in per else next(iter(per))
        for name in (n for n in per if n != ref):
            d = paired_difference(per[name], per[ref])
            out.append(
                {
                    **dict(zip(by, group_key, strict=True)),
                    "controller": name,
                    "reference": ref,
                    "mean": d.mean,
                    "se": d.se,
                    "n": d.n,
                    "verdict": d.verdict,
                }
            )
    return out
