"""``rrd-nmpc``: nonlinear MPC of heading and roll with the rudder on the 4-DOF model.

Multiple shooting on the ship's one CasADi model (the RK4 map
:attr:`~finroll.controllers.ship4.problem.ShipControlProblem.discrete`, every state but the
position, on which nothing depends: surge, sway, roll, yaw, heading, the rudder servo, the
shaft and the fins), solved by IPOPT from the previous solution and its multipliers shifted
(:mod:`.nmpc_nlp` builds the NLP). Over ``N`` samples

    min  sum_{k=1}^{N-1} l(x_k) + e_N' P e_N + rho r_rudder sum_{k=0}^{N-1} delta_c,k^2
    l(x) = q_r r^2 + q_psi (psi - psi_ref)^2 + q_p p^2 + q_phi phi^2
    s.t. x_{k+1} = F(x_k, [delta_c,k, n_op, 0], 0),  x_0 the estimated state,
         |delta_c,k| <= delta_max,  |delta_c,k - delta_k| <= T_R delta'_max

with the weights of ``rrd-mpc`` (on the states themselves: ``rrd-mpc`` with ``lowpass`` and
``highpass`` off; the band filters are not in this cost), ``e_N`` the terminal lateral
deviation ``[v, r, psi, p, phi, delta]`` and ``P`` the Riccati solution of the same weights
on the lateral model. The shaft is held at the operating point and the fins, if any, at zero; no
wave is predicted (``d = 0``), as in ``rrd-mpc`` without ``wave_estimate``. What the nonlinear
model adds over ``rrd-mpc``: the surge speed and the shaft that the linear model holds constant,
the rudder's inflow and the roll restoring away from straight running. IPOPT failing
(infeasible, iteration limit with a violated constraint) falls back to the first move of the
shifted previous plan, clipped (``info["fallback"] = "plan"``), else the rudder held.

Speed (issue 23): the constraints and their Jacobian are compiled C (``jit``), IPOPT starts
from the shifted primal and dual solution with the warm-start and lean options of
``nmpc-ipopt``, and the position is not predicted; the NLP is the same (the commands equal the
previous formulation's within IPOPT's tolerance: ``tests/ship/test_rrd_nmpc.py``).
``pytest benchmarks/test_ship_step_time.py -k ratio`` gives the step and where it goes
(docs/son-nomoto.md, "Per-step time"). ``info`` has IPOPT's ``function_time`` and
``jacobian_time`` [s] of the step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import Status, StepResult
from finroll.controllers.mpc.nmpc import ipopt_status
from finroll.controllers.options import Options, options_class
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.common import dlqr
from finroll.controllers.ship4.nmpc_nlp import build_shooting_nlp, predicted_states
from finroll.controllers.ship4.problem import ShipControlProblem, wrap_angle
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["RRDNonlinearMPC", "ShipNMPCOptions"]

_LATERAL = ("v", "r", "psi", "p", "phi", "delta")
#: The NLP's functions IPOPT evaluates (CasADi's timers ``t_wall_nlp_*``).
_FUNCTIONS = ("f", "g", "grad_f", "jac_g", "jac_fg", "hess_l")


@options_class
class ShipNMPCOptions(Options):
    """Options of ``rrd-nmpc``."""

    q_psi: float = opt.real(
        1.0, "Weight on the heading error.", unit="1/rad^2", within=Interval(0.0, lo_open=True)
    )
    q_r: float = opt.real(1000.0, "Weight on the yaw rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_p: float = opt.real(1000.0, "Weight on the roll rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_phi: float = opt.real(10.0, "Weight on the roll angle.", unit="1/rad^2", within=NON_NEGATIVE)
    r_rudder: float = opt.real(
        5.0, "Weight on the rudder command.", unit="1/rad^2", within=POSITIVE
    )
    rho: float = opt.real(
        1.0, "Multiplies the command weight: the effort knob (smaller: more).", within=POSITIVE
    )
    horizon: int = opt.integer(20, "Prediction horizon N.", unit="samples", within=Interval(2, 200))
    rate_limit: bool = opt.flag(True, "Keep the servo off its rate limit (constraint).")
    tol: float = opt.real(1e-8, "IPOPT's tolerance.", within=POSITIVE)
    max_iter: int = opt.integer(100, "IPOPT's iteration limit.", within=Interval(1))
    jit: bool = opt.flag(
        True,
        "Compile the constraints and their Jacobian with a C compiler, once per problem "
        "(cached in the user cache folder); without one, a warning and CasADi's virtual "
        "machine (same numbers, slower).",
    )


class RRDNonlinearMPC(ShipControllerBase):
    """Nonlinear MPC of heading and roll with the rudder (module docstring)."""

    name = "rrd-nmpc"
    actuators = "rudder"
    Options = ShipNMPCOptions
    #: Whether the solver of a warm step is one SQP step (``rrd-nmpc-rti``).
    real_time_iteration = False

    def __init__(self, problem: ShipControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        model, lim = problem.model, problem.limits
        x_op, u_op = problem.operating_point
        self._x_op, self._u_op = np.array(x_op), np.array(u_op)
        lat = problem.lateral
        A, B, _ = lat.select(_LATERAL, ("delta_c",))
        Q = np.diag([0.0, o.q_r, o.q_psi, o.q_p, o.q_phi, 0.0])
        R = np.array([[o.rho * o.r_rudder]])
        _, P = dlqr(A, B, Q, R)
        self.terminal_weight = P
        self._rows = [model.index(k) for k in _LATERAL]
        self._ipsi = model.index("psi")
        self._kept = kept = predicted_states(problem)
        self._idelta = kept.index(model.index("delta"))  # in the predicted states
        self._ns, self._N = len(kept), o.horizon  # predicted states
        nlp = build_shooting_nlp(
            problem,
            horizon=o.horizon,
            Q=Q,
            P=P,
            r=float(R[0, 0]),
            rows=self._rows,
            ipopt={"tol": o.tol, "max_iter": o.max_iter},
            jit=o.jit,
            rti=self.real_time_iteration,
        )
        self._solver, self.jit_compiler, self._rti = nlp.solver, nlp.compiler, nlp.rti
        N, nx = self._N, self._ns
        step = lim.rudder_step if o.rate_limit else np.inf
        self._lbx = np.concatenate([np.full((N + 1) * nx, -np.inf), np.full(N, -lim.rudder_max)])
        self._ubx = -self._lbx
        big = 1e20
        self._lbg = np.concatenate([np.zeros((N + 1) * nx), np.full(N, -min(step, big))])
        self._ubg = -self._lbg
        self._warm: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the previous solution."""
        super().reset(x0, t0)
        self._warm = None

    def _solver_now(self) -> Any:
        """The NLP solver of this step (IPOPT; :mod:`.nmpc_rti` chooses)."""
        return self._solver

    def _status(self, solver: Any, return_status: str, violation: float, u0: float) -> Status:
        """The step's status from the solver's return status (:func:`ipopt_status`)."""
        return ipopt_status(return_status, violation, u0)

    def _shift(self, v: np.ndarray) -> np.ndarray:
        """A vector of the layout of ``w`` (or of ``g``: the same) shifted by one sample, the
        last node and the last command repeated."""
        N, nx = self._N, self._ns
        X, U = v[: (N + 1) * nx].reshape(N + 1, nx), v[(N + 1) * nx :]
        return np.concatenate([X[1:].ravel(), X[-1], U[1:], U[-1:]])

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        N, nx = self._N, self._ns
        heading = float(self._x_op[self._ipsi])
        psi_ref = float(x[self._ipsi]) - wrap_angle(float(x[self._ipsi]) - heading)
        s = x[self._kept]
        if self._warm is None:
            w0 = np.concatenate([np.tile(s, N + 1), np.full(N, float(s[self._idelta]))])
            lam_x0, lam_g0 = np.zeros(w0.size), np.zeros(self._lbg.size)
        else:
            w0, lam_x0, lam_g0 = self._warm
            w0[:nx] = s
        solver = self._solver_now()
        sol = solver(
            x0=w0,
            p=np.concatenate([s, [psi_ref]]),
            lbx=self._lbx,
            ubx=self._ubx,
            lbg=self._lbg,
            ubg=self._ubg,
            lam_x0=lam_x0,
            lam_g0=lam_g0,
        )
        stats = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        violation = float(max(np.max(self._lbg - g), np.max(g - self._ubg), 0.0))
        u0 = float(w[(N + 1) * nx])
        status = self._status(solver, stats["return_status"], violation, u0)
        info: dict[str, Any] = {
            "ipopt_status": stats["return_status"],
            "violation": violation,
            # of IPOPT's t_wall_total [s]: the evaluations, and the Jacobian's share of them
            "function_time": sum(stats.get(f"t_wall_nlp_{k}", 0.0) for k in _FUNCTIONS),
            "jacobian_time": float(
                stats.get("t_wall_nlp_jac_g", stats.get("t_wall_nlp_jac_fg", 0))
            ),
            "method": "sqp-step" if solver is self._rti else "ipopt",
        }
        if status.is_failure:
            if self._warm is None:
                return self.hold(f"IPOPT: {stats['return_status']}")
            w, lam_x, lam_g = self._warm
            u0 = float(w[(N + 1) * nx])
            info["fallback"] = "plan"
        else:
            lam_x, lam_g = np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel()
        # the next start: this plan and its multipliers shifted by one sample
        self._warm = (self._shift(w), self._shift(lam_x), self._shift(lam_g))
        return StepResult(
            self.problem.command(u0, 0.0),  # type: ignore[arg-type]  # a command vector
            status if not info.get("fallback") else Status.FAILED,
            solver_time=float(stats["t_wall_total"]),
            iterations=int(stats["iter_count"]),
            info=info,
        )
