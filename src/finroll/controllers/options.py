"""Typed controller options: one frozen dataclass per controller, one field per option.

A controller declares its options as a subclass of :class:`Options` decorated with
:func:`options_class`; every field is made by one of the helpers of :mod:`finroll.fields`
(re-exported here, the idiom scenario sections and estimator options use too), which keep the
option's documentation (doc, unit, allowed range) in the field's metadata and check the value
through :mod:`finroll.validate` when the options are built::

    @options_class
    class PIDOptions(Options):
        kp: float | None = opt.real(None, "Roll angle gain; None: designed.", unit="rad/rad",
                                    within=NON_NEGATIVE, optional=True)

``PIDOptions.parse("pid", {"kp": 1.0})`` rejects unknown names with a "did you mean"
(:class:`~finroll.errors.UnknownNameError`) and bad values with a
:class:`~finroll.errors.ParameterError`; :meth:`Options.describe` lists the options for
``finroll controllers NAME``. Options are read once, when the controller is built: a step
never looks at them.

The option groups several controllers share are declared once: :class:`WaveSourceOptions`
(``preview``, ``wave_estimate`` and the check that only one is on) here, and the weight set
(``weights``, ``rho``) as :class:`~finroll.controllers.weights.WeightOptions`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll import validate
from finroll.errors import ParameterError
from finroll.fields import (
    OptionInfo,
    Options,
    choice,
    flag,
    integer,
    option,
    options_class,
    real,
)

__all__ = [
    "OptionInfo",
    "Options",
    "WaveSourceOptions",
    "choice",
    "flag",
    "integer",
    "option",
    "options_class",
    "real",
    "weight",
]


def weight(default: np.ndarray, doc: str, *, unit: str = "") -> Any:
    """A symmetric positive semidefinite 3x3 weight (or its diagonal), stored as a matrix."""

    def check(name: str, value: Any) -> np.ndarray:
        W = validate.psd_matrix(name, value, 3, unit)
        W.flags.writeable = False
        return W

    allowed = "symmetric PSD 3x3, or its diagonal"
    return option(default, doc, unit=unit, allowed=allowed, check=check)


@options_class
class WaveSourceOptions(Options):
    """Where a controller that can use the coming wave moment takes it from (one source).

    ``preview``: the scenario's preview (``ControlProblem.preview``, granted by
    ``[controller] preview``); ``wave_estimate``: the estimator's wave model
    (:class:`~finroll.controllers.estimate.EstimatedWave`, fed by ``observe``). Both on is a
    :class:`~finroll.errors.ParameterError` when the options are built.
    """

    preview: bool = flag(
        False, "Use the wave moment preview where the scenario grants it (not with wave_estimate)."
    )
    wave_estimate: bool = flag(
        False,
        "Use the estimator's wave moment prediction (needs an estimator with a wave model, "
        "e.g. --estimator kalman); not together with preview.",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.preview and self.wave_estimate:
            raise ParameterError("wave_estimate", True, "false when preview = true (one source)")
