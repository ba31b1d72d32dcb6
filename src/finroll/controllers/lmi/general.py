"""Theorem 1 for ``n`` states and ``m`` inputs, with linear bounds on its ellipsoid.

The 1-DOF program (:mod:`.theorem1`) is written for ``x = [phi, p, alpha_m]`` and the fin;
this one poses the same LMIs for any ``x+ = A x + B u + f~(x, u)`` with
``|f~|^2 <= z' W' W z``, ``z = [x; u]``::

    minimise gamma over gamma, xi, Q = Q' (n x n), Y (m x n)
      [[1, x'], [x, Q]] >= 0                                                   (35)
      the matrix of (36) (:func:`~.blocks.cost_lmi`, block rows n, n, n_w, n_q, m) >= 0
      Q - xi I >= 0                                                            (37)
      [[b_i^2, G_u,i Y + G_x,i Q], [*, Q]] >= 0   for every bound row i        (51), (52)

and applies ``u = F x``, ``F = Y Q^-1``. A *bound row* ``|G_u,i u + G_x,i x| <= b_i`` holds
on the whole ellipsoid ``{x' Q^-1 x <= 1}`` under ``u = F x`` (its largest value there is
``|(G_u,i Y + G_x,i Q) Q^-1/2|``); it expresses an input bound (``G_u = e_j'``, the paper's
(51) for one input), a state bound (``G_u = 0``: ``G_x Q G_x' <= b^2``, posed as that scalar
inequality; (52)), or a bound on a command's step away from its servo's angle
(``G_u = e_j'``, ``G_x = -e_servo'``: the rate limit of a first-order servo,
:class:`~finroll.controllers.ship4.problem.ShipLimits`). The paper has no rate constraint in
Theorem 1.

The program is posed in normalised variables as the 1-DOF one is (an exact congruence:
``Q = r^2 T Qh T'``, ``Y = r^2 S_u Yh T'``, ``gamma = r^2 gh``, ``xi = r^2 xih``,
``r = |T^-1 x|``), with ``T`` from the Riccati solution of the weights
(:func:`general_riccati_scale`) and ``S_u`` a diagonal input scale, and solved through cvxpy with
Clarabel, trying the settings of :data:`SETTINGS` in turn; a solution is returned only when
the numpy check (:func:`check_general`, the tolerances of :mod:`.theorem1`) does not grade it
unusable.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg

from finroll.controllers.base import Status
from finroll.controllers.lmi.blocks import cost_lmi, cost_matrix
from finroll.controllers.lmi.solver import INV_R2_CAP, R_MIN, LMISolution, status_from_cvxpy
from finroll.controllers.lmi.theorem1 import LMICheck
from finroll.errors import ParameterError

__all__ = [
    "SETTINGS",
    "GeneralLMI",
    "GeneralLMIData",
    "check_general",
    "general_riccati_scale",
]


def _sym_sqrt(M: np.ndarray) -> np.ndarray:
    evals, evecs = np.linalg.eigh(0.5 * (M + M.T))
    return evecs @ np.diag(np.sqrt(np.clip(evals, 0.0, None))) @ evecs.T


def general_riccati_scale(
    A: np.ndarray, B: np.ndarray, Qx: np.ndarray, Ru: np.ndarray, eps: float
) -> np.ndarray:
    """``T = (P^-1)^(1/2)`` with ``det T = 1`` from the Riccati solution of
    ``(sqrt(1+eps) A, sqrt(1+eps) B, Qx + 1e-9 tr(Qx)/n I, Ru)`` (the small diagonal makes a
    state the weights leave out detectable); identity when there is no stabilising solution
    (e.g. ``(1+eps) lambda^2 >= 1`` for an uncontrollable mode ``lambda``). Conditioning only,
    as :func:`~.theorem1.riccati_scale`."""
    n = A.shape[0]
    a = np.sqrt(1.0 + eps)
    reg = 1e-9 * max(float(np.trace(Qx)) / n, 1e-12) * np.eye(n)
    try:
        P = scipy.linalg.solve_discrete_are(a * A, a * B, Qx + reg, Ru)
        evals, evecs = np.linalg.eigh(np.linalg.inv(0.5 * (P + P.T)))
    except (np.linalg.LinAlgError, ValueError):
        return np.eye(n)
    if not np.all(np.isfinite(evals)) or np.min(evals) <= 0:
        return np.eye(n)
    evals = evals / np.prod(evals) ** (1.0 / n)
    return evecs @ np.diag(np.sqrt(evals)) @ evecs.T


@dataclass(frozen=True)
class GeneralLMIData:
    """The data of the ``n``-state, ``m``-input Theorem 1 (module docstring), SI.

    Attributes
    ----------
    A, B : ndarray, shapes (n, n), (n, m)
        Discrete model at the sample time.
    W : ndarray, shape (n_w, n + m)
        Remainder weight on ``z = [x; u]``.
    eps : float
        Lemma-2 parameter, > 0.
    Qx, Ru : ndarray, shapes (n, n), (m, m)
        Weights (positive semidefinite, positive definite).
    G_u, G_x, bound : ndarray, shapes (k, m), (k, n), (k,)
        Bound rows ``|G_u u + G_x x| <= bound`` (k may be 0).
    state_scale : ndarray (n, n), optional
        ``T``; default :func:`general_riccati_scale`.
    input_scale : ndarray (m,), optional
        Diagonal of ``S_u`` [input units]; default the input rows' bounds, else 1.
    """

    A: np.ndarray
    B: np.ndarray
    W: np.ndarray
    eps: float
    Qx: np.ndarray
    Ru: np.ndarray
    G_u: np.ndarray
    G_x: np.ndarray
    bound: np.ndarray
    state_scale: np.ndarray | None = field(default=None)
    input_scale: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        A = np.array(self.A, dtype=float)
        n = A.shape[0]
        B = np.array(self.B, dtype=float).reshape(n, -1)
        m = B.shape[1]
        shapes = {
            "A": (n, n),
            "W": (-1, n + m),
            "Qx": (n, n),
            "Ru": (m, m),
            "G_u": (-1, m),
            "G_x": (-1, n),
            "bound": (-1,),
        }
        object.__setattr__(self, "B", B)
        for name, shape in shapes.items():
            value = np.array(getattr(self, name), dtype=float).reshape(shape)
            if not np.all(np.isfinite(value)):
                raise ParameterError(name, value.tolist(), f"finite, shape {shape}")
            object.__setattr__(self, name, value)
        if not (self.G_u.shape[0] == self.G_x.shape[0] == self.bound.size):
            raise ParameterError("bound", self.bound.tolist(), "one bound per row of G_u, G_x")
        if np.any(self.bound <= 0):
            raise ParameterError("bound", self.bound.tolist(), "positive bounds")
        if not np.allclose(self.Qx, self.Qx.T) or np.min(np.linalg.eigvalsh(self.Qx)) < 0:
            raise ParameterError("Qx", self.Qx.tolist(), "symmetric positive semidefinite")
        if not np.allclose(self.Ru, self.Ru.T) or np.min(np.linalg.eigvalsh(self.Ru)) <= 0:
            raise ParameterError("Ru", self.Ru.tolist(), "symmetric positive definite")
        if not (np.isfinite(self.eps) and self.eps > 0):
            raise ParameterError("eps", self.eps, "a finite number > 0")
        if self.state_scale is None:
            T = general_riccati_scale(self.A, self.B, self.Qx, self.Ru, self.eps)
            object.__setattr__(self, "state_scale", T)
        if self.input_scale is None:
            su = np.ones(m)
            for j in range(m):
                rows = (np.abs(self.G_u[:, j]) == 1.0) & ~np.any(self.G_x, axis=1)
                if rows.any():
                    su[j] = float(np.min(self.bound[rows]))
            object.__setattr__(self, "input_scale", su)

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def m(self) -> int:
        """Number of inputs."""
        return int(self.B.shape[1])

    @cached_property
    def Qx_half(self) -> np.ndarray:
        """Symmetric square root of ``Qx``."""
        return _sym_sqrt(self.Qx)

    @cached_property
    def Ru_half(self) -> np.ndarray:
        """Symmetric square root of ``Ru``."""
        return _sym_sqrt(self.Ru)


#: Clarabel settings tried in turn on each solve (through cvxpy), until one returns a
#: solution the numpy check does not grade unusable. On the ship's program the first
#: (presolve off) solved every state tried; cvxpy's defaults and the settings the 1-DOF
#: direct backend needs (presolve, chordal decomposition and iterative refinement off) ended
#: with solver errors at some of the same states.
SETTINGS: tuple[dict[str, Any], ...] = (
    {"presolve_enable": False},
    {},
    {"presolve_enable": False, "static_regularization_constant": 1e-7, "max_iter": 400},
)


class GeneralLMI:
    """The program of the module docstring, built once (DPP), solved for many ``x``.

    Parameters
    ----------
    data : GeneralLMIData
    nested : bool
        Add ``Q <= Q_outer`` (Wan & Kothare's nesting; ``Q_outer`` given per solve).
    settings : sequence of dict, optional
        Clarabel settings tried in turn (default :data:`SETTINGS`).
    """

    def __init__(
        self,
        data: GeneralLMIData,
        nested: bool = False,
        settings: tuple[dict[str, Any], ...] | None = None,
    ):
        self.data = d = data
        n, m = d.n, d.m
        assert d.state_scale is not None and d.input_scale is not None  # set in __post_init__
        self._T = T = d.state_scale
        self._T_inv = T_inv = np.linalg.inv(T)
        self._Su = Su = np.diag(d.input_scale)
        self.settings = SETTINGS if settings is None else tuple(settings)
        self.x_hat = cp.Parameter(n, name="x_hat")
        self.inv_r2 = cp.Parameter(nonneg=True, name="inv_r2")
        self.Q_outer = cp.Parameter((n, n), symmetric=True, name="Q_outer") if nested else None
        self.variables = Q, Y, gamma, xi = (
            cp.Variable((n, n), symmetric=True, name="Q_hat"),
            cp.Variable((m, n), name="Y_hat"),
            cp.Variable(name="gamma_hat"),
            cp.Variable(name="xi_hat"),
        )
        At, Bt = T_inv @ d.A @ T, T_inv @ d.B @ Su
        Wt = d.W @ scipy.linalg.block_diag(T, Su)
        M36 = cost_lmi(At, Bt, Wt, d.Qx_half @ T, d.Ru_half @ Su, d.eps, Q, Y, gamma, xi)
        xcol = cp.reshape(self.x_hat, (n, 1), order="C")
        cons = [
            cp.bmat([[np.ones((1, 1)), xcol.T], [xcol, Q]]) >> 0,
            M36 >> 0,
            Q - xi * (T_inv @ T_inv.T) >> 0,
        ]
        for gu, gx, b in zip(d.G_u, d.G_x, d.bound, strict=True):
            gxt = gx @ T
            if np.any(gu):
                row = cp.reshape((gu @ Su) @ Y + gxt @ Q, (1, n), order="C")
                corner = cp.reshape(b**2 * self.inv_r2, (1, 1), order="C")
                cons.append(cp.bmat([[corner, row], [row.T, Q]]) >> 0)
            else:
                cons.append(gxt @ Q @ gxt <= b**2 * self.inv_r2)
        if self.Q_outer is not None:
            cons.append(self.Q_outer - Q >> 0)
        self.problem = cp.Problem(cp.Minimize(gamma), cons)
        assert self.problem.is_dpp(), "the general Theorem-1 problem must be DPP"

    def solve(self, x: np.ndarray, Q_outer: np.ndarray | None = None) -> LMISolution:
        """Solve at state ``x`` (SI, shape (n,)), inside ``Q_outer`` when nested; never
        raises on solver trouble. ``solver_time`` is the wall time of all the attempts."""
        d = self.data
        n, m = d.n, d.m
        x = np.asarray(x, dtype=float).reshape(n)
        xs = self._T_inv @ x
        r = float(np.sqrt(xs @ xs))
        if r < R_MIN:
            return LMISolution(Status.OK, "origin", F=np.zeros((m, n)), gamma=0.0)
        self.x_hat.value = xs / r
        self.inv_r2.value = min(1.0 / r**2, INV_R2_CAP)
        if self.Q_outer is not None:
            if Q_outer is None:
                raise ValueError("Q_outer is required for a nested GeneralLMI")
            Qo = self._T_inv @ Q_outer @ self._T_inv.T / r**2
            self.Q_outer.value = 0.5 * (Qo + Qo.T)
        start = time.perf_counter()
        last = LMISolution(Status.FAILED, "no attempt")
        for settings in self.settings:
            sol = self._attempt(x, r, settings)
            if sol.status is Status.INFEASIBLE:
                last = sol
                break
            if sol.has_solution:
                assert sol.Q is not None and sol.Y is not None
                assert sol.gamma is not None and sol.xi is not None
                if check_general(d, x, sol.Q, sol.Y, sol.gamma, sol.xi).grade() != "unusable":
                    last = sol
                    break
                sol = dataclasses.replace(sol, status=Status.FAILED, F=None)
            last = sol
        return dataclasses.replace(last, solver_time=time.perf_counter() - start)

    def _attempt(self, x: np.ndarray, r: float, settings: dict[str, Any]) -> LMISolution:
        n, m = self.data.n, self.data.m
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the status says "inaccurate" already
                self.problem.solve(solver="CLARABEL", **settings)
        except cp.SolverError as err:
            return LMISolution(Status.FAILED, f"solver error: {err}")
        status = status_from_cvxpy(self.problem.status)
        Qv, Yv, gv, xv = (v.value for v in self.variables)
        iterations = self.problem.solver_stats.num_iters
        if status not in (Status.OK, Status.INACCURATE) or any(v is None for v in (Qv, Yv, gv, xv)):
            return LMISolution(status, str(self.problem.status), iterations=iterations)
        assert Qv is not None and Yv is not None and gv is not None and xv is not None
        Qh = 0.5 * (Qv + Qv.T)
        try:
            if not np.all(np.isfinite(Qh)):
                raise np.linalg.LinAlgError("non-finite Q")
            L = np.linalg.cholesky(Qh)
            Fh = np.linalg.solve(L.T, np.linalg.solve(L, np.asarray(Yv).T)).T
        except np.linalg.LinAlgError:
            return LMISolution(Status.FAILED, f"{self.problem.status} (Q not positive definite)")
        T, r2 = self._T, r * r
        return LMISolution(
            status,
            str(self.problem.status),
            Q=r2 * T @ Qh @ T.T,
            Y=r2 * self._Su @ np.asarray(Yv).reshape(m, n) @ T.T,
            gamma=r2 * float(gv),
            xi=r2 * float(xv),
            F=self._Su @ Fh @ self._T_inv,
            iterations=iterations,
        )


def _rel_min_eig(M: np.ndarray) -> float:
    eig = np.linalg.eigvalsh(0.5 * (M + M.T))
    return float(eig[0] / max(np.max(np.abs(eig)), 1e-300))


def _decrease(d: GeneralLMIData, Q: np.ndarray, Y: np.ndarray, gamma: float, xi: float) -> float:
    """Minus the largest eigenvalue of (36) multiplied by ``P = Q^-1`` on both sides, in the
    coordinates where ``Q`` is the identity: ``(1+eps) Acl' P Acl - P + (1+1/eps) / xi
    [I; F]' W' W [I; F] + (Qx + F' Ru F) / gamma`` (``F = Y P``). Scale-free (``-P`` is
    ``-I`` there), so a mode that does not decrease shows however small its entries of Q."""
    try:
        R = np.linalg.cholesky(0.5 * (Q + Q.T))
    except np.linalg.LinAlgError:
        return -np.inf
    P = np.linalg.inv(0.5 * (Q + Q.T))
    F = Y @ P
    Acl, IF = d.A + d.B @ F, np.vstack([np.eye(d.n), F])
    M = (1 + d.eps) * Acl.T @ P @ Acl - P + (1 + 1 / d.eps) / xi * IF.T @ d.W.T @ d.W @ IF
    M += (d.Qx + F.T @ d.Ru @ F) / gamma
    S = R.T @ M @ R
    return -float(np.max(np.linalg.eigvalsh(0.5 * (S + S.T))))


def check_general(
    data: GeneralLMIData, x: np.ndarray, Q: np.ndarray, Y: np.ndarray, gamma: float, xi: float
) -> LMICheck:
    """Every constraint rebuilt in numpy (SI) with its relative margin (:class:`LMICheck`):
    keys ``"35"``, ``"36"``, ``"37"``, ``"decrease"`` (:func:`_decrease`: (36)-(37) in
    scale-free form; the relative eigenvalue margin of ``"36"`` alone passed solutions 10 %
    past the largest tolerable remainder on the ship) and ``"bound-i"`` per bound row."""
    d = data
    n = d.n
    x = np.asarray(x, dtype=float).reshape(n)
    Y = np.asarray(Y, dtype=float).reshape(d.m, n)
    border = np.block([[np.ones((1, 1)), x[None, :]], [x[:, None], Q]])
    M36 = cost_matrix(d.A, d.B, d.W, d.Qx_half, d.Ru_half, d.eps, Q, Y, gamma, xi)
    margins = {"35": _rel_min_eig(border), "36": _rel_min_eig(M36)}
    margins["37"] = _rel_min_eig(Q - xi * np.eye(n))
    margins["decrease"] = _decrease(d, Q, Y, gamma, xi)
    for i, (gu, gx, b) in enumerate(zip(d.G_u, d.G_x, d.bound, strict=True)):
        row = gu @ Y + gx @ Q
        peak2 = float(row @ np.linalg.solve(Q, row))  # max of (G_u F + G_x) x squared on E
        margins[f"bound-{i}"] = (b**2 - peak2) / b**2
    return LMICheck(margins, float(x @ np.linalg.solve(Q, x)))
