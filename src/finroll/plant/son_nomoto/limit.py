"""The fundamental limit of rudder-roll damping: the rudder's right-half-plane zero.

The rudder's sway force acts below the centre of gravity before the yaw it starts heels the
ship the other way: rudder to roll is non-minimum phase, with a real zero ``z > 0``
(:meth:`.linear.ShipLinearModel.rhp_zeros`). For any linear controller that keeps the loop
stable, the sensitivity ``S = 1 / (1 + L)`` of the rudder-roll loop (controlled over
uncontrolled roll, frequency by frequency) obeys Poisson's integral (Freudenberg and Looze
1985; Skogestad and Postlethwaite 2005, Thm. 5.5)

    int_0^inf ln|S(jw)| W(z, w) dw = pi ln prod_i |(p_i + z) / (p_i - z)|,
    W(z, w) = 2 z / (z^2 + w^2),   int_0^inf W dw = pi,

over the unstable poles ``p_i`` of the loop (none here: the right side is 0). A band
``[w1, w2]`` around the roll resonance carries the weight
``Theta = 2 (atan(w2 / z) - atan(w1 / z))`` of the total ``pi``. If ``|S| <= s0`` in the band
and ``|S| <= S_max`` elsewhere, ``Theta ln s0 + (pi - Theta) ln S_max >= 0``, so

    s0 >= S_max^(-(pi - Theta) / Theta):

no controller reduces roll in the band by more than ``1 - s0`` without amplifying it by
``S_max`` somewhere else, and the closer the zero lies to the resonance the larger ``Theta``
and the tighter the bound. Fins have no such zero (their moment acts directly on roll): the
bound is then only the fin authority (:mod:`finroll.simulation.authority`).

The bound is for the rudder-roll loop alone (the heading loop, which shares the rudder, and
the rudder's rate and magnitude limits only make it worse) and for linear time-invariant
control.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from finroll import validate
from finroll.errors import FinrollError
from finroll.plant.son_nomoto.linear import ShipLinearModel
from finroll.validate import Interval

__all__ = ["PEAKS", "band_weight", "rudder_roll_limit"]

#: Sensitivity peaks allowed outside the band for the table of :func:`rudder_roll_limit`.
PEAKS = (1.25, 1.5, 2.0)


def band_weight(zero: float, w1: float, w2: float) -> float:
    """``int_w1^w2 2 z / (z^2 + w^2) dw`` [-] for a real zero ``zero`` > 0 [rad/s]."""
    return 2.0 * (math.atan(w2 / zero) - math.atan(w1 / zero))


def rudder_roll_limit(
    lin: ShipLinearModel,
    band: tuple[float, float] | None = None,
    peak: float = 2.0,
) -> dict[str, Any]:
    """What the rudder's zero leaves of roll reduction around the roll resonance.

    Parameters
    ----------
    lin : ShipLinearModel
        A continuous linearisation of the ship.
    band : (float, float), optional [rad/s]
        The band to reduce roll in; ``(wn / sqrt(2), wn sqrt(2))`` (an octave about the roll
        natural frequency ``wn``) by default.
    peak : float [-]
        ``S_max``, the sensitivity allowed outside the band (2, i.e. 6 dB, by default).

    Returns
    -------
    dict
        ``zero_rad_s``, ``roll_frequency_rad_s``, ``band_rad_s``, ``band_weight_share``
        (``Theta / pi``), ``peak``, ``sensitivity_floor`` (``s0``), ``reduction_bound_pct``
        (``100 (1 - s0)``), ``bound_by_peak`` (the bound for each of :data:`PEAKS`) and
        ``peak_for_50_pct`` (the ``S_max`` that 50 % reduction in the band needs).
    """
    if lin.is_discrete:
        raise FinrollError("rudder_roll_limit needs the continuous linearisation (Ts = None)")
    peak = validate.real("peak", peak, Interval(1.0, lo_open=True))
    wn, _ = lin.roll_mode()
    lo, hi = band if band is not None else (wn / math.sqrt(2.0), wn * math.sqrt(2.0))
    lo = validate.real("band[0]", lo, Interval(0.0), "rad/s")
    hi = validate.real("band[1]", hi, Interval(lo, lo_open=True), "rad/s")
    rhp = lin.rhp_zeros("delta_c", "phi")
    real = rhp[np.abs(rhp.imag) < 1e-9 * np.maximum(np.abs(rhp), 1.0)].real
    out: dict[str, Any] = {
        "zero_rad_s": None,
        "roll_frequency_rad_s": wn,
        "band_rad_s": [lo, hi],
        "peak": peak,
    }
    if real.size == 0:
        none = {"band_weight_share": 0.0, "sensitivity_floor": 0.0, "reduction_bound_pct": 100.0}
        return {**out, **none, "bound_by_peak": {}, "peak_for_50_pct": 1.0}
    z = float(real.min())  # the slowest RHP zero limits most
    theta = band_weight(z, lo, hi)

    def floor(s_max: float) -> float:
        return math.exp(-(math.pi - theta) / theta * math.log(s_max))

    s0 = floor(peak)
    return {
        **out,
        "zero_rad_s": z,
        "band_weight_share": theta / math.pi,
        "sensitivity_floor": s0,
        "reduction_bound_pct": 100.0 * (1.0 - s0),
        "bound_by_peak": {f"{p:g}": 100.0 * (1.0 - floor(p)) for p in PEAKS},
        "peak_for_50_pct": math.exp(-theta * math.log(0.5) / (math.pi - theta)),
    }
