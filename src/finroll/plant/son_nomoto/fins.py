"""Fins for the container ship, sized by the rule of finroll's fin-scaled ships.

finroll's fin sizing compares a fin pair with its ship through its *authority*: the roll
moment of the pair at full stroke (``alpha_sat``, zero roll rate, the stall curve of
:mod:`finroll.plant.lift`) over the ship's restoring ``Delta GM``, i.e. the static heel the
fins can hold (:func:`finroll.simulation.authority.fin_authority`). Against a Froude-Krylov
sea, whose moment is ``r Delta GM alpha``, that heel is also the fins' share of the wave
moment, so equal authority means the same fins-to-wave ratio on both ships in the same sea.

The rule: give the container ship the authority of ``paper-consistent-fins8``
(:mod:`finroll.plant.fin_presets`, "a realistic pair for a ship of this size"): 0.82 deg at
18 kn, reached here at the straight-running speed of the shaft speed given (70 rpm by
default). As in the fin presets the hull keeps its own damping (the published ``K_p``): the
fins' flow-angle damping comes on top. :mod:`finroll.studies.fin_sizing` (closed loops,
each formulation tuned) is the study that then says which area reaches a roll-reduction
target on a ship.
"""

from __future__ import annotations

from finroll import validate
from finroll.plant.lift import lift_coefficient
from finroll.plant.params import ShipParams, preset
from finroll.plant.son_nomoto.operating import straight_running_speed
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.validate import POSITIVE

__all__ = ["REFERENCE_PRESET", "fin_heel", "reference_heel", "sized_fin_area"]

#: The 1-DOF ship whose fin authority the container ship's fins get.
REFERENCE_PRESET = "paper-consistent-fins8"


def fin_heel(
    moment_scale: float, lift_slope: float, alpha_stall: float, alpha_sat: float, restoring: float
) -> float:
    """Static heel [rad] the fin pair holds at full stroke: ``M_fin(alpha_sat) / (Delta GM)``.

    Parameters
    ----------
    moment_scale : float [N m]
        ``rho V^2 A_f R_f``.
    lift_slope, alpha_stall, alpha_sat : float [1/rad, rad, rad]
    restoring : float [N m/rad]
        ``Delta GM``.
    """
    return moment_scale * float(lift_coefficient(alpha_sat, lift_slope, alpha_stall)) / restoring


def reference_heel(reference: ShipParams | None = None) -> float:
    """The authority [rad] of the reference ship (``paper-consistent-fins8`` by default)."""
    ref = preset(REFERENCE_PRESET) if reference is None else reference
    return fin_heel(
        ref.fin_moment_scale, ref.lift_slope, ref.alpha_stall, ref.alpha_sat, ref.Delta * ref.c1
    )


def sized_fin_area(ship: SonNomotoParams, rpm: float = 70.0, heel: float | None = None) -> float:
    """Fin area [m^2] giving ``ship`` the authority ``heel`` [rad] at straight running.

    Parameters
    ----------
    ship : SonNomotoParams
        The ship (its fin lever, lift curve and fin limit are used; its area is not).
    rpm : float [rev/min]
        Shaft speed setting the flow speed.
    heel : float, optional [rad]
        Target authority; :func:`reference_heel` by default.
    """
    target = reference_heel() if heel is None else validate.real("heel", heel, POSITIVE, "rad")
    speed = straight_running_speed(ship.data, rpm)
    per_area = fin_heel(
        ship.data.rho * speed**2 * ship.fin_lever,
        ship.lift_slope,
        ship.alpha_stall,
        ship.fin_alpha_sat,
        ship.Delta * ship.GM,
    )
    return target / per_area
