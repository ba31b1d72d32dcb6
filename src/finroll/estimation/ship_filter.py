"""``kalman`` on the container ship: the lateral model augmented with the loads' wave model.

State ``X = [x_lat, w]``: the lateral deviations ``x_lat = [v, r, psi, p, phi, delta
(, alpha_m)]`` from straight running (:class:`~finroll.controllers.ship4.problem.LateralModel`)
and the states ``w`` of the wave model of the three loads
(:mod:`finroll.estimation.ship_waves`); input ``u = [delta_c (, alpha_c)]`` held over the
sample. One continuous linear system, discretised exactly as the 1-DOF filter's
(:mod:`finroll.estimation.augmented`: ``expm`` with the held input, Van Loan for the noise)::

    X' = [[A_c, E_c C_w], [0, A_w]] X + [B_c; 0] u + G xi,    [Y_w, K_w, N_w] = C_w w
    y  = [r, psi, p, phi, delta (, alpha_m)] + v

``A_c, B_c, E_c`` are the lateral rows and columns of the continuous linearisation
(``problem.linear_continuous``). ``G xi``: the wave model's white noise, a white noise on
each load beside it (``moment_noise_frac`` times the load's variance times ``Ts``: model
error and the part the model leaves out) and a small noise on each servo angle (its limits
are not in the linear model). The sway velocity is never measured: the filter infers it.
The measured channels are those of :class:`~finroll.simulation.sensors.ShipSensors` with the
``[sensors]`` white noise in ``R``; without ``[sensors]`` the same channels read the true
state (a variance floor).

The estimate given to the controllers is the whole state vector: the lateral states from
the filter, the surge speed, the shaft speed and the position at the operating point (the
linear model's straight running; none of the lateral controllers reads them). Its
predictor gives the held-equivalent loads over the next ``n`` samples, shape ``(n, 3)``: the
``d_k`` of the MPC's ``x+ = A x + B u + E d_k``, ``d_k = g A_w^k w`` with ``g`` the least
squares solution of ``E g = A_aug[:nl, w]`` (as the 1-DOF filter's).
"""

from __future__ import annotations

import functools
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from finroll.controllers.estimate import Estimate
from finroll.estimation.augmented import FIN_STATE_NOISE, R_FLOOR
from finroll.estimation.kalman import kalman_gain
from finroll.estimation.wave_models import WaveModel, van_loan, zero_order_hold

__all__ = [
    "MEASURED",
    "SHIP_CHANNELS",
    "ShipAugmentedModel",
    "ShipKalmanFilter",
    "build_ship_augmented",
]

#: The measured channels of the container ship, in the order their white noise is drawn
#: (:class:`~finroll.simulation.sensors.ShipSensors`), with the ``[sensors]`` field
#: (:class:`~finroll.scenario.sensing.SensorSpec`) of each one's standard deviation.
SHIP_CHANNELS = (
    ("phi", "roll_noise_std"),
    ("p", "rate_noise_std"),
    ("r", "yaw_rate_noise_std"),
    ("psi", "heading_noise_std"),
    ("delta", "rudder_noise_std"),
    ("alpha_m", "fin_noise_std"),
)
#: The lateral states a ship's sensors measure (the fin angle only when fitted and measured).
MEASURED = ("r", "psi", "p", "phi", "delta", "alpha_m")


@dataclass(frozen=True, eq=False)
class ShipAugmentedModel:
    """The discrete augmented lateral model at ``Ts`` (module docstring).

    Attributes
    ----------
    A, B, Q : ndarray
        ``X+ = A X + B u + noise``; shapes (n, n), (n, m), (n, n).
    C, R : ndarray
        ``y = C X + v``: rows the :attr:`measured` lateral states.
    wave : WaveModel
        Three outputs (the loads).
    Cd : ndarray, shape (3, n)
        The loads at the sample instant [N, N m, N m].
    g : ndarray, shape (3, nw)
        The held-equivalent loads over the coming sample (module docstring).
    states, measured : tuple of str
        The lateral states, and those measured.
    Ts : float [s]
    Ac, Bc : ndarray
        The continuous augmented matrices.
    """

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    C: np.ndarray
    R: np.ndarray
    wave: WaveModel
    Cd: np.ndarray
    g: np.ndarray
    states: tuple[str, ...]
    measured: tuple[str, ...]
    Ts: float
    Ac: np.ndarray
    Bc: np.ndarray

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def nl(self) -> int:
        """Number of lateral states."""
        return len(self.states)

    @property
    def nw(self) -> int:
        """Number of wave states."""
        return self.wave.nw

    @property
    def iw(self) -> slice:
        """The wave states in ``X``."""
        return slice(self.nl, self.nl + self.nw)

    @functools.lru_cache(maxsize=8)  # noqa: B019 - a few horizons per model, model lives long
    def prediction_matrix(self, N: int) -> np.ndarray:
        """``g A_w^k``, k = 0..N-1, shape (N, 3, nw): ``loads_pred = M @ w``."""
        Aw = self.A[self.iw, self.iw]
        out = np.empty((N, 3, self.nw))
        power = np.eye(self.nw)
        for k in range(N):
            out[k] = self.g @ power
            power = Aw @ power
        out.flags.writeable = False
        return out


