"""The report of ``finroll at-sea --plant son-nomoto``: the container ship's studies.

The tables of :func:`finroll.studies.at_sea.run_studies` with ``plant="ship4"``
(:mod:`finroll.studies.at_sea_ship`), on the layout of :mod:`finroll.report.at_sea`: the
at-sea table per sea state and heading with the ship's columns (RMS heading error, rudder
angle and rate, time at the rudder's limits, speed loss), one figure per heading, the paired
differences, robustness and fin sizing.
"""

from __future__ import annotations

import math
from typing import Any

from finroll.report.document import Document
from finroll.report.study_cells import (
    _LIMIT,
    _basis,
    _errorbar_plot,
    _pm,
    _record_note,
    _se,
)
from finroll.studies.at_sea import BOUNDED_ROLL_DEG, needed_scale

__all__ = ["heading_name", "ship_studies_document"]

_NAMES = {90.0: "beam", 45.0: "quartering", 0.0: "following", 180.0: "head"}


def heading_name(heading_deg: float) -> str:
    """``beam`` (90 deg), ``quartering`` (45), ``following`` (0), ``head`` (180), else the
    angle."""
    return _NAMES.get(float(heading_deg), f"{heading_deg:g} deg")


def _reference(settings: dict[str, Any]) -> str:
    return str(settings.get("reference", "heading-pid"))


def _at_sea(doc: Document, entries: list[dict[str, Any]], settings: dict[str, Any]) -> None:
    from finroll.plant.son_nomoto.data import SON_NOMOTO

    ref = _reference(settings)
    doc.heading("At sea: the container ship in irregular seas")
    doc.paragraph(
        "The Son & Nomoto container ship (RRD rudder 20 deg, 20 deg/s, and fins; 70 rpm) in "
        "JONSWAP seas of WMO codes 5-7 (Bales 1983 mean Hs, most probable Tp), beam (90 deg) "
        f"and quartering (45 deg); mean ± standard error over the wave seeds after the "
        f"transient. Roll reduction is against {ref} (heading keeping alone) on the same "
        "waves. MSI: roll-induced motion sickness incidence at the deck edge, half the breadth "
        f"({SON_NOMOTO.B / 2:.1f} m) off the centreline, 2 h exposure (O'Hanlon and McCauley "
        f"1974). NORDFORSK (1987) merchant ships: RMS roll <= {_LIMIT:g} deg, judged on the mean."
    )
    _record_note(doc, settings, settings["seeds"], "wave seeds")
    cols = (
        "rms_roll_ss_deg",
        "roll_reduction_pct",
        "rms_heading_error_ss_deg",
        "rms_rudder_ss_deg",
        "rms_rudder_rate_ss_deg_s",
        "rudder_time_at_angle_limit_pct",
        "rudder_time_at_rate_limit_pct",
        "rms_fin_deg",
        "speed_loss_pct",
        "msi_pct",
    )
    rows = [
        [
            e["sea_state"],
            heading_name(e["heading_deg"]),
            e["Hs_m"],
            e["controller"],
            _basis(e, settings["record_s"]),
            *(_se(e, c) for c in cols),
            "pass" if e["nordforsk_pass"] else "fail",
            e["failed"],
        ]
        for e in entries
    ]
    doc.table(
        [
            "sea state",
            "heading",
            "Hs [m]",
            "controller",
            "statistics over",
            "RMS roll [deg]",
            f"roll reduction vs {ref} [%]",
            "RMS heading error [deg]",
            "RMS rudder [deg]",
            "RMS rudder rate [deg/s]",
            "rudder at angle limit [%]",
            "rudder at rate limit [%]",
            "RMS fin [deg]",
            "speed loss [%]",
            "MSI [%]",
            "NORDFORSK",
            "failed runs",
        ],
        rows,
    )
    for heading in dict.fromkeys(e["heading_deg"] for e in entries):
        name = heading_name(heading)
        these = [e for e in entries if e["heading_deg"] == heading]
        doc.figure(
            f"at_sea_rms_{name.replace(' ', '_')}.png",
            _errorbar_plot(
                these,
                "Hs_m",
                "rms_roll_ss_deg",
                "significant wave height Hs [m]",
                "RMS roll after transient [deg]",
                f"RMS roll against Hs, {name} sea",
                criterion=True,
            ),
            f"RMS roll against Hs per controller, {name} sea (bars: spread over seeds).",
        )


