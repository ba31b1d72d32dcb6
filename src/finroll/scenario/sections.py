"""The sections of a scenario file, one frozen dataclass each, SI inside.

``[plant]`` (the controller's model), ``[initial]`` (the true initial state), ``[sea]`` (the
waves), ``[truth]`` (how the truth plant differs), ``[noise]`` (measurement noise) and
``[controller]`` (what a controller may know). Each field is declared with a helper of
:mod:`finroll.fields` carrying its file key, unit, range and doc; :class:`finroll.scenario.Scenario`
holds one of each. The choices and ranges the plant has are the plant's
(:data:`~finroll.plant.waves.SPECTRA`, :data:`~finroll.plant.waves.MOMENT_MODELS`,
:data:`~finroll.plant.waves.GAMMA_RANGE`, ...). :class:`SeaSpec` is the one description of a
sea: :meth:`SeaSpec.build` makes its realisation
(:class:`~finroll.plant.waves.RegularWave`, :class:`~finroll.plant.waves.IrregularSea`), and
it answers what callers ask of the description (:attr:`SeaSpec.calm`,
:attr:`SeaSpec.irregular`) so that they do not compare ``type`` strings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from finroll import fields as fl
from finroll.errors import ParameterError, ScenarioError
from finroll.plant.params import PRESETS
from finroll.plant.sea_states import sea_state
from finroll.plant.waves import (
    GAMMA_RANGE,
    MOMENT_MODELS,
    SLOPE_RANGE,
    SPECTRA,
    IrregularSea,
    RegularWave,
)
from finroll.scenario.schema import check_type, validate_section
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

#: The sea types of a scenario: calm water, the paper's regular wave, an irregular sea.
SEA_TYPES = ("none", "regular", "spectrum")
#: When a command acts (``controller.command_delay``).
COMMAND_DELAYS = ("none", "one-sample", "measured")

_REG, _SPEC, _BOTH = ("regular",), ("spectrum",), ("regular", "spectrum")
_ANGLE, _REL, _STD = Interval(-90.0, 90.0), Interval(-0.5, 0.5), Interval(0.0, 10.0)
_SEED, _BAND = Interval(0.0), Interval(0.0, 10.0, lo_open=True)
#: The named weight sets (:data:`finroll.controllers.weights.WEIGHT_SETS`; not imported from
#: there, so that reading a scenario does not import the controllers and CasADi).
WEIGHT_SETS = ("paper", "bryson")


@dataclass(frozen=True)
class PlantSpec:
    """``[plant]``: the controller's model.

    Attributes
    ----------
    preset : {"paper-printed", "paper-consistent"}
        :func:`finroll.plant.params.preset` name.
    speed : float or None
        Ship speed [m/s] replacing the preset's (file ``speed_kn``); None keeps the preset's.
    overrides : tuple of (str, value)
        :class:`~finroll.plant.params.ShipParams` fields, SI, sorted by name (file table
        ``overrides``; a mapping is accepted and normalised). Validated by ``ShipParams``.
    """

    preset: str = fl.choice(
        "paper-consistent", "The controller's model preset.", tuple(PRESETS), key="preset"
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
class SeaSpec:
    """``[sea]``: the waves, SI. Files may only use the keys of their ``type``.

    Attributes
    ----------
    type : {"none", "regular", "spectrum"}
    period, slope_amplitude : float
        Regular wave: period [s] (``omega = 2 pi / period``), slope amplitude alpha_max [rad].
    heading : float
        Wave heading [rad] (file: degrees): pi/2 beam sea, pi head sea, 0 following sea.
    moment_model : {"paper", "froude-krylov"} or None
        None: ``"paper"`` (eq. 12) for a regular wave, ``"froude-krylov"`` for a spectrum.
    spectrum, Hs, Tp, gamma, sea_state : str, float, float, float, int
        Irregular sea: a key of :data:`~finroll.plant.waves.SPECTRA`; Hs [m] and Tp [s] (None:
        from ``sea_state``); JONSWAP gamma [-]; WMO code 4-7 (Bales 1983 mean Hs, most probable
        Tp).
    seed, n_components, omega_min, omega_max : int, int, float, float
        Synthesis seed, number of components, frequency band [rad/s].
    """

    type: str = fl.choice(
        "none", "Calm water, a regular wave or a spectrum.", SEA_TYPES, key="type"
    )
    period: float = fl.real(
        15.0,
        "Regular wave period.",
        unit="s",
        within=Interval(0.0, 100.0, lo_open=True),
        key="period_s",
        seas=_REG,
    )
    slope_amplitude: float = fl.real(
        0.10,
        "Regular wave slope amplitude alpha_max.",
        unit="rad",
        within=SLOPE_RANGE,
        key="slope_amplitude_rad",
        seas=_REG,
    )
    heading: float = fl.real(
        math.pi / 2,
        "Wave heading: 90 beam sea, 180 head sea, 0 following sea.",
        unit="deg",
        within=Interval(-360.0, 360.0),
        key="heading_deg",
        seas=_BOTH,
    )
    moment_model: str | None = fl.choice(
        None,
        "Roll moment model; none: 'paper' on a regular wave, 'froude-krylov' on a spectrum.",
        MOMENT_MODELS,
        optional=True,
        key="moment_model",
        seas=_BOTH,
    )
    spectrum: str = fl.choice(
        "jonswap", "The wave spectrum.", tuple(SPECTRA), key="spectrum", seas=_SPEC
    )
    Hs: float | None = fl.real(
        None,
        "Significant wave height; none: from sea_state.",
        unit="m",
        within=Interval(0.0, 20.0),
        optional=True,
        key="Hs_m",
        seas=_SPEC,
    )
    Tp: float | None = fl.real(
        None,
        "Peak period; none: from sea_state.",
        unit="s",
        within=Interval(0.0, 30.0, lo_open=True),
        optional=True,
        key="Tp_s",
        seas=_SPEC,
    )
    gamma: float = fl.real(
        3.3, "JONSWAP peak enhancement.", within=GAMMA_RANGE, key="gamma", seas=_SPEC
    )
    sea_state: int | None = fl.integer(
        None,
        "WMO sea state code (Bales 1983 mean Hs, most probable Tp).",
        within=Interval(4, 7),
        optional=True,
        key="sea_state",
        seas=_SPEC,
    )
    seed: int = fl.integer(0, "Synthesis seed.", within=_SEED, key="seed", seas=_SPEC)
    n_components: int = fl.integer(
        200,
        "Number of synthesised components.",
        within=Interval(100, 10000),
        key="n_components",
        seas=_SPEC,
    )
    omega_min: float = fl.real(
        0.2,
        "Bottom of the synthesised band.",
        unit="rad/s",
        within=_BAND,
        key="omega_min_rad_s",
        seas=_SPEC,
    )
    omega_max: float = fl.real(
        3.0,
        "Top of the synthesised band.",
        unit="rad/s",
        within=_BAND,
        key="omega_max_rad_s",
        seas=_SPEC,
    )

    def __post_init__(self) -> None:
        validate_section(self, "sea")
        if self.irregular and self.omega_min >= self.omega_max:
            raise ScenarioError(
                f"sea.omega_max_rad_s = {self.omega_max!r} must exceed sea.omega_min_rad_s"
            )
        for name in ("Hs_m", "Tp_s"):
            if self.irregular and getattr(self, name[:2]) is None and not self.sea_state:
                raise ScenarioError(f"sea.{name}: required for a spectrum (or give sea.sea_state)")

    @property
    def significant_height(self) -> float:
        """Hs [m]: ``Hs`` if given, else the mean Hs of ``sea_state``."""
        return self.Hs if self.Hs is not None else sea_state(self.sea_state).Hs

    @property
    def peak_period(self) -> float:
        """Tp [s]: ``Tp`` if given, else the most probable Tp of ``sea_state``."""
        return self.Tp if self.Tp is not None else sea_state(self.sea_state).Tp

    @property
    def calm(self) -> bool:
        """True for calm water (``type = "none"``)."""
        return self.type == "none"

    @property
    def irregular(self) -> bool:
        """True for an irregular sea (``type = "spectrum"``): it has a seed, Hs and a sea state."""
        return self.type == "spectrum"

    @property
    def resolved_moment_model(self) -> str:
        """The roll moment model used: ``moment_model`` or the type's default."""
        if self.moment_model is not None:
            return self.moment_model
        return "paper" if self.type == "regular" else "froude-krylov"

    def build(self, speed: float) -> RegularWave | IrregularSea | None:
        """The waves this section describes, for a ship at ``speed`` [m/s]; None when calm.

        Raises
        ------
        ParameterError
            For a wave parameter out of the plant's range.
        """
        kw: dict[str, Any] = {  # mixed values for the wave's keywords
            "heading": self.heading,
            "speed": speed,
            "moment_model": self.resolved_moment_model,
        }
        if self.calm:
            return None
        if not self.irregular:
            return RegularWave(2.0 * math.pi / self.period, self.slope_amplitude, **kw)
        return IrregularSea(
            self.significant_height,
            self.peak_period,
            spectrum=self.spectrum,
            gamma=self.gamma,
            seed=self.seed,
            n_components=self.n_components,
            omega_min=self.omega_min,
            omega_max=self.omega_max,
            **kw,
        )


def build_sea(sea: SeaSpec, speed: float) -> RegularWave | IrregularSea | None:
    """``sea.build(speed)``: the waves of a ``[sea]`` section for a ship at ``speed`` [m/s]."""
    if not isinstance(sea, SeaSpec):
        raise ParameterError("sea", sea, "a SeaSpec (a scenario's [sea] section)")
    return sea.build(speed)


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
