"""Exceptions raised by finroll.

Every input error is a :class:`FinrollError`, a subclass of :class:`ValueError`, so callers that
already catch ``ValueError`` keep working. Solver failures are not exceptions: controllers report
them as a :class:`~finroll.controllers.base.Status` and go on.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "FinrollError",
    "ParameterError",
    "ScenarioError",
    "UnknownNameError",
]


class FinrollError(ValueError):
    """Base class of every finroll input error."""


class ParameterError(FinrollError):
    """A physical or design parameter is outside its allowed range.

    Parameters
    ----------
    field : str
        Name of the offending field, as the user wrote it.
    value : object
        The rejected value.
    allowed : str
        Human-readable description of the allowed range, e.g. ``"> 0"``.
    unit : str, optional
        Unit of the field, shown next to the value.
    """

    def __init__(self, field: str, value: object, allowed: str, unit: str = "") -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        shown = f"{value!r} {unit}".rstrip()
        super().__init__(f"{field} = {shown} is not allowed: must be {allowed}")


class ScenarioError(FinrollError):
    """A scenario file or dictionary is malformed (unknown key, wrong type, bad value)."""


class UnknownNameError(FinrollError, KeyError):
    """A name (controller, preset, scenario, sea state) is not registered.

    The message lists the closest known names ("did you mean").
    """

    def __init__(self, kind: str, name: str, known: Iterable[str]) -> None:
        known = sorted(known)
        close = difflib.get_close_matches(name, known, n=3, cutoff=0.5)
        hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        self.kind = kind
        self.name = name
        self.known = known
        msg = f"unknown {kind} {name!r}{hint} (known: {', '.join(known)})"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])
