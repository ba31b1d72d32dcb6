"""The Gymnasium environment: the harness's own truth loop (plant, waves, stop rule, command
delay, sensors, noise) and estimator, checked against :func:`finroll.simulate` run by run;
Gymnasium's conventions (seeds draw the sea, bounded boxes, rendering, strict actions and
reset options: issues 19.12 and 25.7)."""

from __future__ import annotations

import math
import tomllib
import warnings
from importlib.resources import files

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import finroll.gym  # noqa: E402
from finroll.controllers.base import StepResult  # noqa: E402
from finroll.controllers.baselines import Passive  # noqa: E402
from finroll.controllers.registry import make_controller  # noqa: E402
from finroll.errors import ParameterError  # noqa: E402
from finroll.gym import ENV_ID, FinRollEnv  # noqa: E402
from finroll.scenario import load_scenario, scenario_from_dict  # noqa: E402
from finroll.simulation.harness import simulate  # noqa: E402
from finroll.simulation.metrics import compute_metrics  # noqa: E402

#: Roll histories of the env and of simulate agree to this [rad]: the same truth step on the
#: same waves, so only rounding can differ.
ROLL_TOL = 1e-9


def _noisy_sea():
    """ss6 (irregular JONSWAP sea) for 60 s, with measurement noise on roll and rate."""
    return load_scenario("ss6").replace(
        duration=60.0, transient=10.0, roll_std=math.radians(0.2), rate_std=math.radians(0.1)
    )


def _episode(env, policy):
    """Run ``policy(obs, t) -> action`` to the end; observations, rewards and the last step."""
    obs, info = env.reset()
    seen, rewards = [obs], []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info["t"]))
        seen.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            return np.array(seen), np.array(rewards), terminated, truncated, info


class _Constant(Passive):
    """Holds ``u`` [rad]: the harness's side of a constant action."""

    def __init__(self, problem, u):
        super().__init__(problem)
        self.u = u

    def _step(self, x, t):
        return StepResult(u=self.u)


@pytest.mark.parametrize("scenario", ["paper", "ss6"])
def test_check_env_passes_with_no_warning(scenario):
    """Bounded observation box, float64, a render mode: Gymnasium's checker says nothing."""
    sc = _noisy_sea() if scenario == "ss6" else load_scenario("paper")
    env = gymnasium.make(ENV_ID, scenario=sc)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_make_without_importing_finroll_gym_first():
    env = gymnasium.make("finroll.gym:finroll/FinRoll-v0", scenario="paper")
    assert isinstance(env.unwrapped, FinRollEnv)


@pytest.mark.parametrize("scenario", ["paper", "noisy"])
def test_a_passive_policy_is_the_passive_run_of_simulate(scenario):
    sc = _noisy_sea() if scenario == "noisy" else load_scenario("paper")
    rs = sc.resolve()
    ref = simulate(make_controller("passive", rs.problem), rs)
    env = gymnasium.make(ENV_ID, scenario=rs, draw_sea=False).unwrapped
    seen, _, terminated, truncated, info = _episode(env, lambda obs, t: np.zeros(1))
    ep = env.result()
    assert (terminated, truncated, info["outcome"]) == (False, True, "ok")
    assert ep.x.shape == ref.x.shape == (rs.n_steps + 1, 3)
    np.testing.assert_allclose(ep.x[:, 0], ref.x[:, 0], rtol=0, atol=ROLL_TOL)
    # what the policy saw is what a controller of simulate is given, noise included
    np.testing.assert_allclose(seen[:-1], ref.x_measured, rtol=0, atol=ROLL_TOL)
    np.testing.assert_array_equal(seen[-1], ep.x[-1])  # the last one is noise-free
    if scenario == "noisy":
        assert np.std(seen[:-1, 0] - ep.x[:-1, 0]) == pytest.approx(math.radians(0.2), rel=0.1)
    # the same metrics, so a learned policy is scored as the MPC formulations are
    got, want = compute_metrics(ep, reference=ref), compute_metrics(ref, reference=ref)
    for key in ("rms_roll_deg", "max_roll_deg", "msi_pct", "rms_fin_deg"):
        assert got[key] == pytest.approx(want[key], rel=1e-12), key


def test_a_feedback_policy_reproduces_the_controllers_run():
    """LQR as the policy, on what the env observes (noise included): ``simulate(lqr)``'s run."""
    rs = (
        load_scenario("paper")
        .replace(duration=60.0, transient=0.0, roll_std=math.radians(0.2))
        .resolve()
    )
    ref = simulate(make_controller("lqr", rs.problem), rs)
    policy = make_controller("lqr", rs.problem)
    policy.reset(rs.x0.copy(), 0.0)
    env = FinRollEnv(rs)
    _episode(env, lambda obs, t: np.array([policy.step(obs, t).u / env.alpha_sat]))
    ep = env.result()
    passive = simulate(make_controller("passive", rs.problem), rs)
    assert np.max(np.abs(ref.x[:, 0] - passive.x[:, 0])) > math.radians(1.0)  # the fins work
    np.testing.assert_allclose(ep.x[:, 0], ref.x[:, 0], rtol=0, atol=ROLL_TOL)
    np.testing.assert_allclose(ep.u, ref.u, rtol=0, atol=ROLL_TOL)


