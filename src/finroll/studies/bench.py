"""Per-step cost of each controller, measured fairly: ``finroll bench``.

For each controller a closed-loop run on the scenario records the states it meets (so warm
starts are realistic). The timed pass then *replays* those states: at every sample index it
steps every controller once, in turn, so all controllers share the same moments of machine
load and their ratios are fair on a noisy machine. Build time and the first (cold) step are
timed separately. The yardsticks and targets of issue 6 are evaluated as ratios measured in
this one run.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from finroll import validate
from finroll.controllers.base import Controller, ControllerBase, ControlProblem, StepResult
from finroll.controllers.lmi.naive import NaiveRobustMPC
from finroll.controllers.registry import make_controller, names_for
from finroll.errors import FinrollError
from finroll.scenario import Scenario, load_scenario
from finroll.simulation.harness import simulate
from finroll.validate import Interval

__all__ = [
    "BenchResult",
    "DenseFloor",
    "NaiveRobustMPC",
    "TargetCheck",
    "check_targets",
    "floor_factories",
    "naive_factory",
    "run_bench",
    "time_passive_hour",
]

Factory = Callable[[ControlProblem], Controller]


@dataclass
class BenchResult:
    """Timing of one controller (seconds inside, milliseconds in :meth:`row`)."""

    name: str
    build: float
    cold_step: float
    wall: np.ndarray
    solver: np.ndarray
    Ts: float

    def pct(self, q: float) -> float:
        """Percentile ``q`` of the step wall time [s]."""
        return float(np.percentile(self.wall, q))

    @property
    def solver_p50(self) -> float:
        """Median of the solver's own time [s]; NaN when there is no solver."""
        s = self.solver[np.isfinite(self.solver)]
        return float(np.median(s)) if s.size else math.nan

    @property
    def overhead(self) -> float:
        """Median of the per-step ratio wall time / solver time (NaN without a solver)."""
        ok = np.isfinite(self.solver) & (self.solver > 0)
        return float(np.median(self.wall[ok] / self.solver[ok])) if ok.any() else math.nan

    def row(self) -> dict[str, float | str]:
        """Table row: times in ms, the overhead ratio, p99 as a share of Ts in %."""
        return {
            "controller": self.name,
            "build_ms": 1e3 * self.build,
            "cold_step_ms": 1e3 * self.cold_step,
            "p50_ms": 1e3 * self.pct(50),
            "p95_ms": 1e3 * self.pct(95),
            "p99_ms": 1e3 * self.pct(99),
            "max_ms": 1e3 * float(np.max(self.wall)),
            "solver_p50_ms": 1e3 * self.solver_p50,
            "overhead_wall_over_solver": self.overhead,
            "p99_pct_of_Ts": 100 * self.pct(99) / self.Ts,
        }


def naive_factory(problem: ControlProblem) -> Controller:
    """Build the naive yardstick (for ``run_bench(extra=...)``)."""
    return NaiveRobustMPC(problem)


class DenseFloor(ControllerBase):
    """The floor of ``mpc-qp``: its condensed QP's vectors and one warm-started DAQP solve.

    The least a finroll controller's step on that QP costs on this machine (the step
    wrapper, the matrix-vector products of the vectors, the solver call), without the plan,
    the diagnostics and the states mapped back: ``mpc-qp``'s time against it is its overhead.
    """

    name = "mpc-qp-floor"

    def __init__(self, problem: ControlProblem) -> None:
        super().__init__(problem)
        from finroll.controllers.mpc.linear import LinearMPC

        mpc = LinearMPC(problem)
        assert mpc.condensed is not None
        self._cq, self._solver = mpc.condensed, mpc._dense
        self._sat = problem.limits.alpha_sat

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Forget the active set."""
        super().reset(x0, t0)
        self._solver.reset()

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        sol = self._solver.solve(*self._cq.vectors(x, None, self.u_prev))
        return StepResult(float(sol.v[0]) * self._sat, sol.status, solver_time=sol.solver_time)


def floor_factories(names: Sequence[str]) -> dict[str, Factory]:
    """The floors and alternatives timed beside the controllers named: ``mpc-qp``'s dense
    floor, its OSQP solver (the default before issue 24) and proxqp (where proxsuite is
    installed), ``nmpc-rti``'s OSQP solver (its default before issue 24)."""
    out: dict[str, Factory] = {}
    if "mpc-qp" in names:
        out["mpc-qp-floor"] = DenseFloor
        out["mpc-qp[solver=osqp]"] = functools.partial(make_controller, "mpc-qp", solver="osqp")
        if importlib.util.find_spec("proxsuite") is not None:
            out["mpc-qp[solver=proxqp]"] = functools.partial(
                make_controller, "mpc-qp", solver="proxqp"
            )
    if "nmpc-rti" in names:
        out["nmpc-rti[solver=osqp]"] = functools.partial(make_controller, "nmpc-rti", solver="osqp")
    return out


