"""The Sea protocol: what callers ask of a sea (peak frequency, moment spectrum, regular or
not) answered by both seas from one moment model, checked against independent computations."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from finroll.plant.params import preset
from finroll.plant.sea import Sea, peak_encounter_frequency
from finroll.plant.waves import IrregularSea, RegularWave, encounter_frequency, moment_per_slope
from finroll.units import G

SHIP = SimpleNamespace(Ixx=3.4e7, Delta=2.6e7, GM=1.1, wave_slope_coefficient=0.8)


@pytest.mark.parametrize("model", ["paper", "froude-krylov"])
def test_the_moment_model_is_the_papers_eq_12_or_froude_krylov(model: str) -> None:
    we = np.array([0.2, 0.419, 1.3])
    want = SHIP.Ixx * we**2 if model == "paper" else np.full(3, 0.8 * 2.6e7 * 1.1)
    np.testing.assert_allclose(moment_per_slope(model, SHIP, we), want, rtol=1e-15)
    t = np.linspace(0.0, 60.0, 7)
    wave = RegularWave(0.5, 0.1, heading=math.radians(60.0), speed=5.0, moment_model=model)
    slope = 0.1 * math.sin(math.radians(60.0)) * np.cos(wave.omega_e * t)
    c = SHIP.Ixx * wave.omega_e**2 if model == "paper" else 0.8 * 2.6e7 * 1.1
    np.testing.assert_allclose(wave.roll_moment(t, SHIP), c * slope, rtol=1e-12)


def test_an_irregular_seas_moment_is_each_components_slope_times_its_factor() -> None:
    sea = IrregularSea(3.0, 9.0, heading=math.radians(120.0), speed=6.0, moment_model="paper")
    t = np.array([0.0, 13.7, 401.2])
    direct = [
        np.sum(
            SHIP.Ixx
            * sea.omega_e_i**2
            * sea.slope_amplitude_i
            * np.cos(sea.omega_e_i * tk + sea.phase_i)
        )
        for tk in t
    ]
    np.testing.assert_allclose(sea.roll_moment(t, SHIP), direct, rtol=1e-9)


def test_the_seas_answer_the_protocol_without_a_type_test() -> None:
    regular = RegularWave(2 * math.pi / 15.0, 0.1, speed=9.26)
    irregular = IrregularSea(4.0, 10.0, heading=math.radians(135.0), speed=9.26)
    for sea in (regular, irregular):
        assert isinstance(sea.regular, bool)
        typed: Sea = sea  # mypy checks the protocol
        assert typed.top_frequency > 0.0
    assert regular.regular and not irregular.regular
    # beam sea: the encounter frequency is the wave frequency, whatever the speed
    assert peak_encounter_frequency(regular) == pytest.approx(2 * math.pi / 15.0, rel=1e-15)
    w0 = 2 * math.pi / 10.0
    want = abs(w0 - w0**2 * 9.26 * math.cos(math.radians(135.0)) / G)
    assert peak_encounter_frequency(irregular) == pytest.approx(want, rel=1e-12)
    assert peak_encounter_frequency(None) is None
    # a following sea as fast as the waves meets the ship at zero frequency
    w = 1.0
    U = G / w  # w_e = w - w^2 U / g = 0
    assert RegularWave(w, 0.1, heading=0.0, speed=U).peak_encounter_frequency is None
    assert encounter_frequency(w, U, 0.0) == pytest.approx(0.0, abs=1e-15)


def test_a_regular_waves_spectrum_is_a_line_holding_half_the_squared_amplitude() -> None:
    ship = preset("paper-printed")
    wave = RegularWave(2 * math.pi / 15.0, 0.1)
    we = np.linspace(0.005, 1.0, 400)
    S = wave.moment_spectrum(we, ship)
    amplitude = ship.Ixx * wave.omega_e**2 * 0.1  # eq. 12 at the crest, beam sea
    assert np.count_nonzero(S) == 1
    assert we[np.argmax(S)] == pytest.approx(wave.omega_e, abs=0.5 * (we[1] - we[0]))
    dw = we[1] - we[0]
    assert float(np.max(S)) * dw == pytest.approx(amplitude**2 / 2.0, rel=1e-12)


@pytest.mark.parametrize("model", ["froude-krylov", "paper"])
def test_an_irregular_seas_moment_spectrum_holds_the_records_variance(model: str) -> None:
    """Independent: the variance of a 3 h synthesised record of the moment (its components'
    amplitudes are drawn from the same spectrum; sampling spread about 2 %)."""
    ship = preset("paper-consistent")
    sea = IrregularSea(4.0, 10.0, speed=9.26, n_components=400, moment_model=model, seed=3)
    we = np.linspace(0.005, 1.05 * sea.top_frequency, 1200)
    S = sea.moment_spectrum(we, ship)
    spectral = float(np.sum(S) * (we[1] - we[0]))
    record = sea.roll_moment(np.arange(0.0, 3 * 3600.0, 0.25), ship)
    # the components' own variance sum (a_i^2 / 2) is the spectrum's Riemann sum on the bins
    c = moment_per_slope(model, ship, np.abs(sea.omega_e_i))
    components = float(np.sum((c * sea.slope_amplitude_i) ** 2) / 2.0)
    assert spectral == pytest.approx(components, rel=0.03)
    assert np.var(record) == pytest.approx(components, rel=0.03)
    # Froude-Krylov peaks near the wave spectrum's peak (beam sea: 2 pi / Tp); the paper's
    # moment grows as w^4 on top of the slope's w^4 and peaks at the top of the band
    peak = we[np.argmax(S)]
    if model == "froude-krylov":
        assert peak == pytest.approx(2 * math.pi / 10.0, rel=0.15)
    else:
        assert peak == pytest.approx(sea.omega_max, rel=0.01)
