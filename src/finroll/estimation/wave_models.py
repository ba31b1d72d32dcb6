"""Wave-moment models for a Kalman filter: resonator, random walk, none (and fitted filters).

Every model is a continuous linear shaping filter driven by unit-intensity white noise,

    w' = Ac w + Gc xi,   d = Cc w,   E[xi(t) xi(s)] = delta(t - s),

so the two-sided spectrum of the moment d is ``|H(jw)|^2`` with ``H(s) = Cc (sI - Ac)^-1 Gc``
and its one-sided spectrum ``S(w) = |H(jw)|^2 / pi`` [N^2 m^2 s/rad]. :func:`van_loan`
gives the exact sampled model (Van Loan 1978, "Computing integrals involving the matrix
exponential"): ``w+ = Aw w + noise`` with covariance ``Qw``, what a discrete filter needs.
The shaping filter fitted to a sea's spectrum is in :mod:`finroll.estimation.spectral_fit`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import expm, solve_continuous_lyapunov

__all__ = ["WaveModel", "none_model", "random_walk", "resonator", "van_loan", "zero_order_hold"]


def van_loan(Ac: np.ndarray, Gc: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact sampling of ``x' = Ac x + Gc xi`` (unit white xi): ``(A, Q)`` over ``Ts`` [s].

    ``A = expm(Ac Ts)`` and ``Q = int_0^Ts e^{Ac s} Gc Gc' e^{Ac' s} ds``, both from one
    matrix exponential (Van Loan 1978).
    """
    n = Ac.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -Ac
    M[:n, n:] = Gc @ Gc.T
    M[n:, n:] = Ac.T
    F = expm(M * Ts)
    A = F[n:, n:].T
    Q = A @ F[:n, n:]
    return A, 0.5 * (Q + Q.T)


def zero_order_hold(Ac: np.ndarray, Bc: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact sampling of ``x' = Ac x + Bc u`` with ``u`` held over ``Ts`` [s]: ``(A, B)``.

    Both from one matrix exponential of ``[[Ac, Bc], [0, 0]] Ts``; ``B`` has ``Bc``'s columns.
    """
    n, m = Bc.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = Ac, Bc
    F = expm(M * Ts)
    return F[:n, :n], F[:n, n:]


@dataclass(frozen=True, eq=False)
class WaveModel:
    """A continuous shaping filter of the wave roll moment (see the module docstring).

    Attributes
    ----------
    name : str
    Ac : ndarray, shape (nw, nw) [1/s]
    Gc : ndarray, shape (nw, 1)
        Input of the unit-intensity white noise.
    Cc : ndarray, shape (n_loads, nw)
        Output: the wave moment [N m] (one row); on the container ship its three loads
        ``[Y_w, K_w, N_w]`` [N, N m, N m] (:mod:`finroll.estimation.ship_waves`).
    info : dict
        How it was made (frequency, damping, fit errors), JSON-ready.
    """

    name: str
    Ac: np.ndarray
    Gc: np.ndarray
    Cc: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def nw(self) -> int:
        """Number of wave states."""
        return int(self.Ac.shape[0])

    @property
    def n_loads(self) -> int:
        """Number of outputs: 1 (the roll moment), 3 on the container ship (its loads)."""
        return int(self.Cc.shape[0])

    def spectrum(self, w: np.ndarray, row: int = 0) -> np.ndarray:
        """One-sided spectrum of output ``row`` ``|H(jw)|^2 / pi`` [N^2 m^2 s/rad] at ``w``
        [rad/s]."""
        w = np.asarray(w, dtype=float)
        if self.nw == 0:
            return np.zeros(w.shape)
        eye = np.eye(self.nw)
        c = self.Cc[row : row + 1]
        h = [c @ np.linalg.solve(1j * wi * eye - self.Ac, self.Gc) for wi in w.ravel()]
        return (np.abs(np.array(h).ravel()) ** 2 / math.pi).reshape(w.shape)

    def variance(self) -> float:
        """Stationary variance of the moment [N^2 m^2]; inf for a marginally stable model."""
        if self.nw == 0:
            return 0.0
        if np.max(np.linalg.eigvals(self.Ac).real) >= 0.0:
            return math.inf
        P = solve_continuous_lyapunov(self.Ac, -self.Gc @ self.Gc.T)
        return float((self.Cc @ P @ self.Cc.T)[0, 0])


def resonator(omega0: float, variance: float, zeta: float) -> WaveModel:
    """Second-order resonator ``H(s) = K / (s^2 + 2 zeta w0 s + w0^2)`` of moment variance
    ``variance``.

    The variance of its output is ``K^2 / (4 zeta w0^3)``, so ``K = sqrt(4 zeta w0^3 var)``.
    This plain form has no zero at s = 0, unlike Fossen's ``K s / (...)`` (2011, Handbook of
    Marine Craft Hydrodynamics and Motion Control, 8.2): that zero is a transmission zero
    from the wave noise to the measurements and becomes a Kalman-filter pole at z ~ 1, so a
    part of the initial error would take hundreds of samples to decay.

    Parameters
    ----------
    omega0 : float
        Peak (encounter) frequency [rad/s], > 0.
    variance : float
        Stationary variance of the moment [N^2 m^2]: ``A^2 / 2`` for a regular wave of
        moment amplitude A.
    zeta : float
        Damping ratio, > 0 (small: narrow band).
    """
    K = math.sqrt(4.0 * zeta * omega0**3 * variance)
    Ac = np.array([[0.0, 1.0], [-(omega0**2), -2.0 * zeta * omega0]])
    info = {"omega0_rad_s": omega0, "zeta": zeta, "variance_N2m2": variance}
    return WaveModel("resonator", Ac, np.array([[0.0], [1.0]]), np.array([[K, 0.0]]), info)


def random_walk(intensity: float) -> WaveModel:
    """``d' = sqrt(intensity) xi``: a slowly varying moment (intensity [N^2 m^2 / s])."""
    root = math.sqrt(intensity)
    info = {"intensity_N2m2_s": intensity}
    return WaveModel("random-walk", np.zeros((1, 1)), np.array([[root]]), np.ones((1, 1)), info)


def none_model() -> WaveModel:
    """No wave state: the filter takes the moment for white noise (or zero)."""
    return WaveModel("none", np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)))
