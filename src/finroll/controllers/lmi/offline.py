"""``rmpc-offline``: scheduled robust MPC after Wan & Kothare (2003), on Theorem 1's LMIs.

Offline, the Theorem-1 problem of :mod:`finroll.controllers.lmi.theorem1` (same constraints, same
W, same
options as ``rmpc-lmi``) is solved at a sequence of states ``x_1, ..., x_M`` of decreasing size
(by default ``phi`` from 20 deg down to 0.5 deg with ``p = alpha_m = 0``), with the added
nesting constraint ``Q_{i+1} <= Q_i``: each ellipsoid ``E_i = {x : x' Q_i^-1 x <= 1}`` lies in
the one before. The controller stores ``P_i = Q_i^-1`` and ``F_i = Y_i Q_i^-1``.

Online (numpy only, a few microseconds): with ``a_i = x' P_i x``, take the smallest ellipsoid
that contains ``x`` (the largest ``i`` with ``a_i <= 1``). Inside the smallest one, apply
``F_M``. Between ``E_i`` and ``E_{i+1}``, apply ``F = lam F_i + (1 - lam) F_{i+1}`` with
``lam`` in [0, 1] solving ``x' (lam P_i + (1 - lam) P_{i+1}) x = 1``, i.e.
``lam = (a_{i+1} - 1) / (a_{i+1} - a_i)`` (Wan & Kothare's interpolation: continuous in
``x``). Outside the largest ellipsoid no guarantee exists: the command is ``F_1 x`` clipped to
``|u| <= alpha_sat`` and the status is INACCURATE (``info["outside"] = True``).

A schedule point whose LMI is infeasible (or whose solution fails the numerical check) is
skipped and listed in ``skipped``. If no point is feasible the controller has no ellipsoid and
every step applies the saturated LQR with status INFEASIBLE.

Wan & Kothare's interpolation keeps the guarantee when ``F_{i+1}`` also makes ``E_i``
invariant. :attr:`ScheduledRobustMPC.table` reports, for each neighbour pair, the largest
eigenvalue of ``(1+eps)(A+BF)'P_i(A+BF) - P_i + (1+1/eps) lambda_max(P_i) [I F']W'W[I; F]``
with ``F = F_{i+1}`` (<= 0: the condition holds with the remainder bound).
"""

from __future__ import annotations

import copy
import dataclasses
import time
from collections import OrderedDict
from typing import Any

import numpy as np

from finroll.cache import content_key
from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.lmi.common import LMIOptions, lmi_data, lqr_gain
from finroll.controllers.lmi.solver import Theorem1
from finroll.controllers.lmi.theorem1 import LMIData, check_theorem1
from finroll.controllers.options import options_class
from finroll.errors import ParameterError
from finroll.units import from_deg

__all__ = [
    "DEFAULT_SCHEDULE",
    "ScheduledRobustMPC",
    "ScheduledRobustMPCOptions",
    "interpolation_condition",
]

#: Default roll levels [rad]: 16 points, geometric from 20 deg down to 0.5 deg.
DEFAULT_SCHEDULE = np.geomspace(from_deg(20.0), from_deg(0.5), 16)
#: Tolerance on ``x' P_i x <= 1`` when looking up the ellipsoid [-].
_INSIDE_TOL = 1e-9


def _schedule_points(schedule: Any) -> np.ndarray:
    """States (M, 3) from roll levels (M,) [rad] or states (M, 3) (SI)."""
    pts = np.asarray(DEFAULT_SCHEDULE if schedule is None else schedule, dtype=float)
    if pts.ndim == 1:
        pts = np.column_stack([pts, np.zeros((pts.size, 2))])
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1 or not np.all(np.isfinite(pts)):
        raise ParameterError(
            "schedule",
            np.asarray(schedule).tolist(),
            "roll levels (M,) [rad] or states (M, 3), finite, M >= 1",
        )
    if np.any(np.linalg.norm(pts, axis=1) == 0):
        raise ParameterError("schedule", pts.tolist(), "states other than the origin")
    return pts


def _schedule(name: str, value: Any) -> np.ndarray | None:
    if value is None:
        return None
    points = np.array(_schedule_points(value))  # a copy: the caller's array stays writeable
    points.flags.writeable = False
    return points


@options_class
class ScheduledRobustMPCOptions(LMIOptions):
    """Options of ``rmpc-offline``: Theorem 1's (:class:`~.common.LMIOptions`, offline
    solutions are always checked) and ``schedule``."""

    schedule: np.ndarray | None = opt.option(
        None,
        "Roll levels (M,) [rad] (states [phi, 0, 0]) or states (M, 3), from large to small; "
        "None: 16 levels, 20 deg to 0.5 deg.",
        allowed="(M,) or (M, 3), finite, not the origin, or None",
        check=_schedule,
    )


