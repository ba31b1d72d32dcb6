"""The Son & Nomoto container ship pinned to independent computations (issue 23).

The independent implementation is ``son_nomoto_independent.py`` beside this file (NumPy and
SciPy only, the published equations in the prime system). The published linear model is
[F21]'s (Fossen 2021, App. D; MSS ``Lcontainer``), at its 7 m/s.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import son_nomoto_independent as ind
from scipy.integrate import solve_ivp

from finroll.plant.son_nomoto.data import PUBLISHED_LINEAR, SON_NOMOTO
from finroll.plant.son_nomoto.linear import linearize_ship, prime_derivatives
from finroll.plant.son_nomoto.model import SonNomotoModel
from finroll.plant.son_nomoto.operating import rpm_for_speed, straight_running
from finroll.plant.son_nomoto.params import ship_preset
from finroll.units import from_deg

CK = (from_deg(10.0), from_deg(5.0))  # course-keeping rudder: limit, rate


@pytest.fixture(scope="module")
def ship():
    return ship_preset("son-nomoto")


@pytest.fixture(scope="module")
def model(ship):
    return SonNomotoModel(ship)


def _f(model, x, u):
    return np.asarray(model.f(x, u, np.zeros(3))).ravel()


def test_straight_running_speed_closed_form_root_finding_and_literature(ship):
    x, _ = straight_running(ship, 70.0)
    # the closed form against root finding on the independent surge equation
    assert x[0] == pytest.approx(ind.straight_speed(70.0), rel=1e-11)
    # [F21]'s RRD examples start the ship at 7.3 m/s for 70 rpm (exRRD2, exRRD3)
    assert x[0] == pytest.approx(7.3, rel=0.01)
    assert rpm_for_speed(SON_NOMOTO, x[0]) == pytest.approx(70.0, rel=1e-12)


def _random_states(n, seed=3):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append(
            [
                rng.uniform(5, 8),
                rng.uniform(-0.5, 0.5),
                from_deg(rng.uniform(-0.6, 0.6)),
                rng.uniform(-1e3, 1e3),
                rng.uniform(-1e3, 1e3),
                rng.uniform(-3, 3),
                from_deg(rng.uniform(-2, 2)),
                from_deg(rng.uniform(-8, 8)),
                from_deg(rng.uniform(-10, 10)),
                rng.uniform(0.8, 1.5),
            ]
        )
    return np.array(out)


def test_dynamics_equal_the_independent_implementation(model):
    """Same equations written twice: they agree to rounding on random states and commands."""
    rng = np.random.default_rng(4)
    for x in _random_states(30):
        u = np.array([from_deg(rng.uniform(-10, 10)), rng.uniform(0.8, 1.5)])
        ours = _f(model, x, u)
        theirs = ind.derivative(x, u[0], u[1], math.inf, math.inf, servo=False)
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-12)


def _fd_jacobian(x, u, h=1e-6):
    cols = []
    for j in range(x.size):
        step = h * max(1.0, abs(x[j]))
        e = np.zeros_like(x)
        e[j] = step
        plus = ind.derivative(x + e, u[0], u[1], math.inf, math.inf, servo=False)
        minus = ind.derivative(x - e, u[0], u[1], math.inf, math.inf, servo=False)
        cols.append((plus - minus) / (2 * step))
    return np.column_stack(cols)


@pytest.mark.parametrize("where", ["straight", "turning"])
def test_jacobian_against_finite_differences(model, ship, where):
    """CasADi's exact Jacobian against central differences of the independent model."""
    x, u = straight_running(ship, 70.0)
    if where == "turning":
        x = _random_states(1, seed=11)[0]
        u = np.array([from_deg(7.0), 1.1])
    J = np.asarray(
        ca.Function("J", [model.x, model.u, model.d], [ca.jacobian(model.xdot, model.x)])(
            x, u, np.zeros(3)
        )
    )
    fd = _fd_jacobian(x, u)
    scale = np.max(np.abs(J), axis=0, keepdims=True) + 1e-12  # per column: FD error ~ h^2
    assert np.max(np.abs(J - fd) / scale) < 1e-6


