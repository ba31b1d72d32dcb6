"""The truth loop of the container ship: :class:`ShipTruthLoop`, the 4-DOF plant's side of a run.

The same interface as :class:`~finroll.simulation.loop.TruthLoop` (``reset``, ``measure``,
``advance``, ``fail``, ``record``, ``done``, ``time``, ``acted``), which
:func:`~finroll.simulation.harness.simulate` drives: the truth model
(:meth:`~finroll.plant.son_nomoto.model.SonNomotoModel.truth_step`, the rudder's and the fins'
limits applied exactly), the wave loads ``[Y_w, K_w, N_w]`` on the fine grid of RK4 stage
times, and the stop rule. The command is the ship's named vector (:attr:`ShipTruthLoop.inputs`:
``rudder``, ``shaft`` and, with fins, ``fin``; rad, rev/s, rad). The measurement is the true
state without ``[sensors]``; with them, the seeded measurement of
:class:`~finroll.simulation.sensors.ShipSensors` (NaN on the channels not measured).

The stop rule: a non-finite state, a roll past :data:`ROLL_RANGE` (the hull model is a
small-angle fit whose restoring moment is linear in roll: it has no capsize angle, so a run
past its range is *diverged*, not capsized) or a surge speed below :data:`MIN_SPEED` (the
model divides by the speed).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from finroll.controllers.base import Limits
from finroll.plant.son_nomoto.model import TRUTH_SUBSTEPS, SonNomotoModel
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.scenario import ResolvedScenario
from finroll.simulation.outcome import DIVERGED, FAILED, OK
from finroll.simulation.sensors import ShipSensors
from finroll.simulation.ship_result import ShipSimResult
from finroll.simulation.truth import sample_times
from finroll.units import from_deg, to_deg

__all__ = ["MIN_SPEED", "ROLL_RANGE", "ShipTruthLoop", "ship_truth_model"]

#: Largest roll of the model's range [rad] (45 deg; module docstring).
ROLL_RANGE = from_deg(45.0)
#: Smallest surge speed a run continues at [m/s].
MIN_SPEED = 0.5
_FINE = 2 * TRUTH_SUBSTEPS
_MODELS: dict[str, SonNomotoModel] = {}


def ship_truth_model(params: SonNomotoParams) -> SonNomotoModel:
    """The truth model of a ship, built once per parameter set (its truth steps cached)."""
    key = repr(params)
    if key not in _MODELS:
        if len(_MODELS) >= 8:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[key] = SonNomotoModel(params)
    return _MODELS[key]


class _Step:
    """The truth step ``(x, u, tau) -> (x_next, rates)`` through CasADi's zero-copy buffer."""

    def __init__(self, fn: ca.Function) -> None:
        self.args = [np.zeros(fn.numel_in(i)) for i in range(3)]
        self.res = [np.zeros(fn.numel_out(i)) for i in range(2)]
        self._buf, self._trigger = fn.buffer()  # the buffer must outlive the trigger
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))  # type: ignore[call-arg, arg-type]
        for i, r in enumerate(self.res):
            self._buf.set_res(i, memoryview(r))  # type: ignore[call-arg, arg-type]

    def __call__(
        self, x: np.ndarray, u: np.ndarray, tau: np.ndarray, out: np.ndarray
    ) -> np.ndarray:
        """Write the next state into ``out``; return ``[|delta'|, |alpha_m'|]`` largest."""
        self.args[0][:] = x
        self.args[1][:] = u
        self.args[2][:] = tau.ravel()  # rows are stage times: column-major (3, 2 S + 1)
        self._trigger()
        out[:] = self.res[0]
        return self.res[1]


