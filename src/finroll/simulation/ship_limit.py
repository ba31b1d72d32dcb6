"""What a run of the container ship achieved against the rudder's Poisson limit, measured.

:func:`finroll.plant.son_nomoto.limit.rudder_roll_limit` bounds the roll reduction a linear
rudder-roll loop can reach in a band about the roll resonance for a given sensitivity peak
``S_max`` outside it. :func:`band_sensitivity` measures the same quantities on a run against
its reference on the same waves: the empirical sensitivity ``|S(w)| = sqrt(P(w) / P_ref(w))``
of the roll spectra (Welch periodograms after the transient), the reduction it gives in the
band (``1 - sqrt(int_band P / int_band P_ref)``), and its largest value outside the band
*where the reference has roll to amplify* (``P_ref`` at least 1 % of its peak; the waterbed may
also rise where the sea has no energy, which the spectra cannot see, which is why the measured
peak can sit below Poisson's). The Poisson floor for that measured peak is given beside it.
For an LTI loop under the same disturbance the spectral ratio is ``|S|^2``; the saturated,
nonlinear loop makes it an estimate.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import signal

from finroll.plant.son_nomoto.limit import band_weight
from finroll.simulation.result import SimResult

__all__ = ["band_sensitivity"]

#: Share of the reference's largest roll density below which its sensitivity is not read.
POWER_FLOOR = 0.01


def _psd(result: SimResult, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    phi = result.x[result.t >= result.transient - 1e-9, 0]
    f, p = signal.welch(phi - phi.mean(), fs=1.0 / result.Ts, nperseg=min(nperseg, phi.size))
    return 2.0 * np.pi * f, p


def band_sensitivity(
    result: SimResult,
    reference: SimResult,
    zero: float,
    band: tuple[float, float],
    nperseg: int = 1024,
) -> dict[str, Any]:
    """The measured sensitivity of ``result`` against ``reference`` (module docstring).

    Parameters
    ----------
    result, reference : SimResult
        Runs of one scenario (same waves, same sampling), both ok.
    zero : float [rad/s]
        The rudder's right-half-plane zero.
    band : (float, float) [rad/s]
        The band about the roll resonance.
    nperseg : int
        Welch segment length [samples].

    Returns
    -------
    dict
        ``band_reduction_pct``, ``peak_outside`` (the largest measured ``|S|`` outside the
        band where the reference has power), ``peak_frequency_rad_s``, ``poisson_floor_pct``
        (the most reduction in the band Poisson allows for that peak; 0 when it is <= 1).
    """
    w, p = _psd(result, nperseg)
    _, p_ref = _psd(reference, nperseg)
    lo, hi = band
    inside = (w >= lo) & (w <= hi)
    reduction = 100.0 * (1.0 - math.sqrt(float(p[inside].sum() / p_ref[inside].sum())))
    seen = (~inside) & (p_ref >= POWER_FLOOR * p_ref.max()) & (w > 0)
    ratio = np.sqrt(p[seen] / p_ref[seen])
    peak = float(ratio.max()) if ratio.size else math.nan
    theta = band_weight(zero, lo, hi)
    floor = math.exp(-(math.pi - theta) / theta * math.log(peak)) if peak > 1.0 else 1.0
    return {
        "band_reduction_pct": reduction,
        "peak_outside": peak,
        "peak_frequency_rad_s": float(w[seen][np.argmax(ratio)]) if ratio.size else math.nan,
        "poisson_floor_pct": 100.0 * (1.0 - floor),
    }
