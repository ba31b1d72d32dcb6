"""Per-step time of the container ship's controllers, and their ratio to the 1-DOF ones.

``pytest benchmarks/test_ship_step_time.py`` times one ``step`` of every controller of the
container ship (plant family ``ship4``) on the states of its own closed loop in the classic
narrowband sea (``sn-narrowband``, 120 s), as ``test_step_time.py`` does for the 1-DOF ones
on the paper's scenario. ``test_ship_to_roll_step_ratio`` steps a ship controller and its
1-DOF counterpart alternately at every sample (so both share the machine's load) and records
the medians and their ratio in the benchmark's ``extra_info`` (``--benchmark-json FILE``):
``rrd-mpc`` and ``rrd-fins-mpc`` (4-DOF lateral model, 6 and 7 states, 20 steps, OSQP) against
``mpc-qp`` (1-DOF), ``rrd-nmpc`` (the nonlinear 4-DOF model, CasADi + IPOPT) against
``nmpc-ipopt``, ``rrd-nmpc-rti`` (one SQP step a sample) against ``nmpc-rti`` and
``rrd-rmpc-offline`` (Theorem 1's ellipsoids solved offline) against ``rmpc-offline``, with where
each step goes (:func:`profile`: iterations, the solver's share, for the ship's NMPCs the
function evaluations' and the Jacobian's shares from CasADi's timers).
Under ``--benchmark-disable`` each case runs a few steps and nothing is timed.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from finroll.controllers.registry import make_controller, names_for
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate

SHIP = sorted(names_for("ship4"))
PAIRS = [("rrd-mpc", "mpc-qp"), ("rrd-fins-mpc", "mpc-qp"), ("rrd-nmpc", "nmpc-ipopt")]
PAIRS += [("rrd-nmpc-rti", "nmpc-rti"), ("rrd-rmpc-offline", "rmpc-offline")]


class ShipReplay:
    """Step a ship controller through the full states (``states_measured``) of its own
    closed loop, one state per call (``conftest.Replay`` on the 1-DOF states)."""

    def __init__(self, name: str, scenario) -> None:
        resolved = scenario.resolve()
        self.controller = make_controller(name, resolved.problem)
        run = simulate(self.controller, resolved)
        self.states, self.times = run.states_measured, run.t[:-1]
        self.controller.reset(self.states[0], self.times[0])
        self.k = 0

    def __call__(self):
        if self.k == len(self.times):
            self.controller.reset(self.states[0], self.times[0])
            self.k = 0
        res = self.controller.step(self.states[self.k], self.times[self.k])
        self.k += 1
        return res


@pytest.fixture(scope="module")
def narrowband(quick: bool):
    sc = load_scenario("sn-narrowband")
    return sc.replace(duration=30.0 if quick else 120.0, transient=10.0 if quick else 60.0)


@pytest.mark.parametrize("name", SHIP)
def test_ship_controller_step(benchmark, name, narrowband):
    """One ``step`` from the states of the controller's own closed loop (warm starts real)."""
    replay = ShipReplay(name, narrowband)
    result = benchmark(replay)
    assert np.all(np.isfinite(result.u))


@pytest.mark.parametrize(("ship", "roll"), PAIRS)
def test_ship_to_roll_step_ratio(benchmark, ship, roll, narrowband, paper, replay_factory, quick):
    """Median step of the ship controller over the 1-DOF one's, interleaved in one run; with
    the profile of each: mean solver iterations, median solver time, and (NLPs) the shares of
    the step in the function evaluations and in the constraint Jacobian."""
    a, b = ShipReplay(ship, narrowband), replay_factory(roll, paper)
    n = 5 if quick else 200
    times: dict[str, list[float]] = {ship: [], roll: []}
    results: dict[str, list] = {ship: [], roll: []}

    def both() -> None:
        for name, replay in ((ship, a), (roll, b)):
            start = time.perf_counter()
            res = replay()
            times[name].append(time.perf_counter() - start)
            results[name].append(res)

    benchmark.pedantic(both, rounds=n, iterations=1, warmup_rounds=0 if quick else 5)
    med = {k: float(np.median(v)) for k, v in times.items()}
    benchmark.extra_info.update(
        {f"{ship}_median_s": med[ship], f"{roll}_median_s": med[roll]}
        | {"ratio": med[ship] / med[roll]}
    )
    for name in (ship, roll):
        benchmark.extra_info.update(profile(name, times[name], results[name]))
    ratio = med[ship] / med[roll]
    print(f"\n{ship} {med[ship] * 1e3:.3f} ms, {roll} {med[roll] * 1e3:.3f} ms: x{ratio:.2f}")
    print({k: v for k, v in benchmark.extra_info.items() if k.startswith(ship)})
    assert all(np.isfinite(list(med.values())))


def profile(name: str, wall: list[float], results: list) -> dict[str, float]:
    """Where a controller's step goes: ``NAME_iterations`` (mean), ``NAME_solver_median_s``
    (the solver's own time), and where the step reports them (``rrd-nmpc``: IPOPT's timers),
    ``NAME_functions_share`` and ``NAME_jacobian_share`` (of the summed step wall time); the
    rest of the solver's time is IPOPT itself, the rest of the step Python and CasADi's call."""
    out: dict[str, float] = {}
    iterations = [r.iterations for r in results if r.iterations is not None]
    solver = [r.solver_time for r in results if r.solver_time is not None]
    if iterations:
        out[f"{name}_iterations"] = float(np.mean(iterations))
    if solver:
        out[f"{name}_solver_median_s"] = float(np.median(solver))
        out[f"{name}_solver_share"] = float(np.sum(solver) / np.sum(wall))
    if results and all("function_time" in r.info for r in results):
        total = float(np.sum(wall))
        out[f"{name}_functions_share"] = sum(r.info["function_time"] for r in results) / total
        out[f"{name}_jacobian_share"] = sum(r.info["jacobian_time"] for r in results) / total
    return out
