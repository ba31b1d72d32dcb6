"""do-mpc's multi-stage MPC on ``mpc-multistage``'s scenario tree: the peer it is timed against.

do-mpc builds a scenario tree from uncertain model parameters (``_p`` variables): with
``n_robust = 1`` the first move is shared by every branch and each branch keeps its parameter
value to the end of the horizon, which is ``mpc-multistage``'s tree. The peer's model is
finroll's prediction map ``discrete_exact_lag`` written with the four relative plant changes
as parameters (:func:`parametric_exact_lag`; equal to the map of each perturbed plant to
rounding, tested); the branches are set with do-mpc's low-level scenario API
(``get_p_template``, ``set_p_fun``) to the plant changes of ``mpc-multistage``'s set, and
three one-hot parameters pick each branch's own Riccati terminal weight. do-mpc weighs the
branches as ``mpc-multistage`` does (1/S each). The rate and stall rows are appended per
branch through do-mpc's low-level route, as in :class:`~finroll.studies.peers.DoMPC`; the
stall slack is a second input, so do-mpc's branches share the first stage's slack where
``mpc-multistage`` gives each branch its own: the same problem whenever the stall rows of
the first stage are inactive (on ``paper``, whose effective angle peaks at 0.79 of stall).
"""

from __future__ import annotations

import warnings
from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers.base import ControlProblem
from finroll.controllers.mpc.multistage import MultistageMPCOptions, ScenarioTree
from finroll.controllers.mpc.problem import MPCProblem
from finroll.controllers.plant_set import plants_of
from finroll.plant.model import PREDICTION_SUBSTEPS, RollModel
from finroll.plant.params import ShipParams
from finroll.plant.uncertainty import FIELDS
from finroll.studies.peers import DoMPCStepping, import_do_mpc

__all__ = ["DoMPCMultistage", "parametric_exact_lag"]


def parametric_exact_lag(
    params: ShipParams, Ts: float, substeps: int = PREDICTION_SUBSTEPS
) -> ca.Function:
    """``F(x, u, d, theta)``: :meth:`RollModel.discrete_exact_lag` of the plant changed by
    ``theta = [inertia_rel, damping_rel, GM_rel, fin_lift_rel]`` (the rule of
    :func:`finroll.plant.uncertainty.perturbed`, the moments taken from the nominal model)."""
    m = RollModel(params)
    x, u, d, th = m.x, m.u, m.d, ca.SX.sym("theta", len(FIELDS))
    prm = params

    def accel(phi: ca.SX, p: ca.SX, alpha_m: ca.SX) -> ca.SX:
        moment = (
            d[0]
            + (1 + th[3]) * m.fin_moment(p, alpha_m)
            - (1 + th[1]) * m.damping_moment(p)
            - m.restoring_moment(phi)
            - th[2] * prm.Delta * prm.c1 * phi
        )
        return moment / ((1 + th[0]) * prm.inertia)

    target = prm.K_dc * u[0]
    offset = x[2] - target

    def fin(t: float) -> ca.SX:
        return target + offset * float(np.exp(-t / prm.T_e))

    def rhs(y: ca.SX, alpha_m: ca.SX) -> ca.SX:
        return ca.vertcat(y[1], accel(y[0], y[1], alpha_m))

    h, y = Ts / substeps, x[:2]
    for i in range(substeps):
        t = i * h
        a0, a_mid, a1 = fin(t), fin(t + h / 2), fin(t + h)
        k1 = rhs(y, a0)
        k2 = rhs(y + h / 2 * k1, a_mid)
        k3 = rhs(y + h / 2 * k2, a_mid)
        k4 = rhs(y + h * k3, a1)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("F_theta", [x, u, d, th], [ca.vertcat(y, fin(Ts))])


