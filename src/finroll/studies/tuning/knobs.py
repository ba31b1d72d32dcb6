"""One effort knob per controller: what ``finroll tune`` sweeps to trace a front.

A knob is a single number that moves a controller along its trade-off between roll and fin
effort, with everything else held at a good base:

``rho`` (lqr, mpc-qp, nmpc-ipopt, nmpc-rti, mpc-multistage, mpc-tube, rmpc-lmi,
rmpc-offline, rmpc-sat)
    The option ``rho`` on ``weights = "bryson"`` (:mod:`finroll.controllers.weights`): the
    input weight ``R = rho / alpha_sat^2`` against the roll rate weighted by its admissible
    range ``p_max = omega_n phi_max`` (``phi_max`` = 1 deg), roll angle and fin angle state
    unweighted. Smaller ``rho``, more fin.
``gain_scale`` (pid)
    The option ``gain_scale``: ``(kp, ki, kd)`` times the designed gains. Larger, more fin.
``roll_sat_deg`` (phase-lead)
    The roll at which its smooth sign saturates [deg]; smaller is closer to a relay, more fin.

The grids are half decades (a third of a decade for pid) over the range where each front
rises from almost no fin to saturation, on a regular and on an irregular sea (irregular seas
roll less, so they need more gain to reach the same fin angle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from finroll.errors import FinrollError

__all__ = ["KNOBS", "EffortKnob", "knob_for"]


def _grid(lo_exp: float, hi_exp: float, n: int) -> tuple[float, ...]:
    return tuple(float(f"{v:.3g}") for v in np.logspace(lo_exp, hi_exp, n))


@dataclass(frozen=True)
class EffortKnob:
    """The effort knob of one controller: one of its options, swept.

    Attributes
    ----------
    name : str
        The option swept (``rho``, ``gain_scale``, ``roll_sat_deg``), as it appears in a
        front's ``params`` and in ``tuned.toml``.
    regular, irregular : tuple of float
        Default grids on a regular and on an irregular sea.
    more_effort : {"smaller", "larger"}
        Which way of the knob spends more fin.
    fixed : tuple of (str, value)
        Options held at these values along the sweep (the base the knob moves on).
    """

    name: str
    regular: tuple[float, ...]
    irregular: tuple[float, ...]
    more_effort: str
    fixed: tuple[tuple[str, Any], ...] = ()

    def options(self, value: float) -> dict[str, Any]:
        """The controller's options at knob ``value``."""
        return {**dict(self.fixed), self.name: value}

    def grid(self, irregular: bool, points: int | None = None) -> tuple[float, ...]:
        """The default grid, or ``points`` of it spread evenly over its whole range."""
        full = self.irregular if irregular else self.regular
        if points is None or points >= len(full):
            return full
        idx = np.unique(np.round(np.linspace(0, len(full) - 1, points)).astype(int))
        return tuple(full[i] for i in idx)


_BRYSON = (("weights", "bryson"),)
_RHO_REGULAR = _grid(-2.0, 3.0, 11)
_RHO_IRREGULAR = _grid(-3.0, 2.5, 12)

#: The knob of every controller ``finroll tune`` can tune.
KNOBS: dict[str, EffortKnob] = {
    **{
        name: EffortKnob("rho", _RHO_REGULAR, _RHO_IRREGULAR, "smaller", _BRYSON)
        for name in ("lqr", "mpc-qp", "nmpc-ipopt", "nmpc-rti", "mpc-multistage", "mpc-tube")
    },
    **{
        name: EffortKnob("rho", _grid(-2.0, 3.0, 6), _RHO_IRREGULAR, "smaller", _BRYSON)
        for name in ("rmpc-lmi", "rmpc-offline")
    },
    # saturation-aware: its front rises, then overdrives (a relay) within the MPCs' grid
    "rmpc-sat": EffortKnob("rho", _RHO_REGULAR, _RHO_IRREGULAR, "smaller", _BRYSON),
    "pid": EffortKnob(
        "gain_scale", _grid(-2.0, 1.0, 7), _grid(math.log10(0.03), 1.0, 11), "larger"
    ),
    "phase-lead": EffortKnob("roll_sat_deg", _grid(-1.5, 2.0, 8), _grid(-1.0, 1.5, 10), "smaller"),
}


def knob_for(name: str) -> EffortKnob:
    """The knob of controller ``name``; FinrollError naming the tunable ones otherwise."""
    if name not in KNOBS:
        raise FinrollError(
            f"--controllers: {name!r} has no effort knob to tune (tunable: {', '.join(KNOBS)})"
        )
    return KNOBS[name]
