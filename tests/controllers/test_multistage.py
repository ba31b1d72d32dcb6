"""mpc-multistage: one plant is nmpc-ipopt's (and mpc-qp's) problem; every branch is its plant.

The first-move comparisons replay the nominal controller's own closed loop on ``paper`` (its
states and last applied commands) to both controllers, as the peer bench does.
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem
from finroll.controllers.registry import make_controller
from finroll.plant.model import RollModel
from finroll.plant.params import preset
from finroll.plant.uncertainty import perturbed
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate
from finroll.studies.peer_bench import first_move_gap
from finroll.units import from_deg


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper").replace(duration=40.0, transient=10.0).resolve()


def test_one_plant_is_nmpc_ipopts_problem(paper) -> None:
    """The same NLP, variables and rows in the same order: the same first moves (IPOPT's tol
    1e-8 bounds a difference from a different but equivalent build by ~1e-7 rad)."""
    ms = make_controller("mpc-multistage", paper.problem, plants="nominal")
    ref = make_controller("nmpc-ipopt", paper.problem)
    assert ms.tree.S == 1 and ms.tree.n == ref.mpc.n
    assert first_move_gap(ref, ms, paper, steps=60) <= 1e-7


def test_one_plant_with_the_linear_model_is_mpc_qps_problem(paper) -> None:
    """The linear variant solves mpc-qp's QP (IPOPT 1e-10 against OSQP at 1e-10, polished)."""
    ms = make_controller(
        "mpc-multistage", paper.problem, plants="nominal", model="linear", tol=1e-10
    )
    ref = make_controller("mpc-qp", paper.problem, eps_abs=1e-10, eps_rel=1e-10)
    assert first_move_gap(ref, ms, paper, steps=60) <= 1e-6


def test_every_branch_follows_its_own_plant_from_the_shared_first_move() -> None:
    """Independent simulation: each branch's predicted states are its plant's map of its
    inputs from the measured state; all branches start with the same move; every branch
    keeps the fin and the (lowered) stall bound with zero slack."""
    params = preset("paper-consistent-fins4").replace(alpha_stall=from_deg(24.0))
    problem = ControlProblem(params)
    ms = make_controller("mpc-multistage", problem, plants="extremes", weights="bryson", rho=0.1)
    x = from_deg(np.array([6.0, 3.0, 0.0]))
    ms.reset(x)
    step = ms.step(x, 0.0)
    assert not step.status.is_failure
    assert ms.last_solution is not None
    branches = ms.tree.branches(ms.last_solution)
    assert len(branches) == 3
    first = {float(U[0]) for _, U, _ in branches}
    assert len(first) == 1 and step.u == pytest.approx(first.pop(), abs=1e-7)  # rate-clipped
    later = np.array([U[1] for _, U, _ in branches])
    assert np.ptp(later) > 1e-4  # the later moves are each branch's own
    for (X, U, S), change in zip(branches, ms.tree.changes, strict=True):
        model = RollModel(perturbed(params, change))
        F = model.discrete_exact_lag(problem.Ts)
        xk = x
        for k in range(ms.mpc.N):
            xk = np.asarray(F(xk, U[k], 0.0)).ravel()
            assert np.allclose(xk, X[k + 1], atol=1e-7), (change, k)
        alpha_e = model.alpha_e_of(X[1:])
        assert np.all(np.abs(alpha_e) <= params.alpha_stall + 1e-7)
        assert np.all(np.abs(X[1:, 2]) <= params.alpha_sat + 1e-7)
        assert np.all(S <= 1e-7)
    # the stall bound binds on some branch (else this would test nothing)
    worst = max(
        np.max(np.abs(RollModel(perturbed(params, c)).alpha_e_of(X[1:])))
        for (X, _, _), c in zip(branches, ms.tree.changes, strict=True)
    )
    assert worst == pytest.approx(params.alpha_stall, abs=1e-6)


def test_the_warm_start_keeps_each_branch_in_its_place(paper) -> None:
    """The shifted solution: the new shared move is the nominal branch's second, each
    branch's states move one stage and its tail follows its own plant's LQR law."""
    ms = make_controller("mpc-multistage", paper.problem)
    x = paper.x0
    ms.reset(x)
    ms.step(x, 0.0)
    w = ms.last_solution
    shifted = ms.tree.branches(ms.tree.shift_primal(w))
    old = ms.tree.branches(w)
    assert shifted[0][1][0] == old[0][1][1]
    for j, ((Xs, Us, _), (X, U, _)) in enumerate(zip(shifted, old, strict=True)):
        assert np.array_equal(Xs[:-1], X[1:])
        lin, K = ms.tree.linear[j], ms.tree.K[j]
        sat = paper.problem.limits.alpha_sat
        uN = float(np.clip(-K @ X[-1], -sat, sat))
        assert Xs[-1] == pytest.approx(lin.A @ X[-1] + lin.B[:, 0] * uN)
        if j > 0:
            assert np.array_equal(Us[1:-1], U[2:]) and Us[-1] == pytest.approx(uN)


def test_the_closed_loop_on_the_extremes_runs_ok(paper) -> None:
    run = simulate(make_controller("mpc-multistage", paper.problem), paper)
    assert run.ok and set(run.status.tolist()) == {"ok"}
