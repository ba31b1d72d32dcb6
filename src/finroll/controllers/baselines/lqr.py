"""``lqr``: discrete LQR on the linearised sampled plant, limited like ``pid``."""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.baselines.common import limit_command, resolve_u_max, u_max_option
from finroll.controllers.estimate import EstimatedWave
from finroll.controllers.options import WaveSourceOptions, options_class
from finroll.controllers.weights import WeightOptions, resolve_weights
from finroll.validate import Interval

__all__ = ["LQR", "LQROptions"]


@options_class
class LQROptions(WeightOptions, WaveSourceOptions):
    """Options of ``lqr``: the weight set, the wave source of the feed-forward, and its own."""

    u_max: float | None = u_max_option()
    feedforward_N: int = opt.integer(
        80,
        "Samples of the wave moment the feed-forward sums (40 s at Ts = 0.5 s).",
        unit="samples",
        within=Interval(1),
    )


class LQR(ControllerBase):
    """Discrete LQR on the linearised sampled plant, ``u = -K x``, limited like :class:`~.pid.PID`.

    ``K`` minimises ``sum_k x_k' Q x_k + R u_k^2`` subject to ``x+ = A x + B u`` with ``A, B``
    from ``problem.linear`` (the Jacobians of the discretised map at Ts), computed once with
    python-control's ``dlqr``; ``Q, R`` from the ``weights`` set and ``rho``
    (:mod:`..weights`). The default, Bryson's set, weighs the roll through its rate; its gain
    drives the fin to full stroke on the paper's resonant sea at ``rho`` about 1-3. The
    paper's set ``Q = diag(1, 0.1, 0.1)``, ``R = 0.01`` weighs a radian of roll against
    10 rad of fin, which with this weak fin gives little damping: on ``paper-printed``
    ``K = [0.1105, 1.879, 0.0826]`` (closed-loop roll damping 0.165 against 0.148 passive); on
    ``paper-consistent`` ``K = [0.0081, 0.2373, 0.0800]`` (0.1273 against 0.1271). Such gains
    stay clear of saturation: a free decay from the paper's 12 deg roll uses at most about
    7 deg of fin on ``paper-printed`` (mostly through the roll-rate gain) and 1 deg on
    ``paper-consistent``.

    With ``preview`` or ``wave_estimate`` the LQ-optimal feed-forward of the known wave
    moment sequence ``d_0 .. d_{N-1}`` (held over each sample, ``x+ = A x + B u + E d_k``) is
    added: ``u = -K x - sum_j g_j d_j`` with ``g_j = (R + B'PB)^-1 B' (A_cl')^j P E``,
    ``A_cl = A - B K`` (the cross term of the value function, ``v_k = A_cl' (P E d_k +
    v_{k+1})``, truncated at ``feedforward_N`` samples). For the free response of a wave model
    ``d_j = g' A_w^j w`` this is the LQ feed-forward of the wave state.

    Parameters
    ----------
    problem : ControlProblem
    **options
        :class:`LQROptions`: ``weights`` (``"bryson"``, ``"paper"`` or ``{Q, R}``,
        :mod:`..weights`), ``rho`` > 0 (multiplies ``R``), ``u_max`` [rad] in
        (0, alpha_sat] (None: alpha_sat), ``preview``, ``wave_estimate`` and
        ``feedforward_N``.

    Attributes
    ----------
    options : LQROptions
    K : ndarray, shape (1, 3)
        State feedback gain [rad/rad, rad/(rad/s), rad/rad].
    P : ndarray, shape (3, 3)
        Solution of the discrete algebraic Riccati equation: the optimal cost is ``x0' P x0``.
    poles : ndarray, shape (3,)
        Eigenvalues of ``A - B K`` (z-plane).
    Q, R : ndarray
        Weights in use, (3, 3) and (1, 1).
    feedforward_gains : ndarray, shape (feedforward_N,) or (0,)
        ``g_j`` [rad/(N m)]; empty without feed-forward.
    """

    name = "lqr"
    Options = LQROptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        w = resolve_weights(problem, o.weights, o.rho)
        self.Q, self.R = w.Q, np.array([[w.R]])
        self.u_max = resolve_u_max(problem, o.u_max)
        self.du_max = problem.limits.command_step(problem.Ts)
        K, P, poles = control.dlqr(problem.linear.A, problem.linear.B, self.Q, self.R)
        self.K = np.asarray(K, dtype=float).reshape(1, 3)
        self.P = np.asarray(P, dtype=float)
        self.poles = np.asarray(poles)
        self._wave = problem.preview if o.preview else None
        if o.wave_estimate:
            self.wave_source = self._wave = EstimatedWave()
        self.feedforward_gains = np.zeros(0)
        if self._wave is not None:
            self.feedforward_gains = self._feedforward(problem, o.feedforward_N)

    def _feedforward(self, problem: ControlProblem, n: int) -> np.ndarray:
        """The gains ``g_j`` of the class docstring, j < n."""
        lin = problem.linear
        B, E = lin.B, lin.E[:, 0]
        H = float(self.R[0, 0] + B[:, 0] @ self.P @ B[:, 0])
        Acl_T = (lin.A - B @ self.K).T
        v, gains = self.P @ E, np.empty(n)
        for j in range(n):
            gains[j] = float(B[:, 0] @ v) / H
            v = Acl_T @ v
        return gains

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        v = -float(self.K[0] @ x)
        if self._wave is not None:
            d = np.asarray(self._wave(t, self.feedforward_gains.size), dtype=float)
            v -= float(self.feedforward_gains @ d)
        u = limit_command(v, self.u_prev, self.u_max, self.du_max)
        return StepResult(u=u, status=Status.OK, info={"u_unlimited": v})
