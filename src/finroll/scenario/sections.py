"""The sections of a scenario file, one frozen dataclass each, SI inside.

``[plant]`` (the controller's model), ``[initial]`` (the true initial state), ``[sea]`` (the
waves), ``[truth]`` (how the truth plant differs), ``[noise]`` (measurement noise) and
``[controller]`` (what a controller may know). Each field is declared with a helper of
:mod:`finroll.fields` carrying its file key, unit, range and doc; :class:`finroll.scenario.Scenario`
holds one of each. The choices and ranges the plant has are the plant's
(:data:`~finroll.plant.waves.SPECTRA`, :data:`~finroll.plant.waves.MOMENT_MODELS`,
:data:`~finroll.plant.waves.GAMMA_RANGE`, ...). :class:`SeaSpec`, the one description of a
sea, lives in :mod:`finroll.scenario.sea_spec` (re-exported here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from finroll import fields as fl
from finroll.errors import ScenarioError
from finroll.plant.params import PRESETS
from finroll.plant.son_nomoto.params import SHIP_PRESETS
from finroll.scenario.schema import check_type, validate_section
from finroll.scenario.sea_spec import SEA_TYPES, SeaSpec, build_sea
from finroll.scenario.sensing import EstimatorSpec, SensorSpec
from finroll.validate import Interval

__all__ = [
    "COMMAND_DELAYS",
    "OPTIONAL_SECTIONS",
    "SEA_TYPES",
    "SECTIONS",
    "AccessSpec",
    "EstimatorSpec",
    "InitialSpec",
    "NoiseSpec",
    "PlantSpec",
    "SeaSpec",
    "SensorSpec",
    "TruthSpec",
    "build_sea",
]

#: When a command acts (``controller.command_delay``).
COMMAND_DELAYS = ("none", "one-sample", "measured")

_ANGLE, _REL, _STD = Interval(-90.0, 90.0), Interval(-0.5, 0.5), Interval(0.0, 10.0)
_SEED = Interval(0.0)
#: The named weight sets (:data:`finroll.controllers.weights.WEIGHT_SETS`; not imported from
#: there, so that reading a scenario does not import the controllers and CasADi).
WEIGHT_SETS = ("paper", "bryson")


@dataclass(frozen=True)
class PlantSpec:
    """``[plant]``: the controller's model.

    Attributes
    ----------
    preset : str
        :func:`finroll.plant.params.preset` name, or a container-ship preset of
        :data:`finroll.plant.son_nomoto.SHIP_PRESETS` (the 4-DOF plant family,
        :mod:`finroll.scenario.ship`).
    speed : float or None
        Ship speed [m/s] replacing the preset's (file ``speed_kn``); None keeps the preset's.
        On the container ship: the straight-running speed, set by the shaft speed it needs
        (None: 70 rpm).
    overrides : tuple of (str, value)
        :class:`~finroll.plant.params.ShipParams` fields, SI, sorted by name (file table
        ``overrides``; a mapping is accepted and normalised). Validated by ``ShipParams``.
    """

    preset: str = fl.choice(
        "paper-consistent",
        "The controller's model preset (a son-nomoto* preset: the 4-DOF container ship).",
        (*PRESETS, *SHIP_PRESETS),
        key="preset",
    )
    speed: float | None = fl.real(
        None,
        "Ship speed replacing the preset's; none keeps it.",
        unit="kn",
        within=Interval(0.0, 60.0, lo_open=True),
        optional=True,
        key="speed_kn",
    )
    overrides: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        validate_section(self, "plant")
        items = dict(self.overrides).items()
        for name, value in items:
            path = f"plant.overrides.{name}"
            if name in ("speed", "name"):
                raise ScenarioError(f"{path}: not an override (use plant.speed_kn or name)")
            if not isinstance(value, str):
                check_type(path, value, float)
        object.__setattr__(self, "overrides", tuple(sorted(items)))


@dataclass(frozen=True)
class InitialSpec:
    """``[initial]``: true initial state ``[phi, p, alpha_m]`` [rad, rad/s, rad]."""

    roll0: float = fl.real(0.0, "True initial roll.", unit="deg", within=_ANGLE, key="roll0_deg")
    rate0: float = fl.real(
        0.0, "True initial roll rate.", unit="deg/s", within=_ANGLE, key="rate0_deg_s"
    )
    fin0: float = fl.real(0.0, "True initial fin angle.", unit="deg", within=_ANGLE, key="fin0_deg")

    def __post_init__(self) -> None:
        validate_section(self, "initial")


@dataclass(frozen=True)
class TruthSpec:
    """``[truth]``: relative changes of the truth plant against the controller's model [-].

    The truth value is ``(1 + rel)`` times the model's: ``inertia_rel`` scales ``inertia``,
    ``damping_rel`` scales ``kp`` and ``kpp``, ``GM_rel`` scales ``c1`` (``c3``, ``c5`` kept),
    ``fin_lift_rel`` scales ``lift_slope``. Each in [-0.5, 0.5].
    """

    inertia_rel: float = fl.real(0.0, "Scales inertia.", within=_REL, key="inertia_rel")
    damping_rel: float = fl.real(0.0, "Scales kp and kpp.", within=_REL, key="damping_rel")
    GM_rel: float = fl.real(0.0, "Scales c1 (c3, c5 kept).", within=_REL, key="GM_rel")
    fin_lift_rel: float = fl.real(0.0, "Scales lift_slope.", within=_REL, key="fin_lift_rel")

    def __post_init__(self) -> None:
        validate_section(self, "truth")


@dataclass(frozen=True)
class NoiseSpec:
    """``[noise]``: Gaussian noise on the measured phi [rad] and p [rad/s], seeded.

    ``noise_seed`` (file key ``seed``) is named apart from the sea's ``seed``, so that
    :meth:`Scenario.replace` can take either by name.
    """

    roll_std: float = fl.real(
        0.0, "Roll noise standard deviation.", unit="deg", within=_STD, key="roll_std_deg"
    )
    rate_std: float = fl.real(
        0.0, "Rate noise standard deviation.", unit="deg/s", within=_STD, key="rate_std_deg_s"
    )
    noise_seed: int = fl.integer(0, "Seed of the noise.", within=_SEED, key="seed")

    def __post_init__(self) -> None:
        validate_section(self, "noise")


@dataclass(frozen=True)
class AccessSpec:
    """``[controller]``: what a controller may know beyond its model, its weights, and when its
    command acts.

    Attributes
    ----------
    preview : bool
        Grant the wave moment preview (file ``preview``).
    weights : {"paper", "bryson"} or None
        Weight set of every optimal controller run on the scenario (file ``weights``; see
        :mod:`finroll.controllers.weights`) unless the run's own options set one; None: each
        controller's default (Bryson's). The ``paper`` scenarios set ``"paper"``.
    command_delay : {"none", "one-sample", "measured"}
        When a command reaches the fin: at its sample (``"none"``, the paper's), one sample
        late, or after the measured wall time of the estimator and the controller (a
        deadline miss, longer than ``Ts``, holds the old command for the whole sample).
    """

    preview: bool = fl.flag(False, "Grant the wave moment preview.", key="preview")
    weights: str | None = fl.choice(
        None,
        "Default weight set of the optimal controllers; none: 'bryson'.",
        WEIGHT_SETS,
        optional=True,
        key="weights",
    )
    command_delay: str = fl.choice(
        "none",
        "When a command reaches the fin.",
        COMMAND_DELAYS,
        key="command_delay",
        emit_default=False,
    )

    def __post_init__(self) -> None:
        validate_section(self, "controller")


#: Section name -> its dataclass.
SECTIONS: dict[str, type] = {
    "plant": PlantSpec,
    "initial": InitialSpec,
    "sea": SeaSpec,
    "truth": TruthSpec,
    "noise": NoiseSpec,
    "controller": AccessSpec,
    "estimator": EstimatorSpec,
    "sensors": SensorSpec,
}
#: Sections a scenario may leave out entirely (``Scenario.sensors`` is then None: perfect
#: measurement) or that :meth:`Scenario.to_dict` omits while they hold their defaults.
OPTIONAL_SECTIONS = ("estimator", "sensors")
