"""Tests of finroll.scenario: shipped scenarios, SI values, validation messages, truth changes."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from finroll.errors import ScenarioError, UnknownNameError
from finroll.plant.params import ShipParams
from finroll.plant.waves import SEA_STATES, IrregularSea, RegularWave
from finroll.scenario import (
    Scenario,
    SeaSpec,
    list_scenarios,
    load_scenario,
    scenario_from_dict,
)

DOCS = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"
REQUIRED = {"paper", "paper-consistent", "decay", "ss4", "ss5", "ss6", "ss7"}


def test_required_scenarios_are_shipped():
    assert REQUIRED <= set(list_scenarios())


@pytest.mark.parametrize("name", list_scenarios())
def test_every_shipped_scenario_loads_and_round_trips(name):
    s = load_scenario(name)
    assert s.name == name
    assert s.n_steps * s.Ts == pytest.approx(s.duration, rel=1e-12)
    assert scenario_from_dict(s.to_dict()) == s  # the dict form loses nothing
    hash(s)  # frozen and hashable: usable as a cache key
    if s.family == "ship4":  # the container ship's seas: tests/ship/test_ship_runs.py
        return
    sea = s.make_sea()
    kind = {"none": type(None), "regular": RegularWave, "spectrum": IrregularSea}[s.sea.type]
    assert isinstance(sea, kind)
    if sea is not None:  # the sea is built with the truth plant's speed
        assert sea.speed == s.truth_params().speed


def test_paper_values_in_si():
    s = load_scenario("paper")
    assert s.initial.roll0 == pytest.approx(0.2094, abs=5e-5)
    assert s.initial.roll0 == pytest.approx(12.0 * math.pi / 180.0, rel=1e-15)
    assert s.x0 == pytest.approx([12.0 * math.pi / 180.0, 0.0, 0.0], rel=1e-15)
    p = s.controller_params()
    assert p.name == "paper-printed"
    assert p.speed == pytest.approx(18.0 * 1852.0 / 3600.0, rel=1e-15)
    assert p.speed == pytest.approx(9.26, abs=5e-3)
    assert (s.duration, s.Ts, s.n_steps) == (200.0, 0.5, 400)
    sea = s.make_sea()
    assert isinstance(sea, RegularWave)
    assert sea.omega == pytest.approx(2.0 * math.pi / 15.0, rel=1e-15)
    assert sea.omega_e == pytest.approx(2.0 * math.pi / 15.0, rel=1e-15)  # beam sea
    assert sea.heading == pytest.approx(math.pi / 2, rel=1e-15)
    assert sea.slope_amplitude == 0.10
    assert sea.moment_model == "paper"


def test_paper_consistent_and_decay():
    pc, paper = load_scenario("paper-consistent"), load_scenario("paper")
    assert pc.controller_params().name == "paper-consistent"
    assert (pc.initial, pc.sea, pc.duration, pc.Ts) == (
        paper.initial,
        paper.sea,
        paper.duration,
        paper.Ts,
    )
    d = load_scenario("decay")
    assert d.make_sea() is None
    assert d.initial.roll0 == pytest.approx(math.radians(10.0), rel=1e-15)
    assert (d.duration, d.controller_params().name) == (120.0, "paper-consistent")
    assert np.all(d.wave_moment(np.linspace(0, 100, 7)) == 0.0)


@pytest.mark.parametrize("code", [4, 5, 6, 7])
def test_sea_state_scenarios(code):
    s = load_scenario(f"ss{code}")
    sea = s.make_sea()
    assert isinstance(sea, IrregularSea)
    assert (sea.Hs, sea.Tp) == (SEA_STATES[code].Hs, SEA_STATES[code].Tp)
    assert (sea.spectrum, sea.gamma, sea.seed) == ("jonswap", 3.3, 1)
    assert sea.heading == pytest.approx(math.pi / 2, rel=1e-15)
    assert sea.moment_model == "froude-krylov"
    assert (s.duration, s.transient) == (1800.0, 120.0)
    assert s.controller_params().name == "paper-consistent"


def test_sea_state_with_explicit_period_for_tp_sweeps():
    s = scenario_from_dict({"sea": {"type": "spectrum", "sea_state": 6, "Tp_s": 15.0}})
    assert (s.sea.significant_height, s.sea.peak_period) == (5.0, 15.0)


BAD = [
    # unknown keys
    ({"bogus": 1}, "bogus"),
    ({"sea": {"type": "spectrum", "sea_state": 5, "Hz_m": 3.0}}, "sea.Hz_m"),
    ({"sea": {"type": "regular", "Hs_m": 3.0}}, "sea.Hs_m"),  # key of another sea type
    ({"plant": {"overides": {}}}, "plant.overides"),
    ({"plant": {"overrides": {"fin_levr": 12.0}}}, "plant.overrides.fin_levr"),
    ({"noise": {"roll_std_rad": 0.01}}, "noise.roll_std_rad"),
    # wrong types
    ({"duration_s": "long"}, "duration_s"),
    ({"sea": {"type": "spectrum", "sea_state": 5, "seed": 1.5}}, "sea.seed"),
    ({"controller": {"preview": 1}}, "controller.preview"),
    ({"initial": {"roll0_deg": True}}, "initial.roll0_deg"),
    ({"sea": "regular"}, "sea"),
    ({"sea": {"type": 3}}, "sea.type"),
    ({"plant": {"overrides": {"fin_lever": "long"}}}, "plant.overrides.fin_lever"),
    ({"plant": {"overrides": 12.0}}, "plant.overrides"),
    # out of range
    ({"truth": {"inertia_rel": 0.7}}, "truth.inertia_rel"),
    ({"sea": {"type": "spectrum", "Hs_m": -1.0, "Tp_s": 10.0}}, "sea.Hs_m"),
    ({"sea": {"type": "spectrum", "sea_state": 8}}, "sea.sea_state"),
    ({"sea": {"type": "spectrum", "Tp_s": 10.0}}, "sea.Hs_m"),  # neither Hs nor sea state
    ({"sea": {"type": "regular", "slope_amplitude_rad": 0.5}}, "sea.slope_amplitude_rad"),
    ({"sea": {"type": "swell"}}, "sea.type"),
    ({"plant": {"overrides": {"fin_lever": -1.0}}}, "plant.overrides.fin_lever"),
    ({"plant": {"speed_kn": 0.0}}, "plant.speed_kn"),
    ({"plant": {"preset": "paper"}}, "plant.preset"),
    ({"Ts_s": 0.0}, "Ts_s"),
    ({"duration_s": 100.25, "Ts_s": 0.5}, "duration_s"),
    ({"duration_s": 100.0, "transient_s": 100.0}, "transient_s"),
    ({"initial": {"fin0_deg": 25.0}}, "initial.fin0_deg"),  # beyond alpha_sat = 20 deg
    ({"noise": {"seed": -1}}, "noise.seed"),
]


@pytest.mark.parametrize(("d", "path"), BAD, ids=[p for _, p in BAD])
def test_bad_input_names_the_key_path(d, path):
    with pytest.raises(ScenarioError, match=rf"(^|[\s'\"]){re.escape(path)}\b"):
        scenario_from_dict(d)


def test_file_errors_name_the_source_and_key(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('duration_s = 100.0\n[sea]\ntype = "spectrum"\nsea_state = 5\nHs_m = 30.0\n')
    with pytest.raises(ScenarioError, match=r"mine\.toml.*sea\.Hs_m = 30\.0 is out of range"):
        load_scenario(f)


def test_toml_syntax_error_names_the_line(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text('name = "broken"\nduration_s = 100.0\nTs_s = = 0.5\n')
    with pytest.raises(ScenarioError, match=r"broken\.toml: TOML syntax error.*line 3"):
        load_scenario(str(f))


def test_load_by_path_and_unknown_name(tmp_path):
    shipped = load_scenario("paper")
    f = tmp_path / "copy.toml"
    f.write_text(
        'description = "copy"\nduration_s = 200.0\nTs_s = 0.5\ntransient_s = 60.0\n'
        '[plant]\npreset = "paper-printed"\nspeed_kn = 18.0\n[initial]\nroll0_deg = 12.0\n'
        '[sea]\ntype = "regular"\nperiod_s = 15.0\nslope_amplitude_rad = 0.10\n'
        'moment_model = "paper"\n[controller]\nweights = "paper"\n'
    )
    mine = load_scenario(f)
    assert mine.name == "copy"  # the file stem when the file has no name
    assert mine.replace(name="paper", description=shipped.description) == shipped
    with pytest.raises(UnknownNameError, match="did you mean 'paper'"):
        load_scenario("papr")


def test_truth_changes_scale_exactly_the_right_fields():
    s = load_scenario("paper-consistent").replace(
        inertia_rel=0.1, damping_rel=-0.2, GM_rel=0.3, fin_lift_rel=-0.4
    )
    c, t = s.controller_params(), s.truth_params()
    scaled = {"inertia": 1.1, "kp": 0.8, "kpp": 0.8, "c1": 1.3, "lift_slope": 0.6}
    for f in dataclasses.fields(ShipParams):
        want = getattr(c, f.name)
        if isinstance(want, str):  # name, flow_sign: carried over unchanged
            assert getattr(t, f.name) == want, f.name
            continue
        if f.name in scaled:
            want *= scaled[f.name]
        assert getattr(t, f.name) == pytest.approx(want, rel=1e-15), f.name
    # consequences an independent formula predicts: omega_n^2 = Delta GM / inertia
    ratio = math.sqrt(1.3 / 1.1)
    assert t.natural_frequency == pytest.approx(c.natural_frequency * ratio, rel=1e-14)
    # the controller's model does not move
    assert c == load_scenario("paper-consistent").controller_params()


def test_replace_for_sweeps():
    s = load_scenario("ss5")
    assert s.replace(seed=7).sea.seed == 7
    assert s.replace(seed=7).noise == s.noise
    assert s.replace(noise_seed=3).noise.noise_seed == 3
    assert s.replace(Hs=4.0).make_sea().Hs == 4.0
    assert s.replace(overrides={"fin_lever": 12.0}).controller_params().fin_lever == 12.0
    assert s.replace(speed=5.0).make_sea().speed == 5.0
    assert s.replace(Hs=4.0, seed=2).sea == dataclasses.replace(s.sea, Hs=4.0, seed=2)
    # changes of one section apply together: no invalid intermediate (no Hs, no sea state)
    alone = s.replace(sea_state=None, Hs=4.0, Tp=11.0)
    assert (alone.sea.significant_height, alone.sea.peak_period) == (4.0, 11.0)
    with pytest.raises(ScenarioError, match=r"sea\.Hs_m: required"):
        s.replace(sea_state=None)
    with pytest.raises(ScenarioError, match="unknown field 'Hz'"):
        s.replace(Hz=4.0)
    with pytest.raises(ScenarioError, match=r"truth\.inertia_rel"):
        s.replace(inertia_rel=0.9)
    with pytest.raises(ScenarioError, match="duration_s"):
        s.replace(duration=100.25)
    with pytest.raises(ScenarioError, match=r"sea\.type"):
        s.replace(sea=SeaSpec(type="swell"))


def test_control_problem_and_preview():
    s = load_scenario("paper-consistent").replace(inertia_rel=0.2)
    cp = s.control_problem()
    assert cp.preview is None
    assert cp.params == s.controller_params() and cp.Ts == 0.5
    cp = s.replace(preview=True).control_problem()
    k = np.arange(6)
    got = cp.preview(3.0, 6)
    # eq. (12) by hand, with the TRUTH's rigid-body inertia (1.2 x the model's)
    w = 2.0 * math.pi / 15.0
    truth = s.truth_params()
    want = truth.Ixx * w**2 * 0.10 * np.cos(w * (3.0 + 0.5 * k))
    assert truth.Ixx == pytest.approx(1.2 * s.controller_params().Ixx, rel=1e-14)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9 * np.abs(want).max())
    assert np.all(load_scenario("decay").replace(preview=True).control_problem().preview(0, 4) == 0)


def test_scenario_is_frozen_and_overrides_are_a_tuple():
    s = scenario_from_dict({"plant": {"overrides": {"fin_lever": 12.0, "T_e": 0.3}}})
    assert s.plant.overrides == (("T_e", 0.3), ("fin_lever", 12.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.Ts = 1.0  # type: ignore[misc]
    assert isinstance(s, Scenario)


def _file_keys() -> list[str]:
    """Every key path of the format, from a fully populated dict of each sea type."""
    keys = set()
    for sea_type in ("none", "regular", "spectrum"):
        d = scenario_from_dict(
            {"sea": {"type": sea_type, "sea_state": 5}}
            if sea_type == "spectrum"
            else {"sea": {"type": sea_type}, "plant": {"speed_kn": 18.0}}
        ).to_dict()
        for k, v in d.items():
            keys |= {f"{k}.{kk}" for kk in v} if isinstance(v, dict) else {k}
    return sorted(keys | {"sea.Hs_m", "sea.Tp_s"})


def test_docs_list_every_key():
    text = DOCS.read_text(encoding="utf-8")
    missing = [k for k in _file_keys() if f"`{k.split('.')[-1]}`" not in text]
    assert not missing, f"docs/scenarios.md misses {missing}"


def test_resolve_builds_every_part_of_a_run_once():
    s = load_scenario("ss6").replace(inertia_rel=0.2, roll0=0.05, roll_std=0.01, preview=True)
    r = s.resolve()
    assert r.scenario is s and (r.Ts, r.n_steps, r.transient) == (s.Ts, s.n_steps, s.transient)
    assert r.params == s.controller_params() and r.truth == s.truth_params()
    assert r.truth.inertia == pytest.approx(1.2 * r.params.inertia, rel=1e-14)
    assert r.sea == s.make_sea() and r.sea.speed == r.truth.speed
    assert np.array_equal(r.x0, s.x0) and not r.x0.flags.writeable
    assert r.problem is r.problem and r.problem.params is r.params  # built once
    assert r.problem.Ts == s.Ts and r.problem.preview is r.preview
    t = np.array([0.0, 7.5, 100.0])
    np.testing.assert_array_equal(r.preview(7.5, 3), r.wave_moment(7.5 + 0.5 * np.arange(3)))
    np.testing.assert_array_equal(r.wave_moment(t), r.sea.roll_moment(t, r.truth))
    noise = r.measurement_noise()
    assert noise.shape == (s.n_steps, 3) and np.all(noise[:, 2] == 0)
    np.testing.assert_array_equal(noise, r.measurement_noise())  # seeded
    assert s.replace(preview=False).resolve().problem.preview is None
    calm = load_scenario("decay").resolve()
    assert calm.sea is None and np.all(calm.wave_moment(t) == 0.0)


def test_the_spectrum_choices_are_the_wave_modules_table():
    from finroll.plant.waves import MOMENT_MODELS, SPECTRA, spectrum
    from finroll.scenario import SEA_TYPES

    choices = {f.name: f.metadata["choices"] for f in dataclasses.fields(SeaSpec)}
    assert choices["spectrum"] == tuple(SPECTRA) and {"jonswap", "ittc"} <= set(SPECTRA)
    assert choices["moment_model"] == MOMENT_MODELS and choices["type"] == SEA_TYPES
    w = np.linspace(0.3, 2.0, 7)
    for name, fn in SPECTRA.items():
        np.testing.assert_array_equal(spectrum(name, w, 5.0, 12.4, 2.0), fn(w, 5.0, 12.4, 2.0))
    with pytest.raises(ScenarioError, match=", ".join(map(repr, SPECTRA))):
        SeaSpec(type="spectrum", spectrum="pm", sea_state=5)
