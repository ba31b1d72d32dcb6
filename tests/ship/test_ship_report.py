"""The container ship's comparison report: a table per actuator set, the rudder's zero beside
the results, the measured band sensitivity against known cases."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.plant.son_nomoto.limit import band_weight
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.simulation.ship_limit import band_sensitivity


@pytest.fixture(scope="module")
def comparison():
    sc = load_scenario("sn-swell").replace(duration=400.0, transient=60.0)
    return run_comparison(sc, ["rrd-lq", "fins-lq"])


def test_band_sensitivity_of_a_scaled_roll_is_the_scale(comparison) -> None:
    """A run whose roll is the reference's times 0.4 has |S| = 0.4 everywhere: 60 % in the
    band, a peak of 0.4 outside, and no Poisson floor (a peak below 1 leaves none)."""
    ref = comparison.reference
    half = dataclasses.replace(ref, x=ref.x * np.array([0.4, 0.4, 1.0]))
    s = band_sensitivity(half, ref, 0.2026, (0.154, 0.308))
    assert s["band_reduction_pct"] == pytest.approx(60.0, abs=1e-9)
    assert s["peak_outside"] == pytest.approx(0.4, rel=1e-9)
    assert s["poisson_floor_pct"] == 0.0
    same = band_sensitivity(ref, ref, 0.2026, (0.154, 0.308))
    assert same["band_reduction_pct"] == pytest.approx(0.0, abs=1e-9)


def test_the_poisson_floor_of_a_measured_peak_is_the_integral_s(comparison) -> None:
    ref = comparison.reference
    louder = dataclasses.replace(ref, x=ref.x * np.array([1.5, 1.5, 1.0]))
    s = band_sensitivity(louder, ref, 0.2026, (0.154, 0.308))
    theta = band_weight(0.2026, 0.154, 0.308)
    floor = math.exp(-(math.pi - theta) / theta * math.log(1.5))
    assert s["poisson_floor_pct"] == pytest.approx(100 * (1 - floor), rel=1e-12)


def test_compare_writes_a_table_per_actuator_set_and_the_zero(tmp_path) -> None:
    path = tmp_path / "short.toml"
    path.write_text(
        'name = "short"\nduration_s = 200.0\ntransient_s = 40.0\n[plant]\n'
        'preset = "son-nomoto-fins"\n[sea]\ntype = "narrowband"\nseed = 2\n'
    )
    out = tmp_path / "report"
    code = main(
        ["compare", "--scenario", str(path), "--controllers", "rrd-lq,fins-lq", "--out", str(out)]
    )
    assert code == 0
    text = (out / "report.md").read_text()
    for heading in (
        "### Heading keeping only",
        "### Roll damped by the rudder",
        "### Roll damped by the fins (the rudder keeps the heading)",
        "## The rudder's right-half-plane zero",
    ):
        assert heading in text
    assert "| heading-pid (reference) |" in text and "zero at 0.2026 rad/s" in text
    assert (out / "ship_series.png").stat().st_size > 10_000


def test_a_ship_runs_table_has_its_states_and_rudder(comparison) -> None:
    from finroll.simulation.frames import sample_columns

    r = comparison.runs["rrd-lq"].result
    cols = sample_columns(r)
    np.testing.assert_array_equal(cols["ship_psi_rad"], r.state("psi"))
    np.testing.assert_array_equal(cols["delta_c_rad"][:-1], r.command("rudder"))
    assert math.isnan(cols["delta_c_rad"][-1])  # a per-step value: none on the last sample
    np.testing.assert_array_equal(cols["alpha_c_rad"][:-1], r.command("fin"))
