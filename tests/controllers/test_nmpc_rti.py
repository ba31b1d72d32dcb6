"""``nmpc-rti``: real-time iteration NMPC (one Gauss-Newton SQP step per sample; DAQP on the
condensed QP by default, OSQP on the sparse one with ``solver = "osqp"``).

The reference is the fully converged NMPC (``nmpc-ipopt``) on the same problem: one SQP step
per sample along the shifted trajectory must track it closely in closed loop.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

import finroll.controllers.mpc.jit as jit_module
from finroll.controllers.base import ControlProblem, Status
from finroll.controllers.checker import check_controller
from finroll.controllers.mpc.linear import LinearMPC
from finroll.controllers.mpc.nmpc import NonlinearMPC
from finroll.controllers.mpc.nmpc_rti import (
    REFINE_EPS,
    RealTimeIterationMPC,
    RTIOptions,
    prediction_map,
    stage_linearization,
)
from finroll.errors import ParameterError, UnknownNameError
from finroll.plant.params import preset
from finroll.scenario import Scenario, load_scenario
from finroll.simulation.harness import SimResult, simulate
from finroll.units import from_deg


def test_stage_linearization_at_the_origin_is_the_linear_model() -> None:
    problem = ControlProblem(preset("paper-printed"))
    lin = problem.linear
    out = np.asarray(stage_linearization(problem)(np.zeros(8))).ravel()
    assert np.allclose(out[0:3], 0.0, atol=1e-15)  # F(0, 0, 0) = 0
    A, B = out[3:12].reshape(3, 3, order="F"), out[12:15]
    # the lag row is the exact zero-order hold of T_e alpha_m' + alpha_m = K_dc u
    lag, K_dc = math.exp(-problem.Ts / problem.params.T_e), problem.params.K_dc
    assert A[2] == pytest.approx([0.0, 0.0, lag], abs=1e-15)
    assert B[2] == pytest.approx(K_dc * (1 - lag), rel=1e-14)
    # and the whole map is the exact ZOH of the continuous linearisation (expm) to RK4-4's
    # roll error (measured 9e-8 relative); the 8-substep RK4 map is off by its lag error, 2e-5
    lc = problem.linear_continuous
    M = np.zeros((4, 4))
    M[:3, :3], M[:3, 3] = lc.A, lc.B[:, 0]
    zoh = expm(M * problem.Ts)
    assert np.abs(A - zoh[:3, :3]).max() <= 1e-6 * np.abs(zoh[:3, :3]).max()
    assert np.abs(B - zoh[:3, 3]).max() <= 1e-6 * np.abs(zoh[:3, 3]).max()
    assert np.abs(lin.A - zoh[:3, :3]).max() > 1e-5 * np.abs(zoh[:3, :3]).max()
    assert out[15] == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(out[16:19], problem.c_alpha_e, rtol=1e-12)


def test_stage_linearization_away_from_the_origin_matches_finite_differences() -> None:
    problem = ControlProblem(preset("paper-printed"))
    F = prediction_map(problem)
    x, u, d = np.array([0.3, -0.1, 0.2]), 0.1, 2e7
    v = np.concatenate([x, [u, d], x])
    out = np.asarray(stage_linearization(problem)(v)).ravel()
    A = out[3:12].reshape(3, 3, order="F")
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (np.asarray(F(x + e, u, d)) - np.asarray(F(x - e, u, d))).ravel() / (2 * h)
        assert np.allclose(A[:, j], fd, rtol=1e-6, atol=1e-9)
    assert np.allclose(out[0:3] + A @ x + out[12:15] * u, np.asarray(F(x, u, d)).ravel())


def test_stage_linearization_reverse_mode_matches_forward_mode_with_fewer_instructions() -> None:
    problem = ControlProblem(preset("paper-printed"))
    v = ca.SX.sym("v", 8)
    Fx = prediction_map(problem)(v[0:3], v[3], v[4])
    forward = ca.Function("fwd", [v], [ca.jacobian(Fx, v[0:4])])  # CasADi's default choice
    stage = stage_linearization(problem)
    rng = np.random.default_rng(3)
    for _ in range(5):
        point = np.concatenate([rng.normal(scale=0.2, size=4), [3e7 * rng.normal()], np.zeros(3)])
        out = np.asarray(stage(point)).ravel()
        J = np.asarray(forward(point))
        assert np.allclose(out[3:12].reshape(3, 3, order="F"), J[:, 0:3], rtol=1e-12, atol=1e-15)
        assert np.allclose(out[12:15], J[:, 3], rtol=1e-12, atol=1e-15)
    assert stage.n_instructions() < 0.75 * forward.n_instructions()  # measured: 2287 vs 3438


def test_qp_data_gathers_equal_the_plain_construction() -> None:
    """Stage inputs from the shifted trajectory and ``Ax`` as SparseQP.update_matrices builds it."""
    problem = ControlProblem(preset("paper-printed"))
    rti = RealTimeIterationMPC(problem, weights="paper", solver="osqp")
    qp, N = rti.qp, rti.mpc.N
    x = np.array([from_deg(10.0), from_deg(-2.0), from_deg(5.0)])
    rti.reset(x)
    rng = np.random.default_rng(7)
    z = rti._z + rng.normal(scale=1e-2, size=qp.n)
    rti._z = z
    Ax = rti._linearize(x, 0.0).copy()
    X = z[: 3 * (N + 1)].reshape(N + 1, 3)
    V = np.zeros((8, N))
    V[0:3] = X[:N].T
    V[0:3, 0] = x  # stage 0 at the measured state
    V[3] = z[qp.iu]
    V[5:8] = X[1:].T
    out = np.asarray(stage_linearization(problem).map(N)(V))
    expected = qp.update_matrices(
        out[3:12].ravel(order="F"), out[12:15].ravel(order="F"), out[16:19].ravel(order="F")
    )
    assert np.array_equal(Ax, expected)
    assert Ax.size == qp.A.nnz
    assert np.array_equal(qp.l[3 : 3 * (N + 1)], out[0:3].ravel(order="F"))


def test_small_roll_first_move_matches_linear_mpc() -> None:
    problem = ControlProblem(preset("paper-printed"))
    x = np.array([from_deg(1.0), 0.0, 0.0])
    rti = RealTimeIterationMPC(
        problem, eps_abs=1e-10, eps_rel=1e-10, max_iter=100_000, weights="paper", solver="osqp"
    )
    qp = LinearMPC(problem, eps_abs=1e-10, eps_rel=1e-10, max_iter=100_000, weights="paper")
    rti.reset(x)
    qp.reset(x)
    assert rti.step(x, 0.0).u == pytest.approx(qp.step(x, 0.0).u, rel=1e-3)


def _run(controller_cls: type, sc: Scenario, **options) -> SimResult:
    problem = sc.control_problem()
    result = simulate(controller_cls(problem, **{"weights": "paper", **options}), sc)
    lim, Ts = problem.limits, problem.Ts
    assert result.error is None
    assert np.all(np.abs(result.u) <= lim.alpha_sat + 1e-12)
    steps = np.abs(np.diff(np.concatenate([[0.0], result.u])))
    assert np.all(steps <= lim.slew * Ts + 1e-12)
    slack = np.array([info["slack_max"] for info in result.info])
    assert np.all(np.isfinite(slack)) and np.all(slack >= 0.0)
    return result


def _rms(result: SimResult) -> float:
    return float(np.sqrt(np.mean(result.x[result.t >= result.transient, 0] ** 2)))


@pytest.mark.parametrize(
    ("scenario", "changes"),
    [
        ("paper", {}),
        ("ss6", {"duration": 300.0}),
        # stall limit lowered so that it binds: the nonlinear alpha_e constraint is exercised
        ("paper", {"duration": 100.0, "transient": 0.0, "overrides": {"alpha_stall": 0.25}}),
    ],
)
def test_closed_loop_tracks_ipopt(scenario: str, changes: dict) -> None:
    sc = load_scenario(scenario).replace(**changes)
    rti = _run(RealTimeIterationMPC, sc)
    ipopt = _run(NonlinearMPC, sc)
    assert np.all(rti.status == "ok")
    assert _rms(rti) == pytest.approx(_rms(ipopt), rel=0.02)
    stall = sc.control_problem().limits.alpha_stall
    violation = np.abs(rti.alpha_e) - stall
    if "overrides" in changes:  # soft limit, model mismatch: small excursions, reported
        assert np.max(violation) < 0.02
        assert np.mean(np.abs(rti.alpha_e) > stall + 1e-3) < 0.25
    else:
        assert np.all(violation < 0.0)
    # OSQP's update_time of the first step also holds reset's rho update (a refactorisation
    # made before the step's clock starts): from the second step on it is inside the step
    assert np.all(rti.solver_time[1:] <= rti.wall_time[1:] + 5e-5)
    assert all(info["linearize_time"] > 0.0 for info in rti.info)


def test_warm_start_cuts_iterations() -> None:
    sc = load_scenario("paper").replace(duration=100.0, transient=0.0)
    warm = _run(RealTimeIterationMPC, sc, warm_start=True, solver="osqp")
    cold = _run(RealTimeIterationMPC, sc, warm_start=False, solver="osqp")
    assert np.mean(warm.iterations) < 0.5 * np.mean(cold.iterations)  # measured: 15 vs 145
    assert np.allclose(warm.u, cold.u, atol=1e-6)


def test_step_updates_matrix_values_and_vectors_only() -> None:
    problem = ControlProblem(preset("paper-printed"))
    rti = RealTimeIterationMPC(problem, weights="paper", solver="osqp")
    calls: list[str] = []
    solver = rti._solver
    solver.setup = lambda *a, **k: calls.append("setup")  # type: ignore[method-assign]
    original = solver.update

    def update(**kwargs):
        calls.extend(kwargs)
        return original(**kwargs)

    solver.update = update  # type: ignore[method-assign]
    x = np.array([from_deg(12.0), 0.0, 0.0])
    rti.reset(x)
    for k in range(3):
        assert rti.step(x, 0.5 * k).status is Status.OK
    assert "setup" not in calls and set(calls) == {"Ax", "l", "u"}


def test_options_are_checked() -> None:
    problem = ControlProblem(preset("paper-printed"))
    with pytest.raises(UnknownNameError, match="polishing"):
        RealTimeIterationMPC(problem, polish=True, weights="paper")
    bad_options: list[dict[str, Any]] = [
        {"polishing": "yes"},
        {"eps_rel": -1.0},
        {"warm_start": None},
        {"jit": "yes"},
        {"scaling": -1},
        {"scaling": 2.5},
        {"scaling": True},
    ]
    for bad in bad_options:
        with pytest.raises(ParameterError):
            RealTimeIterationMPC(problem, **bad)


def _stall_case() -> Scenario:
    return load_scenario("paper").replace(
        duration=100.0, transient=0.0, overrides={"alpha_stall": 0.25}
    )


def _replay(controller: RealTimeIterationMPC, result: SimResult) -> list:
    x, t = result.x_measured, result.t[:-1]
    controller.reset(x[0], t[0])
    return [controller.step(x[k], t[k]) for k in range(t.size)]


def test_default_tolerances_give_the_exact_qp_solution() -> None:
    """eps 1e-4 with polish (and the 1e-6 continuation) gives a 1e-10 QP's first moves."""
    assert RTIOptions().eps_abs == RTIOptions().eps_rel == 1e-4
    sc = _stall_case()  # the hardest case: the nonlinear stall constraint binds
    problem = sc.control_problem()
    tight = RealTimeIterationMPC(
        problem, eps_abs=1e-10, eps_rel=1e-10, max_iter=100_000, weights="paper", solver="osqp"
    )
    reference = simulate(tight, sc)
    fast = _replay(RealTimeIterationMPC(problem, weights="paper", solver="osqp"), reference)
    previous = _replay(
        RealTimeIterationMPC(problem, eps_abs=1e-6, eps_rel=1e-6, weights="paper", solver="osqp"),
        reference,
    )
    u_fast = np.array([r.u for r in fast])
    assert np.max(np.abs(u_fast - reference.u)) < 1e-9  # measured: 0
    iterations = np.mean([r.iterations for r in fast])
    assert iterations < 0.6 * np.mean([r.iterations for r in previous])  # measured: 36 vs 91


