"""``mpc-multistage``: a scenario-tree (multi-stage) robust MPC over a set of plants.

One horizon per plant ``j`` of the parameter set (:mod:`finroll.plant.uncertainty`; option
``plants``, by default the nominal and the two ``"extremes"``), all starting at the measured
state, with one first move shared by every branch (non-anticipativity: the move applied now
cannot depend on which plant is the truth) and each branch's later moves its own (a robust
horizon of one stage, do-mpc's ``n_robust = 1``)::

    min  (1/S) sum_j [ sum_{k<N} x_k^j' Q x_k^j + R (u_k^j)^2 + x_N^j' P_j x_N^j
                       + sum_{k=1..N} (w1 s_k^j + w2 (s_k^j)^2) ]
    s.t. x_0^j = x(k),  x_{k+1}^j = F_j(x_k^j, u_k^j, d_k),  u_0^j = u_0  (every j)
         |u_k^j| <= alpha_sat,  |u_k^j - u_{k-1}^j| <= slew Ts,  u_{-1} = the last command
         |alpha_m,k^j| <= alpha_sat,  |alpha_e(x_k^j)| <= alpha_stall + s_k^j,  s_k^j >= 0

``P_j`` is plant ``j``'s own Riccati weight; ``F_j`` its prediction map: with ``model =
"nonlinear"`` ``nmpc-ipopt``'s ``discrete_exact_lag`` of that plant and the nonlinear
``alpha_e``, with ``"linear"`` its discrete linearisation and ``alpha_e = c x`` (the QP of
``mpc-qp`` per branch). Every branch keeps the stall and fin bounds in its prediction, so
the first move is one that no plant of the set is predicted to break them after (for the
wave moment the controller assumes: none, or its preview). With one plant the problem *is*
``nmpc-ipopt``'s (``mpc-qp``'s for the linear model): same variables in the same order,
same rows (tested).

It is solved as ``nmpc-ipopt`` is (:class:`~.nmpc.NonlinearMPC`, whose step it inherits):
IPOPT with the Gauss-Newton Hessian first, warm-started from the shifted solution (the new
shared move is the nominal branch's second). The decision vector holds the nominal branch in
``nmpc-ipopt``'s layout, ``[x_0..x_N, u_0..u_{N-1}, s_1..s_N]``, then for every other branch
``[x_0..x_N, u_1..u_{N-1}, s_1..s_N]``; the rows are the dynamics of every branch, the rate
rows (the shared first once), the upper and the lower stall rows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import ControlProblem
from finroll.controllers.mpc.nmpc import (
    NonlinearMPC,
    NonlinearMPCOptions,
    gauss_newton_hessian,
    ipopt_solver_options,
)
from finroll.controllers.mpc.problem import MPCProblem, shift_index, terminal_cost
from finroll.controllers.options import options_class
from finroll.controllers.plant_set import PlantSetOptions, plants_field, plants_of
from finroll.plant.model import RollModel
from finroll.plant.uncertainty import perturbed

__all__ = ["MultistageMPC", "MultistageMPCOptions", "ScenarioTree"]


@options_class
class MultistageMPCOptions(NonlinearMPCOptions, PlantSetOptions):
    """Options of ``mpc-multistage``: ``nmpc-ipopt``'s, the parameter set and the model."""

    plants: str = plants_field("extremes", "of the scenario tree, one branch per plant")
    model: str = opt.choice(
        "nonlinear",
        "Prediction model of each branch: 'nonlinear' (nmpc-ipopt's map) or 'linear' (the "
        "plant's discrete linearisation, alpha_e = c x: mpc-qp's QP per branch).",
        ("nonlinear", "linear"),
    )


