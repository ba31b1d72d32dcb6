"""The container ship's indices of a run: heading, rudder, speed loss (beside the roll ones).

:func:`~finroll.simulation.metrics.compute_metrics` computes the roll, fin and timing indices
of every run from its roll view (a :class:`~finroll.simulation.ship_result.ShipSimResult`
holds ``[phi, p, alpha_m]`` as ``x``) and adds, for a run of the container ship, the indices
here (:func:`ship_metrics`), all plain floats with units in the names:

- ``rms_heading_error_ss_deg``, ``max_heading_error_deg``: the heading's deviation from the
  heading kept (wrapped to +-180 deg), RMS after the transient and largest over the run;
- ``rms_rudder_ss_deg``, ``max_rudder_deg``: the rudder angle ``delta``, RMS after the
  transient and largest;
- ``rms_rudder_rate_ss_deg_s``: RMS of the sample-mean rudder rates ``diff(delta) / Ts`` after
  the transient; ``max_rudder_rate_deg_s``: the truth's largest rate inside a sample;
- ``rudder_time_at_angle_limit_pct`` (steps whose rudder *command* is at the magnitude
  limit: the servo's 1-s lag keeps the angle itself just short of it after a saturated
  command) and ``rudder_time_at_rate_limit_pct`` (steps whose largest rate reaches the rate
  limit), over the run;
- ``speed_loss_pct``: ``100 (1 - mean(u) / u0)`` after the transient, ``u0`` the straight-
  running speed at the run's shaft speed (added resistance of steering and drift);
- against the reference on the same waves: ``octave_roll_reduction_pct``, the measured roll
  reduction in the octave about the truth ship's roll resonance, and
  ``octave_sensitivity_peak``, the largest measured sensitivity outside that octave where
  the sea excites roll (:func:`finroll.simulation.ship_limit.band_sensitivity`: what the
  rudder's zero and Poisson's integral are read against).

On a ship without fins every fin index of
:func:`~finroll.simulation.metrics.compute_metrics` is NaN (there is no fin), and
:func:`ship_notes` says so.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from finroll.units import to_deg

if TYPE_CHECKING:
    from finroll.simulation.result import SimResult
    from finroll.simulation.ship_result import ShipSimResult

__all__ = ["FIN_METRICS", "SHIP_METRICS", "ship_metrics", "ship_notes"]

#: The ship's own indices (module docstring).
SHIP_METRICS = (
    "rms_heading_error_ss_deg",
    "max_heading_error_deg",
    "rms_rudder_ss_deg",
    "max_rudder_deg",
    "rms_rudder_rate_ss_deg_s",
    "max_rudder_rate_deg_s",
    "rudder_time_at_angle_limit_pct",
    "rudder_time_at_rate_limit_pct",
    "speed_loss_pct",
    "octave_roll_reduction_pct",
    "octave_sensitivity_peak",
)
_OCTAVE = ("octave_roll_reduction_pct", "octave_sensitivity_peak")
_LIMITS: dict[str, tuple[float, tuple[float, float]]] = {}
#: The indices of :func:`~finroll.simulation.metrics.compute_metrics` a ship without fins
#: does not have.
FIN_METRICS = (
    "max_fin_deg",
    "rms_fin_deg",
    "max_fin_rate_deg_s",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "time_at_rate_limit_pct",
    "max_alpha_e_deg",
    "max_alpha_e_over_stall",
    "stall_fraction",
)
_AT_LIMIT = 1e-6
NO_FINS = "the ship has no fins: no fin index"


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a)))) if a.size else math.nan


def _max_abs(a: np.ndarray) -> float:
    return float(np.max(np.abs(a))) if a.size else math.nan


def _pct(mask: np.ndarray) -> float:
    return 100.0 * float(np.mean(mask)) if mask.size else math.nan


def heading_error(result: ShipSimResult) -> np.ndarray:
    """``psi - psi_ref`` wrapped to ``[-pi, pi)`` at the samples [rad]."""
    e = result.state("psi") - result.heading_ref
    return np.asarray((e + np.pi) % (2.0 * np.pi) - np.pi)


def rudder_zero_and_octave(result: ShipSimResult) -> tuple[float, tuple[float, float]]:
    """The rudder-to-roll zero [rad/s] and the octave about the roll resonance [rad/s] of the
    run's truth ship at its shaft speed (computed once per ship)."""
    from finroll.plant.son_nomoto.limit import rudder_roll_limit
    from finroll.plant.son_nomoto.linear import linearize_ship

    rpm = float(result.meta.get("rpm", 70.0))
    key = f"{result.truth!r}@{rpm!r}"
    if key not in _LIMITS:
        lim = rudder_roll_limit(linearize_ship(result.truth, rpm))  # type: ignore[arg-type]
        zero = math.nan if lim["zero_rad_s"] is None else float(lim["zero_rad_s"])
        _LIMITS[key] = zero, (float(lim["band_rad_s"][0]), float(lim["band_rad_s"][1]))
    return _LIMITS[key]


