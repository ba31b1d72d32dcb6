"""The schema of file keys behind the scenario dataclasses: key, unit, kind and range.

Each scenario field is made by a helper of :mod:`finroll.fields` (the idiom of controller and
estimator options too) with its file ``key``, file ``unit``, type and allowed range (an
:class:`~finroll.validate.Interval` in the file unit) in its metadata;
:func:`validate_section` checks a section against it and names the key path in every error,
and :func:`si_value` / :func:`file_value` convert between file units (deg, kn) and SI.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from finroll.errors import ScenarioError
from finroll.units import from_deg, kn_to_ms, ms_to_kn, to_deg

__all__ = [
    "CONVERTED_UNITS",
    "FILE_OF",
    "SI_OF",
    "check_type",
    "file_value",
    "key_path",
    "keyed_fields",
    "si_value",
    "validate_section",
]

#: A random walk's intensity per square root of an hour in degrees -> per sqrt(s) in radians.
_PER_SQRT_H = 1.0 / 60.0
_Convert = Callable[[float], float]
SI_OF: dict[str, _Convert] = {
    "": float,
    "deg": from_deg,
    "deg/s": from_deg,
    "kn": kn_to_ms,
    "deg/sqrt(h)": lambda v: from_deg(v) * _PER_SQRT_H,
    "deg/s/sqrt(h)": lambda v: from_deg(v) * _PER_SQRT_H,
}
FILE_OF: dict[str, _Convert] = {
    "": float,
    "deg": to_deg,
    "deg/s": to_deg,
    "kn": ms_to_kn,
    "deg/sqrt(h)": lambda v: to_deg(v) / _PER_SQRT_H,
    "deg/s/sqrt(h)": lambda v: to_deg(v) / _PER_SQRT_H,
}
#: The file units that differ from SI (every other unit is SI already: no conversion).
CONVERTED_UNITS = frozenset(SI_OF) - {""}
_WANT = {float: "a finite number", int: "an integer", bool: "true or false", str: "a string"}


def si_value(unit: str, value: float) -> float:
    """A file value in ``unit`` as SI (deg -> rad, kn -> m/s; an SI unit unchanged)."""
    return SI_OF.get(unit, float)(value)


def file_value(unit: str, value: float) -> float:
    """An SI value in the file ``unit`` (the inverse of :func:`si_value`)."""
    return FILE_OF.get(unit, float)(value)


def keyed_fields(obj_or_cls: Any) -> list[dataclasses.Field]:
    """The fields of a section that are file keys (metadata ``key`` set)."""
    return [f for f in dataclasses.fields(obj_or_cls) if f.metadata.get("key")]


def key_path(section: str, key: str) -> str:
    return f"{section}.{key}" if section else key


def check_type(path: str, value: Any, kind: type) -> Any:
    """Return ``value`` as ``kind`` or raise ScenarioError (a bool is not a number)."""
    number = isinstance(value, int | float | np.integer | np.floating)
    if isinstance(value, bool | np.bool_):
        if kind is bool:
            return bool(value)
    elif kind is float and number and math.isfinite(value):
        return float(value)
    elif kind is int and isinstance(value, int | np.integer):
        return int(value)
    elif kind is str and isinstance(value, str):
        return value
    raise ScenarioError(f"{path}: expected {_WANT[kind]}, got {type(value).__name__} {value!r}")


def validate_section(obj: Any, section: str) -> None:
    """Type and range checks of every keyed field of a section (ranges in file units)."""
    for f in keyed_fields(obj):
        m, value = f.metadata, getattr(obj, f.name)
        where = key_path(section, m["key"])
        if value is None:
            if f.default is not None:
                raise ScenarioError(f"{where}: a value is required")
            continue
        value = check_type(where, value, m["kind"])
        object.__setattr__(obj, f.name, value)
        if m["choices"] is not None and value not in m["choices"]:
            allowed = ", ".join(repr(c) for c in m["choices"])
            raise ScenarioError(f"{where} = {value!r} is not allowed: must be one of {allowed}")
        within = m["within"]
        if m["kind"] in (float, int) and within is not None:
            shown = file_value(m["unit"], value) if m["kind"] is float else value
            tol = 1e-12 * max(1.0, abs(shown))  # a unit conversion may add an ulp
            ok_lo = shown > within.lo if within.lo_open else shown >= within.lo - tol
            ok_hi = shown < within.hi if within.hi_open else shown <= within.hi + tol
            if not (ok_lo and ok_hi):
                raise ScenarioError(
                    f"{where} = {shown!r} is out of range: must be in {within.bracket()}"
                )