def test_the_action_is_the_command_over_alpha_sat_clipped_to_one():
    rs = load_scenario("paper").replace(duration=20.0, transient=0.0).resolve()
    alpha_sat = rs.truth.alpha_sat
    half = simulate(_Constant(rs.problem, 0.5 * alpha_sat), rs)
    full = simulate(_Constant(rs.problem, alpha_sat), rs)
    env = FinRollEnv(rs, phi_ref_deg=4.0, effort_weight=0.3)
    _, rewards, *_ = _episode(env, lambda obs, t: np.array([0.5]))
    np.testing.assert_allclose(env.result().x, half.x, rtol=0, atol=ROLL_TOL)
    # reward: -(phi / phi_ref)^2 - w (alpha_c / alpha_sat)^2 with phi at the end of each step
    expected = -((half.x[1:, 0] / math.radians(4.0)) ** 2) - 0.3 * 0.5**2
    np.testing.assert_allclose(rewards, expected, rtol=1e-12)
    _episode(env, lambda obs, t: np.array([3.0]))  # clipped to 1
    np.testing.assert_allclose(env.result().x, full.x, rtol=0, atol=ROLL_TOL)
    assert env.result().u == pytest.approx(np.full(rs.n_steps, alpha_sat))


def test_a_capsize_terminates_where_the_harness_stops_the_run():
    sc = scenario_from_dict(
        {"name": "capsize", "initial": {"roll0_deg": 90.0, "rate0_deg_s": 20.0}}
    )
    ref = simulate(make_controller("passive", sc.control_problem()), sc)
    assert ref.outcome == "capsized"
    env = FinRollEnv(sc)
    _, rewards, terminated, truncated, info = _episode(env, lambda obs, t: np.zeros(1))
    assert (terminated, truncated) == (True, False)
    assert (info["outcome"], info["reason"], info["t"]) == ("capsized", ref.error, ref.event_time)
    assert len(rewards) == ref.n_steps
    ep = env.result()
    assert (ep.outcome, ep.event_time) == ("capsized", ref.event_time)
    np.testing.assert_allclose(ep.x, ref.x, rtol=0, atol=ROLL_TOL)
    assert math.isnan(compute_metrics(ep)["rms_roll_deg"])  # no valid-looking numbers
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(1))


def test_another_sea_seed_is_that_scenarios_sea():
    sc = _noisy_sea()
    env = FinRollEnv(sc, draw_sea=False)
    env.reset(options={"sea_seed": 7})
    while not env.step(np.zeros(1))[3]:
        pass
    other = simulate(make_controller("passive", sc.control_problem()), sc.replace(seed=7))
    default = simulate(make_controller("passive", sc.control_problem()), sc)
    np.testing.assert_allclose(env.result().x[:, 0], other.x[:, 0], rtol=0, atol=ROLL_TOL)
    assert np.max(np.abs(other.x[:, 0] - default.x[:, 0])) > math.radians(0.5)
    env.reset()  # back to the scenario's own sea (pinned)
    assert env.resolved.scenario == sc


def _waves(env, seed):
    env.reset(seed=seed)
    return env.resolved.sea_seed, env._loop.tau[:400].copy()


def test_two_seeds_give_two_seas_and_one_seed_the_same():
    """reset(seed) draws an irregular sea's seed from np_random (issue 25.7)."""
    env = FinRollEnv(_noisy_sea())
    (s1, tau1), (s2, tau2), (s1b, tau1b) = _waves(env, 1), _waves(env, 2), _waves(env, 1)
    assert s1 != s2 and not np.allclose(tau1, tau2)
    assert s1 == s1b and np.array_equal(tau1, tau1b)
    env.reset()  # a training loop that does not reseed sees yet another sea
    assert env.resolved.sea_seed not in (s1, s2)
    pinned = FinRollEnv(_noisy_sea(), draw_sea=False)
    assert _waves(pinned, 1)[0] == _waves(pinned, 2)[0] == _noisy_sea().sea.seed
    regular = FinRollEnv("paper")  # one regular wave: nothing to draw
    assert np.array_equal(_waves(regular, 1)[1], _waves(regular, 2)[1])


def test_the_observation_box_is_the_physics_bounds():
    """Roll within the capsize angle, rate within sqrt(2 Delta A / I) of the GZ area up to
    it, fin within alpha_sat; float64 (independent: the GZ polynomial integrated here)."""
    from scipy.integrate import quad

    env = FinRollEnv("paper")
    p = env.resolved.truth
    phi_v = math.radians(125.61)  # the vanishing angle of the paper's GZ curve (outcome.py)
    area = quad(lambda f: p.c1 * f + p.c3 * f**3 + p.c5 * f**5, 0.0, env._high[0])[0]
    box = env.observation_space
    assert box.dtype == np.float64 and env.action_space.dtype == np.float64
    np.testing.assert_allclose(box.high[0], phi_v, rtol=1e-4)
    np.testing.assert_allclose(box.high[1], math.sqrt(2 * p.Delta * area / p.inertia), rtol=1e-9)
    assert box.high[2] == p.alpha_sat and np.array_equal(box.low, -box.high)
    assert 30.0 < math.degrees(box.high[1]) < 40.0  # about 35 deg/s on the paper's ship


