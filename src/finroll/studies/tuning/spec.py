"""What a ``finroll tune`` is asked for, and the checks made before any run.

:class:`TuneSpec` (the scenario, the entries, the seeds and the grid), :class:`TuneResult`
(what the tune returns), the seed and size checks (a seed range is counted, never listed) and
the entries read as variants, each with an effort knob that its options leave free.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from finroll.errors import FinrollError
from finroll.studies.tuning.knobs import knob_for
from finroll.sweep import MAX_RUNS
from finroll.variants import Variant, check_unique, parse_variant

__all__ = ["TuneResult", "TuneSpec", "check_tune_size", "seeds_of", "tune_variants"]


@dataclass(frozen=True)
class TuneSpec:
    """What to tune, and on what.

    Attributes
    ----------
    scenario : str
        Shipped scenario name or TOML path.
    controllers : tuple of str or Variant
        Controllers with an effort knob: registry names or :class:`~finroll.variants.Variant`
        entries (``"label=name[option=value;estimator=kalman]"`` text is read as one), whose
        options and estimator are held fixed while the knob is swept.
    seeds : sequence of int, optional
        Training wave seeds (irregular seas only); None: 1, 2, 3. Counted before listed
        (a :class:`~finroll.cli.tune.SeedRanges` of billions is refused by the run cap).
    held_out_seeds : sequence of int, optional
        Evaluation seeds (irregular seas only), disjoint from ``seeds``; None: 11, 12, 13.
    budget_rms_fin_deg : float, optional
        RMS fin angle budget [deg] for ``at_budget`` and ``tuned.toml`` (of the fronts drawn
        against the RMS fin angle).
    budget_rms_rudder_deg : float, optional
        RMS rudder angle budget [deg], the same for the fronts drawn against the RMS rudder
        angle (the container ship's rudder controllers).
    max_heading_error_deg : float, optional
        Container ship: training points whose RMS heading error exceeds this [deg] are left
        out of the fronts (a front at held heading).
    duration_s, transient_s : float, optional
        Override the scenario's run length and transient [s] (short looks, tests).
    points : int, optional
        Thin every knob grid to this many points (evenly over its range).
    estimator : str, optional
        The estimator of every entry that names none (None: the scenario's).
    """

    scenario: str
    controllers: tuple[str | Variant, ...]
    seeds: Sequence[int] | None = None
    held_out_seeds: Sequence[int] | None = None
    budget_rms_fin_deg: float | None = None
    budget_rms_rudder_deg: float | None = None
    max_heading_error_deg: float | None = None
    duration_s: float | None = None
    transient_s: float | None = None
    points: int | None = None
    estimator: str | None = None


@dataclass
class TuneResult:
    """The outcome of :func:`run_tune`.

    Attributes
    ----------
    data : dict
        The JSON document: ``scenario``, ``authority_bound_pct`` and per entry (by label)
        ``controller``, ``estimator``, ``options`` (held fixed), ``knob``, ``front``, ``best``,
        ``at_budget``; on the container ship also ``plant`` (``"ship4"``) and
        ``max_heading_error_deg`` at the top, and ``effort`` (the metric of the front's
        effort axis) and ``effort_label`` per entry.
    tuned : dict of str to dict
        Label -> the table of its chosen point in ``tuned.toml``: ``controller`` (when the
        label is not the controller's name), ``estimator`` (when set) and the options.
    failed : list of str
        One line per point that had a run not end ok (left out of the fronts).
    over_budget : list of str
        One line per controller whose front has no point within its budget (it is
        left out of ``tuned``: nothing of it meets the budget).
    heading : list of str
        One line per controller with training points over ``max_heading_error_deg``.
    dropped : dict of str to list
        Label -> the knob values the Pareto filter dropped.
    dominated : dict of str to list
        Label -> ``(knob value, dropped point, the front point that beats it)`` on the
        training seeds (per-seed values included), for telling an overdriven knob from a tie
        on a saturation plateau (:func:`finroll.report.paired.dropped_notes`).
    ran, stored : int
        Runs executed now, and reused from ``OUT``.
    """

    data: dict[str, Any]
    tuned: dict[str, dict[str, Any]]
    failed: list[str] = field(default_factory=list)
    over_budget: list[str] = field(default_factory=list)
    heading: list[str] = field(default_factory=list)
    dropped: dict[str, list[float]] = field(default_factory=dict)
    dominated: dict[str, list[tuple[float, dict, dict | None]]] = field(default_factory=dict)
    ran: int = 0
    stored: int = 0


def seeds_of(spec: TuneSpec) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The training and held-out seeds of ``spec`` (defaults 1-3 and 11-13).

    Raises
    ------
    FinrollError
        When the two share a seed (the first five common seeds named): a held-out seed must
        be a wave the choice was not made on.
    """
    train = tuple(spec.seeds or (1, 2, 3))
    held = tuple(spec.held_out_seeds or (11, 12, 13))
    common = sorted(set(train) & set(held))
    if common:
        shown = ", ".join(map(str, common[:5])) + (", ..." if len(common) > 5 else "")
        raise FinrollError(
            f"--held-out-seeds: {len(common)} seed(s) also in --seeds ({shown}); held-out "
            "seeds must be new waves"
        )
    return train, held


def check_tune_size(spec: TuneSpec, points: int, max_runs: int = MAX_RUNS) -> int:
    """The training runs of ``spec`` for ``points`` knob points; an error above ``max_runs``.

    The seeds are counted (``len``), not listed, so ``--seeds 1-3000000000`` is refused at
    once. The held-out campaign runs at most every point again on its seeds, and is
    checked the same way.

    Raises
    ------
    FinrollError
        Naming the flags of ``finroll tune`` that make a campaign smaller.
    """
    train = len(spec.seeds) if spec.seeds is not None else 3
    held = len(spec.held_out_seeds) if spec.held_out_seeds is not None else 3
    for seeds, flag, what in ((train, "--seeds", "training"), (held, "--held-out-seeds", "up to")):
        if points * seeds > max_runs:
            runs = (
                f"{points * seeds:,} training"
                if what == "training"
                else (f"up to {points * seeds:,} held-out")
            )
            raise FinrollError(
                f"{flag}: {runs} runs ({points:,} knob points x {seeds:,} seeds), more than "
                f"the limit of {max_runs:,} runs of a campaign: give fewer seeds (--seeds, "
                "--held-out-seeds) or thin the knob grids (--points N)"
            )
    return points * train


def tune_variants(spec: TuneSpec, plant: str | None = None) -> list[Variant]:
    """The entries of ``spec`` as variants (``spec.estimator`` where one names none), checked:
    labels distinct, each with an effort knob that its options leave free, of the plant
    family of the scenario (``plant``; None: read from ``spec.scenario``), and the ship's
    options (``budget_rms_rudder_deg``, ``max_heading_error_deg``) only on the ship."""
    if plant is None:
        from finroll.scenario import load_scenario

        plant = load_scenario(spec.scenario).family
    if plant != "ship4":
        for flag, value in (
            ("--budget-rms-rudder-deg", spec.budget_rms_rudder_deg),
            ("--max-heading-error-deg", spec.max_heading_error_deg),
        ):
            if value is not None:
                raise FinrollError(
                    f"{flag}: scenario {spec.scenario!r} is the 1-DOF roll plant, which has no "
                    "rudder and no heading: give it on a container-ship scenario (sn-*)"
                )
    out = []
    for c in spec.controllers:
        v = c if isinstance(c, Variant) else parse_variant(c, "--controllers")
        knob = knob_for(v.controller, plant)
        if knob.name in v.options_dict:
            raise FinrollError(
                f"--controllers: {v.name!r} sets {knob.name}, the effort knob finroll tune "
                "sweeps: leave it out"
            )
        if v.estimator is None and spec.estimator is not None:
            v = dataclasses.replace(v, estimator=spec.estimator, label=v.name)
        out.append(v)
    check_unique(out)
    return out
