"""``mpc-qp``: linear MPC on the discrete linearisation, one OSQP solve per step.

The QP (see :mod:`.mpc_common` for the problem) is kept *sparse*: states and inputs of every
stage are variables and the dynamics are equality rows. Condensing would shrink the problem
to ``N`` inputs but make the Hessian and the stall rows dense (O(N^2) non-zeros, powers of
``A`` in every entry); the sparse form has O(N) non-zeros, a banded KKT system that OSQP's
QDLDL factorises without fill, and puts everything that changes per step (the measured state,
the wave preview, the last command) into the bound vectors ``l, u`` only. The same layout,
with stage-varying ``A_k, B_k`` and stall gradients, is the QP of ``nmpc-rti``
(:class:`SparseQP` is shared).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp

from finroll.controllers.base import ControllerBase, ControlProblem, Limits, StepResult
from finroll.controllers.mpc_common import (
    OSQP_DEFAULTS,
    Plan,
    clip_command,
    osqp_settings,
    osqp_status,
    parse_options,
    preview_moment,
    shift_index,
)

__all__ = ["LinearMPC", "SparseQP"]


class SparseQP:
    """Matrices, bound vectors and index maps of the sparse MPC QP (OSQP form).

    Variables ``z = [x_0..x_N (3 each), u_0..u_{N-1}, s_1..s_N]``. Constraint rows, in order:
    dynamics (``x_0 = x(k)``, then ``x_{k+1} - A_k x_k - B_k u_k = c_k``), input magnitude,
    input rate (row 0 against the last command), fin angle ``alpha_m`` of ``x_1..x_N``, stall
    upper ``G_k x_k - s_k <= h_k + alpha_stall``, stall lower ``G_k x_k + s_k >= h_k -
    alpha_stall``, and ``s_k >= 0``.

    Parameters
    ----------
    N : int
        Horizon [samples].
    Q, P : ndarray, shape (3, 3)
        Stage and terminal state weights.
    R : float
        Input weight [1/rad^2].
    slack_weight, slack_quadratic : float
        L1 and quadratic weights of the stall slack.
    limits : Limits
        Actuator and stall limits.
    Ts : float
        Sample time [s].
    A : ndarray, shape (3, 3)
        Initial (or constant) state matrix of every stage.
    B : ndarray, shape (3, 1)
        Initial (or constant) input matrix [state unit per rad].
    G : ndarray, shape (3,)
        Initial (or constant) gradient of ``alpha_e`` with respect to the state.
    """

    @classmethod
    def for_problem(cls, settings: Any, problem: ControlProblem) -> SparseQP:
        """The QP of ``settings`` (parsed MPC options) on the problem's discrete linearisation."""
        s, lin = settings, problem.linear
        return cls(s.N, s.Q, s.R, s.P, s.slack_weight, s.slack_quadratic, problem.limits,
                   problem.Ts, lin.A, lin.B, problem.c_alpha_e)  # fmt: skip

    def __init__(
        self,
        N: int,
        Q: np.ndarray,
        R: float,
        P: np.ndarray,
        slack_weight: float,
        slack_quadratic: float,
        limits: Limits,
        Ts: float,
        A: np.ndarray,
        B: np.ndarray,
        G: np.ndarray,
    ) -> None:
        self.N = N
        self.limits = limits
        nxs = 3 * (N + 1)
        self.n = nxs + 2 * N
        self.iu = nxs + np.arange(N)  # u_k
        self.i_s = nxs + N + np.arange(N)  # s_{k+1}
        r_dyn, r_box, r_rate, r_am, r_su, r_sl, r_s0 = (
            np.arange(nxs),
            *(nxs + N * b + np.arange(N) for b in range(6)),
        )
        self.m = nxs + 6 * N
        self.r_dyn, self.r_rate, self.r_su, self.r_sl = r_dyn, r_rate, r_su, r_sl

        def ix(k: int, j: int) -> int:
            return 3 * k + j

        rows: list[int] = []
        cols: list[int] = []
        vals: list[float] = []

        def add(r: int, c: int, v: float) -> None:
            rows.append(r)
            cols.append(c)
            vals.append(v)

        # stage-varying entries first, in the order update_matrices() writes them
        for k in range(N):
            for j in range(3):
                for i in range(3):
                    add(3 * (k + 1) + i, ix(k, j), -A[i, j])
        for k in range(N):
            for i in range(3):
                add(3 * (k + 1) + i, self.iu[k], -B[i, 0])
        for r_stall in (r_su, r_sl):
            for k in range(N):
                for j in range(3):
                    add(r_stall[k], ix(k + 1, j), G[j])
        self._n_varying = len(vals)
        for i in range(3):
            add(i, ix(0, i), 1.0)
        for k in range(N):
            for i in range(3):
                add(3 * (k + 1) + i, ix(k + 1, i), 1.0)
            add(r_box[k], self.iu[k], 1.0)
            add(r_rate[k], self.iu[k], 1.0)
            if k > 0:
                add(r_rate[k], self.iu[k - 1], -1.0)
            add(r_am[k], ix(k + 1, 2), 1.0)
            add(r_su[k], self.i_s[k], -1.0)
            add(r_sl[k], self.i_s[k], 1.0)
            add(r_s0[k], self.i_s[k], 1.0)
        ids = np.arange(1, len(vals) + 1, dtype=float)
        A_ids = sp.csc_matrix((ids, (rows, cols)), shape=(self.m, self.n))
        A_ids.sort_indices()
        self._order = A_ids.data.astype(np.intp) - 1  # CSC position -> entry number
        self._values = np.array(vals)
        self.A = sp.csc_matrix(
            (self._values[self._order], A_ids.indices, A_ids.indptr), shape=(self.m, self.n)
        )

        blocks = [Q] * N + [P]
        hess = sp.block_diag([*blocks, R * np.eye(N), slack_quadratic * np.eye(N)])
        self.P = sp.triu(sp.csc_matrix(hess), format="csc")
        self.P.eliminate_zeros()  # the block diagonal stores zeros; OSQP would carry them
        self.q = np.zeros(self.n)
        self.q[self.i_s] = slack_weight

        sat, du, stall = limits.alpha_sat, limits.command_step(Ts), limits.alpha_stall
        inf = np.inf
        self.l = np.concatenate(
            [
                np.zeros(nxs),
                np.full(N, -sat),
                np.full(N, -du),
                np.full(N, -sat),
                np.full(N, -inf),
                np.full(N, -stall),
                np.zeros(N),
            ]
        )
        self.u = np.concatenate(
            [
                np.zeros(nxs),
                np.full(N, sat),
                np.full(N, du),
                np.full(N, sat),
                np.full(N, stall),
                np.full(N, inf),
                np.full(N, inf),
            ]
        )
        self._du, self._stall = du, stall
        self.z_shift = shift_index([(N + 1, 3), (N, 1), (N, 1)])
        self.y_shift = shift_index([(N + 1, 3)] + [(N, 1)] * 6)

    # per-step updates (vectors) --------------------------------------------------------------
    def set_x0(self, x0: np.ndarray) -> None:
        """Measured state [rad, rad/s, rad] into the initial-value rows."""
        self.l[:3] = x0
        self.u[:3] = x0

    def set_affine(self, c: np.ndarray) -> None:
        """Right-hand sides ``c_k`` of the dynamics rows, shape (3, N), stage k in column k."""
        flat = c.ravel(order="F")
        self.l[3 : 3 * (self.N + 1)] = flat
        self.u[3 : 3 * (self.N + 1)] = flat

    def set_u_prev(self, u_prev: float) -> None:
        """The last applied command [rad] into the first rate row."""
        r = self.r_rate[0]
        self.l[r] = u_prev - self._du
        self.u[r] = u_prev + self._du

    def set_stall_offset(self, h: np.ndarray) -> None:
        """Stall rows' offsets ``h_k = G_k xbar_k - alpha_e(xbar_k)`` [rad], shape (N,)."""
        self.u[self.r_su] = self._stall + h
        self.l[self.r_sl] = h - self._stall

    # per-step updates (matrix values, same sparsity) -------------------------------------------
    def update_matrices(
        self, A_flat: np.ndarray, B_flat: np.ndarray, G_flat: np.ndarray
    ) -> np.ndarray:
        """New stage matrices; returns the CSC data of the constraint matrix for ``Ax=``.

        Parameters
        ----------
        A_flat : ndarray, shape (9 N,)
            ``A_k`` column-major, stage after stage.
        B_flat : ndarray, shape (3 N,)
            ``B_k``, stage after stage.
        G_flat : ndarray, shape (3 N,)
            Gradient of ``alpha_e`` at ``x_{k+1}``, stage after stage.
        """
        N, v = self.N, self._values
        v[: 9 * N] = -A_flat
        v[9 * N : 12 * N] = -B_flat
        v[12 * N : 15 * N] = G_flat
        v[15 * N : 18 * N] = G_flat
        return v[self._order]

    # reading a solution ----------------------------------------------------------------------
    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """States ``(N + 1, 3)``, inputs ``(N,)`` and slacks ``(N,)`` of a primal vector."""
        return z[: 3 * (self.N + 1)].reshape(self.N + 1, 3), z[self.iu], z[self.i_s]

    def shift_primal(
        self, z: np.ndarray, A: np.ndarray, B: np.ndarray, K: np.ndarray
    ) -> np.ndarray:
        """Shift a primal solution one stage; the new tail follows the LQR law on (A, B)."""
        zs = z[self.z_shift]
        xN = z[3 * self.N : 3 * (self.N + 1)]
        uN = float(np.clip(-K @ xN, -self.limits.alpha_sat, self.limits.alpha_sat))
        zs[3 * self.N : 3 * (self.N + 1)] = A @ xN + B[:, 0] * uN
        zs[self.iu[-1]] = uN
        return zs


