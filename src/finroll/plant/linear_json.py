"""The JSON form of a :class:`~finroll.plant.linearize.LinearModel`, read back and checked whole.

What :meth:`~finroll.plant.linearize.LinearModel.to_dict` writes (``finroll linearize --json``) is
read back by :func:`linear_model_fields` into the model's fields, and nothing else is accepted:
every key known, ``Ts_s`` null (continuous) or a finite sample time > 0 agreeing with ``discrete``,
each matrix a nested list of finite numbers (``true`` is not a number) of the shape that the
operating point and the signal names give, the names distinct strings, ``preset`` a finroll preset
or ``"custom"``. Each failure is a one-line :class:`~finroll.errors.FinrollError` naming the key.
The derived entries (poles, natural frequency, damping) are recomputed from the matrices, not read.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from finroll.errors import FinrollError
from finroll.plant.model import DISTURBANCE_NAMES, INPUT_NAMES, STATE_NAMES

__all__ = ["NAME_KEYS", "OUTPUT_NAMES", "linear_model_fields", "read_linear_model_json"]

OUTPUT_NAMES = ("phi", "p", "alpha_m", "alpha_e")

#: LinearModel attribute -> its key in the JSON, and the default names
NAME_KEYS = {
    "state_names": ("states", STATE_NAMES),
    "input_names": ("inputs", INPUT_NAMES),
    "disturbance_names": ("disturbances", DISTURBANCE_NAMES),
    "output_names": ("outputs", OUTPUT_NAMES),
}
#: Keys written by ``to_dict`` that are derived from the matrices (ignored when read).
_DERIVED = {
    "poles",
    "roll_natural_frequency_rad_s",
    "roll_natural_period_s",
    "roll_damping_ratio",
}
_KNOWN = {
    "preset",
    "discrete",
    "Ts_s",
    "A",
    "B",
    "E",
    "C",
    "D",
    "operating_point",
    "restoring_stiffness_N_m_rad",
    "wave_moment_per_slope_N_m_rad",
    *(key for key, _ in NAME_KEYS.values()),
    *_DERIVED,
}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _array(value: Any, ndim: int, where: str) -> np.ndarray:
    """A nested list of finite numbers of exactly ``ndim`` levels, as a float array."""

    def check(v: Any, depth: int) -> None:
        if depth == ndim:
            if not (_is_number(v) and math.isfinite(v)):
                raise FinrollError(
                    f"linear model: '{where}' holds {v!r:.30}: expected a {ndim}-D array of "
                    "finite numbers (true and false are not numbers)"
                )
            return
        if not isinstance(v, list):
            raise FinrollError(f"linear model: '{where}' must be a {ndim}-D array of numbers")
        for item in v:
            check(item, depth + 1)

    check(value, 0)
    try:
        out = np.array(value, dtype=float)
    except ValueError:  # rows of different lengths
        raise FinrollError(f"linear model: '{where}' has rows of different lengths") from None
    if out.ndim != ndim:
        raise FinrollError(f"linear model: '{where}' must be a {ndim}-D array of numbers")
    return out


def _stiffness(data: dict[str, Any], key: str) -> float | None:
    """``data[key]``: a positive finite number [N m/rad], or None when absent or null."""
    value = data.get(key)
    if value is None:
        return None
    if not _is_number(value) or not 0 < value < math.inf:
        raise FinrollError(
            f"linear model: '{key}' = {value!r:.30} must be a positive number or null"
        )
    return float(value)


def _sample_time(data: dict[str, Any]) -> float | None:
    Ts = data.get("Ts_s")
    if Ts is not None and not (_is_number(Ts) and math.isfinite(Ts) and Ts > 0):
        raise FinrollError(
            f"linear model: 'Ts_s' = {Ts!r:.30} must be a sample time > 0 [s] (finite), or null "
            "for the continuous model"
        )
    discrete = data.get("discrete", Ts is not None)
    if not isinstance(discrete, bool):
        raise FinrollError(f"linear model: 'discrete' = {discrete!r:.30} must be true or false")
    if discrete != (Ts is not None):
        raise FinrollError("linear model: 'discrete' and 'Ts_s' disagree")
    return None if Ts is None else float(Ts)


def _names(data: dict[str, Any], attr: str, size: int) -> tuple[str, ...]:
    key, default = NAME_KEYS[attr]
    names = data.get(key, list(default))
    ok = isinstance(names, list) and all(isinstance(n, str) and n for n in names)
    if not ok or len(set(names)) != len(names):
        raise FinrollError(f"linear model: '{key}' must be a list of distinct names")
    if len(names) != size:
        raise FinrollError(
            f"linear model: '{key}' has {len(names)} names for {size} signals (the matrices')"
        )
    return tuple(names)


def _preset(data: dict[str, Any]) -> str:
    import finroll.plant.fin_presets  # noqa: F401  (registers the fin-scaled presets)
    from finroll.plant.params import PRESETS

    name = data.get("preset", "custom")
    if name != "custom" and (not isinstance(name, str) or name not in PRESETS):
        known = ", ".join(sorted(PRESETS))
        raise FinrollError(
            f"linear model: 'preset' = {name!r:.40} is not a finroll preset (known: {known}, "
            "or 'custom')"
        )
    return str(name)


def linear_model_fields(data: Any) -> dict[str, Any]:
    """The :class:`~finroll.plant.linearize.LinearModel` fields of its JSON object, checked.

    Raises
    ------
    FinrollError
        One line naming the key that is missing, unknown, of the wrong type, shape or range.
    """
    if not isinstance(data, dict):
        raise FinrollError(f"linear model: expected a JSON object, got {type(data).__name__}")
    unknown = sorted(str(k) for k in set(data) - _KNOWN)
    if unknown:
        raise FinrollError(f"linear model: unknown key {unknown[0]!r:.40}; known: {sorted(_KNOWN)}")
    for key in ("A", "B", "E", "C", "D", "operating_point"):
        if key not in data:
            raise FinrollError(f"linear model: '{key}' is missing")
    point = data["operating_point"]
    if not isinstance(point, dict) or set(point) != {"x", "u", "d"}:
        raise FinrollError("linear model: 'operating_point' must be an object of x, u, d")
    op = {k: _array(point[k], 1, f"operating_point.{k}") for k in ("x", "u", "d")}
    mats = {k: _array(data[k], 2, k) for k in ("A", "B", "E", "C", "D")}
    nx, nu, nd, ny = len(op["x"]), len(op["u"]), len(op["d"]), mats["C"].shape[0]
    shapes = {"A": (nx, nx), "B": (nx, nu), "E": (nx, nd), "C": (ny, nx), "D": (ny, nu)}
    for key, shape in shapes.items():
        if mats[key].shape != shape:
            raise FinrollError(f"linear model: {key} has shape {mats[key].shape}, expected {shape}")
    sizes = {"state_names": nx, "input_names": nu, "disturbance_names": nd, "output_names": ny}
    return {
        **mats,
        "Ts": _sample_time(data),
        "x_op": op["x"],
        "u_op": op["u"],
        "d_op": op["d"],
        **{attr: _names(data, attr, n) for attr, n in sizes.items()},
        "params_name": _preset(data),
        "restoring_stiffness": _stiffness(data, "restoring_stiffness_N_m_rad"),
        "wave_moment_per_slope": _stiffness(data, "wave_moment_per_slope_N_m_rad"),
    }


def read_linear_model_json(source: Any) -> Any:
    """The JSON value of ``source``: JSON text (a ``str`` starting with ``{`` or ``[``), or
    the path of a JSON file read as data (:mod:`finroll.inputs`)."""
    from finroll.inputs import MAX_INPUT_BYTES, load_json_input, parse_json_text

    if isinstance(source, str) and source.lstrip()[:1] in ("{", "["):
        if len(source) > MAX_INPUT_BYTES:
            raise FinrollError(f"linear model: JSON text over {MAX_INPUT_BYTES:,} characters")
        return parse_json_text(source, "linear model")
    if not isinstance(source, str | os.PathLike):
        raise FinrollError(
            f"linear model: expected JSON text or a file path, got {type(source).__name__}"
        )
    return load_json_input(source, "linear model")
