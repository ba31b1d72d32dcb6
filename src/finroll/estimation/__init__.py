"""Estimators between the sensors and the controller: ``ideal``, ``kalman``, ``ekf``.

Modules:

* :mod:`~finroll.estimation.base`: the
  :class:`~finroll.estimation.base.Estimator` protocol and ``ideal``;
* :mod:`~finroll.estimation.options`: each estimator's options;
* :mod:`~finroll.estimation.wave_models`: resonator, random walk, none; exact sampling;
* :mod:`~finroll.estimation.spectral_fit`: the filter fitted to a sea's moment spectrum;
* :mod:`~finroll.estimation.design`: the wave models registered with their designs;
* :mod:`~finroll.estimation.augmented`: the plant augmented with the wave model;
* :mod:`~finroll.estimation.kalman` (``kalman``) and :mod:`~finroll.estimation.ekf` (``ekf``);
* :mod:`~finroll.estimation.registry` (names, options,
  :func:`~finroll.estimation.registry.make_estimator`) and
  :mod:`~finroll.estimation.build` (the builders).

docs/estimation.md explains the choices and the measured figures. The names below are handed
on lazily, so that reading a scenario (which checks its ``[estimator]`` options here) does not
import the controllers and CasADi.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "ESTIMATORS": "finroll.estimation.registry",
    "Estimate": "finroll.estimation.base",
    "Estimator": "finroll.estimation.base",
    "IdealEstimator": "finroll.estimation.base",
    "make_estimator": "finroll.estimation.registry",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
