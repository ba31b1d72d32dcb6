"""The builders of the registered estimators, from a resolved scenario and their options.

Every filter is built on the controllers' model (``resolved.problem``), the scenario's
measurement as the resolved scenario describes it (white noise per channel, whether the fin is
measured, the delay: perfect sensors get a variance floor) and a wave model designed from the
sea's description (:mod:`finroll.estimation.design`), so it is identical for every seed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from finroll.estimation.augmented import AugmentedModel, build_augmented
from finroll.estimation.base import IdealEstimator
from finroll.estimation.design import design_wave_model, moment_noise_intensity
from finroll.estimation.ekf import ExtendedKalmanFilter
from finroll.estimation.kalman import KalmanFilter
from finroll.estimation.options import EKFOptions, EstimatorOptions, KalmanOptions

if TYPE_CHECKING:
    from finroll.scenario import ResolvedScenario

__all__ = [
    "augmented_model",
    "build_ekf",
    "build_ideal",
    "build_kalman",
    "build_ship_kalman",
    "ship_augmented_model",
]


def augmented_model(resolved: ResolvedScenario, options: KalmanOptions) -> AugmentedModel:
    """The augmented model of ``resolved`` with the wave model of ``options``."""
    problem = resolved.problem
    wave, variance = design_wave_model(
        options.wave_model, resolved.sea, problem.params, order=options.order, zeta=options.zeta
    )
    return build_augmented(
        problem,
        wave,
        resolved.measurement_std,
        fin_measured=resolved.fin_measured,
        moment_noise=moment_noise_intensity(options.moment_noise_frac, wave, variance, problem.Ts),
    )


def build_ideal(resolved: ResolvedScenario, options: EstimatorOptions) -> IdealEstimator:
    """``ideal``."""
    return IdealEstimator()


def build_kalman(resolved: ResolvedScenario, options: KalmanOptions) -> Any:
    """``kalman`` (on the container ship: :func:`build_ship_kalman`)."""
    if resolved.family == "ship4":
        return build_ship_kalman(resolved, options)
    return KalmanFilter(augmented_model(resolved, options), resolved.measurement_delay)


def ship_augmented_model(resolved: ResolvedScenario, options: KalmanOptions) -> Any:
    """The augmented lateral model of a container-ship scenario with the wave model of
    ``options`` (:mod:`finroll.estimation.ship_filter`)."""
    from finroll.estimation.ship_filter import MEASURED, SHIP_CHANNELS, build_ship_augmented
    from finroll.estimation.ship_waves import design_ship_wave_model

    problem: Any = resolved.problem  # a ShipControlProblem
    wave, variances = design_ship_wave_model(
        options.wave_model, resolved.sea, problem.params, order=options.order, zeta=options.zeta
    )
    sensors = resolved.sensors
    std = {name: 0.0 if sensors is None else getattr(sensors, f) for name, f in SHIP_CHANNELS}
    names = problem.lateral.state_names
    fin = sensors is None or sensors.fin_measured
    measured = {k: std[k] for k in MEASURED if k in names and (k != "alpha_m" or fin)}
    frac = options.moment_noise_frac
    if frac is None:
        frac = 1.0 if wave.nw == 0 else 0.01
    return build_ship_augmented(problem, wave, measured, frac * variances * problem.Ts)


def build_ship_kalman(resolved: ResolvedScenario, options: KalmanOptions) -> Any:
    """``kalman`` on the container ship."""
    from finroll.estimation.ship_filter import ShipKalmanFilter

    model = ship_augmented_model(resolved, options)
    return ShipKalmanFilter(model, resolved.problem, resolved.measurement_delay)


def build_ekf(resolved: ResolvedScenario, options: EKFOptions) -> ExtendedKalmanFilter:
    """``ekf``."""
    model = augmented_model(resolved, options)
    return ExtendedKalmanFilter(
        model, resolved.problem.model, resolved.measurement_delay, substeps=options.substeps
    )
