"""The options that name a parameter set, shared by the robust controllers, and its plants.

``mpc-multistage``, ``mpc-tube`` and ``rmpc-sat`` are robust against a set of plants around
their model (:mod:`finroll.plant.uncertainty`): each declares the fields of
:func:`plant_set_options` (``plants``, ``half_width``, ``samples``, ``seed``) and builds the
plants with :func:`plants_of`.
"""

from __future__ import annotations

from typing import Any, Protocol

from finroll.controllers import options as opt
from finroll.plant.params import ShipParams
from finroll.plant.uncertainty import (
    DEFAULT_HALF_WIDTH,
    MAX_CHANGE,
    PARAMETER_SETS,
    parameter_set,
    perturbed,
)
from finroll.validate import Interval

__all__ = ["PlantSetOptions", "plant_set_options", "plants_of"]


class PlantSetOptions(Protocol):
    """What :func:`plants_of` reads from a controller's options (read-only attributes)."""

    @property
    def plants(self) -> str: ...
    @property
    def half_width(self) -> float: ...
    @property
    def samples(self) -> int: ...
    @property
    def seed(self) -> int: ...


def plant_set_options(default: str, what: str) -> dict[str, Any]:
    """The four option fields (new field objects per call: one set per options class).

    Parameters
    ----------
    default : str
        The default set (one of :data:`~finroll.plant.uncertainty.PARAMETER_SETS`).
    what : str
        What the set is for, completing "The parameter set ...".
    """
    return {
        "plants": opt.choice(default, f"The parameter set {what}.", PARAMETER_SETS),
        "half_width": opt.real(
            DEFAULT_HALF_WIDTH,
            "Half width of the parameter box: inertia, damping, GM and fin lift each +- this.",
            within=Interval(0.0, MAX_CHANGE),
        ),
        "samples": opt.integer(
            8, "Random plants besides the nominal (plants = 'samples').", within=Interval(1)
        ),
        "seed": opt.integer(
            22, "Seed of the random plants (plants = 'samples').", within=Interval(0)
        ),
    }


def plants_of(
    params: ShipParams, options: PlantSetOptions
) -> tuple[tuple[dict[str, float], ...], tuple[ShipParams, ...]]:
    """The plant changes of the options' set and the perturbed models (the nominal first)."""
    o = options
    changes = parameter_set(o.plants, o.half_width, samples=o.samples, seed=o.seed)
    return changes, tuple(perturbed(params, c) for c in changes)
