"""Where an output came from: the finroll version, the command, the seeds, each controller.

Every file finroll writes about runs carries :func:`provenance` (``results.json``, the run
JSON, ``tune.json``, the at-sea tables' JSON; the report's "Provenance" section; the
``finroll.provenance`` metadata of ``timeseries.parquet``; the ``finroll_version`` and
``options_json`` columns of ``metrics.csv``), so a result can be traced and re-made:

- ``finroll_version`` and the Python version;
- ``command``: the ``finroll`` command line that made it (the CLI records it with
  :func:`set_command`); ``None`` when the run was made from Python;
- ``seeds``: the scenario's seeds (sea synthesis, sensor errors, measurement noise);
- ``controllers``: for each run label the *resolved* options of its controller
  (:func:`controller_options`: its options with the defaults filled in, the weights as the
  matrices used, the designed gains) and the estimator it was given.
"""

from __future__ import annotations

import math
import platform
import shlex
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "DESIGN_ATTRIBUTES",
    "command_line",
    "controller_options",
    "json_ready",
    "provenance",
    "scenario_seeds",
    "set_command",
]

_COMMAND: list[str | None] = [None]

#: Attributes a controller computes at build time that :func:`controller_options` records
#: beside its options when it has them (gains, weights as used, horizon): LQR ``K``, ``Q``,
#: ``R``; PID ``kp``, ``ki``, ``kd``; phase-lead ``lead``, ``omega``, ``k_p``, ``k_phi``;
#: the saturation ``u_max``; the LMI family's ``K_lqr``.
DESIGN_ATTRIBUTES = ("K", "Q", "R", "kp", "ki", "kd", "lead", "omega", "k_p", "k_phi", "u_max")
_MPC_ATTRIBUTES = ("N", "Q", "R", "P", "K")


def set_command(argv: Sequence[str] | None) -> None:
    """Record the ``finroll`` command line (its arguments after ``finroll``; None: clear)."""
    _COMMAND[0] = None if argv is None else shlex.join(["finroll", *argv])


def command_line() -> str | None:
    """The recorded command line, or None (a run made from Python)."""
    return _COMMAND[0]


def json_ready(value: Any) -> Any:
    """``value`` as strict-JSON-ready data: arrays as nested lists, numpy scalars as Python
    numbers, NaN and infinities as None, mappings and sequences recursively, anything else
    (a callable, an object) as its ``repr``."""
    import numpy as np

    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, complex):
        return [json_ready(value.real), json_ready(value.imag)]
    return repr(value)


def controller_options(controller: Any) -> dict[str, Any]:
    """The resolved options of a built controller, JSON-ready.

    A controller's own ``resolved_options()`` when it has one; else its ``options``
    (:class:`~finroll.controllers.options.Options`, every default filled in) and, under
    ``"design"``, what it computed from them (:data:`DESIGN_ATTRIBUTES`, and an MPC's
    horizon, weights, terminal weight and tail gain). Always ``"class"``
    (``module:Class``).
    """
    cls = type(controller)
    out: dict[str, Any] = {"class": f"{cls.__module__}:{cls.__qualname__}"}
    own = getattr(controller, "resolved_options", None)
    if callable(own):
        out["options"] = json_ready(own())
        return out
    options = getattr(controller, "options", None)
    to_dict = getattr(options, "to_dict", None)
    out["options"] = json_ready(to_dict()) if callable(to_dict) else {}
    design = {a: getattr(controller, a) for a in DESIGN_ATTRIBUTES if hasattr(controller, a)}
    if hasattr(controller, "K_lqr"):
        design["K_lqr"] = controller.K_lqr
    mpc = getattr(controller, "mpc", None)
    if mpc is not None:
        design.update({f"mpc_{a}": getattr(mpc, a) for a in _MPC_ATTRIBUTES if hasattr(mpc, a)})
    if design:
        out["design"] = json_ready(design)
    return out


def scenario_seeds(scenario: Any) -> dict[str, int | None]:
    """The seeds of a :class:`~finroll.scenario.Scenario`: ``sea`` (synthesis of an
    irregular sea; None for a regular wave or calm water), ``sensors`` and ``noise`` (None
    without those sections)."""
    sea = getattr(scenario, "sea", None)
    sensors = getattr(scenario, "sensors", None)
    noise = getattr(scenario, "noise", None)
    return {
        "sea": getattr(sea, "seed", None) if getattr(sea, "type", None) == "spectrum" else None,
        "sensors": getattr(sensors, "sensor_seed", None) if sensors is not None else None,
        "noise": getattr(noise, "noise_seed", None) if noise is not None else None,
    }


def provenance(
    scenario: Any | None = None,
    controllers: Mapping[str, Mapping[str, Any]] | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """The provenance record of an output (module docstring); ``extra`` entries are added
    as given (JSON-ready)."""
    from finroll import __version__

    out: dict[str, Any] = {
        "finroll_version": __version__,
        "python": platform.python_version(),
        "command": command_line(),
    }
    if isinstance(scenario, str):
        out["scenario"] = scenario
    elif scenario is not None:
        out["scenario"] = getattr(scenario, "name", str(scenario))
        out["seeds"] = scenario_seeds(scenario)
    if controllers is not None:
        out["controllers"] = json_ready(dict(controllers))
    out.update(json_ready(extra))
    return out
