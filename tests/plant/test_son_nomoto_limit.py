"""The rudder's right-half-plane zero and Poisson's integral; the 4-DOF Lipschitz bound."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from finroll.plant.son_nomoto.limit import band_weight, rudder_roll_limit
from finroll.plant.son_nomoto.linear import linearize_ship
from finroll.plant.son_nomoto.lipschitz import ship_lipschitz_bound
from finroll.plant.son_nomoto.params import ship_preset


def test_band_weight_is_the_poisson_kernel_integral():
    z = 0.2
    for lo, hi in [(0.0, 0.2), (0.15, 0.31), (1.0, 50.0)]:
        quad = integrate.quad(lambda w: 2 * z / (z**2 + w**2), lo, hi)[0]
        assert band_weight(z, lo, hi) == pytest.approx(quad, rel=1e-10)
    assert band_weight(z, 0.0, 1e9) == pytest.approx(math.pi, rel=1e-8)  # total weight pi


def test_poisson_integral_holds_for_a_loop_with_that_zero():
    """The identity the bound rests on, for a stable loop with a real RHP zero z = 0.2:
    L(s) = k (z - s) / ((s + 1)(s + 2)); the weighted log-sensitivity integrates to 0."""
    z, k = 0.2, 2.0

    def log_s(w):
        s = 1j * w
        loop = k * (z - s) / ((s + 1) * (s + 2))
        return math.log(abs(1 / (1 + loop)))

    closed = np.roots([1, 3 - k, 2 + k * z])  # (s+1)(s+2) + k(z - s)
    assert np.all(closed.real < 0)
    value = integrate.quad(lambda w: log_s(w) * 2 * z / (z**2 + w**2), 0, np.inf, limit=500)[0]
    assert abs(value) < 1e-6


def test_rudder_roll_limit_of_the_container_ship():
    lim = rudder_roll_limit(linearize_ship(ship_preset("son-nomoto")))
    z, wn = lim["zero_rad_s"], lim["roll_frequency_rad_s"]
    assert z == pytest.approx(0.2026, abs=1e-4)
    assert wn == pytest.approx(0.2178, abs=1e-4)
    lo, hi = lim["band_rad_s"]
    theta = 2 * (math.atan(hi / z) - math.atan(lo / z))
    assert lim["band_weight_share"] == pytest.approx(theta / math.pi, rel=1e-12)
    # |S| <= s0 in the band and <= 2 elsewhere must leave the weighted integral >= 0
    s0 = lim["sensitivity_floor"]
    assert theta * math.log(s0) + (math.pi - theta) * math.log(2.0) == pytest.approx(0, abs=1e-12)
    assert lim["reduction_bound_pct"] == pytest.approx(100 * (1 - s0))
    assert lim["bound_by_peak"]["1.25"] < lim["bound_by_peak"]["1.5"] < lim["bound_by_peak"]["2"]
    peak = lim["peak_for_50_pct"]
    assert theta * math.log(0.5) + (math.pi - theta) * math.log(peak) == pytest.approx(0, abs=1e-12)


def test_fins_have_no_zero_to_pay():
    lin = linearize_ship(ship_preset("son-nomoto-fins"))
    assert lin.rhp_zeros("alpha_c", "phi").size == 0
    assert lin.rhp_zeros("delta_c", "phi").size == 1


@pytest.mark.slow
def test_lipschitz_bound_holds_on_samples_it_never_saw():
    ship = ship_preset("son-nomoto-rrd")
    bound = ship_lipschitz_bound(ship, n_fit=5000, n_verify=5000)
    assert bound.holds
    # a fresh check here, on samples of another generator, through the model's own map
    from finroll.plant.son_nomoto.model import SonNomotoModel

    model = SonNomotoModel(ship)
    lin = linearize_ship(model, Ts=bound.Ts)
    keep = [i for i, k in enumerate(model.state_names) if k not in ("x", "y")]
    F = model.discrete(bound.Ts)
    rng = np.random.default_rng(12345)
    z = rng.uniform(-1, 1, (2000, len(bound.names))) * bound.box
    base = np.asarray(F(lin.x_op, lin.u_op, np.zeros(3))).ravel()
    worst = 0.0
    for row in z:
        dx = np.zeros(model.nx)
        dx[keep] = row[: len(keep)]
        du = row[len(keep) :]
        nxt = np.asarray(F(lin.x_op + dx, lin.u_op + du, np.zeros(3))).ravel()
        rem = (nxt - base - lin.A @ dx - lin.B @ du)[keep]
        worst = max(worst, float(rem @ rem) / float(row**2 @ np.diag(bound.W) ** 2))
    assert worst <= 1.0
