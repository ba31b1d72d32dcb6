"""The truth loop: one run's plant side, driven one sample at a time, and its record.

:class:`TruthLoop` owns everything of a run that is not the estimator, the controller or their
timing: the truth model and its stop rule, the waves on the fine grid of RK4 stage times, the
command path to the fin (``[controller] command_delay``), the sensors (``[sensors]``) and the
older ``[noise]``. :func:`~finroll.simulation.harness.simulate` drives it with an estimator and
a controller, and :class:`finroll.gym.FinRollEnv` drives the same loop with a policy, so the
environment an RL user trains in is the plant finroll compares on, sensors, noise and delay
included.

One sample k::

    y, x_seen = loop.measure()        # y_k, and x_k plus the [noise] (what `ideal` reads)
    ...                               # estimator and controller: command u_k, in `wall` s
    stop = loop.advance(u_k, wall)    # the truth over [t_k, t_k+1]; None while it goes on

The command is a vector over the plant's named inputs (:attr:`TruthLoop.inputs`; the fin
only, for now): a float is taken as the fin. :meth:`TruthLoop.record` turns the samples so far
into a :class:`~finroll.simulation.result.SimResult`, with the arrays of the driver's side
(estimates, timing, statuses) passed in.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from finroll.controllers.base import Limits
from finroll.plant.model import TRUTH_SUBSTEPS
from finroll.scenario import ResolvedScenario
from finroll.simulation.delay import CommandPath
from finroll.simulation.outcome import FAILED, OK
from finroll.simulation.result import SimResult
from finroll.simulation.sensors import Sensors
from finroll.simulation.truth import TruthStep, sample_times, stop_rule, truth_model, wave_grid

__all__ = ["INPUTS", "TruthLoop", "truth_loop"]

#: The named inputs of the plant's command vector (a rudder and a shaft will join the fin).
INPUTS = ("fin",)
_FINE = 2 * TRUTH_SUBSTEPS


class TruthLoop:
    """The truth side of one run of ``resolved`` (see the module docstring).

    Attributes
    ----------
    resolved : ResolvedScenario
    inputs : tuple of str
        Names of the command vector's entries.
    k : int
        Samples simulated so far.
    outcome, error, event_time : str, str or None, float or None
        How the run stands: "ok" while it goes on; else the stop and when [s].
    x : ndarray, shape (n + 1, 3)
        True states ``[phi, p, alpha_m]`` [rad, rad/s, rad] (valid up to index ``k``).
    """

    inputs = INPUTS
    #: Length of the state and the measurement; the command is the fin's float.
    nx = 3
    vector_command = False

    def __init__(self, resolved: ResolvedScenario) -> None:
        self.resolved = rs = resolved
        self.truth = rs.truth
        self.Ts, self.n = rs.Ts, rs.n_steps
        self.model = truth_model(self.truth)
        self.rule = stop_rule(self.truth, self.Ts)
        self.tau = wave_grid(rs.sea, self.truth, self.Ts, self.n)
        self.t = sample_times(self.Ts, self.n)[::_FINE]
        self._step = TruthStep(self.model.truth_step(self.Ts, TRUTH_SUBSTEPS))
        self._noise = rs.measurement_noise()
        self._sensors = None if rs.sensors is None else Sensors(rs.sensors, self.n, self.Ts)
        self.reset()

    def reset(self) -> tuple[str, str] | None:
        """Start the run at the scenario's initial state; the stop if it starts past the
        capsize angle, else None."""
        n, m = self.n, len(self.inputs)
        self.x = np.empty((n + 1, 3))
        self.x[0] = self.resolved.x0
        self.x_seen, self.y = np.empty((n, 3)), np.empty((n, 3))
        self.u, self.rate, self.delay = np.empty((n, m)), np.empty(n), np.empty(n)
        self.k = 0
        u0 = float(self.resolved.x0[2]) / self.truth.K_dc  # the command that holds fin0
        self.path = CommandPath(self.resolved.command_delay, self.truth, self.Ts, self._step, u0)
        if self._sensors is not None:
            self._sensors.reset()
        self.outcome: str = OK
        self.error: str | None = None
        self.event_time: float | None = None
        stop = self.rule.check(self.x[0], 0.0, 0)
        if stop is not None:
            (self.outcome, self.error), self.event_time = stop, 0.0
        return stop

    @property
    def done(self) -> bool:
        """True when the run stopped or reached its end."""
        return self.outcome != OK or self.k >= self.n

    @property
    def time(self) -> float:
        """The time of the current sample ``t_k`` [s]."""
        return float(self.t[self.k])

    @property
    def acted(self) -> float:
        """The fin command that acted last [rad]: what an estimator is told was applied."""
        return self.path.acted

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """The measurement of the current sample (call once per sample, before advancing).

        Returns
        -------
        y : ndarray, shape (3,)
            ``[phi_m, p_m, alpha_m_m]`` of the ``[sensors]`` (NaN for an absent fin channel);
            without them the true state plus the ``[noise]``.
        x_seen : ndarray, shape (3,)
            The true state plus the ``[noise]`` (the ``ideal`` estimator's input).
        """
        k = self.k
        x_seen = self.x_seen[k]
        np.add(self.x[k], self._noise[k], out=x_seen)
        y = self.y[k]
        y[:] = x_seen if self._sensors is None else self._sensors.measure(k, self.x[k])
        return y, x_seen

    def advance(self, command: ArrayLike, compute_time: float = 0.0) -> tuple[str, str] | None:
        """Simulate the current sample under ``command``, computed in ``compute_time`` [s].

        ``command`` is a vector over :attr:`inputs` (a float: the fin) [rad], finite and
        within the fin limit (the actuator saturates it exactly otherwise). Returns None while
        the run goes on, else ``(outcome, message)``; a non-finite truth state is not kept.
        """
        k = self.k
        u = self.u[k]
        u[:] = command
        tau = self.tau[_FINE * k : _FINE * (k + 1) + 1]
        self.rate[k], self.delay[k] = self.path.advance(
            self.x[k], float(u[0]), compute_time, tau, self.x[k + 1]
        )
        t_next = float(self.t[k + 1])
        stop = self.rule.check(self.x[k + 1], t_next, k)
        if stop is not None:
            (self.outcome, self.error), self.event_time = stop, t_next
            if not np.isfinite(self.x[k + 1]).all():
                return stop  # keep only finite samples
        self.k = k + 1
        return stop

    def fail(self, error: str, t: float) -> None:
        """End the run as ``failed`` at ``t`` [s] (the driver's side raised or misbehaved)."""
        self.outcome, self.error, self.event_time = FAILED, error, t

    def record(self, controller: str, **driver: Any) -> SimResult:
        """The run so far as a :class:`SimResult` of ``controller``.

        ``driver`` holds the driver's per-step arrays, each cut to the ``k`` steps
        simulated here: ``x_measured``, ``wall_time``, ``controller_wall_time``,
        ``solver_time``, ``iterations``, ``status``, ``info``, ``d_estimated``,
        ``estimator_wall_time``, and ``estimator`` (its name).
        """
        rs, k = self.resolved, self.k
        xs = self.x[: k + 1].copy()
        u = self.u[:k, 0].copy() if len(self.inputs) == 1 else self.u[:k].copy()
        steps = {key: _first(value, k) for key, value in driver.items()}
        return SimResult(
            scenario=rs.name,
            controller=controller,
            t=self.t[: k + 1].copy(),
            x=xs,
            u=u,
            inputs=self.inputs,
            alpha_e=self.model.alpha_e_of(xs),
            tau_d=self.tau[::_FINE][: k + 1].copy(),
            fin_moment=self.model.fin_moment_of(xs),
            fin_rate_max=self.rate[:k].copy(),
            error=self.error,
            Ts=self.Ts,
            transient=rs.transient,
            limits=Limits(self.truth.alpha_sat, self.truth.slew, self.truth.alpha_stall),
            meta={"scenario": rs.to_dict()},
            outcome=self.outcome,
            event_time=self.event_time,
            truth=self.truth,
            y=self.y[:k].copy(),
            command_delay=self.delay[:k].copy(),
            **steps,
        )


def _first(value: Any, k: int) -> Any:
    """The first ``k`` steps of a driver's array (a copy) or list; anything else as it is."""
    if isinstance(value, np.ndarray):
        return value[:k].copy()
    if isinstance(value, list):
        return value[:k]
    return value


def truth_loop(resolved: ResolvedScenario) -> Any:
    """The truth loop of ``resolved``'s plant family: :class:`TruthLoop` for the 1-DOF plant,
    :class:`~finroll.simulation.ship_loop.ShipTruthLoop` for the container ship (the same
    interface; ``nx`` and ``vector_command`` say how large its state and command are)."""
    if resolved.family == "ship4":
        from finroll.simulation.ship_loop import ShipTruthLoop

        return ShipTruthLoop(resolved)
    return TruthLoop(resolved)
