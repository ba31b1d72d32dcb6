"""Tests of finroll.simulation.metrics on hand-built results whose answers are known in closed
form."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from finroll.controllers.base import Limits
from finroll.errors import ParameterError, UnknownNameError
from finroll.plant.params import ShipParams
from finroll.simulation.harness import SimResult
from finroll.simulation.metrics import (
    NORDFORSK,
    compute_metrics,
    deck_edge,
    metric_notes,
    motion_sickness_incidence,
    nordforsk_pass,
    timing_summary,
)
from finroll.units import G

TS = 0.25  # s: 60 samples per 15 s period, so sin(w t) = 1 falls on a sample
W = 2 * math.pi / 15.0  # rad/s
LIMITS = Limits(alpha_sat=math.radians(20.0), slew=math.radians(20.0), alpha_stall=0.62)


def make_result(
    phi,
    p=None,
    alpha_m=None,
    *,
    alpha_e=None,
    rate=None,
    status=None,
    wall=None,
    solver=None,
    error=None,
    transient=60.0,
    Ts=TS,
    name="hand",
    truth=None,
):
    """A SimResult with the given sample series (n+1 samples, n steps)."""
    m = phi.size
    t = np.arange(m) * Ts
    z = np.zeros(m)
    x = np.column_stack([phi, z if p is None else p, z if alpha_m is None else alpha_m])
    n = m - 1
    return SimResult(
        scenario=name,
        controller="hand",
        t=t,
        x=x,
        x_measured=x[:-1].copy(),
        u=np.zeros(n),
        alpha_e=z if alpha_e is None else alpha_e,
        tau_d=z,
        fin_moment=z,
        fin_rate_max=np.zeros(n) if rate is None else rate,
        wall_time=np.full(n, 1e-3) if wall is None else wall,
        solver_time=np.full(n, np.nan) if solver is None else solver,
        iterations=np.full(n, np.nan),
        status=np.array(["ok"] * n if status is None else status, dtype=str),
        info=[{}] * n,
        error=error,
        Ts=Ts,
        limits=LIMITS,
        transient=transient,
        truth=truth,
    )


def sinusoid(amp_deg=5.0, periods=20):
    """``phi = A sin(w t)`` over an integer number of periods, end sample excluded."""
    t = np.arange(periods * 60) * TS
    a = math.radians(amp_deg)
    return a * np.sin(W * t), a * W * np.cos(W * t)


def test_sinusoid_rms_significant_and_max():
    phi, p = sinusoid(5.0)
    m = compute_metrics(make_result(phi, p))
    # integer periods of equally spaced samples: sum sin^2 = N / 2 exactly, mean 0
    assert m["rms_roll_deg"] == pytest.approx(5.0 / math.sqrt(2), rel=1e-12)
    assert m["rms_roll_ss_deg"] == pytest.approx(5.0 / math.sqrt(2), rel=1e-12)
    assert m["significant_roll_deg"] == pytest.approx(2 * 5.0 / math.sqrt(2), rel=1e-12)
    assert m["max_roll_deg"] == pytest.approx(5.0, rel=1e-12)
    assert m["max_rate_deg_s"] == pytest.approx(5.0 * W, rel=1e-12)
    assert math.isnan(m["roll_reduction_pct"])
    assert m["stopped_early"] == 0.0 and m["failed_steps"] == 0.0
    assert all(isinstance(v, float) for v in m.values())


def test_transient_window():
    phi, _ = sinusoid(5.0)
    phi[:240] *= 3.0  # a large transient in the first 60 s (4 periods)
    m = compute_metrics(make_result(phi))
    assert m["rms_roll_ss_deg"] == pytest.approx(5.0 / math.sqrt(2), rel=1e-12)
    assert m["max_roll_deg"] == pytest.approx(15.0, rel=1e-12)
    # the whole run: 4 of 20 periods at 3 A -> rms^2 = (4 * 9 + 16) / 20 A^2 / 2
    assert m["rms_roll_deg"] == pytest.approx(5.0 * math.sqrt(52 / 20 / 2), rel=1e-12)
    # an explicit transient overrides the scenario's: from t = 0 the rms is the whole run's
    assert compute_metrics(make_result(phi), transient=0.0)["rms_roll_ss_deg"] == pytest.approx(
        m["rms_roll_deg"], rel=1e-12
    )


def test_roll_reduction_of_half_amplitude_is_50_percent():
    phi, _ = sinusoid(5.0)
    ref = make_result(phi)
    ctrl = make_result(0.5 * phi)
    m = compute_metrics(ctrl, reference=ref)
    assert m["roll_reduction_pct"] == pytest.approx(50.0, rel=1e-12)
    assert m["max_roll_reduction_pct"] == pytest.approx(50.0, rel=1e-12)
    assert compute_metrics(ref, reference=ref)["roll_reduction_pct"] == 0.0
    with pytest.raises(ValueError, match="same scenario"):
        compute_metrics(ctrl, reference=make_result(phi, name="other"))


def test_rms_and_std_roll_reductions_differ_by_a_list():
    # passive: A sin; controlled: A/2 sin around a list L. std removes the list, rms counts it:
    # std RR = 50 %, rms RR = 100 (1 - sqrt(A^2/8 + L^2) / (A/sqrt 2)) (whole periods)
    phi, _ = sinusoid(5.0)
    amplitude, heel = math.radians(5.0), math.radians(0.7)
    m = compute_metrics(make_result(0.5 * phi + heel), reference=make_result(phi))
    assert m["roll_reduction_pct"] == pytest.approx(50.0, rel=1e-9)
    want = 100.0 * (1.0 - math.sqrt(amplitude**2 / 8 + heel**2) / (amplitude / math.sqrt(2)))
    assert m["rms_roll_reduction_pct"] == pytest.approx(want, rel=1e-9)
    no_list = compute_metrics(make_result(0.5 * phi), reference=make_result(phi))
    assert no_list["rms_roll_reduction_pct"] == pytest.approx(50.0, rel=1e-9)


def test_fin_usage_and_stall():
    n1 = 400  # 401 samples, 100 s
    alpha_m = np.zeros(n1 + 1)
    alpha_m[:100] = LIMITS.alpha_sat  # 100 of 401 samples on the angle limit
    alpha_m[100:110] = np.linspace(0.99 * LIMITS.alpha_sat, 0.0, 10)  # below the limit
    alpha_e = np.zeros(n1 + 1)
    alpha_e[:20] = 0.7  # 20 samples past stall
    alpha_e[5] = 1.2 * LIMITS.alpha_stall
    rate = np.zeros(n1)
    rate[:40] = LIMITS.slew  # 40 of 400 steps at the rate limit
    rate[40] = 0.5 * LIMITS.slew
    status = ["ok"] * n1
    status[3], status[7], status[9] = "infeasible", "failed", "inaccurate"
    r = make_result(np.zeros(n1 + 1), alpha_m=alpha_m, alpha_e=alpha_e, rate=rate, status=status)
    m = compute_metrics(r)
    assert m["max_fin_deg"] == pytest.approx(20.0, rel=1e-12)
    assert m["time_at_angle_limit_pct"] == pytest.approx(100 * 100 / 401, rel=1e-12)
    assert m["time_at_rate_limit_pct"] == pytest.approx(10.0, rel=1e-12)
    assert m["max_fin_rate_deg_s"] == pytest.approx(20.0, rel=1e-12)
    assert m["max_alpha_e_over_stall"] == pytest.approx(1.2, rel=1e-12)
    assert m["max_alpha_e_deg"] == pytest.approx(math.degrees(1.2 * 0.62), rel=1e-12)
    assert m["stall_fraction"] == pytest.approx(20 / 401, rel=1e-12)
    assert m["failed_steps"] == 2.0  # "inaccurate" is not a failure
    assert m["rms_fin_deg"] == pytest.approx(
        math.degrees(math.sqrt(np.sum(alpha_m**2) / 401)), rel=1e-12
    )


def test_rms_fin_rate_of_a_constant_ramp():
    alpha_m = np.radians(2.0) * np.arange(41) * TS  # 2 deg/s
    m = compute_metrics(make_result(np.zeros(41), alpha_m=alpha_m, transient=0.0))
    assert m["rms_fin_rate_deg_s"] == pytest.approx(2.0, rel=1e-12)


def test_error_flag():
    phi, _ = sinusoid()
    assert compute_metrics(make_result(phi, error="boom"))["stopped_early"] == 1.0


def test_timing_summary_and_deadline_misses():
    phi = np.zeros(101)
    wall = np.arange(1, 101) * 1e-3  # 1 .. 100 ms
    t = timing_summary(make_result(phi, wall=wall, Ts=0.05, transient=0.0))
    assert t["step_wall_ms_p50"] == pytest.approx(50.5, rel=1e-12)
    assert t["step_wall_ms_p95"] == pytest.approx(95.05, rel=1e-12)
    assert t["step_wall_ms_max"] == pytest.approx(100.0, rel=1e-12)
    assert t["deadline_misses"] == 50.0  # 51 .. 100 ms exceed Ts = 50 ms
    assert t["deadline_miss_pct"] == pytest.approx(50.0)
    assert math.isnan(t["solver_ms_p50"])


def test_msi_against_a_hand_computation():
    amp, y = 20.0, 20.0  # deg, m
    phi, p = sinusoid(amp, periods=20)
    r = make_result(phi, p, transient=60.0)  # window: 16 periods, 960 samples
    out = motion_sickness_incidence(r, lateral_distance=y)
    # central differences of p = A w cos(w t) give A w^2 sin(w t) sin(w h)/(w h); the mean
    # of |sin| over 60 equally spaced samples per period is cot(pi/60)/30 (sum of sines)
    a_w2 = y * math.radians(amp) * W**2
    sinc = math.sin(W * TS) / (W * TS)
    a_hand = a_w2 * sinc * (1 / math.tan(math.pi / 60)) / 30
    # the last sample uses a one-sided difference; |its accel| < 0.21 A w^2 y here, so it
    # moves the mean of 960 samples by less than 0.21 / (960 * 0.636) = 3.4e-4
    assert out["accel_mean_abs_m_s2"] == pytest.approx(a_hand, rel=5e-4)
    # Welch, 256-sample Hann segments: the tone (4.27 cycles a segment) leaks into the bins
    # beside it almost symmetrically; measured 6.2e-4 low. Its effect on the MSI: d mu / d w
    # = 4.64 log10(w) / (w ln 10) = -1.8 s, so 2.6e-4 rad/s moves the MSI by < 0.005 points
    assert out["omega_mean_rad_s"] == pytest.approx(W, rel=1e-3)
    mu = -0.819 + 2.32 * math.log10(W) ** 2
    z = (math.log10(a_hand / G) - mu) / 0.4
    msi_hand = 100 * 0.5 * (1 + math.erf(z / math.sqrt(2)))
    # d MSI / d ln a <= 100 phi(z) / (0.4 ln 10) < 44: a 5e-4 error in a gives < 0.03 points
    assert out["msi_pct"] == pytest.approx(msi_hand, abs=0.03)
    assert 1.0 < out["msi_pct"] < 20.0  # a mid-range value, where the check is sensitive
    assert out["exposure_h"] == 2.0 and out["lateral_distance_m"] == y
    with pytest.raises(ParameterError, match="exposure_h"):
        motion_sickness_incidence(r, y, exposure_h=8.0)
    assert motion_sickness_incidence(r, 0.0)["msi_pct"] == 0.0  # on the centreline


def test_nordforsk_criteria():
    assert NORDFORSK["merchant"].rms_roll_deg == 6.0
    assert NORDFORSK["naval"].rms_roll_deg == 4.0
    assert "NORDFORSK" in NORDFORSK["merchant"].source and "1987" in NORDFORSK["naval"].source
    assert nordforsk_pass(5.9) and not nordforsk_pass(6.1)
    assert nordforsk_pass(3.9, "naval") and not nordforsk_pass(4.1, "naval")
    with pytest.raises(UnknownNameError, match="merchant"):
        nordforsk_pass(1.0, "merchnt")


def test_deadline_misses_count_only_steps_longer_than_ts():
    # 1 .. 100 ms against Ts = 30 ms, not symmetric around Ts; one step exactly at Ts
    wall = np.arange(1, 101) * 1e-3
    wall[29] = 0.03  # exactly Ts: on time, not a miss
    t = timing_summary(make_result(np.zeros(101), wall=wall, Ts=0.03, transient=0.0))
    assert t["deadline_misses"] == 70.0  # 31 .. 100 ms
    assert t["deadline_miss_pct"] == pytest.approx(70.0, rel=1e-12)
    assert t["step_wall_ms_p50"] == pytest.approx(50.5, rel=1e-12)
    assert t["step_wall_ms_max"] == pytest.approx(100.0, rel=1e-12)


def test_solver_time_median_of_the_steps_that_report_one():
    # 3, 1, 2, 10 ms and three steps without a solver (NaN): the median of four is 2.5 ms,
    # the mean would be 4 ms, the median with NaN counted as 0 would be 1 ms
    solver = np.array([3e-3, np.nan, 1e-3, 2e-3, np.nan, 10e-3, np.nan])
    t = timing_summary(make_result(np.zeros(8), solver=solver, Ts=0.5, transient=0.0))
    assert t["solver_ms_p50"] == pytest.approx(2.5, rel=1e-12)
    assert t["step_wall_ms_p95"] == pytest.approx(1.0, rel=1e-12)  # every wall time 1 ms
    assert t["deadline_misses"] == 0.0


def test_timing_of_a_run_without_steps():
    t = timing_summary(make_result(np.zeros(1), Ts=0.5, transient=0.0))
    assert t["deadline_misses"] == 0.0
    for key in ("step_wall_ms_p50", "step_wall_ms_p95", "step_wall_ms_max", "deadline_miss_pct"):
        assert math.isnan(t[key])
    assert math.isnan(t["solver_ms_p50"])


def test_msi_mean_frequency_weights_each_bin_by_its_power():
    """Three sinusoids on three bins of the Welch segment: w_e = m1 / m0 = sum w A^2 / sum A^2.

    A tone on bin k of a 256-sample Hann segment puts power 1/4 on bins k - 1 and k + 1,
    symmetric about it, so the power-weighted mean frequency of the estimate is the tone's
    (to the leakage of its image at -w, below 1e-4 here)."""
    from finroll.simulation.spectrum import SEGMENT_SAMPLES

    n_window = 960  # samples after the transient
    t = np.arange(240 + n_window) * TS
    bins = (8, 20, 48)  # cycles per Welch segment
    amps = np.radians([4.0, 2.0, 1.0])
    omegas = [2 * math.pi * k / (SEGMENT_SAMPLES * TS) for k in bins]
    terms = list(enumerate(zip(amps, omegas, strict=True)))
    phi = sum(a * np.sin(w * t + 0.3 * j) for j, (a, w) in terms)
    p = sum(a * w * np.cos(w * t + 0.3 * j) for j, (a, w) in terms)
    phi = phi + np.radians(1.5)  # a mean heel: removed before the spectrum
    out = motion_sickness_incidence(make_result(phi, p, transient=60.0), lateral_distance=15.0)
    m0 = float(np.sum(amps**2))
    m1 = float(np.sum(np.array(omegas) * amps**2))
    assert out["omega_mean_rad_s"] == pytest.approx(m1 / m0, rel=1e-4)
    # not the amplitude-weighted mean, nor the plain mean of the frequencies
    assert abs(m1 / m0 - np.sum(np.array(omegas) * amps) / np.sum(amps)) > 0.02 * m1 / m0
    # the sign of the distance does not matter; too short a window is refused
    neg = motion_sickness_incidence(make_result(phi, p, transient=60.0), lateral_distance=-15.0)
    assert neg["msi_pct"] == out["msi_pct"] and neg["lateral_distance_m"] == -15.0
    short = make_result(phi, p, transient=t[-2])  # two samples after the transient
    with pytest.raises(ValueError, match="too few samples"):
        motion_sickness_incidence(short, 15.0)
    assert motion_sickness_incidence(make_result(phi, p, transient=t[-3]), 15.0)["msi_pct"] >= 0
    with pytest.raises(ParameterError, match="lateral_distance"):
        motion_sickness_incidence(make_result(phi, p), math.nan)


def test_reference_of_another_sample_time_is_refused():
    phi, _ = sinusoid(5.0)
    other = make_result(phi[::2], Ts=2 * TS)
    with pytest.raises(ValueError, match="same scenario"):
        compute_metrics(make_result(phi), reference=other)


def test_run_length_and_an_empty_window():
    phi, _ = sinusoid(5.0, periods=2)  # 120 samples, 119 steps, 29.75 s
    m = compute_metrics(make_result(phi, transient=0.0))
    assert m["n_steps"] == 119.0 and m["duration_s"] == pytest.approx(119 * TS, rel=1e-12)
    later = dataclasses.replace(make_result(phi, transient=0.0), t=100.0 + np.arange(120) * TS)
    assert compute_metrics(later)["duration_s"] == pytest.approx(119 * TS, rel=1e-12)
    late = compute_metrics(make_result(phi, transient=100.0))  # the transient outlasts the run
    assert math.isnan(late["rms_roll_ss_deg"]) and math.isnan(late["std_roll_ss_deg"])
    assert late["max_roll_deg"] == pytest.approx(m["max_roll_deg"], rel=1e-12)


def test_at_the_stall_angle_is_not_past_stall():
    alpha_e = np.zeros(11)
    alpha_e[3] = LIMITS.alpha_stall  # exactly at stall
    alpha_e[4] = -1.01 * LIMITS.alpha_stall  # past stall, negative side
    m = compute_metrics(make_result(np.zeros(11), alpha_e=alpha_e, transient=0.0))
    assert m["stall_fraction"] == pytest.approx(1 / 11, rel=1e-12)
    assert m["max_alpha_e_over_stall"] == pytest.approx(1.01, rel=1e-12)


def test_nordforsk_criterion_is_met_at_the_limit():
    assert nordforsk_pass(6.0) and nordforsk_pass(4.0, "naval")
    assert nordforsk_pass(4.0, "fast-small-craft") and not nordforsk_pass(4.01, "fast-small-craft")


def test_msi_is_a_metric_at_the_deck_edge_of_the_ships_own_beam():
    phi, p = sinusoid(20.0, periods=20)
    wide = make_result(phi, p, truth=ShipParams(beam=40.0))
    assert deck_edge(wide.truth) == 20.0
    m = compute_metrics(wide)
    # the same as the hand-checked MSI at 20 m (test_msi_against_a_hand_computation)
    assert m["msi_pct"] == motion_sickness_incidence(wide, 20.0)["msi_pct"]
    assert 1.0 < m["msi_pct"] < 20.0 and "msi_pct" not in metric_notes(wide)
    # half the beam, not the beam: a narrower ship feels less at its deck edge
    narrow = compute_metrics(make_result(phi, p, truth=ShipParams(beam=20.0)))["msi_pct"]
    assert narrow == motion_sickness_incidence(wide, 10.0)["msi_pct"] and narrow < m["msi_pct"]
    # the paper's beam by default, 32.207 m
    assert deck_edge(ShipParams()) == pytest.approx(16.1035, rel=1e-12)


def test_msi_is_null_with_its_reason_when_it_cannot_be_computed():
    phi, p = sinusoid(5.0)
    ship = ShipParams()
    # no truth plant: no beam to place the point
    bare = make_result(phi, p)
    assert math.isnan(compute_metrics(bare)["msi_pct"])
    assert "no truth plant" in metric_notes(bare)["msi_pct"]
    # too short after the transient
    short = make_result(phi, p, transient=(phi.size - 2) * TS, truth=ship)
    assert math.isnan(compute_metrics(short)["msi_pct"])
    assert "too few samples after the transient" in metric_notes(short)["msi_pct"]
    # a run that stopped early: no performance index, the MSI neither
    stopped = make_result(phi, p, error="boom", truth=ship)
    assert math.isnan(compute_metrics(stopped)["msi_pct"])
    assert metric_notes(stopped)["msi_pct"] == metric_notes(stopped)["rms_roll_deg"]
    # a ship at rest: no acceleration, nobody is sick (a number, not a gap)
    still = make_result(np.zeros(400), truth=ship, transient=0.0)
    assert compute_metrics(still)["msi_pct"] == 0.0


def test_significant_roll_only_for_irregular_seas_and_the_amplitude_for_regular_waves():
    from finroll.simulation.metrics import metric_notes

    phi, p = sinusoid(5.0)
    irregular = make_result(phi, p)  # no regular sea in its scenario: a statistic of a record
    regular = dataclasses.replace(irregular, meta={"scenario": {"sea": {"type": "regular"}}})
    m_irr, m_reg = compute_metrics(irregular), compute_metrics(regular)
    assert m_irr["significant_roll_deg"] == pytest.approx(2 * 5.0 / math.sqrt(2), rel=1e-12)
    assert m_irr["roll_amplitude_ss_deg"] == pytest.approx(5.0, rel=1e-12)  # max |phi|
    assert math.isnan(m_reg["significant_roll_deg"])
    # the steady amplitude of A sin(w t) sampled 60 times a period hits the crest exactly
    assert m_reg["roll_amplitude_ss_deg"] == pytest.approx(5.0, rel=1e-12)
    assert m_reg["rms_roll_ss_deg"] == m_irr["rms_roll_ss_deg"]  # nothing else changes
    assert "regular wave" in metric_notes(regular)["significant_roll_deg"]
    assert "significant_roll_deg" not in metric_notes(irregular)


def test_the_paper_scenario_reports_its_steady_amplitude_not_a_significant_roll():
    from finroll.scenario import load_scenario
    from finroll.simulation.comparison import run_comparison

    short = load_scenario("paper").replace(duration=120.0, transient=90.0)
    c = run_comparison(short, ["passive"])
    m = c.runs["passive"].metrics
    assert math.isnan(m["significant_roll_deg"])
    phi = c.reference.x[c.reference.t >= 90.0, 0]
    assert m["roll_amplitude_ss_deg"] == pytest.approx(math.degrees(np.max(np.abs(phi))))
    assert 14.0 < m["roll_amplitude_ss_deg"] < 17.0  # the paper's 16.1 deg, not yet steady
