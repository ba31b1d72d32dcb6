"""A scenario resolved: everything a closed-loop run reads, built once.

:meth:`Scenario.resolve <finroll.scenario.scenario.Scenario.resolve>` turns the file's view (a
preset name, relative truth changes, a sea described by its keys, the tables of the sensors,
the estimator and the controller's access) into what a run needs: the controller's model and
the truth plant (:class:`~finroll.plant.params.ShipParams`), the sea
(:class:`~finroll.plant.sea.Sea`), the initial state, the measurement (sensors or the older
``[noise]``: white noise per channel, the fin channel, the delay, the seeded noise), the
estimator and its checked options, the command delay, the sampling, and the controller's
:class:`~finroll.controllers.base.ControlProblem` with the wave preview when the scenario
grants it and the scenario's default weight set. The harness, the truth loop, the estimators,
the comparison runner and the Gymnasium environment read these parts here and never the raw
scenario (``tests/test_architecture.py`` checks it); the raw scenario stays reachable as
:attr:`ResolvedScenario.scenario` for reports and provenance.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from finroll.plant.params import ShipParams
from finroll.plant.sea import Sea, WavePreview, peak_encounter_frequency

if TYPE_CHECKING:
    from finroll.controllers.base import ControlProblem
    from finroll.estimation.registry import EstimatorChoice
    from finroll.scenario.scenario import Scenario
    from finroll.scenario.sensing import SensorSpec

__all__ = ["ResolvedScenario"]


@dataclass(frozen=True, eq=False)
class ResolvedScenario:
    """Everything a run of ``scenario`` reads (made by :meth:`Scenario.resolve`).

    Attributes
    ----------
    scenario : Scenario
        The scenario it was resolved from: for reports and provenance only.
    params : ShipParams
        The controller's model: preset, overrides and speed (SI).
    truth : ShipParams
        The truth plant: ``params`` with the scenario's ``[truth]`` changes.
    sea : Sea or None
        The waves, built for the truth's speed; None in calm water.
    x0 : ndarray, shape (3,)
        True initial state ``[phi, p, alpha_m]`` [rad, rad/s, rad] (read-only).
    name, description : str
        The scenario's name and one-line description.
    Ts, duration, transient : float
        Sample time [s] (the one every controller of a run must use), run length [s] and the
        start [s] of the "after transient" window of the metrics.
    plant_preset : str
        The preset name of the controller's model (``[plant] preset``).
    sea_seed : int
        The ``[sea] seed`` (the synthesis seed of an irregular sea; 0 otherwise).
    sensors : SensorSpec or None
        The measurement model of ``[sensors]``; None: the true state plus the ``[noise]``.
    estimator : EstimatorChoice
        The estimator of ``[estimator]`` and its checked options.
    command_delay : {"none", "one-sample", "measured"}
        When a command reaches the fin (``[controller] command_delay``).
    preview_granted : bool
        Whether the controllers may read the truth waves ahead (``[controller] preview``).
    default_weights : {"paper", "bryson"} or None
        The weight set of an optimal controller whose ``weights`` option is not given
        (``[controller] weights``; None: ``"bryson"``), handed over in :attr:`problem`.
    noise_std : (float, float)
        The older ``[noise]``'s standard deviations of roll [rad] and rate [rad/s].
    noise_seed : int
        Seed of that noise.
    """

    scenario: Scenario
    params: ShipParams
    truth: ShipParams
    sea: Sea | None
    x0: np.ndarray
    sensors: SensorSpec | None
    estimator: EstimatorChoice
    name: str
    Ts: float
    duration: float
    transient: float
    description: str = ""
    plant_preset: str = ""
    sea_seed: int = 0
    command_delay: str = "none"
    preview_granted: bool = False
    default_weights: str | None = None
    noise_std: tuple[float, float] = (0.0, 0.0)
    noise_seed: int = 0
    #: The plant family (:data:`finroll.controllers.registry.PLANTS`): the 1-DOF roll plant
    #: (:class:`finroll.scenario.ship.ShipResolvedScenario`: the container ship).
    family: ClassVar[str] = "roll"
    #: The controller of the reference run of a comparison (the roll reductions' base).
    reference: ClassVar[str] = "passive"

    def __post_init__(self) -> None:
        self.x0.flags.writeable = False

    @property
    def n_steps(self) -> int:
        """Number of controller samples, ``duration / Ts``."""
        return round(self.duration / self.Ts)

    @property
    def measurement_std(self) -> tuple[float, float, float]:
        """White noise of the roll, rate and fin channels [rad, rad/s, rad]: the
        ``[sensors]``', else the ``[noise]``'s (no fin noise)."""
        if self.sensors is not None:
            return self.sensors.white_std
        return (*self.noise_std, 0.0)

    @property
    def fin_measured(self) -> bool:
        """Whether the fin angle is a measurement (always, without ``[sensors]``)."""
        return self.sensors is None or self.sensors.fin_measured

    @property
    def measurement_delay(self) -> int:
        """Samples by which every channel is measured late (0 without ``[sensors]``)."""
        return 0 if self.sensors is None else self.sensors.delay_samples

    @property
    def sensors_read(self) -> bool:
        """False when the scenario has ``[sensors]`` but its estimator reads the true state
        (``ideal``, the perfect-information yardstick): the measurement is recorded in
        ``SimResult.y`` and changes nothing (:meth:`notes` says so)."""
        return self.sensors is None or self.estimator.name != "ideal"

    def notes(self) -> list[str]:
        """What a user should know about how this scenario is run, one line each."""
        if self.sensors_read:
            return []
        return [
            "estimator 'ideal' reads the true state: the [sensors] measurement is recorded "
            "but not used (--estimator kalman or ekf uses it)"
        ]

    @cached_property
    def preview(self) -> WavePreview | None:
        """The truth waves ahead, when ``controller.preview`` is granted; else None."""
        if not self.preview_granted:
            return None
        return WavePreview(self.sea, self.truth, self.Ts)

    @cached_property
    def problem(self) -> ControlProblem:
        """What the controller may know: its model, ``Ts``, :attr:`preview`, the sea's peak
        encounter frequency, whether the sea is irregular and the default weight set (built
        once)."""
        from finroll.controllers.base import ControlProblem  # casadi: imported on demand

        omega = peak_encounter_frequency(self.sea)
        return ControlProblem(
            self.params,
            Ts=self.Ts,
            preview=self.preview,
            sea_frequency=omega,
            irregular_sea=self.sea is not None and not self.sea.regular,
            default_weights=self.default_weights,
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
        std = self.noise_std
        if any(std):
            rng = np.random.default_rng(self.noise_seed)
            out[:, :2] = rng.standard_normal((self.n_steps, 2)) * std
        return out

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a TOML-shaped dict in file units: the provenance of a run."""
        return self.scenario.to_dict()

    def replace(self, **changes: Any) -> ResolvedScenario:
        """The scenario with ``changes`` (:meth:`Scenario.replace`), resolved again."""
        return self.scenario.replace(**changes).resolve()
