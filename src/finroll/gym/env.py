"""``FinRollEnv``: one scenario's closed loop as a Gymnasium environment.

The environment drives the run's own :class:`~finroll.simulation.loop.TruthLoop` (truth
plant, stop rule, waves, command path with the scenario's ``command_delay``, ``[sensors]`` and
``[noise]``) and the scenario's estimator, with the controller taken out: the policy is given
what a controller of :func:`~finroll.simulation.harness.simulate` is given, and its command
goes the same way to the fin. A policy that plays what a controller would play reproduces that
controller's run of ``simulate`` sample for sample, and :meth:`FinRollEnv.result` turns an
episode into a :class:`~finroll.simulation.result.SimResult`, scored by
:func:`~finroll.simulation.metrics.compute_metrics` exactly as the MPC formulations are.

Spaces (float64: the plant's own precision, so that an episode reproduces ``simulate``)
-----------------------------------------------------------------------------------------
observation : Box(low, high, (3,), float64)
    The estimate at sample k, ``[phi, p, alpha_m]`` [rad, rad/s, rad], of the scenario's
    estimator (``estimator=`` overrides it): with ``ideal`` the true state plus the older
    ``[noise]``, with ``kalman`` or ``ekf`` the filter's estimate from the ``[sensors]``. The
    bounds are physical, and an observation is clipped to them: the roll within the capsize
    angle of the truth plant (its GZ vanishing angle: the episode ends past it), the rate
    within ``sqrt(2 Delta A / I)`` (a ship rolling upright at that rate holds the energy
    ``Delta A`` of the GZ area up to the capsize angle, so it goes over), the fin angle within
    its mechanical limit ``alpha_sat``. The last observation, at ``t = duration`` (where
    ``simulate`` takes no measurement) or after the episode ended, is the true state.
action : Box(-1, 1, (1,), float64)
    The command vector over the plant's inputs (:data:`~finroll.simulation.loop.INPUTS`: the
    fin) normalised by the fin limit: ``alpha_c = a alpha_sat`` [rad], held over the sample
    and delayed as the scenario says. An action outside [-1, 1] is clipped; an action that
    is not a finite number of shape (1,) (or a scalar) is a ``ValueError``.

Reward
------
``r = -(phi / phi_ref)^2 - effort_weight (alpha_c / alpha_sat)^2`` per step, with ``phi`` the
true roll at the end of the step: 0 for an upright ship with the fins at rest, -1 for a
steady roll of ``phi_ref``. A step whose state became non-finite scores as a roll at the
capsize angle.

Episodes and seeds
------------------
``reset(seed=n)`` seeds ``np_random``, and on an irregular sea each reset draws the sea's
synthesis seed from it: ``reset(seed=1)`` and ``reset(seed=2)`` give two seas, and a
training loop that resets without a seed sees a new sea every episode. The sea is pinned by
``draw_sea=False`` (every episode has the scenario's waves) or by ``reset(options={"sea_seed":
n})`` (this episode's). A regular wave and calm water have no realisation to draw. The
sensor errors and the ``[noise]`` keep the scenario's seeds. ``reset`` options other than
``sea_seed`` are a ``ValueError``.

Episode end
-----------
``terminated`` when the harness would stop the run: the roll passed the truth plant's GZ
vanishing angle (``info["outcome"] == "capsized"``) or the state diverged (``"diverged"``);
``info["reason"]`` is the harness's message. ``truncated`` at the scenario's duration.

Rendering
---------
``render_mode="rgb_array"``: :meth:`FinRollEnv.render` returns the roll and fin angle of the
episode so far as an RGB image (matplotlib, off screen). There is no ``"human"`` mode: a
window would need a display the servers finroll runs on do not have; show the array.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from finroll.estimation.registry import make_estimator
from finroll.scenario import ResolvedScenario, Scenario, resolve_scenario
from finroll.simulation.loop import INPUTS, TruthLoop
from finroll.simulation.result import SimResult
from finroll.units import from_deg
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval, boolean, integer, real

__all__ = ["FinRollEnv", "rate_bound"]

#: The ``reset`` options the environment knows.
RESET_OPTIONS = ("sea_seed",)
_SEED_RANGE = 2**31


def rate_bound(resolved: ResolvedScenario, phi_limit: float) -> float:
    """``sqrt(2 Delta A / I)`` [rad/s]: the roll rate at upright of the energy ``Delta A`` of
    the truth plant's GZ area ``A`` [m rad] up to ``phi_limit`` [rad]."""
    p = resolved.truth
    area = p.c1 * phi_limit**2 / 2 + p.c3 * phi_limit**4 / 4 + p.c5 * phi_limit**6 / 6
    return math.sqrt(2.0 * p.Delta * abs(area) / p.inertia)


class FinRollEnv(gym.Env[np.ndarray, np.ndarray]):
    """A scenario's fin-roll closed loop, one step per controller sample ``Ts``.

    Parameters
    ----------
    scenario : ResolvedScenario, Scenario, str or Path
        As for :func:`~finroll.simulation.harness.simulate`: a name (``"paper"``, ``"ss6"``),
        a TOML path, a scenario or a resolved scenario.
    phi_ref_deg : float [deg]
        Roll angle that costs 1 per step in the reward, > 0.
    effort_weight : float [-]
        Weight of the squared normalised fin command in the reward, >= 0.
    estimator : str or None
        The estimator whose estimate is observed (``finroll estimators``); None: the
        scenario's. It is built once, from the sea's description (the same for every seed).
    draw_sea : bool
        Draw an irregular sea's seed from ``np_random`` at each reset (module docstring).
    policy_time_s : float [s]
        The policy's compute time, for ``command_delay = "measured"`` (>= 0).
    render_mode : {"rgb_array"} or None
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self,
        scenario: ResolvedScenario | Scenario | str | Path = "paper",
        *,
        phi_ref_deg: float = 5.0,
        effort_weight: float = 0.01,
        estimator: str | None = None,
        draw_sea: bool = True,
        policy_time_s: float = 0.0,
        render_mode: str | None = None,
    ) -> None:
        self._base = resolve_scenario(scenario)
        self.phi_ref = from_deg(real("phi_ref_deg", phi_ref_deg, POSITIVE, "deg"))
        self.effort_weight = real("effort_weight", effort_weight, NON_NEGATIVE)
        sea = self._base.sea
        self.draw_sea = boolean("draw_sea", draw_sea) and sea is not None and not sea.regular
        self.policy_time = real("policy_time_s", policy_time_s, NON_NEGATIVE, "s")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: must be 'rgb_array' or None")
        self.render_mode = render_mode
        self._estimator = make_estimator(self._base, estimator)
        self._load(self._base)
        truth = self._base.truth
        phi = self._loop.rule.phi_limit
        self._high = np.array([phi, rate_bound(self._base, phi), truth.alpha_sat])
        self.observation_space = gym.spaces.Box(-self._high, self._high, dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(len(INPUTS),), dtype=np.float64)
        self.alpha_sat = truth.alpha_sat

    def _load(self, rs: ResolvedScenario) -> None:
        """The truth loop of ``rs`` (cached per plant and sea), at its start."""
        self.resolved = rs
        self._loop = TruthLoop(rs)
        n = rs.n_steps
        self._x_est, self._d_est = np.full((n, 3), np.nan), np.full(n, np.nan)

    @property
    def k(self) -> int:
        """Steps taken in this episode."""
        return self._loop.k

    def _observe(self) -> np.ndarray:
        """The estimate of the current sample (the true state once the episode is over)."""
        loop = self._loop
        if loop.done:
            x = loop.x[loop.k]
        else:
            y, x_seen = loop.measure()
            est = self._estimator
            truth = x_seen.copy() if est.needs_truth else None
            e = est.update(y.copy(), loop.acted, loop.time, truth=truth)
            x = self._x_est[loop.k] = e.x
            self._d_est[loop.k] = e.d
        obs: np.ndarray = np.clip(x, -self._high, self._high)
        return obs

    def _info(self) -> dict[str, Any]:
        loop = self._loop
        return {
            "t": float(loop.t[loop.k]),
            "x_true": loop.x[loop.k].copy(),
            "outcome": loop.outcome,
            "reason": loop.error,
            "sea_seed": self.resolved.sea_seed,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the scenario's initial state.

        Parameters
        ----------
        seed : int, optional
            Seeds ``np_random``, from which an irregular sea's seed is drawn (``draw_sea``).
        options : dict, optional
            ``{"sea_seed": n}`` (an integer >= 0): this episode on the scenario with
            ``sea.seed = n``. Any other key is a ``ValueError``.
        """
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options = {options!r}: must be a dict or None")
        unknown = sorted(set(options or {}) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"reset options {unknown}: unknown (known: {list(RESET_OPTIONS)})")
        rs = self._base
        if options and "sea_seed" in options:
            rs = rs.replace(seed=integer("sea_seed", options["sea_seed"], Interval(0.0)))
        elif self.draw_sea:
            rs = rs.replace(seed=int(self.np_random.integers(_SEED_RANGE)))
        self._load(rs)
        self._estimator.reset(rs.x0.copy(), 0.0)
        return self._observe(), self._info()

    def _command(self, action: Any) -> np.ndarray:
        """The command vector [rad] of ``action``, or a ValueError naming it."""
        want = f"a finite number in [-1, 1], or an array of {len(INPUTS)} such (inputs {INPUTS})"
        try:
            if isinstance(action, str | bytes):
                raise TypeError("text")
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"action = {action!r}: must be {want}") from None
        if a.shape not in ((), (len(INPUTS),)) or not np.isfinite(a).all():
            raise ValueError(f"action = {action!r}: must be {want}")
        return np.clip(a.reshape(len(INPUTS)), -1.0, 1.0) * self.alpha_sat

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold ``alpha_c = clip(action, -1, 1) alpha_sat`` for one sample ``Ts``.

        Raises
        ------
        ValueError
            For an action that is not a finite number of the action's shape.
        RuntimeError
            When called after the episode ended (call :meth:`reset`).
        """
        loop = self._loop
        if loop.done:
            raise RuntimeError("the episode has ended: call reset() first")
        u = self._command(action)
        k = loop.k
        stop = loop.advance(u, self.policy_time)
        kept = loop.k > k  # False when the state became non-finite
        phi = float(loop.x[k + 1, 0]) if kept else loop.rule.phi_limit
        fin = float(u[0]) / self.alpha_sat
        reward = -((phi / self.phi_ref) ** 2) - self.effort_weight * fin**2
        terminated = stop is not None
        truncated = not terminated and loop.k >= loop.n
        return self._observe(), reward, terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        """The roll and fin angle of the episode so far as an RGB array (``"rgb_array"``)."""
        if self.render_mode is None:
            return None
        from finroll.gym.render import episode_image

        return episode_image(self._loop)

    def result(self, name: str = "gym-policy") -> SimResult:
        """The episode so far as a :class:`~finroll.simulation.result.SimResult`.

        Scored by :func:`~finroll.simulation.metrics.compute_metrics` like any run of
        :func:`~finroll.simulation.harness.simulate`; the policy's own timing is not known, so
        ``wall_time`` and ``controller_wall_time`` are NaN.
        """
        k = self.k
        nan = np.full(k, np.nan)
        return self._loop.record(
            name,
            x_measured=self._x_est,
            wall_time=nan,
            controller_wall_time=nan,
            solver_time=nan,
            iterations=nan,
            status=np.array(["ok"] * k, dtype=str),
            info=[{} for _ in range(k)],
            estimator=str(self._estimator.name),
            d_estimated=self._d_est,
            estimator_wall_time=nan,
        )
