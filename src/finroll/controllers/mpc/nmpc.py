"""``nmpc-ipopt``: nonlinear MPC by multiple shooting on the CasADi model, solved by IPOPT.

The prediction model is ``model.discrete_exact_lag(Ts)`` (the smooth model: stall lift curve,
quadratic damping, quintic restoring moment; the actuator lag solved exactly, roll integrated
by 4 RK4 substeps: its error against the truth step is stated there, 1.8e-7 deg of roll per
sample); the stall limit is imposed on the nonlinear ``alpha_e = alpha_m -/+ atan(R_f p / V)``
(``model.effective_angle``). The NLP is built once as an expanded SX ``nlpsol`` whose
parameters are the measured state, the last applied command and the wave preview; each step
warm-starts IPOPT from the shifted previous primal and dual solution. Problem statement:
:mod:`.problem`.

Why it is built this way (issue 15; the paper's case): 2.1 IPOPT iterations per step on the
8-substep RK4 map with the exact Hessian, 40 % of the time in that Hessian. Now IPOPT first gets
a *Gauss-Newton* Hessian (:func:`gauss_newton_hessian`: without the dynamics' curvature), which
only shapes the Newton steps, not the solution: the converged first move is the same to
IPOPT's tolerance at 3.2 cheap iterations instead of 2.1 expensive ones; a solve that does not
converge within :data:`GN_MAX_ITER` is solved again with the exact Hessian. The map has half
the instructions, and :data:`_LEAN_OPTIONS` drop work this problem does not need.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import casadi as ca
import numpy as np

from finroll.cache import content_key
from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.mpc.problem import MPCOptions, MPCProblem, Plan
from finroll.controllers.options import options_class
from finroll.validate import POSITIVE, Interval

__all__ = [
    "GN_MAX_ITER",
    "GN_PAUSE",
    "NonlinearMPC",
    "NonlinearMPCOptions",
    "gauss_newton_hessian",
    "ipopt_solver_options",
    "ipopt_status",
]


@options_class
class NonlinearMPCOptions(MPCOptions):
    """Options of ``nmpc-ipopt``: the MPC options and IPOPT's own.

    With ``warm_start`` IPOPT starts from the shifted primal and dual solution with its
    ``warm_start_init_point`` and an adaptive barrier parameter; without, from ``x(k)`` held
    over the horizon with zero inputs and multipliers.
    """

    tol: float = opt.real(1e-8, "IPOPT's convergence tolerance.", within=POSITIVE)
    max_iter: int = opt.integer(200, "IPOPT's iteration limit.", within=Interval(1))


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

#: IPOPT and CasADi options that leave the iterates unchanged (first moves equal to 1e-16 rad)
#: but save time here: no gradient-based NLP scaling and no MUMPS scaling (the problem is
#: scaled in rad already); with ``calc_lam_p = False`` in :meth:`NonlinearMPC._build` (CasADi
#: computes the parameter multipliers with a Jacobian after every solve; never used).
_LEAN_OPTIONS = {
    "nlp_scaling_method": "none",
    "mumps_scaling": 0,
    "mumps_permuting_scaling": 0,
}

#: Iterations the Gauss-Newton solve gets before the step is solved again, from the same start,
#: with the exact Hessian. On ``paper`` and ``ss6`` Gauss-Newton converges in 3-4 iterations
#: (3.2 on average); with the stall limit lowered to 0.25 rad on ``paper`` the dropped
#: curvature of the dynamics makes its full steps oscillate on most steps of the first 100 s.
GN_MAX_ITER = 15
#: Steps that go straight to the exact Hessian after a Gauss-Newton failure (in that stall
#: case: 4.8 IPOPT iterations per step on average, against 17.4 when every step tries
#: Gauss-Newton first and 2.9 with the exact Hessian alone).
GN_PAUSE = 10

_OK = {"Solve_Succeeded"}
_ACCEPTABLE = {"Solved_To_Acceptable_Level", "Feasible_Point_Found"}
_LIMITS = {"Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded"}
_INFEASIBLE = {"Infeasible_Problem_Detected"}


def gauss_newton_hessian(w: ca.SX, p: ca.SX, cost: ca.SX, g: ca.SX, n_dynamics: int) -> ca.Function:
    """A Gauss-Newton Lagrangian Hessian for CasADi's ``hess_lag``.

    ``lam_f d2f/dw2 + sum_{i >= n_dynamics} lam_g,i d2g_i/dw2`` (upper triangle): the
    curvature of the dynamics rows ``g[:n_dynamics]`` (the chained integrator, the costly
    part) is dropped, that of the other rows (the stall rows' ``alpha_e``: a few terms, and
    needed: without it IPOPT hits its iteration limit on most steps once the stall limit
    binds) is kept. Signature as CasADi expects: ``(x, p, lam_f, lam_g) ->
    triu_hess_gamma_x_x``.
    """
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    kept = ca.dot(lam_g[n_dynamics:], g[n_dynamics:])
    H = ca.triu(ca.hessian(lam_f * cost + kept, w)[0])
    return ca.Function(
        "nlp_hess_l",
        [w, p, lam_f, lam_g],
        [H],
        ["x", "p", "lam_f", "lam_g"],
        ["triu_hess_gamma_x_x"],
    )


def ipopt_solver_options(
    o: NonlinearMPCOptions, warm_start: bool, exact_hessian: bool
) -> dict[str, Any]:
    """CasADi ``nlpsol`` options of the NMPCs' IPOPT: the iteration limit (at most
    :data:`GN_MAX_ITER` for the Gauss-Newton solve), :data:`_LEAN_OPTIONS`, the warm-start
    options when ``warm_start``; no ``hess_lag`` (the caller adds the Gauss-Newton one)."""
    max_iter = o.max_iter if exact_hessian else min(o.max_iter, GN_MAX_ITER)
    ipopt = {"print_level": 0, "sb": "yes", "tol": o.tol, "max_iter": max_iter}
    ipopt.update(_LEAN_OPTIONS)
    if warm_start:
        ipopt.update(_WARM_OPTIONS)
    return {  # casadi takes a mapping of option values
        "expand": True,
        "print_time": False,
        "record_time": True,
        "calc_lam_p": False,
        "ipopt": ipopt,
    }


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


#: NLP solvers kept per process, by :func:`_solver_key` (oldest dropped first).
_SOLVERS: dict[str, ca.Function] = {}
_SOLVERS_KEPT = 8


def _solver_key(
    problem: ControlProblem, mpc: MPCProblem, o: NonlinearMPCOptions, exact: bool
) -> str:
    """What an NLP solver depends on: the ship and sample time (the model), the horizon, the
    weights, the slack, the limits and IPOPT's options."""
    parts: list[str | bytes] = [
        repr(dataclasses.astuple(problem.params)),
        repr((problem.Ts, mpc.N, mpc.R, mpc.slack_weight, mpc.slack_quadratic, exact)),
        repr((o.tol, o.max_iter, mpc.warm_start)),
        mpc.Q.tobytes(),
        mpc.P.tobytes(),
    ]
    return content_key(parts)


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
        :class:`NonlinearMPCOptions` (``finroll controllers nmpc-ipopt`` lists them).

    Attributes
    ----------
    options : NonlinearMPCOptions
    mpc : MPCProblem
    last_solution : ndarray or None
        IPOPT's primal vector of the last step (None after reset).

    Notes
    -----
    Fallback: when IPOPT fails (FAILED or INFEASIBLE, see :func:`ipopt_status`) the command is
    the next input of the last successful plan, clipped to the magnitude and rate limits (0
    if there is none). ``StepResult.solver_time`` is IPOPT's ``t_wall_total`` and
    ``iterations`` its iteration count, both summed over the Gauss-Newton solve and, when that
    did not converge, the exact-Hessian one (``info["hessian"]`` says which gave the result).
    """

    name = "nmpc-ipopt"
    Options = NonlinearMPCOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        self.options = self.Options.parse(self.name, options)
        self.mpc = mpc = MPCProblem.build(self.options, problem)
        N, inf, du, stall = mpc.N, np.inf, mpc.du, mpc.alpha_stall
        self._preview_on = mpc.preview is not None
        self.wave_source = mpc.wave_source  # fed by observe (wave_estimate)
        self._solver = self._build(problem, mpc, self.options)
        self._exact: ca.Function | None = None
        self._exact_steps = 0  # steps left that skip Gauss-Newton (after it failed)
        # constraint rows g: dynamics, rate, stall upper, stall lower (the rest: bounds on w)
        zeros = np.zeros(mpc.n_x)
        self._lbg = np.concatenate([zeros, np.full(N, -du), np.full(N, -inf), np.full(N, -stall)])
        self._ubg = np.concatenate([zeros, np.full(N, du), np.full(N, stall), np.full(N, inf)])
        self._g_shift = mpc.row_shift(3)
        self._lbx, self._ubx, self._z_shift = mpc.lbx, mpc.ubx, mpc.z_shift
        self._alpha_e_map = problem.model.alpha_e_fn.map(N)
        self._plan = Plan()
        self._warm: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.last_solution: np.ndarray | None = None

    def _exact_solver(self) -> ca.Function:
        """The exact-Hessian NLP solver, built at its first use (a Gauss-Newton failure)."""
        if self._exact is None:
            self._exact = self._build(self.problem, self.mpc, self.options, exact_hessian=True)
        return self._exact

    @staticmethod
    def _build(
        problem: ControlProblem,
        mpc: MPCProblem,
        o: NonlinearMPCOptions,
        *,
        exact_hessian: bool = False,
    ) -> ca.Function:
        """The NLP solver: Gauss-Newton Hessian and at most :data:`GN_MAX_ITER` iterations,
        or the exact Hessian and ``max_iter``; built once per problem in a process (a sweep
        worker builds a controller per run on the same plant)."""
        key = _solver_key(problem, mpc, o, exact_hessian)
        if key not in _SOLVERS:
            _SOLVERS[key] = NonlinearMPC._make_solver(problem, mpc, o, exact_hessian)
            while len(_SOLVERS) > _SOLVERS_KEPT:
                _SOLVERS.pop(next(iter(_SOLVERS)))
        return _SOLVERS[key]

    @staticmethod
    def _make_solver(
        problem: ControlProblem, mpc: MPCProblem, o: NonlinearMPCOptions, exact_hessian: bool
    ) -> ca.Function:
        N, model = mpc.N, problem.model
        F = model.discrete_exact_lag(problem.Ts)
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
        Q, P = ca.DM(mpc.Q), ca.DM(mpc.P)
        Xs = X[:, :N]
        cost = (
            ca.sum2(ca.sum1(Xs * ca.mtimes(Q, Xs)))
            + mpc.R * ca.sumsqr(U)
            + ca.bilin(P, X[:, N], X[:, N])
            + mpc.slack_weight * ca.sum2(S)
            + mpc.slack_quadratic * ca.sumsqr(S)
        )
        w, p = ca.vertcat(ca.vec(X), U.T, S.T), ca.vertcat(x0, u_prev, d.T)
        g = ca.vertcat(dyn, rate, (alpha_e - S).T, (alpha_e + S).T)
        opts = ipopt_solver_options(o, mpc.warm_start, exact_hessian)
        if not exact_hessian:
            opts["hess_lag"] = gauss_newton_hessian(w, p, cost, g, mpc.n_x)
        return ca.nlpsol("nmpc_ipopt", "ipopt", {"x": w, "p": p, "f": cost, "g": g}, opts)

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the previous solution and the plan."""
        super().reset(x0, t0)
        self._plan.clear()
        self._warm = None
        self._exact_steps = 0
        self.last_solution = None

    def _cold_guess(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        N = self.mpc.N
        w = np.concatenate([np.tile(x, N + 1), np.zeros(2 * N)])
        return w, np.zeros(w.size), np.zeros(self._lbg.size)

    def _next_start(
        self, failed: bool, w: np.ndarray, sol: dict[str, Any]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The next solve's start: this solution shifted, or after a failure the last start
        shifted (None before any)."""
        z_shift, g_shift = self._z_shift, self._g_shift
        if failed:
            if self._warm is None:
                return None
            w_prev, lam_x, lam_g = self._warm
            return w_prev[z_shift], lam_x[z_shift], lam_g[g_shift]
        lam_x, lam_g = np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel()
        return self._shift_primal(w), lam_x[z_shift], lam_g[g_shift]

    def _shift_primal(self, w: np.ndarray) -> np.ndarray:
        """The solution shifted one stage, the new tail from the LQR law."""
        return self.mpc.shift_primal(w)

    def _alpha_e(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(self._alpha_e_map(X.T)).ravel()

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        mpc = self.mpc
        p = np.concatenate([x, [self.u_prev], mpc.wave_moment(t)])
        w0, lam_x0, lam_g0 = self._cold_guess(x) if self._warm is None else self._warm
        args = {"x0": w0, "p": p, "lbx": self._lbx, "ubx": self._ubx, "lbg": self._lbg}
        args.update(ubg=self._ubg, lam_x0=lam_x0, lam_g0=lam_g0)
        solver_time, iterations, hessian = 0.0, 0, "exact"
        if self._exact_steps > 0:
            self._exact_steps -= 1
        else:
            sol = self._solver(**args)
            stats = self._solver.stats()
            solver_time, iterations = float(stats["t_wall_total"]), int(stats["iter_count"])
            hessian = "gauss-newton"
        if hessian == "exact" or stats["return_status"] not in _OK:  # the same start, exact
            if hessian != "exact":
                self._exact_steps = GN_PAUSE
            exact = self._exact_solver()
            sol = exact(**args)
            stats = exact.stats()
            solver_time += float(stats["t_wall_total"])
            iterations += int(stats["iter_count"])
            hessian = "exact"
        w = np.asarray(sol["x"]).ravel()
        self.last_solution = w
        g = np.asarray(sol["g"]).ravel()
        violation = float(max(np.max(self._lbg - g), np.max(g - self._ubg), 0.0))
        status = ipopt_status(stats["return_status"], violation, float(w[mpc.iu[0]]))
        info: dict[str, Any] = {
            "ipopt_status": stats["return_status"],
            "preview": self._preview_on,
            "violation": violation,  # largest constraint violation [rad, rad/s]
            "hessian": hessian,
        }
        if mpc.warm_start:
            self._warm = self._next_start(status.is_failure, w, sol)
        return mpc.finish(
            self._plan,
            status,
            w,
            self.u_prev,
            info,
            solver_time=solver_time,
            iterations=iterations,
            cost=float(sol["f"]),
            alpha_e=self._alpha_e,
        )
