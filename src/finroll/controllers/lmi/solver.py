"""Theorem 1 solved for many states: the cvxpy problem built once, and a direct Clarabel path.

:class:`Theorem1` wraps the constraints of
:func:`finroll.controllers.lmi.theorem1.theorem1_constraints`
in a DPP cvxpy problem whose parameters are the normalised state ``x / r`` and ``1 / r^2``
(and, nested, the outer ellipsoid). :meth:`Theorem1.solve` maps the measured state to the
parameters, solves, maps the solver's status to a :class:`~finroll.controllers.base.Status`
and de-normalises the solution into an :class:`LMISolution`. It never raises on solver
trouble.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from finroll.controllers.base import Status
from finroll.controllers.lmi.theorem1 import LMIData, theorem1_constraints

__all__ = [
    "CLARABEL_DEFAULTS",
    "INV_R2_CAP",
    "ORIGIN",
    "R_MIN",
    "DirectClarabel",
    "LMISolution",
    "Theorem1",
    "status_from_cvxpy",
]

#: cvxpy status -> controller status.
_STATUS: dict[str | None, Status] = {
    cp.OPTIMAL: Status.OK,
    cp.OPTIMAL_INACCURATE: Status.INACCURATE,
    cp.INFEASIBLE: Status.INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: Status.INFEASIBLE,
}
#: Below this normalised size ``|T^-1 x|`` the state is treated as the origin (u = 0).
R_MIN = 1e-12
#: Cap on ``1/r^2`` in the right-hand sides of (51)-(52). Near the origin the normalised
#: bounds grow as ``1/r^2`` (1e13 at 1e-4 deg) and spoil the solver's scaling; capping makes
#: them ``min(b^2/r^2, b^2 CAP)``, a tightening that is never active in practice (the
#: normalised ``F Qh F'`` and ``c' Qh c`` are O(10)) and whose solutions still satisfy the
#: uncapped constraints.
INV_R2_CAP = 1e6
#: ``cvxpy_status`` of the trivial solution at the origin.
ORIGIN = "origin"
#: Clarabel settings passed on every solve: no presolve or chordal decomposition, so that
#: the direct backend's solver can be updated in place instead of set up again each
#: step; no iterative refinement of the KKT solves, which on this problem costs 30 % of the
#: solve time (6.1 -> 4.3 ms) and changes neither the iterations (13.2), the statuses, the
#: check margins (<= 1.4e-8) nor the LQR-match accuracy. ``solver_options`` override these.
CLARABEL_DEFAULTS: dict[str, Any] = {
    "presolve_enable": False,
    "chordal_decomposition_enable": False,
    "iterative_refinement_enable": False,
}


@dataclass(frozen=True)
class LMISolution:
    """One solve of Theorem 1, in SI (de-normalised); the shapes below are the 1-DOF
    plant's (``n`` = 3 states, ``m`` = 1 input), :mod:`.general`'s are ``(n, n)`` and ``(m, n)``.

    Attributes
    ----------
    status : Status
        Mapped from cvxpy's status (OK, INACCURATE, INFEASIBLE, FAILED).
    cvxpy_status : str
        cvxpy's own status string (or the solver error message).
    Q : ndarray (3, 3) or None
        Ellipsoid ``{x : x' Q^-1 x <= 1}`` (state units squared).
    Y : ndarray (1, 3) or None
    gamma, xi : float or None
        Cost bound [-] and ``gamma / mu`` [state units squared].
    F : ndarray (1, 3) or None
        Gain ``Y Q^-1`` [rad per state unit]; ``u = F x``.
    solver_time : float or None
        The solver's own time [s].
    iterations : int or None
    """

    status: Status
    cvxpy_status: str
    Q: np.ndarray | None = None
    Y: np.ndarray | None = None
    gamma: float | None = None
    xi: float | None = None
    F: np.ndarray | None = None
    solver_time: float | None = None
    iterations: int | None = None

    @property
    def has_solution(self) -> bool:
        """True when Q, Y, F are available (OK or INACCURATE with a usable iterate)."""
        return self.F is not None


def status_from_cvxpy(status: str | None) -> Status:
    """cvxpy status string -> :class:`Status` (anything unlisted is FAILED)."""
    return _STATUS.get(status, Status.FAILED)


class Theorem1:
    """Theorem 1 as a cvxpy problem built once, solved for many ``x``.

    Parameters
    ----------
    data : LMIData
    nested : bool
        Add the nesting constraint ``Q <= Q_outer`` (a parameter set per solve).
    solver : {"CLARABEL", "SCS"}
        cvxpy solver name.
    solver_options : dict, optional
        Passed to the solver on every solve (Clarabel: merged over :data:`CLARABEL_DEFAULTS`).
    backend : {"direct", "cvxpy"}
        ``"cvxpy"``: ``problem.solve`` every step (cvxpy reuses its cached DPP
        canonicalisation; a new Clarabel solver is set up each step, see below). ``"direct"``
        (Clarabel only): the canonical data ``b(theta) = b0 + G theta`` and the map from the
        solver's primal vector to ``(Q, Y, gamma, xi)`` are extracted from cvxpy once at
        construction, and each step calls the cached Clarabel solver's ``update(b=)`` and
        ``solve`` with no cvxpy work; same problem, same settings, same statuses. If the
        extraction fails its self-check the cvxpy backend is used (``backend_used``).
        Solver time: the cvxpy backend reports ``problem.solver_stats.solve_time``
        (Clarabel's setup and solve); the direct one times the ``solve()`` call. After a
        data update (``solver.update``, which cvxpy also uses with ``warm_start=True``)
        Clarabel's own ``solve_time`` still counts the setup done when the solver was first
        built (0.3 ms to 4 ms here), so it would overstate the per-step time: hence the
        direct backend's own timing, and ``warm_start=False`` on the cvxpy backend.
        (Clarabel has no warm start of the iterates through cvxpy; ``warm_start`` there
        only reuses the solver's memory.)

    Attributes
    ----------
    problem : cvxpy.Problem
        The DPP problem (always built; the direct backend is derived from it).
    backend_used : str
    """

    def __init__(
        self,
        data: LMIData,
        *,
        nested: bool = False,
        solver: str = "CLARABEL",
        solver_options: Mapping[str, Any] | None = None,
        backend: str = "direct",
    ) -> None:
        self.data = data
        self.x_hat = cp.Parameter(3, name="x_hat")
        self.inv_r2 = cp.Parameter(nonneg=True, name="inv_r2")
        self.Q_outer = cp.Parameter((3, 3), symmetric=True, name="Q_outer") if nested else None
        constraints, self.variables = theorem1_constraints(
            data, self.x_hat, self.inv_r2, self.Q_outer
        )
        self.problem = cp.Problem(cp.Minimize(self.variables.gamma), constraints)
        assert self.problem.is_dpp(), "Theorem-1 problem must be DPP"
        self.solver = solver.upper()
        opts = dict(CLARABEL_DEFAULTS) if self.solver == "CLARABEL" else {}
        opts.update(solver_options or {})
        self._opts = opts
        assert data.state_scale is not None  # LMIData.__post_init__ sets it
        self._T = data.state_scale.copy()
        self._T_inv = np.linalg.inv(self._T)
        self._su = data.input_scale
        self._direct: DirectClarabel | None = None
        if backend == "direct" and self.solver == "CLARABEL":
            v = self.variables
            try:
                self._direct = DirectClarabel(
                    self.problem, self._params(), self._opts, (v.Q, v.Y, v.gamma, v.xi)
                )
            except Exception:  # any extraction problem: fall back to the cvxpy path
                self._direct = None
        self.backend_used = "direct" if self._direct is not None else "cvxpy"

    def _params(self) -> list[tuple[cp.Parameter, list[np.ndarray]]]:
        """Each parameter with the basis of its entries (symmetric: E_ij + E_ji)."""
        out = [(self.x_hat, list(np.eye(3))), (self.inv_r2, [np.array(1.0)])]
        if self.Q_outer is not None:
            basis = []
            for i, j in zip(*np.triu_indices(3), strict=True):
                E = np.zeros((3, 3))
                E[i, j] = E[j, i] = 1.0
                basis.append(E)
            out.append((self.Q_outer, basis))
        return out

    def theta(self, x: np.ndarray, Q_outer: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """Parameter vector ``[x_hat, 1/r^2, triu(Q_outer_hat)]`` and ``r`` for state ``x``."""
        Ti = self._T_inv
        xs = Ti @ x
        r = float(np.sqrt(xs @ xs))
        parts = [xs / max(r, R_MIN), [min(1.0 / max(r, R_MIN) ** 2, INV_R2_CAP)]]
        if self.Q_outer is not None:
            if Q_outer is None:
                raise ValueError("Q_outer is required for a nested Theorem1")
            Qo = Ti @ Q_outer @ Ti.T / max(r, R_MIN) ** 2
            parts.append(0.5 * (Qo + Qo.T)[np.triu_indices(3)])
        return np.concatenate([np.ravel(p) for p in parts]), r

    def solve(self, x: np.ndarray, Q_outer: np.ndarray | None = None) -> LMISolution:
        """Solve at state ``x`` (SI, shape (3,)); never raises on solver trouble.

        Parameters
        ----------
        x : ndarray, shape (3,)
            Measured state [rad, rad/s, rad].
        Q_outer : ndarray, shape (3, 3), optional
            Outer ellipsoid for the nesting constraint (required when ``nested``).
        """
        theta, r = self.theta(np.asarray(x, dtype=float).reshape(3), Q_outer)
        if r < R_MIN:
            return LMISolution(Status.OK, ORIGIN, F=np.zeros((1, 3)), gamma=0.0)
        if self._direct is not None:
            cvx_status, values, solver_time, iterations = self._direct.solve(theta)
        else:
            cvx_status, values, solver_time, iterations = self._solve_cvxpy(theta)
        status = status_from_cvxpy(cvx_status)
        if status not in (Status.OK, Status.INACCURATE) or values is None:
            return LMISolution(
                status, str(cvx_status), solver_time=solver_time, iterations=iterations
            )
        T, su, r2 = self._T, self._su, r * r
        Qh, Yh = values[:9].reshape(3, 3), values[9:12].reshape(1, 3)
        Qh = 0.5 * (Qh + Qh.T)
        try:  # F = Y Q^-1 = s_u Yh Qh^-1 T^-1; Cholesky: Qh must be positive definite
            if not np.all(np.isfinite(Qh)):
                raise np.linalg.LinAlgError("non-finite Q")
            L = np.linalg.cholesky(Qh)
            Fh = np.linalg.solve(L.T, np.linalg.solve(L, Yh.T)).T
        except np.linalg.LinAlgError:
            return LMISolution(
                Status.FAILED,
                f"{cvx_status} (Q not positive definite)",
                solver_time=solver_time,
                iterations=iterations,
            )
        F = su * Fh @ self._T_inv
        if not np.all(np.isfinite(F)):
            return LMISolution(
                Status.FAILED,
                f"{cvx_status} (non-finite gain)",
                solver_time=solver_time,
                iterations=iterations,
            )
        return LMISolution(
            status,
            str(cvx_status),
            Q=r2 * T @ Qh @ T.T,
            Y=r2 * su * Yh @ T.T,
            gamma=r2 * float(values[12]),
            xi=r2 * float(values[13]),
            F=F,
            solver_time=solver_time,
            iterations=iterations,
        )

    def _solve_cvxpy(self, theta: np.ndarray) -> tuple[str, np.ndarray | None, Any, Any]:
        k = 0
        for param, basis in self._params():
            n = len(basis)
            param.value = sum(t * e for t, e in zip(theta[k : k + n], basis, strict=True))
            k += n
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the status says "inaccurate" already
                self.problem.solve(solver=self.solver, warm_start=False, **self._opts)
        except cp.SolverError as err:
            return f"solver error: {err}", None, None, None
        stats = self.problem.solver_stats
        v = self.variables
        values = None
        if v.Q.value is not None:
            assert v.Y.value is not None  # cvxpy sets every variable with Q
            values = np.concatenate(
                [v.Q.value.ravel(), v.Y.value.ravel(), [v.gamma.value, v.xi.value]]
            )
        return self.problem.status, values, stats.solve_time, stats.num_iters


class DirectClarabel:
    """Clarabel on cvxpy's canonical data of a DPP problem, updated in place per solve.

    The parameters must enter only the right-hand side ``b`` of the conic form (as in
    Theorem 1: ``b(theta) = b0 + G theta``, extracted here by probing cvxpy with each unit
    ``theta``), so that each solve is ``update(b=)`` and ``solve`` with no cvxpy work; the
    solution of ``variables`` is read from Clarabel's primal vector through the linear map
    cvxpy's inverse reductions apply (extracted and checked once).

    Parameters
    ----------
    problem : cvxpy.Problem
        A DPP problem.
    params : list of (cvxpy.Parameter, list of ndarray)
        Each parameter with the basis of its entries; ``theta`` stacks their coefficients.
    solver_opts : dict
        Clarabel settings.
    variables : sequence of cvxpy.Variable
        The variables :meth:`solve` returns, concatenated (raveled) in this order.

    Raises
    ------
    ValueError
        The parameters enter ``A`` or ``c``, the recovery is not linear, or Clarabel does not
        allow data updates with these settings (the caller then uses cvxpy's own path).
    """

    def __init__(
        self,
        problem: cp.Problem,
        params: list[tuple[cp.Parameter, list[np.ndarray]]],
        solver_opts: Mapping[str, Any],
        variables: Sequence[cp.Variable],
    ) -> None:
        import clarabel
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import (
            CLARABEL,
            dims_to_solver_cones,
        )

        solver_opts = dict(solver_opts)
        self._variables = tuple(variables)

        def canon(theta: np.ndarray) -> dict[str, Any]:
            k = 0
            for param, basis in params:
                n = len(basis)
                param.value = sum(t * e for t, e in zip(theta[k : k + n], basis, strict=True))
                k += n
            data, chain, inverse = problem.get_problem_data(cp.CLARABEL, solver_opts=solver_opts)
            self._chain, self._inverse = chain, inverse
            return data

        n_theta = sum(len(b) for _, b in params)
        base = canon(np.zeros(n_theta))
        self.b0 = np.asarray(base["b"], dtype=float)
        cols = []
        for k in range(n_theta):
            data = canon(np.eye(n_theta)[k])
            if (data["A"] != base["A"]).nnz or np.any(data["c"] != base["c"]):
                raise ValueError("parameters enter A or c: direct backend not applicable")
            cols.append(np.asarray(data["b"], dtype=float) - self.b0)
        self.G = np.column_stack(cols)
        n = base["c"].size
        self._status_map = CLARABEL.STATUS_MAP
        self.M = np.column_stack([self._unpack(np.eye(n)[j]) for j in range(n)])
        probe = np.random.default_rng(0).standard_normal(n)
        if not np.allclose(self.M @ probe, self._unpack(probe), rtol=1e-12, atol=1e-12):
            raise ValueError("variable recovery is not linear")
        settings = CLARABEL.parse_solver_opts(False, solver_opts)
        P = sp.csc_matrix((n, n))
        self.solver = clarabel.DefaultSolver(
            P, base["c"], base["A"], self.b0, dims_to_solver_cones(base["dims"]), settings
        )
        if not self.solver.is_data_update_allowed():
            raise ValueError("Clarabel does not allow data updates with these settings")

    def _unpack(self, x: np.ndarray) -> np.ndarray:
        raw = SimpleNamespace(
            x=x, z=None, s=None, status="Solved", obj_val=0.0, solve_time=0.0, iterations=0
        )
        primal = self._chain.invert(raw, self._inverse).primal_vars
        return np.concatenate([np.ravel(primal[v.id]) for v in self._variables])

    def solve(self, theta: np.ndarray) -> tuple[str, np.ndarray | None, float, int]:
        """cvxpy's status, the variables (None unless solved), the solve's wall time [s] and
        Clarabel's iterations, for the parameter vector ``theta``."""
        self.solver.update(b=self.b0 + self.G @ theta)
        start = time.perf_counter()
        result = self.solver.solve()
        solve_time = time.perf_counter() - start
        status = self._status_map.get(str(result.status), cp.SOLVER_ERROR)
        values = self.M @ np.asarray(result.x) if status in _STATUS else None
        return status, values, solve_time, int(result.iterations)
