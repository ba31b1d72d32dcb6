"""Tuning: every formulation's front of roll reduction against fin effort (``finroll tune``).

Modules: :mod:`~finroll.studies.tuning.knobs` (one effort knob per controller and its grids),
:mod:`~finroll.studies.tuning.fronts` (points over seeds, the Pareto filter, reading a front at an
RMS fin angle), :mod:`~finroll.studies.tuning.tune` (:func:`run_tune` on the sweep engine),
:mod:`~finroll.report.tune` (plot, table, ``tuned.toml``, JSON).
"""

from __future__ import annotations

from finroll.studies.tuning.fronts import at_effort, best_point, budget_point, pareto_front
from finroll.studies.tuning.knobs import KNOBS, EffortKnob, knob_for
from finroll.studies.tuning.tune import TuneResult, TuneSpec, check_tune_size, run_tune

__all__ = [
    "KNOBS",
    "EffortKnob",
    "TuneResult",
    "TuneSpec",
    "at_effort",
    "best_point",
    "budget_point",
    "check_tune_size",
    "knob_for",
    "pareto_front",
    "run_tune",
]
