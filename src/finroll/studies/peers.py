"""Other libraries' MPCs on finroll's own problems, as finroll controllers (the peers).

Each peer poses *the same* optimal control problem as its finroll counterpart (the problem of
:mod:`finroll.controllers.mpc.problem`: horizon, stage and terminal cost, input magnitude and
rate, the ``alpha_m`` bound, the soft stall rows with their L1 + quadratic slack) so that
``finroll bench --peers`` (:mod:`finroll.studies.peer_bench`) compares solvers, not problems:

- :class:`DoMPC`: do-mpc 5.x NMPC (optional extra ``finroll[peers]``) against ``nmpc-ipopt``,
  either by Radau collocation of the continuous model (``"collocation"``) or on finroll's own
  prediction map ``model.discrete_exact_lag`` (``"discrete"``: the NLP of ``nmpc-ipopt`` up
  to the order of the variables).
- :class:`PythonControlMPC`: python-control's ``create_mpc_iosystem`` (SLSQP) on the discrete
  linearisation: the QP of ``mpc-qp``.
- the cvxpy LMI rebuilt at every step is :class:`finroll.controllers.lmi.naive.NaiveRobustMPC`.

Neither library has a rate constraint or a slack tied to the next state in its high-level
interface. do-mpc: the slack is a second input ``s >= 0`` with ``w1 s + w2 s^2`` in the stage
cost, and the rate and stall rows are appended through do-mpc's documented low-level route
(``prepare_nlp``, ``nlp_cons``, ``create_nlp``). python-control: the system is augmented with
``u_prev`` as a fourth state and the slack as a second input.
"""

from __future__ import annotations

import importlib.util
import math
import warnings
from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.mpc.problem import MPCOptions, MPCProblem, clip_command
from finroll.errors import FinrollError

__all__ = [
    "DISCRETIZATIONS",
    "DoMPC",
    "DoMPCStepping",
    "PythonControlMPC",
    "do_mpc_available",
    "finroll_ipopt_settings",
    "import_do_mpc",
]

#: How :class:`DoMPC` discretises the dynamics.
DISCRETIZATIONS = ("collocation", "discrete")


def do_mpc_available() -> bool:
    """True when the optional extra ``peers`` (do-mpc) is installed."""
    return importlib.util.find_spec("do_mpc") is not None


