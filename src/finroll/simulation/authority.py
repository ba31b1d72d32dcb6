"""The fin-authority bound: the most roll reduction any controller can get on a regular sea.

At resonance the steady roll amplitude is set by the balance of damping and the wave moment
of amplitude ``tau0``. A fin moment can at most cancel the wave's fundamental; a fin moment
limited to ``M_fin`` (the fin pair at ``alpha_sat``, zero roll rate) has the largest
fundamental as a square wave in antiphase with the wave, ``(4 / pi) M_fin``. So no controller
reduces the steady roll by more than ``100 (4 / pi) M_fin / tau0`` %: 26.8 % on
``paper-printed`` and 2.75 % on ``paper-consistent`` in the paper's scenario. The slew limit,
the lift lost at the flow angle and the actuator lag keep any real law a few percent below.

The bound is defined for a regular wave; an irregular sea has no single amplitude to set
against (:func:`regular_sea_bound_pct` returns None there). On any sea
:func:`any_sea_bound_pct` bounds the reduction of the roll's standard deviation instead:
for the linearised hull the roll is ``phi = H tau_d + H M`` with ``|M| <= M_fin``, so
``std(H M) <= max |H(j w)| M_fin`` and, std being a seminorm, no controller reduces
``std(phi)`` below ``std(phi_passive) - max |H| M_fin``: the reduction is at most
``100 max|H| M_fin / std(phi_passive)`` %. On a regular wave at resonance it is
``sqrt(2) / (4 / pi)`` = 1.11 times the regular bound (it allows any waveform of the moment,
the regular one only its fundamental); on ``ss6`` it is 16.5 %, on ``ss6-fins4`` 65 %.
:func:`authority_bound` picks the one that applies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from finroll.plant.lift import lift_coefficient
from finroll.plant.params import ShipParams
from finroll.units import to_deg

if TYPE_CHECKING:
    from finroll.scenario import ResolvedScenario
    from finroll.simulation.result import SimResult

__all__ = [
    "AuthorityBound",
    "any_sea_bound_pct",
    "authority_bound",
    "fin_authority",
    "regular_sea_bound_pct",
    "roll_response_peak",
]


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


def roll_response_peak(params: ShipParams) -> float:
    """``max_w |phi / tau_d (j w)|`` [rad/(N m)] of the plant linearised upright.

    From the continuous Jacobians of the one model (:func:`finroll.plant.linearize.linearize`):
    a grid of 4001 frequencies over ``[0.05, 5] w_n``, refined by a bounded scalar search
    about the largest grid value. For the one-degree-of-freedom roll equation it is
    ``1 / (Delta GM 2 zeta sqrt(1 - zeta^2))``.
    """
    from scipy.optimize import minimize_scalar

    from finroll.plant.linearize import linearize
    from finroll.plant.model import RollModel

    lin = linearize(RollModel(params))
    A, e = lin.A, lin.E[:, 0]
    eye = np.eye(A.shape[0])

    def gain(w: float) -> float:
        return float(abs(np.linalg.solve(1j * w * eye - A, e)[0]))

    wn = params.natural_frequency
    grid = np.linspace(0.05 * wn, 5.0 * wn, 4001)
    i = int(np.argmax([gain(w) for w in grid]))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    best = minimize_scalar(lambda w: -gain(w), bounds=(lo, hi), method="bounded")
    return max(gain(float(best.x)), gain(float(grid[i])))


def any_sea_bound_pct(params: ShipParams, passive_roll_std: float) -> float | None:
    """The most a controller can reduce ``std(phi)`` by on any sea [%] (module docstring).

    Parameters
    ----------
    params : ShipParams
        The truth plant.
    passive_roll_std : float [rad]
        Standard deviation of the passive roll after the transient.

    Returns
    -------
    float or None
        ``min(100, 100 max|H| M_fin / passive_roll_std)``; None without roll motion.
    """
    if not passive_roll_std > 0.0:
        return None
    m_fin = fin_authority(params, 1.0)["fin_moment_N_m"]
    return min(100.0, 100.0 * roll_response_peak(params) * m_fin / passive_roll_std)


@dataclass(frozen=True)
class AuthorityBound:
    """The fin-authority bound that applies to a comparison.

    Attributes
    ----------
    bound_pct : float
        No controller reduces the roll by more [%].
    kind : {"regular", "any sea"}
        :func:`regular_sea_bound_pct` (steady amplitude on a regular wave) or
        :func:`any_sea_bound_pct` (standard deviation, any sea).
    fin_moment_N_m : float
        Fin pair moment at ``alpha_sat``, zero roll rate [N m].
    static_heel_deg : float
        That moment held against the hull's stiffness [deg].
    fin_roll_deg : float
        The largest roll the fin moment can drive at any frequency, ``max|H| M_fin`` [deg]
        (the ``any sea`` bound's numerator).
    """

    bound_pct: float
    kind: str
    fin_moment_N_m: float
    static_heel_deg: float
    fin_roll_deg: float


def authority_bound(resolved: ResolvedScenario, reference: SimResult) -> AuthorityBound | None:
    """The regular-wave bound on a regular sea, else the any-sea bound from the passive run.

    None when the passive reference did not go to its end or has no roll after the transient,
    and on the container ship (``family == "ship4"``: the 1-DOF fin bound does not apply there;
    its report gives the rudder's Poisson limit instead).
    """
    if not reference.ok or getattr(resolved, "family", "roll") == "ship4":
        return None
    truth = resolved.truth
    fin = fin_authority(truth, 1.0)
    fin_roll = float(to_deg(roll_response_peak(truth) * fin["fin_moment_N_m"]))
    regular = regular_sea_bound_pct(resolved)
    if regular is not None:
        bound, kind = regular, "regular"
    else:
        phi = reference.x[reference.t >= resolved.transient - 1e-9, 0]
        any_sea = any_sea_bound_pct(truth, float(np.std(phi))) if phi.size > 1 else None
        if any_sea is None:
            return None
        bound, kind = any_sea, "any sea"
    return AuthorityBound(bound, kind, fin["fin_moment_N_m"], fin["static_heel_deg"], fin_roll)
