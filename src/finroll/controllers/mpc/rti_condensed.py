"""``nmpc-rti`` with ``solver = "daqp"``: each sample's QP condensed to the inputs, one DAQP solve.

The QP of a real-time iteration (:mod:`.nmpc_rti`) has stage-varying ``A_k, B_k`` and stall
gradients, so its condensed form changes every sample. One CasADi SX function
(:func:`condensed_rti_function`) takes the measured state, the wave moments and the shifted
trajectory and returns the whole condensed QP in the scaled variables of
:mod:`.qp_scaling` (inputs by ``alpha_sat``, slacks by ``alpha_stall``, rows by the same
ranges, the cost by its curvature in the first input): the stage linearisations, the free
response ``zeta_{k+1} = A_k zeta_k + c_k`` and the input responses ``Gamma_{k+1,j} = A_k
Gamma_{k,j}``, ``Gamma_{k+1,k} = B_k``, and the Hessian by the backward recursion ``Y_{m,j} =
W_m Gamma_{m,j} + A_m' Y_{m+1,j}``, ``H_ij = B_i' Y_{i+1,j}`` (O(N^2) operations where the
product ``Gamma' W Gamma`` would be O(N^3)). It is compiled once per problem (:mod:`.jit`) and
is the same code that ``finroll export --controller nmpc-rti`` writes as C, so the exported
controller computes what this one does. The weights are an input, so the compiled code
depends on the ship, the sample time and the horizon only (``finroll tune`` sweeping the
effort knob compiles once).

DAQP then refactorises the Hessian (``2N`` variables) every sample and starts from its last
active set. The minimiser is that of the sparse QP (DAQP ends on the exact minimiser of its
active set): the closed loop on ``paper`` is 3.9e-11 rad of roll from OSQP's solved to 1e-10
and 1.1e-7 rad from the default OSQP one (``solver = "osqp"``, at its tolerance 1e-4 with
polishing).
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers.base import StepResult
from finroll.controllers.mpc.dense_solvers import DAQPSolver
from finroll.controllers.mpc.problem import MPCProblem, Plan
from finroll.controllers.mpc.qp_scaling import QPScaling

__all__ = ["N_PAR", "CondensedRTI", "condensed_rti_function", "rti_layout", "rti_parameters"]


def rti_layout(N: int) -> dict[str, slice]:
    """Slices of the condensed function's flat output (C order where a matrix): the Hessian,
    the general rows, the linear cost, the rows' bounds, the input responses ``Gamma`` (3N x
    N), the free response ``zeta`` (3N), the stall gradients ``G_k`` and offsets ``h_k``."""
    nv, nr = 2 * N, 4 * N
    sizes = {
        "hess": nv * nv,
        "rows": nr * nv,
        "f": nv,
        "lo": nr,
        "hi": nr,
        "gam": 3 * N * N,
        "zeta": 3 * N,
        "grad": 3 * N,
        "offset": N,
    }
    out, start = {}, 0
    for name, size in sizes.items():
        out[name] = slice(start, start + size)
        start += size
    return out


#: Length of the weight input of :func:`condensed_rti_function`.
N_PAR = 22


def condensed_rti_function(stage: ca.Function, mpc: MPCProblem) -> ca.Function:
    """The condensed QP of one RTI sample as a CasADi function (see the module docstring).

    Parameters
    ----------
    stage : casadi.Function
        The stage linearisation of :func:`.rti_stage.stage_linearization`.
    mpc : MPCProblem
        The horizon and the limits (the weights are an input: :func:`rti_parameters`).

    Returns
    -------
    casadi.Function
        ``rti_qp(w, par) -> out`` with ``w = [x (3), d (N), xb_1..xb_N (3N), ub_0..ub_{N-1}
        (N)]``, ``par`` of :func:`rti_parameters`, and ``out`` the concatenation of
        :func:`rti_layout` (``A`` row-major: rows rate, ``alpha_m``, stall upper, stall
        lower; columns ``N`` scaled inputs, ``N`` scaled slacks).

    Notes
    -----
    Built from matrix expressions (MX), whose structural zeros CasADi keeps (``Gamma_k`` has
    ``k`` non-zero columns), so the generated code is a few hundred small matrix operations
    around one mapped call of the stage: it compiles in seconds where the same condensing
    written out as scalar expressions (about 2.5e4 of them) took 40 s at ``-O2``.
    """
    N = mpc.N
    sat, stall = mpc.limits.alpha_sat, mpc.alpha_stall
    e_rate, big = 1.0 / sat, 1e30
    w = ca.MX.sym("w", 3 + 5 * N)
    par = ca.MX.sym("par", N_PAR)  # the weights: an input, so one compilation serves them all
    Q, P = ca.reshape(par[0:9], 3, 3), ca.reshape(par[9:18], 3, 3)
    R, c, w1, w2 = par[18], par[19], par[20], par[21]
    x0 = w[0:3]
    xb = ca.horzcat(x0, ca.reshape(w[3 + N : 3 + 4 * N], 3, N))
    so = stage.map(N)(ca.vertcat(xb[:, :N], w[3 + 4 * N :].T, w[3 : 3 + N].T, xb[:, 1:]))
    cs = [so[0:3, k] for k in range(N)]
    A = [ca.reshape(so[3:12, k], 3, 3) for k in range(N)]
    B = [so[12:15, k] for k in range(N)]
    h = [so[15, k] for k in range(N)]
    G = [so[16:19, k] for k in range(N)]
    eye = ca.DM.eye(N)
    zeta, gam = [x0], [ca.MX(3, N)]  # gam[k] = d x_k / d u (3 x N, k non-zero columns)
    for k in range(N):
        zeta.append(ca.mtimes(A[k], zeta[k]) + cs[k])
        gam.append(ca.mtimes(A[k], gam[k]) + ca.mtimes(B[k], eye[k, :]))
    W = [Q] * N + [P]
    Y, y = ca.mtimes(W[N], gam[N]), ca.mtimes(W[N], zeta[N])
    H_rows, f = [ca.MX(1, N)] * N, [ca.MX(1, 1)] * N
    for m in range(N - 1, -1, -1):  # Y = Y_{m+1}: H[m, :] = B_m' Y_{m+1}
        H_rows[m] = ca.mtimes(B[m].T, Y)
        f[m] = ca.mtimes(B[m].T, y)
        Y = ca.mtimes(W[m], gam[m]) + ca.mtimes(A[m].T, Y)
        y = ca.mtimes(W[m], zeta[m]) + ca.mtimes(A[m].T, y)
    H_uu = ca.vertcat(*H_rows) + R * eye
    Hs = ca.diagcat(c * sat**2 * H_uu, (c * stall**2 * w2) * eye)
    fs = ca.vertcat(c * sat * ca.vertcat(*f), ca.DM.ones(N) * (c * stall * w1))
    rate = ca.DM(N, N)
    for k in range(N):
        rate[k, k] = 1.0
        if k > 0:
            rate[k, k - 1] = -1.0
    am = ca.vertcat(*(gam[k + 1][2, :] for k in range(N)))
    stall_u = ca.vertcat(*(ca.mtimes(G[k].T, gam[k + 1]) for k in range(N))) * (sat / stall)
    gz = ca.vertcat(*(ca.dot(G[k], zeta[k + 1]) for k in range(N)))
    hv, am0 = ca.vertcat(*h), ca.vertcat(*(zeta[k + 1][2] for k in range(N)))
    rows = ca.vertcat(
        ca.horzcat(rate, ca.DM(N, N)),
        ca.horzcat(am, ca.DM(N, N)),
        ca.horzcat(stall_u, -eye),
        ca.horzcat(stall_u, eye),
    )
    ones = ca.DM.ones(N)
    lo = ca.vertcat(
        -mpc.du * e_rate * ones, -1.0 - am0 / sat, -big * ones, (hv - stall - gz) / stall
    )
    hi = ca.vertcat(mpc.du * e_rate * ones, 1.0 - am0 / sat, (stall + hv - gz) / stall, big * ones)
    gam_all = ca.vertcat(*gam[1:])
    out = ca.vertcat(
        ca.vec(ca.densify(Hs)),
        ca.vec(ca.densify(rows.T)),
        fs,
        lo,
        hi,
        ca.vec(ca.densify(gam_all.T)),
        ca.vertcat(*zeta[1:]),
        ca.vertcat(*G),
        hv,
    )
    return ca.Function("rti_qp", [w, par], [ca.densify(out)])


def rti_parameters(mpc: MPCProblem, scaling: QPScaling) -> np.ndarray:
    """The ``par`` input of :func:`condensed_rti_function`: ``Q``, ``P`` (column-major),
    ``R``, the cost scale ``c``, the slack's L1 and quadratic weights."""
    return np.concatenate(
        [
            mpc.Q.ravel(order="F"),
            mpc.P.ravel(order="F"),
            [mpc.R, scaling.c, mpc.slack_weight, mpc.slack_quadratic],
        ]
    )


