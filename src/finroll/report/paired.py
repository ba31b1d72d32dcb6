"""Seed noise in the reports: standard errors, paired differences, ties called ties.

Every roll reduction over seeds is a mean with its standard error (:mod:`finroll.statistics`).
Two formulations on the same held-out seeds are compared by their paired difference, a win
only beyond twice its standard error; otherwise the table says "tie". The same rule tells a
knob that overdrives (the Pareto filter dropped a point that is *worse*, beyond 2 SE, than a
front point at less fin) from a tie on a saturation plateau (no worse within the noise).
"""

from __future__ import annotations

from typing import Any

from finroll.statistics import WIN_SE, paired_difference
from finroll.studies.tuning.fronts import at_effort, seeds_at_effort

__all__ = [
    "SE_NOTE",
    "add_paired_section",
    "dropped_notes",
    "equal_effort_pairs",
    "pairs_matrix",
    "per_seed",
]

#: What a "± SE" and a paired difference mean, for every report that shows them.
SE_NOTE = (
    "± SE is the standard error of the mean over the seeds (sample standard deviation over "
    "sqrt(n)). Roll reduction is 100 (1 - std(phi) / std(phi_passive)) after the transient "
    "(the mean roll, a list, removed); the RMS-based one is 100 (1 - rms / rms_passive) (a "
    "list counts as roll). A difference between two formulations is paired over the seeds "
    f"(same waves) and called a win only when it exceeds {WIN_SE:g} times its standard "
    "error; otherwise it is a tie."
)


def per_seed(point: dict[str, Any] | None, key: str = "roll_reduction_pct") -> dict[str, float]:
    """Seed -> ``key`` of a front point's ``per_seed`` values (empty without them)."""
    if not point:
        return {}
    return {s: v[key] for s, v in point.get("per_seed", {}).items() if key in v}


def dropped_notes(result: Any) -> dict[str, str]:
    """Label -> what the Pareto filter dropped, each point called an overdrive or a tie.

    A dropped point is an overdrive when the front point that beats it (less or equal RMS
    fin angle) has a larger roll reduction by more than :data:`WIN_SE` standard errors,
    paired over the training seeds; else it ties with it (a saturation plateau).
    """
    out = {}
    entries = getattr(result, "data", {}).get("controllers", {})
    for name, items in getattr(result, "dominated", {}).items():
        rudder = entries.get(name, {}).get("effort") == "rms_rudder_ss_deg"
        less = "at less rudder" if rudder else "at less fin"
        parts = []
        for value, point, by in items:
            if by is None:
                parts.append(f"{value:g}")
                continue
            d = paired_difference(per_seed(by), per_seed(point))
            knob_value = by.get("value")
            shown = f"{knob_value:g}" if isinstance(knob_value, int | float) else "a front point"
            if d.verdict == "a":
                parts.append(
                    f"{value:g} (roll reduction {d.mean:.2f} ± {d.se:.2f} pct-pt below "
                    f"{shown} {less}: the knob overdrives)"
                )
            else:
                parts.append(
                    f"{value:g} (ties with {shown} within {WIN_SE:g} SE, "
                    f"{-d.mean:+.2f} pct-pt: a saturation plateau)"
                )
        if parts:
            out[name] = "; ".join(parts)
    return out


def equal_effort_pairs(
    data: dict[str, Any],
    effort_deg: float,
    reference: str | None = None,
    effort: str = "rms_fin_deg",
) -> list[list[Any]]:
    """Rows ``[label, rr at effort, its SE, rr - reference's, SE, verdict]`` of a tune JSON.

    Each front is read per seed at ``effort_deg`` (:func:`seeds_at_effort`); the difference
    to ``reference`` (default: the first entry) is paired over the seeds both have. None
    where a front does not reach that effort or carries no per-seed values. ``effort`` is
    the metric the fronts are read on (default the RMS fin angle).
    """
    from finroll.statistics import mean_se

    entries = data["controllers"]
    ref_name = reference if reference is not None else next(iter(entries), None)
    ref = (
        seeds_at_effort(entries[ref_name]["front"], effort_deg, effort=effort) if ref_name else None
    )
    rows = []
    for name, entry in entries.items():
        mine = seeds_at_effort(entry["front"], effort_deg, effort=effort)
        if mine is None:
            reached = at_effort(entry["front"], effort_deg, effort) is not None
            why = "no per-seed values in the file" if reached else "front does not reach it"
            rows.append([name, None, None, None, None, why])
            continue
        stats = mean_se(list(mine.values()))
        se = stats.se if stats.n > 1 else None
        if name == ref_name or ref is None:
            rows.append([name, stats.mean, se, None, None, "reference" if ref else ""])
            continue
        d = paired_difference(mine, ref)
        verdict = {"a": "better", "b": "worse"}.get(d.verdict, d.verdict)
        rows.append([name, stats.mean, se, d.mean, d.se if d.n > 1 else None, verdict])
    return rows


