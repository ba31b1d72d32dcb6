"""What the container ship's controllers share: the Nomoto model, the heading PID, LQ, filters.

- :func:`nomoto`: the first-order Nomoto model ``r / delta = K / (1 + T s)`` of the ship's
  linearisation, with ``K = G(0)`` and ``T = -G'(0) / G(0)`` of the rudder-angle-to-yaw-rate
  transfer function ``G`` (for ``K (1 + T3 s) / ((1 + T1 s)(1 + T2 s))`` this is Nomoto's
  equivalent ``T = T1 + T2 - T3``; the roll coupling is inside ``G``).
- :func:`pid_gains`: the heading PID placed on it (Fossen 2021, the PID autopilot of the
  Nomoto model): with ``delta = -(Kp e + Kd r + Ki int e)`` the PD part gives
  ``T psi'' + (1 + K Kd) psi' + K Kp psi = 0``, natural frequency ``omega`` and damping
  ``zeta`` for ``Kp = T omega^2 / K`` and ``Kd = (2 zeta omega T - 1) / K`` (0 if negative),
  and ``Ki = Kp omega / 10`` (the integral an order slower).
- :class:`HeadingLaw`: that law with a conditional-integration anti-windup (no integration
  while the rudder is saturated in the direction the error pushes).
- :func:`dlqr`: the discrete LQ gain and Riccati solution.
- :class:`LowPass`, :class:`HighPass`: first-order discrete filters (``a = exp(-omega Ts)``),
  the classic band separation of rudder-roll damping: the heading loop sees the low-passed
  yaw states, the roll loop the high-passed roll states (Fossen 2021, rudder-roll damping; MSS
  ``exRRD2``'s 0.1 and 0.05 rad/s); :class:`BandWeighting` puts the same separation into a
  quadratic cost (the model augmented with the two filters) for the MPCs.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg

from finroll.controllers.ship4.problem import ShipControlProblem

__all__ = ["BandWeighting", "HeadingLaw", "HighPass", "LowPass", "dlqr", "nomoto", "pid_gains"]


def nomoto(problem: ShipControlProblem) -> tuple[float, float]:
    """``(K, T)`` [1/s, s] of the first-order Nomoto model (module docstring)."""
    lin = problem.linear_continuous
    names = lin.state_names
    idx = [names.index(k) for k in ("v", "r", "p", "phi")]
    A = lin.A[np.ix_(idx, idx)]
    b = lin.A[idx, names.index("delta")]
    c = np.zeros(len(idx))
    c[1] = 1.0
    x1 = np.linalg.solve(A, b)
    g0 = -float(c @ x1)
    g1 = -float(c @ np.linalg.solve(A, x1))  # G'(0) = -c A^-2 b
    return g0, -g1 / g0


def pid_gains(K: float, T: float, omega: float, zeta: float) -> tuple[float, float, float]:
    """``(Kp, Kd, Ki)`` [-, s, 1/s] of the heading PID (module docstring)."""
    kp = T * omega**2 / K
    kd = max((2.0 * zeta * omega * T - 1.0) / K, 0.0)
    return kp, kd, kp * omega / 10.0


class HeadingLaw:
    """``delta_c = -(Kp e + Kd r + Ki int e)``, saturated, with anti-windup (module docstring).

    Parameters
    ----------
    gains : (float, float, float)
        ``Kp`` [rad/rad], ``Kd`` [rad/(rad/s)], ``Ki`` [rad/(rad s)].
    Ts : float [s]
    limit : float [rad]
        The rudder limit.
    """

    def __init__(self, gains: tuple[float, float, float], Ts: float, limit: float) -> None:
        self.kp, self.kd, self.ki = gains
        self.Ts, self.limit = Ts, limit
        self.integral = 0.0

    def reset(self) -> None:
        """Forget the integral."""
        self.integral = 0.0

    def __call__(self, e: float, r: float) -> float:
        """The rudder command [rad] for heading error ``e`` [rad] and yaw rate ``r`` [rad/s]."""
        u = -(self.kp * e + self.kd * r + self.ki * self.integral)
        saturated = abs(u) >= self.limit and math.copysign(1.0, u) == -math.copysign(1.0, e)
        if not saturated:
            self.integral += e * self.Ts
        return min(max(u, -self.limit), self.limit)


def dlqr(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(K, P)``: ``u = -K x`` minimises ``sum x'Qx + u'Ru`` on ``x+ = A x + B u``."""
    P = linalg.solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


class LowPass:
    """``y_k = a y_k-1 + (1 - a) x_k``, ``a = exp(-omega Ts)``: unit gain at zero frequency."""

    def __init__(self, omega: float, Ts: float, n: int) -> None:
        self.a = math.exp(-omega * Ts)
        self.y = np.zeros(n)

    def reset(self, x: np.ndarray) -> None:
        """Start at rest on ``x`` (no transient from a non-zero start)."""
        self.y = np.array(x, dtype=float)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.y = self.a * self.y + (1.0 - self.a) * x
        return self.y


