"""The saturation-aware LMI program of ``rmpc-sat``: an invariant ellipsoid for ``sat(F x)``.

For the measured state ``x`` it solves, over ``Q = Q'``, ``Y``, ``Z`` (1x3), ``gamma``,
``xi``::

    minimise gamma
      [[1, x'], [x, Q]] >= 0                                              (35)
      M36(A_j, B_j, Q, Y, gamma, xi) >= 0,  M36(A_j, B_j, Q, Z, gamma, xi) >= 0
                                                          for every plant j of the set (36)
      Q - xi I >= 0                                                       (37)
      [[u_max^2, Z], [Z', Q]] >= 0                        |H x| <= u_max on the ellipsoid
      e_p' Q e_p <= p_stall^2                             |p| <= p_stall on the ellipsoid

with ``M36`` the matrix of Theorem 1's (36) (:func:`~.blocks.cost_lmi`), and applies
``u = sat(F x)``, ``F = Y Q^-1``; ``H = Z Q^-1`` is the auxiliary gain. Why it certifies the
saturated loop (Hu & Lin 2001, *Control Systems with Actuator Saturation*, ch. 7; Cao & Lin
2005, "Min-max MPC algorithm for LPV systems subject to input saturation"): for a scalar
input and ``|H x| <= u_max``, ``sat(F x) = lam F x + (1 - lam) H x`` for some ``lam`` in
[0, 1], so ``sat(F x) = K x`` with ``K Q = lam Y + (1 - lam) Z``; (36) is affine in ``Y``,
so it holds for that ``K`` too. Hence on the ellipsoid ``E = {x' Q^-1 x <= 1}``, for every
plant of the set and every remainder with ``|f~|^2 <= z' W' W z`` (Theorem 1's Lemma 2),
``V(x) = gamma x' Q^-1 x`` decreases along the *saturated* loop by at least the stage cost
``x' Qx x + Ru u^2``: ``E`` is invariant, the loop converges to the origin, and ``gamma``
bounds the cost from ``x``, all without waves (the LMI knows no wave moment).

The stall bound is imposed as a bound on the roll rate, which is where saturation pays: the
fin angle is at most ``u_max`` whatever the gain (the actuator saturates), so
``|alpha_e| <= u_max + atan(R_f |p| / V) <= alpha_stall`` when ``|p| <= p_stall =
(V / R_f) tan(alpha_stall - u_max)`` (9.8 deg/s on the presets at 18 kn). Theorem 1
instead bounds ``c' Q c`` (``alpha_e = c x``) and ``Q_33`` over the whole ellipsoid, and the
ellipsoid must hold ``(A + B F) x``: a gain whose fin command exceeds the range would need an
ellipsoid as long in ``alpha_m``, which those two bounds forbid, so ``rmpc-lmi`` stays linear
(|F x| averages 0.46 alpha_sat on ``paper-printed``). Here ``Y`` has no input bound.

The program is posed in Theorem 1's normalised variables (``Q = r^2 T Qh T'``, ...,
:mod:`.theorem1`) and solved by Clarabel on cvxpy's canonical data
(:class:`~.solver.DirectClarabel`).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg

from finroll.controllers.base import Status
from finroll.controllers.lmi.blocks import cost_lmi
from finroll.controllers.lmi.solver import (
    CLARABEL_DEFAULTS,
    INV_R2_CAP,
    R_MIN,
    DirectClarabel,
    status_from_cvxpy,
)
from finroll.controllers.lmi.theorem1 import LMIData, lmi36_matrix
from finroll.errors import ParameterError

__all__ = [
    "SaturatedLMI",
    "SaturatedSolution",
    "SaturationCheck",
    "SaturationData",
    "check_saturated",
    "stall_rate_bound",
]


def stall_rate_bound(speed: float, fin_lever: float, alpha_stall: float, u_max: float) -> float:
    """``p_stall = (V / R_f) tan(alpha_stall - u_max)`` [rad/s]: below it no fin angle within
    ``u_max`` stalls.

    Raises
    ------
    ParameterError
        ``u_max >= alpha_stall``: a fin at its limit would stall at zero roll rate.
    """
    if not u_max < alpha_stall:
        raise ParameterError(
            "u_max", u_max, f"< alpha_stall = {alpha_stall:.6g} rad for the saturation-aware LMI"
        )
    return float(speed / fin_lever * np.tan(alpha_stall - u_max))


@dataclass(frozen=True)
class SaturationData:
    """The data of the program: Theorem 1's, a set of plants and the roll-rate bound.

    Attributes
    ----------
    base : LMIData
        The nominal ``A, B``, ``W``, ``eps``, weights, ``u_max`` and the normalisation ``T``
        (its ``c``, ``alpha_sat`` and ``alpha_stall`` are not used: see ``rate_max``).
    plants : tuple of (ndarray (3, 3), ndarray (3, 1))
        ``(A_j, B_j)`` of every plant the LMIs (36) are posed for (the nominal first).
    rate_max : float
        ``p_stall`` [rad/s] (:func:`stall_rate_bound`).
    """

    base: LMIData
    plants: tuple[tuple[np.ndarray, np.ndarray], ...]
    rate_max: float

    def plant_data(self, j: int) -> LMIData:
        """``base`` with the plant ``j``'s ``A, B`` (for the numpy check)."""
        A, B = self.plants[j]
        return dataclasses.replace(self.base, A=A, B=B)


