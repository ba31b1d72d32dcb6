"""Wave loads on the container ship against quadrature, the 1-DOF moment and the RRD filter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, linalg, signal

from finroll.plant.son_nomoto.params import ship_preset
from finroll.plant.son_nomoto.waves import NarrowbandRollSea, ShipIrregularSea, length_factors
from finroll.plant.waves import IrregularSea

SHIP = ship_preset("son-nomoto")
U = 7.33


def test_beam_sea_roll_moment_is_the_1dof_froude_krylov_moment():
    sea = IrregularSea.from_sea_state(6, heading=math.pi / 2, speed=U, seed=2)
    loads = ShipIrregularSea(sea, SHIP)
    t = np.linspace(0.0, 600.0, 1201)
    one_dof = SHIP.wave_slope_coefficient * SHIP.Delta * SHIP.GM * sea.slope(t)
    np.testing.assert_allclose(loads.loads(t)[1], one_dof, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(loads.roll_moment(t), one_dof, rtol=1e-12, atol=1e-6)
    assert np.max(np.abs(loads.loads(t)[2])) < 1e-9 * np.max(np.abs(loads.loads(t)[0]))


@pytest.mark.parametrize("heading_deg", [45.0, 120.0, 160.0])
def test_loads_against_strip_quadrature(heading_deg):
    """Each load, component by component, against the station integrals done numerically."""
    chi = math.radians(heading_deg)
    sea = IrregularSea(Hs=4.0, Tp=10.0, heading=chi, speed=U, seed=5, n_components=100)
    loads = ShipIrregularSea(sea, SHIP)
    d, L = SHIP.data, SHIP.data.L
    t = np.array([0.0, 13.7, 101.1])
    want = np.zeros((3, t.size))
    for k, a, w_e, eps in zip(sea.k_i, sea.amplitude_i, sea.omega_e_i, sea.phase_i, strict=True):
        slope = k * a * math.sin(chi)
        depth = integrate.quad(lambda z, k=k: math.exp(-k * z), 0, d.d)[0] / d.d
        kappa = k * math.cos(chi)
        for n, tt in enumerate(t):
            theta = w_e * tt + eps

            def station(x, theta=theta, kappa=kappa):
                return math.cos(theta - kappa * x)

            along = integrate.quad(station, -L / 2, L / 2)[0] / L
            moment = integrate.quad(lambda x, s=station: x * s(x), -L / 2, L / 2)[0] / L
            want[0, n] += SHIP.Delta * depth * slope * along
            want[1, n] += SHIP.wave_slope_coefficient * SHIP.Delta * d.GM * slope * along
            want[2, n] += SHIP.Delta * depth * slope * moment
    got = loads.loads(t)
    scale = np.max(np.abs(want), axis=1, keepdims=True)
    assert np.max(np.abs(got - want) / scale) < 1e-7


def test_length_factors_series_and_limits():
    xi = np.array([0.0, 1e-6, 1e-3, 0.5, 2.0, 10.0])
    s0, s1 = length_factors(xi)
    assert s0[0] == 1.0 and s1[0] == 0.0
    exact0 = np.sin(xi[1:]) / xi[1:]
    exact1 = (np.sin(xi[1:]) - xi[1:] * np.cos(xi[1:])) / xi[1:] ** 2
    np.testing.assert_allclose(s0[1:], exact0, rtol=1e-9)
    np.testing.assert_allclose(s1[2:], exact1[1:], rtol=1e-6)  # cancellation at 1e-6 aside


def test_yaw_moment_vanishes_in_head_and_beam_seas_and_changes_sign():
    t = np.linspace(0, 300, 601)
    for chi in (math.pi, math.pi / 2):
        sea = IrregularSea(Hs=4.0, Tp=10.0, heading=chi, speed=U, seed=1)
        loads = ShipIrregularSea(sea, SHIP).loads(t)
        assert np.max(np.abs(loads[2])) < 1e-6 * SHIP.Delta * SHIP.data.L * 1e-6
    bow = ShipIrregularSea(IrregularSea(Hs=4, Tp=10, heading=math.radians(135), speed=U), SHIP)
    stern = ShipIrregularSea(IrregularSea(Hs=4, Tp=10, heading=math.radians(45), speed=U), SHIP)
    assert np.all(np.sign(bow.coefficients[2]) == -np.sign(stern.coefficients[2]))


def test_narrowband_sea_variance_matches_the_rrd_example_discretisation():
    """finroll's synthesis against the example's own Euler recursion of the filter."""
    sea = NarrowbandRollSea(speed=U, ship=SHIP, seed=3)
    scale = 0.5 * SHIP.data.rho * SHIP.data.L**3 * U**2
    # the components' variance against the closed form: the band [0.02, 5] rad/s holds 99.7 %
    # (below 0.02 rad/s lies (h / pi) K_w^2 / w0^4 * 0.02 = 0.25 % of it)
    components = np.sum(sea.amplitude_i**2) / 2 / scale**2
    assert components == pytest.approx(sea.prime_variance(), rel=5e-3)
    # the example: x <- x + h (A x + B w), w ~ N(0, 1) per step of h = 0.05 s, is white noise
    # of intensity h through the filter. Its forward-Euler recursion itself inflates the
    # variance (|1 + h lambda|^2 = 1 - 2 h zeta w0 + h^2 w0^2: less damping per step); with the
    # same intensity and ever finer steps it tends to the continuous filter's variance.
    w0, z, kw, q = 1.0, 0.1, 1e-4, 0.05
    A = np.array([[0, 1], [-(w0**2), -2 * z * w0]])

    def euler_variance(h):
        Ad, Bd = np.eye(2) + h * A, h * np.sqrt(q / h) * np.array([[0.0], [kw]])
        return linalg.solve_discrete_lyapunov(Ad, Bd @ Bd.T)[0, 0]

    assert euler_variance(0.05) / sea.prime_variance() == pytest.approx(1.333, abs=0.01)
    assert euler_variance(0.0005) == pytest.approx(sea.prime_variance(), rel=0.005)
    Ad, Bd = np.eye(2) + 0.05 * A, 0.05 * np.array([[0.0], [kw]])
    noise = np.random.default_rng(0).standard_normal(1_000_000)
    _, y, _ = signal.dlsim((Ad, Bd, np.array([[1.0, 0.0]]), np.zeros((1, 1)), 0.05), noise)
    assert float(np.var(y[20_000:])) == pytest.approx(euler_variance(0.05), rel=0.05)
    t = np.arange(0.0, 20_000.0, 0.5)
    k = sea.loads(t)
    assert np.var(k[1]) / scale**2 == pytest.approx(sea.prime_variance(), rel=0.1)
    assert np.all(k[0] == 0) and np.all(k[2] == 0)
