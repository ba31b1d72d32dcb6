"""``rmpc-offline``: Wan & Kothare's scheduled robust MPC on Theorem 1's LMIs.

Checked against independent computations: the nesting and the LMIs are rebuilt in numpy, the
interpolation is checked against its defining equation, and the closed-loop roll against the
online ``rmpc-lmi`` on the same scenarios.
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem, Status
from finroll.controllers.checker import check_controller
from finroll.controllers.lmi.offline import (
    DEFAULT_SCHEDULE,
    ScheduledRobustMPC,
    interpolation_condition,
)
from finroll.controllers.lmi.theorem1 import check_theorem1
from finroll.controllers.registry import make_controller
from finroll.errors import ParameterError
from finroll.plant.params import preset
from finroll.units import from_deg


@pytest.fixture(scope="module", params=["paper-printed", "paper-consistent"])
def built(request: pytest.FixtureRequest) -> tuple[ControlProblem, ScheduledRobustMPC]:
    problem = ControlProblem(preset(request.param))
    return problem, ScheduledRobustMPC(problem, weights="paper")


def test_ellipsoids_are_nested_and_every_lmi_holds(
    built: tuple[ControlProblem, ScheduledRobustMPC],
) -> None:
    _, ctrl = built
    assert ctrl.n_ellipsoids == DEFAULT_SCHEDULE.size and not ctrl.skipped
    np.testing.assert_allclose(ctrl.points[:, 0], DEFAULT_SCHEDULE)
    for i in range(ctrl.n_ellipsoids):
        Q, x = ctrl.Q[i], ctrl.points[i]
        assert x @ np.linalg.solve(Q, x) <= 1 + 1e-6  # x_i in E_i
        np.testing.assert_allclose(ctrl.P[i] @ Q, np.eye(3), atol=1e-8)
        if i:
            D = ctrl.Q[i - 1] - Q  # E_i inside E_{i-1}
            assert np.linalg.eigvalsh(D)[0] >= -1e-7 * np.abs(D).max()
            assert x @ ctrl.P[i - 1] @ x <= 1 + 1e-6
        row = ctrl.table[i]
        assert row["lmi_margin"] >= -1e-7
        # the stored (Q_i, F_i Q_i, gamma_i, xi_i) solve the nested Theorem 1 at x_i
        Q_out = ctrl.Q[i - 1] if i else None
        check = check_theorem1(ctrl.data, x, Q, ctrl.F[i] @ Q, ctrl.gamma[i], ctrl.xi[i], Q_out)
        assert check.ok(), (i, check.margins)
    assert np.all(np.diff(ctrl.gamma) < 0)


def test_interpolation_solves_wan_kothare_equation(
    built: tuple[ControlProblem, ScheduledRobustMPC],
) -> None:
    _, ctrl = built
    rng = np.random.default_rng(0)
    i = 5
    for _ in range(5):
        v = rng.standard_normal(3)
        a_i, a_j = v @ ctrl.P[i] @ v, v @ ctrl.P[i + 1] @ v
        # radius strictly between the two ellipsoids along v
        s = np.sqrt(0.3 / a_i + 0.7 / a_j)
        x = s * v
        F, info = ctrl.gain(x)
        assert info["index"] == i and not info["outside"]
        lam = info["lam"]
        assert 0.0 <= lam <= 1.0
        P_lam = lam * ctrl.P[i] + (1 - lam) * ctrl.P[i + 1]
        assert x @ P_lam @ x == pytest.approx(1.0, rel=1e-10)
        np.testing.assert_allclose(F, lam * ctrl.F[i] + (1 - lam) * ctrl.F[i + 1], rtol=1e-12)
    # continuity: on the boundary of E_i the gain is F_i, on that of E_{i+1} it is F_{i+1}
    v = np.array([1.0, 0.3, -0.2])
    on_i = v / np.sqrt(v @ ctrl.P[i] @ v)
    on_j = v / np.sqrt(v @ ctrl.P[i + 1] @ v)
    np.testing.assert_allclose(ctrl.gain(on_i * (1 - 1e-12))[0], ctrl.F[i], atol=1e-9)
    np.testing.assert_allclose(ctrl.gain(on_j * (1 + 1e-12))[0], ctrl.F[i + 1], atol=1e-9)
    # inside the smallest ellipsoid: its own gain
    np.testing.assert_array_equal(ctrl.gain(1e-3 * ctrl.points[-1])[0], ctrl.F[-1])


def test_outside_the_largest_ellipsoid_is_inaccurate_and_saturated(
    built: tuple[ControlProblem, ScheduledRobustMPC],
) -> None:
    problem, ctrl = built
    x = 3.0 * ctrl.points[0] + np.array([0.0, 0.2, 0.0])
    res = ctrl.step(x, 0.0)
    assert res.status is Status.INACCURATE and res.info["outside"]
    alpha_sat = problem.limits.alpha_sat
    assert res.u == pytest.approx(float(np.clip(ctrl.F[0] @ x, -alpha_sat, alpha_sat)))
    assert res.solver_time is None and res.iterations is None


def test_online_step_is_numpy_only_and_fast(
    built: tuple[ControlProblem, ScheduledRobustMPC],
) -> None:
    _, ctrl = built
    x = np.array([from_deg(3.0), from_deg(1.0), 0.0])
    walls = [ctrl.step(x, 0.0).wall_time for _ in range(300)]
    # measured about 15 us (rmpc-lmi: about 7 ms); a loose bound against a loaded machine
    assert np.median(walls) < 5e-4


def test_interpolation_condition_matches_a_direct_lyapunov_check(
    built: tuple[ControlProblem, ScheduledRobustMPC],
) -> None:
    _, ctrl = built
    d = ctrl.data
    i = 8
    P, F = ctrl.P[i], ctrl.F[i + 1]
    value = interpolation_condition(d, P, F)
    # on random states: robust decrease of x'Px along the worst remainder allowed by W
    rng = np.random.default_rng(1)
    mu = np.linalg.eigvalsh(P)[-1]
    for x in rng.standard_normal((20, 3)):
        z = np.append(x, F @ x)
        xn = (d.A + d.B @ F[None]) @ x
        bound = (1 + d.eps) * xn @ P @ xn + (1 + 1 / d.eps) * mu * z @ d.W.T @ d.W @ z
        assert bound - x @ P @ x <= value * mu * (x @ x) + 1e-12
    assert ctrl.table[i]["interpolation_condition"] == pytest.approx(value)


def test_no_feasible_point_falls_back_to_lqr() -> None:
    problem = ControlProblem(preset("paper-printed"))
    ctrl = ScheduledRobustMPC(
        problem, W=10.0, schedule=[from_deg(10.0), from_deg(2.0)], weights="paper"
    )
    assert ctrl.n_ellipsoids == 0 and len(ctrl.skipped) == 2
    res = ctrl.step(np.array([0.1, 0.0, 0.0]), 0.0)
    assert res.status is Status.INFEASIBLE and res.info["fallback"] == "lqr"
    assert res.u == pytest.approx(float(-ctrl.K_lqr.ravel() @ np.array([0.1, 0.0, 0.0])))


def test_schedule_option_is_validated() -> None:
    problem = ControlProblem(preset("paper-printed"))
    for bad in ([[0.1, 0.0]], [0.1, 0.0], [np.nan]):
        with pytest.raises(ParameterError, match="schedule"):
            ScheduledRobustMPC(problem, schedule=bad, weights="paper")
    states = np.array([[0.2, 0.02, 0.0], [0.1, 0.0, 0.01]])
    ctrl = ScheduledRobustMPC(problem, schedule=states, weights="paper")
    np.testing.assert_allclose(ctrl.points, states)


def _rms_roll(name: str, scenario: str, duration: float) -> float:
    from finroll.scenario import load_scenario
    from finroll.simulation.harness import simulate
    from finroll.simulation.metrics import compute_metrics

    sc = load_scenario(scenario).replace(duration=duration)
    result = simulate(make_controller(name, sc.control_problem()), sc)
    assert result.error is None
    return compute_metrics(result)["rms_roll_deg"]


@pytest.mark.parametrize(
    ("scenario", "duration"), [("paper", 200.0), ("ss5", 400.0), ("ss6", 400.0)]
)
def test_rms_roll_within_five_percent_of_the_online_controller(
    scenario: str, duration: float
) -> None:
    # full runs (paper 200 s, ss5 and ss6 1800 s) agree to 0.1 %; shortened here for time
    online = _rms_roll("rmpc-lmi", scenario, duration)
    offline = _rms_roll("rmpc-offline", scenario, duration)
    assert offline == pytest.approx(online, rel=0.05)


def test_conformance_with_a_custom_schedule() -> None:
    problem = ControlProblem(preset("paper-consistent"))
    ctrl = make_controller(
        "rmpc-offline",
        problem,
        W="lipschitz",
        schedule=np.geomspace(from_deg(25.0), from_deg(1.0), 6),
        weights="paper",
    )
    check_controller(ctrl, problem, n_steps=20)


def test_lean_step_is_the_scheduled_law(built: tuple[ControlProblem, ScheduledRobustMPC]) -> None:
    """The float-only step equals the law written with numpy (levels x' P_i x, the
    interpolation of (41), then the magnitude clip) on random states inside and outside."""
    problem, ctrl = built
    rng = np.random.default_rng(7)
    sat = problem.limits.alpha_sat
    for x in rng.normal(scale=[0.2, 0.05, 0.1], size=(300, 3)):
        a = np.einsum("i,kij,j->k", x, ctrl.P, x)
        inside = np.flatnonzero(a <= 1.0 + 1e-9)
        if inside.size == 0:
            F = ctrl.F[0]
        elif inside[-1] == a.size - 1:
            F = ctrl.F[-1]
        else:
            i = inside[-1]
            lam = np.clip((a[i + 1] - 1.0) / (a[i + 1] - a[i]), 0.0, 1.0)
            F = lam * ctrl.F[i] + (1 - lam) * ctrl.F[i + 1]
        assert ctrl.step(x, 0.0).u == pytest.approx(float(np.clip(F @ x, -sat, sat)), abs=1e-15)


def test_offline_sequence_is_solved_once_per_plant(monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 24: a sweep worker builds rmpc-offline once per run on the same plant; the
    nested sequence is solved once (same tables), another plant solves its own."""
    from finroll.controllers.lmi import offline
    from finroll.controllers.lmi.solver import Theorem1

    monkeypatch.setattr(offline, "_SEQUENCES", type(offline._SEQUENCES)())
    solves: list[int] = []
    real = Theorem1.solve

    def counted(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        solves.append(1)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Theorem1, "solve", counted)
    schedule = np.geomspace(from_deg(10.0), from_deg(1.0), 3)
    problem = ControlProblem(preset("paper-consistent"))
    first = ScheduledRobustMPC(problem, schedule=schedule, weights="paper")
    n = len(solves)
    assert n == 3
    again = ScheduledRobustMPC(problem, schedule=schedule, weights="paper")
    assert len(solves) == n and again.table == first.table
    again.F[0, 0] = 99.0  # a controller's tables are its own
    assert ScheduledRobustMPC(problem, schedule=schedule, weights="paper").F[0, 0] != 99.0
    other = ControlProblem(preset("paper-printed"))
    ScheduledRobustMPC(other, schedule=schedule, weights="paper")
    assert len(solves) == 2 * n