def _paired(doc: Document, paired: list[dict[str, Any]]) -> None:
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
        ["sea state", "heading", "controller", f"minus {ref} [pct-pt]", "± SE", "seeds", "verdict"],
        [
            [
                p["sea_state"],
                heading_name(p["heading_deg"]),
                p["controller"],
                p["mean"],
                p["se"],
                p["n"],
                word.get(p["verdict"], p["verdict"]),
            ]
            for p in paired
        ],
        formats=[None, None, None, "+.2f", ".2f", "d", None],
    )


def _robustness(
    doc: Document, entries: list[dict[str, Any]], samples: list[dict], settings: dict[str, Any]
) -> None:
    doc.heading("Robustness: the truth ship off the nominal model")
    n = max(int(r["uncertainty"]) for r in samples) + 1 if samples else 0
    doc.paragraph(
        f"sn-ss6-beam; {n} truth ships (the first nominal, the others with roll inertia, roll "
        "damping, GM and fin lift each changed by a seeded uniform draw within ±20 %), "
        "controllers on the nominal model. Bounded: every run finished and stayed below "
        f"{BOUNDED_ROLL_DEG:g} deg."
    )
    _record_note(doc, settings, n, "truth ships (one wave seed)")
    doc.table(
        [
            "controller",
            "statistics over",
            "RMS roll [deg] (mean ± std over ships)",
            "worst RMS roll [deg]",
            f"roll reduction vs {_reference(settings)} [%]",
            "RMS heading error [deg]",
            "RMS rudder [deg]",
            "bounded",
            "failed runs",
        ],
        [
            [
                e["controller"],
                _basis(e, settings["record_s"], "ship"),
                _pm(e, "rms_roll_ss_deg"),
                e["rms_roll_ss_deg_max"],
                _pm(e, "roll_reduction_pct"),
                _pm(e, "rms_heading_error_ss_deg"),
                _pm(e, "rms_rudder_ss_deg"),
                "yes" if e["bounded"] else "NO",
                e["failed"],
            ]
            for e in entries
        ],
    )


def _sizing(doc: Document, entries: list[dict[str, Any]], settings: dict[str, Any]) -> None:
    from finroll.plant.son_nomoto.params import ship_preset

    area = ship_preset("son-nomoto-fins").fin_area
    doc.heading("Fin sizing")
    top = max(e["fin_scale"] for e in entries)
    need = [
        f"{name}: {'not reached up to ' + f'{top:g}' if math.isinf(k) else f'{k:g}'}x"
        for name, k in needed_scale(entries).items()
    ]
    doc.paragraph(
        f"sn-ss6-beam, fin area scaled from the sized {area:.2f} m^2 (son-nomoto-fins) for "
        "model and truth alike. The fin area each formulation needs for a mean RMS roll "
        f"<= {_LIMIT:g} deg: {'; '.join(need)}."
    )
    _record_note(doc, settings, settings["sizing_seeds"], "wave seeds")
    doc.table(
        [
            "fin scale",
            "controller",
            "statistics over",
            "RMS roll [deg]",
            "roll reduction [%]",
            "RMS fin [deg]",
            "RMS rudder [deg]",
            "NORDFORSK",
        ],
        [
            [
                e["fin_scale"],
                e["controller"],
                _basis(e, settings["record_s"]),
                _se(e, "rms_roll_ss_deg"),
                _se(e, "roll_reduction_pct"),
                _se(e, "rms_fin_deg"),
                _se(e, "rms_rudder_ss_deg"),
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
            f"fin area scale [-] (1 = {area:.2f} m^2)",
            "RMS roll after transient [deg]",
            "RMS roll in sn-ss6-beam against fin size",
            criterion=True,
        ),
        "RMS roll in sn-ss6-beam against fin area, per controller.",
    )


def ship_studies_document(tables: dict[str, Any]) -> Document:
    """The container ship's studies as a :class:`Document`."""
    doc = Document("finroll at sea: the container ship in irregular seas, robustness, fin sizing")
    settings = tables["settings"]
    if "at-sea" in tables:
        _at_sea(doc, tables["at-sea"], settings)
        _paired(doc, tables.get("at-sea-paired", []))
    if "robustness" in tables:
        _robustness(doc, tables["robustness"], tables.get("robustness-samples", []), settings)
    if "sizing" in tables:
        _sizing(doc, tables["sizing"], settings)
    return doc
