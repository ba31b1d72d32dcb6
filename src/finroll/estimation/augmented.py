"""The discrete linear model a Kalman filter runs on: the plant augmented with a wave model.

State ``X = [phi, p, alpha_m, w]`` (``w`` the wave model's states), input ``u = alpha_c`` held
over the sample. One continuous linear system, discretised exactly (``expm`` with the held
input; Van Loan for the noise)::

    X' = [[A_c, E_c C_w], [0, A_w]] X + [B_c; 0] u + G xi,    d = C_w w
    y  = [phi, p, alpha_m (when measured)] + v

``A_c, B_c, E_c`` are the continuous Jacobians at the origin of finroll's CasADi model
(``problem.linear_continuous``). The wave drives the plant *inside* the sample through the
exact coupling block, so the filter's model is exact for a linear plant. ``G xi`` holds the
wave model's white noise, a white roll-moment noise beside it (model error and the part of
the spectrum the model leaves out) and a small noise on the fin angle (its saturations are
not in the linear model). An MPC holds ``d`` over each sample in ``x+ = A x + B u + E d_k``;
the moment it should hold is the *held-equivalent* ``d_k = g' A_w^k w`` with ``g`` the least
squares solution of ``E g' = A_aug[:3, w]`` (:meth:`AugmentedModel.prediction_matrix`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from finroll.controllers.base import ControlProblem
from finroll.estimation.wave_models import WaveModel, van_loan, zero_order_hold

__all__ = ["FIN_STATE_NOISE", "R_FLOOR", "AugmentedModel", "build_augmented"]

#: Intensity of the white noise on the fin angle state [rad^2/s]: the actuator's magnitude
#: and slew limits, which the linear model lacks.
FIN_STATE_NOISE = 1e-6
#: Variance floor of a perfect sensor channel [SI^2] (keeps the innovation covariance regular).
R_FLOOR = 1e-14


@dataclass(frozen=True, eq=False)
class AugmentedModel:
    """The discrete augmented model at ``Ts`` (module docstring).

    Attributes
    ----------
    A, B, Q : ndarray
        ``X+ = A X + B u + noise``, ``cov(noise) = Q``; shapes (n, n), (n,), (n, n).
    C, R : ndarray
        ``y = C X + v``, ``cov(v) = R``: rows phi, p and alpha_m when the fin is measured.
    wave : WaveModel
    Cd : ndarray, shape (n,)
        ``d = Cd X``: the wave moment at the sample instant [N m].
    g : ndarray, shape (nw,)
        Row of the held-equivalent moment over the coming sample (module docstring).
    Ts : float
        Sample time [s].
    Ac, Bc : ndarray
        The continuous augmented matrices (for the EKF and for checks).
    """

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    C: np.ndarray
    R: np.ndarray
    wave: WaveModel
    Cd: np.ndarray
    g: np.ndarray
    Ts: float
    Ac: np.ndarray
    Bc: np.ndarray

    @property
    def n(self) -> int:
        """Number of states, ``3 + nw``."""
        return int(self.A.shape[0])

    @property
    def nw(self) -> int:
        """Number of wave states."""
        return self.wave.nw

    @property
    def iw(self) -> slice:
        """The wave states in ``X``."""
        return slice(3, 3 + self.nw)

    @functools.lru_cache(maxsize=8)  # noqa: B019 - a few horizons per model, model lives long
    def prediction_matrix(self, N: int) -> np.ndarray:
        """Rows ``g' A_w^k``, k = 0..N-1, shape (N, nw): ``d_pred = M @ w`` [N m]."""
        Aw = self.A[self.iw, self.iw]
        rows = np.empty((N, self.nw))
        power = np.eye(self.nw)
        for k in range(N):
            rows[k] = self.g @ power
            power = Aw @ power
        rows.flags.writeable = False
        return rows


def build_augmented(
    problem: ControlProblem,
    wave: WaveModel,
    noise_std: tuple[float, float, float],
    *,
    fin_measured: bool = True,
    moment_noise: float = 0.0,
) -> AugmentedModel:
    """The augmented model of ``problem`` (a :class:`ControlProblem`) with ``wave``.

    Parameters
    ----------
    wave : WaveModel
        Shaping filter of the wave moment (:func:`~.wave_models.none_model` for none).
    noise_std : (float, float, float)
        White measurement noise of roll, rate and fin [rad, rad/s, rad]: ``R``.
    fin_measured : bool
        Whether the fin angle is a measurement.
    moment_noise : float
        Intensity of a white roll moment entering like the wave [N^2 m^2 s].
    """
    lin = problem.linear_continuous
    nw = wave.nw
    n = 3 + nw
    iw = slice(3, n)
    Ac = np.zeros((n, n))
    Ac[:3, :3] = lin.A
    Ac[:3, iw] = lin.E @ wave.Cc
    Ac[iw, iw] = wave.Ac
    Bc = np.zeros((n, 1))
    Bc[:3] = lin.B
    columns = []
    if nw:
        columns.append(np.concatenate([np.zeros(3), wave.Gc[:, 0]]))
    if moment_noise > 0.0:
        columns.append(np.concatenate([lin.E[:, 0] * np.sqrt(moment_noise), np.zeros(nw)]))
    fin = np.zeros(n)
    fin[2] = np.sqrt(FIN_STATE_NOISE)
    columns.append(fin)
    _, Q = van_loan(Ac, np.array(columns).T, problem.Ts)
    A, B_held = zero_order_hold(Ac, Bc, problem.Ts)
    B = B_held[:, 0]
    rows = 3 if fin_measured else 2
    C = np.eye(n)[:rows]
    R = np.diag(np.maximum(np.square(noise_std[:rows]), R_FLOOR))
    Cd = np.zeros(n)
    Cd[iw] = wave.Cc[0]
    E_held = problem.linear.E  # finroll's RK4 discretisation with the moment held
    g = np.linalg.lstsq(E_held, A[:3, iw], rcond=None)[0][0] if nw else np.zeros(0)
    return AugmentedModel(A, B, Q, C, R, wave, Cd, g, problem.Ts, Ac, Bc)
