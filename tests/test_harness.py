"""Tests of finroll.simulation.harness: free decay physics, energy, determinism, failures, noise,
export."""

from __future__ import annotations

import csv
import itertools
import math
import time

import numpy as np
import pytest

from finroll.controllers.base import Status, StepResult
from finroll.scenario import load_scenario
from finroll.simulation import truth
from finroll.simulation.harness import SimResult, simulate
from finroll.simulation.metrics import compute_metrics
from finroll.units import from_deg


class Passive:
    """Fins held at zero (inline: the harness must not depend on the baselines module)."""

    name = "inline-passive"
    Ts = 0.5  # s: every scenario of these tests

    def reset(self, x0, t0=0.0):
        self.calls = 0

    def step(self, x, t):
        self.calls += 1
        return StepResult(0.0)


class RateFeedback:
    """``u = -k p``, saturated at 20 deg: a controller whose states differ from passive."""

    name = "rate-feedback"
    Ts = 0.5

    def reset(self, x0, t0=0.0):
        pass

    def step(self, x, t):
        return StepResult(float(np.clip(-3.0 * x[1], -0.349, 0.349)))


class RaisesAt(Passive):
    """Passive until step ``k``, then raises."""

    name = "raises"

    def __init__(self, k):
        self.k = k

    def step(self, x, t):
        if self.calls == self.k:
            raise RuntimeError("solver exploded")
        return super().step(x, t)


def linear_decay():
    """The decay scenario reduced to its linear part (fin flow damping stays: it is linear)."""
    return load_scenario("decay").replace(overrides={"kpp": 0.0, "c3": 0.0, "c5": 0.0})


def positive_peaks(t, y):
    """Interior local maxima with y > 0, refined by a parabola through three samples."""
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]) & (y[1:-1] > 0)) + 1
    ym, y0, yp = y[i - 1], y[i], y[i + 1]
    denom = ym - 2 * y0 + yp
    shift = 0.5 * (ym - yp) / denom  # in samples
    h = t[1] - t[0]
    return t[i] + shift * h, y0 - 0.25 * (ym - yp) * shift


def test_linear_free_decay_recovers_period_and_damping():
    """Issue criterion: a free decay of the linear part recovers T and zeta to 1 %."""
    sc = linear_decay()
    p = sc.truth_params()
    r = simulate(Passive(), sc)
    assert r.error is None
    tp, yp = positive_peaks(r.t, r.x[:, 0])
    tp, yp = tp[:4], yp[:4]  # four peaks after the start: well above rounding noise
    delta = float(np.mean(np.log(yp[:-1] / yp[1:])))  # logarithmic decrement
    Td = float(np.mean(np.diff(tp)))  # damped period
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)  # exact for a linear oscillator
    Tn = Td * math.sqrt(1 - zeta**2)  # undamped period from the damped one
    err_zeta = zeta / p.damping_ratio - 1
    err_T = Tn / (2 * math.pi / p.natural_frequency) - 1
    print(
        f"\nlinear decay: zeta {zeta:.6f} vs {p.damping_ratio:.6f} ({100 * err_zeta:+.4f} %), "
        f"T {Tn:.5f} s vs {2 * math.pi / p.natural_frequency:.5f} s ({100 * err_T:+.4f} %), "
        f"damped period {Td:.4f} s, successive-peak ratio {math.exp(delta):.4f}"
    )
    assert abs(err_zeta) < 0.01
    assert abs(err_T) < 0.01

    # the full nonlinear decay, for the record (not asserted): the paper's test gave 10 : 4.5
    full = simulate(Passive(), load_scenario("decay"))
    _, yf = positive_peaks(full.t, full.x[:, 0])
    print(
        f"nonlinear decay: first peak ratio 10 deg / {np.degrees(yf[0]):.3f} deg = "
        f"{np.radians(10.0) / yf[0]:.4f}; next {yf[0] / yf[1]:.4f} (paper: 10 / 4.5 = 2.2222)"
    )


