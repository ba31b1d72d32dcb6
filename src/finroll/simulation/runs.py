"""One controller's run on a scenario, evaluated against the passive reference.

:class:`ControllerRun` is what :mod:`finroll.simulation.comparison` keeps per run: the
result, its metrics and timing against the reference, why a metric is NaN, and the
controller's resolved options (:func:`finroll.provenance.controller_options`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from finroll.simulation.metrics import compute_metrics, metric_notes, timing_summary
from finroll.simulation.outcome import FAILED
from finroll.simulation.result import SimResult

if TYPE_CHECKING:
    from finroll.controllers.base import Controller

__all__ = ["ControllerRun", "evaluated_run", "run_options_of", "unfinished_run"]


@dataclass
class ControllerRun:
    """One controller's run on the scenario.

    Attributes
    ----------
    name : str
        The run's label: the registry name in a comparison, the config's label in a sweep.
    result : SimResult or None
        None when the controller could not be built (or, in a sweep, its run raised).
    metrics, timing : dict
        :func:`~finroll.simulation.metrics.compute_metrics` (against the passive run) and
        :func:`~finroll.simulation.metrics.timing_summary`; NaN-filled when there is no result.
    error : str or None
        Why the controller could not be built or stopped early.
    notes : dict of str to str
        Why each NaN metric is NaN (:func:`~finroll.simulation.metrics.metric_notes`).
    options : dict
        The controller's resolved options (:func:`finroll.provenance.controller_options`:
        class, options with defaults, designed gains) and ``estimator``; empty when it was
        not built.
    exception : BaseException or None
        What was raised when there is no result (for the sweep's row), else None.
    """

    name: str
    result: SimResult | None
    metrics: dict[str, float] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    error: str | None = None
    notes: dict[str, str] = field(default_factory=dict)
    exception: BaseException | None = field(default=None, repr=False, compare=False)
    options: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def outcome(self) -> str:
        """How the run ended: its result's outcome, or "failed" when it could not be built."""
        return FAILED if self.result is None else self.result.outcome

    @property
    def event_time(self) -> float | None:
        """When the run stopped early [s] (0 when it could not be built); None if it did not."""
        return 0.0 if self.result is None else self.result.event_time

    def to_dict(self) -> dict[str, Any]:
        """Row of ``results.json``: name, outcome, when, metrics, timing, notes, error and
        the resolved options."""
        return {
            "controller": self.name,
            "outcome": self.outcome,
            "event_time_s": self.event_time,
            "metrics": self.metrics,
            "timing": self.timing,
            "notes": self.notes,
            "error": self.error,
            "options": self.options,
        }


def run_options_of(controller: Controller, result: SimResult) -> dict[str, Any]:
    """The resolved options of a run's controller and the estimator it was given."""
    from finroll.provenance import controller_options

    return {**controller_options(controller), "estimator": result.estimator}


def evaluated_run(
    label: str, result: SimResult, reference: SimResult, options: dict[str, Any] | None = None
) -> ControllerRun:
    return ControllerRun(
        label,
        result,
        compute_metrics(result, reference=reference),
        timing_summary(result),
        result.error,
        metric_notes(result, reference),
        options=options or {},
    )


def unfinished_run(
    label: str, what: str, error: str, exc: BaseException, reference: SimResult
) -> ControllerRun:
    metrics = dict.fromkeys(compute_metrics(reference), math.nan)
    notes = dict.fromkeys(metrics, f"{what}: {error}")
    return ControllerRun(label, None, metrics, {}, error, notes, exc)