@pytest.mark.parametrize(
    ("options", "continues"),
    [({}, True), ({"polishing": False}, False), ({"eps_abs": 1e-6, "eps_rel": 1e-6}, False)],
)
def test_failed_polish_continues_to_the_refine_tolerance(options: dict, continues: bool) -> None:
    problem = ControlProblem(preset("paper-printed"))
    rti = RealTimeIterationMPC(problem, solver="osqp", **options)
    solver = rti._solver
    original = solver.solve
    eps_seen: list[float] = []
    iterations: list[int] = []

    def solve(**kwargs):
        eps_seen.append(solver.settings.eps_abs)
        res = original(**kwargs)
        iterations.append(int(res.info.iter))
        if len(eps_seen) == 1:
            res.info.status_polish = -1  # pretend the first polish failed
        return res

    solver.solve = solve  # type: ignore[method-assign]
    x = np.array([from_deg(12.0), 0.0, 0.0])
    rti.reset(x)
    result = rti.step(x, 0.0)
    eps = options.get("eps_abs", RTIOptions().eps_abs)
    assert result.status is Status.OK
    assert result.info["refined"] is continues
    assert eps_seen == ([eps, REFINE_EPS] if continues else [eps])
    assert result.iterations == sum(iterations)
    assert solver.settings.eps_abs == solver.settings.eps_rel == eps  # restored


