"""Run several controllers on one scenario, on the same waves, and collect their metrics.

The passive run is always made (it is the reference of the roll reduction) and reused when
``passive`` is one of the requested controllers. A controller that cannot be built, or that
fails mid-run, is reported in its row; the other controllers' results are kept.
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from finroll.controllers.registry import make_controller, spec
from finroll.errors import FinrollError
from finroll.harness import SimResult, simulate
from finroll.metrics import compute_metrics, timing_summary
from finroll.scenario import Scenario, load_scenario

__all__ = ["Comparison", "ControllerRun", "run_comparison"]

REFERENCE = "passive"


@dataclass
class ControllerRun:
    """One controller's run on the scenario.

    Attributes
    ----------
    name : str
        Registry name.
    result : SimResult or None
        None when the controller could not be built.
    metrics, timing : dict
        :func:`~finroll.metrics.compute_metrics` (against the passive run) and
        :func:`~finroll.metrics.timing_summary`; NaN-filled when there is no result.
    error : str or None
        Why the controller could not be built or stopped early.
    """

    name: str
    result: SimResult | None
    metrics: dict[str, float] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """Row of ``results.json``: names, metrics, timing, error."""
        return {
            "controller": self.name,
            "metrics": self.metrics,
            "timing": self.timing,
            "error": self.error,
        }


@dataclass
class Comparison:
    """Every controller's run on one scenario, plus the passive reference."""

    scenario: Scenario
    runs: dict[str, ControllerRun]
    reference: SimResult

    @property
    def names(self) -> list[str]:
        """Requested controller names, in order."""
        return list(self.runs)


def _build_and_run(
    name: str,
    scenario: Scenario,
    options: dict[str, Any],
    progress: Callable[[int, int], Any] | None,
) -> tuple[SimResult | None, str | None]:
    try:
        controller = make_controller(name, scenario.control_problem(), **options)
    except FinrollError:
        raise  # a bad option or value is the user's error: report it as such
    except Exception as exc:  # a missing solver, a failing build: reported in the row
        return None, f"{type(exc).__name__}: {exc}"
    try:
        result = simulate(controller, scenario, progress=progress)
    except Exception as exc:  # pragma: no cover - the harness catches controller errors
        return None, "".join(traceback.format_exception_only(exc)).strip()
    return result, result.error


def run_comparison(
    scenario: Scenario | str,
    controllers: Sequence[str],
    *,
    options: dict[str, dict[str, Any]] | None = None,
    progress: Callable[[str, int, int], Any] | None = None,
) -> Comparison:
    """Run ``controllers`` on ``scenario`` and compute their metrics.

    Parameters
    ----------
    scenario : Scenario or str
        The scenario, or its name or path.
    controllers : sequence of str
        Registry names.
    options : dict, optional
        Options per controller name, passed to ``make_controller``.
    progress : callable, optional
        ``progress(controller, done_steps, total_steps)``.

    Raises
    ------
    FinrollError
        For an unknown controller name or option (before anything runs).
    """
    sc = load_scenario(scenario)
    options = options or {}
    names = list(dict.fromkeys(controllers))
    order = [REFERENCE, *[n for n in names if n != REFERENCE]]
    for name in order:
        spec(name)  # unknown names fail now, with a suggestion
    results: dict[str, tuple[SimResult | None, str | None]] = {}
    for name in order:
        cb = None if progress is None else (lambda d, t, _n=name: progress(_n, d, t))
        results[name] = _build_and_run(name, sc, options.get(name, {}), cb)
    reference = results[REFERENCE][0]
    assert reference is not None, "the passive run cannot fail"
    runs = {}
    for name in names:
        result, error = results[name]
        if result is None:
            runs[name] = ControllerRun(name, None, _nan_like(reference), {}, error)
        else:
            runs[name] = ControllerRun(
                name,
                result,
                compute_metrics(result, reference=reference),
                timing_summary(result),
                error,
            )
    return Comparison(sc, runs, reference)


def _nan_like(reference: SimResult) -> dict[str, float]:
    return {k: math.nan for k in compute_metrics(reference)}
