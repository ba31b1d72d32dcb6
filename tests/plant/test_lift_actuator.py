"""Lift curve and the exact saturated actuator response."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy import integrate

from finroll.plant.actuator import fin_angle
from finroll.plant.lift import lift_coefficient, peak_lift_coefficient

K, STALL = 1.762, 0.62


def test_lift_slope_peak_and_fall():
    a = ca.SX.sym("a")
    cl = lift_coefficient(a, K, STALL)
    dcl = ca.Function("dcl", [a], [ca.jacobian(cl, a)])
    d2cl = ca.Function("d2cl", [a], [ca.jacobian(ca.jacobian(cl, a), a)])
    assert float(dcl(0.0)) == pytest.approx(K, rel=1e-12)
    assert float(dcl(STALL)) == pytest.approx(0.0, abs=1e-12)
    assert float(d2cl(STALL)) < 0  # a maximum, not an inflection
    grid = np.linspace(0, 3 * STALL, 30001)
    values = lift_coefficient(grid, K, STALL)
    assert grid[np.argmax(values)] == pytest.approx(STALL, abs=grid[1])
    assert values.max() == pytest.approx(peak_lift_coefficient(K, STALL), rel=1e-9)
    assert np.all(np.diff(values[grid > STALL]) < 0)  # falls past stall
    # odd, and the numpy and CasADi evaluations agree
    assert np.allclose(lift_coefficient(-grid, K, STALL), -values)
    f = ca.Function("cl", [a], [cl])
    assert float(f(0.3)) == pytest.approx(lift_coefficient(0.3, K, STALL), rel=1e-15)


def test_lift_is_linear_at_the_fin_limit():
    sat = np.deg2rad(20)
    assert lift_coefficient(sat, K, STALL) == pytest.approx(K * sat, rel=2e-3)


LIMITS = {"T_e": 0.2, "K_dc": 1.0, "alpha_sat": np.deg2rad(20), "slew": np.deg2rad(20)}


def _numeric(alpha_m0, alpha_c, t_end, T_e, K_dc, alpha_sat, slew):
    """Independent reference: integrate the clipped ODE with a tight tolerance."""
    r = K_dc * np.clip(alpha_c, -alpha_sat, alpha_sat)

    def rhs(_t, y):
        rate = np.clip((r - y[0]) / T_e, -slew, slew)
        if abs(y[0]) >= alpha_sat and np.sign(rate) == np.sign(y[0]):
            rate = 0.0
        return [rate]

    sol = integrate.solve_ivp(rhs, (0, t_end), [alpha_m0], rtol=1e-11, atol=1e-13, max_step=1e-3)
    return sol.y[0, -1]


@pytest.mark.parametrize(
    ("alpha_m0", "alpha_c", "limits"),
    [
        (0.0, 0.3, LIMITS),  # slews for 0.66 s, then exponential
        (0.2, -0.3, LIMITS),  # large reversal
        (0.0, 0.02, LIMITS),  # inside the linear band: pure lag
        (0.0, 1.0, LIMITS),  # command beyond alpha_sat is saturated
        (0.1, 0.3, {**LIMITS, "K_dc": 1.5}),  # K_dc > 1: the mechanical limit clips
    ],
)
def test_actuator_matches_integrated_saturated_lag(alpha_m0, alpha_c, limits):
    for t in (0.05, 0.25, 0.5, 1.0, 2.0):
        angle, rate = fin_angle(alpha_m0, alpha_c, t, **limits)
        expected = _numeric(alpha_m0, alpha_c, t, **limits)
        assert float(angle) == pytest.approx(expected, abs=1e-7)
        assert abs(float(rate)) <= limits["slew"] + 1e-12
        assert abs(float(angle)) <= limits["alpha_sat"] + 1e-12
