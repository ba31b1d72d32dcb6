"""The MPC QP condensed to the inputs and slacks (``mpc-qp``'s dense solvers).

The sparse QP of :mod:`.sparse_qp` (in the scaled variables of :mod:`.qp_scaling`) has the
states as variables and the dynamics as equality rows ``A_x x + A_v v = b``, where ``v = [u,
s]`` are the inputs and the stall slacks and ``b = [x(k), E d_0, ..., E d_{N-1}]`` (scaled)
holds everything of the dynamics that changes per step. ``A_x`` is block lower bidiagonal with
identity blocks, so the states follow from ``v`` and ``b`` as ``x = T_x v + S_x b``: with
``z = T v + S b`` the QP becomes::

    min 0.5 v' H v + (f0 + F b)' v     s.t.  lo - G b <= C v <= hi - G b,   lv <= v <= uv

with ``H = T' P T``, ``f0 = T' q``, ``F = T' P S``, ``C = A_r T``, ``G = A_r S`` for the other
rows ``A_r`` of the sparse QP (input rate, ``alpha_m``, the two stall rows); the magnitude of
the inputs and ``s >= 0`` act on single variables and become the simple bounds ``lv, uv``. It
is the same problem (same minimiser, the objective differs by a constant in ``b``), of ``2 N``
variables instead of ``5 N + 3``, with a dense Hessian: what active-set and dense interior
solvers are made for. Every matrix is built once here; per step only ``f`` and the row bounds
change, through ``F`` and ``G`` restricted to the measured state and (with a preview) the wave
moments: a few small matrix-vector products.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from finroll.controllers.mpc.qp_scaling import QPScaling
from finroll.controllers.mpc.sparse_qp import SparseQP

__all__ = ["CondensedQP"]

#: What a dense solver takes as an infinite bound (DAQP's ``DAQP_INF``; proxqp reads it as
#: infinite too). Offsets of the size met here (|G b| < 1e13) leave it unchanged.
INFINITE_BOUND = 1e30


class CondensedQP:
    """The condensed QP of the module docstring, from a scaled sparse QP.

    Parameters
    ----------
    qp : SparseQP
        The sparse QP (its row layout: dynamics first, then magnitude, rate, ``alpha_m``,
        stall upper, stall lower, ``s >= 0``).
    scaling : QPScaling
        The variable, row and cost scaling the dense solver works in.
    E : ndarray, shape (3,)
        The wave column of the dynamics [state unit per N m].

    Attributes
    ----------
    H : ndarray, shape (2N, 2N)
        Hessian of the scaled inputs and slacks (symmetric, C order).
    C : ndarray, shape (4N, 2N)
        The general rows: rate (row 0 against the last command), ``alpha_m``, stall upper,
        stall lower.
    lv, uv : ndarray, shape (2N,)
        Simple bounds of ``v``.
    n_v, n_rows : int
        Number of variables and of general rows.
    """

    def __init__(self, qp: SparseQP, scaling: QPScaling, E: np.ndarray) -> None:
        mpc, N = qp.mpc, qp.N
        n_x = mpc.n_x
        P, q, A_sparse = scaling.matrices(qp)
        P_full = (P + sp.triu(P, k=1).T).toarray()
        A = A_sparse.toarray()
        A_x, A_v = A[:n_x, :n_x], A[:n_x, n_x:]
        # x = T_x v + S_x b: one triangular solve per column, once
        S_x = np.linalg.solve(A_x, np.eye(n_x))
        T = np.vstack([-S_x @ A_v, np.eye(2 * N)])
        S = np.vstack([S_x, np.zeros((2 * N, n_x))])
        rows = np.concatenate([qp.r_rate, qp.r_am, qp.r_su, qp.r_sl])
        A_r = A[rows]
        self.N, self.n_v, self.n_rows = N, 2 * N, rows.size
        self.T, self.S = T, S
        self.H = np.ascontiguousarray(0.5 * (T.T @ P_full @ T + (T.T @ P_full @ T).T))
        self.C = np.ascontiguousarray(A_r @ T)
        F, G = T.T @ P_full @ S, A_r @ S
        # b = [x0 scaled (3), c (3N)] with c = (E d_k) scaled: maps from x0 [SI] and d [N m]
        e = scaling.e
        K_d = np.zeros((3 * N, N))
        for k in range(N):
            K_d[3 * k : 3 * k + 3, k] = E * e[3 * (k + 1) : 3 * (k + 2)]
        self._b_x0 = e[:3].copy()  # b[:3] = e_x0 * x0
        self._K_d = K_d
        self.F_x = F[:, :3] * self._b_x0
        self.F_d = F[:, 3:] @ K_d
        self.G_x = G[:, :3] * self._b_x0
        self.G_d = G[:, 3:] @ K_d
        self.f0 = T.T @ q
        # objective constant 0.5 b' S'PS b + q'S b, for the cost the sparse QP would report
        self._W = S.T @ P_full @ S
        self._w = S.T @ q
        sl, su = scaling.e * qp.l, scaling.e * qp.u
        self.lo = np.clip(sl[rows], -INFINITE_BOUND, INFINITE_BOUND)
        self.hi = np.clip(su[rows], -INFINITE_BOUND, INFINITE_BOUND)
        # rate row 0 holds the last command: its bounds are written per step
        self._rate0, self._du_s = 0, float(scaling.e[qp.r_rate[0]])
        self._du = mpc.du
        iu, i_s = mpc.iu - n_x, mpc.i_s - n_x
        box = np.concatenate([qp.r_box, qp.r_s0])
        self.lv = np.empty(2 * N)
        self.uv = np.empty(2 * N)
        self.lv[np.concatenate([iu, i_s])] = sl[box]
        self.uv[np.concatenate([iu, i_s])] = np.clip(su[box], -INFINITE_BOUND, INFINITE_BOUND)
        self.d_v = scaling.d[n_x:]  # v [SI] = d_v * v scaled
        self.d = scaling.d
        self.c = scaling.c

    def vectors(
        self, x0: np.ndarray, d: np.ndarray | None, u_prev: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The linear cost and the general rows' bounds of one step.

        Parameters
        ----------
        x0 : ndarray, shape (3,)
            Measured state [rad, rad/s, rad].
        d : ndarray, shape (N,) or None
            Wave moment over the horizon [N m]; None: zero (no preview).
        u_prev : float
            The last applied command [rad].

        Returns
        -------
        f, lower, upper : ndarray
            Shapes ``(2N,)``, ``(4N,)``, ``(4N,)``.
        """
        f = self.f0 + self.F_x @ x0
        off = self.G_x @ x0
        if d is not None:
            f += self.F_d @ d
            off += self.G_d @ d
        lower = self.lo - off
        upper = self.hi - off
        r, du = self._rate0, self._du
        lower[r] = (u_prev - du) * self._du_s
        upper[r] = (u_prev + du) * self._du_s
        return f, lower, upper

    def primal(self, v: np.ndarray, x0: np.ndarray, d: np.ndarray | None) -> np.ndarray:
        """The full primal ``z`` [SI, the layout of :class:`~.problem.MPCProblem`] of a scaled
        ``v``: the states from the dynamics."""
        b = np.zeros(self.S.shape[1])
        b[:3] = self._b_x0 * x0
        if d is not None:
            b[3:] = self._K_d @ d
        return (self.T @ v + self.S @ b) * self.d

    def cost(self, fval: float, x0: np.ndarray, d: np.ndarray | None) -> float:
        """The sparse QP's objective [unscaled] from the condensed one ``fval``."""
        b = np.zeros(self.S.shape[1])
        b[:3] = self._b_x0 * x0
        if d is not None:
            b[3:] = self._K_d @ d
        return (fval + 0.5 * float(b @ self._W @ b) + float(self._w @ b)) / self.c
