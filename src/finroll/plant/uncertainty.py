"""The plant parameter set the robust controllers design for: inertia, damping, GM, fin lift.

The robustness study (:func:`finroll.studies.at_sea.robustness_config`) changes the truth
plant's inertia, hull damping, metacentric height and fin lift slope each by up to
``+-half_width`` (0.2) relative to the controller's model. A *plant change* is a mapping of
the four relative changes of :data:`FIELDS` (the names of the scenario's ``[truth]`` table);
:func:`perturbed` applies one to :class:`~finroll.plant.params.ShipParams` by the same rule as
the scenario's truth plant (``inertia``, ``kp`` and ``kpp``, ``c1`` and ``lift_slope`` scaled
by ``1 + rel``; :meth:`finroll.scenario.Scenario.truth_params`).

:func:`parameter_set` names the sets a controller can be asked to be robust against:

``"nominal"``
    The model alone (1 plant).
``"extremes"``
    The nominal and two corners of the box (3 plants): the lowest and the highest roll
    natural frequency (``inertia`` up and ``GM`` down, and the reverse: the natural frequency
    ``sqrt(GM Delta / I)`` moves by -18 % and +22 % at 0.2), both with the damping and the fin
    lift at their low ends, the side where the roll, its rate and so the flow angle at the fin
    are largest. At resonance the frequency is what a wrong model gets most wrong (the
    phase of the roll against the fin).
``"corners"``
    The nominal and the 16 corners of the box (17 plants).
``"samples"``
    The nominal and ``samples`` plants drawn uniformly from the box with ``seed`` (by default
    not the robustness study's seed 2016, so a controller is not designed on the truth plants
    it is judged on).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping

import numpy as np

from finroll import validate
from finroll.errors import ParameterError
from finroll.plant.params import ShipParams
from finroll.validate import Interval

__all__ = [
    "DEFAULT_HALF_WIDTH",
    "FIELDS",
    "PARAMETER_SETS",
    "PlantChange",
    "parameter_set",
    "perturbed",
]

#: The relative changes a plant change holds, in this order (the scenario's ``[truth]`` names).
FIELDS = ("inertia_rel", "damping_rel", "GM_rel", "fin_lift_rel")
#: The named parameter sets of :func:`parameter_set`.
PARAMETER_SETS = ("nominal", "extremes", "corners", "samples")
#: Half width of the box, the robustness study's [-].
DEFAULT_HALF_WIDTH = 0.2
#: Largest relative change of one field (the scenario's ``[truth]`` limit) [-].
MAX_CHANGE = 0.5

PlantChange = Mapping[str, float]


def perturbed(params: ShipParams, change: PlantChange) -> ShipParams:
    """``params`` with a plant change applied (the truth plant's rule, module docstring).

    Parameters
    ----------
    params : ShipParams
        The nominal model.
    change : mapping of str to float
        Relative changes [-] of some of :data:`FIELDS` (missing ones are 0), each in
        [-0.5, 0.5].
    """
    unknown = set(change) - set(FIELDS)
    if unknown:
        raise ParameterError("plant change", sorted(unknown), f"names among {FIELDS}")
    rel = {
        f: validate.real(f, change.get(f, 0.0), Interval(-MAX_CHANGE, MAX_CHANGE)) for f in FIELDS
    }
    return params.replace(
        inertia=params.inertia * (1 + rel["inertia_rel"]),
        kp=params.kp * (1 + rel["damping_rel"]),
        kpp=params.kpp * (1 + rel["damping_rel"]),
        c1=params.c1 * (1 + rel["GM_rel"]),
        lift_slope=params.lift_slope * (1 + rel["fin_lift_rel"]),
    )


def _change(values: tuple[float, ...] | np.ndarray) -> dict[str, float]:
    return {f: float(v) for f, v in zip(FIELDS, values, strict=True)}


def parameter_set(
    kind: str,
    half_width: float = DEFAULT_HALF_WIDTH,
    *,
    samples: int = 8,
    seed: int = 22,
) -> tuple[dict[str, float], ...]:
    """The plant changes of a named set; the nominal (all zero) is always the first.

    Identical plants (every set at ``half_width = 0``) are given once.

    Parameters
    ----------
    kind : {"nominal", "extremes", "corners", "samples"}
        See the module docstring.
    half_width : float
        Half width of the box [-], in [0, 0.5].
    samples : int
        Number of random plants besides the nominal (``"samples"`` only), >= 1.
    seed : int
        Seed of ``numpy.random.default_rng([seed, i])`` for sample ``i`` (``"samples"``).
    """
    kind = validate.choice("kind", kind, PARAMETER_SETS)
    h = validate.real("half_width", half_width, Interval(0.0, MAX_CHANGE))
    unique: dict[tuple[float, ...], dict[str, float]] = {}
    for change in _changes(kind, h, samples, seed):
        unique.setdefault(tuple(change.values()), change)
    return tuple(unique.values())


def _changes(kind: str, h: float, samples: int, seed: int) -> tuple[dict[str, float], ...]:
    nominal = _change((0.0, 0.0, 0.0, 0.0))
    if kind == "nominal":
        return (nominal,)
    if kind == "extremes":
        low_frequency = _change((h, -h, -h, -h))  # inertia up, GM down: slowest roll
        high_frequency = _change((-h, -h, h, -h))  # inertia down, GM up: fastest roll
        return (nominal, low_frequency, high_frequency)
    if kind == "corners":
        return (nominal, *(_change(s) for s in itertools.product((-h, h), repeat=len(FIELDS))))
    n = validate.integer("samples", samples, Interval(1))
    draws = [np.random.default_rng([seed, i]).uniform(-h, h, len(FIELDS)) for i in range(1, n + 1)]
    return (nominal, *(_change(d) for d in draws))
