"""A scenario resolved: every part a closed-loop run is built from, built once.

:meth:`Scenario.resolve <finroll.scenario.scenario.Scenario.resolve>` turns the file's view (a
preset name, relative truth changes, a sea described by its keys) into the objects a run
needs: the controller's model and the truth plant (:class:`~finroll.plant.params.ShipParams`),
the sea (:class:`~finroll.plant.sea.Sea`), the initial state, the measurement noise, the
sampling, and the controller's :class:`~finroll.controllers.base.ControlProblem` with the wave
preview when the scenario grants it. The harness, the comparison runner and the reports read
these parts here and never go back to the scenario for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from finroll.plant.params import ShipParams
from finroll.plant.sea import Sea, WavePreview, peak_encounter_frequency
from finroll.plant.waves import IrregularSea

if TYPE_CHECKING:
    from finroll.controllers.base import ControlProblem
    from finroll.scenario.scenario import Scenario
    from finroll.scenario.sections import NoiseSpec
    from finroll.scenario.sensing import SensorSpec

__all__ = ["ResolvedScenario"]


@dataclass(frozen=True, eq=False)
class ResolvedScenario:
    """Everything a run of ``scenario`` is built from (made by :meth:`Scenario.resolve`).

    Attributes
    ----------
    scenario : Scenario
        The scenario it was resolved from.
    params : ShipParams
        The controller's model: preset, overrides and speed (SI).
    truth : ShipParams
        The truth plant: ``params`` with the scenario's ``[truth]`` changes.
    sea : Sea or None
        The waves, built for the truth's speed; None in calm water.
    x0 : ndarray, shape (3,)
        True initial state ``[phi, p, alpha_m]`` [rad, rad/s, rad] (read-only).
    """

    scenario: Scenario
    params: ShipParams
    truth: ShipParams
    sea: Sea | None
    x0: np.ndarray

    def __post_init__(self) -> None:
        self.x0.flags.writeable = False

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def Ts(self) -> float:
        """Sample time [s] of the scenario, the one every controller of a run must use."""
        return self.scenario.Ts

    @property
    def duration(self) -> float:
        """Run length [s]."""
        return self.scenario.duration

    @property
    def n_steps(self) -> int:
        """Number of controller samples, ``duration / Ts``."""
        return self.scenario.n_steps

    @property
    def transient(self) -> float:
        """Start [s] of the "after transient" window of the metrics."""
        return self.scenario.transient

    @property
    def noise(self) -> NoiseSpec:
        """The measurement noise (standard deviations and seed)."""
        return self.scenario.noise

    @property
    def sensors(self) -> SensorSpec | None:
        """The ``[sensors]`` of the scenario; None: perfect measurement."""
        return self.scenario.sensors

    @cached_property
    def preview(self) -> WavePreview | None:
        """The truth waves ahead, when ``controller.preview`` is granted; else None."""
        if not self.scenario.controller.preview:
            return None
        return WavePreview(self.sea, self.truth, self.Ts)

    @cached_property
    def problem(self) -> ControlProblem:
        """What the controller may know: its model, ``Ts``, :attr:`preview`, the sea's peak
        encounter frequency and whether the sea is irregular (built once)."""
        from finroll.controllers.base import ControlProblem  # casadi: imported on demand

        return ControlProblem(
            self.params,
            Ts=self.Ts,
            preview=self.preview,
            sea_frequency=peak_encounter_frequency(self.sea),
            irregular_sea=isinstance(self.sea, IrregularSea),
        )

    def wave_moment(self, t: ArrayLike) -> np.ndarray:
        """Truth wave roll moment [N m] at times ``t`` [s] (zeros without waves)."""
        return WavePreview(self.sea, self.truth, self.Ts).at(np.asarray(t, dtype=float))

    def measurement_noise(self) -> np.ndarray:
        """Noise added to the measured state at each step, shape (n_steps, 3).

        Seeded Gaussian on phi [rad] and p [rad/s] (``noise.roll_std``, ``noise.rate_std``,
        ``noise.noise_seed``), none on alpha_m; zeros without noise.
        """
        out = np.zeros((self.n_steps, 3))
        std = (self.noise.roll_std, self.noise.rate_std)
        if any(std):
            rng = np.random.default_rng(self.noise.noise_seed)
            out[:, :2] = rng.standard_normal((self.n_steps, 2)) * std
        return out