@pytest.mark.parametrize("preset", ["paper-consistent", "paper-printed"])
def test_energy_never_increases_without_waves(preset):
    """E = 0.5 I p^2 + Delta int GZ: hull damping and fixed fins only dissipate."""
    sc = load_scenario("decay").replace(preset=preset)
    prm = sc.truth_params()
    r = simulate(Passive(), sc)
    phi, p = r.x[:, 0], r.x[:, 1]
    assert np.all(r.x[:, 2] == 0.0)  # fins fixed
    pot = prm.Delta * (prm.c1 * phi**2 / 2 + prm.c3 * phi**4 / 4 + prm.c5 * phi**6 / 6)
    energy = 0.5 * prm.inertia * p**2 + pot
    e0 = energy[0]
    assert np.max(np.diff(energy)) <= 1e-9 * e0
    # and it does dissipate: the linear decay alone gives exp(-2 zeta w_n t) at the end
    bound = math.exp(-2 * prm.damping_ratio * prm.natural_frequency * r.t[-1])
    assert energy[-1] < 10 * bound * e0


def test_same_scenario_is_bit_identical_and_waves_are_shared():
    sc = load_scenario("ss5").replace(duration=300.0, transient=60.0)
    a = simulate(Passive(), sc)
    truth.wave_grid.cache_clear()  # recomputed, not just cached
    truth.truth_model.cache_clear()
    b = simulate(Passive(), sc)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.tau_d, b.tau_d)
    assert compute_metrics(a) == compute_metrics(b)
    c = simulate(RateFeedback(), sc)
    d = simulate(RaisesAt(100), sc)
    assert np.array_equal(c.tau_d, a.tau_d)  # every controller sees the same waves
    assert np.array_equal(d.tau_d, a.tau_d[:101])
    assert not np.allclose(c.x[:, 0], a.x[:, 0])  # ... while their motions differ
    # and the waves are the scenario's, independently evaluated
    # same sea; the harness's fine-grid sum and the direct sum agree to rounding (1e-12 of max)
    direct = sc.wave_moment(a.t)
    np.testing.assert_allclose(a.tau_d, direct, rtol=0, atol=1e-12 * np.abs(direct).max())
    assert np.std(a.tau_d) > 0


def test_a_raising_controller_keeps_the_earlier_samples():
    sc = load_scenario("paper")
    ok = simulate(Passive(), sc)
    bad = simulate(RaisesAt(25), sc)
    assert bad.failed and "RuntimeError" in bad.error and "solver exploded" in bad.error
    assert "step 25" in bad.error
    assert (bad.u.shape, bad.x.shape, bad.t.shape, bad.x_measured.shape) == (
        (25,),
        (26, 3),
        (26,),
        (25, 3),
    )
    assert np.array_equal(bad.x, ok.x[:26]) and bad.t[-1] == 25 * sc.Ts
    assert len(bad.status) == len(bad.info) == 25
    assert compute_metrics(bad)["stopped_early"] == 1.0


def test_non_finite_command_stops_the_run():
    class NaNAt3(Passive):
        def step(self, x, t):
            k = self.calls
            super().step(x, t)
            return StepResult(math.nan if k == 3 else 0.0)

    r = simulate(NaNAt3(), load_scenario("paper"))
    assert r.failed and "non-finite" in r.error and r.n_steps == 3


def test_measurement_noise_has_the_requested_std_and_is_reproducible():
    sig_phi, sig_p = from_deg(0.5), from_deg(0.2)
    sc = load_scenario("decay").replace(
        duration=1800.0, roll_std=sig_phi, rate_std=sig_p, noise_seed=3
    )
    a, b = simulate(Passive(), sc), simulate(Passive(), sc)
    assert np.array_equal(a.x_measured, b.x_measured)
    e = a.x_measured - a.x[:-1]
    n = e.shape[0]
    # sample std of n normal draws: standard error sigma / sqrt(2 n); allow 5 of them
    for col, sig in ((0, sig_phi), (1, sig_p)):
        assert abs(np.std(e[:, col]) / sig - 1) < 5 / math.sqrt(2 * n)
        assert abs(np.mean(e[:, col])) < 5 * sig / math.sqrt(n)
    assert abs(np.corrcoef(e[:, 0], e[:, 1])[0, 1]) < 5 / math.sqrt(n)
    assert np.all(e[:, 2] == 0.0)  # the fin angle is measured exactly
    # measurement noise does not touch the truth: passive ignores it
    clean = simulate(Passive(), sc.replace(roll_std=0.0, rate_std=0.0))
    assert np.array_equal(clean.x, a.x)
    other = simulate(Passive(), sc.replace(noise_seed=4))
    assert not np.array_equal(other.x_measured, a.x_measured)