def test_deterministic_after_reset_through_continuations() -> None:
    """Repeatable to the conformance check's 1e-9 rad, with the 1e-6 continuations in the run.

    Not bit for bit: OSQP's workspace keeps rounding-level state across ``reset`` (two fresh
    controllers agree exactly; the previous implementation repeated to 2e-12, this one to 3e-13).
    """
    sc = _stall_case()
    rti = RealTimeIterationMPC(sc.control_problem(), weights="paper", solver="osqp")
    first, second = simulate(rti, sc), simulate(rti, sc)
    assert any(info["refined"] for info in first.info)  # measured: 5 of 200 steps
    assert np.max(np.abs(first.u - second.u)) < 1e-9
    assert np.array_equal(first.iterations, second.iterations)


_COMPILER = jit_module.find_compiler()


def _count_compiles(monkeypatch: pytest.MonkeyPatch) -> list[list[str]]:
    """Record every compiler call of the JIT (the ``--version`` probe excepted)."""
    calls: list[list[str]] = []
    real_run = jit_module.subprocess.run

    def spy(args, **kwargs):  # type: ignore[no-untyped-def]
        if "--version" not in args:
            calls.append(list(args))
        return real_run(args, **kwargs)

    monkeypatch.setattr(jit_module.subprocess, "run", spy)
    return calls