# Entries of the published prime model that differ from the nonlinear model's Jacobian by
# more than 1 % at the published 7 m/s, with the relative difference and why (docs/son-nomoto.md)
EXPLAINED = {
    ("N", 0, 0): (-0.0120, "rudder's share of sway damping: 2.91e-4 here, 4.35e-4 printed"),
    ("N", 1, 0): (-0.0347, "rudder's share of yaw moment per sway: -1.44e-4 here, -1.1e-5"),
    ("N", 1, 1): (0.0188, "rudder's share of yaw damping: 2.56e-4 here, 2.10e-4 printed"),
    ("N", 2, 1): (0.0486, "rudder's roll moment per yaw rate: 1.70e-5 here, 1.36e-5"),
    ("G", 0, 2): (-0.1051, "printed Y_phi' 6.3e-5, the linear model's 7.04e-5"),
    ("G", 1, 2): (-0.0300, "printed N_phi' 1.424e-4, the linear model's 1.468e-4"),
    ("b", 0, 0): (0.1575, "rudder inflow u_R' 0.903 at self-propulsion, the printed b' 0.839"),
    ("b", 1, 0): (0.1751, "as b'_Y, and the yaw lever 0.496 against the printed 0.489"),
    ("b", 2, 0): (0.1517, "as b'_Y, and the roll lever 0.0330 against the printed 0.0332"),
}


def _entries(pd):
    pub = PUBLISHED_LINEAR
    yield "M", pd.M, pub.M
    yield "N", pd.N, pub.N
    yield "G", pd.G[:, None] * np.array([[0, 0, 1]]), pub.G
    yield "b", pd.b[:, None], pub.b[:, None]


def test_prime_jacobian_against_the_published_linear_model(ship):
    """Every entry within 1 % of the published one, or off by its explained difference."""
    pd = prime_derivatives(ship, rpm_for_speed(SON_NOMOTO, PUBLISHED_LINEAR.U0))
    seen = set()
    for name, ours, printed in _entries(pd):
        for (i, j), value in np.ndenumerate(printed):
            if value == 0.0:
                assert abs(ours[i, j]) < 1e-12, (name, i, j)
                continue
            rel = ours[i, j] / value - 1.0
            key = (name, i, j)
            if key in EXPLAINED:
                seen.add(key)
                assert rel == pytest.approx(EXPLAINED[key][0], abs=2e-4), (key, rel)
            else:
                assert abs(rel) <= 0.01, (key, rel)
    assert seen == set(EXPLAINED)


def test_the_explanations_are_the_rudder_model(ship):
    """The model's rudder shares, computed from the published rudder data by hand."""
    d = SON_NOMOTO
    pd = prime_derivatives(ship, 70.0)
    J = (1 - d.w_p) * pd.speed / (70 / 60 * d.propeller_diameter)
    KT = d.K_T0 + d.K_T1 * J
    u_R = (1 - d.w_p) * d.epsilon * math.sqrt(1 + 8 * d.kappa * KT / (math.pi * J**2))
    assert pd.rudder_inflow == pytest.approx(u_R, rel=1e-12)
    cn = 6.13 * d.rudder_aspect_ratio / (d.rudder_aspect_ratio + 2.25) * d.rudder_area / d.L**2
    levers = np.array([1 + d.a_H, d.x_R + d.a_H * d.x_H, -(1 + d.a_H) * d.z_R])  # Y, N, K
    np.testing.assert_allclose(pd.b, -levers * cn * u_R**2, rtol=1e-10)
    hull_v = -np.array([d.Y["v"], d.N["v"], d.K["v"]])
    np.testing.assert_allclose(pd.N[:, 0], hull_v + levers * cn * u_R * d.gamma_R, rtol=1e-10)
    # b' scales with u_R'^2: the printed b'_Y is this rudder with u_R' = 0.839
    printed_inflow = math.sqrt(PUBLISHED_LINEAR.b[0] / pd.b[0]) * u_R
    assert printed_inflow == pytest.approx(0.839, abs=5e-4)
    # the restoring G'_K = W(U) GM' - K_phi': at 70 rpm (7.33 m/s) 8.4 % below the 7 m/s print
    g_at = (PUBLISHED_LINEAR.G[2, 2] + d.K["phi"]) * (7.0 / pd.speed) ** 2 - d.K["phi"]
    assert pd.G[2] == pytest.approx(g_at, rel=2e-4)
    assert pd.G[2] / PUBLISHED_LINEAR.G[2, 2] - 1 == pytest.approx(-0.0841, abs=5e-4)