def interpolation_condition(data: LMIData, P: np.ndarray, F: np.ndarray) -> float:
    """Largest eigenvalue of the robust decrease condition of ``x' P x`` under ``u = F x``.

    ``(1+eps)(A+BF)' P (A+BF) - P + (1+1/eps) lambda_max(P) [I F'] W'W [I; F]``; a value
    <= 0 means ``{x' P x <= 1}`` is robustly invariant under ``F`` with the remainder bound.
    """
    d = data
    F = np.asarray(F).reshape(1, 3)
    Acl = d.A + d.B @ F
    IF = np.vstack([np.eye(3), F])
    mu = float(np.max(np.linalg.eigvalsh(P)))
    M = (1 + d.eps) * Acl.T @ P @ Acl - P + (1 + 1 / d.eps) * mu * IF.T @ d.W.T @ d.W @ IF
    return float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))) / mu)


#: Offline sequences kept per process (a sweep worker builds the controller once per run, on
#: the same nominal plant: the sequence is solved once per plant and options).
_SEQUENCES: OrderedDict[str, tuple[Any, ...]] = OrderedDict()
_SEQUENCES_KEPT = 16


def _offline_sequence(data: LMIData, points: np.ndarray, kw: dict[str, Any]) -> tuple[Any, ...]:
    """The nested Theorem-1 solutions along ``points`` (kept, Q, F, gamma, xi, margin,
    skipped), solved once per ``data``, points and solver settings in this process."""
    parts: list[str | bytes] = [repr(kw), points.tobytes()]
    for f in dataclasses.fields(data):
        v = getattr(data, f.name)
        parts.append(np.asarray(v, dtype=float).tobytes() if v is not None else b"none")
    key = content_key(parts)
    if key in _SEQUENCES:
        _SEQUENCES.move_to_end(key)
        return copy.deepcopy(_SEQUENCES[key])
    first, nested = Theorem1(data, **kw), Theorem1(data, nested=True, **kw)
    kept: list[np.ndarray] = []
    Qs: list[np.ndarray] = []
    Fs: list[np.ndarray] = []
    gammas: list[float | None] = []
    xis: list[float | None] = []
    margins: list[float] = []
    skipped: list[dict[str, Any]] = []
    for x in points:
        Q_prev = Qs[-1] if Qs else None
        sol = first.solve(x) if Q_prev is None else nested.solve(x, Q_outer=Q_prev)
        margin, grade = -np.inf, "unusable"
        if sol.has_solution and sol.Q is not None:
            assert sol.Y is not None and sol.gamma is not None and sol.xi is not None
            check = check_theorem1(data, x, sol.Q, sol.Y, sol.gamma, sol.xi, Q_prev)
            margin, grade = check.worst, check.grade()
        if grade == "unusable":
            skipped.append({"x": x.tolist(), "status": sol.cvxpy_status})
            continue
        assert sol.Q is not None and sol.F is not None  # graded: Theorem 1 was solved
        kept.append(x)
        Qs.append(sol.Q)
        Fs.append(sol.F.ravel())
        gammas.append(sol.gamma)
        xis.append(sol.xi)
        margins.append(margin)
    _SEQUENCES[key] = (kept, Qs, Fs, gammas, xis, margins, skipped)
    while len(_SEQUENCES) > _SEQUENCES_KEPT:
        _SEQUENCES.popitem(last=False)
    return copy.deepcopy(_SEQUENCES[key])