def pairs_matrix(
    data: dict[str, Any], effort_deg: float, effort: str = "rms_fin_deg"
) -> list[list[Any]]:
    """Rows ``[label, "d ± se[*]" per column label]``: every pair's paired difference at
    ``effort_deg`` of ``effort``; empty when fewer than two fronts reach it with per-seed
    values."""
    per = {
        n: seeds_at_effort(e["front"], effort_deg, effort=effort)
        for n, e in data["controllers"].items()
    }
    have = {n: v for n, v in per.items() if v}
    if len(have) < 2:
        return []
    rows = []
    for a in data["controllers"]:
        cells: list[Any] = [a]
        for b in data["controllers"]:
            if a == b or a not in have or b not in have:
                cells.append(None)
                continue
            d = paired_difference(have[a], have[b])
            mark = "*" if d.verdict in ("a", "b") else ""
            cells.append(f"{d.mean:+.2f} ± {d.se:.2f}{mark}" if d.n > 1 else f"{d.mean:+.2f}")
        rows.append(cells)
    return rows


def add_paired_section(
    doc: Any,
    data: dict[str, Any],
    efforts_deg: tuple[float, ...] = (5.0, 10.0),
    effort: str = "rms_fin_deg",
) -> None:
    """Per effort: each front's roll reduction ± SE and its paired difference to the first
    (``effort``: the metric the fronts are read on, default the RMS fin angle)."""
    entries = list(data["controllers"])
    fronts = [e["front"] for e in data["controllers"].values()]
    if len(entries) < 2 or not any(p.get("per_seed") for f in fronts for p in f):
        return
    word = "rudder" if effort == "rms_rudder_ss_deg" else "fin"
    doc.heading(f"Paired differences at equal {word} effort")
    doc.paragraph(
        f"Each front read per seed at the same RMS {word} angle (the interpolation of the "
        f"equal-effort table applied seed by seed), against {entries[0]!r} and against the "
        f"best at that effort, paired over the seeds: 'better' or 'worse' only beyond "
        f"{WIN_SE:g} SE, else 'tie'."
    )
    for level in efforts_deg:
        rows = equal_effort_pairs(data, level, effort=effort)
        reached = [r for r in rows if r[1] is not None]
        best = max(reached, key=lambda r: r[1])[0] if reached else None
        to_best = {r[0]: r for r in equal_effort_pairs(data, level, best, effort)} if best else {}
        doc.table(
            [
                "controller",
                f"roll reduction at {level:g} deg RMS {word} [%]",
                "± SE",
                f"minus {entries[0]} [pct-pt]",
                "± SE",
                "verdict",
                f"minus the best ({best}) [pct-pt]",
                "± SE",
                "verdict",
            ],
            [[*r, *to_best.get(r[0], [None] * 6)[3:]] for r in rows],
            formats=[None, ".2f", ".2f", "+.2f", ".2f", None, "+.2f", ".2f", None],
        )
        matrix = pairs_matrix(data, level, effort)
        if matrix:
            doc.paragraph(
                f"Every pair at {level:g} deg RMS {word}: the row's roll reduction minus the "
                "column's [pct-pt], ± its paired SE; '*' marks a win or loss beyond "
                f"{WIN_SE:g} SE, no mark a tie."
            )
            doc.table(["row minus column", *entries], matrix)
