"""``nmpc-ipopt``: nonlinear MPC by multiple shooting on IPOPT.

Near the origin the plant is nearly linear, so the NMPC's first move must approach the linear
MPC's (``mpc-qp``, checked itself against LQR in ``test_linear_mpc``) as the roll shrinks; the
remaining difference is the model's nonlinearity (quadratic damping, cubic restoring, atan
flow angle), so it must shrink about linearly with the amplitude.
"""

from __future__ import annotations

import numpy as np
import pytest

import finroll.controllers.mpc.nmpc as nmpc_module
from finroll.controllers.base import ControlProblem, Status
from finroll.controllers.checker import check_controller
from finroll.controllers.mpc.linear import LinearMPC
from finroll.controllers.mpc.nmpc import NonlinearMPC, ipopt_status
from finroll.errors import ParameterError, UnknownNameError
from finroll.plant.params import preset
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate
from finroll.units import from_deg

QP_TIGHT = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000, "weights": "paper"}


def _first_moves(problem: ControlProblem, nmpc: NonlinearMPC, x: np.ndarray, t: float = 0.0):
    qp = LinearMPC(problem, preview=nmpc.options.preview, **QP_TIGHT)
    qp.reset(x, t)
    nmpc.reset(x, t)
    return nmpc.step(x, t), qp.step(x, t)


@pytest.mark.parametrize("preset_name", ["paper-printed", "paper-consistent"])
def test_small_roll_first_move_matches_linear_mpc(preset_name: str) -> None:
    problem = ControlProblem(preset(preset_name))
    nmpc = NonlinearMPC(problem, tol=1e-10, weights="paper")
    errors = []
    for roll_deg in (1.0, 0.5):
        x = np.array([from_deg(roll_deg), 0.0, 0.0])
        nl, lin = _first_moves(problem, nmpc, x)
        assert nl.status is Status.OK and lin.status is Status.OK
        errors.append(abs(nl.u - lin.u) / abs(lin.u))
    assert errors[0] <= 1e-3  # measured: 4.7e-4 (printed), 9.0e-4 (consistent)
    assert errors[1] <= 0.6 * errors[0]  # a model difference, shrinking with the roll


def test_preview_enters_as_the_disturbance_of_F() -> None:
    """A known wave moment moves both MPCs' first moves alike (small roll, so nearly linear)."""
    Ts = 0.5
    d_of = lambda t, n: 5e6 * np.cos(0.42 * (t + Ts * np.arange(n)))  # noqa: E731  [N m]
    problem = ControlProblem(preset("paper-printed"), Ts=Ts, preview=d_of)
    x = np.array([from_deg(0.5), 0.0, 0.0])
    nmpc = NonlinearMPC(problem, preview=True, tol=1e-10, weights="paper")
    nl, lin = _first_moves(problem, nmpc, x)
    blind = LinearMPC(problem, **QP_TIGHT)
    blind.reset(x)
    assert abs(lin.u - blind.step(x, 0.0).u) > 0.2 * abs(lin.u)  # the preview matters
    assert nl.u == pytest.approx(lin.u, rel=1e-3)
    assert nl.info["preview"] and lin.info["preview"]


def test_unreachable_stall_limit_uses_slack_not_infeasible() -> None:
    problem = ControlProblem(preset("paper-printed").replace(alpha_stall=0.05))
    x0 = np.array([0.0, 0.2, 0.0])  # alpha_e(x0) = -0.31 rad, the fin cannot undo it at once
    nmpc = NonlinearMPC(problem, weights="paper")
    nmpc.reset(x0)
    result = nmpc.step(x0, 0.0)
    assert result.status is Status.OK
    assert result.info["slack_first"] > 0.05
    assert result.u == pytest.approx(problem.limits.command_step(problem.Ts), abs=1e-6)


def _closed_loop_checks(result, problem: ControlProblem) -> dict[str, float]:
    lim, Ts = problem.limits, problem.Ts
    assert result.error is None
    assert np.all(np.abs(result.u) <= lim.alpha_sat + 1e-12)
    steps = np.abs(np.diff(np.concatenate([[0.0], result.u])))
    assert np.all(steps <= lim.slew * Ts + 1e-12)
    slack = np.array([info["slack_max"] for info in result.info])
    assert np.all(np.isfinite(slack)) and np.all(slack >= 0.0)
    assert np.all(result.solver_time <= result.wall_time + 5e-5)  # clocks read 50 us apart
    steady = result.t >= result.transient
    return {
        "rms_roll": float(np.sqrt(np.mean(result.x[steady, 0] ** 2))),
        "stall_violations": int(np.sum(np.abs(result.alpha_e) > lim.alpha_stall)),
        "slack_steps": int(np.sum(slack > 1e-8)),
        "failures": int(np.sum(result.status != "ok")),
    }


