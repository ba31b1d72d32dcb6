"""Analyses of the controllers' design problems (no closed-loop runs).

:mod:`finroll.analysis.feasibility`: where Theorem 1's LMIs are feasible, and the largest
remainder bound ``w`` they tolerate. Imported lazily: ``import finroll.analysis`` is cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "FeasibilityRegion": "finroll.analysis.feasibility",
    "LargestW": "finroll.analysis.feasibility",
    "feasibility_region": "finroll.analysis.feasibility",
    "largest_feasible_w": "finroll.analysis.feasibility",
    "plot_feasibility_region": "finroll.analysis.feasibility",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'finroll.analysis' has no attribute {name!r}")
