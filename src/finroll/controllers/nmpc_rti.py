"""``nmpc-rti``: nonlinear MPC by real-time iteration (one SQP step per sample, OSQP).

Each sample linearises the RK4 map ``F`` and the nonlinear effective angle ``alpha_e`` along
the shifted previous trajectory (stage 0 at the measured state), solves one QP and applies its
first move (Diehl's real-time iteration with a Gauss-Newton Hessian). With the quadratic cost
of :mod:`.mpc_common` the Gauss-Newton Hessian is the cost Hessian itself, so it never changes:
only the constraint matrix values (``A_k``, ``B_k`` and the stall gradients) and the vectors
are updated in the OSQP workspace, whose sparsity is fixed at construction.

Variables are absolute (not deviations), so the QP has the layout of ``mpc-qp``'s
(:class:`.linear_mpc.SparseQP`), with ``x_{k+1} - A_k x_k - B_k u_k = F(xb_k, ub_k, d_k) - A_k
xb_k - B_k ub_k`` and the stall rows ``alpha_e(xb) + G (x - xb)`` within the limit plus slack.
All ``N`` stage linearisations come from one call of a CasADi function ``.map(N)``.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np
import osqp

from finroll.controllers.base import ControllerBase, ControlProblem, StepResult
from finroll.controllers.linear_mpc import SparseQP
from finroll.controllers.mpc_common import (
    OSQP_DEFAULTS,
    Plan,
    clip_command,
    osqp_settings,
    osqp_status,
    parse_options,
    preview_moment,
)

__all__ = ["RealTimeIterationMPC", "stage_linearization"]


def stage_linearization(problem: ControlProblem) -> ca.Function:
    """One stage's linearisation as a ``ca.Function``.

    Input: ``[x_k (3), u_k, d_k, x_{k+1} (3)]`` (the linearisation point; ``d_k`` the wave
    moment [N m]). Output, a column of 19: ``c_k = F - A_k x_k - B_k u_k`` (3), ``A_k``
    column-major (9), ``B_k`` (3), ``h = G x_{k+1} - alpha_e(x_{k+1})`` [rad] (1) and
    ``G = d alpha_e / d x`` at ``x_{k+1}`` (3).
    """
    v = ca.SX.sym("v", 8)
    x, u, d, xn = v[0:3], v[3], v[4], v[5:8]
    Fx = problem.discrete(x, u, d)
    J = ca.jacobian(Fx, v[0:4])  # one pass for [A B]: fewer instructions than two
    A, B = J[:, 0:3], J[:, 3]
    alpha_e = problem.model.effective_angle(xn[1], xn[2])
    G = ca.jacobian(alpha_e, xn)
    out = ca.vertcat(Fx - A @ x - B @ u, ca.vec(A), B, G @ xn - alpha_e, G.T)
    # dense: structural zeros (e.g. dalpha_m+/dphi) would drop out of the nonzero buffer
    return ca.Function("rti_stage", [v], [ca.densify(out)])


class RealTimeIterationMPC(ControllerBase):
    """Real-time iteration NMPC on ``problem.discrete`` (registry name ``nmpc-rti``).

    Parameters
    ----------
    problem : ControlProblem
        Model, limits and sample time.
    **options
        ``N`` (20), ``Q`` (paper's diag(1, 0.1, 0.1)), ``R`` (0.01), ``preview`` (False),
        ``warm_start`` (True: OSQP starts from the shifted previous primal and dual solution;
        False: from zero. The linearisation always follows the shifted trajectory: that is the
        method), ``slack_weight`` (10 [1/rad]), ``slack_quadratic`` (1.0), ``eps_abs`` (1e-6),
        ``eps_rel`` (1e-6), ``max_iter`` (4000), ``polishing`` (True).

    Notes
    -----
    After ``reset(x0)`` the first linearisation trajectory is the LQR closed loop of ``F`` from
    ``x0`` without waves. Fallback: when OSQP fails (FAILED or INFEASIBLE) the command is the
    next input of the last successful plan, clipped to the magnitude and rate limits (0 if
    there is none), and the trajectory is shifted. ``StepResult.solver_time`` is OSQP's update
    + solve + polish time; ``info["linearize_time"]`` [s] is the CasADi evaluation.
    """

    name = "nmpc-rti"

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        self.settings = s = parse_options(self.name, problem, options, OSQP_DEFAULTS)
        lin = problem.linear
        self._A, self._B = lin.A, lin.B
        self._F = problem.discrete
        self._stages = stage_linearization(problem).map(s.N)
        self.qp = SparseQP(
            s.N,
            s.Q,
            s.R,
            s.P,
            s.slack_weight,
            s.slack_quadratic,
            problem.limits,
            problem.Ts,
            lin.A,
            lin.B,
            problem.c_alpha_e,
        )
        self._solver = osqp.OSQP()
        self._solver.setup(
            self.qp.P,
            self.qp.q,
            self.qp.A,
            self.qp.l,
            self.qp.u,
            **osqp_settings(s.extra, s.warm_start),
        )
        self._rho0 = float(self._solver.settings.rho)
        self._preview_on = s.preview and problem.preview is not None
        # zero-copy evaluation: CasADi reads and writes these (column-major) arrays in place
        flat_in, flat_out = np.zeros(8 * s.N), np.zeros(19 * s.N)
        self._stage_in = flat_in.reshape((8, s.N), order="F")  # views of the flat buffers
        self._stage_out = flat_out.reshape((19, s.N), order="F")
        self._buffer, self._evaluate = self._stages.buffer()
        self._buffer.set_arg(0, memoryview(flat_in))
        self._buffer.set_res(0, memoryview(flat_out))
        self._plan = Plan()
        self._z: np.ndarray | None = None  # shifted previous primal solution
        self._y: np.ndarray | None = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Start the linearisation trajectory from an LQR rollout; clear the solver's state."""
        super().reset(x0, t0)
        self._plan.clear()
        self._z = self._initial_guess(np.asarray(x0, dtype=float).reshape(3))
        self._y = np.zeros(self.qp.m)
        self._solver.update_settings(rho=self._rho0)  # undo the adapted step size

    def _initial_guess(self, x0: np.ndarray) -> np.ndarray:
        s, sat = self.settings, self.problem.limits.alpha_sat
        z = np.zeros(self.qp.n)
        x = x0.copy()
        for k in range(s.N):
            z[3 * k : 3 * k + 3] = x
            u = float(np.clip(-s.K @ x, -sat, sat))
            z[self.qp.iu[k]] = u
            x = np.asarray(self._F(x, u, 0.0)).ravel()
        z[3 * s.N : 3 * s.N + 3] = x
        return z

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        s, qp = self.settings, self.qp
        if self._z is None:  # stepped without reset
            self._z, self._y = self._initial_guess(x), np.zeros(qp.m)
        start = time.perf_counter()
        d = preview_moment(self.problem, t, s.N, s.preview)
        N, nxs = s.N, 3 * (s.N + 1)
        Xb = self._z[:nxs].reshape(N + 1, 3).T  # (3, N + 1), a view
        v = self._stage_in
        v[0, 0], v[1, 0], v[2, 0] = x
        v[0:3, 1:] = Xb[:, 1:N]
        v[3] = self._z[qp.iu]
        v[4] = d
        v[5:8] = Xb[:, 1:]
        self._evaluate()
        out = self._stage_out
        qp.set_x0(x)
        qp.set_affine(out[0:3])
        qp.set_u_prev(self.u_prev)
        qp.set_stall_offset(out[15])
        Ax = qp.update_matrices(
            out[3:12].ravel(order="F"), out[12:15].ravel(order="F"), out[16:19].ravel(order="F")
        )
        linearize_time = time.perf_counter() - start
        self._solver.update(Ax=Ax, l=qp.l, u=qp.u)
        if s.warm_start:
            self._solver.warm_start(x=self._z, y=self._y)
        res = self._solver.solve(raise_error=False)
        info = res.info
        z = np.array(res.x, dtype=float)
        status = osqp_status(info.status_val, float(z[qp.iu[0]]) if z.size else np.nan)
        solver_time = float(info.update_time + info.solve_time + info.polish_time)
        out_info: dict[str, Any] = {
            "osqp_status": str(info.status),
            "preview": self._preview_on,
            "linearize_time": linearize_time,
        }
        lim, Ts = self.problem.limits, self.problem.Ts
        if status.is_failure:
            u = self._plan.fallback(self.u_prev, lim, Ts)
            self._z = qp.shift_primal(self._z, self._A, self._B, s.K)
            self._y = self._y[qp.y_shift]
            out_info.update(slack_max=float("nan"), fallback=True)
            return StepResult(
                u, status, solver_time=solver_time, iterations=int(info.iter), info=out_info
            )
        X, U, S = qp.split(z)
        self._plan.store(U)
        self._z = qp.shift_primal(z, self._A, self._B, s.K)
        self._y = np.array(res.y, dtype=float)[qp.y_shift]
        # the QP's (linearised) alpha_e prediction, G_k x_k - h_k
        G = out[16:19]
        alpha_e = np.einsum("ik,ki->k", G, X[1:]) - out[15]
        out_info.update(
            slack_max=float(max(S.max(), 0.0)),
            slack_first=float(max(S[0], 0.0)),
            alpha_e_pred_max=float(np.abs(alpha_e).max()),
            cost=float(info.obj_val),
            fallback=False,
        )
        u = clip_command(float(U[0]), self.u_prev, lim, Ts)
        return StepResult(
            u, status, solver_time=solver_time, iterations=int(info.iter), info=out_info
        )