class ScheduledRobustMPC(ControllerBase):
    """Wan & Kothare's scheduled robust MPC: nested ellipsoids and gains computed offline.

    Parameters
    ----------
    problem : ControlProblem
    **options
        :class:`ScheduledRobustMPCOptions`: those of
        :class:`~finroll.controllers.lmi.online.RobustMPC` (same defaults) except ``verify``,
        and ``schedule`` (default :data:`DEFAULT_SCHEDULE`).

    Attributes
    ----------
    options : ScheduledRobustMPCOptions
    data : LMIData
    points : ndarray (M, 3)
        The schedule points that gave an ellipsoid.
    Q, P : ndarray (M, 3, 3)
        Ellipsoids ``Q_i`` and their inverses (``E_i = {x' P_i x <= 1}``).
    F : ndarray (M, 3)
        Gains (``u = F_i x``).
    gamma, xi : ndarray (M,)
        Cost bounds [-] and ``xi`` of each solution (``Y_i = F_i Q_i``).
    skipped : list of dict
        Schedule points without an ellipsoid: ``{"x": [...], "status": str}``.
    table : list of dict
        One row per ellipsoid: point, gamma, F, the check margin and the interpolation
        condition with the next gain.
    build_time : float
        Offline solve time [s].
    """

    name = "rmpc-offline"
    Options = ScheduledRobustMPCOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        start = time.perf_counter()
        self.data = lmi_data(problem, o)
        points = _schedule_points(o.schedule)
        kw: dict[str, Any]  # mixed values for Theorem1's keywords
        kw = {"solver": o.solver, "solver_options": o.solver_options, "backend": o.backend}
        kept, Qs, Fs, gammas, xis, margins, self.skipped = _offline_sequence(self.data, points, kw)
        self.points = np.array(kept).reshape(-1, 3)
        self.Q = np.array(Qs).reshape(-1, 3, 3)
        self.P = np.array([np.linalg.inv(Q) for Q in Qs]).reshape(-1, 3, 3)
        self.P = 0.5 * (self.P + self.P.transpose(0, 2, 1))
        self.F = np.array(Fs).reshape(-1, 3)
        self.gamma = np.array(gammas)
        self.xi = np.array(xis)
        P = self.P
        # x' P_i x for every i as one (M, 6) matvec on the monomials of x (see _levels)
        self._P_monomial = np.stack(
            [P[:, 0, 0], P[:, 1, 1], P[:, 2, 2], 2 * P[:, 0, 1], 2 * P[:, 0, 2], 2 * P[:, 1, 2]],
            axis=1,
        )
        self._F_rows = self.F.tolist()
        self.table = [
            {
                "x": self.points[i].tolist(),
                "gamma": float(self.gamma[i]),
                "F": self.F[i].tolist(),
                "lmi_margin": float(margins[i]),
                "interpolation_condition": (
                    interpolation_condition(self.data, self.P[i], self.F[i + 1])
                    if i + 1 < len(Qs)
                    else None
                ),
            }
            for i in range(len(Qs))
        ]
        self.K_lqr = lqr_gain(self.data)
        self._alpha_sat = problem.limits.alpha_sat
        self.build_time = time.perf_counter() - start

    @property
    def n_ellipsoids(self) -> int:
        """Number of stored ellipsoids M."""
        return int(self.F.shape[0])

    def _levels(self, x0: float, x1: float, x2: float) -> np.ndarray:
        """``x' P_i x`` of every ellipsoid."""
        return self._P_monomial @ (x0 * x0, x1 * x1, x2 * x2, x0 * x1, x0 * x2, x1 * x2)

    def _lookup(self, x0: float, x1: float, x2: float) -> tuple[list[float], dict[str, Any]]:
        a = self._levels(x0, x1, x2)
        inside = np.flatnonzero(a <= 1.0 + _INSIDE_TOL)
        rows = self._F_rows
        if inside.size == 0:
            return rows[0], {"index": 0, "lam": 1.0, "outside": True, "level": float(a[0])}
        i = int(inside[-1])
        if i == a.size - 1:
            return rows[i], {"index": i, "lam": 1.0, "outside": False, "level": float(a[i])}
        ai, aj = float(a[i]), float(a[i + 1])
        lam = min(max((aj - 1.0) / (aj - ai), 0.0), 1.0)
        Fi, Fj = rows[i], rows[i + 1]
        F = [lam * Fi[k] + (1.0 - lam) * Fj[k] for k in range(3)]
        return F, {"index": i, "lam": lam, "outside": False, "level": ai}

    def gain(self, x: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """The scheduled gain at ``x`` (SI) and a description of the lookup."""
        F, info = self._lookup(*np.asarray(x, dtype=float).reshape(3).tolist())
        return np.array(F), info

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        # plain floats: a step is tens of microseconds, where numpy's per-call cost would
        # dominate (rmpc-lmi / rmpc-offline 59-69 before, 222-253 after, in lockstep)
        x0, x1, x2 = x.tolist()
        if self.n_ellipsoids == 0:
            F, status = (-self.K_lqr.ravel()).tolist(), Status.INFEASIBLE
            info: dict[str, Any] = {
                "index": None,
                "lam": None,
                "outside": True,
                "level": None,
                "fallback": "lqr",
            }
        else:
            F, info = self._lookup(x0, x1, x2)
            status = Status.INACCURATE if info["outside"] else Status.OK
            info["fallback"] = None
        u, sat = F[0] * x0 + F[1] * x1 + F[2] * x2, self._alpha_sat
        u = sat if u > sat else (-sat if u < -sat else u)
        info["F"] = F
        return StepResult(u=u, status=status, info=info)
