"""The sparse QP of the MPC problem in OSQP's form, shared by ``mpc-qp`` and ``nmpc-rti``.

The QP (see :mod:`.problem` for the problem) is kept *sparse*: states and inputs of every
stage are variables and the dynamics are equality rows. Condensing would shrink the problem
to ``N`` inputs but make the Hessian and the stall rows dense (O(N^2) non-zeros, powers of
``A`` in every entry); the sparse form has O(N) non-zeros, a banded KKT system that OSQP's
QDLDL factorises without fill, and puts everything that changes per step (the measured state,
the wave preview, the last command) into the bound vectors ``l, u`` only. With stage-varying
``A_k, B_k`` and stall gradients (:meth:`SparseQP.update_matrices`) it is the QP of
``nmpc-rti``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from finroll.controllers.mpc.problem import MPCProblem

__all__ = ["SparseQP"]


class SparseQP:
    """Matrices, bound vectors and index maps of the sparse MPC QP (OSQP form).

    Variables: the layout of :class:`~.problem.MPCProblem`. Constraint rows, in order:
    dynamics (``x_0 = x(k)``, then ``x_{k+1} - A_k x_k - B_k u_k = c_k``), input magnitude,
    input rate (row 0 against the last command), fin angle ``alpha_m`` of ``x_1..x_N``, stall
    upper ``G_k x_k - s_k <= h_k + alpha_stall``, stall lower ``G_k x_k + s_k >= h_k -
    alpha_stall``, and ``s_k >= 0`` (OSQP has no variable bounds: the problem's ``lbx, ubx``
    become rows).

    Parameters
    ----------
    mpc : MPCProblem
        Horizon, weights, limits and layout.
    A : ndarray, shape (3, 3), optional
        Initial (or constant) state matrix of every stage; default ``mpc.A``.
    B : ndarray, shape (3, 1), optional
        Initial (or constant) input matrix [state unit per rad]; default ``mpc.B``.
    G : ndarray, shape (3,), optional
        Initial (or constant) gradient of ``alpha_e`` with respect to the state; default
        ``mpc.c_alpha_e``.

    Attributes
    ----------
    P, A : scipy.sparse.csc_matrix
        Upper triangle of the cost Hessian (no explicit zeros) and the constraint matrix.
    q, l, u : ndarray
        Linear cost and row bounds.
    n, m : int
        Number of variables and rows.
    y_shift : ndarray of int
        Gather index shifting the row multipliers by one stage.
    r_dyn, r_box, r_rate, r_am, r_su, r_sl, r_s0 : ndarray of int
        The rows of each kind, in the order above.
    """

    def __init__(
        self,
        mpc: MPCProblem,
        A: np.ndarray | None = None,
        B: np.ndarray | None = None,
        G: np.ndarray | None = None,
    ) -> None:
        A = mpc.A if A is None else A
        B = mpc.B if B is None else B
        G = mpc.c_alpha_e if G is None else G
        self.mpc = mpc
        N, nxs, iu, i_s = mpc.N, mpc.n_x, mpc.iu, mpc.i_s
        self.N, self.n, self.iu = N, mpc.n, iu
        r_dyn, r_box, r_rate, r_am, r_su, r_sl, r_s0 = (
            np.arange(nxs),
            *(nxs + N * b + np.arange(N) for b in range(6)),
        )
        self.m = nxs + 6 * N
        self.r_dyn, self.r_rate, self.r_su, self.r_sl = r_dyn, r_rate, r_su, r_sl
        self.r_box, self.r_am, self.r_s0 = r_box, r_am, r_s0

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
                add(3 * (k + 1) + i, iu[k], -B[i, 0])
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
            add(r_box[k], iu[k], 1.0)
            add(r_rate[k], iu[k], 1.0)
            if k > 0:
                add(r_rate[k], iu[k - 1], -1.0)
            add(r_am[k], ix(k + 1, 2), 1.0)
            add(r_su[k], i_s[k], -1.0)
            add(r_sl[k], i_s[k], 1.0)
            add(r_s0[k], i_s[k], 1.0)
        ids = np.arange(1, len(vals) + 1, dtype=float)
        A_ids = sp.csc_matrix((ids, (rows, cols)), shape=(self.m, self.n))
        A_ids.sort_indices()
        self._order = A_ids.data.astype(np.intp) - 1  # CSC position -> entry number
        self._values = np.array(vals)
        self.A = sp.csc_matrix(
            (self._values[self._order], A_ids.indices, A_ids.indptr), shape=(self.m, self.n)
        )

        blocks = [mpc.Q] * N + [mpc.P]
        hess = sp.block_diag([*blocks, mpc.R * np.eye(N), mpc.slack_quadratic * np.eye(N)])
        self.P = sp.triu(sp.csc_matrix(hess), format="csc")
        self.P.eliminate_zeros()  # the block diagonal stores zeros; OSQP would carry them
        self.q = np.zeros(self.n)
        self.q[i_s] = mpc.slack_weight

        du, stall, inf = mpc.du, mpc.alpha_stall, np.inf
        lbx, ubx, am = mpc.lbx, mpc.ubx, mpc.alpha_m
        zeros, full = np.zeros(nxs), np.full
        self.l = np.concatenate(
            [zeros, lbx[iu], full(N, -du), lbx[am], full(N, -inf), full(N, -stall), lbx[i_s]]
        )
        self.u = np.concatenate(
            [zeros, ubx[iu], full(N, du), ubx[am], full(N, stall), full(N, inf), ubx[i_s]]
        )
        self._du, self._stall = du, stall
        self.y_shift = mpc.row_shift(6)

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
