"""Numbers and arrays as C source text (exact: every double round-trips)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = ["c_array", "c_double"]


def c_double(value: float) -> str:
    """A C double literal of ``value`` that parses back to the same double.

    Python's ``repr`` is the shortest decimal that round-trips, and C compilers round decimal
    literals correctly; a non-finite value is refused (none belongs in the exported data).
    """
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"non-finite value {v!r} in exported data")
    text = repr(v)
    return text if any(c in text for c in ".en") else text + ".0"


def c_array(name: str, values: Iterable[float] | np.ndarray, per_line: int = 4) -> str:
    """``static const double name[n] = {...};`` of the values in C (row-major) order."""
    flat = np.asarray(values, dtype=float).ravel(order="C")
    items = [c_double(v) for v in flat]
    lines = [
        "    " + ", ".join(items[i : i + per_line]) + "," for i in range(0, len(items), per_line)
    ]
    body = "\n".join(lines) if lines else "    0.0"
    return f"static const double {name}[{max(flat.size, 1)}] = {{\n{body}\n}};\n"
