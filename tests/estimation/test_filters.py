"""The filters: gains against python-control and a Riccati iteration, wave models, the EKF."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from finroll.controllers.registry import make_controller
from finroll.estimation import make_estimator
from finroll.estimation.build import augmented_model
from finroll.estimation.design import design_wave_model, sea_moment_spectrum
from finroll.estimation.kalman import kalman_gain
from finroll.estimation.wave_models import resonator, van_loan
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate

SENSORS = {"roll_noise_std": math.radians(0.05)}  # any change makes the default [sensors]


def _resolved(name: str, **changes: object):
    return load_scenario(name).replace(**changes).resolve()


@pytest.mark.parametrize("scenario", ["paper", "paper-consistent"])
@pytest.mark.parametrize("wave_model", ["resonator", "none", "random-walk"])
def test_kalman_gain_equals_dlqe_and_a_riccati_iteration(scenario: str, wave_model: str) -> None:
    rs = _resolved(scenario, estimator_name="kalman", wave_model=wave_model, **SENSORS)
    m = augmented_model(rs, rs.estimator.options)
    P, M = kalman_gain(m)
    L, P_ctrl, _ = control.dlqe(m.A, np.eye(m.n), m.C, m.Q, m.R)
    # python-control returns the predictor gain L = A M (and the same a priori P)
    assert np.abs(m.A @ M - L).max() <= 1e-9 * np.abs(L).max()
    assert np.abs(P - P_ctrl).max() <= 1e-9 * np.abs(P).max()
    # independent: iterate the Riccati recursion from Q to its fixed point
    Pk = m.Q.copy()
    for _ in range(20000):
        S = m.C @ Pk @ m.C.T + m.R
        nxt = m.A @ (Pk - Pk @ m.C.T @ np.linalg.solve(S, m.C @ Pk)) @ m.A.T + m.Q
        if np.abs(nxt - Pk).max() <= 1e-13 * np.abs(nxt).max():
            break
        Pk = nxt
    assert np.abs(Pk - P).max() <= 1e-6 * np.abs(P).max()
    # a stable filter: every pole of (I - M C) A inside the unit circle
    poles = np.linalg.eigvals((np.eye(m.n) - M @ m.C) @ m.A)
    assert np.abs(poles).max() < 1.0


def test_resonator_variance_and_van_loan_against_lyapunov() -> None:
    wave = resonator(0.5, 4.0e12, 0.05)
    # K^2 / (4 zeta w0^3) is the stationary variance: Lyapunov, independently
    P = solve_continuous_lyapunov(wave.Ac, -wave.Gc @ wave.Gc.T)
    assert (wave.Cc @ P @ wave.Cc.T)[0, 0] == pytest.approx(4.0e12, rel=1e-9)
    assert wave.variance() == pytest.approx(4.0e12, rel=1e-9)
    # the sampled covariance keeps the stationary one: P = A P A' + Q
    A, Q = van_loan(wave.Ac, wave.Gc, 0.5)
    assert np.allclose(A @ P @ A.T + Q, P, rtol=1e-9, atol=1e-12 * np.abs(P).max())
    # the spectrum integrates to the variance (one-sided, |H|^2 / pi)
    w = np.linspace(1e-4, 20.0, 400001)
    assert np.trapezoid(wave.spectrum(w), w) == pytest.approx(4.0e12, rel=2e-3)


@pytest.mark.slow
def test_fitted_order_4_filter_holds_the_sea_moment_variance_and_shape() -> None:
    rs = _resolved("ss6")
    wave, variance = design_wave_model("spectrum", rs.sea, rs.problem.params, order=4)
    assert wave.name == "fit4" and wave.nw == 4
    we, S = sea_moment_spectrum(rs.sea, rs.problem.params)
    band = S >= 1e-3 * S.max()
    fit = wave.spectrum(we[band])
    # 9 % RMS in spectral density on the band (log10 error 0.038 in the research); 0.06 here
    assert wave.info["log10_rms_err"] < 0.06
    assert np.sqrt(np.mean(np.log10(fit / S[band]) ** 2)) < 0.06
    # over the fitted band the model holds the band's variance (rescaled so); outside it the
    # model's tails continue (the 1/w plateau above 3 rad/s), so its total is larger
    dw = we[1] - we[0]
    assert np.sum(fit) * dw == pytest.approx(np.sum(S[band]) * dw, rel=1e-6)
    assert wave.variance() > np.sum(S[band]) * dw
    assert variance == pytest.approx(np.sum(S) * (we[1] - we[0]), rel=1e-12)
    assert np.max(np.linalg.eigvals(wave.Ac).real) < 0.0


def test_zero_noise_estimate_equals_the_truth() -> None:
    rs = _resolved("paper", duration=60.0, transient=0.0)
    c = make_controller("lqr", rs.problem)
    r = simulate(c, rs, estimator="kalman")
    # perfect sensors: the filter gain trusts them (R = 1e-14), so x_hat = y = x
    err = np.abs(r.x_measured - r.x[:-1])
    assert err[:, 0].max() < 1e-6 * np.abs(r.x[:, 0]).max()
    assert err[:, 1].max() < 1e-6 * np.abs(r.x[:, 1]).max()


def test_ekf_equals_kalman_near_the_origin() -> None:
    """A wave of slope 1e-4 rad: roll of hundredths of a degree, the model is linear there."""
    rs = _resolved("paper", slope_amplitude=1e-4, roll0=0.0, duration=120.0)
    runs = {}
    for name in ("kalman", "ekf"):
        runs[name] = simulate(make_controller("passive", rs.problem), rs, estimator=name)
    kf, ekf = runs["kalman"], runs["ekf"]
    tau0 = np.abs(kf.tau_d).max()
    # RK4 (8 substeps) against expm of the same linearisation: 2e-5 in the research
    assert np.abs(ekf.d_estimated - kf.d_estimated).max() <= 2e-4 * tau0
    scale = np.abs(kf.x).max(axis=0)[:2]
    assert np.all(np.abs(ekf.x_measured - kf.x_measured).max(axis=0)[:2] <= 2e-4 * scale)


def test_measurement_delay_is_predicted_over() -> None:
    """A 2-sample-late measurement: the estimate of the current state, not the old one."""
    rs = _resolved(
        "paper",
        delay_samples=2,
        roll_noise_std=0.0,
        rate_noise_std=0.0,
        fin_noise_std=0.0,
        duration=100.0,
        transient=50.0,
    )
    r = simulate(make_controller("lqr", rs.problem), rs, estimator="kalman")
    late = r.y[:, 0]  # the measurement is 2 samples old
    truth = r.x[:-1, 0]
    ss = r.t[:-1] >= 50.0
    stale = np.sqrt(np.mean((late[ss] - truth[ss]) ** 2))
    estimated = np.sqrt(np.mean((r.x_measured[ss, 0] - truth[ss]) ** 2))
    assert estimated < 0.05 * stale  # the prediction over the delay removes 95 % of it


def test_unknown_estimator_name_is_one_clear_error() -> None:
    from finroll.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="kalmann"):
        make_estimator(_resolved("paper"), "kalmann")


# Issue 19, item 6: the delay compensation, against the filter model's own noise-free motion -----
def _exact_motion(model, delay: int, steps: int, seed: int):
    """States X_k of ``X_k = A X_(k-1) + B u_k`` (u_k: the command over (t_(k-1), t_k]) from
    a rest state, random commands, and the measurements ``y_k = C X_(k-delay)``."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-0.3, 0.3, steps + 1)
    X = np.zeros((steps + 1, model.n))
    for k in range(1, steps + 1):
        X[k] = model.A @ X[k - 1] + model.B * u[k]
    y = np.array([model.C @ X[max(k - delay, 0)] for k in range(steps + 1)])
    return X, y, u


