"""``heading-lq`` and ``rrd-lq``: LQ heading keeping, and LQ rudder-roll damping.

Both are the discrete LQ state feedback ``delta_c = -K x`` on the lateral model of the rudder
(:meth:`~finroll.controllers.ship4.problem.LateralModel.select`: states
``[v, r, psi, p, phi, delta]``, command ``delta_c``; the fins, if any, held at zero) with

    J = sum  q_r r^2 + q_psi psi^2 + q_p p^2 + q_phi phi^2 + rho r_rudder delta_c^2,

clipped to the rudder limit. ``heading-lq`` weights the heading only (``q_p = q_phi = 0``).
``rrd-lq`` is the classic LQ rudder-roll damping (Fossen 2021; MSS ``exRRD2``): one gain for
both tasks, with the **separation of the heading and roll bands**: the yaw states
``[v, r, psi]`` reach the gain through a low-pass filter (``lowpass``, 0.1 rad/s: the heading
loop ignores the wave-frequency yaw) and the roll states ``[p, phi]`` through a high-pass
filter (``highpass``, 0.05 rad/s: the roll loop ignores a steady heel, e.g. in a turn, and
leaves the low frequencies, where the rudder's right-half-plane zero makes roll reduction
costly, to the heading loop); the rudder angle itself is fed back unfiltered.

With ``wave_estimate = true`` (``rrd-lq`` only; an estimator with a wave model, ``kalman``)
the LQ-optimal feed-forward of the estimated loads over ``horizon`` samples is added: for
``x+ = A x + B u + E d_k`` with known ``d_0 .. d_N-1`` (zero after) the optimal command is
``-K x - (R + B'PB)^-1 B' sum_j (A_cl')^j P E d_j`` with ``A_cl = A - B K`` (dynamic
programming; the unconstrained ``rrd-mpc`` of the same weights without band filters gives
the same command). The feedback part keeps its band filters; the feed-forward is added to it.

The weights are [F21]'s example's (``q_r`` 1000, ``q_psi`` 1, ``q_phi`` 10, ``r_rudder`` 5,
per rad and rad/s) except ``q_p``: 1000 here instead of the example's 10000, which drives the
20-degree rudder into saturation in the narrowband sea (the effort knob ``rho`` multiplies
``r_rudder``: ``finroll tune`` sweeps it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import StepResult
from finroll.controllers.estimate import EstimatedWave
from finroll.controllers.options import Options, options_class
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.common import HighPass, LowPass, dlqr
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["RRDLQ", "RUDDER_STATES", "HeadingLQ", "HeadingLQOptions", "RRDLQOptions"]

#: The states of the rudder's design model.
RUDDER_STATES = ("v", "r", "psi", "p", "phi", "delta")
_BAND = Interval(0.0, 10.0, lo_open=True)


@options_class
class _LQOptions(Options):
    q_psi: float = opt.real(
        1.0, "Weight on the heading error.", unit="1/rad^2", within=Interval(0.0, lo_open=True)
    )
    q_r: float = opt.real(1000.0, "Weight on the yaw rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    r_rudder: float = opt.real(
        5.0, "Weight on the rudder command.", unit="1/rad^2", within=POSITIVE
    )
    rho: float = opt.real(
        1.0, "Multiplies r_rudder: the effort knob (smaller: more rudder).", within=POSITIVE
    )


@options_class
class HeadingLQOptions(_LQOptions):
    """Options of ``heading-lq``."""

    lowpass: float | None = opt.real(
        None,
        "Corner of the low-pass filter on the yaw states; none: no filter.",
        unit="rad/s",
        within=_BAND,
        optional=True,
    )


@options_class
class RRDLQOptions(_LQOptions):
    """Options of ``rrd-lq``."""

    q_p: float = opt.real(1000.0, "Weight on the roll rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_phi: float = opt.real(10.0, "Weight on the roll angle.", unit="1/rad^2", within=NON_NEGATIVE)
    lowpass: float | None = opt.real(
        0.1,
        "Corner of the low-pass filter on the yaw states; none: no filter.",
        unit="rad/s",
        within=_BAND,
        optional=True,
    )
    highpass: float | None = opt.real(
        0.05,
        "Corner of the high-pass filter on the roll states; none: no filter.",
        unit="rad/s",
        within=_BAND,
        optional=True,
    )
    wave_estimate: bool = opt.flag(
        False,
        "Add the LQ feed-forward of the estimator's loads (needs an estimator with a wave "
        "model, e.g. estimator=kalman).",
    )
    horizon: int = opt.integer(
        20,
        "Samples of predicted loads the feed-forward reads.",
        unit="samples",
        within=Interval(1, 200),
    )


class _RudderLQ(ShipControllerBase):
    """The LQ law with the band-separation filters (module docstring)."""

    Options: type[_LQOptions]

    def __init__(self, problem: ShipControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        lat = problem.lateral
        A, B, E = lat.select(RUDDER_STATES, ("delta_c",))
        q_p, q_phi = getattr(o, "q_p", 0.0), getattr(o, "q_phi", 0.0)
        Q = np.diag(np.array([0.0, o.q_r, o.q_psi, q_p, q_phi, 0.0], dtype=float))
        R = np.array([[o.r_rudder * o.rho]])
        self.K, self.P = dlqr(A, B, Q, R)
        self._ff: np.ndarray | None = None
        if getattr(o, "wave_estimate", False):
            self.wave_source = EstimatedWave(n_loads=3)
            gain = -np.linalg.solve(R + B.T @ self.P @ B, B.T)  # (1, n)
            Acl_T, term, rows = (A - B @ self.K).T, self.P @ E, []
            for _ in range(int(getattr(o, "horizon", 20))):  # (A_cl')^j P E, j = 0..N-1
                rows.append((gain @ term)[0])
                term = Acl_T @ term
            self._ff = np.array(rows)  # (N, 3): u_ff = sum_j ff_j . d_j
        self._rows = [lat.index(k) for k in RUDDER_STATES]
        low, high = getattr(o, "lowpass", None), getattr(o, "highpass", None)
        self._low = None if low is None else LowPass(low, problem.Ts, 3)
        self._high = None if high is None else HighPass(high, problem.Ts, 2)
        self._started = False

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """The filters start at rest on the first state they see."""
        super().reset(x0, t0)
        self._started = False

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        dx = self.problem.lateral_state(x)[self._rows]
        yaw, roll = dx[:3], dx[3:5]
        if not self._started:
            for f, v in ((self._low, yaw), (self._high, roll)):
                if f is not None:
                    f.reset(v)
            self._started = True
        fb = dx.copy()
        if self._low is not None:
            fb[:3] = self._low(yaw)
        if self._high is not None:
            fb[3:5] = self._high(roll)
        rudder = -float(self.K[0] @ fb)
        if self._ff is not None and self.wave_source is not None:
            loads = np.asarray(self.wave_source(t, self._ff.shape[0]), dtype=float)
            rudder += float(np.sum(self._ff * loads))
        return StepResult(self.clip(rudder))  # type: ignore[arg-type]


class HeadingLQ(_RudderLQ):
    """LQ heading keeping: the heading and yaw rate weighted, no roll feedback."""

    name = "heading-lq"
    actuators = "none"
    Options = HeadingLQOptions


class RRDLQ(_RudderLQ):
    """LQ rudder-roll damping with the separation of the heading and roll bands."""

    name = "rrd-lq"
    actuators = "rudder"
    Options = RRDLQOptions
