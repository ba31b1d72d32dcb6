"""The container ship's configurable parameters: rudder machinery, shaft, fins; the presets.

The hull is the published one (:mod:`.data`); what a user chooses is the actuation:

- the rudder machinery, a first-order servo ``T_R delta' + delta = delta_c`` (``T_R`` = 1 s,
  [F21]'s ``container``) with a magnitude and a rate limit: ``"course-keeping"`` 10 deg and
  5 deg/s ([F21]'s ``container``), ``"rrd"`` 20 deg and 20 deg/s (a rudder-roll damping
  rudder, [F21]'s RRD example);
- the shaft command limit (160 rpm, [SN82]);
- fins: finroll's fin pair (:mod:`finroll.plant.lift` lift and stall curve, the 1-DOF
  actuator of :mod:`finroll.plant.actuator`) with its area and lever arm as parameters; a zero
  area means no fins (and no fin state or input).

Presets (:data:`SHIP_PRESETS`): ``son-nomoto`` (course-keeping rudder, no fins),
``son-nomoto-rrd`` (RRD rudder, no fins) and ``son-nomoto-fins`` (RRD rudder and fins sized
by :func:`finroll.plant.son_nomoto.fins.sized_fin_area`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from finroll import validate
from finroll.errors import UnknownNameError
from finroll.plant.params import PAPER
from finroll.plant.son_nomoto.data import SON_NOMOTO, SonNomotoData
from finroll.units import from_deg
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["RUDDERS", "SHIP_PRESETS", "SonNomotoParams", "ship_preset"]

#: Rudder machinery options: (magnitude limit [rad], rate limit [rad/s]).
RUDDERS: dict[str, tuple[float, float]] = {
    "course-keeping": (from_deg(10.0), from_deg(5.0)),
    "rrd": (from_deg(20.0), from_deg(20.0)),
}

#: Fin lever over beam of the 1-DOF ship (15 m on 32.207 m), kept for this ship's fins.
FIN_LEVER_OVER_BEAM = 15.0 / PAPER.beam


@dataclass(frozen=True)
class SonNomotoParams:
    """Parameters of the 4-DOF container ship plant (SI, angles in rad).

    Attributes
    ----------
    name : str
        Label used in reports.
    data : SonNomotoData
        The published hull, propeller and rudder data.
    rudder_max, rudder_rate_max : float [rad, rad/s]
        Rudder magnitude (command and angle) and rate limits.
    rudder_time_constant : float [s]
        ``T_R`` of the rudder servo (1 s).
    fin_area : float [m^2]
        Area ``A_f`` in the fin moment ``rho u^2 A_f R_f C_L`` (covering the pair, as in the
        1-DOF model); 0 for a ship without fins.
    fin_lever : float [m]
        Fin lever ``R_f``; default 0.466 B (the 1-DOF ship's 15 m on its beam).
    lift_slope, alpha_stall : float [1/rad, rad]
        The fin's lift-curve slope and dynamic-stall angle (the 1-DOF ship's).
    fin_T_e, fin_alpha_sat, fin_slew : float [s, rad, rad/s]
        Fin actuator lag, magnitude and rate limits (the 1-DOF ship's 0.2 s, 20 deg, 20 deg/s).
    wave_slope_coefficient : float [-]
        Effective wave-slope coefficient ``r`` of the Froude-Krylov roll moment (0.8, as the
        1-DOF ship).
    """

    name: str = "son-nomoto"
    data: SonNomotoData = field(default=SON_NOMOTO)
    rudder_max: float = RUDDERS["course-keeping"][0]
    rudder_rate_max: float = RUDDERS["course-keeping"][1]
    rudder_time_constant: float = 1.0
    fin_area: float = 0.0
    fin_lever: float = FIN_LEVER_OVER_BEAM * SON_NOMOTO.B
    lift_slope: float = PAPER.lift_slope
    alpha_stall: float = PAPER.alpha_stall
    fin_T_e: float = 0.2
    fin_alpha_sat: float = from_deg(20.0)
    fin_slew: float = from_deg(20.0)
    wave_slope_coefficient: float = 0.8

    def __post_init__(self) -> None:
        for name, (within, unit) in _RANGES.items():
            object.__setattr__(self, name, validate.real(name, getattr(self, name), within, unit))
        if not isinstance(self.data, SonNomotoData):
            raise TypeError("data must be a SonNomotoData")

    @property
    def has_fins(self) -> bool:
        """True when the ship carries fins (``fin_area > 0``)."""
        return self.fin_area > 0.0

    @property
    def Delta(self) -> float:
        """Displacement (weight) [N]."""
        return self.data.displacement

    @property
    def GM(self) -> float:
        """Metacentric height [m]."""
        return self.data.GM

    @property
    def beam(self) -> float:
        """Beam [m] (the deck edge for motion sickness is B / 2 off the centreline)."""
        return self.data.B

    @property
    def roll_inertia(self) -> float:
        """Roll inertia with added inertia, ``(Ix + Jx) rho L^5 / 2`` [kg m^2]."""
        d = self.data
        return (d.Ix + d.Jx) * 0.5 * d.rho * d.L**5

    @property
    def Ixx(self) -> float:
        """Rigid-body roll inertia ``Ix rho L^5 / 2`` [kg m^2] (for the paper's wave moment)."""
        d = self.data
        return d.Ix * 0.5 * d.rho * d.L**5

    def fin_moment_scale(self, speed: Any) -> Any:
        """``rho u^2 A_f R_f`` [N m] at surge speed ``speed`` [m/s] (a float or CasADi)."""
        return self.data.rho * speed**2 * self.fin_area * self.fin_lever

    def replace(self, **changes: Any) -> SonNomotoParams:
        """A copy with ``changes`` (validated; unknown names rejected)."""
        known = {f.name for f in dataclasses.fields(self)} | {"rudder"}
        for key in changes:
            if key not in known:
                raise UnknownNameError("son-nomoto parameter", key, known)
        if "rudder" in changes:
            kind = validate.choice("rudder", changes.pop("rudder"), RUDDERS)
            changes.setdefault("rudder_max", RUDDERS[kind][0])
            changes.setdefault("rudder_rate_max", RUDDERS[kind][1])
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The configurable fields (SI); the published data are named, not repeated."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "data"}
        out["data"] = "Son & Nomoto (1982)" if self.data == SON_NOMOTO else "custom"
        return out


_ANGLE = Interval(0.0, math.pi / 2, lo_open=True, hi_open=True)
_RANGES: dict[str, tuple[Interval, str]] = {
    "rudder_max": (Interval(0.0, from_deg(45.0), lo_open=True), "rad"),
    "rudder_rate_max": (POSITIVE, "rad/s"),
    "rudder_time_constant": (POSITIVE, "s"),
    "fin_area": (NON_NEGATIVE, "m^2"),
    "fin_lever": (POSITIVE, "m"),
    "lift_slope": (POSITIVE, "1/rad"),
    "alpha_stall": (_ANGLE, "rad"),
    "fin_T_e": (POSITIVE, "s"),
    "fin_alpha_sat": (_ANGLE, "rad"),
    "fin_slew": (POSITIVE, "rad/s"),
    "wave_slope_coefficient": (Interval(0.0, 2.0, lo_open=True), ""),
}


def _son_nomoto(**overrides: Any) -> SonNomotoParams:
    return SonNomotoParams().replace(**overrides)


def _son_nomoto_rrd(**overrides: Any) -> SonNomotoParams:
    return SonNomotoParams(name="son-nomoto-rrd").replace(**{"rudder": "rrd", **overrides})


def _son_nomoto_fins(**overrides: Any) -> SonNomotoParams:
    from finroll.plant.son_nomoto.fins import sized_fin_area

    base = SonNomotoParams(name="son-nomoto-fins").replace(rudder="rrd")
    area = sized_fin_area(base)
    return base.replace(**{"fin_area": area, **overrides})


#: The container-ship presets (beside the 1-DOF ones of :data:`finroll.plant.params.PRESETS`).
SHIP_PRESETS: dict[str, Callable[..., SonNomotoParams]] = {
    "son-nomoto": _son_nomoto,
    "son-nomoto-rrd": _son_nomoto_rrd,
    "son-nomoto-fins": _son_nomoto_fins,
}


def ship_preset(name: str, **overrides: Any) -> SonNomotoParams:
    """A container-ship preset with overrides (``rudder="rrd"`` picks a rudder machinery).

    Raises
    ------
    UnknownNameError
        For an unknown preset or parameter.
    ParameterError
        For a value out of its range.
    """
    if name not in SHIP_PRESETS:
        raise UnknownNameError("preset", name, SHIP_PRESETS)
    return SHIP_PRESETS[name](**overrides)