class CondensedRTI:
    """The step of ``nmpc-rti`` with ``solver = "daqp"`` (used by the controller).

    Parameters
    ----------
    mpc : MPCProblem
    qp_fn : casadi.Function
        :func:`condensed_rti_function` (compiled or not).
    scaling : QPScaling
        The scaling of the sparse QP (``cost`` in the step's info is the condensed objective
        divided by its cost scale, constants dropped).
    """

    def __init__(self, mpc: MPCProblem, qp_fn: ca.Function, scaling: QPScaling) -> None:
        N = mpc.N
        self.mpc, self.N = mpc, N
        self.layout = rti_layout(N)
        self._w = np.zeros(3 + 5 * N)
        self._out = np.zeros(self.layout["offset"].stop)
        self._buffer, self._evaluate = qp_fn.buffer()
        self._par = rti_parameters(mpc, scaling)
        self._buffer.set_arg(0, memoryview(self._w))  # type: ignore[call-arg, arg-type]
        self._buffer.set_arg(1, memoryview(self._par))  # type: ignore[call-arg, arg-type]
        self._buffer.set_res(0, memoryview(self._out))  # type: ignore[call-arg, arg-type]
        self._d_u = np.full(N, mpc.limits.alpha_sat)
        self._d_s = np.full(N, mpc.alpha_stall)
        self.lv = np.concatenate([np.full(N, -1.0), np.zeros(N)])
        self.uv = np.concatenate([np.full(N, 1.0), np.full(N, 1e30)])
        self._e_rate = 1.0 / mpc.limits.alpha_sat
        self._c = scaling.c
        self._solver: DAQPSolver | None = None
        self._warm = mpc.warm_start
        self.z: np.ndarray | None = None

    def qp(self, x: np.ndarray, t: float, u_prev: float) -> tuple[np.ndarray, ...]:
        """Evaluate the condensed QP along ``self.z`` from ``x``: H, A, f, lower, upper."""
        mpc, N, w, z = self.mpc, self.N, self._w, self.z
        assert z is not None
        w[0:3] = x
        w[3 : 3 + N] = mpc.wave_moment(t) if mpc.preview is not None else 0.0
        w[3 + N : 3 + 4 * N] = z[3 : 3 * (N + 1)]
        w[3 + 4 * N :] = z[mpc.u]
        self._evaluate()
        o, L = self._out, self.layout
        nv, nr = 2 * N, 4 * N
        lo, hi = o[L["lo"]].copy(), o[L["hi"]].copy()
        lo[0] = (u_prev - mpc.du) * self._e_rate  # the first rate row, from the last command
        hi[0] = (u_prev + mpc.du) * self._e_rate
        return o[L["hess"]].reshape(nv, nv), o[L["rows"]].reshape(nr, nv), o[L["f"]], lo, hi

    def primal(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The full primal ``z`` [SI] of the scaled ``v``: states from the responses."""
        N, o, L = self.N, self._out, self.layout
        u, s = v[:N] * self._d_u, v[N:] * self._d_s
        X = o[L["zeta"]] + o[L["gam"]].reshape(3 * N, N) @ u
        return np.concatenate([x, X, u, s])

    def alpha_e(self, X: np.ndarray) -> np.ndarray:
        """The QP's (linearised) ``alpha_e`` of ``x_1..x_N``: ``G_k x_k - h_k``."""
        o, L, N = self._out, self.layout, self.N
        return (o[L["grad"]].reshape(N, 3) * X).sum(axis=1) - o[L["offset"]]

    def reset(self) -> None:
        """The next solve starts from no active set."""
        if self._solver is not None:
            self._solver.reset()

    def step(self, x: np.ndarray, t: float, u_prev: float, plan: Plan) -> StepResult:
        """One RTI sample; ``self.z`` (the trajectory) moves on by one stage."""
        mpc = self.mpc
        start = time.perf_counter()
        H, A, f, lo, hi = self.qp(x, t, u_prev)
        linearize_time = time.perf_counter() - start
        if self._solver is None:
            self._solver = DAQPSolver(H, A, self.lv, self.uv, f, lo, hi, warm_start=self._warm)
        sol = self._solver.solve(f, lo, hi, H=H, C=A)
        info: dict[str, Any] = {
            "qp_status": sol.flag,
            "preview": mpc.preview is not None,
            "linearize_time": linearize_time,  # the condensed QP's evaluation [s]
        }
        ok = not sol.status.is_failure
        z = self.primal(x, sol.v) if ok else np.zeros(0)
        assert self.z is not None
        self.z = mpc.shift_primal(z if ok else self.z)
        return mpc.finish(
            plan,
            sol.status,
            z,
            u_prev,
            info,
            solver_time=sol.solver_time,
            iterations=sol.iterations,
            cost=sol.fval / self._c,
            alpha_e=self.alpha_e,
        )
