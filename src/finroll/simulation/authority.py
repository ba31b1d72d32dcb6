"""The fin-authority bound: the most roll reduction any controller can get on a regular sea.

At resonance the steady roll amplitude is set by the balance of damping and the wave moment
of amplitude ``tau0``. A fin moment can at most cancel the wave's fundamental; a fin moment
limited to ``M_fin`` (the fin pair at ``alpha_sat``, zero roll rate) has the largest
fundamental as a square wave in antiphase with the wave, ``(4 / pi) M_fin``. So no controller
reduces the steady roll by more than ``100 (4 / pi) M_fin / tau0`` %: 26.8 % on
``paper-printed`` and 2.75 % on ``paper-consistent`` in the paper's scenario. The slew limit,
the lift lost at the flow angle and the actuator lag keep any real law a few percent below.

The bound is defined for a regular wave; an irregular sea has no single amplitude to set
against (:func:`regular_sea_bound_pct` returns None there).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from finroll.plant.lift import lift_coefficient
from finroll.plant.params import ShipParams
from finroll.units import to_deg

if TYPE_CHECKING:
    from finroll.scenario import ResolvedScenario

__all__ = ["fin_authority", "regular_sea_bound_pct"]


def fin_authority(params: ShipParams, wave_moment_amplitude: float) -> dict[str, float]:
    """What the fins can do at all, against the hull's stiffness and the wave.

    Parameters
    ----------
    params : ShipParams
        The plant (its fin data, ``alpha_sat``, ``Delta GM``).
    wave_moment_amplitude : float [N m]
        Amplitude ``tau0`` of the regular wave's roll moment.

    Returns
    -------
    dict
        ``fin_moment_N_m`` (fin pair at ``alpha_sat``, zero roll rate), ``static_heel_deg``
        (that moment over ``Delta GM``), ``wave_moment_N_m`` (amplitude), ``fin_over_wave``,
        and ``reduction_bound_pct`` = ``min(100, 100 (4 / pi) M_fin / tau0)`` [%].
    """
    m_fin = params.fin_moment_scale * float(
        lift_coefficient(params.alpha_sat, params.lift_slope, params.alpha_stall)
    )
    ratio = m_fin / wave_moment_amplitude
    return {
        "fin_moment_N_m": m_fin,
        "static_heel_deg": float(to_deg(m_fin / (params.Delta * params.c1))),
        "wave_moment_N_m": wave_moment_amplitude,
        "fin_over_wave": ratio,
        "reduction_bound_pct": min(100.0, 100.0 * 4.0 / math.pi * ratio),
    }


def regular_sea_bound_pct(resolved: ResolvedScenario) -> float | None:
    """The bound [%] of a scenario's truth plant on its regular wave; None for any other sea.

    ``tau0`` is the largest wave moment over the run, sampled at ``Ts / 20`` (within 0.1 %
    of the amplitude at the paper's 15 s period).
    """
    if resolved.sea is None or not resolved.sea.regular:
        return None
    t = np.arange(0.0, resolved.duration, resolved.Ts / 20.0)
    tau0 = float(np.max(np.abs(resolved.wave_moment(t))))
    if not tau0 > 0.0:
        return None
    return fin_authority(resolved.truth, tau0)["reduction_bound_pct"]