@pytest.mark.parametrize(("scenario", "duration"), [("paper", None), ("ss6", 300.0)])
def test_closed_loop_respects_limits(scenario: str, duration: float | None) -> None:
    sc = load_scenario(scenario)
    if duration is not None:
        sc = sc.replace(duration=duration)
    problem = sc.control_problem()
    nl = _closed_loop_checks(simulate(NonlinearMPC(problem, weights="paper"), sc), problem)
    lin = _closed_loop_checks(simulate(LinearMPC(problem, weights="paper"), sc), problem)
    assert nl["failures"] == 0 and nl["stall_violations"] == 0 and nl["slack_steps"] == 0
    # both seas keep the roll small enough for the linear model: within 1 % of each other
    assert nl["rms_roll"] == pytest.approx(lin["rms_roll"], rel=1e-2)


def test_warm_start_cuts_iterations() -> None:
    sc = load_scenario("paper").replace(duration=40.0, transient=0.0)
    problem = sc.control_problem()
    warm = simulate(NonlinearMPC(problem, warm_start=True, weights="paper"), sc)
    cold = simulate(NonlinearMPC(problem, warm_start=False, weights="paper"), sc)
    it_warm, it_cold = np.mean(warm.iterations), np.mean(cold.iterations)
    assert it_warm < 0.6 * it_cold  # measured over 200 s: 2.1 against 7.7
    assert np.allclose(warm.u, cold.u, atol=1e-6)


def test_solver_is_built_once(monkeypatch: pytest.MonkeyPatch) -> None:
    problem = ControlProblem(preset("paper-printed"))
    nmpc = NonlinearMPC(problem, weights="paper")

    def forbidden(*args, **kwargs):
        raise AssertionError("nlpsol rebuilt in step")

    monkeypatch.setattr(nmpc_module.ca, "nlpsol", forbidden)
    x = np.array([from_deg(5.0), 0.0, 0.0])
    nmpc.reset(x)
    results = [nmpc.step(x, 0.5 * k) for k in range(3)]
    assert all(r.status is Status.OK for r in results)
    assert results[-1].iterations < results[0].iterations  # warm started


def test_ipopt_status_mapping() -> None:
    assert ipopt_status("Solve_Succeeded", 0.0, 0.1) is Status.OK
    assert ipopt_status("Solved_To_Acceptable_Level", 0.0, 0.1) is Status.INACCURATE
    assert ipopt_status("Maximum_Iterations_Exceeded", 1e-9, 0.1) is Status.INACCURATE
    assert ipopt_status("Maximum_Iterations_Exceeded", 1e-3, 0.1) is Status.FAILED
    assert ipopt_status("Infeasible_Problem_Detected", 1e-3, 0.1) is Status.INFEASIBLE
    assert ipopt_status("Restoration_Failed", 0.0, 0.1) is Status.FAILED
    assert ipopt_status("Solve_Succeeded", 0.0, float("nan")) is Status.FAILED


def test_iteration_limit_falls_back_or_stays_within_limits() -> None:
    problem = ControlProblem(preset("paper-printed"))
    nmpc = NonlinearMPC(problem, max_iter=1, warm_start=False, weights="paper")
    x = np.array([from_deg(12.0), from_deg(2.0), 0.0])
    nmpc.reset(x)
    result = nmpc.step(x, 0.0)
    assert result.status in (Status.INACCURATE, Status.FAILED)
    assert abs(result.u) <= problem.limits.command_step(problem.Ts) + 1e-12
    if result.status is Status.FAILED:
        assert result.info["fallback"] and result.u == 0.0


def test_options_are_checked() -> None:
    problem = ControlProblem(preset("paper-printed"))
    with pytest.raises(UnknownNameError, match="tol"):
        NonlinearMPC(problem, tols=1e-8, weights="paper")
    for bad in ({"tol": 0.0}, {"max_iter": 0}, {"N": -1}):
        with pytest.raises(ParameterError):
            NonlinearMPC(problem, **bad)


def test_conformance_cold() -> None:
    problem = ControlProblem(preset("paper-printed"))
    check_controller(NonlinearMPC(problem, warm_start=False, weights="paper"), problem, n_steps=10)


