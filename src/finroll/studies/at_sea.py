"""At sea: every controller in irregular seas, under plant uncertainty, and against fin size.

Three campaigns run on the sweep engine (:mod:`finroll.sweep`: local pool or Dask, resumable):

``at-sea``
    Irregular beam seas ``ss4``-``ss7`` (Bales 1983 mean Hs and most probable Tp), at least
    5 wave seeds each: RMS roll (mean and spread over seeds), roll reduction against passive
    on the same waves, fin usage, roll-induced motion sickness incidence at the deck edge
    (half the ship's beam off the centreline, :func:`finroll.simulation.metrics.deck_edge`, 2 h
    exposure) and the NORDFORSK (1987) merchant-ship criterion RMS roll <= 6 deg, judged on
    the mean over seeds.
``robustness``
    The truth plant with inertia, damping, GM and fin lift each changed by up to +-20 %
    (seeded uniform samples plus the nominal plant) while the controllers keep the nominal
    model, in ``ss6``: RMS roll per controller, worst case over the samples, and whether
    every run stayed bounded (no failure, max roll below :data:`BOUNDED_ROLL_DEG`).
``sizing``
    RMS roll in ``ss6`` against the fin area scaled 1x to 8x (model and truth alike), per
    controller: the smallest scale at which each formulation meets the criterion.
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from finroll.folders import check_folder, recover_folder
from finroll.plant.params import PAPER, preset
from finroll.simulation.metrics import NORDFORSK
from finroll.sweep import SweepConfig, read_results, run_campaign, sweep_config_from_dict
from finroll.sweep.tables import as_float

if TYPE_CHECKING:
    from finroll.variants import Variant

__all__ = [
    "BOUNDED_ROLL_DEG",
    "ESTIMATED_VARIANTS",
    "FIN_SCALES",
    "aggregate",
    "at_sea_config",
    "paired_rows",
    "robustness_config",
    "run_studies",
    "sizing_configs",
    "study_configs",
]

#: The estimated, wave-predicting variants every study runs by default beside the registered
#: (full-state) controllers: LQG (lqr with the LQ feed-forward of the estimated moment) and
#: the MPCs predicting with the Kalman filter's wave model (:mod:`finroll.variants`).
ESTIMATED_VARIANTS = (
    "lqg=lqr[estimator=kalman;wave_estimate=true]",
    "mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true]",
    "nmpc-rti+kf=nmpc-rti[estimator=kalman;wave_estimate=true]",
)
#: A run whose roll stays below this [deg] without failing counts as bounded (stable).
BOUNDED_ROLL_DEG = 45.0
#: Fin area scales of the sizing study [-].
FIN_SCALES = (1.0, 2.0, 4.0, 8.0)
#: Columns averaged over seeds (or uncertainty samples) in the study tables.
COLUMNS = (
    "rms_roll_ss_deg",
    "roll_reduction_pct",
    "rms_roll_reduction_pct",
    "rms_fin_deg",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "time_at_rate_limit_pct",
    "stall_fraction",
    "msi_pct",
    "max_roll_deg",
)


def _tables(
    controllers: Sequence[str | Variant], options: Mapping[str, Mapping[str, Any]] | None
) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """The labels and ``[controllers.LABEL]`` tables of names or variants; ``options`` per
    label under each variant's own."""
    from finroll.variant_runs import as_variants

    labels, tables = [], {}
    for v in as_variants(controllers):
        table: dict[str, Any] = {"options": {**(options or {}).get(v.name, {}), **v.options_dict}}
        if v.controller != v.name:
            table["controller"] = v.controller
        if v.estimator is not None:
            table["estimator"] = v.estimator
        labels.append(v.name)
        if table["options"] or len(table) > 1:
            tables[v.name] = table
    return labels, tables


