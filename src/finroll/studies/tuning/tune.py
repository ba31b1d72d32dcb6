"""``finroll tune``: each controller's front of roll reduction against fin effort (sweep engine).

For each controller its effort knob (:mod:`~finroll.studies.tuning.knobs`) is swept over a
grid on the training seeds; the points no other point beats on both roll reduction and RMS
fin angle form its front (:func:`~finroll.studies.tuning.fronts.pareto_front`); the front's
points are then run again on held-out seeds, and those numbers are what the front reports.
The best point and the point within an RMS fin budget are chosen on the training seeds and
reported on the held-out ones, so a choice never grades itself.

A regular sea has no seeds: its runs are deterministic, training and evaluation are the same
runs, and the JSON says so (``evaluated_on``).

On the container ship (a ``sn-*`` scenario) the roll reduction is against the heading
autopilot ``heading-pid`` on the same waves, each front is drawn against its knob's effort
(:attr:`~finroll.studies.tuning.knobs.EffortKnob.effort`: RMS rudder angle, or RMS fin angle
for ``fins-lq``; the JSON names it per controller, ``effort``), every point carries the RMS
heading error (:data:`~finroll.studies.tuning.fronts.SHIP_FRONT_METRICS`), and
``max_heading_error_deg`` leaves out of the front every training point whose RMS heading
error exceeds it (a front at held heading). The narrowband sea of the classic RRD example is
seeded like a spectrum.

Both campaigns run on the sweep engine (local pool or Dask) in ``OUT/train`` and
``OUT/heldout``; a second call with the same ``OUT`` reuses every stored row. Each run is its
own work unit (with its own passive reference, which costs what a PID run costs), so that the
grid of one scenario spreads over the workers, slowest controllers first.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError
from finroll.folders import check_folder, recover_folder
from finroll.scenario import Scenario, load_scenario
from finroll.simulation.authority import regular_sea_bound_pct
from finroll.studies.tuning.fronts import (
    FRONT_METRICS,
    SE_KEYS,
    SHIP_SE_KEYS,
    best_point,
    budget_point,
    dominating,
    front_metrics,
    pareto_front,
    summarize_point,
)
from finroll.studies.tuning.knobs import EFFORT_LABELS, EffortKnob, knob_for
from finroll.studies.tuning.spec import (
    TuneResult,
    TuneSpec,
    check_tune_size,
    seeds_of,
    tune_variants,
)
from finroll.sweep import SweepConfig, read_results, run_campaign, sweep_config_from_dict
from finroll.variants import Variant

#: What a sweep entry of a tune is built from: (controller, options, estimator).
Entry = tuple[str, dict[str, Any], str | None]

__all__ = [
    "CAMPAIGNS",
    "SLOWEST_FIRST",
    "TuneResult",
    "TuneSpec",
    "check_tune_size",
    "run_tune",
    "tune_variants",
]

#: The folders of the two campaigns inside ``OUT`` (kept when the report is rewritten).
CAMPAIGNS = ("train", "heldout")
#: Controllers in the order of their cost per run (slowest first): the pool starts them first.
SLOWEST_FIRST = (
    *("mpc-multistage", "rmpc-sat", "mpc-tube", "nmpc-ipopt", "rmpc-lmi", "nmpc-rti"),
    *("mpc-qp", "rmpc-offline", "lqr", "pid", "phase-lead"),
    *("rrd-nmpc", "rrd-rmpc-offline", "rrd-nmpc-rti", "rrd-fins-mpc", "rrd-mpc", "fins-lq"),
    "rrd-lq",
)


def _label(name: str, knob: str, value: float) -> str:
    return f"{name}@{knob}={value:g}"


def _base(spec: TuneSpec) -> Scenario:
    base = load_scenario(spec.scenario)
    changes: dict[str, float] = {}
    if spec.duration_s is not None:
        changes["duration"] = spec.duration_s
        changes["transient"] = min(base.transient, spec.duration_s / 4)
    if spec.transient_s is not None:
        changes["transient"] = spec.transient_s
    return base.replace(**changes) if changes else base


def _config(
    name: str, spec: TuneSpec, base: Scenario, entries: dict[str, Entry], seeds: Any
) -> SweepConfig:
    raw: dict[str, Any] = {
        "campaign": {
            "name": name,
            "base": spec.scenario,
            "duration_s": base.duration,
            "transient_s": base.transient,
        },
        "axes": {"controllers": list(entries)},
        "controllers": {
            label: {"controller": ctrl, "options": opts, **({"estimator": est} if est else {})}
            for label, (ctrl, opts, est) in entries.items()
        },
    }
    if seeds is not None:
        raw["axes"]["seeds"] = list(seeds)
    return sweep_config_from_dict(raw, source=f"<tune {name}>")


def _points(
    rows: list[dict[str, Any]], failed: list[str], metrics: tuple[str, ...] = FRONT_METRICS
) -> dict[str, dict[str, Any]]:
    """Label -> the point summarised over its rows; a label with a run not ok is left out."""
    by_label: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        by_label[row["controller"]].append(row)
    out = {}
    for label, group in by_label.items():
        bad = [r for r in group if r.get("status") != "ok"]
        if bad:
            why = bad[0].get("error_message") or bad[0].get("status")
            failed.append(f"{label}: {len(bad)} of {len(group)} runs not ok ({why})")
            continue
        out[label] = summarize_point(group, metrics)
    return out


def _campaign(cfg: SweepConfig, out: Path, run: dict[str, Any], result: TuneResult) -> list[dict]:
    report = run_campaign(cfg, out, task_runs=1, **run)
    result.ran += report.ran
    result.stored += report.skipped
    return read_results(out, cfg)


@dataclass(frozen=True)
class _Evaluation:
    """How a point chosen on the training front is reported: its held-out numbers."""

    held: dict[str, dict[str, Any]]
    value_of: dict[str, tuple[str, float]]
    entries: dict[str, Entry]
    evaluated_on: str
    bound: float | None
    metrics: tuple[str, ...]

    def point(self, p: dict[str, Any] | None, knob: str) -> dict[str, Any] | None:
        """The front point ``p`` (training numbers) with its held-out metrics; None if absent."""
        if p is None or p["label"] not in self.held:
            return None
        h = self.held[p["label"]]
        share = None if self.bound is None else 100.0 * h["roll_reduction_pct"] / self.bound
        return {
            "params": {knob: self.value_of[p["label"]][1]},
            **{k: h[k] for k in self.metrics},
            **_seed_figures(h),
            "roll_reduction_std_pct": h["roll_reduction_std_pct"],
            "rms_fin_std_deg": h["rms_fin_std_deg"],
            "seeds": h["seeds"],
            "evaluated_on": self.evaluated_on,
            "share_of_bound_pct": share,
            "training": {k: p[k] for k in (*self.metrics, "roll_reduction_std_pct", "seeds")},
            "options": self.entries[p["label"]][1],
        }


def _seed_figures(h: dict[str, Any]) -> dict[str, Any]:
    """The RMS-based roll reduction, the standard errors and the per-seed values of a point."""
    keys = ("rms_roll_reduction_pct", *SE_KEYS.values(), *SHIP_SE_KEYS.values(), "per_seed")
    return {k: h[k] for k in keys if k in h}


def _knob_options(knob: EffortKnob, variant: Variant, value: float) -> dict[str, Any]:
    """The knob's base, the variant's own options over it, the knob's value last."""
    return {**dict(knob.fixed), **variant.options_dict, knob.name: value}


