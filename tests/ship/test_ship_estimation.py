"""Sensors, ``kalman`` and the wave-estimating MPC on the container ship, each against an
independent computation inside the test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from finroll.controllers.estimate import Estimate
from finroll.controllers.registry import make_controller
from finroll.errors import ScenarioError
from finroll.estimation.build import ship_augmented_model
from finroll.estimation.options import KalmanOptions
from finroll.estimation.registry import make_estimator
from finroll.estimation.ship_waves import design_ship_wave_model
from finroll.plant.spectra import spectrum
from finroll.scenario import load_scenario, scenario_from_dict
from finroll.simulation.harness import simulate
from finroll.simulation.ship_loop import ShipTruthLoop
from finroll.units import G


@pytest.fixture(scope="module")
def swell():
    """sn-swell, 200 s, with the default sensors."""
    return load_scenario("sn-swell").replace(duration=200.0, transient=50.0, sensor_seed=4)


@pytest.fixture(scope="module")
def swell_model(swell):
    rs = swell.resolve()
    return rs, ship_augmented_model(rs, KalmanOptions())


def test_the_steady_state_gain_is_the_riccati_recursions_limit(swell_model) -> None:
    """The filter's gain against the covariance recursion iterated to convergence."""
    rs, model = swell_model
    kf = make_estimator(rs, "kalman")
    A, C, Q, R = model.A, model.C, model.Q, model.R
    P = Q.copy()
    for _ in range(20000):
        S = C @ P @ C.T + R
        P_next = A @ (P - P @ C.T @ np.linalg.solve(S, C @ P)) @ A.T + Q
        if np.allclose(P_next, P, rtol=1e-12, atol=0.0):
            break
        P = P_next
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
    assert np.allclose(kf.M, M, rtol=1e-6, atol=1e-9 * np.abs(M).max())


def test_the_augmented_model_is_the_exact_sampling_of_the_lateral_model(swell_model) -> None:
    """Its ship block is expm of the continuous lateral rows; its motion rows within 1e-6 of
    the problem's own discrete lateral model (RK4 of the same Jacobians: the fast fin servo,
    ``exp(-Ts / T_e)`` = 0.08, is where RK4 differs, by 0.5 %)."""
    rs, model = swell_model
    lat = rs.problem.lateral
    nl = len(lat.states)
    assert np.allclose(model.A, expm(model.Ac * rs.Ts), rtol=1e-12, atol=1e-14)
    assert np.allclose(model.A[:5, :nl], lat.A[:5], atol=1e-6)
    assert np.allclose(np.diag(model.A)[5:nl], np.diag(lat.A)[5:], rtol=1e-2)
    assert model.measured == ("r", "psi", "p", "phi", "delta", "alpha_m")  # never v


def test_the_wave_model_fits_the_beam_seas_load_spectra(swell) -> None:
    """In a beam sea the roll moment is ``r Delta GM`` times the slope and the sway force
    ``Delta (1 - exp(-k d)) / (k d)`` times it (no length factor): the model's spectra
    against these formulas on the nominal JONSWAP, within the fit's stated error."""
    rs = swell.resolve()
    ship, sea = rs.ship, rs.sea.sea
    model, variances = design_ship_wave_model("spectrum", rs.sea, ship, order=4)
    w = np.linspace(sea.omega_min, sea.omega_max, 400)
    k = w**2 / G
    slope = (k * math.sin(sea.heading)) ** 2 * spectrum("jonswap", w, sea.Hs, sea.Tp, sea.gamma)
    band = slope >= 1e-3 * slope.max()  # the band the fit states its error on
    w, k, slope = w[band], k[band], slope[band]
    depth = (1.0 - np.exp(-k * ship.data.d)) / (k * ship.data.d)
    S_K = (ship.wave_slope_coefficient * ship.Delta * ship.data.GM) ** 2 * slope
    S_Y = (ship.Delta * depth) ** 2 * slope
    loads = model.info["loads"]
    for row, S, name in ((1, S_K, "K_w"), (0, S_Y, "Y_w")):
        err = np.log10(model.spectrum(w, row) / S)
        stated = loads[name]["log10_rms_err"]
        assert np.sqrt(np.mean(err**2)) <= 1.1 * stated + 0.01, name  # another grid
    assert loads["K_w"]["log10_rms_err"] < 0.1  # the roll moment within 26 % RMS
    assert 0.9 < loads["K_w"]["variance_model"] / loads["K_w"]["variance_sea"] < 1.1
    assert abs(loads["N_w"]["variance_sea"]) < 1e-6 * variances[1]  # no yaw moment in beam seas


def test_the_narrowband_model_is_the_seas_own_filter() -> None:
    rs = load_scenario("sn-narrowband").resolve()
    model, _ = design_ship_wave_model("auto", rs.sea, rs.ship)
    sea = rs.sea
    scale = 0.5 * rs.ship.data.rho * rs.ship.data.L**3 * sea.speed**2
    w = np.linspace(0.5, 1.5, 41)
    exact = scale**2 * sea.prime_spectrum(w, sea.omega, sea.zeta, sea.gain, sea.noise_step)
    assert np.allclose(model.spectrum(w, 1), exact, rtol=1e-3)
    assert np.allclose(model.Cc[[0, 2]], 0.0)


