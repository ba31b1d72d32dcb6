"""A shaping filter fitted to a sea's roll-moment spectrum.

The spectrum is the sea's own (:meth:`~finroll.plant.sea.Sea.moment_spectrum`, in encounter
frequency, on the moment model of :func:`~finroll.plant.waves.moment_per_slope`);
:func:`fit_shaping_filter` fits ``|H(jw)|^2 / pi`` of an order-2, -4 or -6 filter to it
(Fossen 2011, Handbook of Marine Craft Hydrodynamics and Motion Control, 8.2.4: the PSD fit
of the wave-response filter, extended to several second-order sections), so that a Kalman
filter with this model, and an MPC predicting with it, are optimal for that sea in the
linear case (LQG). The Froude-Krylov moment spectrum is a JONSWAP peak on a plateau that
decays only as 1/w: order 2 cannot hold both, order 4 (one narrow section at the peak, one
broad) is the smallest that fits (docs/estimation.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from finroll.estimation.wave_models import WaveModel

__all__ = ["fit_shaping_filter"]


def _h2(params: np.ndarray, order: int, w: np.ndarray) -> np.ndarray:
    """``|N(jw)|^2 / |D(jw)|^2`` of the section parametrisation (see :func:`_realise`)."""
    m = order // 2
    s = 1j * w
    D = np.ones_like(s)
    for wi, zi in zip(np.exp(params[:m]), np.exp(params[m : 2 * m]), strict=True):
        D = D * (s**2 + 2.0 * zi * wi * s + wi**2)
    N = np.polyval(params[2 * m :][::-1], s)
    return np.abs(N) ** 2 / np.abs(D) ** 2


def _realise(params: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Controllable canonical realisation of ``N(s) / D(s)``.

    ``params = [log w_i, log zeta_i (i < order/2), b_0 .. b_{order-1}]``,
    ``D = prod_i (s^2 + 2 zeta_i w_i s + w_i^2)`` (always stable), ``N = sum_j b_j s^j``.
    """
    m = order // 2
    den = np.array([1.0])
    for wi, zi in zip(np.exp(params[:m]), np.exp(params[m : 2 * m]), strict=True):
        den = np.polymul(den, [1.0, 2.0 * zi * wi, wi**2])
    Ac = np.zeros((order, order))
    Ac[:-1, 1:] = np.eye(order - 1)
    Ac[-1, :] = -den[1:][::-1]
    Gc = np.zeros((order, 1))
    Gc[-1, 0] = 1.0
    return Ac, Gc, params[2 * m :].reshape(1, order).copy()


def fit_shaping_filter(
    we: np.ndarray, S: np.ndarray, order: int = 4, floor: float = 1e-3
) -> WaveModel:
    """Fit ``|H(jw)|^2 / pi`` to a one-sided moment spectrum by least squares on its log.

    The residual is ``log(|H|^2 / pi) - log S`` on the grid points where ``S >= floor max S``
    (the log of a negligible tail would dominate). Poles are second-order sections with log
    natural frequencies and log damping ratios (always stable); the numerator of degree
    ``order - 1`` is fitted in two stages: first with ``N(0) = 0`` (Fossen's form, well
    posed) from three starts spread around the peak, then released (which can only lower the
    cost). ``scipy.optimize.least_squares`` (trust region reflective). The numerator is then
    scaled so that the model's variance over the band equals the spectrum's.

    Parameters
    ----------
    we, S : ndarray
        Uniform encounter frequency grid [rad/s] and spectrum [N^2 m^2 s/rad].
    order : {2, 4, 6}
    floor : float
        Relative level below which grid points are not fitted.

    Returns
    -------
    WaveModel
        Named ``"fit<order>"``; ``info`` has the sections, ``log10_rms_err`` (RMS of
        log10(fit / S) over the fitted points) and the fitted band.
    """
    if order not in (2, 4, 6):
        raise ValueError(f"order = {order!r}: must be 2, 4 or 6")
    m = order // 2
    mask = S >= floor * S.max()
    wf, logS = we[mask], np.log(S[mask] * math.pi)
    dw = we[1] - we[0]
    w_peak = float(we[np.argmax(S)])

    def residual(p: np.ndarray) -> np.ndarray:
        return np.log(np.maximum(_h2(p, order, wf), 1e-300)) - logS

    lo = np.concatenate([np.full(m, math.log(0.05)), np.full(m, math.log(1e-3)), [-np.inf] * order])
    hi = np.concatenate([np.full(m, math.log(10.0)), np.full(m, math.log(3.0)), [np.inf] * order])
    free = np.ones(2 * m + order, dtype=bool)
    free[2 * m] = False  # stage 1: N(0) = 0
    best: tuple[np.ndarray, float] | None = None
    spreads = [(0.9, 2.0, 0.1, 0.8), (0.95, 3.0, 0.2, 1.0), (0.8, 1.5, 0.3, 0.3)]
    for f_lo, f_hi, z_lo, z_hi in spreads:
        b = np.zeros(order)
        b[1] = 1.0
        x0 = np.concatenate(
            [np.log(w_peak * np.linspace(f_lo, f_hi, m)), np.log(np.linspace(z_lo, z_hi, m)), b]
        )
        gain = np.exp(np.mean(logS - np.log(np.maximum(_h2(x0, order, wf), 1e-300))))
        x0[2 * m :] *= math.sqrt(gain)

        def stage1(q: np.ndarray, x0: np.ndarray = x0) -> np.ndarray:
            p = x0.copy()
            p[free] = q
            return residual(p)

        res = least_squares(
            stage1, x0[free], bounds=(lo[free], hi[free]), x_scale="jac", max_nfev=600
        )
        if best is None or res.cost < best[1]:
            p = x0.copy()
            p[free] = res.x
            best = (p, float(res.cost))
    assert best is not None
    res = least_squares(residual, best[0], bounds=(lo, hi), x_scale="jac", max_nfev=600)
    p = res.x if res.cost <= best[1] else best[0]
    Ac, Gc, Cc = _realise(p, order)
    h = _h2(p, order, wf)
    ratio = float(np.sum(h) * dw / math.pi) / float(np.sum(S[mask]) * dw)
    err = np.log10(h / ratio / math.pi / S[mask])
    info: dict[str, Any] = {
        "order": order,
        "omega_i_rad_s": np.exp(p[:m]).tolist(),
        "zeta_i": np.exp(p[m : 2 * m]).tolist(),
        "log10_rms_err": float(np.sqrt(np.mean(err**2))),
        "band_rad_s": [float(wf.min()), float(wf.max())],
        "peak_rad_s": w_peak,
    }
    return WaveModel(f"fit{order}", Ac, Gc, Cc / math.sqrt(ratio), info)
