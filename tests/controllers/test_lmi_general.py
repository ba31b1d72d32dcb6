"""Theorem 1 for n states and m inputs: the blocks against the 1-DOF originals, the ship's
solutions checked independently in numpy, the tolerable remainder and rrd-rmpc-offline."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from finroll.controllers.base import Status
from finroll.controllers.lmi.blocks import cost_lmi, cost_matrix
from finroll.controllers.lmi.general import GeneralLMI, GeneralLMIData
from finroll.controllers.lmi.remainder_margin import decrease_margin, largest_remainder_weight
from finroll.controllers.ship4.checker import check_ship_controller, sample_states
from finroll.controllers.ship4.lmi_design import ship_lmi_design
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.controllers.ship4.rmpc_lmi import RRDScheduledRobustMPC
from finroll.plant.son_nomoto import ship_preset
from finroll.units import from_deg

#: Numerical check tolerance of a Clarabel solution (its default gap tolerances are 1e-8;
#: the scale-free eigenvalue margins below come out within 1e-7 on this problem).
TOL = 1e-6


def _old_lmi36(A, B, W, Qx_half, Ru, eps, Q, Y, gamma, xi):
    """The 1-DOF numpy 14x14 of (36) as it was written before the generalisation."""
    Y = np.asarray(Y).reshape(1, 3)
    col = np.vstack(
        [
            np.sqrt(1 + eps) * (A @ Q + B @ Y),
            np.sqrt(1 + 1 / eps) * W @ np.vstack([Q, Y]),
            Qx_half @ Q,
            np.sqrt(Ru) * Y,
        ]
    )
    M = np.zeros((14, 14))
    M[:3, :3] = M[3:6, 3:6] = Q
    M[3:, :3] = col
    M[:3, 3:] = col.T
    M[range(6, 10), range(6, 10)] = xi
    M[range(10, 14), range(10, 14)] = gamma
    return M


def _old_cost_lmi(A, B, W, Qx_half, ru_half, eps, Q, Y, gamma, xi):
    """The 1-DOF cvxpy block matrix as it was written before the generalisation."""
    a, b = np.sqrt(1.0 + eps), np.sqrt(1.0 + 1.0 / eps)
    AQBY, WZ = a * (A @ Q + B @ Y), b * (W @ cp.vstack([Q, Y]))
    QxQ, RY, z = Qx_half @ Q, ru_half * Y, np.zeros
    g1 = cp.reshape(gamma, (1, 1), order="C")
    return cp.bmat(
        [
            [Q, AQBY.T, WZ.T, QxQ.T, RY.T],
            [AQBY, Q, z((3, 4)), z((3, 3)), z((3, 1))],
            [WZ, z((4, 3)), xi * np.eye(4), z((4, 3)), z((4, 1))],
            [QxQ, z((3, 3)), z((3, 4)), gamma * np.eye(3), z((3, 1))],
            [RY, z((1, 3)), z((1, 4)), z((1, 3)), g1],
        ]
    )


def _random_data(rng, n=3, m=1, n_w=4):
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    W = rng.standard_normal((n_w, n + m))
    Qx_half = rng.standard_normal((n, n))
    L = rng.standard_normal((n, n))
    Q = L @ L.T + n * np.eye(n)
    Y = rng.standard_normal((m, n))
    return A, B, W, Qx_half, Q, Y


def test_the_numpy_block_is_the_1dof_one_element_for_element() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        A, B, W, Qx_half, Q, Y = _random_data(rng)
        Ru, eps, gamma, xi = 0.7, 0.01, 2.5, 0.3
        old = _old_lmi36(A, B, W, Qx_half, Ru, eps, Q, Y, gamma, xi)
        new = cost_matrix(A, B, W, Qx_half, np.sqrt(Ru), eps, Q, Y, gamma, xi)
        assert new.shape == (14, 14)
        assert np.array_equal(new, old)


def test_the_cvxpy_block_canonicalises_to_the_1dof_problem_data_exactly() -> None:
    rng = np.random.default_rng(4)
    A, B, W, Qx_half, _, _ = _random_data(rng)
    data = []
    for build in (_old_cost_lmi, cost_lmi):
        Q = cp.Variable((3, 3), symmetric=True)
        Y, gamma, xi = cp.Variable((1, 3)), cp.Variable(), cp.Variable()
        M = build(A, B, W, Qx_half, np.float64(0.8), 0.01, Q, Y, gamma, xi)
        d, _, _ = cp.Problem(cp.Minimize(gamma), [M >> 0]).get_problem_data(cp.CLARABEL)
        data.append(d)
    old, new = data
    assert (old["A"] != new["A"]).nnz == 0
    assert np.array_equal(old["b"], new["b"]) and np.array_equal(old["c"], new["c"])


def test_the_cvxpy_block_has_the_value_of_the_numpy_one_for_n_states_m_inputs() -> None:
    rng = np.random.default_rng(5)
    n, m, n_w = 7, 2, 9
    A, B, W, Qx_half, Qv, Yv = _random_data(rng, n, m, n_w)
    Ru_half = np.diag([0.5, 2.0])
    Q, Y = cp.Variable((n, n), symmetric=True), cp.Variable((m, n))
    gamma, xi = cp.Variable(), cp.Variable()
    Q.value, Y.value, gamma.value, xi.value = Qv, Yv, 1.7, 0.2
    M = cost_lmi(A, B, W, Qx_half, Ru_half, 0.05, Q, Y, gamma, xi)
    ref = cost_matrix(A, B, W, Qx_half, Ru_half, 0.05, Qv, Yv, 1.7, 0.2)
    assert M.shape == ref.shape == (2 * n + n_w + n + m,) * 2
    assert np.allclose(M.value, ref, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def problem() -> ShipControlProblem:
    return ShipControlProblem(ship_preset("son-nomoto-fins"), Ts=0.5, rpm=70.0)


def test_a_ship_solution_satisfies_theorem_1_by_an_independent_check(problem) -> None:
    design = ship_lmi_design(problem, W=1e-4, eps=5e-3, surge=True, box=False)
    d = design.data
    x = np.zeros(d.n)
    x[design.states.index("phi")] = from_deg(2.0)
    x[design.states.index("psi")] = from_deg(1.0)
    sol = GeneralLMI(d).solve(x)
    assert sol.status is Status.OK
    Q, Y, gamma, xi = sol.Q, sol.Y, sol.gamma, sol.xi
    P, F = np.linalg.inv(Q), Y @ np.linalg.inv(Q)
    assert np.allclose(F, sol.F, rtol=1e-8, atol=1e-10)
    # (35): x in the ellipsoid; (37): xi <= lambda_min(Q)
    assert x @ P @ x <= 1 + TOL
    assert xi <= np.min(np.linalg.eigvalsh(Q)) * (1 + TOL)
    # (36) multiplied by P on both sides: the robust decrease of x'Px with the cost terms,
    # as eigenvalues in the coordinates where Q is the identity
    Acl, IF = d.A + d.B @ F, np.vstack([np.eye(d.n), F])
    M = (1 + d.eps) * Acl.T @ P @ Acl - P
    M += (1 + 1 / d.eps) / xi * IF.T @ d.W.T @ d.W @ IF + (d.Qx + F.T @ d.Ru @ F) / gamma
    R = np.linalg.cholesky(Q)
    assert np.max(np.linalg.eigvalsh(R.T @ M @ R)) <= TOL
    # the input bound on the ellipsoid's support: max |F x| over x'Px <= 1 is sqrt(Y P Y')
    lim = problem.limits
    assert np.sqrt(Y @ P @ Y.T)[0, 0] <= lim.rudder_max * (1 + TOL)
    # and on the sampled boundary it is reached, not exceeded
    v = rng_boundary(R, 2000)
    assert np.max(np.abs(F @ v)) <= np.sqrt(Y @ P @ Y.T)[0, 0] * (1 + 1e-9)
    # the step from the servo's angle (its rate limit): |(F - e_delta) x| on the ellipsoid
    e = np.eye(d.n)[design.states.index("delta")]
    step = (Y - e @ Q) @ P @ (Y - e @ Q).T
    assert np.sqrt(step[0, 0]) <= lim.rudder_step * (1 + TOL)


def rng_boundary(R: np.ndarray, k: int) -> np.ndarray:
    """``k`` points on the ellipsoid ``{x' (R R')^-1 x = 1}``, shape (n, k)."""
    u = np.random.default_rng(0).standard_normal((R.shape[0], k))
    return R @ (u / np.linalg.norm(u, axis=0))


def test_the_largest_remainder_weight_is_where_theorem_1_stops_being_feasible(problem) -> None:
    design = ship_lmi_design(problem, W=0.0, eps=3e-3, surge=False, box=False)
    d = design.data
    res = largest_remainder_weight(d.A, d.B, np.eye(d.n + 1), d.eps, np.diag(d.state_scale),
                                   d.input_scale)  # fmt: skip
    assert res.verified and res.w_max is not None
    x = np.zeros(d.n)
    x[design.states.index("phi")] = from_deg(1.0)
    for factor, feasible in ((0.7, True), (1.1, False)):
        data = GeneralLMIData(
            A=d.A, B=d.B, W=factor * res.w_max * np.eye(d.n + 1), eps=d.eps, Qx=d.Qx, Ru=d.Ru,
            G_u=np.zeros((0, 1)), G_x=np.zeros((0, d.n)), bound=np.zeros(0),
            state_scale=d.state_scale, input_scale=d.input_scale,
        )  # fmt: skip
        sol = GeneralLMI(data).solve(x)
        assert sol.has_solution is feasible, (factor, sol.cvxpy_status)


def test_an_uncontrollable_mode_bounds_the_decrease_margin(problem) -> None:
    design = ship_lmi_design(problem, W=0.0, eps=1e-3, surge=True, box=False)
    d = design.data
    lam = d.A[0, 0]  # the surge mode: no rudder entry, no coupling at straight running
    assert d.B[0, 0] == 0.0 and not np.any(d.A[0, 1:]) and not np.any(d.A[1:, 0])
    rng = np.random.default_rng(6)
    for eps in (1e-3, 1e-2):
        for _ in range(5):
            L = rng.standard_normal((d.n, d.n))
            F = rng.standard_normal((1, d.n))
            margin = decrease_margin(d.A, d.B, 0 * d.W, eps, L @ L.T + np.eye(d.n), F)
            assert margin >= (1 + eps) * lam**2 * (1 - 1e-9)


def test_rrd_rmpc_offline_conforms_and_its_ellipsoids_nest(problem) -> None:
    c = RRDScheduledRobustMPC(problem)
    check_ship_controller(c, problem, n_steps=10, seed=2)
    assert c.n_ellipsoids == len(c.schedule) == 8
    for Qa, Qb in zip(c.ellipsoids[:-1], c.ellipsoids[1:], strict=True):
        assert np.min(np.linalg.eigvalsh(Qa - Qb)) >= -TOL * np.max(np.abs(Qa))
    for Q, F in zip(c.ellipsoids, c.F, strict=True):
        assert np.sqrt(F @ Q @ F) <= problem.limits.rudder_max * (1 + TOL)
    z = c.design_state(sample_states(problem, 1, 0)[0])
    F, info = c.gain(z)
    inside = [i for i, P in enumerate(c.P) if z @ P @ z <= 1]
    assert info["outside"] is (not inside)


def test_rrd_rmpc_offline_with_a_remainder_too_large_runs_on_its_lq_fallback(problem) -> None:
    c = RRDScheduledRobustMPC(problem, W=0.01, schedule=(from_deg(2.0), from_deg(0.5)))
    assert c.n_ellipsoids == 0
    assert [row["status"] for row in c.table] == ["infeasible", "infeasible"]
    x = sample_states(problem, 1, 0)[0]
    result = c.step(x, 0.0)
    assert result.status is Status.INFEASIBLE and result.info["fallback"] == "lq"
    z = c.design_state(x)
    servo, step = z[c.design.states.index("delta")], problem.limits.rudder_step
    expected = np.clip(-c.K_lqr @ z, servo - step, servo + step)
    expected = np.clip(expected, -problem.limits.rudder_max, problem.limits.rudder_max)
    assert result.u[0] == pytest.approx(float(expected[0]), abs=1e-12)


def test_the_ship_lmi_study_refuses_a_scenario_of_the_1dof_plant(capsys) -> None:
    from finroll.studies.ship_lmi import main

    assert main(["--scenario", "paper"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "son-nomoto" in err[0]
