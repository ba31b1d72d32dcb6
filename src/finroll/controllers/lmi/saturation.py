"""``rmpc-sat``: the LMI robust MPC made saturation-aware, solved at every sample.

At each sample the program of :mod:`.saturation_lmi` is solved at the measured state: an
ellipsoid that holds ``x(k)``, a gain ``F`` free of any input bound and an auxiliary gain ``H``
with ``|H x| <= u_max`` on the ellipsoid, such that Theorem 1's cost-and-decrease LMI holds
at both ``F`` and ``H`` for every plant of the parameter set (option ``plants``). The command
is ``u = sat(F x(k))``: the fin may saturate inside the ellipsoid, which stays invariant and
in which the saturated loop converges with cost below ``gamma`` (no waves). The stall bound
is kept as ``|p| <= p_stall`` over the ellipsoid
(:func:`~.saturation_lmi.stall_rate_bound`).

Fallback
--------
As ``rmpc-lmi``: a step whose program is infeasible, fails or whose solution the numpy check
(:func:`~.saturation_lmi.check_saturated`) finds unusable (a relative margin below ``-1e-5``
or ``x' Q^-1 x > 1 + 1e-4``) returns INFEASIBLE or FAILED and applies ``sat(F x)`` with the
last usable ``F`` since reset, or before any the saturated discrete LQR ``-K x``
(``info["fallback"]``: ``None``, ``"last_gain"`` or ``"lqr"``); margins between ``-1e-7`` and
those limits are used and reported INACCURATE.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from typing import Any

import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.lmi.common import (
    _W_ALLOWED,
    LMIOptions,
    check_W,
    lmi_data,
    lqr_gain,
    resolve_W,
)
from finroll.controllers.lmi.saturation_lmi import (
    SaturatedLMI,
    SaturatedSolution,
    SaturationData,
    check_saturated,
    stall_rate_bound,
)
from finroll.controllers.lmi.theorem1 import (
    ELLIPSOID_OK_TOL,
    ELLIPSOID_USE_TOL,
    OK_TOL,
    USE_TOL,
)
from finroll.controllers.options import options_class
from finroll.controllers.plant_set import PlantSetOptions, plants_field, plants_of
from finroll.plant.lipschitz import Region, lipschitz_bound
from finroll.plant.params import ShipParams

__all__ = ["SaturatedRobustMPC", "SaturatedRobustMPCOptions"]


@options_class
class SaturatedRobustMPCOptions(LMIOptions, PlantSetOptions):
    """Options of ``rmpc-sat``: Theorem 1's, the parameter set, and ``verify``.

    ``W`` defaults to ``"lipschitz"``: the bound the model backs, largest over the plants of
    the set, fitted with the fin's cross terms on roll and roll rate (:data:`FIN_COST`).
    Any weight on the fin angle or the command caps the gain: the S-procedure sees the
    unsaturated ``F x`` at the LDI's vertex (the paper's 0.001 I4, times ``sqrt(1 +
    1/eps)``, keeps ``F`` near ``[0.4, -6.2, 0]`` whatever ``rho``). ``u_max`` is also where
    the command saturates.
    """

    W: Any = opt.option(
        "lipschitz",
        "Remainder weight: 'lipschitz' the Lipschitz bound on region (the largest over the "
        "plants), 'paper' 0.001 I4, w is w I4.",
        allowed=_W_ALLOWED,
        check=check_W,
    )
    plants: str = plants_field("nominal", "whose plants the LMIs (36) are posed for")
    verify: bool = opt.flag(True, "Check every solution in numpy (check_saturated).")


#: The Lipschitz fit's cost factor on the fin angle's and the command's weights
#: (:func:`~finroll.plant.lipschitz.lipschitz_bound`): the remainder's cross terms go on roll
#: and roll rate, whose weights do not grow with the gain F (the fin's do: the LDI's vertex
#: ``F x`` is unsaturated). On paper-printed it turns diag(0.0031, 0.0049, 0, 0.0025) into
#: diag(0.0030, 0.0072, 0, 0), which holds as well on the fresh samples.
FIN_COST = 1e4


@lru_cache(maxsize=64)
def _lipschitz_W(params: ShipParams, region: Region | None, Ts: float) -> np.ndarray:
    """The Lipschitz bound's W of one plant, fin terms on the states (cached: seconds each)."""
    return lipschitz_bound(params, region, Ts=Ts, fin_cost=FIN_COST).W


