"""Performance indices of a closed-loop run (docs/seakeeping.md, "Performance indices").

Roll reduction ``RR = 100 (1 - std(phi_ctrl) / std(phi_passive))`` on the same waves with the
transient removed (``roll_reduction_pct``: the mean roll, a list, is removed), and beside it the
RMS-based ``100 (1 - rms(phi_ctrl) / rms(phi_passive))`` (``rms_roll_reduction_pct``: a list
counts as roll); significant roll amplitude ``2 std(phi)`` (narrow band); fin usage; stall;
timing; roll-induced motion sickness incidence (O'Hanlon & McCauley 1974 in Lloyd's form) at
the deck edge, half the truth plant's beam off the centreline (:func:`deck_edge`); and the
NORDFORSK (1987) RMS roll criteria, kept as data with their source.

All values are plain floats (counts too), with units in the key names, ready for JSON. A
number that is undefined is NaN, never a guess, and :func:`metric_notes` says why: every
performance index of a run that did not go to its end (failed, capsized, diverged), and the
roll reductions against a reference that did not, or that has no roll motion, and the MSI of
a run too short for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
from scipy.stats import norm

from finroll.errors import ParameterError, UnknownNameError
from finroll.simulation.estimation_metrics import estimation_metrics, estimation_notes
from finroll.simulation.outcome import stop_clause
from finroll.simulation.spectrum import mean_frequency
from finroll.units import G, to_deg

if TYPE_CHECKING:
    from finroll.plant.params import ShipParams
    from finroll.simulation.result import SimResult

__all__ = [
    "MSI_EXPOSURE_H",
    "NORDFORSK",
    "RollCriterion",
    "compute_metrics",
    "deck_edge",
    "is_regular_wave",
    "metric_notes",
    "motion_sickness_incidence",
    "nordforsk_pass",
    "timing_summary",
]

#: Relative tolerance for "at a limit": a saturated fin sits on the limit to rounding.
_AT_LIMIT = 1e-6
_FAILED = ("infeasible", "failed")
#: Roll [rad] below which a reference has no roll motion to reduce (std or max |phi|): 6e-8
#: deg, five decades below what a ship's roll sensor resolves (about 0.01 deg) and far above
#: the rounding of a ship at rest (exactly 0 in a calm sea from rest; 2e-16 rad per rad).
NO_MOTION_RAD = 1e-9
#: The keys :func:`compute_metrics` keeps for a run that stopped early.
_KEPT = ("stopped_early", "n_steps", "duration_s")
_REDUCTIONS = ("roll_reduction_pct", "rms_roll_reduction_pct", "max_roll_reduction_pct")
#: Exposure time of the MSI of :func:`compute_metrics` [h] (the only one the fit is for).
MSI_EXPOSURE_H = 2.0


@dataclass(frozen=True)
class RollCriterion:
    """A seakeeping criterion on RMS roll.

    Attributes
    ----------
    ship_type : str
    rms_roll_deg : float
        Largest acceptable RMS roll angle [deg].
    source : str
    """

    ship_type: str
    rms_roll_deg: float
    source: str


_NORDFORSK_SRC = (
    "NORDFORSK (1987), Assessment of ship performance in a seaway: general operability "
    "limiting criteria, RMS roll (as restated in docs/seakeeping.md)"
)

#: NORDFORSK 1987 RMS roll criteria by ship type.
NORDFORSK: MappingProxyType[str, RollCriterion] = MappingProxyType(
    {
        "merchant": RollCriterion("merchant", 6.0, _NORDFORSK_SRC),
        "naval": RollCriterion("naval", 4.0, _NORDFORSK_SRC),
        "fast-small-craft": RollCriterion("fast-small-craft", 4.0, _NORDFORSK_SRC),
    }
)


def nordforsk_pass(rms_roll_deg: float, ship_type: str = "merchant") -> bool:
    """True when an RMS roll [deg] meets the NORDFORSK criterion of ``ship_type``.

    Parameters
    ----------
    rms_roll_deg : float [deg]
        RMS roll angle (usually ``rms_roll_ss_deg`` of :func:`compute_metrics`).
    ship_type : {"merchant", "naval", "fast-small-craft"}
    """
    if ship_type not in NORDFORSK:
        raise UnknownNameError("NORDFORSK ship type", ship_type, NORDFORSK)
    return bool(rms_roll_deg <= NORDFORSK[ship_type].rms_roll_deg)


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a)))) if a.size else math.nan


def _std(a: np.ndarray) -> float:
    return float(np.std(a)) if a.size else math.nan


def _max_abs(a: np.ndarray) -> float:
    return float(np.max(np.abs(a))) if a.size else math.nan


def _pct(mask: np.ndarray) -> float:
    return 100.0 * float(np.mean(mask)) if mask.size else math.nan


def _steady(result: SimResult, transient: float | None) -> np.ndarray:
    """Mask of the samples at or after the transient [s] (default: the scenario's)."""
    t0 = result.transient if transient is None else float(transient)
    return result.t >= t0 - 1e-9 * max(1.0, abs(t0))


def compute_metrics(
    result: SimResult, *, transient: float | None = None, reference: SimResult | None = None
) -> dict[str, float]:
    """Roll, fin, stall and failure indices of a run.

    Parameters
    ----------
    result : SimResult
    transient : float [s], optional
        Start of the "after transient" window; default ``result.transient`` (the scenario's).
    reference : SimResult, optional
        The passive run on the same scenario and waves, for the reductions (NaN without).

    Returns
    -------
    dict of str to float
        ``max_roll_deg``, ``max_rate_deg_s``, ``rms_roll_deg`` (whole run, t = 0 included);
        after the transient: ``rms_roll_ss_deg``, ``std_roll_ss_deg``, ``significant_roll_deg``
        (2 std, a narrow-band statistic of an irregular sea: NaN on a regular wave, where
        2 std is sqrt(2) times the amplitude; :func:`is_regular_wave`),
        ``roll_amplitude_ss_deg`` (max |phi|: on a regular wave the steady amplitude),
        ``roll_reduction_pct`` (``100 (1 - std / std_ref)``, the mean roll removed),
        ``rms_roll_reduction_pct`` (``100 (1 - rms / rms_ref)``, a mean roll counted),
        ``max_roll_reduction_pct`` (of max |phi|); fin use over the whole run:
        ``max_fin_deg``, ``rms_fin_deg`` (alpha_m), ``max_fin_rate_deg_s`` (the truth's
        largest rate inside each sample, ``fin_rate_max``), ``rms_fin_rate_deg_s`` (RMS of the
        sample-mean rates ``diff(alpha_m) / Ts``), ``time_at_angle_limit_pct`` (samples with
        |alpha_m| at alpha_sat), ``time_at_rate_limit_pct`` (steps whose peak rate reaches the
        slew limit), ``max_alpha_e_deg``, ``max_alpha_e_over_stall``, ``stall_fraction``
        (share of samples with |alpha_e| > alpha_stall, in [0, 1]); ``failed_steps`` (status
        infeasible or failed), ``stopped_early`` (1.0 if the run stopped early: failed, capsized
        or diverged; named so, not ``error``, which read as a tracking error), ``n_steps``,
        ``duration_s`` (simulated); ``msi_pct``, the roll-induced motion sickness incidence
        [%] after the transient at the deck edge of the truth plant (:func:`deck_edge`, 2 h
        exposure, :func:`motion_sickness_incidence`). Every one but ``stopped_early``,
        ``n_steps`` and ``duration_s`` is NaN for a run whose ``outcome`` is not "ok"; the
        reductions are NaN without a reference, against one that is not "ok", and against one
        whose std (or max) |phi| is below :data:`NO_MOTION_RAD`; ``msi_pct`` is NaN with
        fewer than 3 samples after the transient or without the truth plant
        (``result.truth``); the estimation
        errors ``estimation_rms_roll_deg``, ``estimation_rms_rate_deg_s`` and
        ``disturbance_estimation_rms_pct`` (:mod:`.estimation_metrics`); for a run of the
        container ship also its heading, rudder and speed-loss indices
        (:mod:`.ship_metrics`; its fin indices are NaN without fins).
        :func:`metric_notes` gives the reasons.
    """
    phi, p, alpha_m = result.x[:, 0], result.x[:, 1], result.x[:, 2]
    ss = _steady(result, transient)
    lim = result.limits
    regular = is_regular_wave(result)
    out = {
        "max_roll_deg": to_deg(_max_abs(phi)),
        "max_rate_deg_s": to_deg(_max_abs(p)),
        "rms_roll_deg": to_deg(_rms(phi)),
        "rms_roll_ss_deg": to_deg(_rms(phi[ss])),
        "std_roll_ss_deg": to_deg(_std(phi[ss])),
        "significant_roll_deg": math.nan if regular else to_deg(2.0 * _std(phi[ss])),
        "roll_amplitude_ss_deg": to_deg(_max_abs(phi[ss])),
        "roll_reduction_pct": math.nan,
        "rms_roll_reduction_pct": math.nan,
        "max_roll_reduction_pct": math.nan,
    }
    if reference is not None:
        if not math.isclose(reference.Ts, result.Ts) or reference.scenario != result.scenario:
            raise ValueError("reference must be a run of the same scenario and sample time")
        ref = reference.x[_steady(reference, transient), 0]
        out["roll_reduction_pct"] = _reduction(_std(phi[ss]), _std(ref), reference.ok)
        out["rms_roll_reduction_pct"] = _reduction(_rms(phi[ss]), _rms(ref), reference.ok)
        out["max_roll_reduction_pct"] = _reduction(_max_abs(phi[ss]), _max_abs(ref), reference.ok)
    at_angle = np.abs(alpha_m) >= lim.alpha_sat * (1.0 - _AT_LIMIT)
    at_rate = result.fin_rate_max >= lim.slew * (1.0 - _AT_LIMIT)
    out.update(
        max_fin_deg=to_deg(_max_abs(alpha_m)),
        rms_fin_deg=to_deg(_rms(alpha_m)),
        max_fin_rate_deg_s=to_deg(_max_abs(result.fin_rate_max)),
        rms_fin_rate_deg_s=to_deg(_rms(np.diff(alpha_m) / result.Ts)),
        time_at_angle_limit_pct=_pct(at_angle),
        time_at_rate_limit_pct=_pct(at_rate),
        max_alpha_e_deg=to_deg(_max_abs(result.alpha_e)),
        max_alpha_e_over_stall=_max_abs(result.alpha_e) / lim.alpha_stall,
        stall_fraction=float(np.mean(np.abs(result.alpha_e) > lim.alpha_stall)),
        failed_steps=float(np.isin(result.status, _FAILED).sum()),
        stopped_early=float(result.error is not None),
        n_steps=float(result.n_steps),
        duration_s=float(result.t[-1] - result.t[0]),
    )
    out["msi_pct"] = _msi(result, transient)[0] if result.ok else math.nan
    out.update(estimation_metrics(result, ss))
    plant = getattr(result, "plant_metrics", None)  # a ship run: heading, rudder, speed
    if plant is not None:
        out.update(plant(ss, reference))
    return {k: float(v) if result.ok or k in _KEPT else math.nan for k, v in out.items()}


_SIGNIFICANT_REGULAR = (
    "a regular wave: significant roll (2 std) is a statistic of an irregular sea (for a "
    "sinusoid it is sqrt(2) times the amplitude); see roll_amplitude_ss_deg"
)


def is_regular_wave(result: SimResult) -> bool:
    """True for a run on a regular wave (its scenario's ``sea.type`` in ``result.meta``)."""
    sea = result.meta.get("scenario", {}).get("sea", {})
    return isinstance(sea, dict) and sea.get("type") == "regular"


def _reduction(value: float, ref: float, ref_ok: bool) -> float:
    """``100 (1 - value / ref)`` [%]; NaN against a reference that stopped or did not move."""
    if not ref_ok or not ref >= NO_MOTION_RAD:
        return math.nan
    return 100.0 * (1.0 - value / ref)


def metric_notes(
    result: SimResult, reference: SimResult | None = None, *, transient: float | None = None
) -> dict[str, str]:
    """Why each NaN metric of :func:`compute_metrics` is NaN (same arguments).

    Returns
    -------
    dict of str to str
        Metric name -> reason, for exactly the NaN metrics; empty when every one is a number.
        E.g. ``"capsized at t = 3.5 s (end of step 6): |roll| = 127.8 deg passed the
        vanishing angle 125.6 deg of the truth plant's GZ curve; no performance index of a run
        that stopped early"`` or ``"the passive reference has no roll motion: roll reduction is
        undefined"``.
    """
    metrics = compute_metrics(result, transient=transient, reference=reference)
    nan = [k for k, v in metrics.items() if math.isnan(v)]
    if not result.ok:
        stopped = f"{stop_clause(result.outcome, result.error)}; no performance index of a run "
        stopped += "that stopped early"
        return dict.fromkeys(nan, stopped)
    if reference is None:
        ref_why = "no passive reference given: roll reduction is undefined"
    elif not reference.ok:
        stopped = stop_clause(reference.outcome, reference.error)
        ref_why = f"the passive reference {stopped}: roll reduction is undefined"
    else:
        ref_why = "the passive reference has no roll motion: roll reduction is undefined"
    why = dict.fromkeys(nan, "no samples to compute it from")
    why.update((k, ref_why) for k in _REDUCTIONS if k in why)
    if is_regular_wave(result):
        why["significant_roll_deg"] = _SIGNIFICANT_REGULAR
    if "msi_pct" in why:
        why["msi_pct"] = _msi(result, transient)[1]
    why.update(estimation_notes(result, metrics))
    plant = getattr(result, "plant_notes", None)
    if plant is not None:
        why.update(plant(nan, reference))
    return why


def deck_edge(params: ShipParams) -> float:
    """The MSI point of :func:`compute_metrics`: the deck edge, ``beam / 2`` [m] off centre."""
    return params.beam / 2.0


def _msi(result: SimResult, transient: float | None) -> tuple[float, str]:
    """``msi_pct`` at the deck edge of the run's truth plant, or NaN and why."""
    if result.truth is None:
        return math.nan, "the run carries no truth plant (SimResult.truth): no beam, no MSI point"
    try:
        out = motion_sickness_incidence(
            result, deck_edge(result.truth), MSI_EXPOSURE_H, transient=transient
        )
    except (ValueError, ZeroDivisionError, FloatingPointError) as exc:
        return math.nan, f"no MSI: {exc}"
    if math.isnan(out["msi_pct"]):
        return math.nan, "no MSI: the roll has no mean frequency (no motion after the transient)"
    return out["msi_pct"], ""


def timing_summary(result: SimResult) -> dict[str, float]:
    """Per-step timing from the harness's own wall clock.

    Returns
    -------
    dict of str to float
        ``step_wall_ms_p50``, ``step_wall_ms_p95``, ``step_wall_ms_max`` [ms];
        ``solver_ms_p50`` [ms] (NaN when no step reports a solver time); ``deadline_misses``
        (steps whose wall time exceeds ``Ts``) and ``deadline_miss_pct``.
    """
    wall = np.asarray(result.wall_time, dtype=float)
    solver = np.asarray(result.solver_time, dtype=float)
    solver = solver[np.isfinite(solver)]
    empty = wall.size == 0
    misses = float(np.sum(wall > result.Ts))
    return {
        "step_wall_ms_p50": math.nan if empty else 1e3 * float(np.percentile(wall, 50)),
        "step_wall_ms_p95": math.nan if empty else 1e3 * float(np.percentile(wall, 95)),
        "step_wall_ms_max": math.nan if empty else 1e3 * float(np.max(wall)),
        "solver_ms_p50": 1e3 * float(np.median(solver)) if solver.size else math.nan,
        "deadline_misses": misses,
        "deadline_miss_pct": math.nan if empty else 100.0 * misses / wall.size,
    }


def motion_sickness_incidence(
    result: SimResult,
    lateral_distance: float,
    exposure_h: float = 2.0,
    *,
    transient: float | None = None,
) -> dict[str, float]:
    """Roll-induced motion sickness incidence at a point ``lateral_distance`` off centre.

    O'Hanlon & McCauley (1974) in Lloyd's form::

        MSI = 100 Phi((log10(a / g) - mu) / 0.4),   mu = -0.819 + 2.32 (log10 w_e)^2

    with Phi the standard normal CDF, ``a`` the mean absolute vertical acceleration [m/s^2] and
    ``w_e`` [rad/s] the mean frequency ``m1 / m0`` of the roll spectrum after the transient
    (Welch's averaged periodogram, :func:`finroll.simulation.spectrum.mean_frequency`:
    steadier than one raw periodogram on a short record). A roll-only model gives the
    vertical acceleration ``y phi''`` at the point; ``phi''`` is the central difference of
    the sampled roll rate p (second-order, ``np.gradient``; it underestimates by
    ``(w Ts)^2 / 6``, 0.7 % at 15 s and Ts = 0.5 s).
    Heave and pitch are not included: this is the roll-induced MSI only.

    Exposure: the fit is the percentage of people who vomit within **2 hours** of exposure
    to the stationary motion; ``exposure_h`` must be 2 (it is there to make the assumption
    explicit in calls and reports).

    Parameters
    ----------
    result : SimResult
    lateral_distance : float [m]
        Distance y of the point from the centreline (its sign is irrelevant).
    exposure_h : float [h]
        Exposure time; only 2.0 is supported.
    transient : float [s], optional
        Start of the stationary window; default ``result.transient``.

    Returns
    -------
    dict of str to float
        ``msi_pct`` [%], ``accel_mean_abs_m_s2``, ``omega_mean_rad_s``,
        ``lateral_distance_m``, ``exposure_h``.
    """
    if not math.isfinite(lateral_distance):
        raise ParameterError("lateral_distance", lateral_distance, "a finite number", "m")
    if exposure_h != 2.0:
        raise ParameterError("exposure_h", exposure_h, "2.0 (the fit is for 2 h exposure)", "h")
    ss = _steady(result, transient)
    if ss.sum() < 3:
        raise ValueError("too few samples after the transient for an MSI")
    accel = np.gradient(result.x[:, 1], result.Ts)[ss]
    a = abs(lateral_distance) * float(np.mean(np.abs(accel)))
    w = mean_frequency(result.x[ss, 0], result.Ts)
    mu = -0.819 + 2.32 * math.log10(w) ** 2
    msi = 100.0 * float(norm.cdf((math.log10(a / G) - mu) / 0.4)) if a > 0 else 0.0
    return {
        "msi_pct": msi,
        "accel_mean_abs_m_s2": a,
        "omega_mean_rad_s": w,
        "lateral_distance_m": float(lateral_distance),
        "exposure_h": float(exposure_h),
    }