class HighPass:
    """``y = x + s``, ``s+ = a s + (a - 1) x``: ``(z - 1) / (z - a)``, zero gain at zero
    frequency, unit gain at high frequency."""

    def __init__(self, omega: float, Ts: float, n: int) -> None:
        self.a = math.exp(-omega * Ts)
        self.s = np.zeros(n)

    def reset(self, x: np.ndarray) -> None:
        """Start at rest: the current ``x`` passes (a step from rest)."""
        self.s = np.zeros_like(np.asarray(x, dtype=float))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        y = x + self.s
        self.s = self.a * self.s + (self.a - 1.0) * x
        return y


class BandWeighting:
    """The separation of the heading and roll bands inside a quadratic cost.

    The model ``x+ = A x + B u`` on ``[v, r, psi, p, phi, ...]`` is augmented with a low-pass
    filter of the yaw states ``[v, r, psi]`` (:class:`LowPass`: ``z_k = a z_k-1 + (1 - a)
    x_k``, so ``z+ = a z + (1 - a) S (A x + B u)``) and a high-pass filter of the roll states
    ``[p, phi]`` (:class:`HighPass`: ``y_k = x_k + s_k``, ``s+ = b s + (b - 1) x``); the
    heading weights ``(q_r, q_psi)`` act on ``z`` and the roll weights ``(q_p, q_phi)`` on
    ``y``. Either filter may be off (None): its weights act on the states themselves.

    Parameters
    ----------
    A, B : ndarray
        The model; its first five states are ``v, r, psi, p, phi``.
    q : (float, float, float, float)
        ``q_r, q_psi, q_p, q_phi``.
    lowpass, highpass : float or None [rad/s]
        The filters' corners.
    Ts : float [s]
    """

    def __init__(
        self,
        A: np.ndarray,
        B: np.ndarray,
        q: tuple[float, float, float, float],
        lowpass: float | None,
        highpass: float | None,
        Ts: float,
    ) -> None:
        n = A.shape[0]
        q_r, q_psi, q_p, q_phi = q
        self.low = None if lowpass is None else LowPass(lowpass, Ts, 3)
        self.high = None if highpass is None else HighPass(highpass, Ts, 2)
        nz, ns = 3 * (self.low is not None), 2 * (self.high is not None)
        N = n + nz + ns
        Aa, Ba = np.zeros((N, N)), np.zeros((N, B.shape[1]))
        Aa[:n, :n], Ba[:n] = A, B
        yaw, roll = np.eye(n)[:3], np.eye(n)[3:5]
        C_yaw, C_roll = np.zeros((3, N)), np.zeros((2, N))
        C_yaw[:, :n], C_roll[:, :n] = yaw, roll
        if self.low is not None:
            a = self.low.a
            Aa[n : n + 3, :n], Aa[n : n + 3, n : n + 3] = (1 - a) * yaw @ A, a * np.eye(3)
            Ba[n : n + 3] = (1 - a) * yaw @ B
            C_yaw = np.hstack([np.zeros((3, n)), np.eye(3), np.zeros((3, ns))])
        if self.high is not None:
            b = self.high.a
            k = n + nz
            Aa[k:, :n], Aa[k:, k:] = (b - 1) * roll, b * np.eye(2)
            C_roll[:, k:] = np.eye(2)
        self.A, self.B = Aa, Ba
        self.Q = C_yaw.T @ np.diag([0.0, q_r, q_psi]) @ C_yaw
        self.Q += C_roll.T @ np.diag([q_p, q_phi]) @ C_roll
        self._started = False

    def disturbance(self, E: np.ndarray) -> np.ndarray:
        """The augmented model's input matrix of the loads ``d`` entering the model as
        ``x+ = A x + B u + E d``: the low-pass filter sees them through ``A x + B u + E d``,
        the high-pass filter's state does not."""
        n = E.shape[0]
        Ea = np.zeros((self.A.shape[0], E.shape[1]))
        Ea[:n] = E
        if self.low is not None:
            Ea[n : n + 3] = (1.0 - self.low.a) * E[:3]
        return Ea

    def reset(self) -> None:
        """The filters start at rest on the next state they see."""
        self._started = False

    def augment(self, x: np.ndarray) -> np.ndarray:
        """The augmented state of the lateral deviations ``x`` (and advance the filters)."""
        if not self._started:
            if self.low is not None:
                self.low.reset(x[:3])
            if self.high is not None:
                self.high.reset(x[3:5])
            self._started = True
        parts = [x]
        if self.low is not None:
            parts.append(self.low(x[:3]).copy())
        if self.high is not None:
            parts.append(self.high.s.copy())
            self.high(x[3:5])
        return np.concatenate(parts)
