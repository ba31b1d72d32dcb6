"""What a set of campaigns will cost before it runs: the runs, and the time measured here.

The estimate is measured, not guessed: each controller is built and run in closed loop for a
short probe (``probe_s`` simulated seconds of ``ss6``, the sea of the studies) on this
machine, which gives its build time and its wall time per simulated second, truth plant and
waves included. The campaign's time is then the sum over its runs (and the passive reference
of each point, unless passive is one of the controllers) of build time plus that cost times
the run length, divided by the workers. Start-up and the report are measured too and added
(:func:`overhead_cost`): the probe itself, a worker's start (a fresh interpreter importing
the sweep worker), the scenario resolution of each point (wave synthesis) and the report's
figures; so a study of a few short runs is not estimated at "0 s". The runs' spread in cost
(a controller that works harder in a higher sea) is not counted, so the estimate is of the
right order, not a promise.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from finroll.controllers.registry import make_controller
from finroll.errors import FinrollError
from finroll.scenario import load_scenario
from finroll.simulation.comparison import REFERENCE
from finroll.simulation.harness import simulate
from finroll.sweep import MAX_RUNS, SweepConfig
from finroll.sweep.plan import axis_sizes, count_runs

__all__ = [
    "CampaignCost",
    "campaign_cost",
    "check_studies_size",
    "overhead_cost",
    "probe_cost",
    "studies_cost",
]


@dataclass(frozen=True)
class CampaignCost:
    """The size of a set of campaigns and the time it will take here.

    Attributes
    ----------
    runs : dict of str to int
        Runs per study (controller runs; the passive references are extra).
    run_length_s : float
        Simulated time of each run [s].
    workers : int
        Processes the estimate divides by.
    estimate_s : float
        Estimated wall time [s], start-up and report included.
    overhead_s : float
        The part of it that is not runs: probe, worker start, wave synthesis, report [s].
    per_s : dict of str to float
        Each controller's (and passive's) measured wall time per simulated second [s/s]:
        the order the runs start in (longest first).
    """

    runs: dict[str, int]
    run_length_s: float
    workers: int
    estimate_s: float
    overhead_s: float = 0.0
    per_s: dict[str, float] = field(default_factory=dict)

    def line(self) -> str:
        """``352 runs (at-sea 160, ...) of 1800 s; estimated 1.2 h on 2 workers ...``."""
        parts = ", ".join(f"{k} {v}" for k, v in self.runs.items())
        total = sum(self.runs.values())
        return (
            f"{total} runs ({parts}) of {self.run_length_s:g} s simulated each; estimated "
            f"{_duration(self.estimate_s)} on {self.workers} worker"
            f"{'s' if self.workers != 1 else ''}, of which {_duration(self.overhead_s)} "
            "start-up and report (from a short closed-loop probe of each controller on this "
            "machine)"
        )


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def probe_cost(
    controllers: Sequence[Any],
    probe_s: float = 30.0,
    scenario: str = "ss6",
    reference: str = REFERENCE,
) -> dict[str, tuple[float, float]]:
    """Build time [s] and wall time per simulated second [s/s] of each controller (and
    the ``reference``, passive) here, in ``scenario`` (ss6; the container ship's studies
    probe in ``sn-ss6-beam`` against ``heading-pid``).

    Each controller is built and run for ``probe_s`` simulated seconds (after one untimed
    run of the reference, which synthesises the waves once, as a campaign does per sea).
    """
    sc = load_scenario(scenario).replace(duration=probe_s, transient=0.0)
    resolved = sc.resolve()
    simulate(make_controller(reference, resolved.problem), resolved)
    from finroll.variant_runs import as_variants

    out: dict[str, tuple[float, float]] = {}
    for v in as_variants([reference, *controllers]):
        if v.name in out:
            continue
        start = time.perf_counter()
        controller = make_controller(v.controller, resolved.problem, **v.options_dict)
        built = time.perf_counter()
        simulate(controller, resolved, estimator=v.estimator)
        out[v.name] = (built - start, (time.perf_counter() - built) / probe_s)
    return out


#: The scenario and reference of the cost probe per plant family.
_PROBES = {"roll": ("ss6", REFERENCE), "ship4": ("sn-ss6-beam", "heading-pid")}
#: Figures of the studies' report per study (at-sea, robustness, sizing: one each).
_FIGURES_PER_STUDY = 1


def overhead_cost() -> dict[str, float]:
    """What a study costs besides its runs, measured here [s]: ``worker_start`` (a fresh
    interpreter importing :mod:`finroll.sweep.worker`), ``resolve`` (one ``ss6`` scenario
    resolved: its waves synthesised, once per point) and ``figure`` (one report figure)."""
    import subprocess
    import sys

    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", "import finroll.sweep.worker"], check=False, capture_output=True
    )
    worker = time.perf_counter() - start
    start = time.perf_counter()
    load_scenario("ss6").resolve()
    resolve = time.perf_counter() - start
    import matplotlib

    matplotlib.use("Agg")
    import io

    import matplotlib.pyplot as plt

    start = time.perf_counter()
    fig, ax = plt.subplots(figsize=(9.0, 4.5))
    ax.plot(range(1000))
    fig.savefig(io.BytesIO(), format="png", dpi=110)
    plt.close(fig)
    return {"worker_start": worker, "resolve": resolve, "figure": time.perf_counter() - start}


def _workers(workers: int | None) -> int:
    if workers is not None:
        return max(workers, 1)
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def campaign_cost(
    configs: dict[str, list[SweepConfig]],
    controllers: Sequence[Any],
    duration: float,
    workers: int | None = None,
    probe_s: float = 30.0,
    plant: str = "roll",
) -> CampaignCost:
    """Count the runs of ``configs`` (study -> campaigns) and estimate their time here
    (``plant``: the family whose scenario and reference the probe runs)."""
    runs = {study: sum(count_runs(c) for c in cfgs) for study, cfgs in configs.items()}
    begin = time.perf_counter()
    scenario, reference = _PROBES[plant]
    cost = probe_cost(controllers, min(probe_s, duration), scenario, reference)
    probe = time.perf_counter() - begin
    extra = overhead_cost()
    from finroll.variant_runs import controller_label

    labels = [controller_label(c) for c in controllers]
    each = [*labels, *([] if reference in labels else [reference])]
    per_point = sum(cost[c][0] + cost[c][1] * duration for c in each)
    points = sum(runs.values()) / max(len(controllers), 1)
    n = _workers(workers)
    overhead = (
        probe
        + extra["worker_start"]
        + points * extra["resolve"] / n
        + _FIGURES_PER_STUDY * len(configs) * extra["figure"]
    )
    per_s = {name: rate for name, (_, rate) in cost.items()}
    estimate = points * per_point / n + overhead
    return CampaignCost(runs, duration, n, estimate, overhead, per_s)


def studies_cost(
    controllers: Sequence[Any],
    studies: Sequence[str] | None = None,
    *,
    seeds: int = 5,
    duration: float = 1800.0,
    samples: int = 12,
    workers: int | None = None,
    plant: str = "roll",
) -> CampaignCost:
    """:func:`campaign_cost` of :func:`finroll.studies.at_sea.run_studies` with these values
    (``plant``: its plant family)."""
    from finroll.studies.at_sea import configs_for

    todo = studies or ("at-sea", "robustness", "sizing")
    make = configs_for(plant)
    configs = make(controllers, todo, seeds=seeds, duration=duration, samples=samples)
    check_studies_size(configs)  # before the probe simulates anything
    return campaign_cost(configs, controllers, duration, workers, plant=plant)


def check_studies_size(configs: dict[str, list[SweepConfig]], max_runs: int = MAX_RUNS) -> None:
    """Refuse a study with a campaign of more than ``max_runs`` runs (counted, not planned).

    Raises
    ------
    FinrollError
        Naming the flags of ``finroll at-sea`` that make it smaller.
    """
    for study, cfgs in configs.items():
        for cfg in cfgs:
            n = count_runs(cfg)
            if n > max_runs:
                sizes = " x ".join(f"{v:,} {k}" for k, v in axis_sizes(cfg).items() if v > 1)
                flag = "--samples" if study == "robustness" else "--seeds"
                raise FinrollError(
                    f"{flag}: the {study} study has {n:,} runs ({sizes}), more than the limit "
                    f"of {max_runs:,} runs of a campaign: give fewer --seeds, --samples or "
                    "--controllers, or fewer --studies"
                )
