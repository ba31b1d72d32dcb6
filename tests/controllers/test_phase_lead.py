"""``phase-lead``: the lead formula, the smooth relay, and its share of the fin authority."""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem
from finroll.controllers.baselines.phase_lead import PhaseLead, lead_angle
from finroll.controllers.baselines.pid import PID
from finroll.controllers.checker import check_controller
from finroll.errors import ParameterError
from finroll.plant.params import preset
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.studies.reproduce import fin_authority


@pytest.fixture(scope="module")
def problem() -> ControlProblem:
    return ControlProblem(preset("paper-printed"))


def test_auto_lead_is_the_relays_delay_at_the_natural_frequency(problem) -> None:
    prm, Ts = problem.params, problem.Ts
    w = math.sqrt(prm.Delta * prm.c1 / prm.inertia)
    # ZOH Ts/2 + late switch Ts/2 + slew ramp u_max/slew, then the actuator lag
    want = w * (Ts + prm.alpha_sat / prm.slew) + math.atan(w * prm.T_e)
    ctrl = PhaseLead(problem)
    assert ctrl.omega == pytest.approx(w, rel=1e-12)
    assert ctrl.lead == pytest.approx(want, rel=1e-12)
    assert 40.0 < math.degrees(ctrl.lead) < 41.5  # 40.8 deg on the paper's ship
    linear = w * Ts / 2 + math.atan(w * prm.T_e)
    assert PhaseLead(problem, lead_deg="linear").lead == pytest.approx(linear, rel=1e-12)
    assert lead_angle(problem, 2 * w, prm.alpha_sat) > ctrl.lead
    assert PhaseLead(problem, lead_deg=25.0).lead == pytest.approx(math.radians(25.0))


def test_smooth_relay_is_bounded_and_has_the_small_signal_gains(problem) -> None:
    ctrl = PhaseLead(problem, roll_sat_deg=2.0)
    u_max, w, th = problem.params.alpha_sat, ctrl.omega, ctrl.lead
    width = w * math.radians(2.0)
    assert ctrl.width == pytest.approx(width, rel=1e-12)
    assert ctrl.k_p == pytest.approx(u_max / width * math.cos(th), rel=1e-12)
    assert ctrl.k_phi == pytest.approx(-u_max / width * w * math.sin(th), rel=1e-12)
    # small signal: the first step from rest (below the rate limit) is -k_p p - k_phi phi
    x = np.array([math.radians(0.01), math.radians(0.004), 0.0])
    ctrl.reset(np.zeros(3))
    u = ctrl.step(x, 0.0).u
    assert u == pytest.approx(-(ctrl.k_p * x[1] + ctrl.k_phi * x[0]), rel=1e-4)
    # large signal: never beyond u_max, and the command moves at most slew Ts per step
    rng = np.random.default_rng(3)
    ctrl.reset(np.zeros(3))
    us = [ctrl.step(np.r_[rng.normal(0, 0.3, 2), 0.0], 0.5 * k).u for k in range(200)]
    assert max(abs(v) for v in us) <= u_max
    assert np.max(np.abs(np.diff([0.0, *us]))) <= problem.params.slew * problem.Ts * (1 + 1e-12)
    assert max(abs(v) for v in us) > 0.99 * u_max  # it does reach full stroke
    prm = problem.params
    assert ctrl.gm_change == pytest.approx(prm.K_alpha * ctrl.k_phi / (prm.Delta * prm.c1))
    assert ctrl.gm_change < 0  # a positive lead softens the hull


