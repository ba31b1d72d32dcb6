"""Wave spectra and the encounter frequency.

Sources (restated in docs/seakeeping.md):

* ITTC / Bretschneider spectrum ``S(w) = A w^-5 exp(-B w^-4)`` with the ITTC coefficients for
  the modal (T0), mean (T1) and zero-crossing (Tz) periods, as in Fossen's MSS
  ``waveSpectrum.m``; ``T0 = 1.296 T1 = 1.409 Tz``.
* JONSWAP spectrum in the DNV-RP-C205 form, with the approximate normalisation
  ``1 - 0.287 ln(gamma)``.
* Encounter frequency ``w_e = w - w^2 U cos(chi) / g``.

Spectra are one-sided [m^2 s/rad], omega in rad/s. Heading chi [rad]: 0 following sea, pi head
sea, pi/2 beam sea. :mod:`finroll.plant.waves` builds the seas on them (and re-exports them).
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from finroll import validate
from finroll.units import G
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = [
    "GAMMA_RANGE",
    "SPECTRA",
    "encounter_frequency",
    "ittc_spectrum",
    "jonswap_spectrum",
    "spectrum",
]

#: ITTC coefficients ``(a, b)``: ``A = a Hs^2 / T^4``, ``B = b / T^4`` for each period kind.
_ITTC_COEFFS = {"modal": (487.0, 1949.0), "mean": (173.0, 691.0), "zero-crossing": (123.0, 495.0)}
#: Range of the JONSWAP peak enhancement [-] (a scenario's ``sea.gamma`` takes it).
GAMMA_RANGE = Interval(1.0, 7.0)
_GAMMA = GAMMA_RANGE


@overload
def encounter_frequency(omega: float, speed: float, heading: float) -> float: ...
@overload
def encounter_frequency(omega: np.ndarray, speed: float, heading: float) -> np.ndarray: ...
@overload
def encounter_frequency(omega: ArrayLike, speed: float, heading: float) -> np.ndarray | float: ...
def encounter_frequency(omega: ArrayLike, speed: float, heading: float) -> np.ndarray | float:
    """Frequency of encounter, ``w_e = w - w^2 U cos(chi) / g`` (deep water).

    Parameters
    ----------
    omega : array_like of float [rad/s]
        Absolute wave frequency.
    speed, heading : float [m/s, rad]
        Ship speed U; wave heading chi (0 following sea, pi head sea, pi/2 beam sea).

    Returns
    -------
    ndarray or float [rad/s]
        Encounter frequency (negative in following seas when the ship overtakes the waves).
        A scalar ``omega`` gives a float.
    """
    w = np.asarray(omega, dtype=float)
    # cos(pi/2) is 6e-17, not 0: beam sea must give w_e == w exactly.
    c = 0.0 if abs(math.cos(heading)) < 1e-12 else math.cos(heading)
    out = w - w**2 * speed * c / G
    return float(out) if np.ndim(out) == 0 else out


def _log_omega(omega: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positive-omega mask, a safe omega (1 where omega <= 0) and its logarithm."""
    w = np.asarray(omega, dtype=float)
    pos = w > 0
    safe = np.where(pos, w, 1.0)
    return pos, safe, np.log(safe)


def ittc_spectrum(omega: ArrayLike, Hs: float, T: float, period: str = "modal") -> np.ndarray:
    """ITTC (two-parameter Bretschneider) wave spectrum ``A w^-5 exp(-B w^-4)``.

    Parameters
    ----------
    omega, Hs : array_like of float, float [rad/s, m]
        Wave frequency (the spectrum is 0 for ``omega <= 0``); significant wave height (>= 0).
    T, period : float [s], {"modal", "mean", "zero-crossing"}
        Period, of the kind ``period``: modal (peak) period T0, mean period T1 or zero-crossing
        period Tz; ``T0 = 1.296 T1 = 1.409 Tz``.

    Returns
    -------
    ndarray of float [m^2 s/rad]
        One-sided spectral density, shape of ``omega``.
    """
    Hs = validate.real("Hs", Hs, NON_NEGATIVE, "m")
    T = validate.real("T", T, POSITIVE, "s")
    a, b = _ITTC_COEFFS[validate.choice("period", period, _ITTC_COEFFS)]
    A, B = a * Hs**2 / T**4, b / T**4
    pos, w, logw = _log_omega(omega)
    with np.errstate(over="ignore"):
        s = A * np.exp(-5.0 * logw - B * w**-4.0)
    return np.where(pos, s, 0.0)


