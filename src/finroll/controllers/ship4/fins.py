"""``fins-lq``: fins against the roll, a heading autopilot on the rudder.

The division of labour of a ship with fin stabilisers: the rudder keeps the heading with the
heading autopilot of ``heading-pid`` (the PID on the Nomoto model, with its wave filter:
:class:`~finroll.controllers.ship4.common.HeadingLaw`), and the fins damp the roll with the
discrete LQ gain of the fin's subsystem ``[v, r, p, phi, alpha_m]`` (command ``alpha_c``; the
rudder is the autopilot's, outside the design; the heading feeds nothing back)

    J = sum  q_p p^2 + q_phi phi^2 + rho r_fin alpha_c^2,

clipped to the fin limit. The roll weights are ``rrd-lq``'s (``q_p`` 1000, ``q_phi`` 10);
``r_fin`` (5 per rad^2, as the rudder's) with the knob ``rho`` sets the fin effort.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import StepResult
from finroll.controllers.options import Options, options_class
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.common import HeadingLaw, LowPass, dlqr, nomoto, pid_gains
from finroll.controllers.ship4.problem import ShipControlProblem, wrap_angle
from finroll.errors import ParameterError
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["FIN_STATES", "FinsLQ", "FinsLQOptions"]

#: The states of the fins' design model.
FIN_STATES = ("v", "r", "p", "phi", "alpha_m")


@options_class
class FinsLQOptions(Options):
    """Options of ``fins-lq``."""

    q_p: float = opt.real(1000.0, "Weight on the roll rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_phi: float = opt.real(10.0, "Weight on the roll angle.", unit="1/rad^2", within=NON_NEGATIVE)
    r_fin: float = opt.real(5.0, "Weight on the fin command.", unit="1/rad^2", within=POSITIVE)
    rho: float = opt.real(
        1.0, "Multiplies r_fin: the effort knob (smaller: more fin).", within=POSITIVE
    )
    omega: float = opt.real(
        0.05,
        "Natural frequency of the heading loop (the rudder's autopilot).",
        unit="rad/s",
        within=Interval(0.0, 1.0, lo_open=True),
    )
    zeta: float = opt.real(1.0, "Damping ratio of the heading loop.", within=Interval(0.2, 5.0))
    lowpass: float | None = opt.real(
        0.1,
        "Corner of the autopilot's wave filter; none: off.",
        unit="rad/s",
        within=Interval(0.0, 10.0, lo_open=True),
        optional=True,
    )


class FinsLQ(ShipControllerBase):
    """Fins against the roll, the heading autopilot on the rudder (module docstring).

    Attributes
    ----------
    K : ndarray, shape (1, 5)
        The fin gain on ``[v, r, p, phi, alpha_m]``.
    gains : (float, float, float)
        The autopilot's ``Kp``, ``Kd``, ``Ki``.
    """

    name = "fins-lq"
    actuators = "fins"
    Options = FinsLQOptions

    def __init__(self, problem: ShipControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        if not problem.params.has_fins:
            raise ParameterError(
                "plant", problem.params.name, "a ship with fins (preset son-nomoto-fins)"
            )
        super().__init__(problem)
        lat = problem.lateral
        A, B, _ = lat.select(FIN_STATES, ("alpha_c",))
        Q = np.diag(np.array([0.0, 0.0, o.q_p, o.q_phi, 0.0]))
        self.K, _ = dlqr(A, B, Q, np.array([[o.r_fin * o.rho]]))
        self._rows = [lat.index(k) for k in FIN_STATES]
        self.gains = pid_gains(*nomoto(problem), o.omega, o.zeta)
        self.law = HeadingLaw(self.gains, problem.Ts, problem.limits.rudder_max)
        model = problem.model
        self._psi, self._r = model.index("psi"), model.index("r")
        self._filter = None if o.lowpass is None else LowPass(o.lowpass, problem.Ts, 2)
        self._started = False

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the autopilot's integral and filter."""
        super().reset(x0, t0)
        self.law.reset()
        self._started = False

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        er = np.array([wrap_angle(float(x[self._psi]) - self.problem.heading), x[self._r]])
        if self._filter is not None:
            if not self._started:
                self._filter.reset(er)
                self._started = True
            er = self._filter(er)
        rudder = self.law(float(er[0]), float(er[1]))
        fin = -float(self.K[0] @ self.problem.lateral_state(x)[self._rows])
        return StepResult(self.clip(rudder, fin))  # type: ignore[arg-type]
