"""The measurement of a run: what the sensors of ``[sensors]`` report of the true state.

Each channel of ``y_k = [phi_m, p_m, alpha_m_m]`` at sample k is

    the true value ``delay`` samples ago  ->  first-order filter (its bandwidth)
    + bias (constant + random walk) + white noise

All sensor errors are drawn before the run from one ``numpy.random.default_rng(seed)`` in a
fixed order (white noise of roll, rate and fin per sample; then the two walks), so they do
not depend on the closed loop: every controller of one comparison sees the identical errors.
An absent fin channel (``fin_measured = false``) reads NaN.

The first-order filter ``tau y' = -y + x`` (``tau = 1 / (2 pi f_c)``) is sampled exactly for
an input linear over the sample (first-order hold), so a filter much faster than ``Ts`` is a
small delay and not an error of the discretisation.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from finroll.estimation.ship_filter import SHIP_CHANNELS
from finroll.scenario.sensing import SensorSpec

__all__ = ["SHIP_CHANNELS", "Sensors", "ShipSensors"]


def _foh_filter(bandwidth_hz: float | None, Ts: float) -> tuple[float, float, float]:
    """``(a, b0, b1)`` of ``y_{k+1} = a y_k + b0 x_k + b1 x_{k+1}``; (0, 0, 1) for no filter."""
    if bandwidth_hz is None:
        return 0.0, 0.0, 1.0
    tau = 1.0 / (2.0 * math.pi * bandwidth_hz)
    a = math.exp(-Ts / tau)
    b1 = 1.0 - tau / Ts * (1.0 - a)
    return a, (1.0 - a) - b1, b1


class Sensors:
    """Seeded sensor errors of one run and the measurement of the true states.

    Parameters
    ----------
    spec : SensorSpec
    n : int
        Samples of the run.
    Ts : float
        Sample time [s].

    Attributes
    ----------
    noise : ndarray, shape (n, 3)
        White noise of each sample [rad, rad/s, rad].
    bias : ndarray, shape (n, 3)
        Bias of each sample (constant plus random walk; none on the fin channel).
    """

    def __init__(self, spec: SensorSpec, n: int, Ts: float) -> None:
        self.spec, self.n, self.Ts = spec, n, Ts
        rng = np.random.default_rng(spec.sensor_seed)
        white = rng.standard_normal((n, 3))
        walk = rng.standard_normal((n, 2))
        self.noise = white * np.array(spec.white_std)
        steps = walk * math.sqrt(Ts) * np.array([spec.roll_bias_walk, spec.rate_bias_walk])
        self.bias = np.zeros((n, 3))
        self.bias[:, :2] = np.array([spec.roll_bias, spec.rate_bias]) + np.cumsum(steps, axis=0)
        filters = [_foh_filter(bw, Ts) for bw in (spec.roll_bandwidth, spec.rate_bandwidth)]
        filters.append(_foh_filter(None, Ts))
        self._a, self._b0, self._b1 = (np.array(c) for c in zip(*filters, strict=True))
        self._absent = np.array([False, False, not spec.fin_measured])
        self.reset()

    def reset(self) -> None:
        """Forget the measured history (a new run)."""
        self._history: deque[np.ndarray] = deque(maxlen=self.spec.delay_samples + 1)
        self._filtered: np.ndarray | None = None
        self._previous: np.ndarray | None = None

    def measure(self, k: int, x_true: np.ndarray) -> np.ndarray:
        """The measurement ``y_k`` of the true state ``x_k`` (call once per sample, in order).

        Returns
        -------
        ndarray, shape (3,)
            ``[phi_m, p_m, alpha_m_m]`` [rad, rad/s, rad]; NaN for an absent fin channel.
        """
        self._history.append(np.array(x_true, dtype=float))
        raw = self._history[0]  # delay samples ago (the first state until then)
        if self._filtered is None:
            self._filtered = raw.copy()  # the filters start settled on the first value
        else:
            self._filtered = self._a * self._filtered + self._b0 * self._previous + self._b1 * raw
        self._previous = raw
        y = self._filtered + self.bias[k] + self.noise[k]
        y[self._absent] = math.nan
        return y


class ShipSensors(Sensors):
    """The sensors of the container ship: the same errors on its state vector.

    The measured channels (:data:`SHIP_CHANNELS`): roll and roll rate from the IMU (with the
    ``[sensors]`` roll and rate biases, walks and bandwidths), yaw rate (the IMU's yaw gyro),
    heading (gyrocompass), rudder angle and, with fins, fin angle (the transmitters); white
    noise on each, every channel ``delay_samples`` late. The surge and sway velocities, the
    position and the shaft speed are not measured (NaN), nor the fin angle when
    ``fin_measured`` is false. The errors are drawn before the run from
    ``default_rng(seed)``: white noise of the six channels per sample, then the two walks.

    Parameters
    ----------
    spec : SensorSpec
    n : int
        Samples of the run.
    Ts : float
        Sample time [s].
    state_names : tuple of str
        The ship's state (:func:`finroll.plant.son_nomoto.model.state_names`).
    """

    def __init__(self, spec: SensorSpec, n: int, Ts: float, state_names: tuple[str, ...]) -> None:
        self.spec, self.n, self.Ts = spec, n, Ts
        nx = len(state_names)
        rng = np.random.default_rng(spec.sensor_seed)
        white = rng.standard_normal((n, len(SHIP_CHANNELS)))
        walk = rng.standard_normal((n, 2))
        self.noise = np.zeros((n, nx))
        self._absent = np.ones(nx, dtype=bool)
        for j, (name, std) in enumerate(SHIP_CHANNELS):
            if name in state_names and not (name == "alpha_m" and not spec.fin_measured):
                i = state_names.index(name)
                self.noise[:, i] = white[:, j] * getattr(spec, std)
                self._absent[i] = False
        iphi, ip = state_names.index("phi"), state_names.index("p")
        steps = walk * math.sqrt(Ts) * np.array([spec.roll_bias_walk, spec.rate_bias_walk])
        self.bias = np.zeros((n, nx))
        self.bias[:, [iphi, ip]] = np.array([spec.roll_bias, spec.rate_bias]) + np.cumsum(
            steps, axis=0
        )
        self._a, self._b0, self._b1 = np.zeros(nx), np.zeros(nx), np.ones(nx)
        for i, bw in ((iphi, spec.roll_bandwidth), (ip, spec.rate_bandwidth)):
            self._a[i], self._b0[i], self._b1[i] = _foh_filter(bw, Ts)
        self.reset()

    @property
    def measured(self) -> np.ndarray:
        """Mask of the measured channels over the state, shape (nx,)."""
        return ~self._absent
