"""The options of each estimator: one frozen dataclass per estimator, the idiom of the
controllers' options (:mod:`finroll.fields`).

A scenario's ``[estimator]`` table is ``name`` plus the options of that estimator, checked
against its class when the scenario is read: ``ideal`` takes none (``[estimator] name =
"ideal"`` with ``order = 6`` is a one-line error naming the key), ``kalman`` takes
:class:`KalmanOptions`, ``ekf`` :class:`EKFOptions`. ``finroll estimators`` lists them. No
CasADi here: a scenario file is read without the solvers.
"""

from __future__ import annotations

from finroll import fields as fl
from finroll.errors import ParameterError
from finroll.estimation.design import WAVE_MODELS
from finroll.validate import Interval

__all__ = ["EKFOptions", "EstimatorOptions", "KalmanOptions"]


@fl.options_class
class EstimatorOptions(fl.Options):
    """Base of every estimator's options; as is, the options of an estimator that takes none
    (``ideal``)."""

    KIND = "estimator"


@fl.options_class
class KalmanOptions(EstimatorOptions):
    """Options of ``kalman``: its wave model and the white moment noise beside it."""

    wave_model: str = fl.choice(
        "auto",
        "Wave-moment model of the filter: 'auto' is the resonator on a regular wave, the "
        "fitted spectrum at sea and none in calm water (finroll.estimation.design).",
        tuple(WAVE_MODELS),
    )
    order: int = fl.integer(
        4,
        "Order of the shaping filter fitted to the sea's roll-moment spectrum (2, 4 or 6).",
        within=Interval(2, 6),
    )
    zeta: float | None = fl.real(
        None,
        "Damping ratio of the resonator; None: 0.01 on a regular wave, 0.05 at sea.",
        within=Interval(0.0, 1.0, lo_open=True),
        optional=True,
    )
    moment_noise_frac: float | None = fl.real(
        None,
        "White roll-moment noise beside the wave model, as a fraction of the sea's moment "
        "variance times Ts; None: 0.01 (1.0 without a wave model).",
        within=Interval(0.0, 100.0),
        optional=True,
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.order % 2:
            raise ParameterError("order", self.order, "2, 4 or 6")


@fl.options_class
class EKFOptions(KalmanOptions):
    """Options of ``ekf``: those of ``kalman`` and the substeps of its model."""

    substeps: int = fl.integer(
        8, "RK4 substeps of the EKF's model per sample.", within=Interval(1, 50)
    )
