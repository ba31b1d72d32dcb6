"""The comparison over wave seeds: each figure's mean and standard error, paired differences.

``finroll compare --seeds 11-13`` runs the same comparison on each wave seed of an irregular
sea. The report's time series are those of the first seed; this section gives, per
controller, the mean and standard error over the seeds of the roll reductions (std- and
RMS-based), the RMS fin angle and the RMS roll, and each controller's roll reduction minus
the first controller's, paired over the seeds (:mod:`finroll.statistics`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from finroll.simulation.comparison import Comparison
from finroll.simulation.outcome import OK
from finroll.statistics import mean_se, paired_difference

__all__ = ["SEED_COLUMNS", "add_seeds_section", "paired_seed_rows", "seed_rows"]

#: (metric, column title) of the over-seeds table.
SEED_COLUMNS = (
    ("roll_reduction_pct", "roll reduction [%]"),
    ("rms_roll_reduction_pct", "RMS-based roll reduction [%]"),
    ("rms_fin_deg", "RMS fin [deg]"),
    ("rms_roll_ss_deg", "RMS roll after transient [deg]"),
)


def _per_seed(comparisons: Sequence[Comparison], label: str, key: str) -> dict[int, float]:
    out = {}
    for c in comparisons:
        run = c.runs[label]
        value = run.metrics.get(key, math.nan)
        if run.outcome == OK and math.isfinite(value):
            out[int(c.scenario.sea.seed)] = float(value)
    return out


def seed_rows(comparisons: Sequence[Comparison]) -> list[list[Any]]:
    """Per controller: label, seeds ok, then ``mean ± SE`` text of each :data:`SEED_COLUMNS`."""
    rows = []
    for label in comparisons[0].runs:
        cells: list[Any] = [label]
        counts = []
        for key, _ in SEED_COLUMNS:
            values = _per_seed(comparisons, label, key)
            counts.append(len(values))
            cells.append(mean_se(list(values.values())).text())
        rows.append([cells[0], f"{min(counts)} of {len(comparisons)}", *cells[1:]])
    return rows


def paired_seed_rows(comparisons: Sequence[Comparison], key: str) -> list[list[Any]]:
    """Per controller but the first: ``key`` minus the first's, paired over the seeds."""
    labels = list(comparisons[0].runs)
    ref = _per_seed(comparisons, labels[0], key)
    word = {"a": "better", "b": "worse"}
    rows = []
    for label in labels[1:]:
        d = paired_difference(_per_seed(comparisons, label, key), ref)
        rows.append([label, d.mean, d.se, d.n, word.get(d.verdict, d.verdict)])
    return rows


def add_seeds_section(doc: Any, comparisons: Sequence[Comparison]) -> None:
    """The over-seeds table and the paired differences (or why there are none)."""
    from finroll.report.paired import SE_NOTE

    first = comparisons[0]
    sea = first.scenario.sea
    doc.heading("Over wave seeds")
    if sea.type != "spectrum":
        doc.paragraph(
            f"The sea is {sea.type!r}, not irregular: each controller's run is deterministic, "
            "so there are no wave seeds and no standard error; the figures above are exact "
            "for this scenario."
        )
        return
    seeds = [int(c.scenario.sea.seed) for c in comparisons]
    if len(comparisons) == 1:
        doc.paragraph(
            f"One wave seed ({seeds[0]}): the roll reductions above carry no standard error "
            "over seeds and no difference between controllers can be called a win. Run with "
            "--seeds 11-13 (or more) for the mean, its standard error and paired differences."
        )
        return
    doc.paragraph(
        f"The same comparison on wave seeds {seeds} (the sections above show seed "
        f"{seeds[0]}). Mean ± standard error over the seeds that ended ok. " + SE_NOTE
    )
    doc.table(["controller", "seeds ok", *(t for _, t in SEED_COLUMNS)], seed_rows(comparisons))
    labels = list(first.runs)
    if len(labels) > 1:
        for key, title in SEED_COLUMNS[:2]:
            doc.table(
                ["controller", f"{title} minus {labels[0]}'s", "± SE", "seeds", "verdict"],
                paired_seed_rows(comparisons, key),
                formats=[None, "+.2f", ".2f", "d", None],
            )