def _tuned_table(variant: Variant, options: dict[str, Any]) -> dict[str, Any]:
    """The ``tuned.toml`` table of a chosen point (:mod:`finroll.tuned`)."""
    head: dict[str, Any] = {}
    if variant.name != variant.controller:
        head["controller"] = variant.controller
    if variant.estimator is not None:
        head["estimator"] = variant.estimator
    return {**head, **options}


def run_tune(
    spec: TuneSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> TuneResult:
    """Trace, filter and evaluate every controller's front; see the module docstring.

    Parameters
    ----------
    spec : TuneSpec
    out : path
        Folder of the two campaigns (``train/``, ``heldout/``); reused when it holds them.
    workers : int, optional
        Local processes (default: all CPUs; 0 in this process).
    scheduler : str, optional
        A ``dask.distributed`` scheduler address.
    progress : bool
        The sweep engine's progress line on stderr.

    Raises
    ------
    FinrollError
        Before any run: an unknown scenario or controller, a controller without a knob or
        of the other plant family, seeds on a regular sea, overlapping seed sets.
    """
    out = Path(out)
    recover_folder(out)  # a report swap a kill interrupted: the campaigns back where they belong
    check_folder(out, keep=CAMPAIGNS)  # the report could replace it: refused before any run
    base = _base(spec)
    family = base.family
    irregular = base.sea.irregular or bool(getattr(base.sea, "seeded", False))
    if not irregular and (spec.seeds or spec.held_out_seeds):
        raise FinrollError(
            f"--seeds: scenario {spec.scenario!r} has a {base.sea.type!r} sea, not a spectrum: "
            "its runs have no wave seeds (training and evaluation are the same runs)"
        )
    variants = {v.name: v for v in tune_variants(spec, family)}
    knobs = {name: knob_for(v.controller, family) for name, v in variants.items()}
    metrics = front_metrics(family)
    if irregular:  # counted before any seed is listed
        check_tune_size(spec, sum(len(k.grid(True, spec.points)) for k in knobs.values()))
    train_seeds, held_seeds = seeds_of(spec) if irregular else (None, None)
    slow = (*SLOWEST_FIRST, *(v.controller for v in variants.values()))
    order = sorted(variants.values(), key=lambda v: (slow.index(v.controller), v.estimator is None))
    entries: dict[str, Entry] = {}
    value_of: dict[str, tuple[str, float]] = {}
    for variant in order:
        name, knob = variant.name, knobs[variant.name]
        grid = knob.grid(irregular, spec.points)
        more_first = sorted(grid, reverse=knob.more_effort == "larger")  # saturated runs cost most
        for v in more_first:
            label = _label(name, knob.name, v)
            options = _knob_options(knob, variant, v)
            entries[label] = (variant.controller, options, variant.estimator)
            value_of[label] = (name, v)
    run = {"workers": workers, "scheduler": scheduler, "progress": progress}
    result = TuneResult(data={}, tuned={})
    train_cfg = _config("tune-train", spec, base, entries, train_seeds)
    train = _points(_campaign(train_cfg, out / CAMPAIGNS[0], run, result), result.failed, metrics)

    fronts: dict[str, list[dict[str, Any]]] = {}
    for name in variants:
        effort = knobs[name].effort
        pts = [
            {"label": label, "value": value_of[label][1], **p}
            for label, p in train.items()
            if value_of[label][0] == name
        ]
        pts = _held_heading(name, pts, spec.max_heading_error_deg, result)
        fronts[name] = pareto_front(pts, effort)
        kept = {p["label"] for p in fronts[name]}
        gone = sorted((p for p in pts if p["label"] not in kept), key=lambda p: p[effort])
        result.dropped[name] = sorted(value_of[p["label"]][1] for p in gone)
        result.dominated[name] = [
            (value_of[p["label"]][1], p, dominating(fronts[name], p, effort)) for p in gone
        ]

    held = train
    if irregular:
        front_labels = {p["label"]: entries[p["label"]] for f in fronts.values() for p in f}
        if front_labels:
            held_cfg = _config("tune-heldout", spec, base, front_labels, held_seeds)
            held = _points(
                _campaign(held_cfg, out / CAMPAIGNS[1], run, result), result.failed, metrics
            )
    evaluated_on = (
        f"held-out seeds {list(held_seeds or ())} (trained on {list(train_seeds or ())})"
        if irregular
        else f"the training runs ({base.sea.type} sea: deterministic, no seeds)"
    )
    bound = regular_sea_bound_pct(base.resolve()) if family == "roll" else None
    ctx = _Evaluation(held, value_of, entries, evaluated_on, bound, metrics)
    controllers: dict[str, Any] = {}
    for name, variant in variants.items():
        knob_name, effort = knobs[name].name, knobs[name].effort
        evaluated = [ctx.point(p, knob_name) for p in fronts[name]]
        front = sorted(
            (
                {"params": e["params"], **{k: e[k] for k in metrics}, **_seed_figures(e)}
                for e in evaluated
                if e
            ),
            key=lambda e: e[effort],
        )
        best = ctx.point(best_point(fronts[name]), knob_name)
        at_budget = None
        budget = _budget(spec, effort)
        if budget is not None:
            flag, limit = budget
            at_budget = ctx.point(budget_point(fronts[name], limit, effort), knob_name)
            if at_budget is not None:
                at_budget[flag.removeprefix("--").replace("-", "_")] = limit
            elif fronts[name]:
                least = min(p[effort] for p in fronts[name])
                result.over_budget.append(
                    f"{name}: no point of its front within {flag} {limit:g} (its least "
                    f"{EFFORT_LABELS[effort].split(' [')[0]} is {least:.3g} deg); "
                    "left out of tuned.toml"
                )
        chosen = at_budget if budget is not None else best
        if chosen is not None:
            result.tuned[name] = _tuned_table(variant, dict(chosen["options"]))
        controllers[name] = {
            "controller": variant.controller,
            "estimator": variant.estimator,
            "options": {**dict(knobs[name].fixed), **variant.options_dict},
            "knob": knob_name,
            "front": front,
            "best": best,
            "at_budget": at_budget,
        }
        if family == "ship4":  # the 1-DOF plant's fronts are all against the RMS fin angle
            controllers[name].update(effort=effort, effort_label=EFFORT_LABELS[effort])
    result.data = {"scenario": base.name, "authority_bound_pct": bound}
    if family == "ship4":
        result.data.update(plant=family, max_heading_error_deg=spec.max_heading_error_deg)
    result.data["controllers"] = controllers
    return result


def _budget(spec: TuneSpec, effort: str) -> tuple[str, float] | None:
    """The budget flag and value [deg] that applies to a front on ``effort``, or None."""
    value = {
        "rms_fin_deg": spec.budget_rms_fin_deg,
        "rms_rudder_ss_deg": spec.budget_rms_rudder_deg,
    }[effort]
    flag = "--budget-rms-fin-deg" if effort == "rms_fin_deg" else "--budget-rms-rudder-deg"
    return None if value is None else (flag, value)


def _held_heading(
    name: str, pts: list[dict[str, Any]], limit: float | None, result: TuneResult
) -> list[dict[str, Any]]:
    """The training points of ``name`` within ``limit`` of RMS heading error [deg] (all for
    None); the others named in ``result.heading`` (left out before the Pareto filter)."""
    if limit is None:
        return pts
    over = [p for p in pts if not p["rms_heading_error_ss_deg"] <= limit]
    if over:
        values = ", ".join(f"{p['value']:g}" for p in sorted(over, key=lambda p: p["value"]))
        result.heading.append(
            f"{name}: knob values {values} keep the RMS heading error above "
            f"--max-heading-error-deg {limit:g} on the training seeds; left out of the front"
        )
    return [p for p in pts if p not in over]