def test_roll_mode_and_zero_against_the_published_model(ship):
    """At the published 7 m/s: the roll mode within 1 %, the zero 4.3 % above (b', N')."""
    U0 = PUBLISHED_LINEAR.U0
    lin = linearize_ship(ship, rpm=rpm_for_speed(SON_NOMOTO, U0))
    A, B = PUBLISHED_LINEAR.state_matrices(U0)
    poles = np.linalg.eigvals(A)
    pole = poles[np.argmax(poles.imag)]
    wn, zeta = lin.roll_mode()
    assert wn == pytest.approx(abs(pole), rel=0.002)  # 0.2170 against 0.2168 rad/s
    # 0.0407 against 0.0403: the rudder's shares of N' (EXPLAINED) damp roll a little more
    assert zeta == pytest.approx(-pole.real / abs(pole), rel=0.015)
    from finroll.plant.son_nomoto.linear import transmission_zeros

    printed = transmission_zeros(A, B[:, None], np.array([[0, 0, 0, 1.0]])).real.max()
    assert lin.rhp_zeros()[0].real / printed - 1 == pytest.approx(0.0427, abs=2e-3)


def test_rhp_zero_and_roll_mode_against_the_independent_jacobian(ship):
    """The rudder-to-roll zero and the roll mode at 70 rpm from finite differences of the
    independent model."""
    x, u = straight_running(ship, 70.0)
    J = _fd_jacobian(x, u)
    lateral = [1, 2, 6, 7, 8]  # v, r, p, phi, delta (the servo: input delta_c)
    A = J[np.ix_(lateral, lateral)]
    b = np.zeros((5, 1))
    b[4, 0] = 1.0 / ind.T_RUDDER
    from scipy.signal import ss2tf

    num, _ = ss2tf(A, b, np.array([[0, 0, 0, 1.0, 0]]), np.zeros((1, 1)))
    coef = num[0]
    coef = coef[np.argmax(np.abs(coef) > 1e-9 * np.max(np.abs(coef))) :]  # rounding leads
    roots = np.roots(coef)
    z_fd = roots[roots.real > 0].real.max()
    lin = linearize_ship(ship)
    z = lin.rhp_zeros()
    assert z.size == 1 and z[0].imag == 0
    # the roll mode of the independent Jacobian (its v, r, p, phi block)
    poles = np.linalg.eigvals(A[:4, :4])
    pole = poles[np.argmax(poles.imag)]
    wn, zeta = lin.roll_mode()
    assert wn == pytest.approx(abs(pole), rel=1e-6)  # 0.2178 rad/s
    assert zeta == pytest.approx(-pole.real / abs(pole), rel=1e-5)  # 0.0433
    assert z[0].real == pytest.approx(z_fd, rel=1e-5)  # 0.2026 rad/s
    assert z[0].real == pytest.approx(0.2026, abs=1e-4)


