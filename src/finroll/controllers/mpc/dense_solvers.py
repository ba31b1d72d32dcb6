"""Solvers for the condensed QP of ``mpc-qp`` (:mod:`.condensed_qp`): DAQP and proxqp.

Both hold one workspace for the controller's life: the Hessian and the constraint matrix are
given once (DAQP factorises the Hessian once), each step passes only the linear cost and the
row bounds, and each solve starts from the previous one (DAQP from its last active set,
proxqp from its last primal and dual iterate).

Why DAQP is the default (measured on ``paper`` and ``ss6``, ``finroll bench --controllers
mpc-qp`` and the comparison in ``docs/deploy.md``): a dual active-set method ends on the exact
minimiser of the active set it found (the closed loops equal those of OSQP solved to 1e-10 to
1e-9 rad), needs 1-8 iterations a step warm-started and is written for small dense QPs;
proxqp, a proximal augmented Lagrangian method, needs a tolerance near 1e-8 for first moves
within 1e-6 rad, and is slower at that tolerance on these QPs.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from finroll.controllers.base import Status
from finroll.errors import FinrollError

__all__ = ["DAQP_STATUS", "DAQPSolver", "DenseSolve", "ProxQPSolver", "make_dense_solver"]

#: DAQP's exit flags -> Status (DAQP's ``constants.h``): optimal, soft optimal and optimal
#: after cycling are OK; infeasible is INFEASIBLE; anything else (cycling, unbounded,
#: iteration or time limit, non-convex, an overdetermined start) is FAILED.
DAQP_STATUS = {1: Status.OK, 2: Status.OK, 4: Status.OK, -1: Status.INFEASIBLE}


class DenseSolve(NamedTuple):
    """One solve of the condensed QP (scaled variables)."""

    v: np.ndarray
    fval: float  # 0.5 v'Hv + f'v
    status: Status
    flag: str  # the solver's own status
    iterations: int
    solver_time: float  # the solver's own time [s]


class DAQPSolver:
    """DAQP (dual active set) on ``min 0.5 v'Hv + f'v, lv <= v <= uv, lo <= C v <= hi``.

    Parameters
    ----------
    H, C, lv, uv : ndarray
        Hessian, general rows and simple bounds (fixed).
    f, lo, hi : ndarray
        A first linear cost and row bounds (replaced at every solve).
    warm_start : bool
        Start each solve from the last active set (else from none).
    """

    name = "daqp"

    def __init__(
        self,
        H: np.ndarray,
        C: np.ndarray,
        lv: np.ndarray,
        uv: np.ndarray,
        f: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        *,
        warm_start: bool = True,
    ) -> None:
        import daqp

        self._nv, self._m = lv.size, lv.size + lo.size
        self._upper = np.ascontiguousarray(np.concatenate([uv, hi]))
        self._lower = np.ascontiguousarray(np.concatenate([lv, lo]))
        self._cold = np.zeros(self._m, dtype=np.intc)
        self.model = daqp.Model()
        flag, _ = self.model.setup(H, f, C, self._upper, self._lower, self._cold.copy())
        if flag < 0:
            raise ValueError(f"DAQP could not set up the condensed QP (exit flag {flag})")
        self.warm_start = warm_start
        self._fresh = True

    def reset(self) -> None:
        """Forget the active set."""
        self._fresh = True

    def solve(
        self,
        f: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        *,
        H: np.ndarray | None = None,
        C: np.ndarray | None = None,
    ) -> DenseSolve:
        """Solve with a new linear cost and new row bounds (and, given, a new Hessian and
        rows: DAQP refactorises, keeping its active set)."""
        nv = self._nv
        self._upper[nv:] = hi
        self._lower[nv:] = lo
        new = {"f": f, "bupper": self._upper, "blower": self._lower, "H": H, "A": C}
        if self._fresh or not self.warm_start:
            self.model.update(**new, sense=self._cold)
        else:
            self.model.update(**new)
        v, fval, flag, info = self.model.solve()
        status = DAQP_STATUS.get(int(flag), Status.FAILED)
        if not math.isfinite(float(v[0])):
            status = Status.FAILED
        self._fresh = status.is_failure  # a failed solve leaves no active set to trust
        return DenseSolve(
            v, float(fval), status, str(flag), int(info["iterations"]), float(info["solve_time"])
        )


class ProxQPSolver:
    """proxqp (proxsuite, dense backend) on the same QP; its tolerance ``eps_abs``.

    The simple bounds are rows of the constraint matrix: proxqp's own box constraints
    reported these QPs infeasible (proxsuite 0.8). Its infeasibility tests are tightened to
    1e-12: at their default 1e-4 a quarter of the ``paper`` QPs (all feasible: the stall
    rows are soft) were reported primal infeasible.
    """

    name = "proxqp"

    def __init__(
        self,
        H: np.ndarray,
        C: np.ndarray,
        lv: np.ndarray,
        uv: np.ndarray,
        f: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        *,
        warm_start: bool = True,
        eps_abs: float = 1e-8,
    ) -> None:
        try:
            import proxsuite
        except ImportError:
            raise FinrollError(
                "mpc-qp solver = proxqp needs proxsuite: pip install proxsuite"
            ) from None

        self._px = proxsuite.proxqp
        nv = lv.size
        C_all = np.vstack([np.eye(nv), C])
        self._lower = np.concatenate([lv, lo])
        self._upper = np.concatenate([uv, hi])
        self._nv = nv
        self.qp = qp = self._px.dense.QP(nv, 0, C_all.shape[0])
        qp.settings.eps_abs, qp.settings.eps_rel = eps_abs, 0.0
        qp.settings.compute_timings = True
        qp.settings.eps_primal_inf = qp.settings.eps_dual_inf = 1e-12
        qp.init(H, f, None, None, C_all, self._lower, self._upper)
        qp.solve()  # proxqp's warm start reads a previous result: make one
        self.warm_start = warm_start
        self._fresh = True

    def reset(self) -> None:
        """The next solve starts cold."""
        self._fresh = True

    def solve(self, f: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> DenseSolve:
        """Solve with a new linear cost and new row bounds."""
        guess = self._px.InitialGuess
        warm = self.warm_start and not self._fresh
        settings = self.qp.settings
        settings.initial_guess = (
            guess.WARM_START_WITH_PREVIOUS_RESULT if warm else guess.NO_INITIAL_GUESS
        )
        self._lower[self._nv :] = lo
        self._upper[self._nv :] = hi
        self.qp.update(g=f, l=self._lower, u=self._upper)
        self.qp.solve()
        res = self.qp.results
        info = res.info
        ok = info.status == self._px.QPSolverOutput.PROXQP_SOLVED
        status = Status.OK if ok and math.isfinite(float(res.x[0])) else Status.FAILED
        self._fresh = status.is_failure
        return DenseSolve(
            np.array(res.x),
            float(info.objValue),
            status,
            str(info.status).rsplit(".", 1)[-1],
            int(info.iter),
            1e-6 * float(info.solve_time),  # proxqp reports microseconds
        )


def make_dense_solver(name: str, *args: Any, **kwargs: Any) -> DAQPSolver | ProxQPSolver:
    """The dense solver of that name (``"daqp"`` or ``"proxqp"``)."""
    return (DAQPSolver if name == "daqp" else ProxQPSolver)(*args, **kwargs)
