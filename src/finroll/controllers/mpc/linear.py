"""``mpc-qp``: linear MPC on the discrete linearisation, one QP solve per step.

The problem is :class:`~.problem.MPCProblem` with the linear dynamics ``A x + B u + E d``;
its QP is the sparse one of :mod:`.sparse_qp`, posed in scaled variables (:mod:`.qp_scaling`:
the solvers' tolerances then mean the same for every weight choice). The default solver
(``solver = "daqp"``) works on that QP condensed to the inputs and slacks
(:mod:`.condensed_qp`: its matrices built once, per step a few matrix-vector products) with a
dense active-set solver (:mod:`.dense_solvers`); ``solver = "osqp"`` keeps the sparse QP, set
up and factorised once, with only the bound vectors changing per step: the measured state, the
wave preview (through ``E``) and the last command, written straight into the scaled vectors
that OSQP's extension reads (:class:`~.osqp.DirectOSQP`).

Why DAQP by default (issue 24; ``finroll bench --controllers mpc-qp``): on ``paper`` the step
takes 3-5x less time than with OSQP, and the closed loop is the exact one: within 1.3e-10 rad
of roll of OSQP solved to 1e-10, where OSQP at its default 1e-6 is 3.3e-7 rad of roll (and
5.7e-6 rad of fin angle) from it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import osqp

from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, StepResult
from finroll.controllers.mpc.condensed_qp import CondensedQP
from finroll.controllers.mpc.dense_solvers import make_dense_solver
from finroll.controllers.mpc.osqp import DirectOSQP, OSQPOptions, osqp_settings, osqp_status
from finroll.controllers.mpc.problem import MPCProblem, Plan
from finroll.controllers.mpc.qp_scaling import bryson_scaling
from finroll.controllers.mpc.sparse_qp import SparseQP
from finroll.controllers.options import options_class

__all__ = ["QP_SOLVERS", "LinearMPC", "LinearMPCOptions", "SparseQP"]

#: The QP solvers of ``mpc-qp``: the condensed QP with DAQP or proxqp, the sparse one with OSQP.
QP_SOLVERS = ("daqp", "proxqp", "osqp")


@options_class
class LinearMPCOptions(OSQPOptions):
    """Options of ``mpc-qp``: the MPC options, the solver, and OSQP's (used with osqp)."""

    solver: str = opt.choice(
        "daqp",
        "QP solver: daqp (the QP condensed to the inputs, dense active set: exact), proxqp "
        "(condensed, dense proximal method, tolerance 1e-8) or osqp (the sparse QP, ADMM; "
        "eps_abs, eps_rel, max_iter and polishing are its options).",
        QP_SOLVERS,
    )


