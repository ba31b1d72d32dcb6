"""The report of the at-sea, robustness and sizing studies (:mod:`finroll.studies.at_sea`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

from finroll.csvtable import csv_text
from finroll.io import dumps_strict
from finroll.plant.params import PAPER
from finroll.report.document import Document
from finroll.report.study_cells import (
    _LIMIT,
    _basis,
    _errorbar_plot,
    _pm,
    _record_note,
    _se,
)
from finroll.studies.at_sea import BOUNDED_ROLL_DEG, campaign_folders, needed_scale

__all__ = ["studies_document", "write_studies_report"]


def _paired_table(doc: Document, paired: list[dict[str, Any]]) -> None:
    """Each controller's roll reduction minus the first one's, paired over the seeds."""
    if not paired:
        return
    from finroll.report.paired import SE_NOTE

    ref = paired[0]["reference"]
    doc.paragraph(
        f"Paired over the wave seeds: each controller's roll reduction minus {ref}'s on the "
        "same waves. " + SE_NOTE
    )
    word = {"a": "better", "b": "worse"}
    doc.table(
        ["sea state", "controller", f"minus {ref} [pct-pt]", "± SE", "seeds", "verdict"],
        [
            [
                p["sea_state"],
                p["controller"],
                p["mean"],
                p["se"],
                p["n"],
                word.get(p["verdict"], p["verdict"]),
            ]
            for p in paired
        ],
        formats=[None, None, "+.2f", ".2f", "d", None],
    )


def _at_sea(doc: Document, entries: list[dict[str, Any]], settings: dict[str, Any]) -> None:
    doc.heading("At sea: irregular beam seas")
    doc.paragraph(
        "JONSWAP beam seas of WMO codes 4-7 (Bales 1983 mean Hs, most probable Tp), "
        f"paper-consistent plant, 18 kn; mean ± standard error over {entries[0]['runs']} "
        f"wave seed{'s' if entries[0]['runs'] != 1 else ''} after the transient (std-based "
        "roll reduction, RMS-based beside it). Roll reduction is against passive fins on the "
        "same waves. MSI: roll-induced motion sickness incidence at the deck edge, half the beam "
        f"({PAPER.beam / 2:.1f} m) off the centreline, 2 h exposure (O'Hanlon and McCauley "
        f"1974). NORDFORSK (1987) merchant ships: RMS roll <= {_LIMIT:g} deg, judged on the mean."
    )
    _record_note(doc, settings, settings["seeds"], "wave seeds")
    rows = [
        [
            e["sea_state"],
            e["Hs_m"],
            e["controller"],
            _basis(e, settings["record_s"]),
            _se(e, "rms_roll_ss_deg"),
            _se(e, "roll_reduction_pct"),
            _se(e, "rms_roll_reduction_pct"),
            _se(e, "rms_fin_deg"),
            _se(e, "rms_fin_rate_deg_s"),
            _se(e, "time_at_angle_limit_pct"),
            _se(e, "time_at_rate_limit_pct"),
            _se(e, "stall_fraction"),
            _se(e, "msi_pct"),
            "pass" if e["nordforsk_pass"] else "fail",
            e["failed"],
        ]
        for e in entries
    ]
    doc.table(
        [
            "sea state",
            "Hs [m]",
            "controller",
            "statistics over",
            "RMS roll [deg]",
            "roll reduction [%]",
            "RMS-based roll reduction [%]",
            "RMS fin [deg]",
            "RMS fin rate [deg/s]",
            "at fin limit [%]",
            "at rate limit [%]",
            "stall share",
            "MSI [%]",
            "NORDFORSK",
            "failed runs",
        ],
        rows,
    )
    doc.figure(
        "at_sea_rms.png",
        _errorbar_plot(
            entries,
            "Hs_m",
            "rms_roll_ss_deg",
            "significant wave height Hs [m]",
            "RMS roll after transient [deg]",
            "RMS roll against Hs",
            criterion=True,
        ),
        "RMS roll against Hs per controller (bars: spread over seeds).",
    )
    doc.figure(
        "at_sea_reduction.png",
        _errorbar_plot(
            entries,
            "Hs_m",
            "roll_reduction_pct",
            "significant wave height Hs [m]",
            "roll reduction [%]",
            "Roll reduction against Hs",
        ),
        "Roll reduction against passive fins on the same waves.",
    )


def _robustness(
    doc: Document, entries: list[dict[str, Any]], samples: list[dict], settings: dict[str, Any]
) -> None:
    doc.heading("Robustness: the truth plant off the nominal model")
    n = max(int(r["uncertainty"]) for r in samples) + 1 if samples else 0
    doc.paragraph(
        f"ss6; {n} truth plants (the first nominal, the others with inertia, damping, GM and "
        "fin lift each changed by a seeded uniform draw within ±20 %), controllers on the "
        f"nominal model. Bounded: every run finished and stayed below {BOUNDED_ROLL_DEG:g} deg."
    )
    _record_note(doc, settings, n, "truth plants (one wave seed)")
    doc.table(
        [
            "controller",
            "statistics over",
            "RMS roll [deg] (mean ± std over plants)",
            "worst RMS roll [deg]",
            "roll reduction [%]",
            "bounded",
            "failed runs",
        ],
        [
            [
                e["controller"],
                _basis(e, settings["record_s"], "plant"),
                _pm(e, "rms_roll_ss_deg"),
                e["rms_roll_ss_deg_max"],
                _pm(e, "roll_reduction_pct"),
                "yes" if e["bounded"] else "NO",
                e["failed"],
            ]
            for e in entries
        ],
    )


def _sizing(doc: Document, entries: list[dict[str, Any]], settings: dict[str, Any]) -> None:
    doc.heading("Fin sizing")
    top = max(e["fin_scale"] for e in entries)
    need = [
        f"{name}: {'not reached up to ' + f'{top:g}' if math.isinf(k) else f'{k:g}'}x"
        for name, k in needed_scale(entries).items()
    ]
    passive = [e for e in entries if e["controller"] == "passive"]
    note = ""
    if passive and passive[0]["nordforsk_pass"]:
        note = (
            " The passive ship already meets it (mean RMS roll "
            f"{passive[0]['rms_roll_ss_deg_mean']:.2f} deg), so what the fin area buys is the "
            "roll reduction in the table."
        )
    doc.paragraph(
        "ss6, fin area scaled for model and truth alike. The fin area each formulation needs "
        f"for a mean RMS roll <= {_LIMIT:g} deg: {'; '.join(need)}.{note}"
    )
    _record_note(doc, settings, settings["sizing_seeds"], "wave seeds")
    doc.table(
        [
            "fin scale",
            "controller",
            "statistics over",
            "RMS roll [deg]",
            "roll reduction [%]",
            "at fin limit [%]",
            "NORDFORSK",
        ],
        [
            [
                e["fin_scale"],
                e["controller"],
                _basis(e, settings["record_s"]),
                _se(e, "rms_roll_ss_deg"),
                _se(e, "roll_reduction_pct"),
                _se(e, "time_at_angle_limit_pct"),
                "pass" if e["nordforsk_pass"] else "fail",
            ]
            for e in entries
        ],
    )
    doc.figure(
        "sizing.png",
        _errorbar_plot(
            entries,
            "fin_scale",
            "rms_roll_ss_deg",
            "fin area scale [-] (1 = 4.18 m^2)",
            "RMS roll after transient [deg]",
            "RMS roll in ss6 against fin size",
            criterion=True,
        ),
        "RMS roll in ss6 against fin area, per controller.",
    )


def studies_document(tables: dict[str, Any]) -> Document:
    """The studies' tables and figures as a :class:`Document` (the container ship's:
    :func:`finroll.report.ship_at_sea.ship_studies_document`)."""
    settings = tables["settings"]
    if settings.get("plant") == "ship4":
        from finroll.report.ship_at_sea import ship_studies_document

        return ship_studies_document(tables)
    doc = Document("finroll at sea: irregular seas, robustness and fin sizing")
    if "at-sea" in tables:
        _at_sea(doc, tables["at-sea"], settings)
        _paired_table(doc, tables.get("at-sea-paired", []))
    if "robustness" in tables:
        _robustness(doc, tables["robustness"], tables.get("robustness-samples", []), settings)
    if "sizing" in tables:
        _sizing(doc, tables["sizing"], settings)
    return doc


def write_studies_report(
    tables: dict[str, Any], out_dir: str | Path, fronts: Sequence[tuple[str, dict]] = ()
) -> list[Path]:
    """Write ``report.md``, ``report.html``, one CSV per study and ``studies.json``.

    The report replaces the previous one as a whole (:meth:`Document.write`); the campaign
    folders of the studies in ``out_dir`` stay. ``fronts``: ``(source, tune JSON)`` pairs
    (:func:`finroll.report.equal_effort.load_fronts`), each adding an equal-effort table.
    ``studies.json`` is standard JSON: a number that is NaN or infinite (no value) is ``null``.
    """
    from finroll.provenance import provenance
    from finroll.report.equal_effort import add_equal_effort_section
    from finroll.report.provenance import add_provenance_section

    doc = studies_document(tables)
    ran = {e["controller"] for e in tables.get("at-sea", [])}
    for source, data in fronts:
        add_equal_effort_section(doc, data, source, ran)
    settings = tables.get("settings", {})
    record = provenance(
        seeds={"per_sea_state": settings.get("seeds"), "sizing": settings.get("sizing_seeds")},
        runs="the resolved options of every run are in its row (options_json) of the "
        "studies' run stores",
    )
    tables = {"provenance": record, **tables}
    add_provenance_section(doc, record)
    for name, entries in tables.items():
        if entries and isinstance(entries, list) and name != "provenance":
            doc.attach(f"{name}.csv", csv_text(entries))
    doc.attach("studies.json", dumps_strict(tables, indent=2) + "\n")
    return doc.write(out_dir, keep=campaign_folders(Path(out_dir)))