@dataclass(frozen=True)
class SaturatedSolution:
    """One solve, in SI: ``Q``, ``Y``, ``Z``, ``gamma``, ``xi`` and the gains ``F``, ``H``."""

    status: Status
    solver_status: str
    Q: np.ndarray | None = None
    Y: np.ndarray | None = None
    Z: np.ndarray | None = None
    gamma: float | None = None
    xi: float | None = None
    F: np.ndarray | None = None
    H: np.ndarray | None = None
    solver_time: float | None = None
    iterations: int | None = None

    @property
    def has_solution(self) -> bool:
        """True when the gains are available."""
        return self.F is not None


class SaturatedLMI:
    """The program of the module docstring, built once (DPP), solved for many ``x``.

    Parameters
    ----------
    data : SaturationData
    solver : {"CLARABEL", "SCS"}
        The conic solver (``"direct"`` needs Clarabel).
    solver_options : dict, optional
        Solver settings (Clarabel: over :data:`~.solver.CLARABEL_DEFAULTS`).
    backend : {"direct", "cvxpy"}
        As :class:`~.solver.Theorem1`.
    """

    def __init__(
        self,
        data: SaturationData,
        *,
        solver: str = "CLARABEL",
        solver_options: Mapping[str, Any] | None = None,
        backend: str = "direct",
    ) -> None:
        self.data = d = data
        base = d.base
        T = base.state_scale
        assert T is not None  # LMIData sets it
        self._T, self._Ti, su = T, np.linalg.inv(T), base.input_scale
        self.x_hat = cp.Parameter(3, name="x_hat")
        self.inv_r2 = cp.Parameter(nonneg=True, name="inv_r2")
        Q = cp.Variable((3, 3), symmetric=True, name="Q_hat")
        Y = cp.Variable((1, 3), name="Y_hat")
        Z = cp.Variable((1, 3), name="Z_hat")
        gamma, xi = cp.Variable(name="gamma_hat"), cp.Variable(name="xi_hat")
        Wt = base.W @ scipy.linalg.block_diag(T, np.atleast_2d(su))
        Qx_half, ru_half = base.Qx_half @ T, float(np.sqrt(base.Ru) * su)
        xcol = cp.reshape(self.x_hat, (3, 1), order="C")
        ub = cp.reshape((base.u_max / su) ** 2 * self.inv_r2, (1, 1), order="C")
        t2 = T[1]  # p = t2 x_hat
        cons = [
            cp.bmat([[np.ones((1, 1)), xcol.T], [xcol, Q]]) >> 0,
            Q - xi * (self._Ti @ self._Ti.T) >> 0,
            cp.bmat([[ub, Z], [Z.T, Q]]) >> 0,
            t2 @ Q @ t2 <= d.rate_max**2 * self.inv_r2,
        ]
        for A, B in d.plants:
            At, Bt = self._Ti @ A @ T, self._Ti @ B * su
            for V in (Y, Z):
                cons.append(cost_lmi(At, Bt, Wt, Qx_half, ru_half, base.eps, Q, V, gamma, xi) >> 0)
        self.problem = cp.Problem(cp.Minimize(gamma), cons)
        assert self.problem.is_dpp()
        self._vars = (Q, Y, Z, gamma, xi)
        self.solver = solver.upper()
        defaults = CLARABEL_DEFAULTS if self.solver == "CLARABEL" else {}
        self._opts = {**defaults, **(solver_options or {})}
        params = [(self.x_hat, list(np.eye(3))), (self.inv_r2, [np.array(1.0)])]
        self._direct: DirectClarabel | None = None
        if backend == "direct" and self.solver == "CLARABEL":
            try:
                self._direct = DirectClarabel(self.problem, params, self._opts, self._vars)
            except Exception:  # any extraction problem: cvxpy's own path
                self._direct = None
        self.backend_used = "direct" if self._direct is not None else "cvxpy"

    def _solve_cvxpy(self, theta: np.ndarray) -> tuple[str, np.ndarray | None, Any, Any]:
        self.x_hat.value, self.inv_r2.value = theta[:3], theta[3]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.problem.solve(solver=self.solver, warm_start=False, **self._opts)
        except cp.SolverError as err:
            return f"solver error: {err}", None, None, None
        values = None
        if self._vars[0].value is not None:
            values = np.concatenate([np.ravel(np.asarray(v.value)) for v in self._vars])
        stats = self.problem.solver_stats
        return self.problem.status, values, stats.solve_time, stats.num_iters

    def solve(self, x: np.ndarray) -> SaturatedSolution:
        """Solve at state ``x`` (SI); never raises on solver trouble."""
        xs = self._Ti @ np.asarray(x, dtype=float).reshape(3)
        r = float(np.sqrt(xs @ xs))
        if r < R_MIN:
            zero = np.zeros((1, 3))
            return SaturatedSolution(Status.OK, "origin", F=zero, H=zero, gamma=0.0)
        theta = np.concatenate([xs / r, [min(1.0 / r**2, INV_R2_CAP)]])
        if self._direct is not None:
            status_text, values, solver_time, iterations = self._direct.solve(theta)
        else:
            status_text, values, solver_time, iterations = self._solve_cvxpy(theta)
        status = status_from_cvxpy(status_text)

        def failed(status: Status, why: str) -> SaturatedSolution:
            return SaturatedSolution(status, why, solver_time=solver_time, iterations=iterations)

        if status not in (Status.OK, Status.INACCURATE) or values is None:
            return failed(status, str(status_text))
        T, su, r2 = self._T, self.data.base.input_scale, r * r
        Qh = values[:9].reshape(3, 3)
        Qh = 0.5 * (Qh + Qh.T)
        try:
            L = np.linalg.cholesky(Qh)
        except np.linalg.LinAlgError:
            return failed(Status.FAILED, f"{status_text} (Q not positive)")

        def gain(Vh: np.ndarray) -> np.ndarray:
            return su * np.linalg.solve(L.T, np.linalg.solve(L, Vh.T)).T @ self._Ti

        F, H = gain(values[9:12].reshape(1, 3)), gain(values[12:15].reshape(1, 3))
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(H))):
            return failed(Status.FAILED, f"{status_text} (non-finite gain)")
        return SaturatedSolution(
            status,
            str(status_text),
            Q=r2 * T @ Qh @ T.T,
            Y=r2 * su * values[9:12].reshape(1, 3) @ T.T,
            Z=r2 * su * values[12:15].reshape(1, 3) @ T.T,
            gamma=r2 * float(values[15]),
            xi=r2 * float(values[16]),
            F=F,
            H=H,
            solver_time=solver_time,
            iterations=iterations,
        )


