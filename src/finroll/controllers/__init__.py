"""Controllers: the common protocol, the registry and the built-in formulations."""

from finroll.controllers.base import Controller, ControlProblem, Limits, Status, StepResult
from finroll.controllers.registry import REGISTRY, available, make_controller, spec

__all__ = [
    "REGISTRY",
    "ControlProblem",
    "Controller",
    "Limits",
    "Status",
    "StepResult",
    "available",
    "make_controller",
    "spec",
]