@pytest.mark.parametrize("delay", [1, 5, 20])
def test_a_delayed_filter_estimates_the_current_state_of_its_own_model(delay: int) -> None:
    """With no noise, the delayed filter on the motion of its own model estimates the state
    *now* (not ``delay`` samples ago) to rounding once its start transient has decayed: the
    correction uses the command over the measured sample (the oldest kept), the forecast
    the commands since (each with its ``B u``). Using the newest command in the correction,
    or forecasting without ``B u``, leaves an error of the size of the commands' effect."""
    from finroll.estimation.kalman import KalmanFilter

    rs = _resolved("paper", **SENSORS)
    model = make_estimator(rs, "kalman").model
    X, y, u = _exact_motion(model, delay, 400, seed=1)
    kf = KalmanFilter(model, delay)
    kf.reset(np.zeros(3))
    est = np.array([kf.update(y[k], u[k], k * model.Ts).x[:3] for k in range(len(u))])
    scale = np.abs(X[:, :3]).max(axis=0)  # the commands move every state
    err = np.abs(est[200:] - X[200:, :3]).max(axis=0)
    assert np.all(scale > 0) and np.all(err <= 1e-6 * scale), (err, scale)
    # the same filter without delay compensation, for scale: it reports the old state
    stale = np.abs(np.array([yk[:3] for yk in y[200:]]) - X[200:, :3]).max(axis=0)
    assert np.all(stale > 1e3 * err)