@dataclass(frozen=True)
class SaturationCheck:
    """Relative margins of every constraint, rebuilt in numpy (``>= -tol`` holds)."""

    margins: dict[str, float]
    ellipsoid: float  # x' Q^-1 x

    @property
    def worst(self) -> float:
        """Smallest margin."""
        return min(self.margins.values())


def _rel_min_eig(M: np.ndarray) -> float:
    eig = np.linalg.eigvalsh(0.5 * (M + M.T))
    return float(eig[0] / max(np.max(np.abs(eig)), 1e-300))


def check_saturated(
    data: SaturationData, x: np.ndarray, sol: SaturatedSolution, plants: Sequence[int] | None = None
) -> SaturationCheck:
    """Margins of a solution: (35), (36) per plant and vertex, (37), the H bound, the rate."""
    assert sol.Q is not None and sol.Y is not None and sol.Z is not None
    assert sol.gamma is not None and sol.xi is not None
    b, Q = data.base, sol.Q
    x = np.asarray(x, dtype=float).reshape(3)

    def bordered(corner: float, row: np.ndarray) -> np.ndarray:
        return np.block([[np.array([[corner]]), row.reshape(1, 3)], [row.reshape(3, 1), Q]])

    margins = {
        "35": _rel_min_eig(bordered(1.0, x)),
        "37": _rel_min_eig(Q - sol.xi * np.eye(3)),
        "H": _rel_min_eig(bordered(b.u_max**2, sol.Z)),
        "rate": (data.rate_max**2 - Q[1, 1]) / data.rate_max**2,
    }
    for j in plants if plants is not None else range(len(data.plants)):
        dj = data.plant_data(j)
        margins[f"36-F-{j}"] = _rel_min_eig(lmi36_matrix(dj, Q, sol.Y, sol.gamma, sol.xi))
        margins[f"36-H-{j}"] = _rel_min_eig(lmi36_matrix(dj, Q, sol.Z, sol.gamma, sol.xi))
    return SaturationCheck(margins, float(x @ np.linalg.solve(Q, x)))