def test_omega_from_the_sea_or_a_number(problem) -> None:
    resolved = load_scenario("ss6").resolve()
    sea = resolved.sea
    w_e = 2 * math.pi / sea.Tp  # beam sea: cos(chi) = 0, the encounter frequency is the wave's
    assert resolved.problem.sea_frequency == pytest.approx(w_e, rel=1e-9)
    bow_q = load_scenario("ss6").replace(heading=math.radians(135.0)).resolve()
    k_u = w_e**2 / 9.81 * bow_q.sea.speed  # omega_e = omega - k U cos(chi), cos(135) < 0
    want = w_e - k_u * math.cos(math.radians(135.0))
    assert bow_q.problem.sea_frequency == pytest.approx(want, rel=1e-9)
    assert PhaseLead(resolved.problem, omega="sea").omega == pytest.approx(w_e, rel=1e-9)
    assert PhaseLead(problem, omega="sea").omega == problem.params.natural_frequency
    assert PhaseLead(problem, omega=0.5).omega == 0.5
    for name, bad in (("omega", "peak"), ("omega", -1.0), ("lead_deg", 95.0), ("lead_deg", True)):
        with pytest.raises(ParameterError) as info:
            PhaseLead(problem, **{name: bad})
        assert info.value.field == name


def test_default_omega_is_the_seas_on_an_irregular_sea_and_natural_on_a_regular_wave() -> None:
    # ss5: beam JONSWAP, the encounter frequency of the peak is 2 pi / Tp (cos 90 deg = 0)
    irregular = load_scenario("ss5").resolve()
    assert irregular.problem.irregular_sea
    w_sea = 2 * math.pi / irregular.sea.Tp
    assert PhaseLead(irregular.problem).omega == pytest.approx(w_sea, rel=1e-12)
    # paper: a regular wave whose encounter frequency is not the natural one
    regular = load_scenario("paper").resolve()
    assert not regular.problem.irregular_sea
    w_n = regular.problem.params.natural_frequency
    assert regular.problem.sea_frequency is not None
    assert abs(regular.problem.sea_frequency - w_n) > 1e-3 * w_n
    assert PhaseLead(regular.problem).omega == pytest.approx(w_n, rel=1e-12)
    # calm water and a problem without a scenario: natural
    assert PhaseLead(ControlProblem(preset("paper-printed"))).omega == pytest.approx(
        preset("paper-printed").natural_frequency, rel=1e-12
    )
    # the explicit choices still override the default
    assert PhaseLead(irregular.problem, omega="natural").omega == pytest.approx(
        irregular.problem.params.natural_frequency, rel=1e-12
    )
    assert PhaseLead(regular.problem, omega="sea").omega == pytest.approx(
        regular.problem.sea_frequency, rel=1e-12
    )


def test_conformance(problem) -> None:
    check_controller(PhaseLead(problem), problem, n_steps=20)


@pytest.mark.parametrize(("scenario", "share_min"), [("paper", 85.0)])
def test_the_relay_reaches_most_of_the_fin_authority_bound(scenario, share_min) -> None:
    # 120 s (60 s of steady roll after the transient; 200 s gives 93.8 % of 26.79 %)
    sc = load_scenario(scenario).replace(duration=120.0, transient=60.0)
    resolved = sc.resolve()
    comparison = run_comparison(resolved, ["phase-lead"])
    tau0 = float(np.max(np.abs(comparison.reference.tau_d)))
    bound = fin_authority(resolved.truth, tau0)["reduction_bound_pct"]
    rr = comparison.runs["phase-lead"].metrics["roll_reduction_pct"]
    assert 26.0 < bound < 27.5  # (4/pi) M_fin / tau0 on paper-printed
    assert share_min <= 100 * rr / bound <= 100.0  # measured: 93.9 %


def test_pid_gain_scale_multiplies_every_gain(problem) -> None:
    base = PID(problem)
    scaled = PID(problem, gain_scale=0.3)
    for k in ("kp", "ki", "kd"):
        assert getattr(scaled, k) == pytest.approx(0.3 * getattr(base, k), rel=1e-15)
    assert PID(problem, kp=2.0, gain_scale=0.5).kp == 1.0
    with pytest.raises(ParameterError) as info:
        PID(problem, gain_scale=0.0)
    assert info.value.field == "gain_scale"