class DoMPCMultistage(DoMPCStepping):
    """do-mpc's robust multi-stage NMPC (``n_robust = 1``) on ``mpc-multistage``'s tree.

    Parameters
    ----------
    problem : ControlProblem
    tol : float
        IPOPT's tolerance (1e-8, as ``mpc-multistage``).
    **options
        ``mpc-multistage``'s options (the paper's weights unless given; ``plants`` etc. pick
        the tree).
    """

    name = "do-mpc-multistage"

    def __init__(self, problem: ControlProblem, *, tol: float = 1e-8, **options: Any) -> None:
        super().__init__(problem)
        do_mpc = import_do_mpc()
        o = MultistageMPCOptions.parse("peer", {"weights": "paper", **options})
        self.ocp = ocp = MPCProblem.build(o, problem)
        changes, _ = plants_of(problem.params, o)
        tree = ScenarioTree(problem, ocp, changes, nonlinear=True)
        S = tree.S
        F = parametric_exact_lag(problem.params, problem.Ts)
        m = do_mpc.model.Model("discrete", "SX")
        x = ca.vertcat(*(m.set_variable("_x", n) for n in ("phi", "p", "alpha_m")))
        ac = m.set_variable("_u", "alpha_c")
        m.set_variable("_u", "s")
        th = ca.vertcat(*(m.set_variable("_p", f) for f in FIELDS))
        pick = ca.vertcat(*(m.set_variable("_p", f"branch{j}") for j in range(S)))
        rhs = F(x, ac, 0.0, th)
        for i, n in enumerate(("phi", "p", "alpha_m")):
            m.set_rhs(n, rhs[i])
        m.setup()
        mpc = do_mpc.controller.MPC(m)
        st = mpc.settings
        st.n_horizon, st.t_step, st.n_robust = ocp.N, ocp.Ts, 1
        st.store_full_solution = False
        st.nlpsol_opts = {"ipopt.tol": tol, "ipopt.max_iter": 200, "record_time": True}
        st.supress_ipopt_output()
        x = ca.vertcat(m.x["phi"], m.x["p"], m.x["alpha_m"])
        ac, s = m.u["alpha_c"], m.u["s"]
        pick = ca.vertcat(*(m.p[f"branch{j}"] for j in range(S)))
        lterm = ca.bilin(ca.DM(ocp.Q), x, x) + ocp.R * ac**2 + ocp.slack_weight * s
        mterm = sum(pick[j] * ca.bilin(ca.DM(tree.P[j]), x, x) for j in range(S))
        mpc.set_objective(mterm=mterm, lterm=lterm + ocp.slack_quadratic * s**2)
        mpc.set_rterm(alpha_c=0.0, s=0.0)
        sat = ocp.limits.alpha_sat
        mpc.bounds["lower", "_u", "alpha_c"], mpc.bounds["upper", "_u", "alpha_c"] = -sat, sat
        mpc.bounds["lower", "_u", "s"] = 0.0
        mpc.bounds["lower", "_x", "alpha_m"], mpc.bounds["upper", "_x", "alpha_m"] = -sat, sat
        mpc.terminal_bounds["lower", "alpha_m"] = -sat
        mpc.terminal_bounds["upper", "alpha_m"] = sat
        template = mpc.get_p_template(S)
        for j, change in enumerate(changes):
            template["_p", j] = np.array([change[f] for f in FIELDS] + list(np.eye(S)[j]))
        mpc.set_p_fun(lambda t_now: template)
        self._append_rows(mpc, problem, ocp, S)
        self.mpc, self.tree = mpc, tree
        self._u0 = np.zeros((2, 1))

    @staticmethod
    def _append_rows(mpc: Any, problem: ControlProblem, o: MPCProblem, S: int) -> None:
        """Per branch: the rate rows (the shared first against ``u_prev``) and the stall rows
        on ``x_{k+1}`` with the slack of the move before."""
        with warnings.catch_warnings():  # do-mpc calls numpy on casadi values (a FutureWarning)
            warnings.simplefilter("ignore", FutureWarning)
            mpc.prepare_nlp()
        ox, prev = mpc.opt_x, mpc.opt_p["_u_prev"][0]
        model = problem.model
        mpc.nlp_cons.append(ox["_u", 0, 0][0] - prev)
        mpc.nlp_cons_lb.append(-o.du)
        mpc.nlp_cons_ub.append(o.du)
        for s in range(S):
            for k in range(o.N):
                su = 0 if k == 0 else s
                uk = ox["_u", k, su]
                if k > 0:
                    before = ox["_u", k - 1, 0 if k == 1 else s]
                    mpc.nlp_cons.append(uk[0] - before[0])
                    mpc.nlp_cons_lb.append(-o.du)
                    mpc.nlp_cons_ub.append(o.du)
                xn = ox["_x", k + 1, s, -1]
                ae = model.effective_angle(xn[1], xn[2])
                mpc.nlp_cons.append(ca.vertcat(ae - uk[1], ae + uk[1]))
                mpc.nlp_cons_lb.append(np.array([-np.inf, -o.alpha_stall]))
                mpc.nlp_cons_ub.append(np.array([o.alpha_stall, np.inf]))
        mpc.create_nlp()
