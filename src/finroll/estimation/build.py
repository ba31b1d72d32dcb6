"""The builders of the registered estimators, from a resolved scenario and its ``[estimator]``.

Every filter is built on the controllers' model (``resolved.problem``), the scenario's sensor
noise (perfect sensors get a variance floor) and a wave model designed from the sea's
description (:mod:`finroll.estimation.design`), so it is identical for every seed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from finroll.estimation.augmented import AugmentedModel, build_augmented
from finroll.estimation.base import IdealEstimator
from finroll.estimation.design import design_wave_model, moment_noise_intensity
from finroll.estimation.ekf import ExtendedKalmanFilter
from finroll.estimation.kalman import KalmanFilter

if TYPE_CHECKING:
    from finroll.scenario import ResolvedScenario
    from finroll.scenario.sensing import EstimatorSpec

__all__ = ["augmented_model", "build_ekf", "build_ideal", "build_kalman"]


def augmented_model(resolved: ResolvedScenario, spec: EstimatorSpec) -> AugmentedModel:
    """The augmented model of ``resolved`` with the wave model of ``spec``."""
    problem = resolved.problem
    wave, variance = design_wave_model(
        spec.wave_model,
        resolved.sea,
        problem.params,
        order=spec.wave_model_order,
        zeta=spec.wave_zeta,
    )
    sensors = resolved.scenario.sensors
    noise = resolved.scenario.noise
    std = sensors.white_std if sensors is not None else (noise.roll_std, noise.rate_std, 0.0)
    return build_augmented(
        problem,
        wave,
        std,
        fin_measured=sensors is None or sensors.fin_measured,
        moment_noise=moment_noise_intensity(spec.moment_noise_frac, wave, variance, problem.Ts),
    )


def _delay(resolved: ResolvedScenario) -> int:
    sensors = resolved.scenario.sensors
    return 0 if sensors is None else sensors.delay_samples


def build_ideal(resolved: ResolvedScenario, spec: EstimatorSpec) -> IdealEstimator:
    """``ideal``."""
    return IdealEstimator()


def build_kalman(resolved: ResolvedScenario, spec: EstimatorSpec) -> KalmanFilter:
    """``kalman``."""
    return KalmanFilter(augmented_model(resolved, spec), _delay(resolved))


def build_ekf(resolved: ResolvedScenario, spec: EstimatorSpec) -> ExtendedKalmanFilter:
    """``ekf``."""
    model = augmented_model(resolved, spec)
    return ExtendedKalmanFilter(
        model, resolved.problem.model, _delay(resolved), substeps=spec.ekf_substeps
    )
