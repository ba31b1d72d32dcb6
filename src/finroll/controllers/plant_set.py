"""The option group that names a parameter set, shared by the robust controllers.

``mpc-multistage``, ``mpc-tube`` and ``rmpc-sat`` are robust against a set of plants around
their model (:mod:`finroll.plant.uncertainty`). Their options inherit
:class:`PlantSetOptions` (``plants``, ``half_width``, ``samples``, ``seed``), each
redeclaring ``plants`` with its own default and doc, and build the plants with
:func:`plants_of`.
"""

from __future__ import annotations

from typing import Any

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

__all__ = ["PlantSetOptions", "plants_field", "plants_of"]


def plants_field(default: str, what: str) -> Any:
    """The ``plants`` field with a controller's default: "The parameter set {what}."."""
    return opt.choice(default, f"The parameter set {what}.", PARAMETER_SETS)


@opt.options_class
class PlantSetOptions(opt.Options):
    """The parameter-set options of a robust controller, declared once."""

    plants: str = plants_field("nominal", "the controller is robust against")
    half_width: float = opt.real(
        DEFAULT_HALF_WIDTH,
        "Half width of the parameter box: inertia, damping, GM and fin lift each +- this.",
        within=Interval(0.0, MAX_CHANGE),
    )
    samples: int = opt.integer(
        8, "Random plants besides the nominal (plants = 'samples').", within=Interval(1)
    )
    seed: int = opt.integer(
        22, "Seed of the random plants (plants = 'samples').", within=Interval(0)
    )


def plants_of(
    params: ShipParams, options: PlantSetOptions
) -> tuple[tuple[dict[str, float], ...], tuple[ShipParams, ...]]:
    """The plant changes of the options' set and the perturbed models (the nominal first)."""
    o = options
    changes = parameter_set(o.plants, o.half_width, samples=o.samples, seed=o.seed)
    return changes, tuple(perturbed(params, c) for c in changes)
