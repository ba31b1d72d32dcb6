"""Stored rows: the journal line format and the schema every row read back must pass.

A journal line is ``CRC32 JSON`` (:func:`journal_line`). The CRC only tells that a line is
whole; it says nothing of what the line holds. So a row read back (from a journal line or a
part file) is trusted only when it has the shape of a row the sweep writes
(:func:`row_problem`): every key column of :data:`~finroll.sweep.plan.KEY_COLUMNS`, of its
type; a ``status`` among the run outcomes; an ``error_message`` text; for a run that ended
``ok``, the metrics every ok row carries, each a number or null; no value that is a list or
an object. A line with a valid CRC that holds only ``{"key": ...}`` is therefore bad, not a
row that supersedes the good one.
"""

from __future__ import annotations

import json
import math
import re
import zlib
from typing import Any

from finroll.io import dumps_strict, strict_json_value
from finroll.sweep.plan import KEY_COLUMNS

__all__ = ["OK_METRICS", "clean_row", "journal_line", "parse_journal", "row_problem"]

#: Outcomes a row's ``status`` may have (:mod:`finroll.simulation.outcome`).
STATUSES = ("ok", "failed", "capsized", "diverged")
#: Metrics that every row of a run that ended ok carries (number, or null where undefined,
#: e.g. a roll reduction against a calm passive run); the studies and tune read them.
OK_METRICS = (
    "rms_roll_ss_deg",
    "max_roll_deg",
    "roll_reduction_pct",
    "rms_fin_deg",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "stall_fraction",
    "msi_pct",
)
_TEXT = ("key", "point", "controller", "controller_name")
_INTEGER_OR_NULL = ("sea_state", "seed")
_NUMBER_OR_NULL = ("Hs_m", "Tp_s")


def clean_row(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` with plain values: numpy scalars as Python numbers, NaN and inf as None."""
    return strict_json_value(row)


def journal_line(row: dict[str, Any]) -> str:
    """The journal line of a (clean) row: CRC32 of the JSON text, a space, the JSON text."""
    text = dumps_strict(row)
    return f"{zlib.crc32(text.encode('utf-8')):08x} {text}\n"


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def row_problem(row: Any) -> str | None:
    """Why ``row`` is not a row the sweep writes, or None when it is one."""
    if not isinstance(row, dict):
        return "not an object"
    missing = [c for c in KEY_COLUMNS if c not in row]
    if missing:
        return f"no {', '.join(missing[:3])}{' ...' if len(missing) > 3 else ''}"
    for c in _TEXT:
        if not (isinstance(row[c], str) and row[c]):
            return f"{c} is not a name"
    for c in _INTEGER_OR_NULL:
        if row[c] is not None and not (_is_int(row[c]) and row[c] >= 0):
            return f"{c} is not an integer >= 0 or null"
    if not (_is_int(row["uncertainty"]) and row["uncertainty"] >= 0):
        return "uncertainty is not an integer >= 0"
    for c in KEY_COLUMNS[len(_TEXT) :]:
        if c in _INTEGER_OR_NULL or c == "uncertainty":
            continue
        if not (_is_number(row[c]) or (c in _NUMBER_OR_NULL and row[c] is None)):
            return f"{c} is not a number"
    if row.get("status") not in STATUSES:
        return f"status {row.get('status')!r:.30} is not one of {', '.join(STATUSES)}"
    if not isinstance(row.get("error_message", ""), str):
        return "error_message is not text"
    for name, value in row.items():
        if isinstance(value, list | dict):
            return f"{name} is a list or an object"
    if row["status"] == "ok":
        for m in OK_METRICS:
            if m not in row:
                return f"an ok row without {m}"
            if row[m] is not None and not _is_number(row[m]):
                return f"{m} is not a number"
    return None


def parse_journal(data: bytes) -> tuple[list[dict[str, Any]], int]:
    """Rows of a journal's bytes and the number of bad lines (a torn last line is not bad).

    A line is good when it is UTF-8, its CRC matches (lines without one, of older
    journals, start with ``{``) and it holds a row (:func:`row_problem`).
    """
    lines = data.split(b"\n")  # the last item: empty, or a line that a kill cut short
    rows, bad = [], 0
    for i, raw in enumerate(lines):
        row = _journal_row(raw)
        if row is not None:
            rows.append(row)
        elif i < len(lines) - 1 and raw.strip():
            bad += 1
    return rows, bad


def _journal_row(raw: bytes) -> dict[str, Any] | None:
    try:
        line = raw.decode("utf-8").strip()
    except UnicodeDecodeError:
        return None
    text = line
    if not line.startswith("{"):
        crc, _, text = line.partition(" ")
        if not re.fullmatch(r"[0-9a-f]{8}", crc) or int(crc, 16) != zlib.crc32(text.encode()):
            return None
    try:
        row = json.loads(text)
    except (ValueError, RecursionError):
        return None
    return row if row_problem(row) is None else None