def test_the_predictor_is_the_wave_models_free_response(swell_model) -> None:
    """``predictor(n)[k] = g w_k`` with ``w_k`` the exactly sampled free response, and the
    held loads drive the lateral model as the continuous wave does (within 2 %)."""
    rs, model = swell_model
    rng = np.random.default_rng(0)
    w0 = rng.standard_normal(model.nw)
    est = Estimate(0.0, np.zeros(11), predictor=lambda n: model.prediction_matrix(n) @ w0)
    N = 30
    pred = est.d_pred(N)
    Aw = expm(model.wave.Ac * rs.Ts)
    w, exact = w0.copy(), []
    for _ in range(N):
        exact.append(model.g @ w)
        w = Aw @ w
    assert pred.shape == (N, 3)
    assert np.allclose(pred, exact, rtol=1e-9, atol=1e-12 * np.abs(pred).max())
    nl = model.nl
    X = np.concatenate([np.zeros(nl), w0])
    x_held = np.zeros(nl)
    lat = rs.problem.lateral
    Al = expm(model.Ac[:nl, :nl] * rs.Ts)
    err, size = 0.0, 0.0
    for k in range(N):
        X = model.A @ X
        x_held = Al @ x_held + lat.E @ pred[k]
        err, size = max(err, np.abs(x_held - X[:nl]).max()), max(size, np.abs(X[:nl]).max())
    assert err <= 0.02 * size


def test_the_wave_estimating_mpc_away_from_its_limits_is_lq_with_feed_forward() -> None:
    """The unconstrained MPC with terminal cost P and known loads d_0..d_N-1 is the LQ law
    ``u_0 = -(R + B'PB)^-1 B' (P (A x + E d_0) + s_1)``, ``s_k = A_cl' (P E d_k + s_k+1)``,
    ``s_N = 0`` (dynamic programming, computed here)."""
    rs = load_scenario("sn-swell").resolve()
    problem = rs.problem
    opts = dict(lowpass=None, highpass=None, rate_limit=False, horizon=25, wave_estimate=True)
    opts |= dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=200000)
    mpc = make_controller("rrd-mpc", problem, **opts)
    lat = problem.lateral
    states = ("v", "r", "psi", "p", "phi", "delta")
    A, B, E = lat.select(states, ("delta_c",))
    o = mpc.options
    Q = np.diag([0.0, o.q_r, o.q_psi, o.q_p, o.q_phi, 0.0])
    R = np.array([[o.rho * o.r_rudder]])
    from scipy.linalg import solve_discrete_are

    P = solve_discrete_are(A, B, Q, R)
    H = R + B.T @ P @ B
    K = np.linalg.solve(H, B.T @ P @ A)
    Acl = A - B @ K
    rng = np.random.default_rng(3)
    N = o.horizon
    loads = rng.standard_normal((N, 3)) * np.array([1e5, 1e5, 1e5])
    s = np.zeros(6)
    for k in range(N - 1, 0, -1):
        s = Acl.T @ (P @ E @ loads[k] + s)
    x_lat = np.array([0.01, 1e-4, 2e-3, 1e-3, 5e-3, 0.0])
    u_ref = -np.linalg.solve(H, B.T @ (P @ (A @ x_lat + E @ loads[0]) + s))[0]
    x = np.array(problem.operating_point[0], dtype=float)
    for name, value in zip(states, x_lat, strict=True):
        x[problem.model.index(name)] += value
    mpc.reset(x, 0.0)
    mpc.observe(Estimate(0.0, x, predictor=lambda n: loads[:n], n_loads=3))
    u = float(mpc.step(x, 0.0).u[0])
    assert abs(u_ref) > 1e-3 and abs(u_ref) < problem.limits.rudder_max / 2  # away from limits
    assert u == pytest.approx(u_ref, rel=1e-5, abs=1e-8)
    mpc_free = make_controller("rrd-mpc", problem, **{**opts, "wave_estimate": False})
    mpc_free.reset(x, 0.0)
    u_free = float(mpc_free.step(x, 0.0).u[0])
    assert u_free == pytest.approx(-(K @ x_lat)[0], rel=1e-5, abs=1e-8)
    assert abs(u - u_free) > 1e-3  # the loads moved the command
    lq = make_controller(
        "rrd-lq", problem, lowpass=None, highpass=None, wave_estimate=True, horizon=N
    )
    lq.reset(x, 0.0)
    lq.observe(Estimate(0.0, x, predictor=lambda n: loads[:n], n_loads=3))
    assert float(lq.step(x, 0.0).u[0]) == pytest.approx(u_ref, rel=1e-9)