def build_ship_augmented(
    problem: Any,
    wave: WaveModel,
    noise_std: dict[str, float],
    load_noise: np.ndarray,
) -> ShipAugmentedModel:
    """The augmented lateral model of ``problem`` (a ``ShipControlProblem``) with ``wave``.

    Parameters
    ----------
    wave : WaveModel
        Three outputs ``[Y_w, K_w, N_w]``; no state for none.
    noise_std : dict
        White measurement noise of each measured lateral state [SI] (its keys are measured).
    load_noise : ndarray, shape (3,)
        Intensities of the white loads beside the wave model [N^2 s, N^2 m^2 s, N^2 m^2 s].
    """
    lat, lin = problem.lateral, problem.linear_continuous
    rows, cols = list(lat.states), list(lat.inputs)
    Al, Bl, El = lin.A[np.ix_(rows, rows)], lin.B[np.ix_(rows, cols)], lin.E[rows, :]
    nl, nw, m = len(rows), wave.nw, len(cols)
    n = nl + nw
    iw = slice(nl, n)
    Ac, Bc = np.zeros((n, n)), np.zeros((n, m))
    Ac[:nl, :nl], Ac[:nl, iw], Ac[iw, iw] = Al, El @ wave.Cc, wave.Ac
    Bc[:nl] = Bl
    columns = [np.concatenate([np.zeros(nl), wave.Gc[:, 0]])] if nw else []
    columns += [
        np.concatenate([El[:, i] * np.sqrt(q), np.zeros(nw)])
        for i, q in enumerate(load_noise)
        if q > 0.0
    ]
    for servo in ("delta", "alpha_m"):
        if servo in lat.state_names:
            col = np.zeros(n)
            col[lat.index(servo)] = np.sqrt(FIN_STATE_NOISE)
            columns.append(col)
    _, Q = van_loan(Ac, np.array(columns).T, problem.Ts)
    A, B = zero_order_hold(Ac, Bc, problem.Ts)
    measured = tuple(k for k in lat.state_names if k in noise_std)
    C = np.eye(n)[[lat.index(k) for k in measured]]
    R = np.diag(np.maximum(np.square([noise_std[k] for k in measured]), R_FLOOR))
    Cd = np.zeros((3, n))
    Cd[:, iw] = wave.Cc
    g = np.linalg.lstsq(lat.E, A[:nl, iw], rcond=None)[0] if nw else np.zeros((3, 0))
    return ShipAugmentedModel(
        A, B, Q, C, R, wave, Cd, g, lat.state_names, measured, problem.Ts, Ac, Bc
    )


class ShipKalmanFilter:
    """``kalman`` on the container ship: steady-state gain on a :class:`ShipAugmentedModel`.

    The 1-DOF filter's form (:class:`~finroll.estimation.kalman.KalmanFilter`): predict and
    correct fused into ``X+ = F X + G u + M y``, started from the first measurement (the
    measured lateral states from it, the sway velocity and the wave states zero), a
    measurement delay handled by running ``delay`` samples behind and predicting forward.

    Parameters
    ----------
    model : ShipAugmentedModel
    problem : ShipControlProblem
        The operating point and the state and command layout.
    delay : int
        Measurement delay [samples].
    """

    name = "kalman"
    needs_truth = False

    def __init__(self, model: ShipAugmentedModel, problem: Any, delay: int = 0) -> None:
        self.model, self.problem = model, problem
        self.P, self.M = kalman_gain(model)  # type: ignore[arg-type]  # the same fields
        IMC = np.eye(model.n) - self.M @ model.C
        self._F, self._G = IMC @ model.A, IMC @ model.B
        lat = problem.lateral
        self._x_op, self._u_op = (np.asarray(a, dtype=float) for a in problem.operating_point)
        self._states, self._inputs = list(lat.states), list(lat.inputs)
        self._measured = [lat.index(k) for k in model.measured]
        self.delay = int(delay)
        self._history: deque[np.ndarray] = deque(maxlen=self.delay + 1)
        self.X = np.zeros(model.n)
        self._started = False

    @property
    def has_wave(self) -> bool:
        """True with a wave model (``wave_model`` not "none")."""
        return self.model.nw > 0

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the run: the next ``update`` starts from its measurement."""
        self.X = np.zeros(self.model.n)
        self._started = False
        self._history.clear()

    def _measurement(self, y: np.ndarray) -> np.ndarray:
        """The measured lateral deviations of a measurement over the whole state."""
        dx = self.problem.lateral_state(np.where(np.isfinite(y), y, self._x_op))
        return np.asarray(dx[self._measured])

    def update(
        self, y: np.ndarray, u_applied: np.ndarray, t: float, truth: np.ndarray | None = None
    ) -> Estimate:
        """The estimate at ``t`` from ``y`` (over the whole state) and the applied command."""
        z = self._measurement(np.asarray(y, dtype=float))
        u = np.asarray(u_applied, dtype=float)[self._inputs] - self._u_op[self._inputs]
        self._history.append(u)
        if not self._started:
            self.X = np.zeros(self.model.n)
            self.X[self._measured] = z
            self._started = True
        else:
            self.X = self._F @ self.X + self._G @ self._history[0] + self.M @ z
        X = self.X
        for uk in list(self._history)[1:]:
            X = self.model.A @ X + self.model.B @ uk
        return self._estimate(X, t)

    def _estimate(self, X: np.ndarray, t: float) -> Estimate:
        m = self.model
        x = self._x_op.copy()
        x[self._states] += X[: m.nl]
        if m.nw == 0:
            return Estimate(t, x, n_loads=3)
        w = X[m.iw].copy()
        loads = m.Cd @ X
        predictor = functools.partial(_predict, m, w)
        return Estimate(t, x, float(loads[1]), w, predictor, n_loads=3, loads=loads)


def _predict(model: ShipAugmentedModel, w: np.ndarray, n: int) -> np.ndarray:
    """Held-equivalent loads over the next ``n`` samples, shape (n, 3)."""
    if n <= 0:
        return np.zeros((0, 3))
    return model.prediction_matrix(n) @ w