class SaturatedRobustMPC(ControllerBase):
    """The saturation-aware LMI robust MPC, one SDP per sample (registry name ``rmpc-sat``).

    Parameters
    ----------
    problem : ControlProblem
    **options
        :class:`SaturatedRobustMPCOptions` (``finroll controllers rmpc-sat`` lists them).

    Attributes
    ----------
    data : SaturationData
    program : SaturatedLMI
    changes : tuple of dict
        The plant changes of the parameter set (the nominal first).
    F_last : ndarray (1, 3) or None
        The gain of the last usable solution since reset.

    Notes
    -----
    Like ``rmpc-lmi`` it uses only the estimated state (no wave preview: the LMI has no input
    for a disturbance sequence).
    """

    name = "rmpc-sat"
    Options = SaturatedRobustMPCOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        base = lmi_data(problem, o)
        self.changes, plants = plants_of(problem.params, o)
        models = [ControlProblem(p, Ts=problem.Ts).linear for p in plants]
        if isinstance(o.W, str) and o.W == "lipschitz":
            W = np.max([_lipschitz_W(p, o.region, problem.Ts) for p in plants], axis=0)
        else:
            W = resolve_W(problem, o.W, o.region)
        prm = problem.params
        self.data = SaturationData(
            base=dataclasses.replace(base, W=W),
            plants=tuple((m.A, m.B) for m in models),
            rate_max=stall_rate_bound(prm.speed, prm.fin_lever, prm.alpha_stall, base.u_max),
        )
        self.program = SaturatedLMI(
            self.data, solver=o.solver, solver_options=o.solver_options, backend=o.backend
        )
        self.verify = o.verify
        self.K_lqr = lqr_gain(base)
        self._u_max = min(base.u_max, problem.limits.alpha_sat)
        self.F_last: np.ndarray | None = None

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the last usable gain."""
        super().reset(x0, t0)
        self.F_last = None

    def solve(self, x: np.ndarray) -> SaturatedSolution:
        """The program at state ``x`` (SI), without applying it."""
        return self.program.solve(x)

    def _grade(self, x: np.ndarray, sol: SaturatedSolution) -> tuple[str, float | None]:
        if not self.verify or sol.Q is None:
            return "ok", None
        check = check_saturated(self.data, x, sol)
        worst, ell = check.worst, check.ellipsoid - 1.0
        if worst >= -OK_TOL and ell <= ELLIPSOID_OK_TOL:
            return "ok", worst
        if worst >= -USE_TOL and ell <= ELLIPSOID_USE_TOL:
            return "inaccurate", worst
        return "unusable", worst

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        sol = self.program.solve(x)
        status, usable = sol.status, sol.has_solution
        grade, margin = self._grade(x, sol) if usable else ("unusable", None)
        if usable and grade == "unusable":
            usable, status = False, Status.FAILED
        elif grade == "inaccurate" and status is Status.OK:
            status = Status.INACCURATE
        fallback = None
        if usable:
            assert sol.F is not None
            F = sol.F
            if sol.Q is not None:  # not the origin
                self.F_last = F
        elif self.F_last is not None:
            F, fallback = self.F_last, "last_gain"
        else:
            F, fallback = -self.K_lqr, "lqr"
        v = float((F @ x)[0])
        u = float(np.clip(v, -self._u_max, self._u_max))
        info = {
            "gamma": sol.gamma if usable else None,
            "F": F.ravel().tolist(),
            "H": sol.H.ravel().tolist() if usable and sol.H is not None else None,
            "saturated": abs(v) > self._u_max,
            "fallback": fallback,
            "solver_status": sol.solver_status,
            "lmi_margin": margin,
            "backend": self.program.backend_used,
        }
        return StepResult(
            u, status, solver_time=sol.solver_time, iterations=sol.iterations, info=info
        )