def test_statuses_info_timing_and_progress_are_recorded():
    class Busy(Passive):
        name = "busy"

        def step(self, x, t):
            k = self.calls
            super().step(x, t)
            time.sleep(0.002)
            st = Status.INFEASIBLE if k % 3 == 0 else Status.OK
            return StepResult(0.0, st, wall_time=1.0, solver_time=1e-3, iterations=k, info={"k": k})

    calls = []
    sc = load_scenario("paper").replace(duration=20.0, transient=0.0)
    r = simulate(Busy(), sc, progress=lambda d, n: calls.append((d, n)))
    assert list(r.status[:4]) == ["infeasible", "ok", "ok", "infeasible"]
    assert [i["k"] for i in r.info] == list(range(40))
    assert np.all(r.wall_time >= 0.002) and np.all(r.wall_time < 1.0)  # the harness's clock
    assert np.all(r.controller_wall_time == 1.0)
    assert np.all(r.solver_time == 1e-3) and np.array_equal(r.iterations, np.arange(40.0))
    assert compute_metrics(r)["failed_steps"] == 14.0  # k = 0, 3, ..., 39
    assert calls[-1] == (40, 40) and len(calls) <= 101
    assert all(a[0] < b[0] for a, b in itertools.pairwise(calls))


def test_preview_matches_the_harness_waves():
    seen = {}

    class Peek(Passive):
        def __init__(self, problem):
            self.preview = problem.preview

        def step(self, x, t):
            seen[self.calls] = self.preview(t, 5)
            return super().step(x, t)

    sc = load_scenario("ss6").replace(duration=60.0, transient=0.0, preview=True, inertia_rel=0.1)
    r = simulate(Peek(sc.control_problem()), sc)
    scale = np.abs(r.tau_d).max()
    for k in (0, 17, 100):
        np.testing.assert_allclose(seen[k], r.tau_d[k : k + 5], rtol=0, atol=1e-12 * scale)