class ShipTruthLoop:
    """The truth side of one run of a container-ship scenario (module docstring).

    Attributes
    ----------
    resolved : ShipResolvedScenario
    inputs : tuple of str
        Names of the command vector's entries.
    nx : int
        Length of the state (and of the measurement).
    x : ndarray, shape (n + 1, nx)
        True states (valid up to index ``k``).
    """

    vector_command = True

    def __init__(self, resolved: ResolvedScenario) -> None:
        self.resolved = rs = resolved
        self.truth: SonNomotoParams = rs.ship_truth  # type: ignore[attr-defined]
        self.problem = rs.problem
        self.Ts, self.n = rs.Ts, rs.n_steps
        self.model = ship_truth_model(self.truth)
        self.names = self.model.state_names
        self.nx = len(self.names)
        self.inputs: tuple[str, ...] = rs.problem.input_names  # type: ignore[attr-defined]
        t_fine = sample_times(self.Ts, self.n)
        self.tau = np.ascontiguousarray(rs.loads(t_fine).T)  # type: ignore[attr-defined]
        self.t = t_fine[::_FINE]
        self._step = _Step(self.model.truth_step(self.Ts, TRUTH_SUBSTEPS))
        self._phi, self._u = self.names.index("phi"), self.names.index("u")
        self._sensors = (
            None if rs.sensors is None else ShipSensors(rs.sensors, self.n, self.Ts, self.names)
        )
        self.reset()

    def reset(self) -> tuple[str, str] | None:
        """Start the run at the scenario's initial state (None: it goes on)."""
        n, m = self.n, len(self.inputs)
        self.x = np.empty((n + 1, self.nx))
        self.x[0] = self.resolved.x0
        self.y = np.empty((n, self.nx))
        self.u, self.rates = np.empty((n, m)), np.empty((n, 2))
        self.k = 0
        if self._sensors is not None:
            self._sensors.reset()
        x0 = self.resolved.x0
        fin0 = float(x0[self.names.index("alpha_m")]) if self.truth.has_fins else 0.0
        self._acted = self.problem.command(float(x0[self.names.index("delta")]), fin0)  # type: ignore[attr-defined]
        self.outcome: str = OK
        self.error: str | None = None
        self.event_time: float | None = None
        stop = self._check(self.x[0], 0.0, 0)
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
    def acted(self) -> np.ndarray:
        """The command vector that acted last (a copy)."""
        return self._acted.copy()

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """The measurement of the current sample and the true state (call once per sample).

        Without ``[sensors]`` both are the true state; with them the measurement is the
        sensors' (over the state vector, NaN where a channel is not measured).
        """
        y = self.y[self.k]
        if self._sensors is None:
            y[:] = self.x[self.k]
            return y, y
        y[:] = self._sensors.measure(self.k, self.x[self.k])
        return y, self.x[self.k]

    def advance(self, command: ArrayLike, compute_time: float = 0.0) -> tuple[str, str] | None:
        """Simulate the current sample under ``command`` (a vector over :attr:`inputs`)."""
        k = self.k
        u = self.u[k]
        u[:] = command
        tau = self.tau[_FINE * k : _FINE * (k + 1) + 1]
        self.rates[k] = self._step(self.x[k], u, tau, self.x[k + 1])
        self._acted = u.copy()
        t_next = float(self.t[k + 1])
        stop = self._check(self.x[k + 1], t_next, k)
        if stop is not None:
            (self.outcome, self.error), self.event_time = stop, t_next
            if not np.isfinite(self.x[k + 1]).all():
                return stop
        self.k = k + 1
        return stop

    def _check(self, x: np.ndarray, t: float, k: int) -> tuple[str, str] | None:
        where = f"at t = {t:g} s (end of step {k})"
        if not np.isfinite(x).all():
            return DIVERGED, f"diverged {where}: the truth state became non-finite"
        phi, u = float(x[self._phi]), float(x[self._u])
        if abs(phi) > ROLL_RANGE:
            return DIVERGED, (
                f"diverged {where}: |roll| = {to_deg(abs(phi)):.1f} deg passed "
                f"{to_deg(ROLL_RANGE):g} deg, the range of the container-ship model (a "
                "small-angle fit with a restoring moment linear in roll: no capsize angle)"
            )
        if u < MIN_SPEED:
            return DIVERGED, f"diverged {where}: the surge speed fell to {u:.3g} m/s"
        return None

    def fail(self, error: str, t: float) -> None:
        """End the run as ``failed`` at ``t`` [s]."""
        self.outcome, self.error, self.event_time = FAILED, error, t

    def record(self, controller: str, **driver: Any) -> ShipSimResult:
        """The run so far as a :class:`ShipSimResult` (``driver``: the harness's arrays, as
        :meth:`TruthLoop.record <finroll.simulation.loop.TruthLoop.record>`, plus
        ``actuators``)."""
        rs, k, tr = self.resolved, self.k, self.truth
        xs = self.x[: k + 1].copy()
        actuators = str(driver.pop("actuators", "none"))
        measured = np.asarray(driver.pop("x_measured"))[:k].copy()
        steps: dict[str, Any] = {
            key: value[:k].copy() if isinstance(value, np.ndarray) else value
            for key, value in driver.items()
        }
        if isinstance(steps.get("info"), list):
            steps["info"] = steps["info"][:k]
        roll = self._roll_view(xs)
        loads = self.tau[::_FINE][: k + 1].copy()
        return ShipSimResult(
            scenario=rs.name,
            controller=controller,
            t=self.t[: k + 1].copy(),
            x=roll,
            x_measured=self._roll_view(measured),
            u=self.u[:k].copy(),
            inputs=self.inputs,
            alpha_e=self._alpha_e(xs),
            tau_d=loads[:, 1].copy(),
            fin_moment=self._fin_moment(xs),
            fin_rate_max=self.rates[:k, 1].copy(),
            error=self.error,
            Ts=self.Ts,
            transient=rs.transient,
            limits=Limits(tr.fin_alpha_sat, tr.fin_slew, tr.alpha_stall),
            meta={"scenario": rs.to_dict(), "rpm": rs.rpm},  # type: ignore[attr-defined]
            outcome=self.outcome,
            event_time=self.event_time,
            truth=tr,  # type: ignore[arg-type]  # the ship's (ShipSimResult.to_dict)
            y=self._roll_view(self.y[:k]),
            command_delay=np.zeros(k),
            states=xs,
            states_measured=measured,
            state_names=self.names,
            rudder_rate_max=self.rates[:k, 0].copy(),
            loads=loads,
            speed0=float(self.problem.speed),  # type: ignore[attr-defined]
            heading_ref=float(self.problem.heading),  # type: ignore[attr-defined]
            rudder_max=tr.rudder_max,
            rudder_rate_max_limit=tr.rudder_rate_max,
            has_fins=tr.has_fins,
            actuators=actuators,
            **steps,
        )

    def _roll_view(self, xs: np.ndarray) -> np.ndarray:
        names = self.names
        out = np.zeros((xs.shape[0], 3))
        out[:, 0], out[:, 1] = xs[:, names.index("phi")], xs[:, names.index("p")]
        if self.truth.has_fins:
            out[:, 2] = xs[:, names.index("alpha_m")]
        return out

    def _alpha_e(self, xs: np.ndarray) -> np.ndarray:
        if not self.truth.has_fins:
            return np.zeros(xs.shape[0])
        names, tr = self.names, self.truth
        u, p = xs[:, names.index("u")], xs[:, names.index("p")]
        return xs[:, names.index("alpha_m")] - np.arctan(tr.fin_lever * p / u)

    def _fin_moment(self, xs: np.ndarray) -> np.ndarray:
        if not self.truth.has_fins:
            return np.zeros(xs.shape[0])
        from finroll.plant.lift import lift_coefficient

        tr = self.truth
        u = xs[:, self.names.index("u")]
        cl = lift_coefficient(self._alpha_e(xs), tr.lift_slope, tr.alpha_stall)
        return np.asarray(tr.fin_moment_scale(u) * cl, dtype=float)
