"""The "Provenance" section of a report: version, command, seeds, each run's options."""

from __future__ import annotations

from typing import Any

from finroll.io import dumps_strict
from finroll.report.document import Document

__all__ = ["add_provenance_section"]


def add_provenance_section(doc: Document, record: dict[str, Any]) -> None:
    """Add the record of :func:`finroll.provenance.provenance` as a section: one paragraph
    (version, Python, command, seeds) and a table of each run's class, estimator and resolved
    options (JSON text, the same as ``results.json`` holds)."""
    doc.heading("Provenance")
    seeds = record.get("seeds") or {}
    seed_text = ", ".join(f"{k} {v}" for k, v in seeds.items() if v is not None) or "none"
    where = record.get("runs") or (
        "The resolved options of each controller (every default filled in, the weights as "
        "used, the gains it designed) are below and in results.json; metrics.csv has them "
        "per row (options_json)."
    )
    command = record.get("command") or "(run from Python, no command line)"
    doc.paragraph(
        f"finroll {record['finroll_version']} on Python {record['python']}. Command: "
        f"{command}. Seeds: {seed_text}. {where[0].upper()}{where[1:]}"
        + ("" if where.endswith(".") else ".")
    )
    controllers = record.get("controllers") or {}
    if controllers:
        rows = [
            [
                name,
                entry.get("class", ""),
                entry.get("estimator", ""),
                dumps_strict({k: v for k, v in entry.items() if k in ("options", "design")}),
            ]
            for name, entry in controllers.items()
        ]
        doc.table(["run", "class", "estimator", "resolved options"], rows)
