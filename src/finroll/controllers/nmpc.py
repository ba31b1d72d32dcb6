"""``nmpc-ipopt``: nonlinear MPC by multiple shooting on the CasADi model, solved by IPOPT.

The prediction model is ``problem.discrete`` (the RK4 map ``F`` of the smooth model: stall lift
curve, quadratic damping, quintic restoring moment, actuator lag); the stall limit is imposed on
the nonlinear ``alpha_e = alpha_m -/+ atan(R_f p / V)`` (``model.effective_angle``). The NLP is
built once as an expanded SX ``nlpsol`` whose parameters are the measured state, the last
applied command and the wave preview; each step warm-starts IPOPT from the shifted previous
primal and dual solution. Problem statement: :mod:`.mpc_common`.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.mpc_common import (
    MPCSettings,
    Plan,
    clip_command,
    parse_options,
    preview_moment,
    shift_index,
)
from finroll.errors import ParameterError

__all__ = ["IPOPT_DEFAULTS", "NonlinearMPC", "ipopt_status"]

#: Defaults of ``nmpc-ipopt``'s own options: IPOPT's ``tol`` and ``max_iter``.
IPOPT_DEFAULTS: dict[str, Any] = {"tol": 1e-8, "max_iter": 200}

#: IPOPT options for a warm start: keep the given point and multipliers (push them off the
#: bounds by only 1e-6) and let the barrier parameter follow the (already small)
#: complementarity (a warm start near the solution is ruined by the monotone mu_init = 0.1).
#: Measured on the paper's case: mean 2.1 iterations per step against 7.7 from a cold start
#: (which with ``mu_strategy = "adaptive"`` alone still needs 7.6).
_WARM_OPTIONS = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-6,
    "warm_start_bound_frac": 1e-6,
    "warm_start_slack_bound_push": 1e-6,
    "warm_start_slack_bound_frac": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
    "mu_strategy": "adaptive",
}

_OK = {"Solve_Succeeded"}
_ACCEPTABLE = {"Solved_To_Acceptable_Level", "Feasible_Point_Found"}
_LIMITS = {"Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded"}
_INFEASIBLE = {"Infeasible_Problem_Detected"}


def ipopt_status(return_status: str, violation: float, u0: float) -> Status:
    """Map IPOPT's ``return_status`` to a :class:`Status`.

    Succeeded is OK; solved to the acceptable level is INACCURATE; an iteration or time limit
    is INACCURATE when the iterate satisfies the constraints to 1e-6 (the first move is then
    used, clipped) and FAILED otherwise; infeasibility detected is INFEASIBLE; anything else, or
    a non-finite first move, is FAILED.

    Parameters
    ----------
    return_status : str
        ``solver.stats()["return_status"]``.
    violation : float
        Largest constraint violation of the returned iterate (states in rad, rad/s).
    u0 : float
        The returned first move [rad].
    """
    if not np.isfinite(u0):
        return Status.FAILED
    if return_status in _OK:
        return Status.OK
    if return_status in _ACCEPTABLE:
        return Status.INACCURATE
    if return_status in _LIMITS:
        return Status.INACCURATE if violation <= 1e-6 else Status.FAILED
    if return_status in _INFEASIBLE:
        return Status.INFEASIBLE
    return Status.FAILED


class NonlinearMPC(ControllerBase):
    """Nonlinear MPC by multiple shooting, solved by IPOPT (registry name ``nmpc-ipopt``).

    Variables ``w = [x_0..x_N, u_0..u_{N-1}, s_1..s_N]`` (the layout of the QP of
    ``mpc-qp``); constraints ``x_0 = x(k)``, ``x_{k+1} = F(x_k, u_k, d_k)``, the input rate rows
    (the first against the last applied command) and the two soft stall rows per stage; input
    magnitude, ``|alpha_m| <= alpha_sat`` (k >= 1) and ``s >= 0`` are variable bounds.

    Parameters
    ----------
    problem : ControlProblem
        Model, limits and sample time.
    **options
        ``N`` (20), ``Q`` (paper's diag(1, 0.1, 0.1)), ``R`` (0.01), ``preview`` (False),
        ``warm_start`` (True: shifted primal and dual start and IPOPT's
        ``warm_start_init_point`` with an adaptive barrier parameter; False: start from
        ``x(k)`` held over the horizon, zero inputs and multipliers), ``slack_weight`` (10 [1/rad]),
        ``slack_quadratic`` (1.0), ``tol`` (1e-8), ``max_iter`` (200).

    Notes
    -----
    Fallback: when IPOPT fails (FAILED or INFEASIBLE, see :func:`ipopt_status`) the command is
    the next input of the last successful plan, clipped to the magnitude and rate limits (0
    if there is none). ``StepResult.solver_time`` is IPOPT's ``t_wall_total``.
    """

    name = "nmpc-ipopt"

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        self.settings = s = parse_options(self.name, problem, options, IPOPT_DEFAULTS)
        tol, max_iter = s.extra["tol"], s.extra["max_iter"]
        if not (isinstance(tol, float | int) and np.isfinite(tol) and tol > 0):
            raise ParameterError("tol", tol, "a finite number > 0")
        if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
            raise ParameterError("max_iter", max_iter, "an integer >= 1")
        N, lim = s.N, problem.limits
        self._preview_on = s.preview and problem.preview is not None
        self._solver = self._build(problem, s, float(tol), max_iter)
        nxs = 3 * (N + 1)
        self._iu = nxs + np.arange(N)
        self._i_s = nxs + N + np.arange(N)
        inf, sat, du = np.inf, lim.alpha_sat, lim.command_step(problem.Ts)
        lbx = np.full(nxs + 2 * N, -inf)
        ubx = np.full(nxs + 2 * N, inf)
        lbx[5:nxs:3], ubx[5:nxs:3] = -sat, sat  # alpha_m of x_1..x_N
        lbx[self._iu], ubx[self._iu] = -sat, sat
        lbx[self._i_s] = 0.0
        self._lbx, self._ubx = lbx, ubx
        self._lbg = np.concatenate(
            [np.zeros(nxs), np.full(N, -du), np.full(N, -inf), np.full(N, -lim.alpha_stall)]
        )
        self._ubg = np.concatenate(
            [np.zeros(nxs), np.full(N, du), np.full(N, lim.alpha_stall), np.full(N, inf)]
        )
        self._w_shift = shift_index([(N + 1, 3), (N, 1), (N, 1)])
        self._g_shift = shift_index([(N + 1, 3)] + [(N, 1)] * 3)
        self._A, self._B = problem.linear.A, problem.linear.B
        self._alpha_e = problem.model.alpha_e_fn.map(N)
        self._plan = Plan()
        self._warm: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @staticmethod
    def _build(problem: ControlProblem, s: MPCSettings, tol: float, max_iter: int) -> ca.Function:
        N, model, F = s.N, problem.model, problem.discrete
        X = ca.SX.sym("X", 3, N + 1)
        U = ca.SX.sym("U", 1, N)
        S = ca.SX.sym("S", 1, N)
        x0 = ca.SX.sym("x0", 3)
        u_prev = ca.SX.sym("u_prev")
        d = ca.SX.sym("d", 1, N)
        X_next = F.map(N)(X[:, :N], U, d)
        dyn = ca.vertcat(X[:, 0] - x0, ca.vec(X[:, 1:] - X_next))
        rate = ca.vertcat(U[0, 0] - u_prev, (U[:, 1:] - U[:, :-1]).T)
        alpha_e = model.effective_angle(X[1, 1:], X[2, 1:])
        Q, P = ca.DM(s.Q), ca.DM(s.P)
        Xs = X[:, :N]
        cost = (
            ca.sum2(ca.sum1(Xs * ca.mtimes(Q, Xs)))
            + s.R * ca.sumsqr(U)
            + ca.bilin(P, X[:, N], X[:, N])
            + s.slack_weight * ca.sum2(S)
            + s.slack_quadratic * ca.sumsqr(S)
        )
        nlp = {
            "x": ca.vertcat(ca.vec(X), U.T, S.T),
            "p": ca.vertcat(x0, u_prev, d.T),
            "f": cost,
            "g": ca.vertcat(dyn, rate, (alpha_e - S).T, (alpha_e + S).T),
        }
        ipopt = {"print_level": 0, "sb": "yes", "tol": tol, "max_iter": max_iter}
        if s.warm_start:
            ipopt.update(_WARM_OPTIONS)
        opts = {"expand": True, "print_time": False, "record_time": True, "ipopt": ipopt}
        return ca.nlpsol("nmpc_ipopt", "ipopt", nlp, opts)

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the previous solution and the plan."""
        super().reset(x0, t0)
        self._plan.clear()
        self._warm = None

    def _cold_guess(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        N = self.settings.N
        w = np.concatenate([np.tile(x, N + 1), np.zeros(2 * N)])
        return w, np.zeros(w.size), np.zeros(self._lbg.size)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        s = self.settings
        d = preview_moment(self.problem, t, s.N, s.preview)
        p = np.concatenate([x, [self.u_prev], d])
        w0, lam_x0, lam_g0 = self._cold_guess(x) if self._warm is None else self._warm
        sol = self._solver(
            x0=w0,
            p=p,
            lbx=self._lbx,
            ubx=self._ubx,
            lbg=self._lbg,
            ubg=self._ubg,
            lam_x0=lam_x0,
            lam_g0=lam_g0,
        )
        stats = self._solver.stats()
        w = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        violation = float(max(np.max(self._lbg - g), np.max(g - self._ubg), 0.0))
        u0 = float(w[self._iu[0]])
        status = ipopt_status(stats["return_status"], violation, u0)
        iterations = int(stats["iter_count"])
        solver_time = float(stats["t_wall_total"])
        info: dict[str, Any] = {
            "ipopt_status": stats["return_status"],
            "preview": self._preview_on,
            "violation": violation,  # largest constraint violation [rad, rad/s]
        }
        lim, Ts = self.problem.limits, self.problem.Ts
        if status.is_failure:
            u = self._plan.fallback(self.u_prev, lim, Ts)
            if s.warm_start and self._warm is not None:
                self._warm = tuple(
                    a[i]
                    for a, i in zip(
                        self._warm, (self._w_shift, self._w_shift, self._g_shift), strict=True
                    )
                )
            info.update(slack_max=float("nan"), fallback=True)
            return StepResult(u, status, solver_time=solver_time, iterations=iterations, info=info)
        U, S = w[self._iu], w[self._i_s]
        self._plan.store(U)
        if s.warm_start:
            self._warm = (
                self._shift_primal(w),
                np.asarray(sol["lam_x"]).ravel()[self._w_shift],
                np.asarray(sol["lam_g"]).ravel()[self._g_shift],
            )
        X = w[: 3 * (s.N + 1)].reshape(s.N + 1, 3)
        alpha_e = np.asarray(self._alpha_e(X[1:].T)).ravel()
        info.update(
            slack_max=float(max(S.max(), 0.0)),
            slack_first=float(max(S[0], 0.0)),
            alpha_e_pred_max=float(np.abs(alpha_e).max()),
            cost=float(sol["f"]),
            fallback=False,
        )
        u = clip_command(u0, self.u_prev, lim, Ts)
        return StepResult(u, status, solver_time=solver_time, iterations=iterations, info=info)

    def _shift_primal(self, w: np.ndarray) -> np.ndarray:
        N, K = self.settings.N, self.settings.K
        ws = w[self._w_shift]
        xN = w[3 * N : 3 * (N + 1)]
        uN = float(np.clip(-K @ xN, -self.problem.limits.alpha_sat, self.problem.limits.alpha_sat))
        ws[3 * N : 3 * (N + 1)] = self._A @ xN + self._B[:, 0] * uN
        ws[self._iu[-1]] = uN
        return ws
