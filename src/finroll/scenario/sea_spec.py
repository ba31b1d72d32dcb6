"""The ``[sea]`` section of a scenario: the one description of a sea, and its realisation.

:class:`SeaSpec` holds the keys of its ``type`` (SI inside), builds the waves it describes for
the 1-DOF plant (:meth:`SeaSpec.build`: :class:`~finroll.plant.waves.RegularWave`,
:class:`~finroll.plant.waves.IrregularSea`) and answers what callers ask of the description
(:attr:`SeaSpec.calm`, :attr:`SeaSpec.irregular`) so that they do not compare ``type``
strings. The ``"narrowband"`` type is the filtered-white-noise roll moment of the classic
rudder-roll damping example (:class:`~finroll.plant.son_nomoto.waves.NarrowbandRollSea`), a sea
of the container ship only (:func:`finroll.scenario.ship.build_ship_sea` builds the ship's
seas).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from finroll import fields as fl
from finroll.errors import ParameterError, ScenarioError
from finroll.plant.sea_states import sea_state
from finroll.plant.waves import (
    GAMMA_RANGE,
    MOMENT_MODELS,
    SLOPE_RANGE,
    SPECTRA,
    IrregularSea,
    RegularWave,
)
from finroll.scenario.schema import validate_section
from finroll.validate import Interval

__all__ = ["SEA_TYPES", "SeaSpec", "build_sea"]

#: The sea types of a scenario: calm water, the paper's regular wave, an irregular sea, and
#: the narrowband roll moment of the rudder-roll damping example (container ship only).
SEA_TYPES = ("none", "regular", "spectrum", "narrowband")

_REG, _SPEC, _BOTH = ("regular",), ("spectrum",), ("regular", "spectrum")
_SEEDED, _NARROW = ("spectrum", "narrowband"), ("narrowband",)
_SEED, _BAND = Interval(0.0), Interval(0.0, 10.0, lo_open=True)


@dataclass(frozen=True)
class SeaSpec:
    """``[sea]``: the waves, SI. Files may only use the keys of their ``type``.

    Attributes
    ----------
    type : {"none", "regular", "spectrum", "narrowband"}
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
        Synthesis seed, number of components, frequency band [rad/s] (band: spectrum only).
    filter_omega, filter_zeta, filter_gain, noise_step : float
        Narrowband roll moment (container ship only): the filter's frequency [rad/s] and
        damping [-], the gain on the prime roll moment [-] and the Euler step [s] that sets
        the noise intensity (1.0, 0.1, 1e-4, 0.05: the classic example's,
        :class:`~finroll.plant.son_nomoto.waves.NarrowbandRollSea`).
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
    seed: int = fl.integer(0, "Synthesis seed.", within=_SEED, key="seed", seas=_SEEDED)
    n_components: int = fl.integer(
        200,
        "Number of synthesised components.",
        within=Interval(100, 10000),
        key="n_components",
        seas=_SEEDED,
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

    filter_omega: float = fl.real(
        1.0,
        "Narrowband roll moment: filter frequency.",
        unit="rad/s",
        within=_BAND,
        key="filter_omega_rad_s",
        seas=_NARROW,
    )
    filter_zeta: float = fl.real(
        0.1,
        "Narrowband roll moment: filter damping.",
        within=Interval(0.0, 1.0, lo_open=True),
        key="filter_zeta",
        seas=_NARROW,
    )
    filter_gain: float = fl.real(
        1e-4,
        "Narrowband roll moment: gain on the prime roll moment.",
        within=Interval(0.0, 1.0),
        key="filter_gain",
        seas=_NARROW,
    )
    noise_step: float = fl.real(
        0.05,
        "Narrowband roll moment: Euler step setting the noise intensity.",
        unit="s",
        within=Interval(0.0, 1.0, lo_open=True),
        key="noise_step_s",
        seas=_NARROW,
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
    def seeded(self) -> bool:
        """True for a sea synthesised from a seed (a spectrum or the narrowband moment)."""
        return self.type in _SEEDED

    @property
    def narrowband(self) -> bool:
        """True for the narrowband roll moment of the rudder-roll example (container ship)."""
        return self.type == "narrowband"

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
        if self.narrowband:
            raise ScenarioError(
                "sea.type = 'narrowband' is a sea of the container ship only (a son-nomoto* "
                "plant.preset): the 1-DOF plant has no narrowband roll moment"
            )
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