class ScenarioTree:
    """The plants of the branches and the index bookkeeping of the tree's NLP.

    Parameters
    ----------
    problem : ControlProblem
    mpc : MPCProblem
        The nominal problem (weights, limits, horizon).
    changes : sequence of dict
        The plant change of each branch (:mod:`finroll.plant.uncertainty`), the nominal first.
    nonlinear : bool
        Predict with each plant's nonlinear map (else its discrete linearisation).

    Attributes
    ----------
    changes : tuple of dict
        The plant change of each branch (the nominal first).
    models : tuple of RollModel
    linear : tuple of LinearModel
        Each plant's discrete linearisation at ``Ts``.
    P, K : tuple of ndarray
        Each plant's Riccati weight and LQR gain (tail of the warm start).
    S : int
        Number of branches.
    n, n_rows : int
        Sizes of the decision vector and of the rows.
    """

    def __init__(
        self,
        problem: ControlProblem,
        mpc: MPCProblem,
        changes: Sequence[Mapping[str, float]],
        nonlinear: bool,
    ) -> None:
        self.changes = tuple(dict(c) for c in changes)
        plants = [perturbed(problem.params, c) for c in self.changes]
        self.models = tuple(RollModel(p) for p in plants)
        self.linear = tuple(ControlProblem(p, Ts=problem.Ts).linear for p in plants)
        pk = [terminal_cost(lin.A, lin.B, mpc.Q, mpc.R) for lin in self.linear]
        self.P, self.K = tuple(p for p, _ in pk), tuple(k for _, k in pk)
        self.S, self.mpc, self.nonlinear = len(plants), mpc, nonlinear
        N = mpc.N
        self._w_blocks = [(N + 1, 3), (N, 1), (N, 1)] + [(N + 1, 3), (N - 1, 1), (N, 1)] * (
            self.S - 1
        )
        g_blocks = [(N + 1, 3)] * self.S + [(N, 1)] + [(N - 1, 1)] * (self.S - 1)
        self._g_blocks = g_blocks + [(N, 1)] * (2 * self.S)
        self.n = sum(a * b for a, b in self._w_blocks)
        self.n_rows = sum(a * b for a, b in self._g_blocks)
        self.z_shift = shift_index(self._w_blocks)
        self.g_shift = shift_index(self._g_blocks)
        self._starts = np.cumsum([0] + [a * b for a, b in self._w_blocks])

    def block(self, j: int) -> tuple[slice, slice, slice]:
        """Slices of branch ``j``'s states, own inputs and slacks in the decision vector."""
        s = self._starts[3 * j : 3 * j + 4]
        return slice(s[0], s[1]), slice(s[1], s[2]), slice(s[2], s[3])

    def branches(self, w: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Each branch's states ``(N + 1, 3)``, inputs ``(N,)`` (the shared first included)
        and slacks ``(N,)`` in a decision vector."""
        out = []
        u0 = w[self.block(0)[1]][0]
        for j in range(self.S):
            xs, us, ss = self.block(j)
            U = w[us] if j == 0 else np.concatenate([[u0], w[us]])
            out.append((w[xs].reshape(self.mpc.N + 1, 3), U, w[ss]))
        return out

    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``lbx, ubx`` (inputs, ``alpha_m`` at k >= 1, slacks >= 0) and ``lbg, ubg``."""
        mpc, N, S = self.mpc, self.mpc.N, self.S
        sat, inf = mpc.limits.alpha_sat, np.inf
        lbx, ubx = np.full(self.n, -inf), np.full(self.n, inf)
        for j in range(S):
            xs, us, ss = self.block(j)
            alpha = np.arange(xs.start + 5, xs.stop, 3)
            lbx[alpha], ubx[alpha] = -sat, sat
            lbx[us], ubx[us] = -sat, sat
            lbx[ss] = 0.0
        n_rate = N + (S - 1) * (N - 1)
        zeros = np.zeros(3 * (N + 1) * S)
        lbg = np.concatenate(
            [
                zeros,
                np.full(n_rate, -mpc.du),
                np.full(S * N, -inf),
                np.full(S * N, -mpc.alpha_stall),
            ]
        )
        ubg = np.concatenate(
            [zeros, np.full(n_rate, mpc.du), np.full(S * N, mpc.alpha_stall), np.full(S * N, inf)]
        )
        return lbx, ubx, lbg, ubg

    def cold_guess(self, x: np.ndarray) -> np.ndarray:
        """Every branch at ``x`` over the horizon, zero inputs and slacks."""
        w = np.zeros(self.n)
        for j in range(self.S):
            xs, _, _ = self.block(j)
            w[xs] = np.tile(x, self.mpc.N + 1)
        return w

    def shift_primal(self, w: np.ndarray) -> np.ndarray:
        """Every branch shifted one stage; each tail from its own plant's LQR law."""
        ws = w[self.z_shift]
        sat, N = self.mpc.limits.alpha_sat, self.mpc.N
        for j in range(self.S):
            xs, us, _ = self.block(j)
            xN = w[xs][3 * N :]
            uN = float(np.clip(-self.K[j] @ xN, -sat, sat))
            lin = self.linear[j]
            ws[xs.stop - 3 : xs.stop] = lin.A @ xN + lin.B[:, 0] * uN
            if us.stop > us.start:
                ws[us.stop - 1] = uN
        return ws

    def nlp(self, problem: ControlProblem) -> tuple[dict[str, ca.SX], int]:
        """The NLP ``{x, p, f, g}`` (parameters ``[x(k), u_prev, d_0..d_{N-1}]``) and the number
        of dynamics rows."""
        mpc, N, S = self.mpc, self.mpc.N, self.S
        x0, u_prev, d = ca.SX.sym("x0", 3), ca.SX.sym("u_prev"), ca.SX.sym("d", 1, N)
        parts, dyn, rate, up, low, costs = [], [], [], [], [], []
        u0 = ca.SX(0.0)
        for j in range(S):
            X = ca.SX.sym(f"X{j}", 3, N + 1)
            U = ca.SX.sym(f"U{j}", 1, N if j == 0 else N - 1)
            Sl = ca.SX.sym(f"S{j}", 1, N)
            parts += [ca.vec(X), U.T, Sl.T]
            u0 = U[0, 0] if j == 0 else u0
            Uf = U if j == 0 else ca.horzcat(u0, U)
            X_next, alpha_e = self._branch(j, X, Uf, d)
            dyn.append(ca.vertcat(X[:, 0] - x0, ca.vec(X[:, 1:] - X_next)))
            steps = (Uf[:, 1:] - Uf[:, :-1]).T
            rate.append(ca.vertcat(Uf[0, 0] - u_prev, steps) if j == 0 else steps)
            up.append((alpha_e - Sl).T)
            low.append((alpha_e + Sl).T)
            Xs = X[:, :N]
            costs.append(
                ca.sum2(ca.sum1(Xs * ca.mtimes(ca.DM(mpc.Q), Xs)))
                + mpc.R * ca.sumsqr(Uf)
                + ca.bilin(ca.DM(self.P[j]), X[:, N], X[:, N])
                + mpc.slack_weight * ca.sum2(Sl)
                + mpc.slack_quadratic * ca.sumsqr(Sl)
            )
        g = ca.vertcat(*dyn, *rate, *up, *low)
        w, p = ca.vertcat(*parts), ca.vertcat(x0, u_prev, d.T)
        cost: ca.SX = sum(costs[1:], costs[0]) / S
        return {"x": w, "p": p, "f": cost, "g": g}, 3 * (N + 1) * S

    def _branch(self, j: int, X: ca.SX, U: ca.SX, d: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Branch ``j``'s predicted next states and ``alpha_e`` of ``x_1..x_N``."""
        N = self.mpc.N
        if self.nonlinear:
            F = self.models[j].discrete_exact_lag(self.mpc.Ts)
            return F.map(N)(X[:, :N], U, d), self.models[j].effective_angle(X[1, 1:], X[2, 1:])
        lin = self.linear[j]
        A, B, E = ca.DM(lin.A), ca.DM(lin.B), ca.DM(lin.E)
        X_next = ca.mtimes(A, X[:, :N]) + ca.mtimes(B, U) + ca.mtimes(E, d)
        return X_next, ca.mtimes(ca.DM(self.mpc.c_alpha_e).T, X[:, 1:])


class MultistageMPC(NonlinearMPC):
    """Multi-stage robust MPC over a set of plants (registry name ``mpc-multistage``).

    Parameters
    ----------
    problem : ControlProblem
    **options
        :class:`MultistageMPCOptions` (``finroll controllers mpc-multistage`` lists them).

    Attributes
    ----------
    tree : ScenarioTree

    Notes
    -----
    Status, fallback and timing as ``nmpc-ipopt`` (:class:`~.nmpc.NonlinearMPC`): the plan a
    failed step falls back to, and the diagnostics ``slack_max`` and ``alpha_e_pred_max``,
    are the nominal branch's.
    """

    name = "mpc-multistage"
    Options: type[NonlinearMPCOptions] = MultistageMPCOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        o = self.Options.parse(self.name, options)
        self.tree = self._make_tree(problem, MPCProblem.build(o, problem), o)
        super().__init__(problem, **options)
        self._lbx, self._ubx, self._lbg, self._ubg = self.tree.bounds()
        self._z_shift, self._g_shift = self.tree.z_shift, self.tree.g_shift

    def _make_tree(self, problem: ControlProblem, mpc: MPCProblem, o: Any) -> ScenarioTree:
        """The tree of the options' parameter set and prediction model."""
        changes, _ = plants_of(problem.params, o)
        return ScenarioTree(problem, mpc, changes, o.model == "nonlinear")

    def _build(  # type: ignore[override]  # an instance method: it needs the tree
        self,
        problem: ControlProblem,
        mpc: MPCProblem,
        o: NonlinearMPCOptions,
        *,
        exact_hessian: bool = False,
    ) -> ca.Function:
        nlp, n_dynamics = self.tree.nlp(problem)
        opts = ipopt_solver_options(o, mpc.warm_start, exact_hessian)
        if not exact_hessian:
            opts["hess_lag"] = gauss_newton_hessian(
                nlp["x"], nlp["p"], nlp["f"], nlp["g"], n_dynamics
            )
        return ca.nlpsol("mpc_multistage", "ipopt", nlp, opts)

    def _cold_guess(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = self.tree.cold_guess(x)
        return w, np.zeros(w.size), np.zeros(self.tree.n_rows)

    def _shift_primal(self, w: np.ndarray) -> np.ndarray:
        return self.tree.shift_primal(w)
