"""The campaign as a list of runs: the product of the axes, each run with a stable key.

A run is one controller on one scenario. Its key is ``LABEL-HASH``, where ``HASH`` is the first
16 hex digits of the SHA-256 of a canonical JSON text holding the complete scenario (file
units, name and description left out), the registry name and options of the controller, and
the axis values that label the row. The same config therefore gives the same keys in every
process and on every machine, and any change that changes a run (a duration, a preset, an
option) changes its key, so a resumed campaign never mixes results of different settings.

Runs that share a scenario form a :class:`Task`: one passive reference is simulated per task
and every controller of the task is compared with it on the same waves.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np

from finroll.scenario import Scenario
from finroll.sweep.config import (
    TRUTH_FIELDS,
    ControllerEntry,
    SweepConfig,
    UncertaintySpec,
    base_speed_kn,
)
from finroll.units import from_deg, kn_to_ms

__all__ = [
    "KEY_COLUMNS",
    "Run",
    "Task",
    "axis_sizes",
    "count_runs",
    "group_tasks",
    "longest_first",
    "plan_runs",
    "truth_samples",
]

#: Version of the key material; bump it when the meaning of a key changes.
KEY_VERSION = 1

#: The columns that identify a run in the results table, in order.
KEY_COLUMNS = (
    "key",
    "point",
    "controller",
    "controller_name",
    "sea_state",
    "Hs_m",
    "Tp_s",
    "heading_deg",
    "speed_kn",
    "seed",
    "uncertainty",
    *TRUTH_FIELDS,
)


@dataclass(frozen=True)
class Run:
    """One row of the campaign.

    Attributes
    ----------
    key : str
        Stable run key, ``LABEL-HASH``.
    point : str
        Hash of the scenario alone (runs of one point share waves and passive reference).
    entry : ControllerEntry
    scenario : Scenario
        The complete scenario of the run (SI).
    labels : tuple of (str, value)
        The row's key columns (file units: m, s, deg, kn), :data:`KEY_COLUMNS` order.
    """

    key: str
    point: str
    entry: ControllerEntry
    scenario: Scenario
    labels: tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class Task:
    """The unit of work sent to a worker: one scenario, one or more controllers."""

    point: str
    scenario: Scenario
    runs: tuple[Run, ...]

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(r.key for r in self.runs)


def _digest(material: Any) -> str:
    text = json.dumps(material, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def truth_samples(spec: UncertaintySpec, centre: dict[str, float]) -> list[dict[str, float]]:
    """The ``[truth]`` values of every uncertainty sample [-].

    Parameters
    ----------
    spec : UncertaintySpec
    centre : dict of str to float
        The base scenario's truth fields (:data:`TRUTH_FIELDS`).
    """
    widths = dict(spec.half_widths)
    out = []
    for i in range(spec.samples):
        if i == 0 and spec.include_nominal:
            draw = np.zeros(len(TRUTH_FIELDS))
        else:
            draw = np.random.default_rng([spec.seed, i]).uniform(-1.0, 1.0, len(TRUTH_FIELDS))
        out.append(
            {
                f: float(np.clip(centre[f] + widths[f] * d, -0.5, 0.5))
                for f, d in zip(TRUTH_FIELDS, draw, strict=True)
            }
        )
    return out


def _sea_changes(cfg: SweepConfig, code: int | None, hs: float | None, tp: float | None) -> dict:
    if not cfg.base.sea.irregular:
        return {}
    if code is not None:
        return {"sea_state": code, "Hs": None, "Tp": tp}
    return {"sea_state": None, "Hs": hs, "Tp": tp}


def axis_sizes(cfg: SweepConfig) -> dict[str, int]:
    """The length of every axis, in plan order (their product is the number of runs)."""
    seas = len(cfg.sea_states) if cfg.sea_states is not None else len(cfg.Hs_m or (None,))
    return {
        "sea states": seas,
        "peak periods": len(cfg.Tp_s),
        "headings": len(cfg.headings_deg),
        "speeds": len(cfg.speeds_kn),
        "seeds": len(cfg.seeds),
        "truth samples": cfg.uncertainty.samples,
        "controllers": len(cfg.controllers),
    }


def count_runs(cfg: SweepConfig) -> int:
    """Number of runs of the campaign, counted without planning them."""
    return math.prod(axis_sizes(cfg).values())


def plan_runs(cfg: SweepConfig) -> list[Run]:
    """Every run of the campaign, in a fixed order (sea, heading, speed, seed, truth, ctrl).

    Returns
    -------
    list of Run
        ``len = n_sea * n_headings * n_speeds * n_seeds * n_samples * n_controllers``.
    """
    base = cfg.base
    seas = (
        [(c, None) for c in cfg.sea_states]
        if cfg.sea_states is not None
        else [(None, h) for h in cfg.Hs_m or (None,)]
    )
    truths = truth_samples(cfg.uncertainty, {f: getattr(base.truth, f) for f in TRUTH_FIELDS})
    runs: list[Run] = []
    axes = product(seas, cfg.Tp_s, cfg.headings_deg, cfg.speeds_kn, cfg.seeds, enumerate(truths))
    ship_speed = base_speed_kn(base) if base.family == "ship4" else None
    for (code, hs), tp, heading, speed, seed, (u, truth) in axes:
        changes = _sea_changes(cfg, code, hs, tp)
        if base.sea.seeded:
            changes["seed"] = seed
        if not base.sea.calm:
            changes["heading"] = from_deg(heading)
        if speed != ship_speed:  # the ship's own speed: its 70 rpm kept exactly
            changes["speed"] = kn_to_ms(speed)
        sc = base.replace(**changes, **truth)
        if sc.sea.irregular:
            hs, tp = sc.sea.significant_height, sc.sea.peak_period
        scenario_dict = sc.to_dict()
        for drop in ("name", "description"):
            scenario_dict.pop(drop)
        point = _digest({"v": KEY_VERSION, "scenario": scenario_dict})
        common = {
            "sea_state": code,
            "Hs_m": hs,
            "Tp_s": tp,
            "heading_deg": heading,
            "speed_kn": speed,
            "seed": seed,
            "uncertainty": u,
            **truth,
        }
        for entry in cfg.controllers:
            material = {
                "v": KEY_VERSION,
                "scenario": scenario_dict,
                "labels": common,
                "controller": entry.controller,
                "options": dict(entry.options),
                # only when set: the keys of entries without one stay what they were
                **({"estimator": entry.estimator} if entry.estimator is not None else {}),
            }
            key = f"{entry.label}-{_digest(material)}"
            labels = {
                "key": key,
                "point": point,
                "controller": entry.label,
                "controller_name": entry.controller,
                **common,
            }
            runs.append(Run(key, point, entry, sc, tuple((c, labels[c]) for c in KEY_COLUMNS)))
    return runs


def group_tasks(runs: Sequence[Run], task_runs: int | None = None) -> list[Task]:
    """Group runs by scenario point, in first-seen order.

    Parameters
    ----------
    runs : sequence of Run
    task_runs : int, optional
        At most this many runs per task: a point with more is split into several tasks,
        each simulating its own passive reference (so that the runs of a single scenario,
        e.g. the knob grid of ``finroll tune`` on a regular sea, spread over the workers).
        None: one task per point.
    """
    groups: dict[str, list[Run]] = {}
    for r in runs:
        groups.setdefault(r.point, []).append(r)
    size = task_runs or max((len(rs) for rs in groups.values()), default=1)
    return [
        Task(p, rs[0].scenario, tuple(rs[i : i + size]))
        for p, rs in groups.items()
        for i in range(0, len(rs), size)
    ]


def longest_first(tasks: Sequence[Task], run_cost: Mapping[str, float]) -> list[Task]:
    """The tasks ordered by their expected time, longest first (stable among equals).

    With work handed out in this order (list scheduling), the last tasks to start are the
    shortest, so the workers finish close together instead of one waiting on the slowest
    controller's last run. ``run_cost`` maps a controller label (or name) to its time per
    simulated second [s/s] (e.g. :func:`finroll.studies.cost.probe_cost`); a run it has no
    cost for (not measured) starts first.
    """

    def cost(task: Task) -> float:
        per_s = sum(
            run_cost.get(r.entry.label, run_cost.get(r.entry.controller, math.inf))
            for r in task.runs
        )
        return per_s * task.scenario.duration

    return sorted(tasks, key=cost, reverse=True)
