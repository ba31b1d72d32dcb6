"""``nmpc-rti``: real-time iteration NMPC (one Gauss-Newton SQP step per sample on OSQP).

The reference is the fully converged NMPC (``nmpc-ipopt``) on the same problem: one SQP step
per sample along the shifted trajectory must track it closely in closed loop.
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem, Status
from finroll.controllers.checker import check_controller
from finroll.controllers.linear_mpc import LinearMPC
from finroll.controllers.nmpc import NonlinearMPC
from finroll.controllers.nmpc_rti import RealTimeIterationMPC, stage_linearization
from finroll.errors import ParameterError, UnknownNameError
from finroll.harness import SimResult, simulate
from finroll.plant.params import preset
from finroll.scenario import Scenario, load_scenario
from finroll.units import from_deg


def test_stage_linearization_at_the_origin_is_the_linear_model() -> None:
    problem = ControlProblem(preset("paper-printed"))
    lin = problem.linear
    out = np.asarray(stage_linearization(problem)(np.zeros(8))).ravel()
    assert np.allclose(out[0:3], 0.0, atol=1e-15)  # F(0, 0, 0) = 0
    assert np.allclose(out[3:12].reshape(3, 3, order="F"), lin.A, rtol=1e-12, atol=1e-15)
    assert np.allclose(out[12:15], lin.B[:, 0], rtol=1e-12, atol=1e-15)
    assert out[15] == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(out[16:19], problem.c_alpha_e, rtol=1e-12)


def test_stage_linearization_away_from_the_origin_matches_finite_differences() -> None:
    problem = ControlProblem(preset("paper-printed"))
    F = problem.discrete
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


def test_small_roll_first_move_matches_linear_mpc() -> None:
    problem = ControlProblem(preset("paper-printed"))
    x = np.array([from_deg(1.0), 0.0, 0.0])
    rti = RealTimeIterationMPC(problem, eps_abs=1e-10, eps_rel=1e-10, max_iter=100_000)
    qp = LinearMPC(problem, eps_abs=1e-10, eps_rel=1e-10, max_iter=100_000)
    rti.reset(x)
    qp.reset(x)
    assert rti.step(x, 0.0).u == pytest.approx(qp.step(x, 0.0).u, rel=1e-3)


def _run(controller_cls: type, sc: Scenario, **options) -> SimResult:
    problem = sc.control_problem()
    result = simulate(controller_cls(problem, **options), sc)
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
    assert np.all(rti.solver_time <= rti.wall_time)
    assert all(info["linearize_time"] > 0.0 for info in rti.info)


def test_warm_start_cuts_iterations() -> None:
    sc = load_scenario("paper").replace(duration=100.0, transient=0.0)
    warm = _run(RealTimeIterationMPC, sc, warm_start=True)
    cold = _run(RealTimeIterationMPC, sc, warm_start=False)
    assert np.mean(warm.iterations) < 0.5 * np.mean(cold.iterations)  # measured: 27 vs 182
    assert np.allclose(warm.u, cold.u, atol=1e-6)


def test_step_updates_matrix_values_and_vectors_only() -> None:
    problem = ControlProblem(preset("paper-printed"))
    rti = RealTimeIterationMPC(problem)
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
        RealTimeIterationMPC(problem, polish=True)
    for bad in ({"polishing": "yes"}, {"eps_rel": -1.0}, {"warm_start": None}):
        with pytest.raises(ParameterError):
            RealTimeIterationMPC(problem, **bad)


@pytest.mark.parametrize("warm_start", [True, False])
def test_conformance(warm_start: bool) -> None:
    problem = ControlProblem(preset("paper-consistent"))
    check_controller(RealTimeIterationMPC(problem, warm_start=warm_start), problem)
