"""A row as the sweep stores it, for the store tests: every key column and the ok metrics.

The store trusts a row read back only when it has this shape
(:func:`finroll.sweep.journal.row_problem`), so rows made up by a test must have it too.
"""

from __future__ import annotations

from typing import Any

from finroll.sweep.journal import OK_METRICS
from finroll.sweep.plan import KEY_COLUMNS


def result_row(key: str, **changes: Any) -> dict[str, Any]:
    """A valid stored row with ``key``: the columns of a regular-sea ok run, then ``changes``."""
    row: dict[str, Any] = dict.fromkeys(KEY_COLUMNS, 0.0)
    row.update(
        key=key,
        point="p0",
        controller="pid",
        controller_name="pid",
        sea_state=None,
        Hs_m=None,
        Tp_s=None,
        seed=0,
        uncertainty=0,
        status="ok",
        error_message="",
    )
    row.update(dict.fromkeys(OK_METRICS, 1.0))
    row.update(changes)
    return row
