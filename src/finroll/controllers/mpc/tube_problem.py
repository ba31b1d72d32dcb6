"""The QP of ``mpc-tube``: the nominal linear MPC with bounds tightened along its own plan.

Variables ``w = [x_0..x_N, u_0..u_{N-1}, s_1..s_N, t_0..t_{N-1}, a_0..a_{N-1}]``: the first
three blocks are ``nmpc-ipopt``'s layout (the nominal plan ``z_k = x_k``, ``v_k = u_k`` and the
stall slacks); ``t_k >= |x_k|`` (3 each) and ``a_k >= |u_k|`` bound the plan's size. With the
error bound ``|w_j(z)| <= M |z|`` (:mod:`.tube_bound`) and the deviation ``e_k`` of any plant
of the set under ``u = v + K e``, every quantity below is affine in ``w``::

    wbar_k = M [t_k + ebar_k; a_k + |K| ebar_k] + e_max |d_k|    (|w_k| <= wbar_k)
    ebar_k = sum_{i<k} |Phi^(k-1-i)| wbar_i                      (|e_k| <= ebar_k, ebar_0 = 0)
    h^r_k  = sum_{i<k} |r Phi^(k-1-i)| wbar_i                    (|r e_k| <= h^r_k)

and the rows ``|c x_k| + h^c_k + gap <= alpha_stall + s_k`` (``gap``: the largest
``|atan(y) - y|`` the linear ``c x`` leaves out of ``alpha_e`` on the box),
``|alpha_m,k| + ebar_k,3 <= alpha_sat``, ``|u_k| + h^K_k <= alpha_sat`` and the rate rows
tightened by ``|K (e_k - e_{k-1})|`` hold the plan and every plant of the set inside the
bounds (:func:`reach_coefficients` gives the ``|r Phi^i|``). Rows: the dynamics, then the rate
(upper, lower), stall (upper, lower), fin (upper, lower), input (upper, lower) rows and the
``t``, ``a`` epigraph rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from finroll.controllers.base import ControlProblem
from finroll.controllers.mpc.problem import MPCProblem, shift_index

__all__ = ["ReachCoefficients", "TubeProblem", "reach_coefficients"]

#: Weight of ``sum t + sum a`` in the cost: enough to make the epigraph variables equal to
#: ``|x|``, ``|u|`` at the solution, far below the stage cost (O(1)-O(100)) [1/rad].
EPIGRAPH_WEIGHT = 1e-6


@dataclass(frozen=True)
class ReachCoefficients:
    """``|r Phi^(k-1-i)|`` for ``i < k`` (zero otherwise), ``k = 0..N``, ``i = 0..N-1``.

    Attributes
    ----------
    state : ndarray (N + 1, N, 3, 3)
        Of the deviation itself.
    stall, fin, inputs : ndarray (N + 1, N, 3)
        Of ``c e``, ``e_3`` and ``K e``.
    rate : ndarray (N + 1, N, 3)
        Of ``K (e_k - e_{k-1})``.
    """

    state: np.ndarray
    stall: np.ndarray
    fin: np.ndarray
    inputs: np.ndarray
    rate: np.ndarray


def reach_coefficients(
    A: np.ndarray, B: np.ndarray, c: np.ndarray, K: np.ndarray, N: int
) -> ReachCoefficients:
    """The coefficients of the reachable deviation under ``Phi = A + B K`` (module docstring)."""
    Phi = A + np.outer(B[:, 0], K)
    powers = [np.eye(3)]
    for _ in range(N):
        powers.append(Phi @ powers[-1])
    state = np.zeros((N + 1, N, 3, 3))
    rows = {"stall": c, "fin": np.eye(3)[2], "inputs": K}
    G = {n: np.zeros((N + 1, N, 3)) for n in (*rows, "rate")}
    for k in range(1, N + 1):
        for i in range(k):
            P = powers[k - 1 - i]
            state[k, i] = np.abs(P)
            for n, r in rows.items():
                G[n][k, i] = np.abs(r @ P)
            before = powers[k - 2 - i] if i <= k - 2 else np.zeros((3, 3))
            G["rate"][k, i] = np.abs(K @ (P - before))
    return ReachCoefficients(state, G["stall"], G["fin"], G["inputs"], G["rate"])


class TubeProblem:
    """Layout, NLP, bounds and warm-start shifts of the tube QP (module docstring).

    Parameters
    ----------
    problem : ControlProblem
    mpc : MPCProblem
        The nominal problem.
    M : ndarray (3, 4)
        Error bound ``|w| <= M |z|``.
    e_max : ndarray (3,)
        Error per N m of wave moment, ``max_j |E_j - E|``.
    K : ndarray (3,)
        Ancillary gain.
    flow_gap : float
        Largest ``|atan(y) - y|`` over the box [rad].
    """

    def __init__(
        self,
        problem: ControlProblem,
        mpc: MPCProblem,
        M: np.ndarray,
        e_max: np.ndarray,
        K: np.ndarray,
        flow_gap: float,
    ) -> None:
        self.mpc, self.M, self.e_max, self.K, self.flow_gap = mpc, M, e_max, K, flow_gap
        N = mpc.N
        self.coef = reach_coefficients(mpc.A, mpc.B, mpc.c_alpha_e, K, N)
        blocks = [(N + 1, 3), (N, 1), (N, 1), (N, 3), (N, 1)]
        self.n = sum(a * b for a, b in blocks)
        self.z_shift = shift_index(blocks)
        self._row_blocks = [(N + 1, 3)] + [(N, 1)] * 8 + [(N, 3), (N, 3), (N, 1), (N, 1)]
        self.n_rows = sum(a * b for a, b in self._row_blocks)
        self.g_shift = shift_index(self._row_blocks)
        self.t = slice(mpc.n, mpc.n + 3 * N)
        self.a = slice(mpc.n + 3 * N, self.n)
        self._ebar_fn: ca.Function | None = None

    def nlp(self) -> tuple[dict[str, ca.SX], int]:
        """``{x, p, f, g}`` (parameters ``[x(k), u_prev, d_0..d_{N-1}]``) and the number of
        dynamics rows."""
        mpc, N, co = self.mpc, self.mpc.N, self.coef
        X, U, S = ca.SX.sym("X", 3, N + 1), ca.SX.sym("U", 1, N), ca.SX.sym("S", 1, N)
        T, Aa = ca.SX.sym("T", 3, N), ca.SX.sym("A", 1, N)
        x0, u_prev, d = ca.SX.sym("x0", 3), ca.SX.sym("u_prev"), ca.SX.sym("d", 1, N)
        A, B, E = ca.DM(mpc.A), ca.DM(mpc.B), ca.DM(mpc.E.reshape(3, 1))
        X_next = ca.mtimes(A, X[:, :N]) + ca.mtimes(B, U) + ca.mtimes(E, d)
        Mx, Mu, absK = ca.DM(self.M[:, :3]), ca.DM(self.M[:, 3]), ca.DM(np.abs(self.K))
        wbar, ebar = [], [ca.SX.zeros(3)]
        for k in range(N):
            e_k = ebar[k]
            wbar.append(
                ca.mtimes(Mx, T[:, k] + e_k)
                + Mu * (Aa[0, k] + ca.dot(absK, e_k))
                + ca.DM(self.e_max) * ca.fabs(d[0, k])
            )
            ebar.append(
                sum(
                    (ca.mtimes(ca.DM(co.state[k + 1, i]), wbar[i]) for i in range(k + 1)),
                    ca.SX.zeros(3),
                )
            )

        def reach(G: np.ndarray, k: int) -> ca.SX:
            return sum((ca.dot(ca.DM(G[k, i]), wbar[i]) for i in range(k)), ca.SX(0.0))

        c = ca.DM(mpc.c_alpha_e)
        steps = ca.horzcat(U[0, 0] - u_prev, U[:, 1:] - U[:, :-1])
        h_rate = ca.horzcat(*(reach(co.rate, k) for k in range(N)))
        h_stall = ca.horzcat(*(reach(co.stall, k) for k in range(1, N + 1)))
        h_fin = ca.horzcat(*(reach(co.fin, k) for k in range(1, N + 1)))
        h_in = ca.horzcat(*(reach(co.inputs, k) for k in range(N)))
        ce = ca.mtimes(c.T, X[:, 1:])
        am = X[2, 1:]
        rows = [
            ca.vertcat(X[:, 0] - x0, ca.vec(X[:, 1:] - X_next)),
            (steps + h_rate).T,
            (steps - h_rate).T,
            (ce + h_stall - S).T,
            (ce - h_stall + S).T,
            (am + h_fin).T,
            (am - h_fin).T,
            (U + h_in).T,
            (U - h_in).T,
            ca.vec(X[:, :N] - T),
            ca.vec(-X[:, :N] - T),
            (U - Aa).T,
            (-U - Aa).T,
        ]
        Q, P = ca.DM(mpc.Q), ca.DM(mpc.P)
        Xs = X[:, :N]
        cost = (
            ca.sum2(ca.sum1(Xs * ca.mtimes(Q, Xs)))
            + mpc.R * ca.sumsqr(U)
            + ca.bilin(P, X[:, N], X[:, N])
            + mpc.slack_weight * ca.sum2(S)
            + mpc.slack_quadratic * ca.sumsqr(S)
            + EPIGRAPH_WEIGHT * (ca.sum1(ca.sum2(T)) + ca.sum2(Aa))
        )
        w = ca.vertcat(ca.vec(X), U.T, S.T, ca.vec(T), Aa.T)
        p = ca.vertcat(x0, u_prev, d.T)
        self._ebar_fn = ca.Function("ebar", [w, p], [ca.horzcat(*ebar)])
        return {"x": w, "p": p, "f": cost, "g": ca.vertcat(*rows)}, 3 * (N + 1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``lbx, ubx, lbg, ubg``."""
        mpc, N, inf = self.mpc, self.mpc.N, np.inf
        lbx = np.concatenate([mpc.lbx, np.zeros(4 * N)])
        ubx = np.concatenate([mpc.ubx, np.full(4 * N, inf)])
        sat, du, stall = mpc.limits.alpha_sat, mpc.du, mpc.alpha_stall - self.flow_gap
        n = np.full(N, 1.0)
        lower = [0 * n, -inf * n, -du * n, -inf * n, -stall * n, -inf * n, -sat * n]
        upper = [0 * n, du * n, inf * n, stall * n, inf * n, sat * n, inf * n]
        lower += [-inf * n, -sat * n, np.full(6 * N, -inf), np.full(2 * N, -inf)]
        upper += [sat * n, inf * n, np.zeros(6 * N), np.zeros(2 * N)]
        lower[0] = upper[0] = np.zeros(3 * (N + 1))
        return lbx, ubx, np.concatenate(lower), np.concatenate(upper)

    def cold_guess(self, x: np.ndarray) -> np.ndarray:
        """``x`` over the horizon, zero inputs and slacks, ``t = |x|``."""
        N = self.mpc.N
        return np.concatenate(
            [np.tile(x, N + 1), np.zeros(2 * N), np.tile(np.abs(x), N), np.zeros(N)]
        )

    def shift_primal(self, w: np.ndarray) -> np.ndarray:
        """The plan shifted one stage (the tail from the LQR law), ``t``, ``a`` with it."""
        ws = w[self.z_shift]
        ws[: self.mpc.n] = self.mpc.shift_primal(w[: self.mpc.n])
        return ws

    def deviation_bound(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``ebar_k`` (k = 0..N, shape (N + 1, 3)) of a solution: the tube radius [SI]."""
        if self._ebar_fn is None:
            self.nlp()
        assert self._ebar_fn is not None
        return np.asarray(self._ebar_fn(w, p)).T
