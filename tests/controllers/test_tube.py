"""mpc-tube: the tightened bounds hold on sampled plants, by independent simulation.

The plan (nominal states and inputs) of one solve is applied with the ancillary law to plants
drawn from the +-20 % box (not only the corners the bound was fitted on), each stepped by its
own RK4 map; their deviation must stay in the tube and their (nonlinear) effective angle
below the stall bound, over the stages the tube stays in the bound's box.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem
from finroll.controllers.mpc.tube_problem import reach_coefficients
from finroll.controllers.registry import make_controller
from finroll.plant.model import RollModel
from finroll.plant.params import preset
from finroll.plant.uncertainty import FIELDS, parameter_set, perturbed
from finroll.units import from_deg


def test_the_reach_coefficients_give_the_worst_deviation_over_an_error_box() -> None:
    """Brute force: the largest |r e_k| over every sign sequence w_i = +-w_max (the box's
    vertices, where a linear function peaks) equals sum_i |r Phi^(k-1-i)| w_max."""
    A = np.array([[0.98, 0.48, 5e-4], [-0.085, 0.92, 1.5e-3], [0.0, 0.0, 0.08]])
    B = np.array([[5e-4], [2.7e-3], [0.92]])
    K = np.array([0.1, -2.0, -0.01])
    w_max = np.array([0.004, 0.02, 0.001])
    c = np.array([0.0, -1.62, 1.0])
    N = 4
    co = reach_coefficients(A, B, c, K, N)
    Phi = A + np.outer(B[:, 0], K)
    worst = {n: np.zeros(N + 1) for n in ("stall", "fin", "inputs", "rate")}
    worst_state = np.zeros((N + 1, 3))
    for signs in itertools.product((-1.0, 1.0), repeat=3 * N):
        w = np.array(signs).reshape(N, 3) * w_max
        e = np.zeros((N + 1, 3))
        for k in range(N):
            e[k + 1] = Phi @ e[k] + w[k]
        worst["stall"] = np.maximum(worst["stall"], np.abs(e @ c))
        worst["fin"] = np.maximum(worst["fin"], np.abs(e[:, 2]))
        worst["inputs"] = np.maximum(worst["inputs"], np.abs(e @ K))
        worst["rate"] = np.maximum(worst["rate"], np.abs(np.diff(e @ K, prepend=0.0)))
        worst_state = np.maximum(worst_state, np.abs(e))
    for name, got in worst.items():
        assert getattr(co, name) @ w_max @ np.ones(N) == pytest.approx(got, rel=1e-12, abs=1e-15)
    assert np.einsum("kiab,b->ka", co.state, w_max) == pytest.approx(worst_state, rel=1e-12)


@pytest.fixture(scope="module")
def solved():
    """A plan whose tightened stall rows bind (the stall bound lowered to 26 deg)."""
    params = preset("paper-consistent-fins4").replace(alpha_stall=from_deg(26.0))
    problem = ControlProblem(params)
    ctrl = make_controller("mpc-tube", problem, weights="bryson", rho=0.1)
    x = from_deg(np.array([2.0, 1.5, 0.0]))
    ctrl.reset(x)
    step = ctrl.step(x, 0.0)
    w = ctrl.last_solution
    X, U, S = ctrl.mpc.split(w[: ctrl.mpc.n])
    ebar = ctrl.qp.deviation_bound(w, np.concatenate([x, [0.0], np.zeros(ctrl.mpc.N)]))
    return ctrl, params, x, step, X, U, S, ebar


def test_the_plan_meets_its_tightened_bounds_and_they_bind(solved) -> None:
    ctrl, params, _, step, X, _, S, ebar = solved
    assert not step.status.is_failure and np.all(S <= 1e-7)
    assert ctrl.bound.holds
    assert step.info["tube_valid_stages"] == ctrl.mpc.N  # the tube stays in the box
    c = ctrl.mpc.c_alpha_e
    h_stall = ebar[1:] @ np.abs(c)  # a bound on |c e| looser than the QP's
    margin = params.alpha_stall - np.abs(X[1:] @ c)
    assert np.all(margin >= -1e-7)
    assert np.any(margin <= h_stall + ctrl.qp.flow_gap + 1e-6)  # a tightened row is active


def test_sampled_plants_stay_in_the_tube_and_below_stall(solved) -> None:
    ctrl, params, x, step, X, U, _, ebar = solved
    valid = step.info["tube_valid_stages"]
    draws = np.random.default_rng(7).uniform(-0.2, 0.2, (40, 4))
    changes = [dict(zip(FIELDS, d, strict=True)) for d in draws] + list(
        parameter_set("corners", 0.2)
    )
    K = ctrl.qp.K
    used = 0.0
    for change in changes:
        model = RollModel(perturbed(params, change))
        F = model.discrete(ctrl.problem.Ts)
        xk = x.copy()
        for k in range(valid):
            u = U[k] + K @ (xk - X[k])
            assert abs(u) <= params.alpha_sat + 1e-7
            xk = np.asarray(F(xk, u, 0.0)).ravel()
            dev = np.abs(xk - X[k + 1])
            assert np.all(dev <= ebar[k + 1] + 1e-9), (change, k, dev)
            alpha_e = float(model.alpha_e_of(xk)[0])
            assert abs(alpha_e) <= params.alpha_stall + 1e-9, (change, k)
            assert abs(xk[2]) <= params.alpha_sat + 1e-9
            used = max(used, float(np.max(dev[:2] / ebar[k + 1, :2])))
    assert used > 0.5, used  # the plants do drift from the plan: the tube is not vacuous


def test_an_lqr_ancillary_gain_spends_the_fin_range_on_the_tube() -> None:
    """docs/robust.md: with Bryson's weights the LQR gain turns one step of model error on the
    box into more than the whole fin range, so ancillary = "none" is the default."""
    from finroll.controllers.mpc.tube_problem import reach_coefficients

    ctrl = make_controller("mpc-tube", ControlProblem(preset("paper-printed")))
    mpc, w_box = ctrl.mpc, ctrl.bound.w_max
    co = reach_coefficients(mpc.A, mpc.B, mpc.c_alpha_e, -mpc.K, mpc.N)
    stage1 = co.inputs[1].sum(axis=0) @ w_box  # |K w_0| at the box's error bound
    assert stage1 > mpc.limits.alpha_sat
    assert np.all(reach_coefficients(mpc.A, mpc.B, mpc.c_alpha_e, np.zeros(3), mpc.N).inputs == 0)
