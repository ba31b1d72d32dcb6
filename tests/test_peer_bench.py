"""The peer bench's verdicts (issue 15): a faster wrong answer does not count."""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.controllers.registry import make_controller
from finroll.scenario import load_scenario
from finroll.studies.peer_bench import (
    LoopTiming,
    MoveCheck,
    Pair,
    PeerBench,
    check_first_moves,
    peer_targets,
)


def _timing(name: str, cpu: float, wall: float | None = None, solver: float = math.nan):
    n = 5
    w = np.full(n, cpu if wall is None else wall)
    return LoopTiming(name, w, np.full(n, cpu), np.full(n, solver), 1.0)


def _target(bench: PeerBench, name: str):
    return next(t for t in peer_targets(bench) if t.name == name)


QP = "mpc-qp faster than python-control"


def test_a_faster_wrong_answer_does_not_count():
    """PID as a "peer" of mpc-qp: far faster, but its first moves are not mpc-qp's."""
    sc = load_scenario("paper").replace(duration=10.0, transient=5.0)
    problem = sc.control_problem()
    built = {"mpc-qp": make_controller("mpc-qp", problem), "pid": make_controller("pid", problem)}
    (check,) = check_first_moves(
        built, sc, [Pair("pid", "mpc-qp", lambda p: built["pid"], 2e-3, "", 10)]
    )
    # PID is another law: its moves are far more than the tolerance off
    assert check.max_diff > 1e-2
    assert not check.passed
    runs = [{"python-control-mpc": _timing("p", 1.0), "mpc-qp": _timing("m", 1e-4)}]
    ok = PeerBench("paper", [MoveCheck("python-control-mpc", "mpc-qp", 1e-3, 2e-3, 10)], runs)
    wrong = PeerBench("paper", [MoveCheck("python-control-mpc", "mpc-qp", 3e-3, 2e-3, 10)], runs)
    assert _target(ok, QP).value == pytest.approx(1e4)
    assert _target(ok, QP).passed
    assert _target(wrong, QP).value == pytest.approx(1e4)
    assert not _target(wrong, QP).passed
    assert "another problem" in _target(wrong, QP).note


def test_a_target_must_pass_in_every_run():
    runs = [
        {"rmpc-lmi": _timing("l", 6e-3), "rmpc-offline": _timing("o", 5e-5)},  # 120
        {"rmpc-lmi": _timing("l", 6e-3), "rmpc-offline": _timing("o", 7.5e-5)},  # 80
    ]
    t = _target(PeerBench("paper", [], runs), "rmpc-offline faster than rmpc-lmi")
    assert t.value == pytest.approx(80.0)
    assert not t.passed
    assert "120" in t.note and "80" in t.note


def test_wall_over_solver_is_the_worst_run_and_not_measured_is_a_miss():
    runs = [
        {"mpc-qp": _timing("m", 1e-4, wall=1.4e-4, solver=1e-4)},
        {"mpc-qp": _timing("m", 1e-4, wall=1.6e-4, solver=1e-4)},
    ]
    t = _target(PeerBench("paper", [], runs), "mpc-qp wall / QP solver time")
    assert t.value == pytest.approx(1.6)
    assert not t.passed
    assert not _target(PeerBench("paper", [], []), QP).passed  # NaN: not measured
