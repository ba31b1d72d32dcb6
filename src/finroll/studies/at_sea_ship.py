"""The campaigns of ``finroll at-sea --plant son-nomoto``: the container ship at sea.

The same three studies as on the 1-DOF plant (:mod:`finroll.studies.at_sea_configs`), on the
Son & Nomoto container ship with the RRD rudder and fins (``son-nomoto-fins``, 70 rpm):

``at-sea``
    The shipped seas ``sn-ss5``-``sn-ss7``, beam and quartering (the headings of the
    shipped ``sn-ss6-beam`` and ``sn-ss6-quartering``: 90 and 45 deg), ``seeds`` wave seeds
    each. Roll reduction is against the heading autopilot ``heading-pid`` on the same waves
    (the ship's reference, :data:`finroll.scenario.ship.REFERENCE`); the tables add the RMS
    heading error, the rudder's RMS angle and rate and its time at the limits, and the speed
    loss (:data:`~finroll.studies.at_sea_tables.SHIP_COLUMNS`). The motion sickness
    incidence is at the deck edge, half the Son & Nomoto breadth (25.4 m) off the centreline.
``robustness``
    ``sn-ss6-beam`` with the truth ship's roll inertia, roll damping, GM and fin lift each
    changed by up to +-20 % (:func:`finroll.scenario.ship.ship_truth`), the controllers
    keeping the nominal model.
``sizing``
    ``sn-ss6-beam`` with the fin area scaled 1x to 8x from the preset's sized area
    (:func:`finroll.plant.son_nomoto.fins.sized_fin_area`: 2.30 m^2), the model's and the
    truth's alike: the smallest scale at which each formulation meets NORDFORSK.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from finroll.studies.at_sea_configs import FIN_SCALES, campaign_config, robustness_config
from finroll.sweep import SweepConfig

if TYPE_CHECKING:
    from finroll.variants import Variant

__all__ = [
    "SHIP_BASE",
    "SHIP_HEADINGS",
    "SHIP_SEA_STATES",
    "ship_at_sea_config",
    "ship_headings_deg",
    "ship_robustness_config",
    "ship_sizing_configs",
    "ship_study_configs",
]

#: The base scenario of every ship campaign (its sea state and heading replaced by the axes).
SHIP_BASE = "sn-ss6-beam"
#: The sea states of the ship's at-sea study (the shipped ``sn-ss5``..``sn-ss7`` scenarios).
SHIP_SEA_STATES = (5, 6, 7)
#: The wave headings of the study: the shipped scenarios whose heading each takes.
SHIP_HEADINGS = ("sn-ss6-beam", "sn-ss6-quartering")


def ship_headings_deg() -> list[float]:
    """The wave headings [deg] of :data:`SHIP_HEADINGS`, read from the shipped scenarios."""
    from finroll.scenario import load_scenario

    return [float(f"{math.degrees(load_scenario(n).sea.heading):.12g}") for n in SHIP_HEADINGS]


def ship_at_sea_config(
    controllers: Sequence[str | Variant],
    sea_states: Sequence[int] = SHIP_SEA_STATES,
    seeds: int = 5,
    duration: float = 1800.0,
    transient: float = 120.0,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> SweepConfig:
    """``sn-ss5``-``sn-ss7`` beam and quartering, ``seeds`` wave seeds each (1..seeds)."""
    axes = {
        "sea_states": list(sea_states),
        "headings_deg": ship_headings_deg(),
        "seeds": {"start": 1, "count": seeds},
    }
    return campaign_config("at-sea", SHIP_BASE, controllers, duration, transient, axes, options)


def ship_robustness_config(
    controllers: Sequence[str | Variant],
    samples: int = 12,
    half_width: float = 0.2,
    duration: float = 1800.0,
    transient: float = 120.0,
    seed: int = 2016,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> SweepConfig:
    """``sn-ss6-beam`` with ``samples`` truth ships (the first nominal), each field +-half_width
    (the 1-DOF :func:`~finroll.studies.at_sea_configs.robustness_config` on the ship's base)."""
    return robustness_config(
        controllers, samples, half_width, duration, transient, seed, options, base=SHIP_BASE
    )


def ship_sizing_configs(
    controllers: Sequence[str | Variant],
    scales: Iterable[float] = FIN_SCALES,
    seeds: int = 3,
    duration: float = 1800.0,
    transient: float = 120.0,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[float, SweepConfig]:
    """One ``sn-ss6-beam`` campaign per fin-area scale of the preset's sized fins."""
    from finroll.plant.son_nomoto.params import ship_preset

    out = {}
    for k in scales:
        cfg = campaign_config(
            f"sizing-x{k:g}",
            SHIP_BASE,
            controllers,
            duration,
            transient,
            {"seeds": {"start": 1, "count": seeds}},
            options,
        )
        plant = cfg.base.plant
        area = ship_preset(plant.preset, **dict(plant.overrides)).fin_area
        base = cfg.base.replace(overrides={**dict(plant.overrides), "fin_area": area * k})
        out[float(k)] = dataclasses.replace(cfg, base=base)
    return out


def ship_study_configs(
    controllers: Sequence[str | Variant],
    studies: Sequence[str] = ("at-sea", "robustness", "sizing"),
    *,
    seeds: int = 5,
    duration: float = 1800.0,
    samples: int = 12,
    scales: Iterable[float] = FIN_SCALES,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, list[SweepConfig]]:
    """The ship's campaigns of each study asked for (sizing: one per scale, at most 3 seeds)."""
    out: dict[str, list[SweepConfig]] = {}
    kw: dict[str, Any] = {"duration": duration, "options": options}
    if "at-sea" in studies:
        out["at-sea"] = [ship_at_sea_config(controllers, seeds=seeds, **kw)]
    if "robustness" in studies:
        out["robustness"] = [ship_robustness_config(controllers, samples=samples, **kw)]
    if "sizing" in studies:
        by_scale = ship_sizing_configs(controllers, scales, seeds=min(seeds, 3), **kw)
        out["sizing"] = list(by_scale.values())
    return out
