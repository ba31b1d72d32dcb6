"""``mpc-qp`` (linear MPC on DAQP, proxqp or OSQP) and the shared MPC pieces.

Reference values come from independent computations in the tests: the discrete LQR gain
(scipy ``solve_discrete_are``), the unconstrained optimum with a known disturbance by
condensed least squares, the hard-constrained QP re-stated in cvxpy and solved by Clarabel,
and the sparse QP solved by OSQP to 1e-10 (for the condensed one).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from finroll.controllers.base import ControlProblem, Limits, Status, StepResult
from finroll.controllers.checker import check_controller
from finroll.controllers.mpc.linear import QP_SOLVERS, LinearMPC
from finroll.controllers.mpc.osqp import osqp_status
from finroll.controllers.mpc.problem import Plan, clip_command, shift_index
from finroll.errors import ParameterError, UnknownNameError
from finroll.plant.params import preset
from finroll.scenario import load_scenario
from finroll.simulation.harness import SimResult, simulate
from finroll.units import from_deg

Q_PAPER = np.diag([1.0, 0.1, 0.1])
R_PAPER = 0.01


def _lqr_gain(problem: ControlProblem) -> np.ndarray:
    A, B = problem.linear.A, problem.linear.B
    P = solve_discrete_are(A, B, Q_PAPER, np.array([[R_PAPER]]))
    return np.linalg.solve(R_PAPER + B.T @ P @ B, B.T @ P @ A).ravel()


def _wide_limits(name: str) -> ControlProblem:
    """Limits so wide that no constraint is active near the origin."""
    return ControlProblem(preset(name).replace(alpha_sat=1.5, slew=100.0, alpha_stall=1.5))


@pytest.mark.parametrize("solver", QP_SOLVERS)
@pytest.mark.parametrize("preset_name", ["paper-printed", "paper-consistent"])
def test_unconstrained_first_move_is_the_lqr_move(preset_name: str, solver: str) -> None:
    problem = _wide_limits(preset_name)
    K = _lqr_gain(problem)
    tight = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000}
    mpc = LinearMPC(problem, N=100, solver=solver, weights="paper", **tight)
    for x in (
        np.array([from_deg(1.0), 0.0, 0.0]),
        np.array([from_deg(-0.5), from_deg(0.3), from_deg(0.2)]),
    ):
        mpc.reset(x)
        result = mpc.step(x, 0.0)
        assert result.status is Status.OK
        assert result.u == pytest.approx(-K @ x, rel=1e-4)


@pytest.mark.parametrize("solver", QP_SOLVERS)
def test_preview_enters_through_E(solver: str) -> None:
    """With a known wave moment the first move is the condensed least-squares optimum."""
    N, Ts = 15, 0.5
    params = preset("paper-printed").replace(alpha_sat=1.5, slew=100.0, alpha_stall=1.5)
    d_of = lambda t, n: 3e7 * np.cos(0.42 * (t + Ts * np.arange(n)))  # noqa: E731  [N m]
    problem = ControlProblem(params, Ts=Ts, preview=d_of)
    A, B, E = problem.linear.A, problem.linear.B, problem.linear.E
    P = solve_discrete_are(A, B, Q_PAPER, np.array([[R_PAPER]]))
    x0, t0 = np.array([from_deg(2.0), 0.0, 0.0]), 3.0
    d = d_of(t0, N)
    # x_k = A^k x0 + sum_j A^(k-1-j) (B u_j + E d_j), k = 0..N
    Sx = np.vstack([np.linalg.matrix_power(A, k) for k in range(N + 1)])
    Su, Sd = np.zeros((3 * (N + 1), N)), np.zeros((3 * (N + 1), N))
    for k in range(1, N + 1):
        for j in range(k):
            Ak = np.linalg.matrix_power(A, k - 1 - j)
            Su[3 * k : 3 * k + 3, j] = (Ak @ B).ravel()
            Sd[3 * k : 3 * k + 3, j] = (Ak @ E).ravel()
    W = np.zeros((3 * (N + 1), 3 * (N + 1)))
    for k in range(N):
        W[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = Q_PAPER
    W[3 * N :, 3 * N :] = P
    H = Su.T @ W @ Su + R_PAPER * np.eye(N)
    U = -np.linalg.solve(H, Su.T @ W @ (Sx @ x0 + Sd @ d))
    U0 = -np.linalg.solve(H, Su.T @ W @ (Sx @ x0))
    assert abs(U[0] - U0[0]) > 0.1 * abs(U0[0])  # the preview matters here
    opts = {"N": N, "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000, "weights": "paper"}
    opts["solver"] = solver
    with_preview = LinearMPC(problem, preview=True, **opts)
    without = LinearMPC(problem, **opts)
    for mpc, expected in ((with_preview, U[0]), (without, U0[0])):
        mpc.reset(x0, t0)
        assert mpc.step(x0, t0).u == pytest.approx(expected, rel=1e-6)


def _cvxpy_first_move(problem: ControlProblem, x0: np.ndarray, u_prev: float, N: int) -> float:
    """The MPC problem with a HARD stall constraint, stated independently in cvxpy."""
    cp = pytest.importorskip("cvxpy")
    lin, lim, Ts = problem.linear, problem.limits, problem.Ts
    P = solve_discrete_are(lin.A, lin.B, Q_PAPER, np.array([[R_PAPER]]))
    c = lin.C[3]
    X, U = cp.Variable((N + 1, 3)), cp.Variable(N)
    cons = [X[0] == x0, cp.abs(U) <= lim.alpha_sat, cp.abs(U[0] - u_prev) <= lim.slew * Ts]
    cons += [cp.abs(cp.diff(U)) <= lim.slew * Ts]
    cost = cp.quad_form(X[N], P)
    for k in range(N):
        cons += [X[k + 1] == lin.A @ X[k] + lin.B[:, 0] * U[k]]
        cons += [cp.abs(X[k + 1, 2]) <= lim.alpha_sat, cp.abs(c @ X[k + 1]) <= lim.alpha_stall]
        cost += cp.quad_form(X[k], Q_PAPER) + R_PAPER * cp.square(U[k])
    prob = cp.Problem(cp.Minimize(cost), cons)
    prob.solve(solver="CLARABEL")
    assert prob.status == "optimal"
    return float(U.value[0])


@pytest.mark.parametrize("solver", QP_SOLVERS)
def test_active_stall_limit_is_exact_penalty_and_matches_hard_qp(solver: str) -> None:
    """Where the stall limit binds but can be met, the slack stays zero (exact penalty) and
    the first move equals the hard-constrained optimum."""
    problem = ControlProblem(preset("paper-printed").replace(alpha_stall=0.25))
    x0 = np.array([0.26918967, -0.04516045, -0.05367149])
    u_prev = float(x0[2])
    expected = _cvxpy_first_move(problem, x0, u_prev, N=20)
    for weight in (10.0, 100.0):
        mpc = LinearMPC(
            problem,
            slack_weight=weight,
            solver=solver,
            eps_abs=1e-9,
            eps_rel=1e-9,
            max_iter=100_000,
            weights="paper",
        )
        mpc.reset(x0)
        mpc.u_prev = u_prev
        result = mpc.step(x0, 0.0)
        assert result.status is Status.OK
        assert result.info["alpha_e_pred_max"] == pytest.approx(0.25, abs=1e-7)  # active
        assert result.info["slack_max"] < 1e-9
        assert result.u == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("solver", QP_SOLVERS)
def test_unreachable_stall_limit_uses_slack_not_infeasible(solver: str) -> None:
    """A roll rate the fin cannot cancel within one sample: the QP stays feasible, reports
    the slack and turns the fin against the flow angle as fast as the rate limit allows."""
    problem = ControlProblem(preset("paper-printed").replace(alpha_stall=0.05))
    x0 = np.array([0.0, 0.2, 0.0])  # alpha_e(x0) = -atan(R_f p / V) = -0.31 rad
    mpc = LinearMPC(problem, weights="paper", solver=solver)
    mpc.reset(x0)
    result = mpc.step(x0, 0.0)
    assert result.status is Status.OK
    assert result.info["slack_first"] > 0.05
    assert result.u == pytest.approx(problem.limits.command_step(problem.Ts), abs=1e-9)


def test_rate_limit_is_measured_from_the_last_applied_command() -> None:
    problem = ControlProblem(preset("paper-printed"))
    du = problem.limits.command_step(problem.Ts)
    mpc = LinearMPC(problem, weights="paper")
    x = np.array([from_deg(15.0), from_deg(3.0), 0.0])
    mpc.reset(x)
    u = [mpc.step(x, 0.5 * k).u for k in range(3)]
    assert abs(u[0]) <= du + 1e-12
    assert np.all(np.abs(np.diff(u)) <= du + 1e-12)
    mpc.u_prev = problem.limits.alpha_sat  # as if the last command had been +alpha_sat
    assert mpc.step(x, 2.0).u >= problem.limits.alpha_sat - du - 1e-12


class ZeroFin:
    """Fins held at zero (the passive ship), independent of the baselines module."""

    name = "zero-fin"
    Ts = 0.5  # s: the sample time of both scenarios here

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        pass

    def step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(0.0, wall_time=1e-9)


def _closed_loop_checks(result: SimResult, problem: ControlProblem) -> dict[str, float]:
    """Limits at every step; stall use reported. Returns the numbers the tests compare."""
    lim, Ts = problem.limits, problem.Ts
    assert result.error is None
    assert np.all(np.abs(result.u) <= lim.alpha_sat + 1e-12)
    steps = np.abs(np.diff(np.concatenate([[0.0], result.u])))
    assert np.all(steps <= lim.slew * Ts + 1e-12)
    slack = np.array([info["slack_max"] for info in result.info])
    assert np.all(np.isfinite(slack)) and np.all(slack >= 0.0)
    steady = result.t >= result.transient
    return {
        "rms_roll": float(np.sqrt(np.mean(result.x[steady, 0] ** 2))),
        "stall_violations": int(np.sum(np.abs(result.alpha_e) > lim.alpha_stall)),
        "slack_steps": int(np.sum(slack > 1e-8)),
        "failures": int(np.sum(result.status != "ok")),
    }


@pytest.mark.parametrize(("scenario", "duration"), [("paper", None), ("ss6", 300.0)])
def test_closed_loop_respects_limits_and_beats_passive(scenario: str, duration: float) -> None:
    sc = load_scenario(scenario)
    if duration is not None:
        sc = sc.replace(duration=duration)
    problem = sc.control_problem()
    numbers = _closed_loop_checks(simulate(LinearMPC(problem, weights="paper"), sc), problem)
    passive = simulate(ZeroFin(), sc)
    rms_passive = float(np.sqrt(np.mean(passive.x[passive.t >= sc.transient, 0] ** 2)))
    assert numbers["failures"] == 0
    assert numbers["stall_violations"] == 0  # these seas stay far from stall
    assert numbers["slack_steps"] == 0
    # the paper's resonant wave: fins take about 10 % off; ss6: at least no worse
    factor = 0.95 if scenario == "paper" else 1.0
    assert numbers["rms_roll"] <= factor * rms_passive


#: Largest share of the cold-start iterations a warm start may need (measured on the first
#: 100 s of ``paper``: OSQP 37.7 against 96.0 ADMM iterations, DAQP 1.1 against 21.0
#: active-set changes), and how far apart the two closed loops' commands may be [rad]: OSQP's
#: stopping tolerance; DAQP ends on the exact minimiser of its active set either way.
WARM_SHARE = {"osqp": (0.5, 1e-6), "daqp": (0.2, 1e-12)}


@pytest.mark.parametrize("solver", sorted(WARM_SHARE))
def test_warm_start_cuts_iterations(solver: str) -> None:
    sc = load_scenario("paper").replace(duration=100.0, transient=0.0)
    problem = sc.control_problem()
    warm = simulate(LinearMPC(problem, warm_start=True, weights="paper", solver=solver), sc)
    cold = simulate(LinearMPC(problem, warm_start=False, weights="paper", solver=solver), sc)
    it_warm, it_cold = np.mean(warm.iterations), np.mean(cold.iterations)
    share, atol = WARM_SHARE[solver]
    assert it_warm < share * it_cold
    assert np.allclose(warm.u, cold.u, atol=atol, rtol=0.0)  # same solutions either way


def test_dense_step_only_updates_vectors() -> None:
    """Per step only the linear cost and the bounds reach DAQP: H and the rows are set once
    (one factorisation for the controller's life)."""
    problem = ControlProblem(preset("paper-printed"))
    mpc = LinearMPC(problem, weights="paper")
    model = mpc._dense.model
    calls: list[str] = []

    class Recorder:
        def update(self, **kwargs):
            calls.extend(k for k, v in kwargs.items() if v is not None)
            return model.update(**kwargs)

        def solve(self):
            calls.append("solve")
            return model.solve()

    mpc._dense.model = Recorder()
    x = np.array([from_deg(5.0), 0.0, 0.0])
    mpc.reset(x)
    for k in range(3):
        mpc.step(x, 0.5 * k)
    assert set(calls) == {"f", "bupper", "blower", "sense", "solve"}
    assert calls.count("sense") == 1  # the first step after reset starts from no active set


def test_step_only_updates_vectors() -> None:
    """Per step only l and u reach OSQP: no setup, no matrix update (no refactorisation)."""
    problem = ControlProblem(preset("paper-printed"))
    mpc = LinearMPC(problem, weights="paper", solver="osqp")
    calls: list[str] = []
    mpc._solver.setup = lambda *a, **k: calls.append("setup")  # type: ignore[method-assign]
    ext = mpc._osqp.ext
    assert ext is not None  # osqp 1.x: the direct path is the one in use

    class Recorder:
        def __getattr__(self, name):
            calls.append(name)
            return getattr(ext, name)

        def update_data_vec(self, **kwargs):
            calls.extend(k for k, v in kwargs.items() if v is not None)
            return ext.update_data_vec(**kwargs)

    mpc._osqp.ext = Recorder()
    x = np.array([from_deg(5.0), 0.0, 0.0])
    mpc.reset(x)
    for k in range(3):
        mpc.step(x, 0.5 * k)
    assert set(calls) == {"l", "u", "warm_start", "solve", "info", "solution"}


def test_direct_osqp_equals_the_public_api() -> None:
    """The direct extension calls and osqp's public methods give the same closed loop."""
    sc = load_scenario("paper").replace(duration=20.0, transient=0.0)
    direct = LinearMPC(sc.control_problem(), solver="osqp")
    public = LinearMPC(sc.control_problem(), solver="osqp")
    public._osqp.ext = None  # the fallback for an osqp without the extension object
    a, b = simulate(direct, sc), simulate(public, sc)
    assert np.array_equal(a.u, b.u)


def test_dense_solver_failure_applies_the_shifted_plan() -> None:
    problem = ControlProblem(preset("paper-printed"))
    mpc = LinearMPC(problem, weights="paper")
    x = np.array([from_deg(10.0), 0.0, 0.0])
    mpc.reset(x)
    first = mpc.step(x, 0.0)
    plan = mpc._plan.inputs.copy()
    model = mpc._dense.model

    class IterationLimit:
        def update(self, **kwargs):
            return model.update(**kwargs)

        def solve(self):
            v, fval, _, info = model.solve()
            return v, fval, -4, info  # DAQP's iteration limit

    mpc._dense.model = IterationLimit()
    failed = mpc.step(x, 0.5)
    assert failed.status is Status.FAILED and failed.info["fallback"]
    assert failed.info["qp_status"] == "-4"
    assert failed.u == pytest.approx(clip_command(plan[1], first.u, problem.limits, problem.Ts))


def test_solver_failure_applies_the_shifted_plan() -> None:
    problem = ControlProblem(preset("paper-printed"))
    mpc = LinearMPC(problem, weights="paper", solver="osqp")
    x = np.array([from_deg(10.0), 0.0, 0.0])
    mpc.reset(x)
    first = mpc.step(x, 0.0)
    plan = mpc._plan.inputs.copy()
    info = SimpleNamespace(
        status_val=11,
        status="unsolved",
        iter=0,
        update_time=0.0,
        solve_time=0.0,
        polish_time=0.0,
        obj_val=np.nan,
    )
    nan = SimpleNamespace(x=np.full(mpc.qp.n, np.nan), y=np.full(mpc.qp.m, np.nan), info=info)
    mpc._solver.solve = lambda raise_error=False: nan  # type: ignore[method-assign]
    mpc._osqp.ext = None  # through the public solve above
    failed = mpc.step(x, 0.5)
    assert failed.status is Status.FAILED and failed.info["fallback"]
    assert failed.u == pytest.approx(clip_command(plan[1], first.u, problem.limits, problem.Ts))


def test_options_are_checked() -> None:
    problem = ControlProblem(preset("paper-printed"))
    with pytest.raises(UnknownNameError, match="eps_abs"):
        LinearMPC(problem, eps_ab=1e-6, weights="paper")
    bad_options = [
        {"N": 0},
        {"N": 2.5},
        {"rho": 0.0},
        {"weights": {"Q": np.eye(3), "R": 0.0}},
        {"weights": {"Q": np.eye(2), "R": 0.01}},
        {"weights": {"Q": -np.eye(3), "R": 0.01}},
        {"weights": "energy"},
        {"slack_weight": -1.0},
        {"eps_abs": 0.0},
        {"max_iter": 0},
        {"preview": 1},
        {"solver": "cvxopt"},
    ]
    for bad in bad_options:
        with pytest.raises(ParameterError):
            LinearMPC(problem, **bad)


@pytest.mark.parametrize("solver", QP_SOLVERS)
@pytest.mark.parametrize("warm_start", [True, False])
def test_conformance(warm_start: bool, solver: str) -> None:
    problem = ControlProblem(preset("paper-consistent"))
    mpc = LinearMPC(problem, warm_start=warm_start, weights="paper", solver=solver)
    check_controller(mpc, problem)


# mpc_common -------------------------------------------------------------------------------
def test_shift_index_moves_stages_and_repeats_the_last() -> None:
    idx = shift_index([(3, 2), (2, 1)])
    v = np.array([0, 1, 10, 11, 20, 21, 100, 101])
    assert v[idx].tolist() == [10, 11, 20, 21, 20, 21, 101, 101]


def test_clip_command_and_plan_fallback() -> None:
    lim = Limits(alpha_sat=0.3, slew=0.2, alpha_stall=0.6)
    assert clip_command(0.5, 0.25, lim, 0.5) == pytest.approx(0.3)
    assert clip_command(-0.5, 0.25, lim, 0.5) == pytest.approx(0.15)
    plan = Plan()
    assert plan.fallback(0.0, lim, 0.5) == 0.0  # no plan: zero
    plan.store(np.array([0.1, 0.2, 0.3]))
    assert plan.fallback(0.0, lim, 0.5) == pytest.approx(0.1)  # u_1 clipped to 0 + 0.1
    assert plan.fallback(0.1, lim, 0.5) == pytest.approx(0.2)
    assert plan.fallback(0.2, lim, 0.5) == pytest.approx(0.1)  # plan exhausted: towards 0


def test_osqp_status_mapping() -> None:
    assert osqp_status(1, 0.0) is Status.OK
    assert osqp_status(2, 0.0) is Status.INACCURATE
    assert osqp_status(7, 0.0) is Status.INACCURATE
    assert osqp_status(3, 0.0) is Status.INFEASIBLE
    assert osqp_status(5, 0.0) is Status.FAILED
    assert osqp_status(1, float("nan")) is Status.FAILED


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
@pytest.mark.parametrize("scenario", ["paper", "paper-consistent"])
def test_tiny_input_weight_solves_accurately(scenario: str, solver: str) -> None:
    """Issue 13: Q = diag(1, 1, 0), R = 1e-6 left 36 (paper) and 51 (paper-consistent) of 400
    steps "solved inaccurate" or at the iteration limit before the QP was scaled; now <= 1."""
    sc = load_scenario(scenario)
    tiny = {"Q": np.diag([1.0, 1.0, 0.0]), "R": 1e-6}
    controller = LinearMPC(sc.control_problem(), weights=tiny, solver=solver)
    result = simulate(controller, sc)
    assert result.n_steps == 400
    assert np.count_nonzero(result.status != "ok") <= 1  # measured: 0 and 1


def test_scaled_qp_is_the_same_problem() -> None:
    """The scaled QP, mapped back, has the unscaled QP's solution (both solved to 1e-10)."""
    import osqp

    sc = load_scenario("paper")
    tight = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000}
    tiny = {"Q": np.diag([1.0, 1.0, 0.0]), "R": 1e-6}
    controller = LinearMPC(sc.control_problem(), weights=tiny, solver="osqp", **tight)
    x = np.asarray(sc.x0, dtype=float)
    controller.reset(x)
    u = controller.step(x, 0.0).info
    qp = controller.qp
    qp.set_x0(x)
    qp.set_u_prev(x[2] / controller.problem.params.K_dc)  # reset's u_prev
    plain = osqp.OSQP()
    plain.setup(qp.P, qp.q, qp.A, qp.l, qp.u, verbose=False, polishing=True, **tight)
    z = plain.solve().x
    z_scaled = controller.scaling.d * controller._osqp.solve().x
    assert np.abs(z_scaled[qp.iu] - z[qp.iu]).max() <= 1e-6  # [rad]
    assert u["cost"] == pytest.approx(plain.solve().info.obj_val, rel=1e-6)


