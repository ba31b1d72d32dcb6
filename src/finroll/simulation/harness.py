"""Closed loop: a controller at ``Ts`` with zero-order hold, the truth plant in between.

A run is built from a :class:`~finroll.scenario.ResolvedScenario` (a scenario, name or path
is resolved once here): its truth plant, sea, initial state, noise and sampling. The
controller must sample at the scenario's ``Ts`` (:func:`check_sample_time`). Between samples
the truth plant ``RollModel(truth).truth_step(Ts)`` integrates with 20 RK4 substeps (finer than
any controller model, which uses 8) and applies the actuator's magnitude and slew limits
exactly. Its wave input is the wave moment at the 41 RK4 stage times inside the sample, taken
from one vectorised evaluation of the sea on the whole fine grid per scenario (cached), so
every controller sees the identical waves: the sea is a pure function of the scenario and its
seed.

The harness times each ``step`` itself with ``time.perf_counter`` (authoritative for deadline
misses) and keeps the controller's own timing too. A run ends early, keeping what was
simulated, with an ``outcome`` (:mod:`finroll.simulation.outcome`) and the reason in ``error``:
``failed`` when the controller raised (any exception, ``SystemExit`` included; only
``KeyboardInterrupt`` stops the caller) or returned a non-finite command; ``capsized`` when the
roll passed the truth plant's GZ vanishing angle; ``diverged`` when the state became
non-finite or the truth integrator is unstable for the plant. Before anything is allocated,
the run's memory is checked against a limit (:mod:`finroll.simulation.run_size`). The record of a
run is
a :class:`~finroll.simulation.result.SimResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from finroll.controllers.base import Controller, Limits, Status
from finroll.errors import ScenarioError
from finroll.estimation.base import Estimator
from finroll.estimation.registry import make_estimator
from finroll.plant.model import TRUTH_SUBSTEPS
from finroll.scenario import ResolvedScenario, Scenario, resolve_scenario
from finroll.simulation.delay import CommandPath
from finroll.simulation.outcome import FAILED, OK
from finroll.simulation.result import SimResult
from finroll.simulation.run_size import DEFAULT_MEMORY_LIMIT_GB, check_run_size
from finroll.simulation.sensors import Sensors
from finroll.simulation.truth import TruthStep, sample_times, stop_rule, truth_model, wave_grid

__all__ = ["SimResult", "check_sample_time", "check_wave_source", "simulate"]

#: Relative tolerance on a controller's ``Ts`` against the scenario's (rounding, not design).
_TS_RTOL = 1e-9


def _name(controller: Any) -> str:
    return str(getattr(controller, "name", type(controller).__name__))


def check_sample_time(controller: Any, Ts: float, scenario: str = "the scenario") -> None:
    """Refuse a controller whose sample time ``controller.Ts`` is not the scenario's ``Ts``.

    Raises
    ------
    ScenarioError
        One line naming both values, or saying that the controller has no ``Ts`` [s] (the
        :class:`~finroll.controllers.base.Controller` protocol requires one).
    """
    name = _name(controller)
    own = getattr(controller, "Ts", None)
    if isinstance(own, bool) or not isinstance(own, int | float | np.integer | np.floating):
        raise ScenarioError(
            f"controller {name!r} has no sample time: the Controller protocol needs an attribute "
            f"Ts [s] (ControllerBase takes it from its problem), got {own!r}"
        )
    if not math.isclose(float(own), Ts, rel_tol=_TS_RTOL):
        raise ScenarioError(
            f"controller {name!r} samples at Ts = {float(own):.12g} s but {scenario} at "
            f"Ts_s = {Ts:.12g} s: build the controller from the scenario's problem"
        )


def _raised(exc: BaseException, where: str) -> str:
    return f"{type(exc).__name__} {where}: {exc}"


def simulate(
    controller: Controller,
    scenario: ResolvedScenario | Scenario | str | Path,
    *,
    estimator: Estimator | str | None = None,
    progress: Callable[[int, int], Any] | None = None,
    memory_limit_gb: float = DEFAULT_MEMORY_LIMIT_GB,
) -> SimResult:
    """Run ``controller`` on ``scenario`` in closed loop.

    Parameters
    ----------
    controller : Controller
        Reset with ``reset(x0, 0.0)``, then per sample handed the estimate with
        ``observe(estimate)`` when it has that method, and ``step(estimate.x, t)``; its
        ``Ts`` must be the scenario's.
    scenario : ResolvedScenario, Scenario, str or Path
        A resolved scenario (:meth:`Scenario.resolve`, what a comparison shares between its
        runs), a scenario, or a name or path for :func:`~finroll.scenario.load_scenario`.
    estimator : Estimator, str or None
        Between the sensors and the controller (:mod:`finroll.estimation`): an estimator
        (reset here), a registered name (built with the scenario's ``[estimator]`` options),
        or None for the scenario's own (``ideal`` unless it says otherwise).
    progress : callable, optional
        ``progress(done_steps, total_steps)``, called about 100 times per run at most.
    memory_limit_gb : float [GB]
        Refuse a run that would need more memory
        (:func:`~finroll.simulation.run_size.check_run_size`).

    Returns
    -------
    SimResult
        Always returned for a run that started; unless its ``outcome`` is "ok" the arrays end
        at the last finite sample and ``error`` and ``event_time`` say what happened when.

    Raises
    ------
    RunTooLargeError
        Before anything runs, when the run needs more than ``memory_limit_gb``.
    ScenarioError
        Before anything runs, when the controller's ``Ts`` is not the scenario's (or missing),
        or when it predicts with the estimated wave and the estimator has no wave model.
    KeyboardInterrupt
        Passed on from the controller; every other exception of the controller ends the run.
    """
    rs = resolve_scenario(scenario)
    check_run_size(rs.duration, rs.Ts, 1, memory_limit_gb)
    check_sample_time(controller, rs.Ts, f"scenario {rs.name!r}")
    if estimator is None or isinstance(estimator, str):
        estimator = make_estimator(rs, estimator)
    check_wave_source(controller, estimator)
    truth = rs.truth
    model = truth_model(truth)
    rule = stop_rule(truth, rs.Ts)
    Ts, n, fine = rs.Ts, rs.n_steps, 2 * TRUTH_SUBSTEPS
    tau_grid = wave_grid(rs.sea, truth, Ts, n)
    t = sample_times(Ts, n)[::fine]
    step = TruthStep(model.truth_step(Ts, TRUTH_SUBSTEPS))
    path = CommandPath(rs.command_delay, truth, Ts, step, float(rs.x0[2]) / truth.K_dc)
    sensors = None if rs.sensors is None else Sensors(rs.sensors, n, Ts)
    observe = getattr(controller, "observe", None)

    x = np.empty((n + 1, 3))
    x[0] = rs.x0
    x_meas, u = np.empty((n, 3)), np.empty(n)
    rate, wall, cwall = np.empty(n), np.empty(n), np.empty(n)
    ys, d_hat, ewall, delays = np.empty((n, 3)), np.empty(n), np.empty(n), np.empty(n)
    solver, iters = np.full(n, np.nan), np.full(n, np.nan)
    status: list[str] = []
    info: list[dict[str, Any]] = []
    noise = rs.measurement_noise()

    name = _name(controller)
    outcome, error, event = OK, None, None
    done = 0
    stride = max(1, math.ceil(n / 100))
    perf = time.perf_counter
    stop = rule.check(x[0], 0.0, 0)  # an initial roll past the capsize angle
    if stop is not None:
        (outcome, error), event = stop, 0.0
    else:
        try:
            estimator.reset(rs.x0.copy(), 0.0)
            controller.reset(rs.x0.copy(), 0.0)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # SystemExit too: it ends this run only
            outcome, error, event = FAILED, _raised(exc, "in reset"), 0.0
    for k in range(n if error is None else 0):
        xm = x_meas[k]
        np.add(x[k], noise[k], out=xm)  # the state of older scenarios' [noise]
        tk = float(t[k])
        y = ys[k]
        y[:] = xm if sensors is None else sensors.measure(k, x[k])
        start = perf()
        try:
            if estimator.needs_truth:
                est = estimator.update(y.copy(), path.acted, tk, truth=xm.copy())
            else:
                est = estimator.update(y.copy(), path.acted, tk)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            outcome, error, event = FAILED, _raised(exc, f"in the estimator at t = {tk:g} s"), tk
            break
        ewall[k] = perf() - start
        xm[:], d_hat[k] = est.x, est.d
        start = perf()
        try:
            if observe is not None:
                observe(est)
            res = controller.step(xm.copy(), tk)
            wall[k] = perf() - start
            uk = float(res.u)
            st = res.status.value if isinstance(res.status, Status) else str(res.status)
            cwall[k] = res.wall_time
            solver_k, iters_k, info_k = res.solver_time, res.iterations, dict(res.info)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            outcome, error, event = FAILED, _raised(exc, f"at step {k} (t = {tk:g} s)"), tk
            break
        if not math.isfinite(uk):
            error = f"non-finite command u = {res.u!r} at step {k} (t = {tk:g} s)"
            outcome, event = FAILED, tk
            break
        u[k] = uk
        solver[k] = math.nan if solver_k is None else solver_k
        iters[k] = math.nan if iters_k is None else iters_k
        tau_k = tau_grid[fine * k : fine * (k + 1) + 1]
        rate[k], delays[k] = path.advance(x[k], uk, ewall[k] + wall[k], tau_k, x[k + 1])
        stop = rule.check(x[k + 1], float(t[k + 1]), k)
        if stop is not None:
            (outcome, error), event = stop, float(t[k + 1])
            if not np.isfinite(x[k + 1]).all():
                break  # keep only finite samples
        status.append(st)
        info.append(info_k)
        done = k + 1
        if stop is not None:
            break
        if progress is not None and (done % stride == 0 or done == n):
            progress(done, n)
    if progress is not None and done < n:
        progress(done, n)

    xs = x[: done + 1].copy()
    return SimResult(
        scenario=rs.name,
        controller=name,
        t=t[: done + 1].copy(),
        x=xs,
        x_measured=x_meas[:done].copy(),
        u=u[:done].copy(),
        alpha_e=model.alpha_e_of(xs),
        tau_d=tau_grid[::fine][: done + 1].copy(),
        fin_moment=model.fin_moment_of(xs),
        fin_rate_max=rate[:done].copy(),
        wall_time=wall[:done].copy(),
        controller_wall_time=cwall[:done].copy(),
        solver_time=solver[:done].copy(),
        iterations=iters[:done].copy(),
        status=np.array(status, dtype=str),
        info=info,
        error=error,
        Ts=Ts,
        transient=rs.transient,
        limits=Limits(truth.alpha_sat, truth.slew, truth.alpha_stall),
        meta={"scenario": rs.to_dict()},
        outcome=outcome,
        event_time=event,
        truth=truth,
        estimator=str(estimator.name),
        y=ys[:done].copy(),
        d_estimated=d_hat[:done].copy(),
        estimator_wall_time=ewall[:done].copy(),
        command_delay=delays[:done].copy(),
    )


def check_wave_source(controller: Any, estimator: Estimator) -> None:
    """Refuse a controller that predicts with the estimated wave when there is none.

    Raises
    ------
    ScenarioError
        One line naming the controller and the estimator.
    """
    if getattr(controller, "wave_source", None) is not None and not estimator.has_wave:
        raise ScenarioError(
            f"controller {_name(controller)!r} predicts with the estimated wave "
            f"(wave_estimate = true) but estimator {estimator.name!r} has no wave model: use "
            "--estimator kalman or ekf (with estimator.wave_model other than 'none')"
        )