def test_the_ship_sensors_are_seeded_and_reproducible(swell) -> None:
    def record(sc):
        loop = ShipTruthLoop(sc.resolve())
        ys = []
        for _ in range(20):
            y, x = loop.measure()
            ys.append((y.copy(), x.copy()))
            loop.advance(loop.acted)
        return ys

    a, b = record(swell), record(swell)
    c = record(swell.replace(sensor_seed=5))
    names = swell.resolve().problem.model.state_names
    for (ya, xa), (yb, _), (yc, _) in zip(a, b, c, strict=True):
        assert np.array_equal(ya, yb, equal_nan=True)
        for name in ("u", "v", "x", "y", "n"):
            assert math.isnan(ya[names.index(name)])
        i = names.index("phi")
        assert ya[i] != yc[i] and abs(ya[i] - xa[i]) < 5 * swell.sensors.roll_noise_std
    noise = np.array([ya - xa for ya, xa in a])[:, names.index("psi")]
    assert 0.3 < np.std(noise) / swell.sensors.heading_noise_std < 2.0


def test_without_sensors_the_measurement_is_the_true_state() -> None:
    loop = ShipTruthLoop(load_scenario("sn-swell").replace(duration=10.0, transient=1.0).resolve())
    for _ in range(5):
        y, x = loop.measure()
        assert y is x or np.array_equal(y, x)
        loop.advance(loop.acted)


def test_kalman_on_the_ship_tracks_the_state_and_the_roll_moment(swell) -> None:
    rs = swell.resolve()
    result = simulate(make_controller("rrd-lq", rs.problem), rs, estimator="kalman")
    assert result.outcome == "ok"
    names = rs.problem.model.state_names
    keep = slice(100, None)
    for name, frac in (("phi", 0.05), ("p", 0.1), ("v", 0.3)):
        i = names.index(name)
        truth = result.states[:-1, i][keep]
        err = result.states_measured[:, i][keep] - truth
        assert np.std(err) < frac * np.std(truth), name
    K = result.loads[:-1, 1][keep]
    assert np.corrcoef(result.d_estimated[keep], K)[0, 1] > 0.7


def test_estimators_not_on_the_ship_are_refused_in_one_line(swell) -> None:
    data = {"name": "x", "plant": {"preset": "son-nomoto"}, "estimator": {"name": "ekf"}}
    with pytest.raises(ScenarioError, match=r"^estimator.name = 'ekf' does not work on the "):
        scenario_from_dict(data)
    with pytest.raises(ScenarioError, match="ideal, kalman"):
        make_estimator(swell.resolve(), "ekf")
    with pytest.raises(ScenarioError, match="random-walk"):
        make_estimator(swell.resolve(), "kalman", wave_model="random-walk")


def test_a_ship_channel_is_refused_on_the_1dof_plant() -> None:
    data = {"name": "x", "sensors": {"heading_noise_std_deg": 0.2}}
    with pytest.raises(ScenarioError, match=r"^sensors.heading_noise_std_deg: a channel of "):
        scenario_from_dict(data)


def test_wave_estimate_without_a_wave_model_is_refused(swell) -> None:
    rs = swell.resolve()
    mpc = make_controller("rrd-mpc", rs.problem, wave_estimate=True)
    with pytest.raises(ScenarioError, match="has no wave model"):
        simulate(mpc, rs, estimator="ideal")


def test_compare_names_the_estimator_the_ship_has_for_a_wave_estimating_variant(
    tmp_path, capsys
) -> None:
    """One line, exit 2, before any run; on the ship it names kalman only (no ekf there)."""
    from finroll.cli.main import main

    args = ["compare", "--scenario", "sn-swell", "--out", str(tmp_path / "o")]
    assert main([*args, "--controllers", "rrd-mpc[wave_estimate=true]"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "(estimator=kalman in its brackets" in err
    assert not (tmp_path / "o").exists()


def test_the_prediction_study_reads_the_roll_moment_ahead() -> None:
    """``python -m finroll.studies.ship_prediction``: the narrowband moment (a resonator at
    1 rad/s, period 6.3 s) is predicted better one sample ahead than half a period ahead,
    and both better than predicting zero (nrmse 1)."""
    from finroll.studies.ship_prediction import prediction_quality

    rows = prediction_quality("sn-narrowband", "rrd-lq", horizon=7, duration=200.0)["rows"]
    assert rows[0]["nrmse"] < rows[6]["nrmse"] < 1.0
    assert rows[0]["correlation"] > 0.8 and rows[0]["roll_correlation"] > 0.8


def test_the_wave_fit_command_prints_the_fit_and_refuses_the_1dof_plant(capsys) -> None:
    import json

    from finroll.studies.ship_wave_fit import main

    assert main(["sn-narrowband"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["loads"]["K_w"]["log10_rms_err"] < 0.01  # the sea's own filter
    assert 0.0 < out["K_w_variance_fraction_above_rad_s"]["1"] < 1.0
    with pytest.raises(SystemExit) as info:
        main(["paper"])
    assert info.value.code == 2
    assert "not a container-ship scenario" in capsys.readouterr().err