def _states(controller: Controller, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Measured states and times of the controller's own closed-loop run (none: an error)."""
    result = simulate(controller, scenario)
    if result.n_steps == 0:
        raise FinrollError(f"no states to time {controller.name!r} on: {result.error}")
    full = getattr(result, "states_measured", None)  # a ship's: all its states
    return (result.x_measured if full is None else full), result.t[:-1]


def run_bench(
    controllers: Sequence[str] | None = None,
    scenario: Scenario | str = "paper",
    *,
    extra: Mapping[str, Factory] | None = None,
    steps: int | None = None,
    progress: Callable[[str], Any] | None = None,
) -> dict[str, BenchResult]:
    """Time every controller's step on states from its own closed loop, interleaved.

    Parameters
    ----------
    controllers : sequence of str, optional
        Registry names (by default all registered ones of the scenario's plant family).
    scenario : Scenario or str
        Where the states come from.
    extra : dict, optional
        Further cases, name -> factory ``(problem) -> Controller`` (e.g. yardsticks).
    steps : int, optional
        Replay only the first ``steps`` samples (quick mode), >= 1.
    progress : callable, optional
        Called with a short message per phase.

    Raises
    ------
    FinrollError
        For ``steps`` < 1, or a closed loop that stops before its first step.
    """
    if steps is not None:
        steps = validate.integer("steps", steps, Interval(1))
    sc = load_scenario(scenario)
    problem = sc.control_problem()
    factories: dict[str, Factory] = {
        name: functools.partial(make_controller, name)
        for name in (controllers or names_for(getattr(problem, "plant", "roll")))
    }
    factories.update(extra or {})
    built: dict[str, Controller] = {}
    build: dict[str, float] = {}
    for name, factory in factories.items():
        start = time.perf_counter()
        built[name] = factory(problem)
        build[name] = time.perf_counter() - start
    tape = {}
    for name, ctrl in built.items():
        if progress:
            progress(f"closed loop for {name}")
        tape[name] = _states(ctrl, sc)
    n = min(len(t) for _, t in tape.values())
    n = n if steps is None else min(n, steps)
    cold, wall, solver = {}, {k: np.empty(n) for k in built}, {k: np.empty(n) for k in built}
    for name, ctrl in built.items():
        x, t = tape[name]
        ctrl.reset(x[0], t[0])
        start = time.perf_counter()
        ctrl.step(x[0], t[0])
        cold[name] = time.perf_counter() - start
        ctrl.reset(x[0], t[0])
    if progress:
        progress(f"timed replay of {n} steps, interleaved")
    for k in range(n):
        for name, ctrl in built.items():
            x, t = tape[name]
            start = time.perf_counter()
            res = ctrl.step(x[k], t[k])
            wall[name][k] = time.perf_counter() - start
            solver[name][k] = math.nan if res.solver_time is None else res.solver_time
    return {
        name: BenchResult(name, build[name], cold[name], wall[name], solver[name], sc.Ts)
        for name in built
    }


def time_passive_hour(repeats: int = 3) -> float:
    """Speed of a one-hour passive run in sea state 6, as a multiple of real time (best of n).

    The first run synthesises the waves on the fine grid and builds the truth model; both are
    cached per scenario (as in a campaign, where every controller meets the same sea), so the
    timed runs measure the closed loop itself.
    """
    sc = load_scenario("ss6").replace(duration=3600.0)
    ctrl = make_controller("passive", sc.control_problem())
    simulate(ctrl, sc)
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        simulate(ctrl, sc)
        best = min(best, time.perf_counter() - start)
    return 3600.0 / best


@dataclass(frozen=True)
class TargetCheck:
    """One target of issue 6: a measured ratio against its bound."""

    name: str
    value: float
    bound: float
    larger_is_better: bool
    note: str = field(default="")
    valid: bool = True  # False: the value measures something else (e.g. a wrong answer)

    @property
    def passed(self) -> bool:
        """True when the measured value meets the bound (NaN or not valid: not passed)."""
        if not (self.valid and math.isfinite(self.value)):
            return False
        return self.value >= self.bound if self.larger_is_better else self.value <= self.bound


def check_targets(
    results: dict[str, BenchResult], passive_speed: float | None = None
) -> list[TargetCheck]:
    """The issue's targets, from medians measured in one interleaved run."""
    out: list[TargetCheck] = []

    def p50(name: str) -> float:
        return results[name].pct(50) if name in results else math.nan

    def add(name: str, value: float, bound: float, larger: bool) -> None:
        out.append(TargetCheck(name, value, bound, larger))

    if "rmpc-lmi" in results:
        add("rmpc-lmi wall / Clarabel time", results["rmpc-lmi"].overhead, 1.25, False)
        if "rmpc-naive" in results:
            add("rmpc-naive / rmpc-lmi", p50("rmpc-naive") / p50("rmpc-lmi"), 2.5, True)
        if "rmpc-offline" in results:
            add("rmpc-lmi / rmpc-offline", p50("rmpc-lmi") / p50("rmpc-offline"), 100.0, True)
    if "mpc-qp" in results:
        add("mpc-qp wall / DAQP time", results["mpc-qp"].overhead, 2.0, False)
        if "mpc-qp-floor" in results:
            add("mpc-qp / its dense floor", p50("mpc-qp") / p50("mpc-qp-floor"), 1.5, False)
        if "mpc-qp[solver=osqp]" in results:
            add("mpc-qp (OSQP) / mpc-qp", p50("mpc-qp[solver=osqp]") / p50("mpc-qp"), 2.0, True)
    if "nmpc-rti" in results and "nmpc-rti[solver=osqp]" in results:
        ratio = p50("nmpc-rti[solver=osqp]") / p50("nmpc-rti")
        add("nmpc-rti (OSQP) / nmpc-rti", ratio, 1.0, True)
    if "nmpc-ipopt" in results:
        add("nmpc-ipopt wall / IPOPT time", results["nmpc-ipopt"].overhead, 1.2, False)
        if "nmpc-rti" in results:
            add("nmpc-ipopt / nmpc-rti", p50("nmpc-ipopt") / p50("nmpc-rti"), 10.0, True)
    for name, res in results.items():
        if name != "rmpc-naive":
            add(f"{name} p99 / Ts [%]", 100 * res.pct(99) / res.Ts, 5.0, False)
    if passive_speed is not None:
        add("passive one-hour run, x real time", passive_speed, 1e4, True)
    return out
