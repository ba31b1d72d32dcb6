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

On the container ship (plant family ``ship4``, :mod:`finroll.controllers.ship4`):

``rho`` (rrd-lq, rrd-mpc, rrd-nmpc, rrd-nmpc-rti, rrd-rmpc-offline, rrd-fins-mpc, fins-lq)
    The option ``rho`` that multiplies the command weights (``r_rudder``, and ``r_fin`` of
    the fin controllers), every other weight at the controller's default. Smaller ``rho``,
    more rudder (more fin). The grids are the half decades over the range of the ``rho`` axis
    of ``finroll rrd-study`` (:data:`finroll.studies.rrd.GRIDS`: 0.03 .. 10 for the rudder,
    0.003 .. 10 for the fins), log-even as every tune grid: one grid for every ship sea.

Each knob names the effort its front is drawn against (:attr:`EffortKnob.effort`): the RMS
fin angle on the 1-DOF plant and for ``fins-lq`` (its rudder only keeps the heading), the RMS
rudder angle for the rudder controllers and for ``rrd-fins-mpc`` (fins and rudder in one QP:
its front is drawn against the rudder, the actuator whose roll authority is limited by the
right-half-plane zero, and every point carries its RMS fin angle beside it). The heading
autopilots (``heading-pid``, ``heading-lq``) have no roll feedback: they trade no roll for
effort, and :func:`knob_for` refuses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from finroll.errors import FinrollError

__all__ = ["EFFORT_LABELS", "KNOBS", "NO_ROLL_FEEDBACK", "EffortKnob", "knob_for", "tunable"]

#: The effort axes of the fronts, and how the reports name them.
EFFORT_LABELS = {
    "rms_fin_deg": "RMS fin angle [deg]",
    "rms_rudder_ss_deg": "RMS rudder angle [deg]",
}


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
    plant : {"roll", "ship4"}
        The plant family of the controller (:data:`finroll.controllers.registry.PLANTS`).
    effort : str
        The metric of the front's effort axis (a key of :data:`EFFORT_LABELS`).
    """

    name: str
    regular: tuple[float, ...]
    irregular: tuple[float, ...]
    more_effort: str
    fixed: tuple[tuple[str, Any], ...] = ()
    plant: str = "roll"
    effort: str = "rms_fin_deg"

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
_RUDDER = "rms_rudder_ss_deg"
_SHIP_RUDDER = _grid(-1.5, 1.0, 6)  # 0.0316 .. 10: rrd-study's rho axis, log-even
_SHIP_FINS = _grid(-2.5, 1.0, 8)  # 0.00316 .. 10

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
    **{
        name: EffortKnob("rho", _SHIP_RUDDER, _SHIP_RUDDER, "smaller", (), "ship4", _RUDDER)
        for name in (
            *("rrd-lq", "rrd-mpc", "rrd-nmpc", "rrd-nmpc-rti", "rrd-rmpc-offline"),
            "rrd-fins-mpc",
        )
    },
    "fins-lq": EffortKnob("rho", _SHIP_FINS, _SHIP_FINS, "smaller", (), "ship4", "rms_fin_deg"),
}

#: The ship's heading autopilots: no roll feedback, nothing to trade (why :func:`knob_for`
#: refuses them).
NO_ROLL_FEEDBACK = ("heading-pid", "heading-lq")


def tunable(plant: str | None = None) -> list[str]:
    """The controllers with a knob (of plant family ``plant``, or all)."""
    return [n for n, k in KNOBS.items() if plant in (None, k.plant)]


def knob_for(name: str, plant: str | None = None) -> EffortKnob:
    """The knob of controller ``name``; FinrollError naming the tunable ones otherwise.

    Parameters
    ----------
    name : str
        A registered controller.
    plant : {"roll", "ship4"}, optional
        The plant family of the scenario: a controller of the other family is refused.
    """
    if name in NO_ROLL_FEEDBACK:
        raise FinrollError(
            f"--controllers: {name!r} keeps the heading only (no roll feedback: the ship's "
            f"reference), it has no roll-effort trade-off to tune (tunable: "
            f"{', '.join(tunable('ship4'))})"
        )
    if name not in KNOBS:
        raise FinrollError(
            f"--controllers: {name!r} has no effort knob to tune (tunable: "
            f"{', '.join(tunable(plant))})"
        )
    knob = KNOBS[name]
    if plant is not None and knob.plant != plant:
        what = {"roll": "the 1-DOF roll plant", "ship4": "the container ship"}
        raise FinrollError(
            f"--controllers: {name!r} is a controller of {what[knob.plant]} but the scenario "
            f"is {what[plant]} (tunable there: {', '.join(tunable(plant))})"
        )
    return knob