#: RMS roll after the transient [deg] of mpc-qp before its QP was scaled (issue 13/15):
#: ``rms_roll_ss_deg`` in ``tests/data/behaviour_lock.json`` as written at commit acfc0cc.
RMS_BEFORE_SCALING = {"paper": 10.239855147183889, "ss6": 2.4687472272677056}


@pytest.mark.slow
@pytest.mark.parametrize("scenario", sorted(RMS_BEFORE_SCALING))
def test_scaled_closed_loop_within_half_a_percent_of_before(scenario: str) -> None:
    from finroll.simulation.comparison import run_comparison

    paper = {"mpc-qp": {"weights": "paper"}}  # the weights the numbers were taken with
    run = run_comparison(scenario, ["mpc-qp"], options=paper).runs["mpc-qp"]
    assert run.metrics["rms_roll_ss_deg"] == pytest.approx(RMS_BEFORE_SCALING[scenario], rel=5e-3)


# the condensed QP (solver = daqp, proxqp) -----------------------------------------------------
def test_condensed_qp_has_the_sparse_qps_minimiser() -> None:
    """At states with active rate, magnitude and stall rows (and a preview), the condensed QP
    solved by DAQP, mapped back to states, inputs and slacks, is the sparse QP's minimiser
    solved by OSQP to 1e-10 (an independent solver on the other form), and its cost the
    sparse objective."""
    import osqp

    from finroll.controllers.mpc.qp_scaling import bryson_scaling
    from finroll.controllers.mpc.sparse_qp import SparseQP

    params = preset("paper-printed").replace(alpha_stall=0.25)
    d_of = lambda t, n: 4e7 * np.sin(0.5 * (t + 0.5 * np.arange(n)))  # noqa: E731  [N m]
    problem = ControlProblem(params, preview=d_of)
    mpc = LinearMPC(problem, weights="paper", preview=True)
    qp = SparseQP(mpc.mpc)
    sc = bryson_scaling(qp, problem.params.natural_frequency)
    P, q, A = sc.matrices(qp)
    for x0, u_prev, t in (
        (np.array([0.27, -0.045, -0.054]), -0.054, 0.0),
        (np.array([from_deg(15.0), from_deg(3.0), 0.2]), 0.35, 4.0),
    ):
        mpc.reset(x0, t)
        mpc.u_prev = u_prev
        result = mpc.step(x0, t)
        assert result.status is Status.OK
        qp.set_x0(x0)
        qp.set_u_prev(u_prev)
        qp.set_affine(np.outer(problem.linear.E[:, 0], d_of(t, mpc.mpc.N)))
        ref = osqp.OSQP()
        ref.setup(P, q, A, sc.e * qp.l, sc.e * qp.u, verbose=False, eps_abs=1e-10,
                  eps_rel=1e-10, max_iter=200_000, polishing=True)  # fmt: skip
        sol = ref.solve(raise_error=False)
        assert sol.info.status_val == 1
        z = sc.d * sol.x
        got = mpc.condensed.primal(mpc._dense.model.solve()[0], x0, d_of(t, mpc.mpc.N))
        assert np.abs(got - z).max() <= 1e-7  # [rad, rad/s]: OSQP's tolerance, scaled
        assert result.info["cost"] == pytest.approx(sol.info.obj_val / sc.c, rel=1e-7)
        assert result.info["alpha_e_pred_max"] == pytest.approx(0.25, abs=1e-6)  # binding