def test_the_rgb_array_render_is_the_episode_picture():
    env = gymnasium.make(ENV_ID, scenario="paper", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(1))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (360, 640, 3)
    assert frame.std() > 0  # something is drawn
    assert FinRollEnv("paper").render() is None
    with pytest.raises(ValueError, match="render_mode"):
        FinRollEnv("paper", render_mode="human")


@pytest.mark.parametrize(
    "action",
    [np.array([0.1, 0.2]), np.array([]), np.zeros((1, 1)), object(), "0.5", [None],
     np.array([math.nan]), np.array([math.inf])],
    ids=["two", "empty", "2-d", "object", "str", "none", "nan", "inf"],
)  # fmt: skip
def test_an_action_that_is_not_one_finite_number_is_the_documented_error(action):
    """Issue 19.12: not the first of two elements, not IndexError or TypeError."""
    env = FinRollEnv("paper")
    env.reset()
    with pytest.raises(ValueError, match=r"^action = .*must be a finite number"):
        env.step(action)
    env.step(0.5)  # a scalar is the fin's one entry
    env.step(np.array([0.5]))


def test_unknown_reset_options_are_refused():
    env = FinRollEnv("paper")
    with pytest.raises(ValueError, match=r"reset options \['sea_sed'\]: unknown"):
        env.reset(options={"sea_sed": 3})
    with pytest.raises(ValueError, match="must be a dict"):
        env.reset(options=[("sea_seed", 3)])
    env.reset(options={})  # Gymnasium's checker resets with an empty dict


def _sensed_delayed():
    """paper (regular resonant sea) 60 s with [sensors] noise, a one-sample command delay and
    the kalman estimator."""
    text = (files("finroll") / "scenarios" / "paper.toml").read_text()
    text = text.replace("duration_s = 200.0", "duration_s = 60.0")
    text = text.replace("transient_s = 60.0", "transient_s = 0.0")
    extra = (
        "\n[sensors]\nroll_noise_std_deg = 0.2\nrate_noise_std_deg_s = 0.1\nseed = 4\n"
        '\n[estimator]\nname = "kalman"\n'
    )
    sc = scenario_from_dict(tomllib.loads(text + extra))
    return sc.replace(command_delay="one-sample")


def test_an_lqr_policy_reproduces_simulate_with_sensors_noise_and_delay():
    """The acceptance of issue 20: the environment is the loop simulate runs."""
    rs = _sensed_delayed().resolve()
    assert rs.sensors is not None and rs.command_delay == "one-sample"
    assert rs.estimator.name == "kalman"
    ref = simulate(make_controller("lqr", rs.problem), rs)
    policy = make_controller("lqr", rs.problem)
    policy.reset(rs.x0.copy(), 0.0)
    env = FinRollEnv(rs)
    seen, *_ = _episode(env, lambda obs, t: np.array([policy.step(obs, t).u / env.alpha_sat]))
    ep = env.result()
    assert ref.ok and ep.ok and ep.estimator == ref.estimator == "kalman"
    # the delay acts: the fin follows each command one sample late
    np.testing.assert_array_equal(ref.command_delay, np.full(rs.n_steps, rs.Ts))
    # the policy saw the filter's estimate from the noisy sensors, as lqr in simulate did
    np.testing.assert_allclose(seen[:-1], ref.x_measured, rtol=0, atol=ROLL_TOL)
    assert np.std(ref.y[:, 0] - ref.x[:-1, 0]) == pytest.approx(math.radians(0.2), rel=0.2)
    np.testing.assert_allclose(ep.x, ref.x, rtol=0, atol=ROLL_TOL)
    np.testing.assert_allclose(ep.u, ref.u, rtol=0, atol=ROLL_TOL)
    np.testing.assert_allclose(ep.y, ref.y, rtol=0, atol=ROLL_TOL)  # the same sensor errors
    got, want = compute_metrics(ep, reference=ref), compute_metrics(ref, reference=ref)
    for key in ("rms_roll_deg", "max_roll_deg", "rms_fin_deg", "estimation_rms_roll_deg"):
        assert got[key] == pytest.approx(want[key], rel=1e-9), key


def test_bad_input_is_one_line_naming_the_field():
    with pytest.raises(ParameterError, match="phi_ref_deg"):
        FinRollEnv("paper", phi_ref_deg=0.0)
    with pytest.raises(ParameterError, match="effort_weight"):
        FinRollEnv("paper", effort_weight=-1.0)
    env = FinRollEnv("paper")
    with pytest.raises(ParameterError, match="sea_seed"):
        env.reset(options={"sea_seed": -1})
    with pytest.raises(ParameterError, match="policy_time_s"):
        FinRollEnv("paper", policy_time_s=-0.1)
    assert finroll.gym.ENV_ID in gymnasium.registry