def test_truth_rk4_against_solve_ivp(model, ship):
    """A 10 deg rudder step (rate-limited) for 300 s: truth step against DOP853, 1e-10 tols."""
    x0, u = straight_running(ship, 70.0)
    u[0] = from_deg(10.0)
    Ts = 0.5
    step = model.truth_step(Ts)
    tau = np.zeros((3, 41))
    xs = [x0]
    for _ in range(600):
        xs.append(np.asarray(step(xs[-1], u, tau)[0]).ravel())
    t = np.arange(601) * Ts
    sol = solve_ivp(
        lambda tt, s: ind.derivative(s, u[0], u[1], *CK),
        (0, 300),
        x0,
        t_eval=t,
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
        max_step=0.25,
    )
    ours, ref = np.array(xs), sol.y.T
    assert np.max(np.abs(ours[:, 5] - ref[:, 5])) < 1e-7  # heading [rad] (it reaches 1.9 rad)
    assert np.max(np.abs(ours[:, 7] - ref[:, 7])) < 1e-8  # roll [rad]
    assert np.max(np.abs(ours[:, 0] - ref[:, 0])) < 1e-7  # surge [m/s]
    assert np.max(np.hypot(ours[:, 3] - ref[:, 3], ours[:, 4] - ref[:, 4])) < 1e-4  # [m]
    assert np.max(np.abs(ours[:, 8] - ref[:, 8])) < 1e-9  # rudder [rad]


@pytest.mark.parametrize(
    ("preset", "limit_deg", "rate_deg"), [("son-nomoto", 10, 5), ("son-nomoto-rrd", 20, 20)]
)
def test_rudder_limits_hold(preset, limit_deg, rate_deg):
    """Bang-bang commands past the limit: the rudder never exceeds its angle or its rate."""
    ship = ship_preset(preset)
    model = SonNomotoModel(ship)
    x, u = straight_running(ship, 70.0)
    Ts = 0.5
    step = model.truth_step(Ts)
    tau = np.zeros((3, 41))
    deltas, rates = [x[8]], []
    for k in range(240):
        u[0] = from_deg(35.0) * (1 if (k // 15) % 2 == 0 else -1)
        out = step(x, u, tau)
        x = np.asarray(out[0]).ravel()
        deltas.append(x[8])
        rates.append(float(out[1][0]))
    deltas = np.array(deltas)
    limit, rate = from_deg(limit_deg), from_deg(rate_deg)
    assert np.max(np.abs(deltas)) <= limit * (1 + 1e-12)
    # it gets there (the servo's last approach is exponential, T_R = 1 s)
    assert np.max(np.abs(deltas)) == pytest.approx(limit, abs=from_deg(0.1))
    assert np.max(np.abs(np.diff(deltas))) <= rate * Ts * (1 + 1e-9)
    assert max(rates) == pytest.approx(rate, rel=1e-12)


def test_fin_moment_and_limits():
    ship = ship_preset("son-nomoto-fins")
    model = SonNomotoModel(ship)
    assert model.state_names[-1] == "alpha_m" and model.input_names[-1] == "alpha_c"
    x, u = straight_running(ship, 70.0)
    x[6] = from_deg(1.5)  # roll rate
    x[10] = from_deg(8.0)
    from finroll.plant.lift import lift_coefficient

    alpha_e = x[10] - math.atan(ship.fin_lever * x[6] / x[0])
    moment = (
        ship.data.rho
        * x[0] ** 2
        * ship.fin_area
        * ship.fin_lever
        * lift_coefficient(alpha_e, ship.lift_slope, ship.alpha_stall)
    )
    bare = SonNomotoModel(ship.replace(fin_area=0.0))
    xb = np.delete(x, 10)
    dp = _f(model, x, u)[6] - _f(bare, xb, u[:2])[6]
    minv = np.linalg.inv(SON_NOMOTO.mass_matrix())
    assert dp == pytest.approx(minv[1, 1] * moment, rel=1e-10)
    step = model.truth_step(0.5)
    u[2] = from_deg(40.0)
    for _ in range(10):
        out = step(x, u, np.zeros((3, 41)))
        x = np.asarray(out[0]).ravel()
        assert abs(x[10]) <= ship.fin_alpha_sat * (1 + 1e-12)
        assert float(out[1][1]) <= ship.fin_slew * (1 + 1e-12)
