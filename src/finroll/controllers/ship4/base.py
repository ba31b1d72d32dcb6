"""What every controller of the container ship shares: :class:`ShipControllerBase`.

The 1-DOF controllers' protocol (:class:`~finroll.controllers.base.Controller`: ``name``,
``Ts``, ``reset(x0, t0)``, ``step(x, t) -> StepResult``, and ``observe``) with the ship's
vectors: ``x`` is the whole state of :func:`finroll.plant.son_nomoto.model.state_names`
(SI; the harness hands over the estimator's), and ``StepResult.u`` the command vector over
the problem's ``input_names`` (rudder [rad], shaft [rev/s], fin [rad]), built with
:meth:`~finroll.controllers.ship4.problem.ShipControlProblem.command`.

:class:`ShipControllerBase` gives the same guarantees as the 1-DOF base: a private finite copy
of the state for ``_step``; a non-finite state, time or command is answered with
``Status.FAILED`` and the last command held (:meth:`ShipControllerBase.hold`); every command
is clipped to the rudder's and the fins' magnitude limits; the wall time of each step.

Writing one: subclass it, set ``name``, ``actuators`` (what it damps roll with: ``"none"``,
``"rudder"``, ``"fins"``, ``"fins+rudder"``) and ``Options``, parse the options in the
constructor, implement ``_step``, register a
:class:`~finroll.controllers.registry.ControllerSpec` with ``plant="ship4"`` and run
:func:`finroll.controllers.ship4.checker.check_ship_controller` on it.
"""

from __future__ import annotations

import math
import time
from typing import ClassVar

import numpy as np

from finroll.controllers.base import Status, StepResult
from finroll.controllers.estimate import Estimate, EstimatedWave
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.errors import ParameterError

__all__ = ["ShipControllerBase"]


class ShipControllerBase:
    """Base of the container ship's controllers (module docstring).

    Attributes
    ----------
    problem : ShipControlProblem
    u_prev : ndarray
        The command vector applied last (after ``reset``: the one that holds the initial
        rudder and fin angles, the shaft at the operating point).
    estimate : Estimate or None
        The last estimate handed over with :meth:`observe`.
    """

    name = "ship-base"
    plant: ClassVar[str] = "ship4"
    #: What the controller damps roll with (a key of the comparison's tables).
    actuators: ClassVar[str] = "none"
    wave_source: EstimatedWave | None = None

    def __init__(self, problem: ShipControlProblem) -> None:
        if getattr(problem, "plant", None) != "ship4":
            raise ParameterError(
                "problem", type(problem).__name__, "a ShipControlProblem (a son-nomoto* scenario)"
            )
        self.problem = problem
        lim = problem.limits
        self._rudder_max, self._fin_max = lim.rudder_max, lim.fin_max
        self._has_fins = problem.params.has_fins
        self._nx = problem.model.nx
        self._delta = problem.model.index("delta")
        self._alpha = problem.model.index("alpha_m") if self._has_fins else -1
        self.u_prev = problem.command(0.0)
        self.estimate: Estimate | None = None

    @property
    def Ts(self) -> float:
        """Sample time [s]: the problem's."""
        return self.problem.Ts

    def observe(self, estimate: Estimate) -> None:
        """Take the estimate of this sample (before ``step``); feed the wave source."""
        self.estimate = estimate
        if self.wave_source is not None:
            self.wave_source.feed(estimate)

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Clear internal state; the rudder and the fin held at their initial angles."""
        x = np.asarray(x0, dtype=float).reshape(self._nx)
        fin = float(x[self._alpha]) if self._has_fins else 0.0
        rudder = float(x[self._delta])
        self.u_prev = self.clip(
            rudder if math.isfinite(rudder) else 0.0, fin if math.isfinite(fin) else 0.0
        )
        self.estimate = None
        if self.wave_source is not None:
            self.wave_source.clear()

    def clip(self, rudder: float, fin: float = 0.0) -> np.ndarray:
        """The command vector of a rudder and a fin command [rad], within their limits."""
        r, f = self._rudder_max, self._fin_max
        return self.problem.command(min(max(rudder, -r), r), min(max(fin, -f), f))

    def hold(self, reason: str) -> StepResult:
        """The failure fallback: the last command, ``FAILED``."""
        return StepResult(
            self.u_prev.copy(),  # type: ignore[arg-type]  # the ship's command is a vector
            Status.FAILED,
            info={"fallback": "hold", "reason": reason},
        )

    def step(self, x: np.ndarray, t: float) -> StepResult:
        """Time ``_step`` on a private copy of ``x``; clip, guard and remember the command."""
        start = time.perf_counter()
        xc = np.array(x, dtype=float, copy=True).reshape(self._nx)
        t = float(t)
        if np.isfinite(xc).all() and math.isfinite(t):
            result = self._step(xc, t)
            u = np.asarray(result.u, dtype=float).reshape(-1)
            if u.size != self.u_prev.size or not np.isfinite(u).all():
                result = self.hold(f"non-finite or misshapen command {u!r} from a finite state")
            else:
                fin = float(u[2]) if self._has_fins else 0.0
                result = StepResult(
                    self.clip(float(u[0]), fin),  # type: ignore[arg-type]
                    result.status,
                    0.0,
                    result.solver_time,
                    result.iterations,
                    result.info,
                )
        else:
            result = self.hold(f"non-finite measurement at t = {t!r}")
        self.u_prev = np.array(result.u, dtype=float)
        elapsed = time.perf_counter() - start
        return StepResult(
            result.u, result.status, elapsed, result.solver_time, result.iterations, result.info
        )

    def _step(self, x: np.ndarray, t: float) -> StepResult:  # pragma: no cover - abstract
        raise NotImplementedError
