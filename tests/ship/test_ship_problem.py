"""The container ship's control problem: lateral decoupling, the command vector, the design
helpers (Nomoto model, heading PID, LQ, filters) against independent computations."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy import signal

from finroll.controllers.ship4.common import (
    BandWeighting,
    HighPass,
    LowPass,
    dlqr,
    nomoto,
    pid_gains,
)
from finroll.controllers.ship4.problem import ShipControlProblem, wrap_angle
from finroll.plant.son_nomoto import ship_preset


@pytest.fixture(scope="module")
def problem() -> ShipControlProblem:
    return ShipControlProblem(ship_preset("son-nomoto-fins"), Ts=0.5)


def test_the_lateral_rows_do_not_see_surge_shaft_or_position(problem) -> None:
    """At straight running every lateral force is odd in the lateral motion: the lateral rows
    of the exact Jacobian have zeros (to rounding) in the columns of u, x, y and n."""
    lin = problem.linear
    rows = list(problem.lateral.states)
    cols = [lin.state_names.index(k) for k in ("u", "x", "y", "n")]
    block = lin.A[np.ix_(rows, cols)]
    assert np.abs(block).max() <= 1e-12 * np.abs(lin.A[np.ix_(rows, rows)]).max()
    assert np.abs(lin.B[rows, lin.input_names.index("n_c")]).max() == 0.0
    # the heading feeds nothing back either (its column is zero)
    psi = problem.lateral.index("psi")
    assert np.abs(np.delete(problem.lateral.A[:, psi], psi)).max() == 0.0


def test_the_command_vector_holds_the_shaft_and_names_the_inputs(problem) -> None:
    u = problem.command(0.1, -0.05)
    assert problem.input_names == ("rudder", "shaft", "fin")
    assert u[0] == 0.1 and u[2] == -0.05 and u[1] == pytest.approx(70.0 / 60.0, rel=1e-15)
    bare = ShipControlProblem(ship_preset("son-nomoto"), Ts=0.5)
    assert bare.input_names == ("rudder", "shaft") and bare.command(0.2).shape == (2,)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2, abs=1e-15)


def test_the_nomoto_model_is_the_gain_and_mean_time_of_the_yaw_response(problem) -> None:
    """K = G(0) and T = T1 + T2 - T3 of the yaw-rate response, from python-control."""
    K, T = nomoto(problem)
    lin = problem.linear_continuous
    n = lin.state_names
    idx = [n.index(k) for k in ("v", "r", "p", "phi")]
    b = lin.A[idx, n.index("delta")].reshape(-1, 1)
    G = control.ss(lin.A[np.ix_(idx, idx)], b, np.eye(4)[[1]], 0)
    assert K == pytest.approx(float(control.dcgain(G)), rel=1e-10)
    # mean time of the step response (area above it over its final value) = T1 + T2 - T3
    t = np.linspace(0.0, 6000.0, 600001)
    _, y = control.step_response(G, t)
    area = np.trapezoid(1.0 - y / y[-1], t)
    assert T == pytest.approx(area, rel=1e-4)
    assert 0.1 < K < 0.2 and 80.0 < T < 110.0  # a slow, course-stable big ship


def test_the_pid_places_the_heading_loop_on_the_nomoto_model() -> None:
    K, T, omega, zeta = 0.13, 94.0, 0.05, 1.0
    kp, kd, ki = pid_gains(K, T, omega, zeta)
    poles = np.roots([T, 1.0 + K * kd, K * kp])  # T psi'' + (1 + K Kd) psi' + K Kp psi = 0
    np.testing.assert_allclose(poles, [-omega, -omega], rtol=1e-6)
    assert ki == pytest.approx(kp * omega / 10.0)
    assert pid_gains(K, 5.0, 0.05, 1.0)[1] == 0.0  # a negative Kd is clipped


def test_dlqr_equals_python_control() -> None:
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4)) * 0.5
    B = rng.normal(size=(4, 1))
    Q, R = np.diag([1.0, 2.0, 0.0, 3.0]), np.array([[0.5]])
    K, P = dlqr(A, B, Q, R)
    K_ref, P_ref, _ = control.dlqr(A, B, Q, R)
    np.testing.assert_allclose(K, K_ref, rtol=1e-9)
    np.testing.assert_allclose(P, P_ref, rtol=1e-9)


def test_the_filters_are_the_first_order_sections_of_scipy() -> None:
    a = math.exp(-0.1 * 0.5)
    x = np.random.default_rng(0).normal(size=200)
    low, high = LowPass(0.1, 0.5, 1), HighPass(0.1, 0.5, 1)
    y_low = np.array([low(np.array([v]))[0] for v in x])
    y_high = np.array([high(np.array([v]))[0] for v in x])
    np.testing.assert_allclose(y_low, signal.lfilter([1 - a], [1.0, -a], x), atol=1e-12)
    np.testing.assert_allclose(y_high, signal.lfilter([1.0, -1.0], [1.0, -a], x), atol=1e-12)


def test_the_band_weighting_predicts_its_filters_outputs(problem) -> None:
    """The augmented model's filter states, propagated with the plant's, equal the filters run
    on the plant's states; the cost is the weights on the filtered states."""
    states = ("v", "r", "psi", "p", "phi", "delta")
    A, B, _ = problem.lateral.select(states, ("delta_c",))
    band = BandWeighting(A, B, (1000.0, 1.0, 1000.0, 10.0), 0.1, 0.05, problem.Ts)
    rng = np.random.default_rng(1)
    x = rng.normal(size=6) * 1e-2
    X = band.augment(x)
    low, high = LowPass(0.1, problem.Ts, 3), HighPass(0.05, problem.Ts, 2)
    low.reset(x[:3])
    high.reset(x[3:5])
    y_low, y_high = low(x[:3]), high(x[3:5])
    for _ in range(30):
        u = rng.normal(size=1) * 1e-2
        x, X = A @ x + B @ u, band.A @ X + band.B @ u
        s_before = high.s.copy()
        y_low, y_high = low(x[:3]), high(x[3:5])
        np.testing.assert_allclose(X[:6], x, atol=1e-15)
        np.testing.assert_allclose(X[6:9], y_low, rtol=1e-10, atol=1e-16)
        np.testing.assert_allclose(X[9:11], s_before, rtol=1e-10, atol=1e-16)
        cost = X @ band.Q @ X
        want = (
            1000.0 * y_low[1] ** 2 + y_low[2] ** 2 + 1000.0 * y_high[0] ** 2 + 10 * y_high[1] ** 2
        )
        assert cost == pytest.approx(want, rel=1e-10)