def jonswap_spectrum(omega: ArrayLike, Hs: float, Tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP wave spectrum in the DNV-RP-C205 form.

    ``S(w) = (1 - 0.287 ln g) (5/16) Hs^2 w0^4 w^-5 exp(-1.25 (w0/w)^4) g^r`` with
    ``r = exp(-(w - w0)^2 / (2 s^2 w0^2))``, ``w0 = 2 pi / Tp``, ``s = 0.07`` for ``w <= w0`` and
    0.09 above. The normalisation ``1 - 0.287 ln g`` is approximate: the area is Hs^2/16 only to
    within about 1 % (exact for gamma = 1, the Pierson-Moskowitz spectrum).

    Parameters
    ----------
    omega, Hs : array_like of float, float [rad/s, m]
        Wave frequency (the spectrum is 0 for ``omega <= 0``); significant wave height (>= 0).
    Tp, gamma : float [s, -]
        Peak period (> 0); peak enhancement factor, in [1, 7].

    Returns
    -------
    ndarray of float [m^2 s/rad]
        One-sided spectral density, shape of ``omega``.
    """
    Hs = validate.real("Hs", Hs, NON_NEGATIVE, "m")
    Tp = validate.real("Tp", Tp, POSITIVE, "s")
    gamma = validate.real("gamma", gamma, _GAMMA)
    w0 = 2.0 * np.pi / Tp
    pos, w, logw = _log_omega(omega)
    A = (1.0 - 0.287 * math.log(gamma)) * 5.0 / 16.0 * Hs**2 * w0**4
    sigma = np.where(w <= w0, 0.07, 0.09)
    peak = np.exp(-((w - w0) ** 2) / (2.0 * sigma**2 * w0**2))
    with np.errstate(over="ignore"):
        s = A * np.exp(-5.0 * logw - 1.25 * (w0 / w) ** 4 + math.log(gamma) * peak)
    return np.where(pos, s, 0.0)


def _ittc_modal(omega: ArrayLike, Hs: float, Tp: float, gamma: float = 3.3) -> np.ndarray:
    """:func:`ittc_spectrum` of the modal period ``Tp`` [s]; ``gamma`` is ignored."""
    return ittc_spectrum(omega, Hs, Tp, period="modal")


#: The wave spectra by name, each ``S(omega, Hs, Tp, gamma)`` [m^2 s/rad] with ``Tp`` the modal
#: (peak) period [s]: the one table of spectrum choices (:func:`spectrum`,
#: :class:`~finroll.plant.waves.IrregularSea`, a scenario's ``sea.spectrum``). A new spectrum is
#: a function and an entry here.
SPECTRA = {"jonswap": jonswap_spectrum, "ittc": _ittc_modal}


def spectrum(name: str, omega: ArrayLike, Hs: float, Tp: float, gamma: float = 3.3) -> np.ndarray:
    """Wave spectrum [m^2 s/rad] by ``name``, a key of :data:`SPECTRA`.

    For ``"ittc"``, ``Tp`` [s] is the modal period T0 and ``gamma`` is ignored; see
    :func:`ittc_spectrum` and :func:`jonswap_spectrum` for the other parameters.
    """
    return SPECTRA[validate.choice("spectrum", name, tuple(SPECTRA))](omega, Hs, Tp, gamma)
