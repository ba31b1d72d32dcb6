"""Closed loop: the estimator and a controller at ``Ts`` with zero-order hold, on the truth loop.

A run is built from a :class:`~finroll.scenario.ResolvedScenario` (a scenario, name or path
is resolved once here). :func:`simulate` keeps what is the controller's side of a run: the
estimator (:mod:`finroll.estimation`), the controller, their timing and their failures. The
plant's side is the :class:`~finroll.simulation.loop.TruthLoop` (the truth model and stop
rule, the waves, the command path, the sensors and the noise), which the Gymnasium
environment drives too. The controller must sample at the scenario's ``Ts``
(:func:`check_sample_time`).

The harness times each ``step`` itself with ``time.perf_counter`` (authoritative for deadline
misses and for ``command_delay = "measured"``) and keeps the controller's own timing too. A
run ends early, keeping what was simulated, with an ``outcome``
(:mod:`finroll.simulation.outcome`) and the reason in ``error``: ``failed`` when the
estimator or the controller raised (any exception, ``SystemExit`` included; only
``KeyboardInterrupt`` stops the caller) or the controller returned a non-finite command;
``capsized`` when the roll passed the truth plant's GZ vanishing angle; ``diverged`` when the
state became non-finite or the truth integrator is unstable for the plant. Before anything is
allocated, the run's memory is checked against a limit (:mod:`finroll.simulation.run_size`).
The record of a run is a :class:`~finroll.simulation.result.SimResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from finroll.controllers.base import Controller, Status
from finroll.errors import ScenarioError
from finroll.estimation.base import Estimator
from finroll.estimation.registry import make_estimator
from finroll.scenario import ResolvedScenario, Scenario, resolve_scenario
from finroll.simulation.loop import truth_loop
from finroll.simulation.outcome import OK
from finroll.simulation.result import SimResult
from finroll.simulation.run_size import DEFAULT_MEMORY_LIMIT_GB, check_run_size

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
    loop = truth_loop(rs)
    n, vector = loop.n, loop.vector_command
    observe = getattr(controller, "observe", None)
    x_est, d_hat = np.empty((n, loop.nx)), np.empty(n)
    wall, cwall, ewall = np.empty(n), np.empty(n), np.empty(n)
    solver, iters = np.full(n, np.nan), np.full(n, np.nan)
    status: list[str] = []
    info: list[dict[str, Any]] = []
    stride = max(1, math.ceil(n / 100))
    perf = time.perf_counter
    if loop.outcome == OK:  # not past the capsize angle at the start
        try:
            estimator.reset(rs.x0.copy(), 0.0)
            controller.reset(rs.x0.copy(), 0.0)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # SystemExit too: it ends this run only
            loop.fail(_raised(exc, "in reset"), 0.0)
    while not loop.done:
        k, tk = loop.k, loop.time
        y, x_seen = loop.measure()
        start = perf()
        try:
            if estimator.needs_truth:
                est = estimator.update(y.copy(), loop.acted, tk, truth=x_seen.copy())
            else:
                est = estimator.update(y.copy(), loop.acted, tk)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            loop.fail(_raised(exc, f"in the estimator at t = {tk:g} s"), tk)
            break
        ewall[k] = perf() - start
        xm = x_est[k]
        xm[:], d_hat[k] = est.x, est.d
        start = perf()
        try:
            if observe is not None:
                observe(est)
            res = controller.step(xm.copy(), tk)
            wall[k] = perf() - start
            uk = _command(res.u, len(loop.inputs)) if vector else float(res.u)
            st = res.status.value if isinstance(res.status, Status) else str(res.status)
            cwall[k] = res.wall_time
            solver_k, iters_k, info_k = res.solver_time, res.iterations, dict(res.info)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            loop.fail(_raised(exc, f"at step {k} (t = {tk:g} s)"), tk)
            break
        if not (np.isfinite(uk).all() if vector else math.isfinite(uk)):
            loop.fail(f"non-finite command u = {res.u!r} at step {k} (t = {tk:g} s)", tk)
            break
        solver[k] = math.nan if solver_k is None else solver_k
        iters[k] = math.nan if iters_k is None else iters_k
        loop.advance(uk, ewall[k] + wall[k])
        if loop.k == k:  # the truth state became non-finite: the step is not kept
            break
        status.append(st)
        info.append(info_k)
        if loop.outcome != OK:
            break
        if progress is not None and (loop.k % stride == 0 or loop.k == n):
            progress(loop.k, n)
    if progress is not None and loop.k < n:
        progress(loop.k, n)
    ship = {"actuators": getattr(controller, "actuators", "none")} if vector else {}
    return loop.record(
        _name(controller),
        x_measured=x_est,
        wall_time=wall,
        controller_wall_time=cwall,
        solver_time=solver,
        iterations=iters,
        status=np.array(status, dtype=str),
        info=info,
        estimator=str(estimator.name),
        d_estimated=d_hat,
        estimator_wall_time=ewall,
        **ship,
    )


def _command(u: Any, m: int) -> np.ndarray:
    """A vector command of ``m`` entries (a controller of the container ship returns one)."""
    out = np.asarray(u, dtype=float).reshape(-1)
    if out.size != m:
        raise ValueError(f"the command has {out.size} entries, the plant's inputs {m}")
    return out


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
