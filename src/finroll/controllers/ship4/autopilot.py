"""``heading-pid``: the heading autopilot alone, the reference of the container ship's runs.

The rudder keeps the heading with the PID law placed on the ship's first-order Nomoto model
(:func:`~finroll.controllers.ship4.common.nomoto`, :func:`~.common.pid_gains`): closed-loop
natural frequency ``omega`` (0.05 rad/s, a period of 126 s: a quarter of the roll frequency
0.218 rad/s, so that the heading loop leaves the roll band alone) and damping ``zeta`` (1);
the fins (if any) are held at zero. No roll feedback: the roll reductions of the other
controllers are measured against this run, the convention of rudder-roll damping studies
(the ship with its course-keeping autopilot).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import StepResult
from finroll.controllers.options import Options, options_class
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.common import HeadingLaw, LowPass, nomoto, pid_gains
from finroll.controllers.ship4.problem import ShipControlProblem, wrap_angle
from finroll.validate import Interval

__all__ = ["HeadingPID", "HeadingPIDOptions"]


@options_class
class HeadingPIDOptions(Options):
    """Options of ``heading-pid``."""

    omega: float = opt.real(
        0.05,
        "Natural frequency of the heading loop.",
        unit="rad/s",
        within=Interval(0.0, 1.0, lo_open=True),
    )
    zeta: float = opt.real(1.0, "Damping ratio of the heading loop.", within=Interval(0.2, 5.0))
    lowpass: float | None = opt.real(
        0.1,
        "Corner of the wave filter (low-pass) on the heading error and yaw rate; none: off.",
        unit="rad/s",
        within=Interval(0.0, 10.0, lo_open=True),
        optional=True,
    )


class HeadingPID(ShipControllerBase):
    """The heading autopilot alone (module docstring).

    Attributes
    ----------
    gains : (float, float, float)
        ``Kp`` [rad/rad], ``Kd`` [rad/(rad/s)], ``Ki`` [rad/(rad s)].
    nomoto : (float, float)
        The Nomoto ``K`` [1/s] and ``T`` [s] they are placed on.
    """

    name = "heading-pid"
    actuators = "none"
    Options = HeadingPIDOptions

    def __init__(self, problem: ShipControlProblem, **options: Any) -> None:
        self.options = self.Options.parse(self.name, options)
        super().__init__(problem)
        self.nomoto = nomoto(problem)
        self.gains = pid_gains(*self.nomoto, self.options.omega, self.options.zeta)
        self.law = HeadingLaw(self.gains, problem.Ts, problem.limits.rudder_max)
        model = problem.model
        self._psi, self._r = model.index("psi"), model.index("r")
        low = self.options.lowpass
        self._filter = None if low is None else LowPass(low, problem.Ts, 2)
        self._started = False

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the integral; the filter starts at rest on the first state it sees."""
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
        return StepResult(self.clip(rudder))  # type: ignore[arg-type]