def import_do_mpc() -> Any:
    """The ``do_mpc`` module; a clear error when the optional extra is not installed."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # do-mpc warns about its own optional features
            import do_mpc
    except ImportError as exc:
        raise FinrollError(
            "the do-mpc peer needs the optional extra: pip install 'finroll[peers]'"
        ) from exc
    return do_mpc


def finroll_ipopt_settings() -> dict[str, Any]:
    """``nmpc-ipopt``'s IPOPT and CasADi options in do-mpc's ``nlpsol_opts`` form."""
    from finroll.controllers.mpc.nmpc import _LEAN_OPTIONS, _WARM_OPTIONS

    out: dict[str, Any] = {f"ipopt.{k}": v for k, v in {**_LEAN_OPTIONS, **_WARM_OPTIONS}.items()}
    out.update({"expand": True, "calc_lam_p": False})
    return out


def _ocp(problem: ControlProblem, options: dict[str, Any]) -> MPCProblem:
    """The MPC problem the peers solve: finroll's, on the paper's weights unless given."""
    return MPCProblem.build(MPCOptions.parse("peer", {"weights": "paper", **options}), problem)


class DoMPCStepping(ControllerBase):
    """The stepping of a do-mpc controller held in ``self.mpc``: its reset and its step with
    ``u0`` set to the last applied command (so its first rate row sees finroll's ``u_prev``),
    the command clipped as finroll's MPCs clip theirs. The subclass builds ``mpc``, ``ocp``
    and the ``(2, 1)`` array ``_u0``.
    """

    mpc: Any
    ocp: MPCProblem
    _u0: np.ndarray

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Clear do-mpc's history and start its guess at ``x0``."""
        super().reset(x0, t0)
        mpc = self.mpc
        mpc.reset_history()
        mpc.x0 = np.asarray(x0, dtype=float).reshape(3, 1)
        mpc.u0 = np.array([[self.u_prev], [0.0]])
        mpc.set_initial_guess()

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        self._u0[0, 0] = self.u_prev
        self.mpc.u0 = self._u0
        u = self.mpc.make_step(x.reshape(3, 1))
        stats = self.mpc.solver_stats
        u0 = float(u[0, 0])
        return StepResult(
            clip_command(u0, self.u_prev, self.ocp.limits, self.Ts),
            Status.OK if stats["success"] else Status.FAILED,
            solver_time=float(stats["t_wall_total"]),
            iterations=int(stats["iter_count"]),
        )


class DoMPC(DoMPCStepping):
    """do-mpc's NMPC on the problem of ``nmpc-ipopt`` (see the module docstring).

    do-mpc sums its stage term over ``x_0..x_{N-1}`` and its terminal term at ``x_N``, as
    finroll does; the ``alpha_m`` bound is imposed at the interval ends ``x_1..x_N`` only
    (``cons_check_colloc_points = False`` and the terminal bounds); before each step ``u0`` is
    set to the last *applied* command, so that the first rate row sees finroll's ``u_prev``.
    IPOPT warm-starts in do-mpc's own way (the previous solution and multipliers, unshifted).

    Parameters
    ----------
    problem : ControlProblem
    discretization : {"collocation", "discrete"}
        ``"collocation"``: the continuous model ``model.f``, Radau collocation of degree
        ``degree``, one finite element per sample. ``"discrete"``: ``nmpc-ipopt``'s map
        ``model.discrete_exact_lag(Ts)``.
    degree : int
        Collocation degree (3: do-mpc's default is 2).
    tol : float
        IPOPT's tolerance (1e-8, as ``nmpc-ipopt``).
    ipopt : {"default", "finroll"}
        ``"finroll"``: the IPOPT settings of ``nmpc-ipopt`` where do-mpc takes them
        (:func:`~finroll.studies.peers.finroll_ipopt_settings`): its warm-start and lean options and
        the expanded (SX) NLP. Not transferable: ``nmpc-ipopt``'s Gauss-Newton Hessian (do-mpc's NLP
        has its own variable layout; it keeps IPOPT's exact Hessian). Both use MUMPS.
    **options
        The MPC options (:class:`~finroll.controllers.mpc.problem.MPCOptions`).
    """

    def __init__(
        self,
        problem: ControlProblem,
        discretization: str = "collocation",
        *,
        degree: int = 3,
        tol: float = 1e-8,
        ipopt: str = "default",
        **options: Any,
    ) -> None:
        super().__init__(problem)
        if discretization not in DISCRETIZATIONS:
            raise FinrollError(
                f"discretization must be one of {DISCRETIZATIONS}, got {discretization!r}"
            )
        do_mpc = import_do_mpc()
        self.name = f"do-mpc-{discretization}" + ("-tuned" if ipopt == "finroll" else "")
        self.ocp = o = _ocp(problem, options)
        continuous = discretization == "collocation"
        nmpc_map = problem.model.discrete_exact_lag(problem.Ts)  # nmpc-ipopt's prediction map
        m = do_mpc.model.Model("continuous" if continuous else "discrete", "SX")
        x = ca.vertcat(*(m.set_variable("_x", n) for n in ("phi", "p", "alpha_m")))
        ac, s = m.set_variable("_u", "alpha_c"), m.set_variable("_u", "s")
        rhs = problem.model.f(x, ac, 0.0) if continuous else nmpc_map(x, ac, 0.0)
        for i, n in enumerate(("phi", "p", "alpha_m")):
            m.set_rhs(n, rhs[i])
        m.setup()
        mpc = do_mpc.controller.MPC(m)
        st = mpc.settings
        st.n_horizon, st.t_step, st.n_robust = o.N, o.Ts, 0
        st.store_full_solution = False
        st.state_discretization = "collocation"
        st.collocation_type, st.collocation_deg, st.collocation_ni = "radau", degree, 1
        st.cons_check_colloc_points = False
        st.nlpsol_opts = {"ipopt.tol": tol, "ipopt.max_iter": 200, "record_time": True}
        if ipopt == "finroll":
            st.nlpsol_opts.update(finroll_ipopt_settings())
        self.settings = dict(st.nlpsol_opts)
        st.supress_ipopt_output()
        x = ca.vertcat(m.x["phi"], m.x["p"], m.x["alpha_m"])  # the symbols after setup
        ac, s = m.u["alpha_c"], m.u["s"]
        lterm = ca.bilin(ca.DM(o.Q), x, x) + o.R * ac**2 + o.slack_weight * s
        mpc.set_objective(mterm=ca.bilin(ca.DM(o.P), x, x), lterm=lterm + o.slack_quadratic * s**2)
        mpc.set_rterm(alpha_c=0.0, s=0.0)  # the rate is a constraint, not a penalty
        sat = o.limits.alpha_sat
        mpc.bounds["lower", "_u", "alpha_c"], mpc.bounds["upper", "_u", "alpha_c"] = -sat, sat
        mpc.bounds["lower", "_u", "s"] = 0.0
        mpc.bounds["lower", "_x", "alpha_m"], mpc.bounds["upper", "_x", "alpha_m"] = -sat, sat
        mpc.terminal_bounds["lower", "alpha_m"] = -sat
        mpc.terminal_bounds["upper", "alpha_m"] = sat
        self._append_rows(mpc, problem, o)
        self.mpc = mpc
        self._u0 = np.zeros((2, 1))

    @staticmethod
    def _append_rows(mpc: Any, problem: ControlProblem, o: MPCProblem) -> None:
        """The rate rows (the first against ``u_prev``) and the stall rows on ``x_{k+1}``."""
        with warnings.catch_warnings():  # do-mpc calls numpy on casadi values (a FutureWarning)
            warnings.simplefilter("ignore", FutureWarning)
            mpc.prepare_nlp()
        ox = mpc.opt_x
        prev = mpc.opt_p["_u_prev"][0]
        for k in range(o.N):
            uk = ox["_u", k, 0]
            mpc.nlp_cons.append(uk[0] - prev)
            mpc.nlp_cons_lb.append(-o.du)
            mpc.nlp_cons_ub.append(o.du)
            xn = ox["_x", k + 1, 0, -1]
            ae = problem.model.effective_angle(xn[1], xn[2])
            mpc.nlp_cons.append(ca.vertcat(ae - uk[1], ae + uk[1]))
            mpc.nlp_cons_lb.append(np.array([-np.inf, -o.alpha_stall]))
            mpc.nlp_cons_ub.append(np.array([o.alpha_stall, np.inf]))
            prev = uk[0]
        mpc.create_nlp()


class PythonControlMPC(ControllerBase):
    """python-control's ``create_mpc_iosystem`` on the QP of ``mpc-qp`` (SLSQP).

    The system is the discrete linearisation with ``u_prev`` as a fourth state (``u_prev+ =
    u``) and the slack as a second input. python-control's discrete-time problem has the time
    points ``0..N``, sums the stage cost over ``0..N-1``, adds ``terminal_cost(x_N, u_N)`` and
    imposes the trajectory constraints at all ``N + 1`` points: so magnitude, rate, ``alpha_m``
    and the stall pair ``|c x_k| <= stall + s_k`` are one ``LinearConstraint`` on ``[x, u]``,
    and ``w1 s_N + w2 s_N^2`` goes into the terminal cost. ``s_0`` only absorbs the measured
    state's excess (a constant) and ``u_N`` is free: the minimiser is that of ``mpc-qp``. One
    SLSQP solve per step through the iosystem's update function, which warm-starts from the
    shifted previous inputs.
    """

    name = "python-control-mpc"

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        import control as ct
        import control.optimal as opt
        from scipy.optimize import LinearConstraint

        self.ocp = o = _ocp(problem, options)
        Aa, Ba = np.zeros((4, 4)), np.zeros((4, 2))
        Aa[:3, :3], Ba[:3, 0], Ba[3, 0] = o.A, o.B[:, 0], 1.0
        sys = ct.ss(Aa, Ba, np.eye(4), np.zeros((4, 2)), dt=o.Ts)
        Q, R, P, w1, w2 = o.Q, o.R, o.P, o.slack_weight, o.slack_quadratic

        def cost(x: np.ndarray, u: np.ndarray) -> float:
            return float(x[:3] @ Q @ x[:3] + R * u[0] ** 2 + w1 * u[1] + w2 * u[1] ** 2)

        def terminal(x: np.ndarray, u: np.ndarray) -> float:
            return float(x[:3] @ P @ x[:3] + w1 * u[1] + w2 * u[1] ** 2)

        sat, du, stall, c = o.limits.alpha_sat, o.du, o.alpha_stall, o.c_alpha_e
        rows = np.zeros((6, 6))  # on [phi, p, alpha_m, u_prev, u, s]
        lb, ub = np.full(6, -np.inf), np.full(6, np.inf)
        rows[0, 4], lb[0], ub[0] = 1.0, -sat, sat
        rows[1, 4], rows[1, 3], lb[1], ub[1] = 1.0, -1.0, -du, du
        rows[2, 2], lb[2], ub[2] = 1.0, -sat, sat
        rows[3, :3], rows[3, 5], ub[3] = c, -1.0, stall
        rows[4, :3], rows[4, 5], lb[4] = c, 1.0, -stall
        rows[5, 5], lb[5] = 1.0, 0.0
        timepts = np.arange(o.N + 1) * o.Ts
        self._iosys = opt.create_mpc_iosystem(
            sys, timepts, cost, [LinearConstraint(rows, lb, ub)], terminal_cost=terminal
        )
        self._inputs = np.zeros(2 * (o.N + 1))

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the previous inputs (the next solve starts from zero)."""
        super().reset(x0, t0)
        self._inputs = np.zeros_like(self._inputs)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        xa = np.concatenate([x, [self.u_prev]])
        # the iosystem's state update: shift the inputs, solve, return the new inputs
        self._inputs = np.asarray(self._iosys._rhs(t, self._inputs, xa), dtype=float).ravel()
        u0 = float(self._inputs[0])
        if not math.isfinite(u0):
            return self.hold("python-control returned a non-finite input")
        return StepResult(clip_command(u0, self.u_prev, self.ocp.limits, self.Ts))
