"""``nmpc-rti``: nonlinear MPC by real-time iteration (one SQP step per sample).

Each sample linearises the prediction map ``F`` (``model.discrete_exact_lag``: the actuator
lag exact, 4 RK4 substeps for roll; its accuracy is stated there) and the nonlinear effective
angle ``alpha_e`` along
the shifted previous trajectory (stage 0 at the measured state), solves one QP and applies its
first move (Diehl's real-time iteration with a Gauss-Newton Hessian). With the quadratic cost
of :mod:`.problem` the Gauss-Newton Hessian is the cost Hessian itself, so it never changes:
only the constraint matrix values (``A_k``, ``B_k`` and the stall gradients) and the vectors
are updated in the OSQP workspace, whose sparsity is fixed at construction.

Variables are absolute (not deviations), so the QP has the layout of ``mpc-qp``'s
(:class:`.sparse_qp.SparseQP`), with ``x_{k+1} - A_k x_k - B_k u_k = F(xb_k, ub_k, d_k) - A_k
xb_k - B_k ub_k`` and the stall rows ``alpha_e(xb) + G (x - xb)`` within the limit plus slack.
All ``N`` stage linearisations come from one call of a CasADi function ``.map(N)``.

Where the time of a step goes (the paper's case, 2-core machine): the linearisation is 20
stages of the exact-lag map and its Jacobian (reverse mode: 3 adjoint sweeps, a third fewer
instructions than forward mode), compiled by default (``jit``, issue 24; in CasADi's virtual
machine, at 1.7 ns per instruction, it was half of the step); OSQP's share is the numeric
refactorisation after ``update(Ax=)``, the ADMM iterations and the polish; the block-diagonal
Hessian's explicit zeros are dropped (:class:`.sparse_qp.SparseQP`). The tolerances and the
scaling are RTI's own (see :class:`RTIOptions`).

The default ``solver = "daqp"`` (issue 24) solves each sample's QP condensed instead
(:mod:`.rti_condensed`: the form ``finroll export`` writes as C): on ``paper`` (``finroll
bench --controllers nmpc-rti``, loaded 2-core machine) 0.36 ms a step against 4.2 ms with
OSQP, and the exact QP solution (the OSQP closed loop at 1e-4 with polishing is 1.1e-7 rad of
roll from it on ``paper``, 5.0e-8 on ``ss6``). What follows describes ``solver = "osqp"``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import osqp

from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, StepResult
from finroll.controllers.mpc.jit import JIT_COMPILERS, jit_compile
from finroll.controllers.mpc.osqp import OSQPOptions, osqp_settings, osqp_status
from finroll.controllers.mpc.problem import MPCProblem, Plan
from finroll.controllers.mpc.qp_scaling import bryson_scaling
from finroll.controllers.mpc.rti_condensed import CondensedRTI, condensed_rti_function
from finroll.controllers.mpc.rti_stage import (
    _N_OUT,
    _ROW_A,
    _ROW_B,
    _ROW_G,
    _ROW_H,
    prediction_map,
    stage_linearization,
)
from finroll.controllers.mpc.sparse_qp import SparseQP
from finroll.controllers.options import options_class
from finroll.validate import NON_NEGATIVE, POSITIVE

__all__ = [
    "JIT_COMPILERS",
    "REFINE_EPS",
    "RTIOptions",
    "RealTimeIterationMPC",
    "jit_compile",
    "prediction_map",
    "stage_linearization",
]


@options_class
class RTIOptions(OSQPOptions):
    """Options of ``nmpc-rti``: OSQP's, with the tolerances loosened to 1e-4 and four Ruiz
    scaling passes instead of ten, and ``jit``.

    With ``warm_start`` OSQP starts from the shifted previous primal and dual solution, else
    from zero; the linearisation always follows the shifted trajectory (that is the method).
    With ``polishing`` a solve whose polish fails continues to :data:`REFINE_EPS`.

    Why 1e-4 is accurate enough: one RTI step is a single Gauss-Newton step of the nonlinear
    problem, so a QP solution more accurate than that step gains nothing; and with polishing
    (on by default) OSQP ends by solving the equality-constrained QP on the active set it
    found, which is exact once ADMM has identified that set, long before 1e-6. Where the polish
    fails, the solve continues to :data:`REFINE_EPS` (the 1e-6 of the other OSQP controllers),
    so every QP solution is polished or as accurate as with 1e-6. Measured on RTI's
    closed-loop states (``paper``; ``ss6``; ``paper`` with the stall limit at 0.25 rad): 15.1,
    17.1 and 36 ADMM iterations per step on average instead of 27, 38 and 91; the polish failed
    (and the solve continued) on 0, 0 and 2.5 % of the steps; the first moves equal those of a
    1e-10 solve to 1e-15 rad, while the RTI step itself is up to 3e-4, 2e-5 and 0.15 rad from
    the converged ``nmpc-ipopt``. Without the continuation, 1e-4 would leave the first move up
    to 1.8e-2 rad off on the failed-polish steps of the stall case.

    Why ``scaling = 4``: OSQP recomputes its Ruiz equilibration on every matrix update, which
    RTI makes every step (``mpc-qp`` never does), at about 3 us per pass here; the scaling only
    preconditions ADMM (termination and polish use the unscaled problem). Four passes need the
    same iterations as ten in the three cases above and save 20-40 us per step; two save a
    little more on ``paper`` but need 18 % more iterations in the stall case.
    """

    eps_abs: float = opt.real(
        1e-4,
        "OSQP's absolute tolerance: enough for one Gauss-Newton step; with polishing, a solve "
        "whose polish fails continues to 1e-6.",
        within=POSITIVE,
    )
    eps_rel: float = opt.real(1e-4, "OSQP's relative tolerance (as eps_abs).", within=POSITIVE)
    scaling: int = opt.integer(
        4, "OSQP's Ruiz scaling passes, redone at every matrix update.", within=NON_NEGATIVE
    )
    solver: str = opt.choice(
        "daqp",
        "QP solver: daqp (each sample's QP condensed to the inputs, dense active set: exact; "
        "the form finroll export writes as C) or osqp (the sparse QP, ADMM; eps_abs, eps_rel, "
        "max_iter, polishing and scaling are its options).",
        ("daqp", "osqp"),
    )
    jit: bool = opt.flag(
        True,
        "Compile the stage linearisation with a C compiler, once per problem (cached in the "
        "user cache folder); without one, a warning and CasADi's virtual machine (same "
        "numbers, slower).",
    )


#: Tolerance a solve continues to when its polish fails (with looser ``eps_abs``/``eps_rel``).
REFINE_EPS = 1e-6


class RealTimeIterationMPC(ControllerBase):
    """Real-time iteration NMPC on :func:`prediction_map` (registry name ``nmpc-rti``).

    Parameters
    ----------
    problem : ControlProblem
        Model, limits and sample time.
    **options
        :class:`RTIOptions` (``finroll controllers nmpc-rti`` lists them).

    Attributes
    ----------
    options : RTIOptions
    mpc : MPCProblem
    qp : SparseQP
    jit_compiler : str or None
        The compiler of the stage linearisation; None when CasADi's virtual machine evaluates
        it.

    Notes
    -----
    After ``reset(x0)`` the first linearisation trajectory is the LQR closed loop of ``F`` from
    ``x0`` without waves. Fallback: when OSQP fails (FAILED or INFEASIBLE) the command is the
    next input of the last successful plan, clipped to the magnitude and rate limits (0 if
    there is none), and the trajectory is shifted. ``StepResult.solver_time`` is OSQP's update
    + solve + polish time and ``iterations`` its ADMM iterations, both summed over the refining
    solve when there is one (``info["refined"]``; the first step after ``reset`` also counts
    reset's rho update, as OSQP adds up update time until a solve); ``info["linearize_time"]``
    [s] is the CasADi evaluation and the assembly of the QP data.

    Per step the stage inputs are gathered from the shifted trajectory, the CasADi map writes
    its result into a preallocated buffer (zero copy) and the constraint values ``Ax`` are one
    gather from it with a precomputed index map (taken from :meth:`SparseQP.update_matrices`
    at construction, so the layout is defined there only).
    """

    name = "nmpc-rti"
    Options = RTIOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        super().__init__(problem)
        self.options = o = self.Options.parse(self.name, options)
        self.mpc = mpc = MPCProblem.build(o, problem)
        self._F = prediction_map(problem)
        stage = stage_linearization(problem)
        self.jit_compiler: str | None = None
        self._dense: CondensedRTI | None = None
        self.wave_source = mpc.wave_source  # fed by observe (wave_estimate)
        if o.solver == "daqp":
            sc = bryson_scaling(SparseQP(mpc), problem.params.natural_frequency)
            fn = condensed_rti_function(stage, mpc)
            fn, self.jit_compiler = jit_compile(fn, purpose=self.name) if o.jit else (fn, None)
            self._dense, self._plan = CondensedRTI(mpc, fn, sc), Plan()
            return
        if o.jit:
            stage, self.jit_compiler = jit_compile(stage, purpose=self.name)
        self._stages = stage.map(mpc.N)
        self.qp = qp = SparseQP(mpc)
        self._solver = osqp.OSQP()
        self._solver.setup(qp.P, qp.q, qp.A, qp.l, qp.u, **osqp_settings(o), scaling=o.scaling)
        self._rho0 = float(self._solver.settings.rho)
        self._eps = {"eps_abs": o.eps_abs, "eps_rel": o.eps_rel}
        self._refine = o.polishing and max(o.eps_abs, o.eps_rel) > REFINE_EPS
        self._preview_on = mpc.preview is not None
        self.wave_source = mpc.wave_source  # fed by observe (wave_estimate)

        N, n = mpc.N, qp.n
        # zero-copy evaluation: CasADi reads and writes these flat (column-major) arrays
        self._stage_in_flat = np.zeros(8 * N)
        self._stage_in = self._stage_in_flat.reshape((8, N), order="F")  # a view
        self._in_src = self._stage_input_index(qp)
        self._zx = np.zeros(n + 4)  # [z, x, 0], the source of the stage inputs
        self._ax_src, self._ax_sign, ax_const = self._constraint_index(qp, N)
        # the stage outputs, followed by the constant entries of the constraint matrix
        self._out_ext = np.concatenate([np.zeros(_N_OUT * N), ax_const])
        self._stage_out = self._out_ext[: _N_OUT * N].reshape((_N_OUT, N), order="F")
        self._ax = np.empty(self._ax_src.size)
        self._buffer, self._evaluate = self._stages.buffer()
        # casadi's stub wants a size (SWIG reads it from the buffer); numpy's stubs give
        # ndarray __buffer__ only from Python 3.12 on
        self._buffer.set_arg(0, memoryview(self._stage_in_flat))  # type: ignore[call-arg, arg-type]
        self._buffer.set_res(0, memoryview(self._out_ext[: _N_OUT * N]))  # type: ignore[call-arg, arg-type]
        self._plan = Plan()
        self._z: np.ndarray | None = None  # shifted previous primal solution
        self._y: np.ndarray | None = None

    @staticmethod
    def _stage_input_index(qp: SparseQP) -> np.ndarray:
        """Index into ``[z (n), x (3), 0]`` of every stage input, column-major ``(8, N)``.

        Stage ``k`` is linearised at ``(xb_k, ub_k, d_k, xb_{k+1})`` with ``xb_0`` the measured
        state ``x`` and the others from the shifted trajectory ``z``; ``d_k`` points at the
        zero (it is written separately when the preview is on).
        """
        N, n = qp.N, qp.n
        idx = np.empty((8, N), dtype=np.intp)
        k = np.arange(N)
        for i in range(3):
            idx[i] = 3 * k + i
            idx[i, 0] = n + i
            idx[5 + i] = 3 * (k + 1) + i
        idx[3] = qp.iu
        idx[4] = n + 3
        return idx.ravel(order="F")

    @staticmethod
    def _constraint_index(qp: SparseQP, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gather ``Ax = sign * [stage outputs, constants][src]`` equal to ``update_matrices``.

        ``update_matrices`` is affine with every output either a constant or a stage entry
        times +-1: probing it with the (1-based) positions of the entries in the flat stage
        output, once and twice over, gives the position and sign of each varying value; the
        values that do not change are the constants.

        Returns
        -------
        src : ndarray of int
            Index of each ``Ax`` entry into the stage outputs followed by the constants.
        sign : ndarray
            +-1 per entry.
        constants : ndarray
            The constant entries of the constraint matrix, in order.
        """
        k = np.arange(N)[:, None]
        pos_A = (_N_OUT * k + _ROW_A + np.arange(9)).ravel() + 1.0
        pos_B = (_N_OUT * k + _ROW_B + np.arange(3)).ravel() + 1.0
        pos_G = (_N_OUT * k + _ROW_G + np.arange(3)).ravel() + 1.0
        once = qp.update_matrices(pos_A, pos_B, pos_G)
        diff = qp.update_matrices(2 * pos_A, 2 * pos_B, 2 * pos_G) - once
        varying = diff != 0.0
        src = np.empty(once.size, dtype=np.intp)
        src[varying] = np.rint(np.abs(diff[varying])).astype(np.intp) - 1
        constants = once[~varying]
        src[~varying] = _N_OUT * N + np.arange(constants.size)
        sign = np.where(varying, np.sign(diff), 1.0)
        return src, sign, constants

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Start the linearisation trajectory from an LQR rollout; clear the solver's state."""
        super().reset(x0, t0)
        self._plan.clear()
        self._z = self._initial_guess(np.asarray(x0, dtype=float).reshape(3))
        if self._dense is not None:
            self._dense.z = self._z
            return self._dense.reset()
        self._y = np.zeros(self.qp.m)
        self._solver.update_settings(rho=self._rho0)  # undo the adapted step size

    def _initial_guess(self, x0: np.ndarray) -> np.ndarray:
        mpc, sat = self.mpc, self.mpc.limits.alpha_sat
        z = np.zeros(mpc.n)
        x = x0.copy()
        for k in range(mpc.N):
            z[3 * k : 3 * k + 3] = x
            u = float(np.clip(-mpc.K @ x, -sat, sat))
            z[mpc.iu[k]] = u
            x = np.asarray(self._F(x, u, 0.0)).ravel()
        z[mpc.x_N] = x
        return z

    def _linearize(self, x: np.ndarray, t: float) -> np.ndarray:
        """Stage linearisations along the shifted trajectory into the QP; returns ``Ax``."""
        qp, n = self.qp, self.qp.n
        zx = self._zx
        zx[:n] = self._z
        zx[n : n + 3] = x
        np.take(zx, self._in_src, out=self._stage_in_flat)
        if self._preview_on:
            self._stage_in[4] = self.mpc.wave_moment(t)
        self._evaluate()
        out = self._stage_out
        qp.set_x0(x)
        qp.set_affine(out[0:3])
        qp.set_u_prev(self.u_prev)
        qp.set_stall_offset(out[_ROW_H])
        ax = self._ax
        np.take(self._out_ext, self._ax_src, out=ax)
        ax *= self._ax_sign
        return ax

    def _solve(self) -> tuple[Any, int, float, bool]:
        """Solve; when the polish fails, continue from the iterate to :data:`REFINE_EPS`.

        Returns OSQP's result, the iterations and OSQP's time [s] (both summed over the two
        solves) and whether the refining solve ran.
        """
        solver = self._solver
        res = solver.solve(raise_error=False)
        info = res.info
        iterations = int(info.iter)
        solver_time = float(info.update_time + info.solve_time + info.polish_time)
        if not (self._refine and info.status_val == 1 and info.status_polish != 1):
            return res, iterations, solver_time, False
        if self.mpc.warm_start:  # else OSQP starts from zero, as every solve does
            solver.warm_start(x=np.array(res.x, dtype=float), y=np.array(res.y, dtype=float))
        solver.update_settings(eps_abs=REFINE_EPS, eps_rel=REFINE_EPS)
        try:
            res = solver.solve(raise_error=False)
        finally:
            solver.update_settings(**self._eps)
        info = res.info
        solver_time += float(info.solve_time + info.polish_time)
        return res, iterations + int(info.iter), solver_time, True

    def _alpha_e(self, X: np.ndarray) -> np.ndarray:
        """The QP's (linearised) alpha_e prediction of ``x_1..x_N``, ``G_k x_k - h_k``."""
        out = self._stage_out
        return (out[_ROW_G:] * X.T).sum(axis=0) - out[_ROW_H]

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        if self._dense is not None:
            if self._dense.z is None:  # stepped without reset
                self._dense.z = self._initial_guess(x)
            return self._dense.step(x, t, self.u_prev, self._plan)
        mpc, qp = self.mpc, self.qp
        if self._z is None:  # stepped without reset
            self._z, self._y = self._initial_guess(x), np.zeros(qp.m)
        start = time.perf_counter()
        Ax = self._linearize(x, t)
        linearize_time = time.perf_counter() - start
        self._solver.update(Ax=Ax, l=qp.l, u=qp.u)
        if mpc.warm_start:
            self._solver.warm_start(x=self._z, y=self._y)
        res, iterations, solver_time, refined = self._solve()
        info = res.info
        z = np.array(res.x, dtype=float)
        status = osqp_status(info.status_val, float(z[mpc.iu[0]]) if z.size else np.nan)
        out: dict[str, Any] = {
            "osqp_status": str(info.status),
            "preview": self._preview_on,
            "linearize_time": linearize_time,
            "refined": refined,
        }
        if status.is_failure:  # the linearisation follows the shifted trajectory on
            self._z = mpc.shift_primal(self._z)
            assert self._y is not None  # set with _z
            self._y = self._y[qp.y_shift]
        else:
            self._z = mpc.shift_primal(z)
            self._y = np.take(res.y, qp.y_shift)
        return mpc.finish(
            self._plan,
            status,
            z,
            self.u_prev,
            out,
            solver_time=solver_time,
            iterations=iterations,
            cost=float(info.obj_val),
            alpha_e=self._alpha_e,
        )
