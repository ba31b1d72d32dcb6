"""The sections of what a controller sees: ``[sensors]`` and ``[estimator]``, SI inside.

``[sensors]`` describes the measurement a fin stabiliser really has: a roll angle (MRU/IMU or
inclinometer), a roll rate (gyro) and the fin angle transmitter, each with white noise, a
bias (constant plus random walk) and a first-order bandwidth, and a measurement delay in
samples. A scenario without the table measures perfectly (the paper's scenarios); a table,
even empty, starts from the MRU-grade defaults of docs/scenarios.md. ``[estimator]`` says
which estimator turns the measurements into the state (and the wave moment) the controller
is given: ``ideal`` (the default: the true state, so the sensors are recorded but not read),
``kalman``, ``ekf`` (:mod:`finroll.estimation`), and that estimator's options (its wave model:
the wave models are registered with their designs in :mod:`finroll.estimation.design`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from finroll import fields as fl
from finroll.errors import ParameterError, ScenarioError, UnknownNameError
from finroll.scenario.schema import validate_section
from finroll.validate import Interval

if TYPE_CHECKING:
    from finroll.estimation.registry import EstimatorChoice

__all__ = ["EstimatorSpec", "SensorSpec"]

_NOISE, _BIAS, _WALK = Interval(0.0, 5.0), Interval(-5.0, 5.0), Interval(0.0, 10.0)
_BANDWIDTH = Interval(0.0, 1000.0, lo_open=True)


@dataclass(frozen=True)
class SensorSpec:
    """``[sensors]``: the measured roll, roll rate and fin angle, SI.

    Defaults (an MRU-grade set at Ts = 0.5 s; sources in docs/scenarios.md): roll noise
    0.05 deg, rate noise 0.02 deg/s, fin angle measured with 0.1 deg noise, no bias, no
    bandwidth limit, no delay.

    Attributes
    ----------
    roll_noise_std, rate_noise_std, fin_noise_std : float
        White noise per sample [rad, rad/s, rad].
    roll_bias, rate_bias : float
        Constant biases [rad, rad/s].
    roll_bias_walk, rate_bias_walk : float
        Random-walk intensities of the biases [rad/sqrt(s), rad/s/sqrt(s)] (file: per
        sqrt(h) in degrees).
    roll_bandwidth, rate_bandwidth : float or None
        First-order -3 dB bandwidth [Hz]; None: no filter.
    fin_measured : bool
        False: the fin angle channel is absent and the estimator must infer alpha_m.
    yaw_rate_noise_std, heading_noise_std, rudder_noise_std : float
        White noise of the container ship's yaw rate gyro, gyrocompass and rudder angle
        transmitter [rad/s, rad, rad] (file keys ``yaw_rate_noise_std_deg_s``,
        ``heading_noise_std_deg``, ``rudder_noise_std_deg``; defaults 0.02 deg/s, 0.1 deg,
        0.1 deg); channels of the ship only, refused on the 1-DOF plant when set.
    delay_samples : int
        Every channel is measured this many samples late.
    sensor_seed : int
        Seed of the sensor errors (file key ``seed``); drawn for the whole run before it
        starts, so every controller of one comparison sees the same errors.
    """

    roll_noise_std: float = fl.real(
        math.radians(0.05),
        "White roll noise.",
        unit="deg",
        within=_NOISE,
        key="roll_noise_std_deg",
    )
    roll_bias: float = fl.real(
        0.0, "Constant roll bias.", unit="deg", within=_BIAS, key="roll_bias_deg"
    )
    roll_bias_walk: float = fl.real(
        0.0,
        "Roll bias random walk.",
        unit="deg/sqrt(h)",
        within=_WALK,
        key="roll_bias_walk_deg_per_sqrt_h",
    )
    roll_bandwidth: float | None = fl.real(
        None,
        "First-order roll bandwidth; none: no filter.",
        unit="Hz",
        within=_BANDWIDTH,
        optional=True,
        key="roll_bandwidth_hz",
    )
    rate_noise_std: float = fl.real(
        math.radians(0.02),
        "White rate noise.",
        unit="deg/s",
        within=_NOISE,
        key="rate_noise_std_deg_s",
    )
    rate_bias: float = fl.real(
        0.0, "Constant rate bias.", unit="deg/s", within=_BIAS, key="rate_bias_deg_s"
    )
    rate_bias_walk: float = fl.real(
        0.0,
        "Rate bias random walk.",
        unit="deg/s/sqrt(h)",
        within=_WALK,
        key="rate_bias_walk_deg_s_per_sqrt_h",
    )
    rate_bandwidth: float | None = fl.real(
        None,
        "First-order rate bandwidth; none: no filter.",
        unit="Hz",
        within=_BANDWIDTH,
        optional=True,
        key="rate_bandwidth_hz",
    )
    fin_measured: bool = fl.flag(True, "The fin angle is measured.", key="fin_measured")
    fin_noise_std: float = fl.real(
        math.radians(0.1),
        "White fin angle noise.",
        unit="deg",
        within=_NOISE,
        key="fin_noise_std_deg",
    )
    yaw_rate_noise_std: float = fl.real(
        math.radians(0.02),
        "White yaw rate noise (container ship: the IMU's yaw gyro).",
        unit="deg/s",
        within=_NOISE,
        key="yaw_rate_noise_std_deg_s",
        emit_default=False,
    )
    heading_noise_std: float = fl.real(
        math.radians(0.1),
        "White heading noise (container ship: the gyrocompass).",
        unit="deg",
        within=_NOISE,
        key="heading_noise_std_deg",
        emit_default=False,
    )
    rudder_noise_std: float = fl.real(
        math.radians(0.1),
        "White rudder angle noise (container ship: the rudder angle transmitter).",
        unit="deg",
        within=_NOISE,
        key="rudder_noise_std_deg",
        emit_default=False,
    )
    delay_samples: int = fl.integer(
        0,
        "Measurement delay of every channel.",
        unit="samples",
        within=Interval(0, 20),
        key="delay_samples",
    )
    sensor_seed: int = fl.integer(0, "Seed of the sensor errors.", within=Interval(0), key="seed")

    def __post_init__(self) -> None:
        validate_section(self, "sensors")

    #: The fields of the container ship's channels (not on the 1-DOF plant).
    SHIP_ONLY = ("yaw_rate_noise_std", "heading_noise_std", "rudder_noise_std")

    @property
    def white_std(self) -> tuple[float, float, float]:
        """Standard deviations of the white noise of roll, rate and fin [rad, rad/s, rad]."""
        return (self.roll_noise_std, self.rate_noise_std, self.fin_noise_std)


@dataclass(frozen=True)
class EstimatorSpec:
    """``[estimator]``: which estimator the controllers are given, and its options.

    Attributes
    ----------
    estimator_name : str
        Registered estimator name (file key ``name``; ``finroll estimators`` lists them).
    options : tuple of (str, value)
        The other keys of the table: options of that estimator
        (:mod:`finroll.estimation.options`; ``ideal`` takes none), as written, sorted by
        name, those at their default left out (a mapping is accepted and normalised).
        Checked against the estimator's options class here: an unknown option, a value out
        of range, or an option of an estimator that takes none is a one-line
        :class:`~finroll.errors.ScenarioError` naming ``estimator.KEY``.
    """

    estimator_name: str = fl.text(
        "ideal", "Registered estimator (finroll estimators).", key="name", emit_default=False
    )
    options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        validate_section(self, "estimator")
        items = dict(self.options)
        choice = _checked_choice(self.estimator_name, items)
        defaults = type(choice.options)().to_dict()  # an option at its default is no change
        given = sorted((k, v) for k, v in items.items() if v != defaults[k])
        object.__setattr__(self, "options", tuple(given))
        object.__setattr__(self, "_choice", choice)

    @property
    def choice(self) -> EstimatorChoice:
        """The estimator and its checked options (defaults filled in)."""
        choice: EstimatorChoice = self.__dict__["_choice"]
        return choice

    def emitted(self) -> dict[str, Any]:
        """The options as written (``to_dict``): those that differ from the defaults."""
        return dict(self.options)

    def with_name(self, name: str) -> EstimatorSpec:
        """The table for estimator ``name`` (``--estimator NAME``): the options of this table
        that ``name`` takes are kept, the others dropped (they were written for another
        estimator)."""
        from finroll.estimation.registry import options_class_of

        known = options_class_of(name).names()
        return EstimatorSpec(name, tuple((k, v) for k, v in self.options if k in known))


def _checked_choice(name: str, options: dict[str, Any]) -> EstimatorChoice:
    """The estimator's checked options, or a ScenarioError naming ``estimator.KEY``."""
    from finroll.estimation.registry import estimator_choice

    try:
        return estimator_choice(name, options)
    except UnknownNameError as exc:
        where = "name" if exc.kind == "estimator" else exc.name
        raise ScenarioError(f"estimator.{where}: {exc}") from None
    except ParameterError as exc:
        raise ScenarioError(f"estimator.{exc}") from None