@pytest.mark.skipif(_COMPILER is None, reason="no C compiler on PATH")
def test_jit_is_the_default_compiles_once_per_problem_and_keeps_the_closed_loop(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FINROLL_CACHE_DIR", str(tmp_path))
    calls = _count_compiles(monkeypatch)
    sc = load_scenario("paper").replace(duration=40.0, transient=0.0)
    problem = sc.control_problem()
    jit = RealTimeIterationMPC(problem, weights="paper")  # compiled by default
    assert jit.jit_compiler is not None and len(calls) == 1
    [folder] = (tmp_path / "casadi").iterdir()
    assert folder.stat().st_mode & 0o777 == 0o700  # private: a library is loaded from here
    assert [p.suffix for p in folder.iterdir()] in ([".so"], [".dylib"], [".dll"])  # no temp
    again = RealTimeIterationMPC(problem, weights="bryson")  # the weights are an input
    assert again.jit_compiler is not None and len(calls) == 1
    RealTimeIterationMPC(problem, weights="paper", N=10)  # another horizon: compiled anew
    other = ControlProblem(preset("paper-consistent"), Ts=problem.Ts)
    RealTimeIterationMPC(other, weights="paper")  # another ship: compiled anew
    assert len(calls) == 3 and len(list((tmp_path / "casadi").iterdir())) == 3
    compiled = simulate(jit, sc)
    interpreted = simulate(RealTimeIterationMPC(problem, jit=False, weights="paper"), sc)
    assert np.allclose(compiled.u, interpreted.u, rtol=0.0, atol=1e-12)  # measured: equal


def test_jit_without_a_compiler_warns_and_interprets(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(jit_module.shutil, "which", lambda name: None)
    problem = ControlProblem(preset("paper-printed"))
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        rti = RealTimeIterationMPC(problem, weights="paper")
    assert rti.jit_compiler is None
    x = np.array([from_deg(12.0), 0.0, 0.0])
    plain = RealTimeIterationMPC(problem, jit=False, weights="paper")
    rti.reset(x)
    plain.reset(x)
    assert rti.step(x, 0.0).u == plain.step(x, 0.0).u


@pytest.mark.skipif(shutil.which("false") is None, reason="no 'false' command")
def test_jit_falls_back_when_compiling_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FINROLL_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(jit_module, "JIT_COMPILERS", ("false",))  # exits with an error
    problem = ControlProblem(preset("paper-printed"))
    with pytest.warns(RuntimeWarning, match="failed"):
        rti = RealTimeIterationMPC(problem, weights="paper")
    assert rti.jit_compiler is None
    [folder] = (tmp_path / "casadi").iterdir()
    assert not any(folder.iterdir())  # no library, no temporary left behind
    x = np.array([from_deg(12.0), 0.0, 0.0])
    rti.reset(x)
    assert rti.step(x, 0.0).status is Status.OK


@pytest.mark.skipif(_COMPILER is None or not hasattr(os, "getuid"), reason="POSIX, compiler")
def test_jit_refuses_a_cache_folder_others_can_write(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FINROLL_CACHE_DIR", str(tmp_path))
    x = ca.SX.sym("x")
    stage = ca.Function("probe_fn", [x], [x + 1.0])
    monkeypatch.setattr(jit_module, "_source", lambda fn, companions=(): "int x;")
    key_folder = tmp_path / "casadi"
    key_folder.mkdir()
    assert _COMPILER is not None
    planted = jit_module.cache_key("int x;", _COMPILER)
    (key_folder / planted).mkdir(mode=0o777)
    os.chmod(key_folder / planted, 0o777)  # a folder anyone can write into
    with pytest.warns(RuntimeWarning, match="not private"):
        fn, compiler = jit_module.jit_compile(stage)
    assert compiler is None and fn is stage


@pytest.mark.parametrize("warm_start", [True, False])
def test_conformance(warm_start: bool) -> None:
    problem = ControlProblem(preset("paper-consistent"))
    check_controller(RealTimeIterationMPC(problem, warm_start=warm_start, weights="paper"), problem)


# solver = "daqp": the condensed QP -----------------------------------------------------------
@pytest.mark.slow
def test_condensed_daqp_closed_loop_is_the_exact_rti() -> None:
    """The condensed QP solved by DAQP gives the real-time iteration of the exact QP: the
    closed loop of the sparse QP solved by OSQP to 1e-10 (an independent solver on the
    other form; measured 3.9e-11 rad of roll on paper), where the default OSQP solve at
    1e-4 with polishing is 1.1e-7 rad from it."""
    sc = load_scenario("paper")
    problem = sc.control_problem()
    dense = simulate(RealTimeIterationMPC(problem, solver="daqp"), sc)
    tight = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000, "solver": "osqp"}
    exact = simulate(RealTimeIterationMPC(problem, **tight), sc)
    default = simulate(RealTimeIterationMPC(problem, solver="osqp"), sc)
    assert dense.n_steps == exact.n_steps == sc.n_steps
    assert np.abs(dense.x[:, 0] - exact.x[:, 0]).max() <= 1e-9
    assert np.abs(dense.x[:, 0] - default.x[:, 0]).max() <= 1e-6


def test_condensed_rti_first_move_equals_the_sparse_qps() -> None:
    """One sample from a state with the stall rows binding: the condensed QP's first move is
    the sparse RTI QP's, solved by OSQP to 1e-10 (same linearisation: the same reset)."""
    problem = ControlProblem(preset("paper-printed").replace(alpha_stall=0.25))
    x0 = np.array([0.27, -0.045, -0.054])
    tight = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000}
    dense = RealTimeIterationMPC(problem, solver="daqp", weights="paper")
    sparse = RealTimeIterationMPC(problem, weights="paper", solver="osqp", **tight)
    for c in (dense, sparse):
        c.reset(x0)
    a, b = dense.step(x0, 0.0), sparse.step(x0, 0.0)
    assert a.status is Status.OK and b.status is Status.OK
    assert a.u == pytest.approx(b.u, abs=1e-8)
    assert a.info["alpha_e_pred_max"] == pytest.approx(b.info["alpha_e_pred_max"], abs=1e-7)


@pytest.mark.parametrize("warm_start", [True, False])
def test_condensed_conformance(warm_start: bool) -> None:
    problem = ControlProblem(preset("paper-consistent"))
    c = RealTimeIterationMPC(problem, warm_start=warm_start, weights="paper", solver="daqp")
    check_controller(c, problem)


@pytest.mark.slow
def test_daqp_default_keeps_the_osqp_closed_loop_on_ss6() -> None:
    """Issue 24: the DAQP default keeps the OSQP closed loop (the default before it) within
    1e-6 rad of roll on ss6 too (measured 5.0e-8; paper: 1.1e-7, the test above)."""
    sc = load_scenario("ss6")
    problem = sc.control_problem()
    dense = simulate(RealTimeIterationMPC(problem), sc)
    osqp = simulate(RealTimeIterationMPC(problem, solver="osqp"), sc)
    assert dense.n_steps == osqp.n_steps == sc.n_steps
    assert np.abs(dense.x[:, 0] - osqp.x[:, 0]).max() <= 1e-6