def _octave(result: ShipSimResult, reference: SimResult | None) -> dict[str, float]:
    from finroll.simulation.ship_limit import band_sensitivity

    if reference is None or not reference.ok or not result.ok:
        return dict.fromkeys(_OCTAVE, math.nan)
    zero, band = rudder_zero_and_octave(result)
    s = band_sensitivity(result, reference, zero if math.isfinite(zero) else 1.0, band)
    return {
        "octave_roll_reduction_pct": s["band_reduction_pct"],
        "octave_sensitivity_peak": s["peak_outside"],
    }


def ship_metrics(
    result: ShipSimResult, steady: np.ndarray, reference: SimResult | None = None
) -> dict[str, float]:
    """The ship's indices (module docstring); ``steady`` masks the samples after the
    transient, ``reference`` is the reference run on the same waves. The fin indices are NaN
    on a ship without fins."""
    e = heading_error(result)
    delta = result.state("delta")
    rates = np.diff(delta) / result.Ts
    steps_ss = steady[1:]  # the step ending at a steady sample
    at_angle = np.abs(result.command("rudder")) >= result.rudder_max * (1.0 - _AT_LIMIT)
    at_rate = result.rudder_rate_max >= result.rudder_rate_max_limit * (1.0 - _AT_LIMIT)
    u = result.state("u")[steady]
    out = {
        "rms_heading_error_ss_deg": to_deg(_rms(e[steady])),
        "max_heading_error_deg": to_deg(_max_abs(e)),
        "rms_rudder_ss_deg": to_deg(_rms(delta[steady])),
        "max_rudder_deg": to_deg(_max_abs(delta)),
        "rms_rudder_rate_ss_deg_s": to_deg(_rms(rates[steps_ss])),
        "max_rudder_rate_deg_s": to_deg(_max_abs(result.rudder_rate_max)),
        "rudder_time_at_angle_limit_pct": _pct(at_angle),
        "rudder_time_at_rate_limit_pct": _pct(at_rate),
        "speed_loss_pct": 100.0 * (1.0 - float(np.mean(u)) / result.speed0) if u.size else math.nan,
        **_octave(result, reference),
    }
    if not result.has_fins:
        out.update(dict.fromkeys(FIN_METRICS, math.nan))
    return out


def ship_notes(
    result: ShipSimResult, nan: list[str], reference: SimResult | None = None
) -> dict[str, str]:
    """Why each of the NaN metrics ``nan`` of a ship run is NaN, where the ship says why."""
    out = {} if result.has_fins else {k: NO_FINS for k in nan if k in FIN_METRICS}
    if reference is None:
        out.update(
            (k, "no reference run given: no measured sensitivity") for k in _OCTAVE if k in nan
        )
    elif not reference.ok:
        out.update((k, "the reference did not run to its end") for k in _OCTAVE if k in nan)
    return out
