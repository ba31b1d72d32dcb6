"""Cells, notes and figures shared by the studies' reports (:mod:`finroll.report.at_sea`,
:mod:`finroll.report.ship_at_sea`): ``mean ± spread`` text, what a statistic rests on, the
record-length note and the error-bar plot with the NORDFORSK line."""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from finroll.report.document import Document
from finroll.simulation.metrics import NORDFORSK
from finroll.studies.record import (
    RMS_TARGET_REL_SE,
    periods_needed,
    record_needed_s,
    rms_relative_se,
)

__all__ = ["_LIMIT", "_basis", "_errorbar_plot", "_pm", "_record_note", "_se"]

_LIMIT = NORDFORSK["merchant"].rms_roll_deg


def _pm(entry: dict[str, Any], col: str, digits: int = 3, spread: str = "std") -> str:
    """``mean ± spread`` (``spread``: ``"std"`` over plants, ``"se"``, the standard error of
    the mean, over seeds)."""
    mean, std = entry[f"{col}_mean"], entry.get(f"{col}_{spread}", math.nan)
    if not math.isfinite(mean):
        return "–"
    return f"{mean:.{digits}g} ± {std:.2g}" if math.isfinite(std) else f"{mean:.{digits}g}"


def _se(entry: dict[str, Any], col: str, digits: int = 3) -> str:
    return _pm(entry, col, digits, "se")


def _basis(entry: dict[str, Any], record_s: float, unit: str = "seed") -> str:
    """What a row's statistics rest on: ``5 seeds x 1680 s`` (the runs that ended ok)."""
    n = entry["runs"] - entry["failed"]
    return f"{n} {unit}{'s' if n != 1 else ''} × {record_s:g} s"


def _record_note(doc: Document, settings: dict[str, Any], records: int, what: str) -> None:
    """State the record behind every statistic, and warn when it is too short."""
    wn, zeta, record = settings["roll_wn_rad_s"], settings["roll_zeta"], settings["record_s"]
    se = rms_relative_se(record, wn, zeta, records)
    need = record_needed_s(wn, zeta)
    if records == 1 and what.endswith("s"):
        what = what[:-1]  # "1 wave seed", not "1 wave seeds"
    text = (
        f"Every statistic below rests on {records} {what} of {settings['duration_s']:g} s "
        f"each, of which the last {record:g} s (after a {settings['transient_s']:g} s "
        f"transient) enter the statistics. For the passive ship (roll period "
        f"{2 * math.pi / wn:.1f} s, damping ratio {zeta:.3f}) the RMS roll of a record of "
        "length T has a relative standard error of about 1/sqrt(4 zeta wn T) (a narrow-band "
        "Gaussian roll; derivation in finroll.studies.record): "
        f"{100 * se:.1f} % for the mean here. "
        f"A {100 * RMS_TARGET_REL_SE:g} % error needs {periods_needed(zeta):.0f} roll periods, "
        f"{need:.0f} s of record over all {what} together."
    )
    doc.paragraph(text)
    if se > RMS_TARGET_REL_SE:
        doc.paragraph(
            f"Warning: these records are too short for irregular-sea statistics: "
            f"{records} × {record:g} s = {records * record:g} s of {need:.0f} s. The RMS "
            f"values, the MSI and the NORDFORSK verdicts below are uncertain by about "
            f"{100 * se:.0f} %: run longer (--duration) or more seeds (--seeds)."
        )


def _errorbar_plot(
    entries: list[dict[str, Any]],
    x: str,
    col: str,
    xlabel: str,
    ylabel: str,
    title: str,
    criterion: bool = False,
) -> Any:
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    for name in dict.fromkeys(e["controller"] for e in entries):
        es = sorted((e for e in entries if e["controller"] == name), key=lambda e: e[x])
        ax.errorbar(
            [e[x] for e in es],
            [e[f"{col}_mean"] for e in es],
            yerr=[0 if math.isnan(e[f"{col}_std"]) else e[f"{col}_std"] for e in es],
            marker="o",
            capsize=3,
            label=name,
        )
    if criterion:
        ax.axhline(_LIMIT, color="k", ls="--", lw=0.8, label=f"NORDFORSK {_LIMIT:g} deg")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig
