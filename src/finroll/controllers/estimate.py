"""What an estimator tells a controller: the :class:`Estimate`, and the wave it predicts.

The harness hands each estimate to a controller that has ``observe(estimate)`` (every
:class:`~finroll.controllers.base.ControllerBase` has) before it calls ``step(estimate.x, t)``;
a controller without ``observe`` simply works on the estimated state. A controller asked to
predict with the estimated wave (``wave_estimate = true``) reads the prediction through an
:class:`EstimatedWave`, a :class:`~finroll.plant.sea.Preview` fed by the estimates, so that the
MPCs take it exactly where they take a granted preview.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Estimate", "EstimatedWave"]


@dataclass(frozen=True, eq=False)
class Estimate:
    """One estimate of the state and the wave moment (SI).

    Attributes
    ----------
    t : float
        Time of the estimate [s].
    x : ndarray, shape (3,)
        ``[phi, p, alpha_m]`` [rad, rad/s, rad]: the state the controller is given.
    d : float
        Wave roll moment now [N m]; NaN when the estimator has no wave model.
    wave_state : ndarray
        The estimator's wave states (empty without a wave model).
    predictor : callable or None
        ``predictor(n) -> ndarray (n,)``: the held-equivalent wave moment [N m] over the next
        ``n`` samples, the ``d_k`` of ``x+ = A x + B u + E d_k`` (the free response of the
        wave model from :attr:`wave_state`); None without a wave model. With several loads
        (``n_loads`` > 1, the container ship's ``[Y_w, K_w, N_w]``) it returns shape
        ``(n, n_loads)``.
    n_loads : int
        Number of wave loads: 1 (the 1-DOF plant's roll moment), 3 on the container ship
        (there ``x`` is its whole state vector and ``d`` the roll moment ``K_w``).
    loads : ndarray or None
        The loads now, shape (n_loads,) (None without a wave model, or with one load).
    """

    t: float
    x: np.ndarray
    d: float = math.nan
    wave_state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    predictor: Callable[[int], np.ndarray] | None = None
    n_loads: int = 1
    loads: np.ndarray | None = None

    @property
    def has_wave(self) -> bool:
        """True when the estimate carries a wave moment and its prediction."""
        return self.predictor is not None

    def d_pred(self, n: int) -> np.ndarray:
        """The predicted wave moment over the next ``n`` samples [N m], shape (n,) (or
        (n, n_loads)); zeros without a model."""
        if self.predictor is None:
            return np.zeros(n) if self.n_loads == 1 else np.zeros((n, self.n_loads))
        return self.predictor(n)


class EstimatedWave:
    """A :class:`~finroll.plant.sea.Preview` that returns the last estimate's prediction.

    ``feed(estimate)`` keeps the estimate; ``wave(t, n)`` returns its ``d_pred(n)`` (zeros
    before the first estimate, or from an estimate without a wave model): shape (n,), or
    ``(n, n_loads)`` for several loads (the container ship's three).
    """

    def __init__(self, n_loads: int = 1) -> None:
        self.estimate: Estimate | None = None
        self.n_loads = n_loads

    def feed(self, estimate: Estimate) -> None:
        """Keep ``estimate`` for the next call."""
        self.estimate = estimate

    def clear(self) -> None:
        """Forget the estimate (a controller's ``reset``)."""
        self.estimate = None

    def __call__(self, t: float, n: int) -> np.ndarray:
        if self.estimate is None:
            return np.zeros(n) if self.n_loads == 1 else np.zeros((n, self.n_loads))
        return self.estimate.d_pred(n)