def _config(
    name: str,
    base: str,
    controllers: Sequence[str | Variant],
    duration: float,
    transient: float,
    axes: dict[str, Any],
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> SweepConfig:
    transient = min(transient, duration / 4)  # short runs (tests, quick looks) keep 3/4
    labels, tables = _tables(controllers, options)
    raw = {
        "campaign": {"name": name, "base": base, "duration_s": duration, "transient_s": transient},
        "axes": {"controllers": labels, **axes},
        "controllers": tables,
    }
    return sweep_config_from_dict(raw, source=f"<study {name}>")


def at_sea_config(
    controllers: Sequence[str | Variant],
    sea_states: Sequence[int] = (4, 5, 6, 7),
    seeds: int = 5,
    duration: float = 1800.0,
    transient: float = 120.0,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> SweepConfig:
    """Irregular beam seas, ``seeds`` wave seeds each (1..seeds); ``options`` per controller."""
    axes = {"sea_states": list(sea_states), "seeds": {"start": 1, "count": seeds}}
    return _config("at-sea", "ss6", controllers, duration, transient, axes, options)


def robustness_config(
    controllers: Sequence[str | Variant],
    samples: int = 12,
    half_width: float = 0.2,
    duration: float = 1800.0,
    transient: float = 120.0,
    seed: int = 2016,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> SweepConfig:
    """``ss6`` with ``samples`` truth plants (the first nominal), each field +-half_width."""
    unc = {
        "samples": samples,
        "seed": seed,
        "include_nominal": True,
        **{f: half_width for f in ("inertia_rel", "damping_rel", "GM_rel", "fin_lift_rel")},
    }
    axes = {"uncertainty": unc}
    return _config("robustness", "ss6", controllers, duration, transient, axes, options)


def sizing_configs(
    controllers: Sequence[str | Variant],
    scales: Iterable[float] = FIN_SCALES,
    seeds: int = 3,
    duration: float = 1800.0,
    transient: float = 120.0,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[float, SweepConfig]:
    """One ``ss6`` campaign per fin-area scale (the model's and the truth's fins alike).

    The hull keeps its damping at the x1 split (the rule of
    :mod:`finroll.plant.fin_presets`): a bigger fin adds its own flow damping to the same hull.
    """
    out = {}
    for k in scales:
        cfg = _config(
            f"sizing-x{k:g}",
            "ss6",
            controllers,
            duration,
            transient,
            {"seeds": {"start": 1, "count": seeds}},
            options,
        )
        base = cfg.base.replace(
            overrides={
                "kp": preset(cfg.base.plant.preset).kp,
                **dict(cfg.base.plant.overrides),
                "fin_area": PAPER.fin_area * k,
            }
        )
        out[float(k)] = dataclasses.replace(cfg, base=base)
    return out


def aggregate(rows: Iterable[dict[str, Any]], by: Sequence[str]) -> list[dict[str, Any]]:
    """Mean, sample standard deviation and standard error of :data:`COLUMNS` over rows
    sharing ``by`` (``COL_mean``, ``COL_std``, ``COL_se`` = std / sqrt(n), ``COL_max``).

    Failed rows are counted (``failed``) and left out of the statistics.
    """
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in by)].append(row)
    out = []
    for key, members in groups.items():
        ok = [r for r in members if r.get("status") == "ok"]
        entry: dict[str, Any] = dict(zip(by, key, strict=True))
        entry["runs"], entry["failed"] = len(members), len(members) - len(ok)
        for col in COLUMNS:
            vals = np.array([as_float(r.get(col)) for r in ok], dtype=float)
            vals = vals[np.isfinite(vals)]
            entry[f"{col}_mean"] = float(vals.mean()) if vals.size else math.nan
            entry[f"{col}_std"] = float(vals.std(ddof=1)) if vals.size > 1 else math.nan
            entry[f"{col}_se"] = (
                entry[f"{col}_std"] / math.sqrt(vals.size) if vals.size else math.nan
            )
            entry[f"{col}_max"] = float(vals.max()) if vals.size else math.nan
        entry["bounded"] = (
            bool(ok)
            and len(ok) == len(members)
            and all(as_float(r.get("max_roll_deg")) < BOUNDED_ROLL_DEG for r in ok)
        )
        limit = NORDFORSK["merchant"].rms_roll_deg
        entry["nordforsk_pass"] = bool(entry["rms_roll_ss_deg_mean"] <= limit)
        out.append(entry)
    return out


def run_studies(
    out: str | Path,
    controllers: Sequence[str | Variant],
    *,
    seeds: int = 5,
    duration: float = 1800.0,
    samples: int = 12,
    scales: Iterable[float] = FIN_SCALES,
    studies: Sequence[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    estimator: str | None = None,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    run_cost: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """Run (or resume) the studies into ``out/<study>`` and return their aggregated tables.

    ``run_cost`` (controller -> measured time per simulated second, as ``finroll at-sea``
    probes it) makes every run its own work unit, started longest first, so that the slow
    controllers' runs spread over the workers and none is left last alone. ``estimator``
    names the estimator of every run (None: the scenarios' own, ``ideal``). ``options`` gives
    controller name -> options for every study (``--weights``, :func:`finroll.tuned.run_options`).
    ``tables["settings"]`` holds the run length, transient and record [s], the seeds and
    samples, and the passive ship's linearised roll mode (``roll_wn_rad_s``, ``roll_zeta``)
    that sets how long a record its statistics need (:mod:`finroll.studies.record`).

    A report swap of ``out`` that a kill interrupted is repaired first (the study folders are
    where they belong), and a folder the report could not replace (the current folder, one
    with other files) is refused before any run.
    """
    from finroll.variant_runs import controller_label

    out, scales = Path(out), tuple(scales)
    recover_folder(out)
    todo = list(studies or ("at-sea", "robustness", "sizing"))
    study_folders = ["at-sea", "robustness", *(f"sizing-x{k:g}" for k in scales)]
    check_folder(out, keep=[*study_folders, *campaign_folders(out)])  # before hours of runs
    kw: dict[str, Any] = {"workers": workers, "scheduler": scheduler, "progress": progress}
    if run_cost:
        kw.update(run_cost=run_cost, task_runs=1)
    configs = study_configs(
        controllers,
        todo,
        seeds=seeds,
        duration=duration,
        samples=samples,
        scales=scales,
        options=options,
    )
    configs = {k: [with_estimator(c, estimator) for c in cs] for k, cs in configs.items()}
    first = next(iter(configs.values()))[0]
    wn, zeta = first.base.resolve().problem.linear_continuous.roll_mode()
    tables: dict[str, Any] = {
        "settings": {
            "duration_s": duration,
            "transient_s": first.base.transient,
            "record_s": duration - first.base.transient,
            "seeds": seeds,
            "sizing_seeds": min(seeds, 3),
            "samples": samples,
            "roll_wn_rad_s": wn,
            "roll_zeta": zeta,
        }
    }
    if "at-sea" in configs:
        (cfg,) = configs["at-sea"]
        run_campaign(cfg, out / "at-sea", **kw)
        rows = read_results(out / "at-sea", cfg)
        tables["at-sea"] = aggregate(rows, ("sea_state", "Hs_m", "controller"))
        ref = controller_label(controllers[0]) if controllers else None
        tables["at-sea-paired"] = paired_rows(rows, ("sea_state",), ref)
    if "robustness" in configs:
        (cfg,) = configs["robustness"]
        run_campaign(cfg, out / "robustness", **kw)
        rows = read_results(out / "robustness", cfg)
        tables["robustness"] = aggregate(rows, ("controller",))
        tables["robustness-samples"] = rows
    if "sizing" in configs:
        sizing = []
        for k, cfg in zip(scales, configs["sizing"], strict=True):
            run_campaign(cfg, out / f"sizing-x{k:g}", **kw)
            for entry in aggregate(read_results(out / f"sizing-x{k:g}", cfg), ("controller",)):
                sizing.append({"fin_scale": k, **entry})
        tables["sizing"] = sizing
    return tables


def with_estimator(cfg: SweepConfig, estimator: str | None) -> SweepConfig:
    """``cfg`` with every run given ``estimator`` (its base scenario's ``[estimator] name``)."""
    if estimator is None:
        return cfg
    return dataclasses.replace(cfg, base=cfg.base.with_estimator(estimator))


def study_configs(
    controllers: Sequence[str | Variant],
    studies: Sequence[str] = ("at-sea", "robustness", "sizing"),
    *,
    seeds: int = 5,
    duration: float = 1800.0,
    samples: int = 12,
    scales: Iterable[float] = FIN_SCALES,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, list[SweepConfig]]:
    """The campaigns of each study asked for (sizing: one per fin scale, at most 3 seeds);
    ``options`` per controller name in every campaign."""
    out: dict[str, list[SweepConfig]] = {}
    if "at-sea" in studies:
        out["at-sea"] = [
            at_sea_config(controllers, seeds=seeds, duration=duration, options=options)
        ]
    if "robustness" in studies:
        out["robustness"] = [
            robustness_config(controllers, samples=samples, duration=duration, options=options)
        ]
    if "sizing" in studies:
        by_scale = sizing_configs(
            controllers, scales, seeds=min(seeds, 3), duration=duration, options=options
        )
        out["sizing"] = list(by_scale.values())
    return out


def campaign_folders(out: Path) -> list[str]:
    """Names of the campaign folders (a ``runs`` store inside) in ``out``."""
    return [e.name for e in out.iterdir() if (e / "runs").is_dir()] if out.is_dir() else []


def needed_scale(sizing: list[dict[str, Any]]) -> dict[str, float]:
    """Smallest fin scale at which each controller's mean RMS roll meets NORDFORSK (inf: none)."""
    best: dict[str, float] = {}
    for entry in sorted(sizing, key=lambda e: e["fin_scale"]):
        name = entry["controller"]
        best.setdefault(name, math.inf)
        if entry["nordforsk_pass"] and math.isinf(best[name]):
            best[name] = entry["fin_scale"]
    return best


def paired_rows(
    rows: Iterable[dict[str, Any]],
    by: Sequence[str],
    reference: str | None = None,
    key: str = "roll_reduction_pct",
) -> list[dict[str, Any]]:
    """Per group of ``by`` (e.g. the sea state) and controller: ``key`` minus the
    ``reference`` controller's (default: the first seen), paired over the seeds both ran ok
    (:func:`finroll.statistics.paired_difference`).

    Returns entries ``{**by, "controller", "reference", "mean", "se", "n", "verdict"}``.
    """
    from finroll.statistics import paired_difference

    groups: dict[tuple, dict[str, dict[int, float]]] = defaultdict(dict)
    for row in rows:
        value = as_float(row.get(key))
        if row.get("status") != "ok" or not math.isfinite(value):
            continue
        group = groups[tuple(row[k] for k in by)]
        group.setdefault(row["controller"], {})[int(row["seed"])] = value
    out = []
    for group_key, per in groups.items():
        ref = reference if reference in per else next(iter(per))
        for name in (n for n in per if n != ref):
            d = paired_difference(per[name], per[ref])
            out.append(
                {
                    **dict(zip(by, group_key, strict=True)),
                    "controller": name,
                    "reference": ref,
                    "mean": d.mean,
                    "se": d.se,
                    "n": d.n,
                    "verdict": d.verdict,
                }
            )
    return out