def test_result_json_and_csv_round_trip(tmp_path):
    r = simulate(RaisesAt(30), load_scenario("paper-consistent"))
    back = SimResult.from_json(r.to_json(tmp_path / "r.json"))
    again = SimResult.from_json(tmp_path / "r.json")
    for name in ("t", "x", "x_measured", "u", "alpha_e", "tau_d", "solver_time", "wall_time"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
        np.testing.assert_array_equal(getattr(again, name), getattr(r, name))
    assert (back.error, back.limits, list(back.status)) == (r.error, r.limits, list(r.status))
    r.to_csv(tmp_path / "r.csv")
    with (tmp_path / "r.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == r.t.size
    assert {"t_s", "phi_rad", "p_rad_s", "alpha_c_rad", "tau_d_N_m"} <= set(rows[0])
    assert [float(row["phi_rad"]) for row in rows] == r.x[:, 0].tolist()  # exact repr
    assert rows[-1]["alpha_c_rad"] == "" and rows[0]["status"] == "ok"


def test_alpha_e_and_fin_moment_are_the_truth_models():
    sc = load_scenario("paper-consistent")
    r = simulate(RateFeedback(), sc)
    prm = sc.truth_params()
    # alpha_e = alpha_m - atan(R p / V) (physical sign), checked by hand
    want = r.x[:, 2] - np.arctan(prm.fin_lever * r.x[:, 1] / prm.speed)
    np.testing.assert_allclose(r.alpha_e, want, rtol=1e-12, atol=1e-15)
    assert np.abs(r.fin_moment).max() > 0


def test_passive_wave_response_matches_an_independent_ode_solution():
    """The truth step (waves varying inside each sample) against scipy's adaptive solver."""
    from scipy.integrate import solve_ivp

    from finroll.plant.lift import lift_coefficient

    sc = load_scenario("paper-consistent").replace(duration=60.0, transient=0.0)
    prm = sc.truth_params()
    sea = sc.make_sea()

    def rhs(t, y):
        phi, p = y
        alpha_e = -math.atan(prm.fin_lever * p / prm.speed)  # fins fixed at 0, physical sign
        fin = prm.fin_moment_scale * lift_coefficient(alpha_e, prm.lift_slope, prm.alpha_stall)
        gz = prm.c1 * phi + prm.c3 * phi**3 + prm.c5 * phi**5
        tau = float(sea.roll_moment(t, prm))
        return [p, (tau + fin - prm.kp * p - prm.kpp * p * abs(p) - prm.Delta * gz) / prm.inertia]

    r = simulate(Passive(), sc)
    ref = solve_ivp(rhs, (0.0, 60.0), sc.x0[:2], t_eval=r.t, rtol=1e-11, atol=1e-13)
    # RK4 at h = 0.025 s: local error ~ (w h)^5 / 120 per step, far below 1e-6 of the motion;
    # holding the wave per sample instead would miss by ~ w Ts / 2 = 10 %
    scale = np.abs(ref.y[0]).max()
    np.testing.assert_allclose(r.x[:, 0], ref.y[0], rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(r.x[:, 1], ref.y[1], rtol=0, atol=1e-6 * np.abs(ref.y[1]).max())


def test_a_controller_of_another_sample_time_is_refused_in_one_line():
    from finroll.controllers.registry import make_controller
    from finroll.errors import ScenarioError

    sc = load_scenario("paper")
    quarter = make_controller("pid", sc.replace(Ts=0.25).control_problem())
    with pytest.raises(ScenarioError) as info:
        simulate(quarter, sc)
    text = str(info.value)
    assert "\n" not in text and "Ts = 0.25 s" in text and "Ts_s = 0.5 s" in text
    assert "'pid'" in text and "'paper'" in text
    rounding = Passive()
    rounding.Ts = 0.5 * (1 + 1e-12)  # the same sample time to rounding
    assert simulate(rounding, sc.replace(duration=2.0, transient=0.0)).ok
    off = Passive()
    off.Ts = 0.5 * (1 + 1e-6)  # not rounding any more
    with pytest.raises(ScenarioError, match="samples at"):
        simulate(off, sc)


class Bare:
    """Only the protocol's methods: no sample time."""

    name = "bare"

    def reset(self, x0, t0=0.0):
        pass

    def step(self, x, t):
        return StepResult(0.0)


@pytest.mark.parametrize("ts", [None, "0.5", True])
def test_a_controller_without_a_sample_time_is_refused(ts):
    from finroll.errors import ScenarioError

    ctrl = Bare()
    if ts is not None:
        ctrl.Ts = ts
    with pytest.raises(ScenarioError, match="'bare' has no sample time") as info:
        simulate(ctrl, load_scenario("paper"))
    assert "\n" not in str(info.value) and "Ts [s]" in str(info.value)


def test_a_resolved_scenario_is_not_resolved_again(monkeypatch):
    """The harness reads truth, sea, noise and x0 from the resolution it is given."""
    from finroll.scenario import Scenario

    sc = load_scenario("ss5").replace(duration=30.0, transient=0.0, roll0=0.1, roll_std=0.01)
    want = simulate(RateFeedback(), sc)
    resolved = sc.resolve()

    def refused(*args, **kwargs):
        raise AssertionError("went back to the scenario")

    for method in ("resolve", "truth_params", "controller_params", "make_sea", "control_problem"):
        monkeypatch.setattr(Scenario, method, refused)
    got = simulate(RateFeedback(), resolved)
    assert np.array_equal(got.x, want.x) and np.array_equal(got.x_measured, want.x_measured)
    assert np.array_equal(got.tau_d, want.tau_d)


def test_the_result_carries_the_truth_plant_it_ran_on(tmp_path):
    sc = load_scenario("paper").replace(duration=10.0, transient=0.0, inertia_rel=0.2)
    r = simulate(Passive(), sc)
    assert r.truth == sc.truth_params() and r.truth != sc.controller_params()
    assert r.limits.alpha_sat == r.truth.alpha_sat
    back = SimResult.from_json(r.to_json(tmp_path / "r.json"))
    assert back.truth == r.truth and back.truth.beam == 32.207
    # a record of the earlier layout (truth parameters in meta only) still reads
    old = r.to_dict()
    del old["truth"]
    old["meta"] = {**old["meta"], "truth_params": r.truth.to_dict()}
    assert SimResult.from_dict(old).truth == r.truth
