"""Turning circle and zig-zag of the container ship against the independent implementation.

The issue's target is agreement within 2 % with an independent implementation; both integrate
the same published equations (finroll: RK4 truth step, 0.05 s samples, the rudder servo
solved exactly; the test's: DOP853 at 1e-10 with exact event times), so they agree far
closer, and the tolerances below (0.1 % on lengths and times, 0.2 % on overshoots) are what
the two integrations and finroll's linear interpolation between samples leave.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import son_nomoto_independent as ind

from finroll.errors import ParameterError
from finroll.plant.son_nomoto.manoeuvres import turning_circle, zigzag
from finroll.plant.son_nomoto.params import ship_preset
from finroll.units import from_deg

CK = (from_deg(10.0), from_deg(5.0))


@pytest.fixture(scope="module")
def circle():
    return turning_circle(ship_preset("son-nomoto"), 10.0, 70.0)


@pytest.fixture(scope="module")
def circle_ref():
    return ind.turning_circle(from_deg(10.0), 70.0, *CK)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name", ["advance", "transfer", "tactical_diameter", "steady_diameter", "steady_speed"]
)
def test_turning_circle_against_independent(circle, circle_ref, name):
    assert getattr(circle, name) == pytest.approx(circle_ref[name], rel=1e-3)


@pytest.mark.slow
def test_steady_turn_heels_outward_and_slows(circle, circle_ref):
    """A starboard turn (r > 0) heels the ship to port (phi < 0) once steady, after a small
    inward heel while the rudder force leads; the speed drops."""
    assert circle.steady_yaw_rate > 0
    assert circle.steady_heel < 0  # outward
    assert circle.steady_heel == pytest.approx(circle_ref["steady_heel"], rel=1e-3)  # -3.84 deg
    assert 0 < circle.largest_inward_heel < abs(circle.steady_heel)
    d = circle.to_dict()
    assert d["steady_heel_outward"] is True and d["complete"] is True
    assert d["speed_loss_pct"] == pytest.approx(100 * circle_ref["speed_loss"], rel=1e-3)
    # the steady diameter 2 U / r against the track: positions 180 deg apart in the steady turn
    tr = circle.track
    i = np.argmax(np.abs(tr["psi"]) >= 2 * math.pi)
    j = np.argmax(np.abs(tr["psi"]) >= 3 * math.pi) - 1
    chord = math.hypot(tr["x"][i] - tr["x"][j], tr["y"][i] - tr["y"][j])
    assert chord == pytest.approx(circle.steady_diameter, rel=0.005)


@pytest.mark.slow
def test_zigzag_10_10_against_independent():
    ours = zigzag(ship_preset("son-nomoto"), 10.0)
    ref = ind.zigzag(from_deg(10.0), from_deg(10.0), 70.0, *CK)
    assert ours.first_overshoot == pytest.approx(ref["first_overshoot"], rel=2e-3)
    assert ours.second_overshoot == pytest.approx(ref["second_overshoot"], rel=2e-3)
    assert ours.period == pytest.approx(ref["period"], rel=1e-3)
    assert ours.time_to_first_switch == pytest.approx(ref["time_to_first_switch"], rel=1e-3)
    # the rudder command follows the heading: reversed only at the switching heading
    assert np.all(np.abs(ours.track.delta_c) == pytest.approx(from_deg(10.0)))


def test_manoeuvre_refuses_a_rudder_beyond_its_limit():
    with pytest.raises(ParameterError, match=r"rudder_deg.*<= 10.*son-nomoto"):
        turning_circle(ship_preset("son-nomoto"), 20.0)
    with pytest.raises(ParameterError, match="rpm"):
        zigzag(ship_preset("son-nomoto-rrd"), 20.0, rpm=200.0)