def _roll_gap(scenario: str, a: dict, b: dict) -> tuple[float, float]:
    """Largest roll and fin-angle differences [rad] of two mpc-qp closed loops."""
    sc = load_scenario(scenario)
    ra = simulate(LinearMPC(sc.control_problem(), **a), sc)
    rb = simulate(LinearMPC(sc.control_problem(), **b), sc)
    assert ra.n_steps == rb.n_steps == sc.n_steps
    gap = np.abs(ra.x - rb.x).max(axis=0)
    return float(gap[0]), float(gap[2])


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["paper", "ss6"])
def test_daqp_closed_loop_within_1e6_rad_of_osqp(scenario: str) -> None:
    """Issue 24: the DAQP default keeps OSQP's closed loop (the default before it) within
    1e-6 rad of roll (measured: 3.3e-7 on paper, 4.0e-8 on ss6; the fin angle 5.7e-6 and
    1.5e-5 rad, OSQP's own distance from the exact minimiser, see the next test)."""
    roll, _ = _roll_gap(scenario, {"solver": "daqp"}, {"solver": "osqp"})
    assert roll <= 1e-6


@pytest.mark.slow
def test_daqp_closed_loop_is_the_exact_qp_solution() -> None:
    """DAQP's closed loop is that of OSQP solved to 1e-10 (measured: 1.3e-10 rad of roll,
    3.6e-9 of fin angle on paper), where OSQP at its 1e-6 is 3.3e-7 and 5.7e-6 from it."""
    tight = {"solver": "osqp", "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000}
    roll, fin = _roll_gap("paper", {"solver": "daqp"}, tight)
    assert roll <= 1e-8 and fin <= 1e-7
