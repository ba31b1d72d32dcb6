"""The parameter set of the robust controllers: the truth plant's rule, and the named sets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.errors import ParameterError
from finroll.plant.linearize import linearize
from finroll.plant.model import RollModel
from finroll.plant.params import preset
from finroll.plant.uncertainty import FIELDS, parameter_set, perturbed
from finroll.scenario import load_scenario


def test_a_plant_change_is_the_scenario_truth_plant() -> None:
    """perturbed() is the rule of the scenario's [truth] table (an independent path)."""
    change = {"inertia_rel": 0.13, "damping_rel": -0.2, "GM_rel": 0.07, "fin_lift_rel": -0.11}
    sc = load_scenario("ss6-fins4").replace(**change)
    assert perturbed(sc.controller_params(), change) == sc.truth_params()


def test_extremes_move_the_roll_frequency_by_the_stated_amounts() -> None:
    """Nominal, then -18 % and +22 % natural frequency at half width 0.2 (sqrt(0.8/1.2))."""
    p0 = preset("paper-consistent-fins4")
    nominal, slow, fast = parameter_set("extremes", 0.2)
    assert all(v == 0.0 for v in nominal.values())
    wn0, _ = linearize(RollModel(p0)).roll_mode()
    wn_slow, _ = linearize(RollModel(perturbed(p0, slow))).roll_mode()
    wn_fast, _ = linearize(RollModel(perturbed(p0, fast))).roll_mode()
    # the roll mode's frequency is sqrt(c1 Delta / I) up to the damping (zeta ~ 0.13)
    assert wn_slow / wn0 == pytest.approx(math.sqrt(0.8 / 1.2), rel=0.01)
    assert wn_fast / wn0 == pytest.approx(math.sqrt(1.2 / 0.8), rel=0.01)
    assert slow["damping_rel"] == fast["damping_rel"] == -0.2
    assert slow["fin_lift_rel"] == fast["fin_lift_rel"] == -0.2


def test_corners_and_samples_span_the_box() -> None:
    corners = parameter_set("corners", 0.1)
    assert len(corners) == 17 and len({tuple(c.values()) for c in corners}) == 17
    assert {abs(v) for c in corners[1:] for v in c.values()} == {0.1}
    samples = parameter_set("samples", 0.2, samples=50, seed=3)
    values = np.array([[c[f] for f in FIELDS] for c in samples[1:]])
    assert values.shape == (50, 4) and np.all(np.abs(values) <= 0.2)
    assert values.min() < -0.15 and values.max() > 0.15  # uniform over the box
    assert parameter_set("samples", 0.2, samples=50, seed=3) == samples  # seeded
    assert len(parameter_set("corners", 0.0)) == 1  # identical plants once


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: parameter_set("vertices"), "kind"),
        (lambda: parameter_set("corners", 0.7), "half_width"),
        (lambda: perturbed(preset("paper-printed"), {"mass_rel": 0.1}), "plant change"),
        (lambda: perturbed(preset("paper-printed"), {"GM_rel": 0.6}), "GM_rel"),
    ],
)
def test_bad_parameter_sets_are_refused_naming_the_field(call, match) -> None:
    with pytest.raises(ParameterError, match=match):
        call()