class LinearMPC(ControllerBase):
    """Linear MPC on ``problem.linear`` solved by OSQP (registry name ``mpc-qp``).

    The QP is set up and factorised once; each step writes the measured state, the wave
    preview (through ``E``) and the last command into the bound vectors, warm-starts from the
    shifted previous primal and dual solution and solves.

    Parameters
    ----------
    problem : ControlProblem
        Model, limits and sample time.
    **options
        ``N`` (20), ``Q`` (paper's diag(1, 0.1, 0.1)), ``R`` (0.01), ``preview`` (False),
        ``warm_start`` (True), ``slack_weight`` (10, L1 weight [1/rad]), ``slack_quadratic``
        (1.0), ``eps_abs`` (1e-6), ``eps_rel`` (1e-6), ``max_iter`` (4000), ``polishing``
        (True). Unknown names raise ``UnknownNameError``.

    Notes
    -----
    Fallback: when OSQP fails (status FAILED or INFEASIBLE) the command is the next input of
    the last successful plan, clipped to the magnitude and rate limits (0 if there is none).
    ``StepResult.solver_time`` is OSQP's update + solve + polish time.
    """

    name = "mpc-qp"

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        self.settings = s = parse_options(self.name, problem, options, OSQP_DEFAULTS)
        lin = problem.linear
        self._A, self._B, self._E = lin.A, lin.B, lin.E[:, 0].copy()
        self._c = problem.c_alpha_e
        self.qp = SparseQP.for_problem(s, problem)
        self._osqp_settings = osqp_settings(s.extra, s.warm_start)
        self._solver = osqp.OSQP()
        self._solver.setup(
            self.qp.P, self.qp.q, self.qp.A, self.qp.l, self.qp.u, **self._osqp_settings
        )
        self._rho0 = float(self._solver.settings.rho)
        self._preview_on = s.preview and problem.preview is not None
        self._plan = Plan()
        self._z: np.ndarray | None = None
        self._y: np.ndarray | None = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the previous solution, the plan and OSQP's adapted step size."""
        super().reset(x0, t0)
        self._plan.clear()
        self._z = self._y = None
        self._solver.update_settings(rho=self._rho0)  # undo the adapted step size

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        s, qp = self.settings, self.qp
        d = preview_moment(self.problem, t, s.N, s.preview)
        qp.set_x0(x)
        qp.set_affine(self._E[:, None] * d[None, :])
        qp.set_u_prev(self.u_prev)
        self._solver.update(l=qp.l, u=qp.u)
        if s.warm_start:
            if self._z is None:
                self._solver.warm_start(x=np.zeros(qp.n), y=np.zeros(qp.m))
            else:
                self._solver.warm_start(x=self._z, y=self._y)
        res = self._solver.solve(raise_error=False)
        info = res.info
        z = np.array(res.x, dtype=float)
        status = osqp_status(info.status_val, float(z[qp.iu[0]]) if z.size else np.nan)
        solver_time = float(info.update_time + info.solve_time + info.polish_time)
        out: dict[str, Any] = {"osqp_status": str(info.status), "preview": self._preview_on}
        if status.is_failure:
            u = self._plan.fallback(self.u_prev, self.problem.limits, self.problem.Ts)
            if self._z is not None:
                self._z, self._y = self._z[qp.z_shift], self._y[qp.y_shift]
            out.update(slack_max=float("nan"), fallback=True)
            return StepResult(
                u, status, solver_time=solver_time, iterations=int(info.iter), info=out
            )
        X, U, S = qp.split(z)
        self._plan.store(U)
        self._z = qp.shift_primal(z, self._A, self._B, self.settings.K)
        self._y = np.array(res.y, dtype=float)[qp.y_shift]
        u = clip_command(float(U[0]), self.u_prev, self.problem.limits, self.problem.Ts)
        alpha_e = X[1:] @ self._c
        out.update(
            slack_max=float(max(S.max(), 0.0)),
            slack_first=float(max(S[0], 0.0)),
            alpha_e_pred_max=float(np.abs(alpha_e).max()),
            cost=float(info.obj_val),
            fallback=False,
        )
        return StepResult(u, status, solver_time=solver_time, iterations=int(info.iter), info=out)
