"""finroll against the peers on the same problems (issue 15): first moves, then lockstep time.

``pytest benchmarks/test_peers.py`` checks that every peer solves finroll's problem (its first
moves equal those of the finroll counterpart within the pair's tolerance, see
:data:`finroll.peer_bench.PAIRS`) and times each lockstep group once. The do-mpc cases need the
optional extra (``pip install -e ".[dev,peers]"``) and are skipped with that reason without it.
Nothing about time is asserted; the ratios and their targets: ``finroll bench --peers``.
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.studies.peer_bench import (
    PAIRS,
    controller_factory,
    first_move_gap,
    lockstep,
    run_peer_bench,
)

PAIR = {p.peer: p for p in PAIRS}


@pytest.fixture(scope="module")
def problem(paper):
    return paper.control_problem()


def _gap(peer: str, problem, scenario, steps: int) -> float:
    pair = PAIR[peer]
    ref = controller_factory(pair.finroll)(problem)
    return first_move_gap(ref, pair.factory(problem), scenario, steps)


@pytest.fixture(scope="module")
def do_mpc():
    return pytest.importorskip(
        "do_mpc", reason="do-mpc not installed: pip install 'finroll[peers]'"
    )


def test_do_mpc_on_finrolls_map_is_nmpc_ipopts_nlp(do_mpc, problem, paper):
    """The same NLP: the first moves agree to IPOPT's accuracy (tol 1e-8 -> ~1e-7 rad)."""
    assert _gap("do-mpc-discrete", problem, paper, 40) <= PAIR["do-mpc-discrete"].tolerance


def test_do_mpc_collocation_differs_by_its_discretisation_only(do_mpc, problem, paper):
    gap = _gap("do-mpc-collocation", problem, paper, 40)
    assert gap <= PAIR["do-mpc-collocation"].tolerance
    assert gap > 1e-7  # another discretisation, not the same NLP in disguise


def test_do_mpc_multistage_is_mpc_multistages_tree(do_mpc, problem, paper, quick):
    """The same scenario tree (nominal and two extremes, one shared move): the first moves
    agree to IPOPT's accuracy."""
    gap = _gap("do-mpc-multistage", problem, paper, 5 if quick else 40)
    assert gap <= PAIR["do-mpc-multistage"].tolerance


def test_the_peers_parametric_map_is_each_perturbed_plants_map(problem) -> None:
    """do-mpc's model with the plant changes as parameters, against RollModel of each plant
    (to rounding: the same moments, the same RK4)."""
    from finroll.plant.model import RollModel
    from finroll.plant.uncertainty import FIELDS, parameter_set, perturbed
    from finroll.studies.multistage_peer import parametric_exact_lag

    F = parametric_exact_lag(problem.params, problem.Ts)
    rng = np.random.default_rng(3)
    z = rng.uniform(-1, 1, (200, 5)) * np.array([0.35, 0.17, 0.35, 0.35, 1e8])
    for change in parameter_set("corners", 0.2):
        G = RollModel(perturbed(problem.params, change)).discrete_exact_lag(problem.Ts)
        theta = [change[f] for f in FIELDS]
        for x1, x2, x3, u, d in z:
            a = np.asarray(F([x1, x2, x3], u, d, theta)).ravel()
            b = np.asarray(G([x1, x2, x3], u, d)).ravel()
            assert a == pytest.approx(b, rel=1e-12, abs=1e-15)


def test_python_control_mpc_solves_mpc_qps_problem(problem, paper, quick):
    assert _gap("python-control-mpc", problem, paper, 4 if quick else 10) <= 2e-3


def test_rebuilt_lmi_solves_rmpc_lmis_problem(problem, paper, quick):
    assert _gap("rmpc-naive", problem, paper, 5 if quick else 40) <= 1e-3


@pytest.mark.parametrize("group", ["nmpc", "qp", "lmi", "multistage"])
def test_lockstep_group(benchmark, group, paper, quick):
    """One lockstep run of a group (checks first); every first move check must pass."""
    if group in ("nmpc", "multistage"):
        pytest.importorskip("do_mpc", reason="do-mpc not installed: pip install 'finroll[peers]'")
    steps = 4 if quick else None
    bench = benchmark.pedantic(
        run_peer_bench, args=(paper,), kwargs={"groups": [group], "steps": steps}, rounds=1
    )
    assert bench.checks and all(c.passed for c in bench.checks)
    for timing in bench.runs[0].values():
        assert np.all(timing.cpu >= 0) and np.all(np.isfinite(timing.wall))


def test_lockstep_loop_is_the_harness_loop(paper):
    """A loop advanced in lockstep is the same closed loop as ``simulate``'s (same waves)."""
    from finroll.controllers.registry import make_controller
    from finroll.simulation.harness import simulate

    problem = paper.control_problem()
    res = simulate(make_controller("lqr", problem), paper)
    i0 = round(paper.transient / paper.Ts)
    rms = np.degrees(np.sqrt(np.mean(res.x[i0:, 0] ** 2)))
    loops = lockstep(
        {"a": make_controller("lqr", problem), "b": make_controller("pid", problem)}, paper
    )
    assert loops["a"].rms_roll_deg == pytest.approx(rms, rel=1e-12)