class LinearMPC(ControllerBase):
    """Linear MPC on ``problem.linear`` (registry name ``mpc-qp``).

    Every matrix is built (and factorised) once; each step writes the measured state, the
    wave preview (through ``E``) and the last command into the QP's vectors, starts from the
    previous solve (DAQP: its active set; OSQP: the shifted primal and dual solution) and
    solves.

    Parameters
    ----------
    problem : ControlProblem
        Model, limits and sample time.
    **options
        :class:`LinearMPCOptions` (``finroll controllers mpc-qp`` lists them). Unknown names
        raise ``UnknownNameError``.

    Attributes
    ----------
    options : LinearMPCOptions
    mpc : MPCProblem
    qp : SparseQP
    condensed : CondensedQP or None
        The condensed QP (None with ``solver = "osqp"``).

    Notes
    -----
    Fallback: when the solver fails (FAILED or INFEASIBLE) the command is the next input of
    the last successful plan, clipped to the magnitude and rate limits (0 if there is none).
    ``StepResult.solver_time`` is the solver's own time (DAQP's or proxqp's solve; OSQP's
    update + solve + polish); ``info["qp_status"]`` its own status.
    """

    name = "mpc-qp"
    Options = LinearMPCOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        self.options = o = self.Options.parse(self.name, options)
        self.mpc = mpc = MPCProblem.build(o, problem)
        self._E = mpc.E
        self._c = mpc.c_alpha_e
        self.qp = qp = SparseQP(mpc)
        self.scaling = sc = bryson_scaling(qp, problem.params.natural_frequency)
        self._preview_on = mpc.preview is not None
        self.wave_source = mpc.wave_source  # fed by observe (wave_estimate)
        self._plan = Plan()
        self.condensed: CondensedQP | None = None
        if o.solver != "osqp":
            self.condensed = cq = CondensedQP(qp, sc, mpc.E)
            f, lo, hi = cq.vectors(np.zeros(3), None, 0.0)
            self._dense = make_dense_solver(
                o.solver, cq.H, cq.C, cq.lv, cq.uv, f, lo, hi, warm_start=mpc.warm_start
            )
            return
        P, q, A = sc.matrices(qp)
        self._ls = DirectOSQP.finite_bounds(sc.e * qp.l)  # the scaled bounds, written per step
        self._us = DirectOSQP.finite_bounds(sc.e * qp.u)
        self._solver = osqp.OSQP()
        self._solver.setup(P, q, A, self._ls, self._us, **osqp_settings(o))
        self._osqp = DirectOSQP(self._solver)
        self._rho0 = float(self._solver.settings.rho)
        self._e_x0, self._e_affine = sc.e[:3], sc.e[3 : mpc.n_x]
        self._r_rate, self._e_rate = int(qp.r_rate[0]), float(sc.e[qp.r_rate[0]])
        self._zero_start = (np.zeros(qp.n), np.zeros(qp.m))
        self._z: np.ndarray | None = None  # the next warm start, scaled
        self._y: np.ndarray | None = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the previous solution, the plan and the solver's state (active set, or
        OSQP's adapted step size)."""
        super().reset(x0, t0)
        self._plan.clear()
        if self.condensed is not None:
            self._dense.reset()
            return
        self._z = self._y = None
        self._solver.update_settings(rho=self._rho0)  # undo the adapted step size

    def _alpha_e(self, X: np.ndarray) -> np.ndarray:
        return X @ self._c

    def _write_bounds(self, x: np.ndarray, t: float) -> None:
        """Measured state, wave preview and last command into the scaled bound vectors."""
        ls, us = self._ls, self._us
        xs = x * self._e_x0
        ls[:3] = xs
        us[:3] = xs
        if self._preview_on:  # else the dynamics rows' right-hand sides stay zero
            d = self.mpc.wave_moment(t)
            c = (self._E[:, None] * d[None, :]).ravel(order="F") * self._e_affine
            ls[3 : self.mpc.n_x] = c
            us[3 : self.mpc.n_x] = c
        r, du, er = self._r_rate, self.mpc.du, self._e_rate
        ls[r] = (self.u_prev - du) * er
        us[r] = (self.u_prev + du) * er

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        if self.condensed is not None:
            return self._dense_step(x, t)
        mpc, qp, d = self.mpc, self.qp, self.scaling.d
        self._write_bounds(x, t)
        solver = self._osqp
        solver.update_bounds(self._ls, self._us)
        if mpc.warm_start:
            solver.warm_start(*(self._zero_start if self._z is None else (self._z, self._y)))
        sol = solver.solve()
        z = sol.x * d
        status = osqp_status(sol.status_val, float(z[mpc.iu[0]]) if z.size else np.nan)
        out: dict[str, Any] = {"qp_status": sol.status, "preview": self._preview_on}
        # the shifts gather within blocks of equal scale, so they apply to scaled vectors
        if status.is_failure:
            if self._z is not None:
                assert self._y is not None  # set with _z
                self._z, self._y = self._z[mpc.z_shift], self._y[qp.y_shift]
        else:
            self._z = mpc.shift_primal(z) / d
            self._y = sol.y[qp.y_shift]
        return mpc.finish(
            self._plan,
            status,
            z,
            self.u_prev,
            out,
            solver_time=sol.solver_time,
            iterations=sol.iterations,
            cost=sol.obj_val / self.scaling.c,
            alpha_e=self._alpha_e,
        )

    def _dense_step(self, x: np.ndarray, t: float) -> StepResult:
        """One step on the condensed QP: its vectors, one dense solve, the states back."""
        mpc, cq = self.mpc, self.condensed
        assert cq is not None
        d = mpc.wave_moment(t) if self._preview_on else None
        sol = self._dense.solve(*cq.vectors(x, d, self.u_prev))
        out: dict[str, Any] = {"qp_status": sol.flag, "preview": self._preview_on}
        ok = not sol.status.is_failure
        return mpc.finish(
            self._plan,
            sol.status,
            cq.primal(sol.v, x, d) if ok else np.zeros(0),
            self.u_prev,
            out,
            solver_time=sol.solver_time,
            iterations=sol.iterations,
            cost=cq.cost(sol.fval, x, d) if ok else np.nan,
            alpha_e=self._alpha_e,
        )
