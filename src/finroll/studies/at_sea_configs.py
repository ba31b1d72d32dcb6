"""The campaigns of ``finroll at-sea`` on the 1-DOF plant: what each study runs.

:func:`at_sea_config` (irregular beam seas ``ss4``-``ss7``, seeds), :func:`robustness_config`
(``ss6`` with the truth plant sampled around the nominal one), :func:`sizing_configs` (``ss6``
per fin-area scale) and :func:`study_configs` (those the studies asked for), each a
:class:`~finroll.sweep.SweepConfig` of the sweep engine; :func:`with_estimator` gives every
run of a campaign an estimator. :mod:`finroll.studies.at_sea` runs them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from finroll.plant.params import PAPER, preset
from finroll.sweep import SweepConfig, sweep_config_from_dict

if TYPE_CHECKING:
    from finroll.variants import Variant

__all__ = [
    "FIN_SCALES",
    "at_sea_config",
    "campaign_config",
    "robustness_config",
    "sizing_configs",
    "study_configs",
    "with_estimator",
]

#: Fin area scales of the sizing study [-].
FIN_SCALES = (1.0, 2.0, 4.0, 8.0)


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


def campaign_config(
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
    return campaign_config("at-sea", "ss6", controllers, duration, transient, axes, options)


def robustness_config(
    controllers: Sequence[str | Variant],
    samples: int = 12,
    half_width: float = 0.2,
    duration: float = 1800.0,
    transient: float = 120.0,
    seed: int = 2016,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    base: str = "ss6",
) -> SweepConfig:
    """``base`` with ``samples`` truth plants (the first nominal), each field +-half_width."""
    unc = {
        "samples": samples,
        "seed": seed,
        "include_nominal": True,
        **{f: half_width for f in ("inertia_rel", "damping_rel", "GM_rel", "fin_lift_rel")},
    }
    axes = {"uncertainty": unc}
    return campaign_config("robustness", base, controllers, duration, transient, axes, options)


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
        cfg = campaign_config(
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
