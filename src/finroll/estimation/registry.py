"""Registry of named estimators, like the controllers': lazy builders, options, summaries.

:func:`make_estimator` builds the estimator a resolved scenario asks for (its resolved
``[estimator]``: :attr:`~finroll.scenario.ResolvedScenario.estimator`), or the one named, for
the controllers' model and the scenario's sensors and sea. :func:`estimator_choice` checks a
name and its options (what a scenario's ``[estimator]`` section does when it is read).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from finroll.errors import ParameterError, UnknownNameError
from finroll.estimation.options import EKFOptions, EstimatorOptions, KalmanOptions

if TYPE_CHECKING:
    from finroll.estimation.base import Estimator
    from finroll.scenario import ResolvedScenario

__all__ = [
    "ESTIMATORS",
    "PLANT_NAMES",
    "EstimatorChoice",
    "EstimatorEntry",
    "check_estimator_name",
    "check_estimator_plant",
    "estimator_choice",
    "make_estimator",
    "options_class_of",
]


@dataclass(frozen=True)
class EstimatorEntry:
    """A registered estimator: name, ``"module:function"`` builder, summary, options class.

    The builder is called as ``build(resolved, options)`` with a
    :class:`~finroll.scenario.ResolvedScenario` and an instance of ``options`` and returns an
    :class:`~finroll.estimation.base.Estimator`.
    """

    name: str
    builder: str
    summary: str
    options: type[EstimatorOptions] = field(default=EstimatorOptions)
    #: The plant families it works on (``"roll"``: the 1-DOF plant, ``"ship4"``: the
    #: container ship).
    plants: tuple[str, ...] = ("roll", "ship4")

    def load(self) -> Callable[[Any, Any], Estimator]:
        """Import and return the builder."""
        module, _, attr = self.builder.partition(":")
        return getattr(importlib.import_module(module), attr)


ESTIMATORS: dict[str, EstimatorEntry] = {
    e.name: e
    for e in (
        EstimatorEntry(
            "ideal",
            "finroll.estimation.build:build_ideal",
            "the true state, no wave estimate (every scenario's default; the sensors are "
            "recorded, not read)",
        ),
        EstimatorEntry(
            "kalman",
            "finroll.estimation.build:build_kalman",
            "steady-state Kalman filter on the linearisation augmented with a wave model "
            "(on the container ship: the lateral model and a wave model of its three loads)",
            KalmanOptions,
        ),
        EstimatorEntry(
            "ekf",
            "finroll.estimation.build:build_ekf",
            "extended Kalman filter on the CasADi model with the same wave model",
            EKFOptions,
            ("roll",),
        ),
    )
}


@dataclass(frozen=True)
class EstimatorChoice:
    """The estimator of a run: its registered name and its checked options.

    Attributes
    ----------
    name : str
    options : EstimatorOptions
        An instance of the estimator's options class, defaults filled in.
    """

    name: str
    options: EstimatorOptions

    def with_name(self, name: str) -> EstimatorChoice:
        """Estimator ``name`` with the options of this choice that it takes."""
        known = options_class_of(name).names()
        given = {k: v for k, v in self.options.to_dict().items() if k in known}
        return estimator_choice(name, given)


def check_estimator_name(name: str) -> str:
    """``name`` if registered, else ``UnknownNameError`` with a "did you mean"."""
    if name not in ESTIMATORS:
        raise UnknownNameError("estimator", name, ESTIMATORS)
    return name


#: The plant families by name, as ``finroll estimators`` prints them.
PLANT_NAMES = {"roll": "1-DOF roll plant", "ship4": "container ship"}


def check_estimator_plant(name: str, family: str, where: str = "estimator.name") -> None:
    """Refuse estimator ``name`` on a plant family it does not work on.

    Raises
    ------
    ScenarioError
        One line naming ``where`` and the estimators that work on that plant.
    """
    from finroll.errors import ScenarioError

    if family in ESTIMATORS[check_estimator_name(name)].plants:
        return
    works = ", ".join(n for n, e in ESTIMATORS.items() if family in e.plants)
    raise ScenarioError(
        f"{where} = {name!r} does not work on the {PLANT_NAMES.get(family, family)} "
        f"(there: {works})"
    )


def options_class_of(name: str) -> type[EstimatorOptions]:
    """The options class of the estimator ``name``."""
    return ESTIMATORS[check_estimator_name(name)].options


def estimator_choice(name: str, options: Mapping[str, Any] | None = None) -> EstimatorChoice:
    """Estimator ``name`` with ``options`` checked against its options class.

    Raises
    ------
    UnknownNameError
        For an unknown estimator, or an option it does not know ("did you mean").
    ParameterError
        For a value out of range, or any option of an estimator that takes none (naming the
        option and the estimators that take it).
    """
    cls = options_class_of(name)
    options = dict(options or {})
    if options and not cls.names():
        key = next(iter(options))
        takers = [n for n, e in ESTIMATORS.items() if key in e.options.names()]
        also = f"; {' and '.join(takers)} take {key!r}" if takers else ""
        allowed = f"left out (estimator {name!r} takes no options{also})"
        raise ParameterError(key, options[key], allowed)
    return EstimatorChoice(name, cls.parse(name, options))


def make_estimator(
    resolved: ResolvedScenario, name: str | None = None, **options: Any
) -> Estimator:
    """The estimator of ``resolved`` (its resolved ``[estimator]``), or the one ``name``d.

    A name other than the scenario's keeps the scenario's options that it takes
    (:meth:`EstimatorChoice.with_name`); ``options`` replace single options.
    """
    choice = resolved.estimator
    check_estimator_plant(name or choice.name, resolved.family, "estimator")
    if name is not None and name != choice.name:
        choice = choice.with_name(name)
    if options:
        choice = estimator_choice(choice.name, {**choice.options.to_dict(), **options})
    return ESTIMATORS[choice.name].load()(resolved, choice.options)
