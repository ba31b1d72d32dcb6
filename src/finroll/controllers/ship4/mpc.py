"""``rrd-mpc`` and ``rrd-fins-mpc``: linear MPC of heading and roll with the rudder (and fins).

One condensed QP per sample (OSQP; the states eliminated, the commands the only unknowns:
the sparse form with the band filters' states took OSQP thousands of iterations, the condensed
one tens) on the discrete lateral model of the container ship
(:class:`~finroll.controllers.ship4.problem.LateralModel`): ``rrd-mpc`` the rudder's
(states ``[v, r, psi, p, phi, delta]``, command ``delta_c``; fins, if any, held at zero),
``rrd-fins-mpc`` the rudder's and the fins' together (``+ alpha_m``, ``+ alpha_c``: the
allocation between the two is inside the optimisation). Over a horizon of ``N`` samples

    min  sum_{k=1}^{N-1} x_k' Q x_k + x_N' P x_N + sum_{k=0}^{N-1} u_k' R u_k
    s.t. x_{k+1} = A x_k + B u_k,                 x_0 the estimated state,
         |delta_c,k| <= delta_max,                 |alpha_c,k| <= alpha_sat,
         |delta_c,k - delta_k| <= T_R delta'_max,  |alpha_c,k - alpha_m,k| <= T_e alpha'_max

with ``Q = diag(0, q_r, q_psi, q_p, q_phi, 0[, 0])``, ``R = rho diag(r_rudder[, r_fin])``
(the weights of ``rrd-lq`` and ``fins-lq``) and ``P`` the Riccati solution of the same
weights (the unconstrained tail).

The separation of the heading and roll bands, inside the cost
(:class:`~finroll.controllers.ship4.common.BandWeighting`): the heading and yaw-rate weights
act on the yaw states low-passed at ``lowpass`` (0.1 rad/s) and the roll weights on the roll
states high-passed at ``highpass`` (0.05 rad/s), ``rrd-lq``'s corners, the model augmented
with the two filters (their states run on the estimated states): the optimiser keeps the
heading at low frequencies and leaves the wave-frequency yaw alone, and damps the roll
without a steady heel, as ``rrd-lq``'s filtered feedback does (none: the weights on the
states themselves).

The rate constraint is the rudder's rate limit exactly: the servo
``T_R delta' = delta_c - delta`` turns at ``(delta_c - delta) / T_R`` at the start of a
sample and slower after (its largest rate), so keeping ``|delta_c - delta| <= T_R delta'_max``
keeps the truth's servo off its rate limit and in the linear range the model predicts (the
same for the fins' actuator).

The wave: by default the MPC predicts none (``d = 0`` over the horizon). With
``wave_estimate = true`` and an estimator with a wave model (``kalman``,
:mod:`finroll.estimation.ship_filter`) the prediction is ``x_{k+1} = A x_k + B u_k + E d_k``
with ``d_k`` the estimate's held-equivalent loads ``[Y_w, K_w, N_w]`` over the horizon, as
the 1-DOF MPCs take the estimated wave: the loads move only the QP's linear term
(``F x_0 + F_d D``) and the rate rows' right-hand sides.

A solve that OSQP does not finish to its tolerance is applied when usable (INACCURATE);
otherwise (INFEASIBLE, FAILED) the fallback is the unconstrained LQ gain of the same weights,
clipped to the limits (``info["fallback"] = "lq"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import osqp
from scipy import linalg, sparse

from finroll.controllers import options as opt
from finroll.controllers.base import Status, StepResult
from finroll.controllers.estimate import EstimatedWave
from finroll.controllers.options import Options, options_class
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.common import BandWeighting, dlqr
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.errors import ParameterError
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["RRDMPC", "RRDFinsMPC", "ShipMPCOptions"]

_STATUS = {1: Status.OK, 2: Status.INACCURATE, 3: Status.INFEASIBLE, 4: Status.INFEASIBLE}
_STATUS |= {7: Status.INACCURATE, 8: Status.INACCURATE}


@options_class
class ShipMPCOptions(Options):
    """Options of ``rrd-mpc`` and ``rrd-fins-mpc``."""

    q_psi: float = opt.real(
        1.0, "Weight on the heading error.", unit="1/rad^2", within=Interval(0.0, lo_open=True)
    )
    q_r: float = opt.real(1000.0, "Weight on the yaw rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_p: float = opt.real(1000.0, "Weight on the roll rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_phi: float = opt.real(10.0, "Weight on the roll angle.", unit="1/rad^2", within=NON_NEGATIVE)
    r_rudder: float = opt.real(
        5.0, "Weight on the rudder command.", unit="1/rad^2", within=POSITIVE
    )
    r_fin: float = opt.real(
        5.0, "Weight on the fin command (rrd-fins-mpc).", unit="1/rad^2", within=POSITIVE
    )
    rho: float = opt.real(
        1.0, "Multiplies the command weights: the effort knob (smaller: more).", within=POSITIVE
    )
    horizon: int = opt.integer(20, "Prediction horizon N.", unit="samples", within=Interval(2, 200))
    rate_limit: bool = opt.flag(True, "Keep the servos off their rate limits (constraint).")
    lowpass: float | None = opt.real(
        0.1,
        "Corner of the low-pass on the yaw states the heading weights act on; none: off.",
        unit="rad/s",
        within=Interval(0.0, 10.0, lo_open=True),
        optional=True,
    )
    highpass: float | None = opt.real(
        0.05,
        "Corner of the high-pass on the roll states the roll weights act on; none: off.",
        unit="rad/s",
        within=Interval(0.0, 10.0, lo_open=True),
        optional=True,
    )
    wave_estimate: bool = opt.flag(
        False,
        "Predict with the estimator's loads (needs an estimator with a wave model, e.g. "
        "estimator=kalman); false: no wave over the horizon.",
    )
    eps_abs: float = opt.real(1e-6, "OSQP's absolute tolerance.", within=POSITIVE)
    eps_rel: float = opt.real(1e-6, "OSQP's relative tolerance.", within=POSITIVE)
    max_iter: int = opt.integer(4000, "OSQP's iteration limit.", within=Interval(1))


class _ShipMPC(ShipControllerBase):
    """The sparse QP of the module docstring, built once; bounds updated per step."""

    Options = ShipMPCOptions
    fins = False

    def __init__(self, problem: ShipControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        if self.fins and not problem.params.has_fins:
            raise ParameterError(
                "plant", problem.params.name, "a ship with fins (preset son-nomoto-fins)"
            )
        super().__init__(problem)
        lat, lim = problem.lateral, problem.limits
        states = ("v", "r", "psi", "p", "phi", "delta") + (("alpha_m",) if self.fins else ())
        inputs = ("delta_c",) + (("alpha_c",) if self.fins else ())
        A, B, E = lat.select(states, inputs)
        self._rows = [lat.index(k) for k in states]
        n, m, N = len(states), len(inputs), o.horizon
        self._band = BandWeighting(
            A, B, (o.q_r, o.q_psi, o.q_p, o.q_phi), o.lowpass, o.highpass, problem.Ts
        )
        A, B, Q = self._band.A, self._band.B, self._band.Q
        self._E = self._band.disturbance(E)
        if o.wave_estimate:
            self.wave_source = EstimatedWave(n_loads=3)
        n = A.shape[0]
        R = o.rho * np.diag(np.array([o.r_rudder] + ([o.r_fin] if self.fins else [])))
        self.K, P = dlqr(A, B, Q, R)
        self._n, self._m, self._N = n, m, N
        self._umax = np.array([lim.rudder_max] + ([lim.fin_max] if self.fins else []))
        step = np.array([lim.rudder_step] + ([lim.fin_step] if self.fins else []))
        self._step_max = step if o.rate_limit else np.full(m, np.inf)
        self._servo = [states.index("delta")] + ([states.index("alpha_m")] if self.fins else [])
        self._setup(A, B, Q, P, R)

    def _setup(
        self, A: np.ndarray, B: np.ndarray, Q: np.ndarray, P: np.ndarray, R: np.ndarray
    ) -> None:
        """The condensed QP in the commands ``U = [u_0 .. u_N-1]`` (module docstring).

        The predicted states are ``X = Phi x_0 + G U``; the cost ``U' H U / 2 + (F x_0)' U``
        and the rate rows ``u_k - S x_k`` (``k >= 1``) have constant matrices, only their
        right-hand sides move with ``x_0``.
        """
        n, m, N = self._n, self._m, self._N
        powers = [np.eye(n)]
        for _ in range(N):
            powers.append(A @ powers[-1])
        phi = np.vstack(powers[1:])  # block k: A^(k+1), the state x_(k+1)
        gamma = np.zeros((N * n, N * m))
        for k in range(N):
            for j in range(k + 1):
                gamma[k * n : (k + 1) * n, j * m : (j + 1) * m] = powers[k - j] @ B
        weights = linalg.block_diag(*([Q] * (N - 1)), P)
        hessian = 2.0 * (gamma.T @ weights @ gamma + np.kron(np.eye(N), R))
        self._F = 2.0 * gamma.T @ weights @ phi
        nd = self._E.shape[1]  # the loads: the same convolution with E instead of B
        gamma_d = np.zeros((N * n, N * nd))
        for k in range(N):
            for j in range(k + 1):
                gamma_d[k * n : (k + 1) * n, j * nd : (j + 1) * nd] = powers[k - j] @ self._E
        self._Fd = 2.0 * gamma.T @ weights @ gamma_d
        select = np.zeros((m, n))
        for j, i in enumerate(self._servo):
            select[j, i] = 1.0
        # u_k - S x_k = (E_k - S G_(k-1)) U - S Phi_(k-1) x_0, k = 1..N-1
        rate = np.zeros(((N - 1) * m, N * m))
        self._rate_x = np.zeros(((N - 1) * m, n))
        self._rate_d = np.zeros(((N - 1) * m, N * nd))
        for k in range(1, N):
            rows = slice((k - 1) * m, k * m)
            rate[rows, k * m : (k + 1) * m] = np.eye(m)
            rate[rows] -= select @ gamma[(k - 1) * n : k * n]
            self._rate_x[rows] = select @ phi[(k - 1) * n : k * n]
            self._rate_d[rows] = select @ gamma_d[(k - 1) * n : k * n]
        self._Aqp = sparse.csc_matrix(np.vstack([np.eye(N * m), rate]))
        big = osqp.constant("OSQP_INFTY")
        self._l = np.concatenate(
            [np.tile(-self._umax, N), np.tile(-np.minimum(self._step_max, big), N - 1)]
        )
        self._u = -self._l.copy()
        self._solver = osqp.OSQP()
        o = self.options
        self._setup_args = (
            sparse.csc_matrix(np.triu(hessian)),
            np.zeros(N * m),
            self._Aqp,
            self._l,
            self._u,
        )
        self._settings = dict(
            eps_abs=o.eps_abs,
            eps_rel=o.eps_rel,
            max_iter=o.max_iter,
            polishing=False,  # OSQP prints a line per solve when nothing is active
            warm_starting=True,
            adaptive_rho_interval=25,
            check_termination=5,
            verbose=False,
        )
        self._solver.setup(*self._setup_args, **self._settings)

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """The heading filter starts at rest on the first state it sees; OSQP is set up
        afresh (its warm start and adapted step size kept nothing of the last run)."""
        super().reset(x0, t0)
        self._band.reset()
        self._solver = osqp.OSQP()
        self._solver.setup(*self._setup_args, **self._settings)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        m, N = self._m, self._N
        x0 = self._band.augment(self.problem.lateral_state(x)[self._rows])
        lo, hi = self._l.copy(), self._u.copy()
        moved = self._rate_x @ x0  # S x_k's free response
        q = self._F @ x0
        if self.wave_source is not None:  # the estimated loads over the horizon
            D = np.asarray(self.wave_source(t, N), dtype=float).reshape(-1)
            q += self._Fd @ D
            moved += self._rate_d @ D
        lo[N * m :] += moved
        hi[N * m :] += moved
        servo0 = x0[self._servo]
        first = slice(0, m)
        lo[first] = np.maximum(-self._umax, servo0 - self._step_max)
        hi[first] = np.minimum(self._umax, servo0 + self._step_max)
        self._solver.update(q=q, l=lo, u=hi)
        res = self._solver.solve(raise_error=False)
        status = _STATUS.get(int(res.info.status_val), Status.FAILED)
        try:
            u0 = np.asarray(res.x, dtype=float)[first]
        except (TypeError, ValueError, IndexError):  # no primal iterate
            u0 = np.full(m, np.nan)
        info: dict[str, Any] = {"osqp_status": str(res.info.status)}
        if status.is_failure or not np.isfinite(u0).all():
            status = Status.FAILED if not status.is_failure else status
            u0 = np.clip(-self.K @ x0, lo[first], hi[first])
            info["fallback"] = "lq"
        fin = float(u0[1]) if self.fins else 0.0
        solver_time = float(res.info.solve_time + res.info.update_time)
        return StepResult(
            self.clip(float(u0[0]), fin),  # type: ignore[arg-type]
            status,
            solver_time=solver_time,
            iterations=int(res.info.iter),
            info=info,
        )


class RRDMPC(_ShipMPC):
    """Linear MPC of heading and roll with the rudder, rate-limited (module docstring)."""

    name = "rrd-mpc"
    actuators = "rudder"


class RRDFinsMPC(_ShipMPC):
    """Linear MPC of heading and roll with the rudder and the fins in one QP."""

    name = "rrd-fins-mpc"
    actuators = "fins+rudder"
    fins = True
