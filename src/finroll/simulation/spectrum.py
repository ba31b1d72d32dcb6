"""The roll spectrum of a run: Welch's averaged periodogram, and its mean frequency.

One estimate serves the report's roll-spectrum figure and the mean frequency of the MSI
(:func:`finroll.simulation.metrics.motion_sickness_incidence`): ``scipy.signal.welch``
with Hann windows of :data:`SEGMENT_SAMPLES` samples (the whole record when shorter), half
overlapping, the mean of each removed. Averaging segments makes the estimate steadier than
one raw periodogram on the short records of a simulation (a 1800 s record at 0.5 s gives 25
segments of 128 s, resolving 0.05 rad/s about a roll resonance near 0.42 rad/s).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SEGMENT_SAMPLES", "mean_frequency", "roll_spectrum"]

#: Samples per Welch segment (scipy's default length).
SEGMENT_SAMPLES = 256


def roll_spectrum(phi: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of ``phi`` over circular frequency.

    Parameters
    ----------
    phi : ndarray [rad]
        Samples of the roll angle (any signal), uniformly spaced.
    Ts : float [s]
        Sample time.

    Returns
    -------
    omega : ndarray [rad/s]
        Frequencies, from 0 to the Nyquist frequency ``pi / Ts``.
    density : ndarray [rad^2 / (rad/s)]
        PSD per unit circular frequency: its integral over ``omega`` is the variance.
    """
    from scipy.signal import welch

    x = np.asarray(phi, dtype=float)
    f, s = welch(x, fs=1.0 / Ts, nperseg=min(SEGMENT_SAMPLES, x.size), detrend="constant")
    return 2.0 * np.pi * f, s / (2.0 * np.pi)


def mean_frequency(phi: np.ndarray, Ts: float) -> float:
    """Mean frequency ``m1 / m0`` [rad/s] of the Welch spectrum of ``phi``; NaN for a constant
    ``phi`` (no spectrum). The zero-frequency bin (the mean, removed) is left out."""
    omega, density = roll_spectrum(phi, Ts)
    m0 = float(np.sum(density[1:]))
    return float(np.sum(omega[1:] * density[1:]) / m0) if m0 > 0 else math.nan
