"""How runs end (issue 11, items 1-3 and 5): calm seas, capsize, divergence, failing controllers.

Every number asserted is computed independently here: the vanishing angle from the closed-form
root of the GZ polynomial, the RK4 amplification from the matrix of one RK4 step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem, StepResult
from finroll.controllers.baselines import Passive
from finroll.controllers.registry import REGISTRY, make_controller, names_for
from finroll.plant.model import TRUTH_SUBSTEPS
from finroll.plant.params import preset
from finroll.scenario import load_scenario, scenario_from_dict
from finroll.simulation.comparison import run_comparison
from finroll.simulation.harness import SimResult, simulate
from finroll.simulation.metrics import NO_MOTION_RAD, compute_metrics, metric_notes, timing_summary
from finroll.simulation.outcome import StopRule, capsize_angle, integrator_growth

KEPT = {"stopped_early", "n_steps", "duration_s"}

NO_WAVE_ESTIMATE = "disturbance_estimation_rms_pct"


def _vanishing_angle(c1: float, c3: float, c5: float) -> float:
    """Smallest positive root of c1 + c3 y + c5 y^2 in y = phi^2, closed form [rad]."""
    y = (-c3 - math.sqrt(c3 * c3 - 4.0 * c5 * c1)) / (2.0 * c5)
    return math.sqrt(y)


def _capsize_scenario(**extra):
    return scenario_from_dict(
        {"name": "capsize", "initial": {"roll0_deg": 90.0, "rate0_deg_s": 20.0}, **extra}
    )


class _Calls(Passive):
    def __init__(self, problem=None, fail_at=None, exc=None):
        super().__init__(problem or ControlProblem(preset("paper-consistent")))
        self.fail_at, self.exc, self.calls = fail_at, exc, 0

    def reset(self, x0, t0=0.0):
        super().reset(x0, t0)
        self.calls = 0

    def _step(self, x, t):
        self.calls += 1
        if self.fail_at is not None and self.calls > self.fail_at:
            raise self.exc
        return StepResult(u=0.0)


# Capsize ---------------------------------------------------------------------------------------
def test_the_capsize_angle_is_the_vanishing_angle_of_the_truth_gz_curve():
    p = preset("paper-consistent")
    angle, source = capsize_angle(p)
    assert angle == pytest.approx(_vanishing_angle(p.c1, p.c3, p.c5), rel=1e-12)
    assert math.degrees(angle) == pytest.approx(125.6, abs=0.05)  # the consistency report's
    assert "125.6 deg" in source
    # a GZ curve that never vanishes: capped upside down
    assert capsize_angle(p.replace(c3=1.0, c5=1.0))[0] == math.pi
    # a steeper curve vanishes earlier: the cap follows the truth plant, not a constant
    steep = p.replace(c3=-10.0)
    assert capsize_angle(steep)[0] == pytest.approx(_vanishing_angle(p.c1, -10.0, p.c5))


def test_a_ship_rolled_past_its_vanishing_angle_stops_as_capsized():
    sc = _capsize_scenario()
    truth = sc.truth_params()
    phi_v = _vanishing_angle(truth.c1, truth.c3, truth.c5)
    r = simulate(make_controller("passive", sc.control_problem()), sc)
    assert r.outcome == "capsized" and not r.ok and r.failed
    # it stops at the first sample past phi_v, which is kept; the one before is inside
    assert abs(r.x[-1, 0]) > phi_v >= np.max(np.abs(r.x[:-1, 0]))
    assert r.event_time == r.t[-1] == pytest.approx(r.n_steps * sc.Ts)
    assert 0 < r.event_time < sc.duration
    assert r.error.startswith(f"capsized at t = {r.event_time:g} s")
    assert "vanishing angle 125.6 deg" in r.error
    m = compute_metrics(r)
    assert {k for k, v in m.items() if not math.isnan(v)} == KEPT
    assert m["n_steps"] == r.n_steps and m["stopped_early"] == 1.0
    notes = metric_notes(r)
    assert set(notes) == set(m) - KEPT
    assert all(n.startswith("capsized at t = ") for n in notes.values())
    assert math.isfinite(timing_summary(r)["step_wall_ms_p50"])  # timing is kept


def test_a_ship_that_starts_past_its_vanishing_angle_has_capsized_at_t0():
    sc = scenario_from_dict({"initial": {"roll0_deg": 60.0}, "plant": {"overrides": {"c3": -20.0}}})
    assert math.degrees(_vanishing_angle(sc.truth_params().c1, -20.0, sc.truth_params().c5)) < 60
    ctrl = _Calls()
    r = simulate(ctrl, sc)
    assert (r.outcome, r.event_time, r.n_steps) == ("capsized", 0.0, 0)
    assert ctrl.calls == 0  # the controller was never asked


def test_the_polynomial_equilibrium_beyond_capsize_is_never_reported_as_settled():
    """On main the run 'settled' near 225 deg with error null (issue 11, item 2)."""
    cmp = run_comparison(_capsize_scenario(), ["passive"])
    run = cmp.runs["passive"]
    assert run.outcome == "capsized" and not cmp.ok
    assert math.isnan(run.metrics["max_roll_deg"])
    assert np.max(np.abs(run.result.x[:, 0])) < math.radians(180)


# Divergence ------------------------------------------------------------------------------------
def test_integrator_growth_matches_the_rk4_step_matrix():
    p = preset("paper-consistent")
    h = 0.5 / TRUTH_SUBSTEPS
    # the paper's roll mode is resolved: R(z) = exp(z) + O(z^5) with |z| ~ 0.01, so one substep
    # multiplies it by exp(-zeta w h), the ship's own decay
    decay = math.exp(-p.damping_ratio * p.natural_frequency * h)
    assert integrator_growth(p, h) == pytest.approx(decay, abs=1e-9)
    for inertia in (p.inertia, p.Delta * p.c1 / (3.0 / h) ** 2, 1e3):  # w h = 0.01, 3, 1e3
        q = p.replace(inertia=inertia)
        a = np.array(
            [[0.0, 1.0], [-q.Delta * q.c1 / q.inertia, -(q.kp + q.fin_damping) / q.inertia]]
        )
        ha = h * a
        step = np.eye(2) + ha + ha @ ha / 2 + ha @ ha @ ha / 6 + ha @ ha @ ha @ ha / 24
        rho = max(abs(np.linalg.eigvals(step)))
        true = max(1.0, max(abs(np.exp(np.linalg.eigvals(ha)))))
        assert integrator_growth(q, h) == pytest.approx(rho / true, rel=1e-6)
    # w h = 3 lies outside RK4's stability interval on the imaginary axis (2.83)
    assert integrator_growth(p.replace(inertia=p.Delta * p.c1 / (3.0 / h) ** 2), h) > 1.0


def test_a_plant_too_fast_for_the_integrator_diverges_and_says_why():
    sc = scenario_from_dict(
        {
            "name": "stiff",
            "duration_s": 20.0,
            "initial": {"roll0_deg": 12.0},
            "plant": {"overrides": {"inertia": 1e3}},
        }
    )
    r = simulate(Passive(sc.control_problem()), sc)
    assert r.outcome == "diverged" and r.event_time == sc.Ts
    assert "integrator is unstable" in r.error and "diverged at t = 0.5 s" in r.error
    assert np.isfinite(r.x).all()  # only finite samples are kept
    assert not StopRule.for_plant(sc.truth_params(), sc.Ts / TRUTH_SUBSTEPS).integrator_stable


def test_a_diverging_passive_reference_is_reported_not_a_metrics_crash():
    """On main: ZeroDivisionError in roll_reduction_pct (issue 11, item 2)."""
    stiff = scenario_from_dict(
        {
            "name": "stiff",
            "duration_s": 20.0,
            "initial": {"roll0_deg": 12.0},
            "plant": {"overrides": {"inertia": 1e3}},
        }
    )
    cmp = run_comparison(stiff, ["passive", "pid"])
    assert cmp.reference.outcome == "diverged" and not cmp.ok
    assert cmp.runs["passive"].outcome == "diverged"
    assert cmp.runs["pid"].outcome == "failed"  # its own model cannot even be linearised
    assert cmp.problems()[0].startswith("passive: diverged at t = 0.5 s (end of step 0)")
    # a controller that runs against a reference that stopped: no roll reduction, and why
    sc = load_scenario("paper").replace(duration=20.0, transient=0.0)
    cmp = run_comparison(sc, ["pid"])
    assert cmp.ok and cmp.reference.ok
    stopped = _stop_early(cmp.reference, "diverged")
    result = cmp.runs["pid"].result
    m = compute_metrics(result, reference=stopped)
    assert math.isnan(m["roll_reduction_pct"]) and math.isnan(m["max_roll_reduction_pct"])
    assert math.isnan(m["rms_roll_reduction_pct"])
    assert m["rms_roll_deg"] == cmp.runs["pid"].metrics["rms_roll_deg"]
    notes = metric_notes(result, stopped)
    # significant roll on a regular wave (issue 13) and the wave estimate of the ideal
    # estimator, which has none (issue 14)
    assert set(notes) == {
        "roll_reduction_pct",
        "rms_roll_reduction_pct",
        "max_roll_reduction_pct",
        "significant_roll_deg",
        NO_WAVE_ESTIMATE,
    }
    assert "has no wave model" in notes[NO_WAVE_ESTIMATE]
    assert notes["roll_reduction_pct"] == (
        "the passive reference diverged at t = 2.5 s (by hand): roll reduction is undefined"
    )
    assert set(metric_notes(result)) == set(notes)  # no reference at all: the same
    assert set(metric_notes(result, cmp.reference)) == {"significant_roll_deg", NO_WAVE_ESTIMATE}


def _stop_early(result: SimResult, outcome: str) -> SimResult:
    n = 5
    return SimResult(
        **{
            **{f: getattr(result, f) for f in result.__dataclass_fields__},
            "t": result.t[: n + 1],
            "x": result.x[: n + 1],
            "x_measured": result.x_measured[:n],
            "u": result.u[:n],
            "alpha_e": result.alpha_e[: n + 1],
            "tau_d": result.tau_d[: n + 1],
            "fin_moment": result.fin_moment[: n + 1],
            "fin_rate_max": result.fin_rate_max[:n],
            "wall_time": result.wall_time[:n],
            "solver_time": result.solver_time[:n],
            "iterations": result.iterations[:n],
            "status": result.status[:n],
            "controller_wall_time": result.controller_wall_time[:n],
            "info": result.info[:n],
            "outcome": outcome,
            "error": f"{outcome} at t = {n * result.Ts:g} s (by hand)",
            "event_time": n * result.Ts,
        }
    )


# Calm sea --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(names_for("roll")))
@pytest.mark.parametrize("text", ["", "duration_s = 10.0\n"], ids=["empty file", "duration only"])
def test_a_calm_sea_runs_for_every_controller(tmp_path, name, text):
    """On main: ZeroDivisionError in roll_reduction_pct even for passive (issue 11, item 1)."""
    path = tmp_path / "calm.toml"
    path.write_text(text)
    sc = load_scenario(path)
    if text == "":  # 200 s for the slow solvers too: 20 s is the same calm sea
        sc = sc.replace(duration=20.0)
    cmp = run_comparison(sc, [name])
    run = cmp.runs[name]
    assert run.outcome == "ok" and cmp.ok and run.error is None
    assert math.isnan(run.metrics["roll_reduction_pct"])
    assert math.isnan(run.metrics["max_roll_reduction_pct"])
    assert math.isnan(run.metrics["rms_roll_reduction_pct"])
    assert run.notes == {
        "roll_reduction_pct": "the passive reference has no roll motion: roll reduction is "
        "undefined",
        "rms_roll_reduction_pct": "the passive reference has no roll motion: roll reduction is "
        "undefined",
        "max_roll_reduction_pct": "the passive reference has no roll motion: roll reduction is "
        "undefined",
        NO_WAVE_ESTIMATE: "no wave moment to estimate (calm water)",
    }
    # nothing moves: a ship at rest in a calm sea stays at rest (an NLP solver's tolerance
    # leaves fin commands of 1e-24 rad, far below the no-motion threshold)
    assert run.metrics["max_roll_deg"] < math.degrees(NO_MOTION_RAD)


def test_roll_reduction_is_defined_just_above_the_no_motion_threshold():
    roll0_deg = math.degrees(1e3 * NO_MOTION_RAD)
    sc = scenario_from_dict(
        {"name": "tiny", "duration_s": 60.0, "initial": {"roll0_deg": roll0_deg}}
    )
    cmp = run_comparison(sc, ["pid"])
    std_ref = np.std(cmp.reference.x[:, 0])
    assert std_ref > NO_MOTION_RAD
    rr = cmp.runs["pid"].metrics["roll_reduction_pct"]
    std = np.std(cmp.runs["pid"].result.x[:, 0])
    assert rr == pytest.approx(100 * (1 - std / std_ref), rel=1e-9)
    # the same reference scaled below the threshold: no motion, no reduction
    still = _scaled(cmp.reference, 0.5 * NO_MOTION_RAD / std_ref)
    assert math.isnan(
        compute_metrics(cmp.runs["pid"].result, reference=still)["roll_reduction_pct"]
    )


def _scaled(result: SimResult, k: float) -> SimResult:
    x = result.x.copy()
    x[:, 0] *= k
    return SimResult(**{**{f: getattr(result, f) for f in result.__dataclass_fields__}, "x": x})


# Failed runs -----------------------------------------------------------------------------------
def test_a_failed_run_keeps_error_steps_and_timing_and_no_performance_metric():
    """On main a controller that raised at step 5 scored a roll reduction (issue 11, item 3)."""
    sc = load_scenario("paper")
    ref = simulate(Passive(sc.control_problem()), sc)
    bad = simulate(_Calls(sc.control_problem(), fail_at=5, exc=RuntimeError("boom")), sc)
    assert (bad.outcome, bad.n_steps, bad.event_time) == ("failed", 5, 5 * sc.Ts)
    assert bad.error == "RuntimeError at step 5 (t = 2.5 s): boom"
    m = compute_metrics(bad, reference=ref)
    assert {k for k, v in m.items() if not math.isnan(v)} == KEPT
    assert (m["n_steps"], m["duration_s"]) == (5.0, 2.5)
    assert all(
        math.isfinite(timing_summary(bad)[k]) for k in ("step_wall_ms_p50", "deadline_misses")
    )
    assert metric_notes(bad, ref)["roll_reduction_pct"] == (
        "failed: RuntimeError at step 5 (t = 2.5 s): boom; no performance index of a run that "
        "stopped early"
    )


class _Exit(BaseException):
    """Not an Exception: what a careless extension might raise."""


@pytest.mark.parametrize("exc", [SystemExit(3), _Exit("out"), GeneratorExit()])
def test_a_controller_raising_a_base_exception_ends_only_its_own_run(exc):
    """On main SystemExit aborted the whole comparison (issue 11, item 5)."""
    sc = load_scenario("paper").replace(duration=20.0, transient=0.0)
    r = simulate(_Calls(sc.control_problem(), fail_at=3, exc=exc), sc)
    assert r.outcome == "failed" and r.n_steps == 3
    assert r.error.startswith(f"{type(exc).__name__} at step 3 (t = 1.5 s)")


def test_a_keyboard_interrupt_still_stops_the_caller():
    sc = load_scenario("paper").replace(duration=20.0, transient=0.0)
    with pytest.raises(KeyboardInterrupt):
        simulate(_Calls(sc.control_problem(), fail_at=3, exc=KeyboardInterrupt()), sc)


def test_a_controller_whose_reset_raises_system_exit_fails_at_t0():
    class ExitOnReset(_Calls):
        def reset(self, x0, t0=0.0):
            raise SystemExit("no")

    r = simulate(ExitOnReset(), load_scenario("paper").replace(duration=20.0, transient=0.0))
    assert (r.outcome, r.event_time, r.n_steps) == ("failed", 0.0, 0)
    assert r.error == "SystemExit in reset: no"


# SimResult -------------------------------------------------------------------------------------
def test_outcome_and_event_time_round_trip_through_json(tmp_path):
    sc = _capsize_scenario(duration_s=20.0)
    r = simulate(Passive(sc.control_problem()), sc)
    back = SimResult.from_json(r.to_json(tmp_path / "r.json"))
    assert (back.outcome, back.event_time, back.error) == (r.outcome, r.event_time, r.error)
    old = r.to_dict()
    del old["outcome"], old["event_time"]  # a result written before outcomes existed
    assert SimResult.from_dict(old).outcome == "failed"
    sc = load_scenario("paper").replace(duration=5.0, transient=0.0)
    ok = simulate(Passive(sc.control_problem()), sc)
    assert SimResult.from_json(ok.to_json()).event_time is None


def test_an_outcome_needs_its_reason():
    sc = load_scenario("paper").replace(duration=5.0, transient=0.0)
    r = simulate(Passive(sc.control_problem()), sc)
    fields = {f: getattr(r, f) for f in r.__dataclass_fields__}
    with pytest.raises(ValueError, match="needs its reason"):
        SimResult(**{**fields, "outcome": "capsized"})
    with pytest.raises(ValueError, match="must be one of"):
        SimResult(**{**fields, "outcome": "sank", "error": "x"})


class _ExitsInBuild:
    def __init__(self, problem, **options):
        raise SystemExit("no solver here")


def test_a_controller_exiting_in_its_build_fails_alone(monkeypatch):
    from finroll.controllers.registry import ControllerSpec

    spec = ControllerSpec("exits-in-build", f"{__name__}:_ExitsInBuild", "x")
    monkeypatch.setitem(REGISTRY, "exits-in-build", spec)
    cmp = run_comparison(
        load_scenario("paper").replace(duration=10.0, transient=0.0), ["exits-in-build", "pid"]
    )
    bad = cmp.runs["exits-in-build"]
    assert (bad.outcome, bad.event_time, bad.result) == ("failed", 0.0, None)
    assert bad.error == "SystemExit in the build: no solver here"
    assert all(math.isnan(v) for v in bad.metrics.values())
    assert set(bad.notes) == set(bad.metrics)
    assert cmp.runs["pid"].outcome == "ok" and not cmp.ok


def test_an_integrator_growth_that_overflows_is_infinite():
    """Found by the long fuzz: inertia = 1e-302 overflowed w^2 and np.roots raised."""
    tiny = 1.0821427489265462e-302
    p = preset("paper-consistent").replace(inertia=tiny)
    assert integrator_growth(p, 0.025) == math.inf
    sc = scenario_from_dict(
        {
            "duration_s": 2.0,
            "initial": {"roll0_deg": 1.0},
            "plant": {"overrides": {"inertia": tiny}},
        }
    )
    r = simulate(Passive(sc.control_problem()), sc)
    assert r.outcome == "diverged" and "integrator is unstable" in r.error


# Issue 19, item 13: a stiff plant's numerical warnings are reported with the run, not printed --
STIFF = "duration_s = 20.0\n[initial]\nroll0_deg = 12.0\n[plant.overrides]\ninertia = 1e3\n"


def test_numerical_warnings_of_a_stiff_plant_go_to_the_run_not_to_stderr(tmp_path):
    import warnings

    path = tmp_path / "stiff.toml"
    path.write_text(STIFF)
    with warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        cmp = run_comparison(str(path), ["pid", "lqr"])
    assert not [w for w in escaped if issubclass(w.category, RuntimeWarning)], escaped
    assert cmp.reference.outcome == "diverged"  # the stiff plant: its own outcome, reported
    pid, lqr = cmp.runs["pid"], cmp.runs["lqr"]
    assert pid.outcome == lqr.outcome == "failed"
    assert "(numerical warnings: RuntimeWarning: divide by zero encountered in log" in pid.error
    assert "pid.py:" in pid.error
    assert "RuntimeWarning: invalid value encountered in cast" in lqr.error
    assert "\n" not in pid.error and "\n" not in lqr.error


def test_the_command_line_prints_one_line_per_run_and_no_warning(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    path = tmp_path / "stiff.toml"
    path.write_text(STIFF)
    env = {**os.environ, "PYTHONPATH": str(root / "src")}
    for name in ("pid", "lqr"):
        json_out = ["--controller", name, "--json", str(tmp_path / f"{name}.json")]
        done = subprocess.run(
            [sys.executable, "-m", "finroll.cli.main", "run", "--scenario", str(path), *json_out],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 1, done.stderr
        assert len(lines) == 2 and all(line.startswith("finroll run: ") for line in lines), lines
        assert lines[0].startswith(f"finroll run: {name}: ") and "numerical warnings" in lines[0]


def test_a_run_that_ends_ok_keeps_its_warnings_in_its_notes():
    class Noisy:
        """Fins at zero; a numpy warning at every step (0 / 0)."""

        def __init__(self, problem: ControlProblem) -> None:
            self.Ts = problem.Ts

        def reset(self, x0, t0=0.0):
            pass

        def step(self, x, t):
            np.float64(0.0) / np.float64(0.0)
            return StepResult(0.0)

    short = load_scenario("paper").replace(duration=10.0, transient=2.0, weights=None)
    run = run_comparison(short, Noisy).runs["Noisy"]
    assert run.outcome == "ok" and math.isfinite(run.metrics["rms_roll_deg"])
    note = run.notes["numerical warnings"]
    assert note.startswith("RuntimeWarning: invalid value encountered in scalar divide")
    assert note.count("RuntimeWarning") == 1  # once per place, not once per step
