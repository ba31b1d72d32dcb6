"""``rmpc-lmi``: the paper's LMI robust MPC (Theorem 1), solved at every sample.

At each sample the measured state ``x(k)`` sets the parameters of the Theorem-1 problem
(:mod:`finroll.controllers.lmi`): minimise ``gamma`` over ``Q, Y, gamma, xi`` subject to
(35)-(37), the input bound (51) and the state bounds ``c' Q c <= alpha_stall^2``,
``Q_33 <= alpha_sat^2``; the command is ``u = Y Q^-1 x(k)``, clipped to ``|u| <= alpha_sat``.

The problem is built once in the constructor (DPP, ``x(k)`` a parameter). By default the
canonical conic data are extracted from cvxpy once and Clarabel is called directly
(``backend="direct"``): per step only ``b`` changes, so the wall time is the solver's own
time plus a few tens of microseconds.

Fallback
--------
A step whose LMI is infeasible, or whose solver fails, or whose solution is "unusable" by the
numerical check of :func:`~finroll.controllers.lmi.check_theorem1` (a relative eigenvalue
margin below ``-1e-5`` or ``x' Q^-1 x > 1 + 1e-4``), returns that status (INFEASIBLE /
FAILED) and applies the last gain ``F`` that came from a usable solution, ``u = F x(k)``;
before any usable solution it applies the saturated discrete LQR ``u = -K x(k)``
(python-control ``dlqr`` on ``A, B`` with ``Qx, Ru``). A solution between those tolerances
and ``-1e-7`` / ``1 + 1e-6`` is used and reported INACCURATE, as is one the solver itself calls
inaccurate. ``info["fallback"]`` names the fallback used (``None``, ``"last_gain"`` or
``"lqr"``). The command is always clipped to ``|u| <= alpha_sat``.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from finroll.controllers.base import (
    ControllerBase,
    ControlProblem,
    Status,
    StepResult,
    check_options,
)
from finroll.controllers.lmi import LMIData, check_theorem1
from finroll.controllers.lmi_solver import ORIGIN, LMISolution, Theorem1
from finroll.errors import ParameterError
from finroll.plant.lipschitz import Region, lipschitz_bound

__all__ = ["DEFAULTS", "PAPER_W", "RobustMPC", "lmi_data", "resolve_W"]

#: The paper's printed W = diag(0.001, ...) extended to the 4x4 it must be (notes 4.8).
PAPER_W = 0.001 * np.eye(4)
#: Default options (the paper's design values, Section 4).
DEFAULTS: dict[str, Any] = {
    "eps": 0.01,
    "Qx": np.diag([1.0, 0.1, 0.1]),
    "Ru": 0.01,
    "u_max": None,  # alpha_sat of the problem
    "W": "paper",
    "region": None,  # lipschitz_bound's default Region
    "solver": "CLARABEL",
    "solver_options": None,
    "backend": "direct",
    "verify": True,
}


def resolve_W(problem: ControlProblem, W: Any, region: Region | None = None) -> np.ndarray:
    """The 4x4 remainder weight from the ``W`` option.

    Parameters
    ----------
    problem : ControlProblem
    W : {"paper", "lipschitz"}, float or array_like (4, 4)
        ``"paper"``: :data:`PAPER_W`. ``"lipschitz"``: the diagonal bound of
        :func:`~finroll.plant.lipschitz.lipschitz_bound` on ``region`` at ``problem.Ts``.
        A number ``w >= 0``: ``w I4``. An array: used as given (4x4; the paper's 3x3 is
        rejected because W multiplies ``z = [x; u]``).
    region : Region, optional
        Region of the Lipschitz bound (its defaults: 20 deg, 10 deg/s, 20 deg, 20 deg).
    """
    if isinstance(W, str):
        if W == "paper":
            return PAPER_W.copy()
        if W == "lipschitz":
            return lipschitz_bound(problem.model, region, Ts=problem.Ts).W
        raise ParameterError("W", W, "'paper', 'lipschitz', a number >= 0 or a 4x4 array")
    if np.ndim(W) == 0:
        w = float(W)
        if not (np.isfinite(w) and w >= 0):
            raise ParameterError("W", W, "a finite number >= 0")
        return w * np.eye(4)
    arr = np.asarray(W, dtype=float)
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise ParameterError("W", arr.tolist(), "a finite 4x4 array (it weighs z = [x; u])")
    return arr


def lmi_data(problem: ControlProblem, options: dict[str, Any]) -> LMIData:
    """:class:`LMIData` from a problem and the (defaulted) options of either RMPC."""
    lim = problem.limits
    u_max = lim.alpha_sat if options["u_max"] is None else options["u_max"]
    Qx = np.asarray(options["Qx"], dtype=float)
    Qx = np.diag(Qx) if Qx.shape == (3,) else Qx
    return LMIData(
        A=problem.linear.A,
        B=problem.linear.B,
        W=resolve_W(problem, options["W"], options["region"]),
        eps=options["eps"],
        Qx=Qx,
        Ru=float(np.asarray(options["Ru"]).reshape(())),
        u_max=u_max,
        c=problem.c_alpha_e,
        alpha_sat=lim.alpha_sat,
        alpha_stall=lim.alpha_stall,
    )


def lqr_gain(data: LMIData) -> np.ndarray:
    """Discrete LQR gain ``K`` (``u = -K x``) of ``(A, B, Qx, Ru)``, shape (1, 3)."""
    K, _, _ = control.dlqr(data.A, data.B, data.Qx, np.array([[data.Ru]]))
    return np.asarray(K, dtype=float).reshape(1, 3)


class RobustMPC(ControllerBase):
    """The LMI robust MPC of Theorem 1, one SDP per sample.

    Parameters
    ----------
    problem : ControlProblem
    eps : float, optional
        Lemma-2 parameter, in ``(0, 1/rho(A)^2 - 1)`` (0.0636 on ``paper-printed`` at 0.5 s).
        Default 0.01 (the paper's).
    Qx : array_like (3, 3) or (3,), optional
        State weight [1/rad^2, s^2/rad^2, 1/rad^2]. Default ``diag(1, 0.1, 0.1)``.
    Ru : float, optional
        Input weight [1/rad^2]. Default 0.01.
    u_max : float, optional
        Input bound of (51) [rad]. Default ``alpha_sat``.
    W : {"paper", "lipschitz"}, float or array_like (4, 4), optional
        Remainder weight (:func:`resolve_W`). Default ``"paper"`` (0.001 I4, the paper's design
        value, which the model does not back: the Lipschitz bound on the default region is
        diag(0.0031, 0.0049, 0, 0.0025) on ``paper-printed``; use ``"lipschitz"`` for it).
    region : Region, optional
        Region of the ``"lipschitz"`` bound.
    solver : {"CLARABEL", "SCS"}, optional
        Default Clarabel.
    solver_options : dict, optional
        Solver settings, passed on every solve.
    backend : {"direct", "cvxpy"}, optional
        See :class:`~finroll.controllers.lmi_solver.Theorem1`. Default ``"direct"`` (Clarabel only).
    verify : bool, optional
        Check every solution in numpy (:func:`~finroll.controllers.lmi.check_theorem1`, about
        0.1 ms). Default True.

    Attributes
    ----------
    data : LMIData
    program : Theorem1
    K_lqr : ndarray (1, 3)
        Gain of the LQR fallback (``u = -K x``).
    F_last : ndarray (1, 3) or None
        Gain of the last usable solution since ``reset``.
    """

    name = "rmpc-lmi"

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        check_options(self.name, options, DEFAULTS)
        super().__init__(problem)
        self.options = {**DEFAULTS, **options}
        self.data = lmi_data(problem, self.options)
        solver = str(self.options["solver"]).upper()
        if solver not in ("CLARABEL", "SCS"):
            raise ParameterError("solver", self.options["solver"], "'CLARABEL' or 'SCS'")
        if self.options["backend"] not in ("direct", "cvxpy"):
            raise ParameterError("backend", self.options["backend"], "'direct' or 'cvxpy'")
        self.program = Theorem1(
            self.data,
            solver=solver,
            solver_options=self.options["solver_options"],
            backend=self.options["backend"],
        )
        self.verify = bool(self.options["verify"])
        self.K_lqr = lqr_gain(self.data)
        self._alpha_sat = problem.limits.alpha_sat
        self.F_last: np.ndarray | None = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the last usable gain."""
        super().reset(x0, t0)
        self.F_last = None

    def solve(self, x: np.ndarray) -> LMISolution:
        """Theorem 1 at state ``x`` (SI), without applying it."""
        return self.program.solve(x)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        sol = self.program.solve(x)
        status, margin, ellipsoid = sol.status, None, None
        usable = sol.has_solution
        if usable and sol.cvxpy_status != ORIGIN and self.verify:
            check = check_theorem1(self.data, x, sol.Q, sol.Y, sol.gamma, sol.xi)
            margin, ellipsoid, grade = check.worst, check.ellipsoid, check.grade()
            if grade == "unusable":
                usable, status = False, Status.FAILED
            elif grade == "inaccurate" and status is Status.OK:
                status = Status.INACCURATE
        fallback = None
        if usable:
            F = sol.F
            if sol.cvxpy_status != ORIGIN:
                self.F_last = F
        elif self.F_last is not None:
            F, fallback = self.F_last, "last_gain"
        else:
            F, fallback = -self.K_lqr, "lqr"
        u = float(np.clip(F @ x, -self._alpha_sat, self._alpha_sat)[0])
        info = {
            "gamma": sol.gamma if usable else None,
            "xi": sol.xi if usable else None,
            "F": F.ravel().tolist(),
            "fallback": fallback,
            "cvxpy_status": sol.cvxpy_status,
            "lmi_margin": margin,
            "ellipsoid": ellipsoid,
            "backend": self.program.backend_used,
        }
        return StepResult(
            u=u, status=status, solver_time=sol.solver_time, iterations=sol.iterations, info=info
        )