def test_first_move_differs_from_the_rk4_formulation_by_the_map_error(monkeypatch) -> None:
    """Issue 15: the exact-lag map (4 substeps) and Gauss-Newton against the previous
    formulation (8-substep RK4 map, exact Hessian), on the same states and commands.

    Gauss-Newton changes the Newton steps only (same minimiser to IPOPT's tolerance); the map
    changes the problem by its one-sample difference from the RK4 map, at most ``delta`` in
    the fin angle (RK4-8's lag error), which the first move compensates about one to one
    (``B[2] = 0.92``) over the first samples of the horizon: the bound is 5 ``delta``.
    """
    sc = load_scenario("paper").replace(duration=40.0, transient=0.0)
    problem = sc.control_problem()
    model, Ts = problem.model, problem.Ts
    new = NonlinearMPC(problem, weights="paper")
    run = simulate(new, sc)
    lag_map = model.discrete_exact_lag
    monkeypatch.setattr(model, "discrete_exact_lag", lambda Ts, substeps=4: model.discrete(Ts))
    old = NonlinearMPC(problem, weights="paper")
    old._solver = old._exact_solver()  # RK4-8, exact Hessian: the formulation before issue 15
    monkeypatch.undo()
    xs, us, ts = run.x_measured, run.u, run.t
    F4, F8 = lag_map(Ts), model.discrete(Ts)
    delta = max(
        np.abs(np.asarray(F4(x, u, 0.0)) - np.asarray(F8(x, u, 0.0))).max()
        for x, u in zip(xs, us, strict=True)
    )
    new.reset(xs[0])
    old.reset(xs[0])
    gaps = []
    for k in range(len(us)):
        if k:
            new.u_prev = old.u_prev = float(us[k - 1])
        a, b = new.step(xs[k], ts[k]), old.step(xs[k], ts[k])
        assert a.status is Status.OK and b.status is Status.OK
        gaps.append(abs(a.u - b.u))
    assert 1e-7 < delta < 1e-5  # measured: 8.2e-7 rad
    assert max(gaps) <= 5 * delta  # measured: 2.0e-6 rad
    assert max(gaps) > 1e-9  # the formulations do differ


def test_gauss_newton_falls_back_to_the_exact_hessian() -> None:
    """Lowered stall limit: Gauss-Newton oscillates on some steps; every step still solves."""
    sc = load_scenario("paper").replace(
        duration=30.0, transient=0.0, overrides={"alpha_stall": 0.25}
    )
    result = simulate(NonlinearMPC(sc.control_problem(), weights="paper"), sc)
    hessians = {info["hessian"] for info in result.info}
    assert np.all(result.status == "ok")
    assert hessians == {"exact", "gauss-newton"}
    paper = load_scenario("paper").replace(duration=30.0, transient=0.0)
    plain = simulate(NonlinearMPC(paper.control_problem(), weights="paper"), paper)
    assert {info["hessian"] for info in plain.info} == {"gauss-newton"}


#: RMS roll after the transient [deg] before issue 15 changed the prediction map of nmpc-ipopt
#: and nmpc-rti: ``rms_roll_ss_deg`` of ``tests/data/behaviour_lock.json`` as written at commit
#: acfc0cc (8-substep RK4 map; nmpc-ipopt with the exact Hessian).
RMS_BEFORE_MAP_CHANGE = {
    ("paper", "nmpc-ipopt"): 10.237145474381443,
    ("paper", "nmpc-rti"): 10.236447112266564,
    ("ss6", "nmpc-ipopt"): 2.468748236214798,
    ("ss6", "nmpc-rti"): 2.468748398717796,
}


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "name"), sorted(RMS_BEFORE_MAP_CHANGE))
def test_closed_loop_within_half_a_percent_of_the_previous_formulation(scenario, name) -> None:
    """The issue's rule for a changed formulation: RMS roll within 0.5 % of before."""
    from finroll.simulation.comparison import run_comparison

    paper = {name: {"weights": "paper"}}  # the weights the numbers were taken with
    run = run_comparison(scenario, [name], options=paper).runs[name]
    before = RMS_BEFORE_MAP_CHANGE[(scenario, name)]
    assert run.metrics["rms_roll_ss_deg"] == pytest.approx(before, rel=5e-3)


def test_nlp_solver_is_built_once_per_problem() -> None:
    """Issue 24: the IPOPT solver (expanded NLP, Gauss-Newton Hessian) is built once per
    problem in a process and shared by the controllers on it; other weights build anew."""
    from finroll.controllers.mpc import nmpc

    problem = ControlProblem(preset("paper-consistent"))
    a = NonlinearMPC(problem, weights="paper")
    b = NonlinearMPC(problem, weights="paper")
    c = NonlinearMPC(problem, weights="bryson")
    assert a._solver is b._solver and a._solver is not c._solver
    assert len(nmpc._SOLVERS) <= nmpc._SOLVERS_KEPT
    x = np.array([0.2, 0.0, 0.0])
    a.reset(x)
    b.reset(x)
    assert a.step(x, 0.0).u == b.step(x, 0.0).u
