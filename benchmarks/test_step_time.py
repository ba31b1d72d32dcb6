"""Per-step solve time of every registered controller, the truth-plant step, whole runs.

Run ``pytest benchmarks/`` (add ``--benchmark-json FILE`` as usual). Ratios between
controllers measured in one interleaved run: ``finroll bench``.
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.controllers.registry import make_controller, names_for
from finroll.plant.model import TRUTH_SUBSTEPS
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate

NAMES = sorted(names_for("roll"))  # the container ship's: test_ship_step_time.py


@pytest.mark.parametrize("name", NAMES)
def test_controller_step(benchmark, name, paper, replay_factory):
    """One ``step`` from the states of the controller's own closed loop (warm starts real)."""
    replay = replay_factory(name, paper)
    result = benchmark(replay)
    assert np.isfinite(result.u)


def test_rmpc_naive_step(benchmark, paper, replay_factory, quick):
    """The yardstick of rmpc-lmi: the paper's LMI written as a cvxpy problem rebuilt per step."""
    from finroll.studies.bench import NaiveRobustMPC

    problem = paper.control_problem()
    controller = NaiveRobustMPC(problem)
    run = simulate(make_controller("rmpc-lmi", problem), paper)
    states = run.x_measured[: 5 if quick else 40]
    k = iter(range(10**9))

    def step():
        return controller.step(states[next(k) % len(states)], 0.0)

    result = benchmark.pedantic(step, rounds=3 if quick else 20, iterations=1)
    assert np.isfinite(result.u)


def test_truth_step(benchmark, paper):
    """One truth-plant step (20 RK4 substeps, exact actuator saturation)."""
    model = paper.control_problem().model
    step = model.truth_step(paper.Ts)
    x = np.array([0.2, 0.01, 0.05])
    tau = np.full(2 * TRUTH_SUBSTEPS + 1, 1e7)
    out = benchmark(step, x, 0.1, tau)
    assert np.all(np.isfinite(np.asarray(out[0])))


@pytest.mark.parametrize("name", NAMES)
def test_closed_loop_run(benchmark, name, paper):
    """A whole closed-loop run of the paper's scenario (construction untimed)."""
    controller = make_controller(name, paper.control_problem())
    result = benchmark.pedantic(simulate, args=(controller, paper), rounds=1, iterations=1)
    assert result.error is None


def test_passive_one_hour_in_a_sea(benchmark, quick):
    """A one-hour passive run in sea state 6 (the issue's 10,000 x real-time target)."""
    sc = load_scenario("ss6").replace(duration=600.0 if quick else 3600.0)
    controller = make_controller("passive", sc.control_problem())
    simulate(controller, sc)  # truth model and waves cached, as in a campaign
    result = benchmark.pedantic(simulate, args=(controller, sc), rounds=1 if quick else 5)
    assert result.n_steps == sc.n_steps
